"""A primal-dual interior-point method for the optimal grip, compiled with numba.

(Its step also serves the capacity: :mod:`prehensile.numerics.capacity_kernel`. numba
caches that module's functions by its own source: after editing this one, delete its
``capacity_kernel.*`` cache files in ``numerics/__pycache__``.)

minimise ½ xᵀHx + gᵀx + c₀ subject to s = A x + b ∈ K (H positive definite; problem and
primitives as in :mod:`prehensile.numerics.cone_kernel`), from a strictly feasible x: the
primal stays feasible (s = A x + b exactly), the dual z starts at μ₀ s⁻¹ and every iteration
solves the Newton system of

    H x + g = Aᵀz,   λ ∘ λ = σ μ e,   λ = W z = W⁻¹ s,

in the Nesterov–Todd scaled variables λ (:func:`nt_scaling`; Vandenberghe, *The CVXOPT
linear and quadratic cone program solvers*, §4), with Mehrotra's predictor-corrector
choice of σ and μ = sᵀz / (number of blocks). The Jordan product of a cone block is
u ∘ v = (uᵀv, u_0 v̄ + v_0 ū).

Every iterate's z is in the interior of K, so the Lagrange dual function
q(z) = c₀ − ½ (Aᵀz − g)ᵀH⁻¹(Aᵀz − g) − zᵀb bounds the optimum from below whatever the dual
residual (weak duality): the iteration stops on the exact gap f(x) − q(z).

Measured on the Allegro grasp of the benchmark (6 variables, four 3-D cones, 32 torque
rows): 10 iterations, about a third of the time of the barrier method of
:mod:`prehensile.numerics.barrier_kernel` (38 Newton steps, with the tangent predictor),
and gaps 10 times smaller (the primal barrier's duals λ = 1/(T·slack) lose digits near the
boundary; z here is an iterate of its own).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .cone_kernel import (
    cholesky_factor,
    cholesky_substitute,
    dual_value,
    margin,
    max_step,
    norm_tail,
    objective,
    rows,
)

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: The entries of ``params`` this kernel reads (indices into the vector of
#: :data:`prehensile.numerics.barrier_kernel.PARAMETERS`).
P_MAX_OUTER = 3
P_BOUNDARY = 6
P_GAP = 7
P_INITIAL_GAP = 9
P_CAPACITY = 10


@njit(cache=True, error_model="numpy")
def nt_scaling(s: F, z: F, starts: Ints, sizes: Ints, eta: F, wbar: F, lam: F) -> bool:
    """Nesterov–Todd scaling of each block: W = η (2 v vᵀ − J) (k ≥ 2), √(s/z) (k = 1).

    W z = W⁻¹ s = λ (stored). For a cone block, with s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz),
    γ = √((1 + z̄ᵀs̄)/2), w̄ = (s̄ + J z̄)/(2γ): v = (w̄ + e)/√(2(w̄_0 + 1)) (stored in
    ``wbar``), η = (sᵀJs / zᵀJz)^¼ (Vandenberghe, *The CVXOPT linear and quadratic cone
    program solvers*, §4). False if s or z left int K.
    """
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        if k == 1:
            if not (s[s0] > 0.0 and z[s0] > 0.0):
                return False
            eta[j] = math.sqrt(s[s0] / z[s0])
            lam[s0] = math.sqrt(s[s0] * z[s0])
            continue
        rs = norm_tail(s, s0, k)
        rz = norm_tail(z, s0, k)
        ns = (s[s0] - rs) * (s[s0] + rs)
        nz = (z[s0] - rz) * (z[s0] + rz)
        if not (ns > 0.0 and nz > 0.0 and s[s0] > 0.0 and z[s0] > 0.0):
            return False
        a, c = 1.0 / math.sqrt(ns), 1.0 / math.sqrt(nz)
        dot = s[s0] * z[s0] * a * c
        for i in range(1, k):
            dot += s[s0 + i] * z[s0 + i] * a * c
        gamma = math.sqrt(0.5 * (1.0 + dot))
        eta[j] = math.sqrt(math.sqrt(ns / nz))
        w0 = (s[s0] * a + z[s0] * c) / (2.0 * gamma)
        scale = 1.0 / math.sqrt(2.0 * (w0 + 1.0))
        wbar[s0] = (w0 + 1.0) * scale
        for i in range(1, k):
            wbar[s0 + i] = (s[s0 + i] * a - z[s0 + i] * c) / (2.0 * gamma) * scale
        wz = 0.0
        for i in range(k):
            wz += wbar[s0 + i] * z[s0 + i]
        lam[s0] = eta[j] * (2.0 * wbar[s0] * wz - z[s0])
        for i in range(1, k):
            lam[s0 + i] = eta[j] * (2.0 * wbar[s0 + i] * wz + z[s0 + i])
    return True


@njit(cache=True, error_model="numpy")
def _apply_w(v: F, starts: Ints, sizes: Ints, eta: F, wbar: F, inverse: bool, out: F) -> None:
    """Set out = W v, or W⁻¹ v = (2 J v vᵀJ − J) v / η (``wbar`` holds v)."""
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        if k == 1:
            out[s0] = v[s0] / eta[j] if inverse else v[s0] * eta[j]
            continue
        if inverse:
            dot = wbar[s0] * v[s0]
            for i in range(1, k):
                dot -= wbar[s0 + i] * v[s0 + i]
            out[s0] = (2.0 * wbar[s0] * dot - v[s0]) / eta[j]
            for i in range(1, k):
                out[s0 + i] = (-2.0 * wbar[s0 + i] * dot + v[s0 + i]) / eta[j]
        else:
            dot = 0.0
            for i in range(k):
                dot += wbar[s0 + i] * v[s0 + i]
            out[s0] = eta[j] * (2.0 * wbar[s0] * dot - v[s0])
            for i in range(1, k):
                out[s0 + i] = eta[j] * (2.0 * wbar[s0 + i] * dot + v[s0 + i])


@njit(cache=True, error_model="numpy")
def _inverse_w_rows(A: F, starts: Ints, sizes: Ints, eta: F, wbar: F, out: F) -> None:
    """Set out = W⁻¹ A, block by block of rows (the columns of :func:`_apply_w` at once)."""
    n = A.shape[1]
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        inv = 1.0 / eta[j]
        if k == 1:
            for c in range(n):
                out[s0, c] = A[s0, c] * inv
            continue
        for c in range(n):
            dot = wbar[s0] * A[s0, c]
            for i in range(1, k):
                dot -= wbar[s0 + i] * A[s0 + i, c]
            out[s0, c] = (2.0 * wbar[s0] * dot - A[s0, c]) * inv
            for i in range(1, k):
                out[s0 + i, c] = (-2.0 * wbar[s0 + i] * dot + A[s0 + i, c]) * inv


@njit(cache=True, error_model="numpy")
def _jordan_divide(lam: F, r: F, starts: Ints, sizes: Ints, out: F) -> None:
    """Set out = λ ⊘ r, the x with λ ∘ x = r (λ ∘ x = (λᵀx, λ_0 x̄ + x_0 λ̄) per cone block)."""
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        if k == 1:
            out[s0] = r[s0] / lam[s0]
            continue
        l0 = lam[s0]
        dot = 0.0
        nl = 0.0
        for i in range(1, k):
            dot += lam[s0 + i] * r[s0 + i]
            nl += lam[s0 + i] * lam[s0 + i]
        x0 = (l0 * r[s0] - dot) / ((l0 - math.sqrt(nl)) * (l0 + math.sqrt(nl)))
        out[s0] = x0
        for i in range(1, k):
            out[s0 + i] = (r[s0 + i] - x0 * lam[s0 + i]) / l0


@njit(cache=True, error_model="numpy")
def _jordan(u: F, v: F, starts: Ints, sizes: Ints, out: F) -> None:
    """Set out = u ∘ v."""
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        dot = 0.0
        for i in range(k):
            dot += u[s0 + i] * v[s0 + i]
        for i in range(1, k):
            out[s0 + i] = u[s0] * v[s0 + i] + v[s0] * u[s0 + i]
        out[s0] = dot


@njit(cache=True, error_model="numpy")
def _pd_direction(
    H: F, A: F, rx: F, rs: F, lam: F, starts: Ints, sizes: Ints, eta: F, wbar: F,
    chol: F, dx: F, ds: F, dz: F, t1: F, t2: F,
) -> None:  # fmt: skip
    """The primal-dual step for the complementarity right-hand side ``rs``.

    With ds = A dx (the primal stays feasible) and q = λ ⊘ rs:
    (H + AᵀW⁻²A) dx = −r_x + AᵀW⁻¹q (``chol`` holds that matrix's Cholesky factor),
    dz = W⁻¹(q − W⁻¹ A dx).
    """
    R, n = A.shape
    _jordan_divide(lam, rs, starts, sizes, t1)
    _apply_w(t1, starts, sizes, eta, wbar, True, t2)  # W⁻¹ q
    for c in range(n):
        acc = -rx[c]
        for r in range(R):
            acc += A[r, c] * t2[r]
        dx[c] = acc
    cholesky_substitute(chol, dx, dx)  # with the factor L (lower triangle of chol), in place
    for r in range(R):  # ds = A dx
        acc = 0.0
        for c in range(n):
            acc += A[r, c] * dx[c]
        ds[r] = acc
    _apply_w(ds, starts, sizes, eta, wbar, True, t2)  # W⁻¹ ds
    for r in range(R):
        t2[r] = t1[r] - t2[r]
    _apply_w(t2, starts, sizes, eta, wbar, True, dz)


@njit(cache=True, error_model="numpy")
def centred_dual(s: F, starts: Ints, sizes: Ints, mu0: float, z: F) -> None:
    """Set z = μ₀ s⁻¹, the Jordan inverse (J s / sᵀJs per cone block): s ∘ z = μ₀ e, centred."""
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        if k == 1:
            z[s0] = mu0 / s[s0]
            continue
        r = norm_tail(s, s0, k)
        det = (s[s0] - r) * (s[s0] + r)
        z[s0] = mu0 * s[s0] / det
        for i in range(1, k):
            z[s0 + i] = -mu0 * s[s0 + i] / det


@njit(cache=True, error_model="numpy")
def workspace(R: int, n: int, J: int) -> tuple[F, F, F, F, F]:
    """The scratch arrays of :func:`step` for R rows, n variables and J blocks."""
    return np.empty((11, R)), np.empty((5, n)), np.empty(J), np.empty((R, n)), np.empty((n, n))


@njit(cache=True, error_model="numpy")
def step(
    H: F, g: F, A: F, b: F, starts: Ints, sizes: Ints, x: F, z: F, s: F, params: F, rx: F,
    wr: F, wn: F, eta: F, WA: F, chol: F,
) -> bool:  # fmt: skip
    """One Mehrotra predictor-corrector iteration (module docstring), x, z and s in place.

    ``rx`` receives the dual residual H x + g − Aᵀz at the start of the iteration; the last
    five arguments are the scratch of :func:`workspace`. The step is halved while rounding
    leaves s = A x + b or z outside the interior of K. False when the iterate cannot be
    scaled, the system factored or the step kept inside (x, z unchanged).
    """
    R, n = A.shape
    J = starts.size
    lmb, wbar, rs, ds, dz, dsa, dza, t1, t2, t3, z0 = (
        wr[0], wr[1], wr[2], wr[3], wr[4], wr[5], wr[6], wr[7], wr[8], wr[9], wr[10],
    )  # fmt: skip
    dx, dxa, x0 = wn[0], wn[1], wn[2]
    if not nt_scaling(s, z, starts, sizes, eta, wbar, lmb):
        return False
    for c in range(n):
        acc = g[c]
        for e in range(n):
            acc += H[c, e] * x[e]
        for r in range(R):
            acc -= A[r, c] * z[r]
        rx[c] = acc
    # the matrix H + (W⁻¹A)ᵀ(W⁻¹A), W⁻¹A block by block
    _inverse_w_rows(A, starts, sizes, eta, wbar, WA)
    for c in range(n):
        for e in range(c + 1):
            acc = H[c, e]
            for r in range(R):
                acc += WA[r, c] * WA[r, e]
            chol[c, e] = acc
            chol[e, c] = acc
    if not cholesky_factor(chol):
        return False
    mu = 0.0
    for r in range(R):
        mu += s[r] * z[r]
    mu /= J
    # predictor: rs = −λ∘λ
    _jordan(lmb, lmb, starts, sizes, rs)
    for r in range(R):
        rs[r] = -rs[r]
    _pd_direction(H, A, rx, rs, lmb, starts, sizes, eta, wbar, chol, dxa, dsa, dza, t1, t2)
    alpha = min(1.0, max_step(s, dsa, starts, sizes), max_step(z, dza, starts, sizes))
    gap_a = 0.0
    for r in range(R):
        gap_a += (s[r] + alpha * dsa[r]) * (z[r] + alpha * dza[r])
    sigma = (max(gap_a, 0.0) / (mu * J)) ** 3
    # corrector: rs = −λ∘λ − (W⁻¹ds_a)∘(W dz_a) + σμe
    _apply_w(dsa, starts, sizes, eta, wbar, True, t1)
    _apply_w(dza, starts, sizes, eta, wbar, False, t2)
    _jordan(t1, t2, starts, sizes, t3)
    for r in range(R):
        rs[r] = rs[r] - t3[r]
    for j in range(J):
        rs[starts[j]] += sigma * mu
    _pd_direction(H, A, rx, rs, lmb, starts, sizes, eta, wbar, chol, dx, ds, dz, t1, t2)
    alpha = min(
        1.0,
        params[P_BOUNDARY] * min(max_step(s, ds, starts, sizes), max_step(z, dz, starts, sizes)),
    )
    x0[:] = x
    z0[:] = z
    for _ in range(30):  # s = A x + b recomputed: rounding may leave K near its boundary
        for c in range(n):
            x[c] = x0[c] + alpha * dx[c]
        for r in range(R):
            z[r] = z0[r] + alpha * dz[r]
        rows(A, b, x, s)
        if margin(s, starts, sizes) > 0.0 and margin(z, starts, sizes) > 0.0:
            return True
        alpha *= 0.5
    x[:] = x0
    z[:] = z0
    rows(A, b, x, s)
    return False


@njit(cache=True, error_model="numpy")
def relative_margin(s: F, starts: Ints, sizes: Ints) -> float:
    """margin(s) / max ``|s|`` (0 for s = 0)."""
    top = 0.0
    for r in range(s.size):
        top = max(top, abs(s[r]))
    return margin(s, starts, sizes) / top if top > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def minimise(
    H: F, g: F, c0: float, A: F, b: F, starts: Ints, sizes: Ints, x: F, params: F, lam: F,
    strict: float,
) -> tuple[int, int, float, float, float]:  # fmt: skip
    """Minimise ½xᵀHx + gᵀx + c₀ over A x + b ∈ K (H positive definite), primal-dual.

    From a strictly feasible x (s = A x + b kept exact) and z = μ₀ s⁻¹, iterations of
    :func:`step`. Every iterate's z is in the interior of K, so q(z)
    (:func:`~prehensile.numerics.cone_kernel.dual_value`) is a valid lower bound whatever
    the dual residual; as f − q(z) = sᵀz + ½ r_xᵀH⁻¹r_x ≥ sᵀz, it is computed once sᵀz is
    within the tolerance. Stops when f(x) − q(z) ≤ gap_rtol · ``|f|`` (code 1) or after
    4 · max_outer iterations (code 0, the best point). A point inside K by less than
    ``strict`` times its rows' largest entry is then moved toward the start (strictly
    inside), so that forces recomputed from it stay inside despite rounding; f and the gap
    are those of the point returned. Returns (code, iterations, f(x), gap, the margin of
    A x + b in K relative to its largest entry).
    """
    R, n = A.shape
    s = np.empty(R)
    z = np.empty(R)
    rx = np.empty(n)
    wr, wn, eta, WA, chol = workspace(R, n, starts.size)
    start = x.copy()
    best_x = x.copy()
    best_z = np.zeros(R)
    rows(A, b, x, s)
    f = objective(H, g, x) + c0
    centred_dual(s, starts, sizes, max(params[P_INITIAL_GAP] * abs(f) / starts.size, 1e-300), z)
    best = math.inf
    best_f = f
    iterations = 0
    for _ in range(4 * int(params[P_MAX_OUTER])):
        f = objective(H, g, x) + c0
        sz = 0.0
        for r in range(R):
            sz += s[r] * z[r]
        if sz <= params[P_GAP] * abs(f):
            gap = f - dual_value(H, g, c0, A, b, z)
            if gap < best:
                best, best_f = gap, f
                best_x[:] = x
                best_z[:] = z
            if best <= params[P_GAP] * abs(best_f):
                break
        iterations += 1
        if not step(H, g, A, b, starts, sizes, x, z, s, params, rx, wr, wn, eta, WA, chol):
            break
    if best == math.inf:  # never close: the last iterate, with its exact gap
        best_f = objective(H, g, x) + c0
        best = best_f - dual_value(H, g, c0, A, b, z)
        best_x[:] = x
        best_z[:] = z
    x[:] = best_x
    lam[:] = best_z
    code = 1 if best <= params[P_GAP] * abs(best_f) else 0
    rows(A, b, x, s)
    here = margin(s, starts, sizes)
    need = strict * max(np.abs(s).max(), 1e-300)
    if here < need:
        rows(A, b, start, s)
        there = margin(s, starts, sizes)
        if there > need:
            theta = min(1.0, (need - here) / (there - here))
            for c in range(n):
                x[c] = (1.0 - theta) * x[c] + theta * start[c]
            f_new = objective(H, g, x) + c0
            best += f_new - best_f  # q(z) unchanged
            best_f = f_new
        rows(A, b, x, s)
    return code, iterations, best_f, best, relative_margin(s, starts, sizes)
