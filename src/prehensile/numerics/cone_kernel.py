"""Second-order cone primitives for the compiled grip solvers (numba).

The grip problems of :mod:`prehensile.quality` (optimal grip, phase one, capacity) all take
one form, over x ∈ Rⁿ::

    minimise    ½ xᵀ H x + gᵀ x
    subject to  u = A x + b ∈ K = Q^{k_1} × … × Q^{k_J}

with Q¹ = [0, ∞) and, for k ≥ 2, the second-order cone Q^k = {u : u_0 ≥ ‖(u_1, …, u_{k−1})‖}.
The blocks are rows ``starts[j] … starts[j] + sizes[j] − 1`` of A and b. The cones are
self-dual; e, the unit of K, is 1 in every block's first row.

This module holds what the two solvers share: the logarithmic barrier
φ(u) = Σ_j −log u_0 (k = 1) or −log(u_0² − ‖ū‖²) (k ≥ 2), of degree ν = Σ_j (1 or 2), its
gradient and Hessian, the longest step inside K, the dual function and small dense solves.
The Hessian of the cone barrier is accumulated from its eigen-decomposition,

    ∇²φ(u) = 2/(u_0 + r)² d₊d₊ᵀ + 2/(u_0 − r)² d₋d₋ᵀ + 2/(u_0² − r²) P⊥,
    d± = (1, ±ū/r)/√2,  r = ‖ū‖,  P⊥ the projector onto {(0, v) : v ⊥ ū},

a sum of positive semi-definite terms, so that rounding cannot make it indefinite however
close u is to the boundary. The solvers are :mod:`prehensile.numerics.barrier_kernel`
(the barrier method: the phase one) and :mod:`prehensile.numerics.pd_kernel` (primal-dual:
the optimal grip; :mod:`prehensile.numerics.capacity_kernel`, the capacity, on its step);
:mod:`prehensile.numerics.rows_kernel` builds the rows.

numba caches each compiled function by the source of its own module: a change here does
not recompile the cached functions of the modules that call it (numba's documented
limitation). After editing this module, delete their ``*_kernel.*.nbi`` and ``.nbc`` files in
``numerics/__pycache__`` (a fresh install compiles everything anyway).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]


@njit(cache=True, error_model="numpy")
def rows(A: F, b: F, x: F, u: F) -> None:
    """Set u = A x + b."""
    R, n = A.shape
    for r in range(R):
        acc = b[r]
        for c in range(n):
            acc += A[r, c] * x[c]
        u[r] = acc


@njit(cache=True, error_model="numpy")
def degree(sizes: Ints) -> float:
    """ν, the barrier's degree: 1 per linear row, 2 per second-order cone."""
    nu = 0.0
    for k in sizes:
        nu += 1.0 if k == 1 else 2.0
    return nu


@njit(cache=True, error_model="numpy")
def norm_tail(u: F, s0: int, k: int) -> float:
    """‖(u_{s0+1}, …, u_{s0+k−1})‖, the norm of a block's tail ū."""
    q = 0.0
    for i in range(1, k):
        q += u[s0 + i] * u[s0 + i]
    return math.sqrt(q)


@njit(cache=True, error_model="numpy")
def barrier_value(u: F, starts: Ints, sizes: Ints) -> float:
    """φ(u), or +inf when u is not in the interior of K."""
    value = 0.0
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        u0 = u[s0]
        if not u0 > 0.0:
            return math.inf
        if k == 1:
            value -= math.log(u0)
            continue
        r = norm_tail(u, s0, k)
        if not u0 - r > 0.0:
            return math.inf
        value -= math.log(u0 - r) + math.log(u0 + r)
    return value


@njit(cache=True, error_model="numpy")
def margin(u: F, starts: Ints, sizes: Ints) -> float:
    """min_j of u_0 − ‖ū‖ over the blocks: the largest t with u − t e ∈ K (e the unit)."""
    out = math.inf
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        m = u[s0] - (norm_tail(u, s0, k) if k > 1 else 0.0)
        out = min(out, m)
    return out


