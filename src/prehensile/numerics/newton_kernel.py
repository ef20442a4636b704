"""Algorithm 2's damped Newton iteration, compiled with numba: one kernel for all grasps.

:func:`run` decides a batch of B grasps of one contact layout, one grasp after the other;
a single grasp is a batch of one, so :func:`prehensile.force_closure` and
:func:`prehensile.force_closure_batch` run the same code. The formulas are those of
:mod:`prehensile.closure.barrier` (Eqs. 13–19) and of the certificates of
:mod:`prehensile.closure.force` (its package docstring derives them), written element by
element: a grasp of a few contacts is a few hundred floating-point operations, far less
than the per-call overhead of numpy, so compiled loops are what makes a single test cost
microseconds and a batch cost the same per grasp at any size.

Arrays follow :class:`prehensile.closure.barrier.ConeArrays` (cone coordinates u_i = M_i y,
n contacts of k components, h internal-force coordinates). The tuning constants arrive in
``params``, ordered by :data:`PARAMETERS`, so that their names and defaults stay in one
place, :class:`prehensile.closure.force.NewtonSettings`.

Codes: 0 undecided, 1 prehensile, 2 not prehensile, 3 marginal.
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
Ints = NDArray[np.int64]

#: The entries of ``params``, in order: the fields of
#: :class:`prehensile.closure.force.NewtonSettings` this kernel reads (their meaning and
#: defaults are documented there, once), and ``default_start`` (1: start from
#: Eᵀ(stacked cone axes); 0: from the given y). The settings build the vector by these names.
PARAMETERS = (
    "kappa",
    "max_iterations",
    "step",
    "decrement_rtol",
    "margin_tol",
    "certificate_tol",
    "armijo",
    "backtrack",
    "max_backtracks",
    "value_rtol",
    "force_limit",
    "regularisation",
    "expansion",
    "radial_cos",
    "flat_rtol",
    "subspace_rtol",
    "single_contact_after",
    "norm_smoothing",
    "initial_force",
    "default_start",
)
N_PARAMS = len(PARAMETERS)
# indices into ``params`` (globals, frozen into the compiled code)
P_KAPPA = PARAMETERS.index("kappa")
P_MAX_ITERATIONS = PARAMETERS.index("max_iterations")
P_STEP = PARAMETERS.index("step")
P_DECREMENT_RTOL = PARAMETERS.index("decrement_rtol")
P_MARGIN_TOL = PARAMETERS.index("margin_tol")
P_CERTIFICATE_TOL = PARAMETERS.index("certificate_tol")
P_ARMIJO = PARAMETERS.index("armijo")
P_BACKTRACK = PARAMETERS.index("backtrack")
P_MAX_BACKTRACKS = PARAMETERS.index("max_backtracks")
P_VALUE_RTOL = PARAMETERS.index("value_rtol")
P_FORCE_LIMIT = PARAMETERS.index("force_limit")
P_REGULARISATION = PARAMETERS.index("regularisation")
P_EXPANSION = PARAMETERS.index("expansion")
P_RADIAL_COS = PARAMETERS.index("radial_cos")
P_FLAT_RTOL = PARAMETERS.index("flat_rtol")
P_SUBSPACE_RTOL = PARAMETERS.index("subspace_rtol")
P_SINGLE_CONTACT_AFTER = PARAMETERS.index("single_contact_after")
P_NORM_SMOOTHING = PARAMETERS.index("norm_smoothing")
P_INITIAL_FORCE = PARAMETERS.index("initial_force")
P_DEFAULT_START = PARAMETERS.index("default_start")


@njit(cache=True)
def _barrier_value(x: float, kappa: float) -> float:
    # V(σ) of Eq. (15) as the Taylor expansion about z = min(σ, −κ) (barrier.barrier)
    z = min(x, -kappa)
    inv = 1.0 / z
    w = (x - z) * inv
    return inv * inv * (0.5 + w * (1.5 * w - 1.0))


@njit(cache=True)
def _row_dot(A: F, r: int, s: int, start: int, stop: int) -> float:
    """Σ_{i=start}^{stop−1} A[r, i] A[s, i], in four interleaved partial sums.

    Four independent chains of additions instead of one: the sum of a long row costs a
    quarter of the latency of the adds (its rounding differs from the sequential sum's by
    a few units in the last place).
    """
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    i = start
    while i + 4 <= stop:
        a0 += A[r, i] * A[s, i]
        a1 += A[r, i + 1] * A[s, i + 1]
        a2 += A[r, i + 2] * A[s, i + 2]
        a3 += A[r, i + 3] * A[s, i + 3]
        i += 4
    while i < stop:
        a0 += A[r, i] * A[s, i]
        i += 1
    return (a0 + a1) + (a2 + a3)


@njit(cache=True)
def _least_squares(At: F, x: F) -> None:
    """Least squares x = argmin ‖A x − b‖ by Householder QR, A (m x h, m ≥ h) given as Aᵀ.

    ``At`` is [Aᵀ; bᵀ] ((h + 1) x m, row-major): the columns of A and b are its rows, so
    that every reflection reads and updates contiguous memory. At is overwritten. A
    rank-deficient A gives a zero pivot and a non-finite x, which the caller tests.
    """
    h = At.shape[0] - 1
    m = At.shape[1]
    for j in range(h):
        norm2 = _row_dot(At, j, j, j, m)
        norm = math.sqrt(norm2)
        if norm == 0.0:
            continue
        ajj = At[j, j]
        alpha = -norm if ajj >= 0 else norm
        v0 = ajj - alpha  # v = A[j:, j] − α e_1, kept in place below the diagonal
        vnorm2 = norm2 - ajj * ajj + v0 * v0
        At[j, j] = v0
        if vnorm2 == 0.0:
            At[j, j] = alpha
            continue
        for c in range(j + 1, h + 1):  # the columns right of j, and b (row h)
            f = 2.0 * _row_dot(At, j, c, j, m) / vnorm2
            for i in range(j, m):
                At[c, i] -= f * At[j, i]
        At[j, j] = alpha  # R's diagonal
    for j in range(h - 1, -1, -1):
        acc = At[h, j]
        for c in range(j + 1, h):
            acc -= At[c, j] * x[c]
        x[j] = acc / At[j, j]


@njit(cache=True)
def _spd_solve(A: F, b: F, x: F) -> bool:
    """Solve x = A⁻¹ b by Cholesky for a small symmetric positive-definite A (overwritten).

    Returns False (x unset) when A is not numerically positive definite.
    """
    k = A.shape[0]
    for i in range(k):
        for j in range(i + 1):
            acc = A[i, j]
            for c in range(j):
                acc -= A[i, c] * A[j, c]
            if i == j:
                if not acc > 0.0:
                    return False
                A[i, i] = math.sqrt(acc)
            else:
                A[i, j] = acc / A[j, j]
    for i in range(k):  # L z = b
        acc = b[i]
        for c in range(i):
            acc -= A[i, c] * x[c]
        x[i] = acc / A[i, i]
    for i in range(k - 1, -1, -1):  # Lᵀ x = z
        acc = x[i]
        for c in range(i + 1, k):
            acc -= A[c, i] * x[c]
        x[i] = acc / A[i, i]
    return True


@njit(cache=True)
def _evaluate(
    MN: F, y: F, n: int, k: int, alpha: F, fmin: F, eps2: F, kappa: float, uu: F, q: F, sig: F
) -> float:
    """V at y; MN y into uu (u_i and u_n,i stacked), ‖u_i‖² into q, the 2n σ into sig."""
    rows, h = MN.shape
    for r in range(rows):
        acc = 0.0
        for c in range(h):
            acc += MN[r, c] * y[c]
        uu[r] = acc
    k1 = k + 1
    value = 0.0
    for i in range(n):
        qi = 0.0
        for j in range(k):
            v = uu[i * k1 + j]
            qi += v * v
        q[i] = qi
        un = uu[i * k1 + k]
        sig[i] = alpha[i] * math.sqrt(qi + eps2[i]) - un  # friction, Eq. (11)
        sig[n + i] = fmin[i] - un  # minimum normal force, Eq. (13)
        value += _barrier_value(sig[i], kappa) + _barrier_value(sig[n + i], kappa)
    return value


@njit(cache=True)
def _margin(uu: F, n: int, k: int, axis: F, mu: F, free: Bools) -> float:
    """t_lower(y) = min_i (μ_i f_n,i − ‖f_t,i‖) / Σ f_n (f_n,i if frictionless).

    −inf when Σ f_n ≤ 0.
    """
    k1 = k + 1
    total = 0.0
    margin = math.inf
    for i in range(n):
        fn = uu[i * k1 + k]
        total += fn
        if free[i]:
            value = fn
        else:
            t2 = 0.0
            for j in range(k):
                d = uu[i * k1 + j] - fn * axis[i, j]
                t2 += d * d
            value = mu[i] * fn - math.sqrt(t2)
        margin = min(margin, value)
    if not total > 0 or not math.isfinite(margin):
        return -math.inf
    return margin / total


@njit(cache=True)
def _bound(
    lam: F, r: float, n: int, k: int, axis: F, mu_eff: F, free: Bools, factor: float, Y: float,
    zero_mu: bool,
) -> float:  # fmt: skip
    """The smaller of certificates.dual_bound's bounds on t* for cone-coordinate λ, ‖Eᵀλ‖ = r."""
    if zero_mu:
        return 0.0
    sum_lt = 0.0
    pos = 0.0  # Σ δ⁺/μ
    neg = 0.0  # Σ δ⁻
    spread_mu = 0.0  # Σ δ/μ
    sum_inv_mu = 0.0
    dmin = math.inf
    for i in range(n):
        ln = 0.0
        for j in range(k):
            ln += lam[i, j] * axis[i, j]
        lt = 0.0
        if not free[i]:
            t2 = 0.0
            for j in range(k):
                d = lam[i, j] - ln * axis[i, j]
                t2 += d * d
            lt = math.sqrt(t2)
        inv_mu = 1.0 / mu_eff[i]
        delta = ln - mu_eff[i] * lt
        sum_lt += lt
        if delta > 0:
            pos += delta * inv_mu
        else:
            neg -= delta
        spread_mu += delta * inv_mu
        sum_inv_mu += inv_mu
        dmin = min(dmin, delta)
    denom = sum_lt + pos
    general = (r * factor + neg) / denom if denom > 0 else math.inf
    out = general
    lead = dmin - r * Y
    if dmin >= 0 and lead > 0:
        spread = spread_mu + sum_lt - dmin * sum_inv_mu
        out = min(general, -lead / spread if spread > 0 else -math.inf)
    if math.isnan(out):
        return math.inf
    return out


