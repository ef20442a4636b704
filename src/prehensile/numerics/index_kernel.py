"""The damped Newton minimisation of V̄ (Section 4, Eq. 24), compiled with numba.

:func:`minimise` finds the minimiser ȳ of the barrier V̄ of :mod:`prehensile.quality.index`
for one grasp: three constraints per contact in cone coordinates u_i = M_i y (friction,
Eq. 11; minimum normal force, Eq. 13; maximum force ‖F u_i‖ ≤ f_max, F the force
components), each behind the barrier of Eq. (15), with the κ continuation described there.
The formulas are those of :mod:`prehensile.closure.barrier` (its ``evaluate``,
``derivatives`` and ``newton_step`` for one grasp), written element by element: the
iteration on a grasp of a few contacts is a few thousand floating-point operations, far
less than the per-call overhead of numpy.

Arrays follow :class:`prehensile.closure.barrier.ConeArrays` for one grasp: ``MN`` stacks,
per contact, the k rows of M_i and the normal-force row N_i = n̄_iᵀ M_i. The tuning
constants arrive in ``params``, ordered by :data:`PARAMETERS`, so that their names and
defaults stay in one place, :class:`prehensile.quality.index.QualitySettings`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation

announce_compilation()

F = NDArray[np.float64]
Bools = NDArray[np.bool_]

#: The entries of ``params``, in order: fields of
#: :class:`prehensile.quality.index.QualitySettings` (their meaning and defaults are
#: documented there, once).
PARAMETERS = (
    "kappa",
    "max_iterations",
    "step",
    "decrement_rtol",
    "kappa_start",
    "kappa_factor",
    "stall_rtol",
    "armijo",
    "backtrack",
    "max_backtracks",
    "value_rtol",
    "regularisation",
)
N_PARAMS = len(PARAMETERS)
P_KAPPA = PARAMETERS.index("kappa")
P_MAX_ITERATIONS = PARAMETERS.index("max_iterations")
P_STEP = PARAMETERS.index("step")
P_DECREMENT_RTOL = PARAMETERS.index("decrement_rtol")
P_KAPPA_START = PARAMETERS.index("kappa_start")
P_KAPPA_FACTOR = PARAMETERS.index("kappa_factor")
P_STALL_RTOL = PARAMETERS.index("stall_rtol")
P_ARMIJO = PARAMETERS.index("armijo")
P_BACKTRACK = PARAMETERS.index("backtrack")
P_MAX_BACKTRACKS = PARAMETERS.index("max_backtracks")
P_VALUE_RTOL = PARAMETERS.index("value_rtol")
P_REGULARISATION = PARAMETERS.index("regularisation")

_TINY = 2.2250738585072014e-308  # the smallest normal double (np.finfo(float).tiny)


@njit(cache=True)
def barrier_value(x: float, kappa: float) -> float:
    """V(σ) of Eq. (15) as the Taylor expansion about z = min(σ, −κ) (barrier.barrier)."""
    z = min(x, -kappa)
    inv = 1.0 / z
    w = (x - z) * inv
    return inv * inv * (0.5 + w * (1.5 * w - 1.0))


@njit(cache=True)
def least_squares(A: F, b: F, x: F) -> None:
    """Least squares: x = argmin ‖A x − b‖ by Householder QR (A: m x h, m ≥ h).

    A and b are overwritten.

    A rank-deficient A gives a zero pivot and a non-finite x, which the caller tests.
    """
    m, h = A.shape
    for j in range(h):
        norm2 = 0.0
        for i in range(j, m):
            norm2 += A[i, j] * A[i, j]
        norm = math.sqrt(norm2)
        if norm == 0.0:
            continue
        alpha = -norm if A[j, j] >= 0 else norm
        v0 = A[j, j] - alpha  # v = A[j:, j] − α e_1, kept in place below the diagonal
        vnorm2 = norm2 - A[j, j] * A[j, j] + v0 * v0
        A[j, j] = v0
        if vnorm2 == 0.0:
            A[j, j] = alpha
            continue
        for c in range(j + 1, h):
            acc = 0.0
            for i in range(j, m):
                acc += A[i, j] * A[i, c]
            f = 2.0 * acc / vnorm2
            for i in range(j, m):
                A[i, c] -= f * A[i, j]
        acc = 0.0
        for i in range(j, m):
            acc += A[i, j] * b[i]
        f = 2.0 * acc / vnorm2
        for i in range(j, m):
            b[i] -= f * A[i, j]
        A[j, j] = alpha  # R's diagonal
    for j in range(h - 1, -1, -1):
        acc = b[j]
        for c in range(j + 1, h):
            acc -= A[j, c] * x[c]
        x[j] = acc / A[j, j]


@njit(cache=True)
def evaluate(
    MN: F, y: F, alpha: F, fmask: F, fmin: F, fmax: F, eps2: F, kappa: float, uu: F, s: F,
    sF: F, sig: F,
) -> float:  # fmt: skip
    """V̄ at y; MN y into uu, ‖u_i‖_ε into s, the force part's into sF, the 3n σ into sig."""
    rows, h = MN.shape
    n, k = fmask.shape
    k1 = k + 1
    for r in range(rows):
        acc = 0.0
        for c in range(h):
            acc += MN[r, c] * y[c]
        uu[r] = acc
    value = 0.0
    for i in range(n):
        q = 0.0
        qF = 0.0
        for j in range(k):
            v = uu[i * k1 + j]
            q += v * v
            qF += v * v * fmask[i, j]
        s[i] = math.sqrt(q + eps2[i])
        sF[i] = math.sqrt(qF + eps2[i])
        un = uu[i * k1 + k]
        sig[i] = alpha[i] * s[i] - un  # friction, Eq. (11)
        sig[n + i] = fmin[i] - un  # minimum normal force, Eq. (13)
        sig[2 * n + i] = sF[i] - fmax[i]  # maximum force, Section 4
        value += barrier_value(sig[i], kappa)
        value += barrier_value(sig[n + i], kappa)
        value += barrier_value(sig[2 * n + i], kappa)
    return value