@njit(cache=True, error_model="numpy")
def max_step(u: F, du: F, starts: Ints, sizes: Ints) -> float:
    """The largest α with u + α du in K (u in its interior); inf if the ray stays inside."""
    alpha = math.inf
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        u0, d0 = u[s0], du[s0]
        if d0 < 0.0:
            alpha = min(alpha, -u0 / d0)
        if k == 1:
            continue
        a = d0 * d0
        b2 = u0 * d0
        r2 = 0.0
        for i in range(1, k):
            a -= du[s0 + i] * du[s0 + i]
            b2 -= u[s0 + i] * du[s0 + i]
            r2 += u[s0 + i] * u[s0 + i]
        r = math.sqrt(r2)
        c = (u0 - r) * (u0 + r)
        # (u0 + α d0)² − ‖ū + α d̄‖² = a α² + 2 b2 α + c, c > 0: its smallest positive root
        if a == 0.0:
            if b2 < 0.0:
                alpha = min(alpha, -c / (2.0 * b2))
            continue
        disc = b2 * b2 - a * c
        if disc < 0.0:
            continue
        q = -(b2 + math.copysign(math.sqrt(disc), b2))
        for root in (q / a if q != 0.0 else math.inf, c / q if q != 0.0 else math.inf):
            if root > 0.0:
                alpha = min(alpha, root)
    return alpha


@njit(cache=True, error_model="numpy")
def accumulate(A: F, u: F, starts: Ints, sizes: Ints, grad: F, hess: F, m: F) -> None:
    """Add Aᵀ∇φ(u) to grad and Aᵀ∇²φ(u)A to hess (the module docstring's eigen-decomposition)."""
    n = A.shape[1]
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        u0 = u[s0]
        if k == 1:
            w = 1.0 / u0
            for c in range(n):
                grad[c] -= w * A[s0, c]
                for d in range(n):
                    hess[c, d] += w * w * A[s0, c] * A[s0, d]
            continue
        r = norm_tail(u, s0, k)
        lo, hi = u0 - r, u0 + r
        s = lo * hi
        # gradient −(2/s)(u0 a_0 − Σ ū_i a_i)
        for c in range(n):
            acc = u0 * A[s0, c]
            for i in range(1, k):
                acc -= u[s0 + i] * A[s0 + i, c]
            grad[c] -= 2.0 * acc / s
        if r == 0.0:
            w = 2.0 / (u0 * u0)  # ∇²φ = (2/u0²) I
            for i in range(k):
                for c in range(n):
                    for d in range(n):
                        hess[c, d] += w * A[s0 + i, c] * A[s0 + i, d]
            continue
        wp, wm, wperp = 2.0 / (hi * hi), 2.0 / (lo * lo), 2.0 / s
        for c in range(n):  # m = Σ û_i a_i
            acc = 0.0
            for i in range(1, k):
                acc += u[s0 + i] * A[s0 + i, c]
            m[c] = acc / r
        for c in range(n):
            pc = (A[s0, c] + m[c]) * 0.7071067811865476
            mc = (A[s0, c] - m[c]) * 0.7071067811865476
            for d in range(n):
                pd = (A[s0, d] + m[d]) * 0.7071067811865476
                md = (A[s0, d] - m[d]) * 0.7071067811865476
                tail = -m[c] * m[d]
                for i in range(1, k):
                    tail += A[s0 + i, c] * A[s0 + i, d]
                hess[c, d] += wp * pc * pd + wm * mc * md + wperp * tail


@njit(cache=True, error_model="numpy")
def duals(u: F, starts: Ints, sizes: Ints, T: float, lam: F) -> None:
    """λ = −∇φ(u)/T, in the interior of K: 1/(T u_0), or 2 (u_0, −ū)/(T (u_0² − ‖ū‖²))."""
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        if k == 1:
            lam[s0] = 1.0 / (T * u[s0])
            continue
        r = norm_tail(u, s0, k)
        w = 2.0 / (T * (u[s0] - r) * (u[s0] + r))
        lam[s0] = w * u[s0]
        for i in range(1, k):
            lam[s0 + i] = -w * u[s0 + i]