@njit(cache=True)
def _residual(MN: F, lam: F, n: int, k: int) -> float:
    """‖Mᵀλ‖ (= ‖Eᵀλ_p‖, λ_p = D λ)."""
    h = MN.shape[1]
    k1 = k + 1
    total = 0.0
    for c in range(h):
        acc = 0.0
        for i in range(n):
            for j in range(k):
                acc += MN[i * k1 + j, c] * lam[i, j]
        total += acc * acc
    return math.sqrt(total)


@njit(cache=True)
def _project(E: F, weights: F, grad: F, lam: F, n: int, k: int, out: F) -> None:
    """λ projected onto N(Eᵀ): p-space λ + E∇V, back in cone coordinates (÷ D)."""
    h = grad.shape[0]
    for i in range(n):
        for j in range(k):
            acc = 0.0
            for c in range(h):
                acc += E[i, j, c] * grad[c]
            out[i, j] = lam[i, j] + acc / weights[i, j]


@njit(cache=True)
def _single_contact(
    MN: F, n: int, k: int, axis: F, alpha: F, free: Bools, sub_rtol: float, lam: F
) -> bool:
    """A dual certificate supported on one contact (into ``lam``); False if none.

    λ_i ≈ n̄_i − P_i n̄_i with P_i the regularised projector onto range(M_i):
    (M_i M_iᵀ / ε + I) λ_i = n̄_i, ε = sub_rtol ‖M‖_F² (NewtonSettings.subspace_rtol);
    contact i's loadable forces miss its open cone when ‖P_i n̄_i‖ ≤ α_i.
    """
    h = MN.shape[1]
    k1 = k + 1
    top = 0.0
    for i in range(n):
        for j in range(k):
            for c in range(h):
                top += MN[i * k1 + j, c] ** 2
    inv_eps = 1.0 / (sub_rtol * top) if top > 0 else 0.0
    A = np.empty((k, k))
    x = np.empty(k)
    best = -1
    score = math.inf
    cand = np.empty((n, k))
    for i in range(n):
        for a in range(k):
            for b in range(k):
                acc = 0.0
                for c in range(h):
                    acc += MN[i * k1 + a, c] * MN[i * k1 + b, c]
                A[a, b] = acc * inv_eps
            A[a, a] += 1.0
        if not _spd_solve(A, axis[i], x):
            continue  # a proposal only: no candidate from this contact
        norm2 = 0.0
        for j in range(k):
            cand[i, j] = x[j]
            d = axis[i, j] - x[j]
            norm2 += d * d
        norm = math.sqrt(norm2)
        fails = norm <= 0 if free[i] else norm <= alpha[i] * (1 - 1e-12)
        value = norm / max(alpha[i], 1e-300)
        if fails and value < score:
            best = i
            score = value
    lam[:] = 0.0
    if best < 0:
        return False
    lam[best] = cand[best]
    return True