@njit(cache=True)
def _curvature(
    R: F, row: int, MN: F, i: int, k: int, uu: F, mask: F, norm: float, A: F, coef: float
) -> None:
    """Rows √coef (I − βv̂v̂ᵀ) (D M_i) of R from ``row`` on, v̂ = D u_i / norm (D = mask).

    (I − βv̂v̂ᵀ)² = I − v̂v̂ᵀ with β = 1/(1 + √(1 − ‖v̂‖²)): the square root of the curvature
    term V' ∇²σ of Eq. (19); A = (D M_i)ᵀ v̂.
    """
    h = MN.shape[1]
    k1 = k + 1
    q = 0.0
    for j in range(k):
        v = uu[i * k1 + j] * mask[j] / norm
        q += v * v
    beta = 1.0 / (1.0 + math.sqrt(max(1.0 - q, 0.0)))
    root = math.sqrt(max(coef, 0.0))
    for j in range(k):
        vj = uu[i * k1 + j] * mask[j] / norm
        for c in range(h):
            R[row + j, c] = root * (MN[i * k1 + j, c] * mask[j] - beta * vj * A[c])


@njit(cache=True)
def _slope_root(x: float, kappa: float) -> tuple[float, float]:
    """V'(σ) and √V''(σ) of Eq. (15): (3w − 1)/z³ and √3/z² (barrier.barrier)."""
    z = min(x, -kappa)
    inv = 1.0 / z
    w = (x - z) * inv
    return inv * inv * inv * (3.0 * w - 1.0), math.sqrt(3.0) * inv * inv


