"""The capacity's maximisation by the primal-dual method, compiled with numba.

For each of N load directions, the largest multiple s of the load a grip holds:
max s over (s, x) subject to s P_k + A x + b ∈ K (problem and cones as in
:mod:`prehensile.numerics.cone_kernel`), a linear objective iterated by the Mehrotra
predictor-corrector step of :mod:`prehensile.numerics.pd_kernel` from the strictly
feasible (0, x0). Used by :mod:`prehensile.quality.capacity`, whose certificates it feeds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .cone_kernel import margin, rows
from .pd_kernel import (
    P_CAPACITY,
    P_GAP,
    P_INITIAL_GAP,
    P_MAX_OUTER,
    centred_dual,
    relative_margin,
    step,
    workspace,
)

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]


@njit(cache=True, error_model="numpy")
def maximise_scale(
    P: F, A: F, b: F, starts: Ints, sizes: Ints, x0: F, caps: F, params: F, strict: float,
    s_out: F, x_out: F, lam_out: F, codes: Ints, margins: F,
) -> int:  # fmt: skip
    """For each row k of P (N x R): max s such that s P_k + A x + b ∈ K, from (0, x0).

    A linear objective (H = 0) in (s, x), iterated by :func:`step` from x0 (strictly feasible
    at s = 0) and z = μ₀ s⁻¹, with two bounding rows kept out of the dual the caller
    certifies: s ≤ caps[k, 0] and Σ_j u_0,j ≤ caps[k, 1] (every block's first row: a bound
    on every contact force); caps[k, 2] is the scale of s. Stops when sᵀz ≤ capacity_rtol/10 ·
    max(s, 1e-9 caps[k, 2]) and the dual residual ‖Aᵀz − g‖∞ ≤ 1e-4 gap_rtol (g = −e_s, so that
    making it exact moves z by next to nothing), or once that residual, rising again, shows
    that rounding spoils the iterates (the best one is returned, code 1): z then proves
    s* ≤ s + sᵀz up to that residual. A point inside K by less than ``strict`` times its
    rows' largest entry is moved toward the start (0, x0), so that forces recomputed from it
    stay strictly inside despite rounding. Per direction: s_out, x_out, the dual of the R
    rows (lam_out), codes (1 solved, 0 not), the final margin (:func:`relative_margin`).
    Returns the total iterations.
    """
    N, R = P.shape
    n = A.shape[1]
    M = n + 1
    A1 = np.zeros((R + 2, M))
    for r in range(R):
        for c in range(n):
            A1[r, c + 1] = A[r, c]
    A1[R, 0] = -1.0
    for j in range(starts.size):
        for c in range(n):
            A1[R + 1, c + 1] -= A[starts[j], c]
    starts1 = np.empty(starts.size + 2, dtype=np.int64)
    sizes1 = np.empty(sizes.size + 2, dtype=np.int64)
    starts1[:-2] = starts
    sizes1[:-2] = sizes
    starts1[-2] = R
    starts1[-1] = R + 1
    sizes1[-2] = 1
    sizes1[-1] = 1
    b1 = np.zeros(R + 2)
    for r in range(R):
        b1[r] = b[r]
    base = 0.0
    for j in range(starts.size):
        base -= b[starts[j]]
    H = np.zeros((M, M))
    g = np.zeros(M)
    g[0] = -1.0
    X = np.empty(M)
    u = np.empty(R + 2)
    z = np.empty(R + 2)
    best_X = np.empty(M)
    best_z = np.empty(R + 2)
    inner = np.empty(M)
    rx = np.empty(M)
    wr, wn, eta, WA, chol = workspace(R + 2, M, starts1.size)
    total = 0
    for k in range(N):
        for r in range(R):
            A1[r, 0] = P[k, r]
        A1[R + 1, 0] = 0.0
        for j in range(starts.size):
            A1[R + 1, 0] -= P[k, starts[j]]
        b1[R] = caps[k, 0]
        b1[R + 1] = caps[k, 1] + base
        X[0] = 0.0
        for c in range(n):
            X[c + 1] = x0[c]
        rows(A1, b1, X, u)
        scale = max(caps[k, 2], 1e-300)
        centred_dual(u, starts1, sizes1, params[P_INITIAL_GAP] * scale / starts1.size, z)
        codes[k] = 0
        best = math.inf
        best_X[:] = X
        best_z[:] = z
        for _ in range(4 * int(params[P_MAX_OUTER])):
            total += 1
            if not step(H, g, A1, b1, starts1, sizes1, X, z, u, params, rx, wr, wn, eta, WA, chol):
                break
            sz = 0.0
            for r in range(R + 2):
                sz += u[r] * z[r]
            if sz > 0.1 * params[P_CAPACITY] * max(X[0], 1e-9 * scale):
                continue
            res = 0.0  # ‖Aᵀz − g‖∞ at the new point
            for c in range(M):
                acc = g[c]
                for r in range(R + 2):
                    acc -= A1[r, c] * z[r]
                res = max(res, abs(acc))
            if res < best:
                best = res
                best_X[:] = X
                best_z[:] = z
                codes[k] = 1
            if res <= 1e-4 * params[P_GAP] or res > 3.0 * best:
                break  # exact enough, or rounding now spoils what was reached
        if codes[k] == 1:
            X[:] = best_X
            z[:] = best_z
        rows(A1, b1, X, u)
        here = margin(u, starts1, sizes1)
        need = strict * max(np.abs(u[:R]).max(), 1e-300)  # the problem's rows, not the caps
        if here < need:  # toward the start (0, x0), strictly inside, until inside by need
            inner[0] = 0.0
            inner[1:] = x0
            rows(A1, b1, inner, u)
            there = margin(u, starts1, sizes1)
            if there > need:
                theta = min(1.0, (need - here) / (there - here))
                for c in range(M):
                    X[c] = (1.0 - theta) * X[c] + theta * inner[c]
        s_out[k] = X[0]
        for c in range(n):
            x_out[k, c] = X[c + 1]
        for r in range(R):
            lam_out[k, r] = z[r]
        rows(A1, b1, X, u)
        margins[k] = relative_margin(u, starts1, sizes1)
    return total


@njit(cache=True, error_model="numpy")
def _margins(lam: F, axes: F, inv_weights: F, cstarts: Ints, csizes: Ints, mu: F, ray: Ints,
             out: F) -> None:  # fmt: skip
    """n̄ᵀλ_i − μ_i ‖D⁻¹(λ_i − n̄ n̄ᵀλ_i)‖ per contact of one dual λ (n̄ᵀλ_i for a ray)."""
    for i in range(cstarts.size):
        a, k = cstarts[i], csizes[i]
        ln = 0.0
        for j in range(a, a + k):
            ln += axes[j] * lam[j]
        if ray[i]:
            out[i] = ln
            continue
        tt = 0.0
        for j in range(a, a + k):
            t = (lam[j] - ln * axes[j]) * inv_weights[j]
            tt += t * t
        out[i] = ln - mu[i] * math.sqrt(tt)


@njit(cache=True, error_model="numpy")
def certify_many(
    lam: F, nu_plus: F, nu_minus: F, P1: F, E: F, J: F, limits: F, axes: F, inv_weights: F,
    cstarts: Ints, csizes: Ints, mu: F, ray: Ints, f_min: float,
    s_hi: F, residual: F, ok: NDArray[np.bool_],
) -> None:  # fmt: skip
    """N capacity duals made exact and bounded, in place (rows of lam, nu_plus, nu_minus).

    Per row, as :meth:`prehensile.quality.grip_problem.GripProblem.project_many` then
    :func:`prehensile.quality.capacity_certificates.capacity_bounds_many` compute it: λ −=
    E Eᵀv (v = λ − J(ν⁺ − ν⁻), E with orthonormal columns); each λ_i outside K_i* moved
    along n̄_i by its margin (1 + 1e-9) plus 1e-15 ``max |λ|``; then s_hi = (τmaxᵀ(ν⁺ + ν⁻)
    − f_min Σλᵀn̄) / (−vᵀp_w1) (+inf unless vᵀp_w1 < 0; the limits' term counted only when
    the dual is admissible, ``ok``), and residual ‖Eᵀv‖ / (‖λ‖ + ‖J‖_F ‖ν⁺ − ν⁻‖).
    ``limits`` holds τmax (inf: no limit, where ν± must be 0).
    """
    N, m = lam.shape
    h = E.shape[1]
    q = J.shape[1]
    J_norm = math.sqrt((J * J).sum())
    nu = np.empty(q)
    v = np.empty(m)
    r = np.empty(h)
    marg = np.empty(cstarts.size)
    for k in range(N):
        admissible = True
        limit_sum = 0.0
        nu_size = 0.0
        for j in range(q):
            nu[j] = nu_plus[k, j] - nu_minus[k, j]
            nu_size += nu[j] * nu[j]
            if nu_plus[k, j] < 0 or nu_minus[k, j] < 0:
                admissible = False
            if math.isfinite(limits[j]):
                limit_sum += (nu_plus[k, j] + nu_minus[k, j]) * limits[j]
            elif nu_plus[k, j] != 0 or nu_minus[k, j] != 0:
                admissible = False
        for _ in range(2):  # the projection, then v again for the bound
            for i in range(m):
                acc = lam[k, i]
                for j in range(q):
                    acc -= J[i, j] * nu[j]
                v[i] = acc
            for c in range(h):
                acc = 0.0
                for i in range(m):
                    acc += E[i, c] * v[i]
                r[c] = acc
            if _ == 0:
                for i in range(m):
                    acc = 0.0
                    for c in range(h):
                        acc += E[i, c] * r[c]
                    lam[k, i] -= acc
                _margins(lam[k], axes, inv_weights, cstarts, csizes, mu, ray, marg)
                size = 0.0
                for i in range(m):
                    size = max(size, abs(lam[k, i]))
                for b in range(cstarts.size):
                    if marg[b] < 0:
                        delta = -marg[b] * (1 + 1e-9) + 1e-15 * size
                        for i in range(cstarts[b], cstarts[b] + csizes[b]):
                            lam[k, i] += delta * axes[i]
        _margins(lam[k], axes, inv_weights, cstarts, csizes, mu, ray, marg)
        for b in range(cstarts.size):
            if marg[b] < 0:
                admissible = False
        a = 0.0
        normal = 0.0
        lam_size = 0.0
        for i in range(m):
            a += v[i] * P1[k, i]
            normal += lam[k, i] * axes[i]
            lam_size += lam[k, i] * lam[k, i]
        top = (limit_sum if admissible else 0.0) - f_min * normal
        s_hi[k] = top / -a if a < 0 else math.inf
        size = math.sqrt(lam_size) + J_norm * math.sqrt(nu_size)
        rr = 0.0
        for c in range(h):
            rr += r[c] * r[c]
        residual[k] = math.sqrt(rr) / size if size > 0 else math.inf
        ok[k] = admissible