@njit(cache=True)
def _certificates(
    MN: F, E: F, weights: F, uu: F, q: F, slope: F, n: int, k: int, axis: F, alpha: F,
    mu_eff: F, free: Bools, eps2: F, factor: float, Y: float, zero_mu: bool, lam: F, grad: F,
    lam2: F,
) -> float:  # fmt: skip
    """The dual vector at the current point, ∇V, its projection, and the projection's bound.

    λ_i = V'_f (n̄ − α û) + V'_m n̄ in cone coordinates (into ``lam``) has Eᵀλ = −∇V
    (Eq. 17; ∇V into ``grad``); projected onto N(Eᵀ) (into ``lam2``) it may prove
    t* ≤ margin_tol long before V's minimiser is reached. Returns that projection's bound.
    """
    k1 = k + 1
    h = grad.shape[0]
    for i in range(n):
        sf = slope[i]
        ss = sf + slope[n + i]
        cu = sf * alpha[i] / math.sqrt(q[i] + eps2[i])
        for j in range(k):
            lam[i, j] = ss * axis[i, j] - cu * uu[i * k1 + j]
    for c in range(h):
        acc = 0.0
        for i in range(n):
            for j in range(k):
                acc += MN[i * k1 + j, c] * lam[i, j]
        grad[c] = -acc
    _project(E, weights, grad, lam, n, k, lam2)
    return _bound(lam2, _residual(MN, lam2, n, k), n, k, axis, mu_eff, free, factor, Y, zero_mu)