@njit(cache=True)
def _direction(
    MN: F, alpha: F, fmask: F, soft: Bools, kappa: float, regularisation: float, uu: F, s: F,
    sF: F, sig: F, R: F, rhs: F, A: F, AF: F, ones: F, grad: F, direction: F,
) -> tuple[float, bool]:  # fmt: skip
    """The Newton direction −H⁻¹∇V̄ (Eq. 22) into ``direction``; returns (decrement, ok).

    R stacks √V''_ij ∇σ_ijᵀ (3n rows with right-hand side V'_ij/√V''_ij) and the curvature
    rows, so that RᵀR is the Hessian of Eq. (19) and Rᵀ rhs = ∇V̄; the step is the least-
    squares solution of [R; reg I] with reg = regularisation · ‖R‖_F (a Levenberg term).
    R and rhs are overwritten.
    """
    h = MN.shape[1]
    n, k = fmask.shape
    k1 = k + 1
    grad[:] = 0.0
    row = 3 * n
    for i in range(n):
        for c in range(h):
            acc = 0.0
            accF = 0.0
            for j in range(k):
                acc += uu[i * k1 + j] * MN[i * k1 + j, c]
                accF += uu[i * k1 + j] * fmask[i, j] * MN[i * k1 + j, c]
            A[c] = acc / s[i]  # M_iᵀ û_i, Eq. (18)
            AF[c] = accF / sF[i]  # the same for the force part
        slope_f, root_f = _slope_root(sig[i], kappa)
        slope_m, root_m = _slope_root(sig[n + i], kappa)
        slope_M, root_M = _slope_root(sig[2 * n + i], kappa)
        for c in range(h):
            Nc = MN[i * k1 + k, c]
            Fc = alpha[i] * A[c] - Nc  # ∇σ_f
            grad[c] += slope_f * Fc - slope_m * Nc + slope_M * AF[c]
            R[i, c] = root_f * Fc
            R[n + i, c] = -root_m * Nc
            R[2 * n + i, c] = root_M * AF[c]
        rhs[i] = slope_f / root_f
        rhs[n + i] = slope_m / root_m
        rhs[2 * n + i] = slope_M / root_M
        bend = slope_f * alpha[i] / s[i]
        if soft[i]:
            _curvature(R, row, MN, i, k, uu, ones, s[i], A, bend)
            row += k
            _curvature(R, row, MN, i, k, uu, fmask[i], sF[i], AF, slope_M / sF[i])
            row += k
        else:
            # the maximum-force constraint uses the same norm: one set of rows for both
            _curvature(R, row, MN, i, k, uu, ones, s[i], A, bend + slope_M / s[i])
            row += k
    for r in range(3 * n, row):
        rhs[r] = 0.0
    fro = 0.0
    for r in range(row):
        for c in range(h):
            fro += R[r, c] * R[r, c]
    if not math.isfinite(fro):
        return 0.0, False
    reg = regularisation * (math.sqrt(fro) + _TINY)
    for r in range(row, row + h):
        rhs[r] = 0.0
        for c in range(h):
            R[r, c] = reg if r - row == c else 0.0
    least_squares(R[: row + h], rhs[: row + h], direction)
    decrement = 0.0
    ok = True
    for c in range(h):
        direction[c] = -direction[c]
        decrement -= grad[c] * direction[c]
        ok = ok and math.isfinite(direction[c])
    return decrement, ok and math.isfinite(decrement)


@njit(cache=True)
def _newton(
    MN: F, alpha: F, fmask: F, soft: Bools, fmin: F, fmax: F, eps2: F, y: F, kappa: float,
    params: F,
) -> tuple[int, bool]:  # fmt: skip
    """Damped Newton (Eq. 24) on V̄ at one κ from y (updated); returns (steps, converged)."""
    max_iterations = int(params[P_MAX_ITERATIONS])
    step = params[P_STEP]
    decrement_rtol = params[P_DECREMENT_RTOL]
    stall_rtol = params[P_STALL_RTOL]
    armijo = params[P_ARMIJO]
    backtrack = params[P_BACKTRACK]
    max_backtracks = int(params[P_MAX_BACKTRACKS])
    value_rtol = params[P_VALUE_RTOL]
    regularisation = params[P_REGULARISATION]
    rows_u, h = MN.shape
    n, k = fmask.shape
    uu = np.empty(rows_u)
    s = np.empty(n)
    sF = np.empty(n)
    sig = np.empty(3 * n)
    uu_t = np.empty(rows_u)
    s_t = np.empty(n)
    sF_t = np.empty(n)
    sig_t = np.empty(3 * n)
    R = np.empty((3 * n + 2 * n * k + h, h))  # the rows of _direction and reg I
    rhs = np.empty(3 * n + 2 * n * k + h)
    A = np.empty(h)
    AF = np.empty(h)
    ones = np.ones(k)
    grad = np.empty(h)
    direction = np.empty(h)
    y_t = np.empty(h)
    V = evaluate(MN, y, alpha, fmask, fmin, fmax, eps2, kappa, uu, s, sF, sig)
    for it in range(max_iterations):
        decrement, ok = _direction(
            MN, alpha, fmask, soft, kappa, regularisation, uu, s, sF, sig, R, rhs, A, AF, ones,
            grad, direction,
        )  # fmt: skip
        if not (ok and math.isfinite(V)):
            return it, False
        if decrement <= decrement_rtol * V:
            return it, True
        bound = V + value_rtol * abs(V)
        t = step
        accepted = False
        V_t = V
        for _ in range(max_backtracks + 1):
            for c in range(h):
                y_t[c] = y[c] + t * direction[c]
            V_t = evaluate(MN, y_t, alpha, fmask, fmin, fmax, eps2, kappa, uu_t, s_t, sF_t, sig_t)
            if V_t <= bound - armijo * t * decrement:
                accepted = True
                break
            t *= backtrack
        if not accepted:
            # no decrease left at rounding level: at the minimiser to machine precision
            return it, decrement <= stall_rtol * V
        y[:] = y_t
        uu, uu_t = uu_t, uu
        s, s_t = s_t, s
        sF, sF_t = sF_t, sF
        sig, sig_t = sig_t, sig
        V = V_t
    return max_iterations, False


