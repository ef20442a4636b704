"""A primal-dual interior-point method for the optimal grip, compiled with numba.

minimise ½ xᵀHx + gᵀx + c₀ subject to s = A x + b ∈ K (H positive definite; problem and
primitives as in :mod:`prehensile.numerics.cone_kernel`), from a strictly feasible x: the
primal stays feasible (s = A x + b exactly), the dual z starts at μ₀ e and every iteration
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

from .cone_kernel import cholesky_factor, dual_value, margin, max_step, norm_tail, objective, rows

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: The entries of ``params`` this kernel reads (indices into the vector of
#: :data:`prehensile.numerics.barrier_kernel.PARAMETERS`).
P_MAX_OUTER = 3
P_BOUNDARY = 6
P_GAP = 7
P_INITIAL_GAP = 9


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
        eta[j] = (ns / nz) ** 0.25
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
    rhs = np.empty(n)
    for c in range(n):
        acc = -rx[c]
        for r in range(R):
            acc += A[r, c] * t2[r]
        rhs[c] = acc
    # solve with the factor L (lower triangle of chol)
    for i in range(n):
        acc = rhs[i]
        for c in range(i):
            acc -= chol[i, c] * dx[c]
        dx[i] = acc / chol[i, i]
    for i in range(n - 1, -1, -1):
        acc = dx[i]
        for c in range(i + 1, n):
            acc -= chol[c, i] * dx[c]
        dx[i] = acc / chol[i, i]
    rows(A, np.zeros(R), dx, ds)
    _apply_w(ds, starts, sizes, eta, wbar, True, t2)  # W⁻¹ ds
    for r in range(R):
        t2[r] = t1[r] - t2[r]
    _apply_w(t2, starts, sizes, eta, wbar, True, dz)


@njit(cache=True, error_model="numpy")
def minimise(
    H: F, g: F, c0: float, A: F, b: F, starts: Ints, sizes: Ints, x: F, params: F, lam: F,
) -> tuple[int, int, float, float]:  # fmt: skip
    """:func:`minimise` by a primal-dual interior-point method (Nesterov–Todd, Mehrotra).

    From a strictly feasible x (s = A x + b kept exact) and z = μ₀ e, each iteration solves
    the Newton system of Hx + g = Aᵀz, s = Ax + b, λ ∘ λ = σμe in the scaled variables
    λ = W z = W⁻¹ s (:func:`_nt_scaling`), with Mehrotra's predictor-corrector σ. Every
    iterate's z is in the interior of K, so q(z) is a valid lower bound whatever the dual
    residual: it stops when f(x) − q(z) ≤ gap_rtol · |f| (code 1) or after max_outer · 4
    iterations (code 0, the best point). Returns (code, iterations, f(x), gap).
    """
    R, n = A.shape
    J = starts.size
    s = np.empty(R)
    z = np.zeros(R)
    lmb = np.empty(R)
    eta = np.empty(J)
    wbar = np.empty(R)
    rx = np.empty(n)
    rs = np.empty(R)
    dx = np.empty(n)
    ds = np.empty(R)
    dz = np.empty(R)
    dxa = np.empty(n)
    dsa = np.empty(R)
    dza = np.empty(R)
    t1 = np.empty(R)
    t2 = np.empty(R)
    t3 = np.empty(R)
    WA = np.empty((R, n))
    chol = np.empty((n, n))
    best_x = x.copy()
    best_z = np.zeros(R)
    rows(A, b, x, s)
    f = objective(H, g, x) + c0
    # z = μ₀ e with μ₀ the scale of the objective per block
    mu0 = max(params[P_INITIAL_GAP] * abs(f) / J, 1e-300)
    for j in range(J):
        z[starts[j]] = mu0 / max(s[starts[j]], 1e-300)
    best = math.inf
    best_f = f
    iterations = 0
    for _ in range(4 * int(params[P_MAX_OUTER])):
        f = objective(H, g, x) + c0
        gap = f - dual_value(H, g, c0, A, b, z)
        if gap < best:
            best, best_f = gap, f
            best_x[:] = x
            best_z[:] = z
        if best <= params[P_GAP] * abs(best_f):
            break
        if not nt_scaling(s, z, starts, sizes, eta, wbar, lmb):
            break
        iterations += 1
        for c in range(n):
            acc = g[c]
            for e in range(n):
                acc += H[c, e] * x[e]
            for r in range(R):
                acc -= A[r, c] * z[r]
            rx[c] = acc
        # the matrix H + (W⁻¹A)ᵀ(W⁻¹A)
        for c in range(n):
            for r in range(R):
                t1[r] = A[r, c]
            _apply_w(t1, starts, sizes, eta, wbar, True, t2)
            for r in range(R):
                WA[r, c] = t2[r]
        for c in range(n):
            for e in range(c + 1):
                acc = H[c, e]
                for r in range(R):
                    acc += WA[r, c] * WA[r, e]
                chol[c, e] = acc
                chol[e, c] = acc
        if not cholesky_factor(chol):
            break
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
        alpha = min(1.0, params[P_BOUNDARY] * min(max_step(s, ds, starts, sizes),
                                                   max_step(z, dz, starts, sizes)))  # fmt: skip
        for c in range(n):
            x[c] += alpha * dx[c]
        for r in range(R):
            z[r] += alpha * dz[r]
        rows(A, b, x, s)
        if margin(s, starts, sizes) <= 0.0 or margin(z, starts, sizes) <= 0.0:
            break
    x[:] = best_x
    lam[:] = best_z
    return (1 if best <= params[P_GAP] * abs(best_f) else 0), iterations, best_f, best