@njit(cache=True)
def _final(
    uu: F, lam: F, grad: F, lam2: F, bound2: float, n: int, k: int, axis: F, mu: F,
    mu_eff: F, free: Bools, factor: float, Y: float, zero_mu: bool, margin_tol: float,
    lam_out: F,
) -> tuple[int, float, float]:  # fmt: skip
    """Classify at V's minimiser, in the stall or at the cap; the dual vector into ``lam_out``.

    Of λ (:func:`_certificates`), bounded with r = ‖∇V‖, and its projection λ2 (bound
    ``bound2``) the better bound is kept. Returns (code, lower, upper).
    """
    g2 = 0.0
    for c in range(grad.shape[0]):
        g2 += grad[c] * grad[c]
    upper = _bound(lam, math.sqrt(g2), n, k, axis, mu_eff, free, factor, Y, zero_mu)
    if bound2 < upper:
        lam_out[:] = lam2
        upper = bound2
    else:
        lam_out[:] = lam
    lower = _margin(uu, n, k, axis, mu, free)
    code = 0
    if upper <= margin_tol:
        code = 3 if (lower >= -margin_tol and upper >= -margin_tol) else 2
    return code, lower, upper


@njit(cache=True)
def _slopes(sig: F, kappa: float, slope: F, curv: F) -> None:
    # V'(σ) and V''(σ) of Eq. (15)
    for r in range(sig.shape[0]):
        x = sig[r]
        z = min(x, -kappa)
        inv = 1.0 / z
        w = (x - z) * inv
        i2 = inv * inv
        slope[r] = i2 * inv * (3.0 * w - 1.0)
        curv[r] = 3.0 * i2 * i2


@njit(cache=True)
def _start(MN: F, n: int, k: int, fmin: F, initial_force: float, y: F) -> None:
    """y0 ∝ Σ_i N_iᵀ = Eᵀ(stacked cone axes), scaled to normal forces ~ initial_force f_min.

    When Σ N_i vanishes (normal forces cancel in E-space), the least-squares y with all
    normal forces 1 instead.
    """
    h = MN.shape[1]
    k1 = k + 1
    nn = 0.0
    for c in range(h):
        acc = 0.0
        for i in range(n):
            v = MN[i * k1 + k, c]
            acc += v
            nn += v * v
        y[c] = acc
    norm = math.sqrt(np.sum(y * y))
    if norm <= 1e-12 * math.sqrt(nn) + 2.2250738585072014e-308:
        # y = Nᵀ (N Nᵀ + δ I)⁻¹ 1, δ = 1e-12 ‖N‖_F²: the least-norm y with all f_n = 1
        A = np.empty((n, n))
        for a in range(n):
            for b in range(n):
                acc = 0.0
                for c in range(h):
                    acc += MN[a * k1 + k, c] * MN[b * k1 + k, c]
                A[a, b] = acc
            A[a, a] += 1e-12 * nn
        w = np.empty(n)
        if nn > 0 and _spd_solve(A, np.ones(n), w):
            for c in range(h):
                acc = 0.0
                for i in range(n):
                    acc += MN[i * k1 + k, c] * w[i]
                y[c] = acc
        if not math.sqrt(np.sum(y * y)) > 2.2250738585072014e-308:
            y[:] = 1.0
    top = 0.0
    for i in range(n):
        acc = 0.0
        for c in range(h):
            acc += MN[i * k1 + k, c] * y[c]
        top = max(top, abs(acc) / fmin[i])
    if top > 0:
        y *= initial_force / top