@njit(cache=True, error_model="numpy")
def corrected_duals(A: F, u: F, d: F, starts: Ints, sizes: Ints, T: float, lam: F, work: F) -> bool:
    """λ = −(∇φ(u) + ∇²φ(u) A d)/T: the duals of the point x + d, d the Newton step at x.

    From the Newton equation, Aᵀλ = H(x + d) + g up to the rounding of the step's solve:
    dual feasible to working precision, where −∇φ(u)/T (:func:`duals`) is off by the
    centring error and by the rounding of 1/slack near the boundary. ∇²φ v is
    c⊥ v + (c₊ − c⊥)(d₊ᵀv) d₊ + (c₋ − c⊥)(d₋ᵀv) d₋ (module docstring). Returns whether λ is
    in the interior of K (else λ is left as :func:`duals` gives it).
    """
    R = u.size
    rows(A, np.zeros(R), d, work)
    duals(u, starts, sizes, T, lam)
    for j in range(starts.size):
        s0, k = starts[j], sizes[j]
        u0 = u[s0]
        if k == 1:
            lam[s0] -= work[s0] / (u0 * u0 * T)
            continue
        r = norm_tail(u, s0, k)
        lo, hi = u0 - r, u0 + r
        cp, cm, cperp = 2.0 / (hi * hi), 2.0 / (lo * lo), 2.0 / (lo * hi)
        if r == 0.0:
            for i in range(k):
                lam[s0 + i] -= cp * work[s0 + i] / T
            continue
        tp = work[s0]
        tm = work[s0]
        for i in range(1, k):
            tp += u[s0 + i] / r * work[s0 + i]
            tm -= u[s0 + i] / r * work[s0 + i]
        tp *= 0.7071067811865476
        tm *= 0.7071067811865476
        lam[s0] -= (cperp * work[s0] + (cp - cperp) * tp * 0.7071067811865476
                    + (cm - cperp) * tm * 0.7071067811865476) / T  # fmt: skip
        for i in range(1, k):
            ui = u[s0 + i] / r * 0.7071067811865476
            lam[s0 + i] -= (cperp * work[s0 + i] + (cp - cperp) * tp * ui
                            - (cm - cperp) * tm * ui) / T  # fmt: skip
    if margin(lam, starts, sizes) > 0.0:
        return True
    duals(u, starts, sizes, T, lam)
    return False


@njit(cache=True, error_model="numpy")
def cholesky_solve(M: F, rhs: F, x: F) -> bool:
    """Solve x = M⁻¹ rhs for a symmetric positive-definite M (overwritten by its factor).

    A pivot that is not positive gets a ridge of 1e-14 times the largest diagonal entry
    (rounding of a nearly singular M); False when even that fails.
    """
    if not cholesky_factor(M):
        return False
    cholesky_substitute(M, rhs, x)
    return True


@njit(cache=True, error_model="numpy")
def cholesky_factor(M: F) -> bool:
    """M = L Lᵀ in place (lower triangle), with the pivot ridge of :func:`cholesky_solve`."""
    n = M.shape[0]
    top = 0.0
    for i in range(n):
        top = max(top, abs(M[i, i]))
    ridge = 1e-14 * top if top > 0.0 else 1e-300
    for i in range(n):
        for j in range(i + 1):
            acc = M[i, j]
            for c in range(j):
                acc -= M[i, c] * M[j, c]
            if i == j:
                if not acc > 0.0:
                    acc += ridge
                    if not acc > 0.0:
                        return False
                M[i, i] = math.sqrt(acc)
            else:
                M[i, j] = acc / M[j, j]
    return True