@njit(cache=True)
def minimise(
    MN: F, alpha: F, fmask: F, soft: Bools, fmin: F, fmax: F, eps2: F, y: F, params: F
) -> tuple[int, bool, float, F]:
    """ȳ of V̄ at κ = params[kappa] by κ continuation from y (updated in place).

    κ_work starts at max(κ, kappa_start · min f_min); after each stage, if Newton converged
    with every σ < −κ_work the minimiser at κ_work is the one at κ too, else κ_work is divided
    by kappa_factor (not below κ) and the stage repeated from there.

    Args:
        MN: (n (k + 1), h) per contact the k rows of M_i and the normal-force row N_i.
        alpha: (n,) the α_i of Eq. (11) (0 for frictionless contacts).
        fmask: (n, k) 1 for force components, 0 for a torsional moment and padding.
        soft: (n,) True for contacts with a torsional moment (their force part has its own
            norm).
        fmin: (n,) minimum normal forces.
        fmax: (n,) maximum contact forces.
        eps2: (n,) squared smoothing ε² of the norms.
        y: (h,) the start, overwritten with ȳ.
        params: The settings, ordered by :data:`PARAMETERS`.

    Returns:
        (Newton steps over all stages, converged, V̄(ȳ) at κ, the 3n σ at ȳ: friction,
        minimum force, maximum force).
    """
    rows_u, h = MN.shape
    n, k = fmask.shape
    # the loops below index without bounds checks: shapes are checked once here
    if rows_u != n * (k + 1) or alpha.shape[0] != n or soft.shape[0] != n:
        raise ValueError("minimise: MN, alpha and soft do not match fmask's (n, k)")
    if fmin.shape[0] != n or fmax.shape[0] != n or eps2.shape[0] != n or y.shape[0] != h:
        raise ValueError("minimise: fmin, fmax and eps2 must have n entries, y h")
    if params.shape[0] < N_PARAMS:
        raise ValueError("minimise: params must be N_PARAMS long")
    kappa = params[P_KAPPA]
    fmin_least = fmin[0]
    for i in range(n):
        fmin_least = min(fmin_least, fmin[i])
    kappa_work = max(kappa, params[P_KAPPA_START] * fmin_least)
    uu = np.empty(rows_u)
    s = np.empty(n)
    sF = np.empty(n)
    sig = np.empty(3 * n)
    total = 0
    converged = False
    while True:
        its, converged = _newton(MN, alpha, fmask, soft, fmin, fmax, eps2, y, kappa_work, params)
        total += its
        if kappa_work <= kappa:
            break
        evaluate(MN, y, alpha, fmask, fmin, fmax, eps2, kappa_work, uu, s, sF, sig)
        worst = sig[0]
        for r in range(3 * n):
            worst = max(worst, sig[r])
        if converged and worst < -kappa_work:
            break  # every constraint inside Ω^κ_work: ȳ is also the minimiser at κ
        kappa_work = max(kappa, kappa_work / params[P_KAPPA_FACTOR])
    V = evaluate(MN, y, alpha, fmask, fmin, fmax, eps2, kappa, uu, s, sF, sig)
    return total, converged, V, sig.copy()