@njit(cache=True)
def _solve(
    MN: F, E: F, weights: F, axis: F, alpha: F, mu: F, mu_eff: F, free: Bools, factor: float,
    Y: float, zero_mu: bool, fmin: F, y: F, params: F, lam_out: F,
) -> tuple[int, int, float, float, bool, float, F, F]:  # fmt: skip
    """Algorithm 2 for one grasp from y (updated in place); the dual vector into lam_out.

    Returns (code, iterations, lower, upper, has_dual, V, uu, q).
    """
    kappa = params[P_KAPPA]
    max_iterations = int(params[P_MAX_ITERATIONS])
    step = params[P_STEP]
    decrement_rtol = params[P_DECREMENT_RTOL]
    margin_tol = params[P_MARGIN_TOL]
    certificate_tol = params[P_CERTIFICATE_TOL]
    armijo = params[P_ARMIJO]
    backtrack = params[P_BACKTRACK]
    max_backtracks = int(params[P_MAX_BACKTRACKS])
    value_rtol = params[P_VALUE_RTOL]
    force_limit = params[P_FORCE_LIMIT]
    regularisation = params[P_REGULARISATION]
    expansion = params[P_EXPANSION]
    radial_cos = params[P_RADIAL_COS]
    flat_rtol = params[P_FLAT_RTOL]
    single_after = int(params[P_SINGLE_CONTACT_AFTER])

    rows_u, h = MN.shape
    n = alpha.shape[0]
    k = axis.shape[1]
    k1 = k + 1
    eps2 = np.empty(n)
    for i in range(n):
        eps2[i] = (params[P_NORM_SMOOTHING] * fmin[i]) ** 2
    if params[P_DEFAULT_START] > 0:
        _start(MN, n, k, fmin, params[P_INITIAL_FORCE], y)

    uu = np.empty(rows_u)
    q = np.empty(n)
    sig = np.empty(2 * n)
    uu_t = np.empty(rows_u)
    q_t = np.empty(n)
    sig_t = np.empty(2 * n)
    slope = np.empty(2 * n)
    curv = np.empty(2 * n)
    lam = np.empty((n, k))
    lam2 = np.empty((n, k))
    single = np.empty((n, k))
    grad = np.empty(h)
    direction = np.empty(h)
    y_t = np.empty(h)
    rows = 2 * n + n * k
    Rt = np.empty((h + 1, rows + h))  # [Rᵀ; rhsᵀ], for _least_squares
    Ai = np.empty(h)

    V = _evaluate(MN, y, n, k, alpha, fmin, eps2, kappa, uu, q, sig)
    code = 0
    lower = -math.inf
    upper = math.inf
    has_dual = False
    expanded = False
    it = 0
    for it in range(max_iterations + 1):
        # every friction constraint holds: prehensile, y is the certificate
        worst = sig[0]
        for i in range(1, n):
            worst = max(worst, sig[i])
        if worst < 0.0:
            lower = _margin(uu, n, k, axis, mu, free)
            if lower > certificate_tol:
                code = 1
                break
        _slopes(sig, kappa, slope, curv)
        # Farkas: the dual vector of this point, projected onto N(Eᵀ)
        bound2 = _certificates(
            MN, E, weights, uu, q, slope, n, k, axis, alpha, mu_eff, free, eps2, factor, Y,
            zero_mu, lam, grad, lam2,
        )  # fmt: skip
        bound = bound2
        use_single = False
        if bound > margin_tol and it == single_after:
            if _single_contact(MN, n, k, axis, alpha, free, params[P_SUBSPACE_RTOL], single):
                bound = _bound(
                    single,
                    _residual(MN, single, n, k),
                    n,
                    k,
                    axis,
                    mu_eff,
                    free,
                    factor,
                    Y,
                    zero_mu,
                )
                use_single = True
        if bound <= margin_tol:
            lower = _margin(uu, n, k, axis, mu, free)
            code = 3 if (lower >= -margin_tol and bound >= -margin_tol) else 2
            upper = bound
            lam_out[:] = single if use_single else lam2
            has_dual = True
            break
        if it == max_iterations:
            break
        # Newton's step: least squares on a square-root factor R of the Hessian (Eq. 19),
        # Rᵀ R = H and Rᵀ rhs = ∇V, plus a Levenberg term
        Rt[:] = 0.0
        for i in range(n):
            s = math.sqrt(q[i] + eps2[i])
            for c in range(h):
                acc = 0.0
                for j in range(k):
                    acc += uu[i * k1 + j] * MN[i * k1 + j, c]
                Ai[c] = acc / s  # M_iᵀ û_i, Eq. (18)
            root_f = math.sqrt(curv[i])
            root_m = math.sqrt(curv[n + i])
            c_i = math.sqrt(max(slope[i] * alpha[i] / s, 0.0))
            b_i = 1.0 / (1.0 + math.sqrt(max(1.0 - q[i] / (s * s), 0.0)))
            cb = c_i * b_i / s
            for c in range(h):
                Nc = MN[i * k1 + k, c]
                Rt[c, i] = root_f * (alpha[i] * Ai[c] - Nc)
                Rt[c, n + i] = root_m * Nc
                # √c (I − βûûᵀ) M_i: the square root of the curvature term of Eq. (19)
                for j in range(k):
                    Rt[c, 2 * n + i * k + j] = c_i * MN[i * k1 + j, c] - cb * uu[i * k1 + j] * Ai[c]
            Rt[h, i] = slope[i] / root_f
            Rt[h, n + i] = -slope[n + i] / root_m
        fro = 0.0
        for r in range(rows):
            for c in range(h):
                fro += Rt[c, r] * Rt[c, r]
        reg = regularisation * math.sqrt(fro)
        for c in range(h):
            Rt[c, rows + c] = reg
        if not (math.isfinite(fro) and math.isfinite(V)):
            break
        _least_squares(Rt, direction)
        decrement = 0.0
        for c in range(h):
            direction[c] = -direction[c]
            decrement -= grad[c] * direction[c]
        if not math.isfinite(decrement):
            break
        runaway = False
        for i in range(n):
            if uu[i * k1 + k] / fmin[i] > force_limit:
                runaway = True
        if decrement <= decrement_rtol * V or runaway:
            code, lower, upper = _final(
                uu, lam, grad, lam2, bound2, n, k, axis, mu, mu_eff, free, factor, Y, zero_mu,
                margin_tol, lam_out,
            )  # fmt: skip
            has_dual = True
            if code != 0 or runaway:
                break
        # Armijo backtracking from ζ = step (first ζ·expansion along a radial direction),
        # with the rounding slack of value_rtol
        limit = V + value_rtol * abs(V)
        t = step
        dy = 0.0
        dd = 0.0
        yy = 0.0
        for c in range(h):
            dy += direction[c] * y[c]
            dd += direction[c] * direction[c]
            yy += y[c] * y[c]
        accepted = False
        if not expanded and dy > radial_cos * math.sqrt(dd * yy):
            t_big = expansion * step
            for c in range(h):
                y_t[c] = y[c] + t_big * direction[c]
            V_t = _evaluate(MN, y_t, n, k, alpha, fmin, eps2, kappa, uu_t, q_t, sig_t)
            accepted = V_t <= limit - armijo * t_big * decrement
        # after an expanded step the next one re-balances the non-radial part
        expanded = accepted
        for _ in range(0 if accepted else max_backtracks + 1):
            for c in range(h):
                y_t[c] = y[c] + t * direction[c]
            V_t = _evaluate(MN, y_t, n, k, alpha, fmin, eps2, kappa, uu_t, q_t, sig_t)
            if V_t <= limit - armijo * t * decrement:
                accepted = True
                break
            t *= backtrack
        if not accepted:
            if decrement <= flat_rtol * abs(V):
                # V flat to rounding (the stall): the plain Newton step anyway
                for c in range(h):
                    y_t[c] = y[c] + step * direction[c]
                V_t = _evaluate(MN, y_t, n, k, alpha, fmin, eps2, kappa, uu_t, q_t, sig_t)
            else:
                code, lower, upper = _final(
                    uu, lam, grad, lam2, bound2, n, k, axis, mu, mu_eff, free, factor, Y,
                    zero_mu, margin_tol, lam_out,
                )  # fmt: skip
                has_dual = True
                break
        y[:] = y_t
        uu, uu_t = uu_t, uu
        q, q_t = q_t, q
        sig, sig_t = sig_t, sig
        V = V_t
    if code == 0 and not has_dual:
        # iteration cap, or a non-finite step: the certificates at the last point decide
        _slopes(sig, kappa, slope, curv)
        bound2 = _certificates(
            MN, E, weights, uu, q, slope, n, k, axis, alpha, mu_eff, free, eps2, factor, Y,
            zero_mu, lam, grad, lam2,
        )  # fmt: skip
        code, lower, upper = _final(
            uu, lam, grad, lam2, bound2, n, k, axis, mu, mu_eff, free, factor, Y, zero_mu,
            margin_tol, lam_out,
        )  # fmt: skip
        has_dual = True
    return code, it, lower, upper, has_dual, V, uu, q