@njit(cache=True, error_model="numpy")
def cholesky_substitute(L: F, rhs: F, x: F) -> None:
    """Solve x = (L Lᵀ)⁻¹ rhs with the factor of :func:`cholesky_factor` (its lower triangle).

    Forward then back substitution; ``rhs`` may be ``x`` itself (solved in place).
    """
    n = L.shape[0]
    for i in range(n):
        acc = rhs[i]
        for c in range(i):
            acc -= L[i, c] * x[c]
        x[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for c in range(i + 1, n):
            acc -= L[c, i] * x[c]
        x[i] = acc / L[i, i]


@njit(cache=True, error_model="numpy")
def lu_solve(M: F, rhs: F, x: F) -> bool:
    """Solve x = M⁻¹ rhs by Gaussian elimination with partial pivoting (M and rhs overwritten).

    False when a pivot is zero (M singular).
    """
    n = M.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if M[p, k] == 0.0:
            return False
        if p != k:
            for c in range(n):
                M[k, c], M[p, c] = M[p, c], M[k, c]
            rhs[k], rhs[p] = rhs[p], rhs[k]
        for i in range(k + 1, n):
            f = M[i, k] / M[k, k]
            for c in range(k, n):
                M[i, c] -= f * M[k, c]
            rhs[i] -= f * rhs[k]
    for i in range(n - 1, -1, -1):
        acc = rhs[i]
        for c in range(i + 1, n):
            acc -= M[i, c] * x[c]
        x[i] = acc / M[i, i]
    return True


@njit(cache=True, error_model="numpy")
def objective(H: F, g: F, x: F) -> float:
    """½ xᵀH x + gᵀx (H symmetric: its upper triangle read)."""
    n = x.size
    value = 0.0
    for c in range(n):
        acc = 0.5 * H[c, c] * x[c]
        for d in range(c + 1, n):
            acc += H[c, d] * x[d]
        value += x[c] * (acc + g[c])
    return value


@njit(cache=True, error_model="numpy")
def dual_value(H: F, g: F, c0: float, A: F, b: F, lam: F) -> float:
    """q(λ) = c0 − ½ (Aᵀλ − g)ᵀ H⁻¹ (Aᵀλ − g) − λᵀb (−inf if H is not positive definite)."""
    R, n = A.shape
    rr = np.empty(n)
    z = np.empty(n)
    for e in range(n):
        acc = -g[e]
        for r in range(R):
            acc += A[r, e] * lam[r]
        rr[e] = acc
    if not cholesky_solve(H.copy(), rr.copy(), z):
        return -math.inf
    q = c0
    for e in range(n):
        q -= 0.5 * rr[e] * z[e]
    for r in range(R):
        q -= lam[r] * b[r]
    return q


#: The optimal grip starts from the least α of :func:`ray_start` whose margin is this
#: fraction of the ray's best: the least squeeze with room to spare, nearer the least effort
#: (two fewer interior-point iterations measured on the Allegro loads). The capacity starts
#: from the best margin itself (fraction 1: the most central start, fewer iterations there).
START_FRACTION = 0.2


@njit(cache=True, error_model="numpy")
def ray_start(
    A: F, b: F, d: F, starts: Ints, sizes: Ints, fraction: float
) -> tuple[float, float]:  # fmt: skip
    """A cheap start on the ray u(α) = α A d + b, α ≥ 0 (no solve): (α, margin at α).

    margin(u(α)) (:func:`margin`) is concave in α, so its maximum over the ray is found by a
    geometric scan of α = 2^k (k = −20 … 40, and α = 0) and a golden-section refinement of the
    best bracket; when that maximum is positive and ``fraction`` < 1, the α returned is the
    least one (by bisection) whose margin is still ``fraction`` of it (see
    :data:`START_FRACTION`).
    """
    R = b.size
    ad = np.empty(R)
    u = np.empty(R)
    rows(A, np.zeros(R), d, ad)

    def value(alpha: float) -> float:
        for r in range(R):
            u[r] = alpha * ad[r] + b[r]
        return margin(u, starts, sizes)

    best_a, best_m = 0.0, value(0.0)
    lo, hi = 0.0, 2.0**-20
    prev = 0.0
    for k in range(-20, 41):
        a = 2.0**k
        m = value(a)
        if m > best_m:
            best_a, best_m = a, m
            lo, hi = prev, 2.0 * a
        prev = a
    gr = 0.6180339887498949
    x1 = hi - gr * (hi - lo)
    x2 = lo + gr * (hi - lo)
    f1, f2 = value(x1), value(x2)
    for _ in range(40):
        if f1 < f2:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + gr * (hi - lo)
            f2 = value(x2)
        else:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - gr * (hi - lo)
            f1 = value(x1)
    for a, m in ((x1, f1), (x2, f2)):
        if m > best_m:
            best_a, best_m = a, m
    if best_m <= 0.0 or fraction >= 1.0:
        return best_a, best_m
    want = fraction * best_m
    if value(0.0) >= want:
        return 0.0, value(0.0)
    lo, hi = 0.0, best_a
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if value(mid) >= want:
            hi = mid
        else:
            lo = mid
    return hi, value(hi)