@njit(cache=True)
def _unpack(E: F, normals: F, coefficients: F, layout: Ints) -> tuple[Ints, Bools, Bools, F, F]:
    """The layout's rows, frictionless and soft masks, and μ, μ_t; shapes checked once.

    The loops of the kernels index without bounds checks: everything they index is
    checked here.
    """
    B, m, _ = E.shape
    n = layout.shape[0]
    k = layout.shape[1] - 2
    dim = normals.shape[2]
    if k < 1 or normals.shape[:2] != (B, n) or coefficients.shape != (2, B, n):
        raise ValueError("normals must be B x n x dim, coefficients 2 x B x n, layout n x (k+2)")
    rows = np.ascontiguousarray(layout[:, :k])
    free = layout[:, k] != 0
    soft = layout[:, k + 1] != 0
    for i in range(n):
        if soft[i] and (k < 4 or dim != 3):
            raise ValueError("a soft finger needs 4 components and 3-D normals")
        if not free[i] and dim > k:
            raise ValueError("a contact with friction needs k >= the normals' dim")
        for j in range(k):
            if rows[i, j] < 0 or rows[i, j] > m:
                raise ValueError("the layout's rows must index E's rows (m for padding)")
    return rows, free, soft, coefficients[0], coefficients[1]


@njit(cache=True)
def _cones(
    E: F, normals: F, friction: F, torsion: F, rows: Ints, free: Bools, soft: Bools, Ep: F,
    MN: F, weights: F, axis: F, alpha: F, mu_eff: F, norm_factor: F,
) -> tuple[float, float, bool]:  # fmt: skip
    """One grasp's cone arrays (:class:`prehensile.closure.barrier.ConeArrays`) into the outputs.

    From E (m x h), the unit normals (n x dim), μ and μ_t (n) and the layout (``rows``:
    row of E of component j of contact i, m for padding; the frictionless contacts and the
    soft fingers): the blocks E_i, M_i = D_i E_i with N_i = n̄_iᵀM_i appended (``MN``),
    D_i's diagonal, the cone axes, α_i (0 frictionless), μ_i (1 for frictionless contacts
    and where μ = 0) and 1/(α_i min D_i) (1 frictionless). Returns the dual bound's
    constants: max_i 1/(α_i min D_i), Y of ``certificates.dual_bound``, and whether a
    contact with friction has μ = 0.
    """
    m, h = E.shape
    n, k = rows.shape
    dim = normals.shape[1]
    k1 = k + 1
    zero_mu = False
    factor = 0.0
    top_d = 0.0  # max_i 1/min D_i
    top_y = 0.0  # max_i (1 + μ_i)/min D_i
    inv_sum = 0.0  # Σ 1/μ_i
    for i in range(n):
        mu = friction[i]
        for j in range(k):
            weights[i, j] = 1.0
            axis[i, j] = 0.0
        dmin = 1.0
        if free[i]:
            axis[i, 0] = 1.0
            alpha[i] = 0.0
            mu_eff[i] = 1.0
            norm_factor[i] = 1.0
        else:
            for j in range(dim):
                axis[i, j] = normals[i, j]
            alpha[i] = 1.0 / math.hypot(1.0, mu)
            if soft[i]:
                weights[i, 3] = mu / torsion[i]
                dmin = min(1.0, weights[i, 3])
            norm_factor[i] = 1.0 / (max(alpha[i], 1e-300) * dmin)
            if mu <= 0:
                zero_mu = True
                mu_eff[i] = 1.0
            else:
                mu_eff[i] = mu
        inv_d = 1.0 if free[i] else norm_factor[i] * alpha[i]  # 1 / min D_i
        factor = max(factor, norm_factor[i])
        top_d = max(top_d, inv_d)
        top_y = max(top_y, (1.0 + mu_eff[i]) * inv_d)
        inv_sum += 1.0 / mu_eff[i]
        for c in range(h):
            acc = 0.0
            for j in range(k):
                r = rows[i, j]
                v = E[r, c] if r < m else 0.0
                Ep[i, j, c] = v
                mv = weights[i, j] * v
                MN[i * k1 + j, c] = mv
                acc += axis[i, j] * mv
            MN[i * k1 + k, c] = acc
    Y = top_y * (1.0 + 2.0 * inv_sum) + n * top_d
    return factor, Y, zero_mu


@njit(cache=True)
def cone_arrays(E: F, normals: F, coefficients: F, layout: Ints) -> tuple[F, F, F, F, F, F]:
    """The cone arrays of B grasps of one layout (leading B axis; see :func:`_cones`).

    Arguments as :func:`run`'s. Returns E_i blocks (B, n, k, h), MN (B, n (k + 1), h), D's
    diagonals (B, n, k), cone axes (B, n, k), per contact (3, B, n): α, μ_eff and
    1/(α min D), and per grasp (3, B): max 1/(α min D), Y and zero_mu (1.0 or 0.0).
    """
    rows, free, soft, friction, torsion = _unpack(E, normals, coefficients, layout)
    B, _, h = E.shape
    n, k = rows.shape
    Ep = np.empty((B, n, k, h))
    MN = np.empty((B, n * (k + 1), h))
    weights = np.empty((B, n, k))
    axis = np.empty((B, n, k))
    contact = np.empty((3, B, n))
    grasp = np.empty((3, B))
    for b in range(B):
        factor, Y, zero_mu = _cones(
            E[b], normals[b], friction[b], torsion[b], rows, free, soft, Ep[b], MN[b],
            weights[b], axis[b], contact[0, b], contact[1, b], contact[2, b],
        )  # fmt: skip
        grasp[0, b] = factor
        grasp[1, b] = Y
        grasp[2, b] = 1.0 if zero_mu else 0.0
    return Ep, MN, weights, axis, contact, grasp


@njit(cache=True)
def run(
    E: F, normals: F, coefficients: F, layout: Ints, fmin: F, y: F, params: F
) -> tuple[Ints, F]:
    """Algorithm 2 for each grasp b of a batch of one layout (leading B axis; y updated).

    Each grasp's cone arrays are built in scratch space (:func:`_cones`) from E (B, m, h),
    the unit normals (B, n, dim), ``coefficients`` (2, B, n: μ, and μ_t read for soft
    fingers) and the ``layout`` (n, k + 2): per contact the rows of E of its k components
    (m for padding), then 1 if frictionless, then 1 if a soft finger. A call from a Grasp
    is this one compiled call. A grasp without internal forces (h = 0) is not prehensile,
    its dual the cone axes. Returns, packed (each returned array costs the caller a boxing):

    * ints (B, 2): the code and the Newton iterations;
    * out (B, 3 + 2n + 2m), by columns: the lower and upper bounds on t* (upper inf when
      prehensile) and V; σ_f,i = α_i‖u_i‖ − u_n,i (Eq. 11) at the final y (n); n̄_iᵀλ_i of
      the dual certificate in cone coordinates (n); the contact forces p = E y (m); the
      dual certificate in p-space, λ_p = D λ (m). The dual's columns are NaN where there is
      no dual (always where prehensile).
    """
    rows, free, soft, friction, torsion = _unpack(E, normals, coefficients, layout)
    B, m, h = E.shape
    n, k = rows.shape
    k1 = k + 1
    if fmin.shape != (B, n) or y.shape != (B, h) or params.shape[0] < N_PARAMS:
        raise ValueError("run: fmin must be B x n, y B x h, params N_PARAMS long")
    ints = np.zeros((B, 2), np.int64)
    out = np.empty((B, 3 + 2 * n + 2 * m))
    c_sigma = 3
    c_parts = 3 + n
    c_p = 3 + 2 * n
    c_dual = 3 + 2 * n + m
    lam = np.empty((n, k))
    Ep = np.empty((n, k, h))
    MN = np.empty((n * k1, h))
    weights = np.empty((n, k))
    axis = np.empty((n, k))
    alpha = np.empty(n)
    mu_eff = np.empty(n)
    norm_factor = np.empty(n)
    for b in range(B):
        factor, Y, zero_mu = _cones(
            E[b], normals[b], friction[b], torsion[b], rows, free, soft, Ep, MN, weights,
            axis, alpha, mu_eff, norm_factor,
        )  # fmt: skip
        if h == 0:
            # no internal force: p = 0 is never strictly inside a cone; λ_i = n̄_i
            code, it, lo, up, has, Vb = 2, 0, -math.inf, 0.0, True, 0.0
            lam[:] = axis
            for i in range(n):
                out[b, c_sigma + i] = 0.0
        else:
            code, it, lo, up, has, Vb, uu, qb = _solve(
                MN, Ep, weights, axis, alpha, friction[b], mu_eff, free, factor, Y, zero_mu,
                fmin[b], y[b], params, lam,
            )  # fmt: skip
            for i in range(n):
                out[b, c_sigma + i] = alpha[i] * math.sqrt(qb[i]) - uu[i * k1 + k]
        ints[b, 0] = code
        ints[b, 1] = it
        out[b, 0] = lo
        out[b, 1] = math.inf if code == 1 else up
        out[b, 2] = Vb
        for r in range(m):
            acc = 0.0
            for c in range(h):
                acc += E[b, r, c] * y[b, c]
            out[b, c_p + r] = acc
        if has and code != 1:
            for i in range(n):
                share = 0.0
                for j in range(k):
                    share += lam[i, j] * axis[i, j]
                    if rows[i, j] < m:
                        out[b, c_dual + rows[i, j]] = lam[i, j] * weights[i, j]
                out[b, c_parts + i] = share
        else:
            for i in range(n):
                out[b, c_parts + i] = math.nan
            for r in range(m):
                out[b, c_dual + r] = math.nan
    return ints, out
