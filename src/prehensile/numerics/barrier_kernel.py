"""The barrier method on second-order cones, compiled with numba: the phase one.

Problems and primitives as in :mod:`prehensile.numerics.cone_kernel`. For a weight T > 0
the centring problem min T f(x) + φ(Ax + b) is solved by damped Newton steps (the step kept
strictly inside K, then an Armijo backtracking); at its minimiser x(T) the vectors
λ = −∇φ(u)/T lie in the interior of K, satisfy Aᵀλ = H x + g and give the duality gap
λᵀu = ν/T. T grows by ``barrier_factor`` until the problem's own stopping rule holds
(Boyd and Vandenberghe, *Convex Optimization*, §11.3). The duals returned are the
Newton-corrected ones (:func:`~prehensile.numerics.cone_kernel.corrected_duals`).

The entry point, :func:`phase_one`, decides whether A x + b ∈ int K has a solution, from
any start: a strictly feasible point, or the dual that the caller turns into a Farkas
certificate. (The optimal grip and the capacity, which start from such a point, are the
primal-dual method's: :mod:`prehensile.numerics.pd_kernel`, measured about three times
faster than this barrier method on them.)

The tuning constants arrive in ``params``, ordered by :data:`PARAMETERS`; their names and
defaults are those of :class:`prehensile.quality.grip_settings.GripSettings`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .cone_kernel import (
    accumulate,
    barrier_value,
    cholesky_solve,
    corrected_duals,
    degree,
    lu_solve,
    margin,
    max_step,
    objective,
    rows,
)

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: The entries of ``params``, in order (documented with their defaults in ``GripSettings``).
PARAMETERS = (
    "barrier_factor",
    "centring_tol",
    "max_newton",
    "max_outer",
    "armijo",
    "backtrack",
    "boundary_fraction",
    "gap_rtol",
    "margin_tol",
    "initial_gap",
    "capacity_rtol",
)
P_FACTOR = 0
P_CENTRING = 1
P_MAX_NEWTON = 2
P_MAX_OUTER = 3
P_ARMIJO = 4
P_BACKTRACK = 5
P_BOUNDARY = 6
P_GAP = 7
P_MARGIN = 8
P_INITIAL_GAP = 9


@njit(cache=True, error_model="numpy")
def centre(
    H: F, g: F, A: F, b: F, starts: Ints, sizes: Ints, aeq: F, x: F, T: float,
    params: F, stop_index: int, stop_level: float, d: F,
) -> tuple[int, int]:  # fmt: skip
    """Minimise T f(x) + φ(Ax + b) from a strictly feasible x (in place), by damped Newton.

    With ``aeq`` nonzero the steps keep aeqᵀx fixed (one linear equality; the Newton step
    from the KKT system). A Newton decrement below 1/4 takes the full step, which stays
    inside K (the function is self-concordant); larger ones a step kept inside K and
    backtracked until the Armijo decrease (with a rounding slack of 1e-13 ``|F|``). Returns
    (code, Newton steps): code 1 centred (half the squared decrement below
    ``centring_tol``, or below 1e-6 and no longer shrinking fourfold a step: rounding
    level), 2 stopped because x[stop_index] > stop_level
    (``stop_index`` ≥ 0), 0 out of steps or no descent. With code 1, ``d`` holds the last
    Newton step, not taken (see :func:`corrected_duals`).
    """
    R, n = A.shape
    u = np.empty(R)
    ud = np.empty(R)
    ut = np.empty(R)
    zero_b = np.zeros(R)
    grad = np.empty(n)
    hess = np.empty((n, n))
    kkt = np.empty((n + 1, n + 1))
    rhs = np.empty(n + 1)
    sol = np.empty(n + 1)
    m = np.empty(n)
    trial = np.empty(n)
    equality = False
    for c in range(n):
        if aeq[c] != 0.0:
            equality = True
    steps = 0
    previous = math.inf
    rows(A, b, x, u)
    value = T * objective(H, g, x) + barrier_value(u, starts, sizes)
    while steps < int(params[P_MAX_NEWTON]):
        for c in range(n):
            acc = 0.0
            for e in range(n):
                acc += H[c, e] * x[e]
            grad[c] = T * (acc + g[c])
            for e in range(n):
                hess[c, e] = T * H[c, e]
        accumulate(A, u, starts, sizes, grad, hess, m)
        if equality:
            for c in range(n):
                for e in range(n):
                    kkt[c, e] = hess[c, e]
                kkt[c, n] = aeq[c]
                kkt[n, c] = aeq[c]
                rhs[c] = -grad[c]
            kkt[n, n] = 0.0
            rhs[n] = 0.0
            if not lu_solve(kkt, rhs, sol):
                d[:] = 0.0
                return 0, steps
            for c in range(n):
                d[c] = sol[c]
        else:
            for c in range(n):
                trial[c] = -grad[c]
            if not cholesky_solve(hess, trial, d):
                d[:] = 0.0
                return 0, steps
        decrement = 0.0
        for c in range(n):
            decrement -= grad[c] * d[c]
        if 0.5 * decrement <= params[P_CENTRING]:
            return 1, steps
        if decrement < 1e-6 and decrement > 0.25 * previous:
            return 1, steps  # no longer quadratic: rounding level
        previous = decrement
        rows(A, zero_b, d, ud)
        full = decrement < 0.0625
        alpha = 1.0 if full else min(1.0, params[P_BOUNDARY] * max_step(u, ud, starts, sizes))
        slack = 1e-13 * abs(value)
        accepted = False
        new = value
        for _ in range(60):
            for c in range(n):
                trial[c] = x[c] + alpha * d[c]
            for r in range(R):
                ut[r] = u[r] + alpha * ud[r]
            new = T * objective(H, g, trial) + barrier_value(ut, starts, sizes)
            if new <= value - params[P_ARMIJO] * alpha * decrement + slack or (
                full and new < math.inf
            ):
                accepted = True
                break
            alpha *= params[P_BACKTRACK]
            full = False
        steps += 1
        if not accepted:
            d[:] = 0.0
            return 0, steps
        for c in range(n):
            x[c] = trial[c]
        rows(A, b, x, u)
        value = T * objective(H, g, x) + barrier_value(u, starts, sizes)
        if stop_index >= 0 and x[stop_index] > stop_level:
            d[:] = 0.0
            return 2, steps
    d[:] = 0.0
    return 0, steps


@njit(cache=True, error_model="numpy")
def phase_one(
    A: F, b: F, starts: Ints, sizes: Ints, x0: F, params: F, x_out: F, lam: F,
) -> tuple[int, float, float, int]:  # fmt: skip
    """Whether A x + b ∈ int K has a solution: the homogeneous margin problem.

    Over X = (x, σ, t): maximise t subject to A x + σ b − t e ∈ K, σ − t ≥ 0 and the
    normalisation aᵀ(x, σ) = eᵀ(A x + σ b) + σ = 1 (e the unit of K: 1 in every block's first
    row). The feasible set with t ≥ c is bounded, so the central path exists. t > 0 makes
    x/σ strictly feasible (A x/σ + b ∈ t/σ e + K); the optimum t* ≤ 0 when none is.

    Returns (code, t, upper bound on t* from the barrier's gap ν/T, Newton steps): code 1
    with x_out = x/σ strictly feasible, code 2 (t* < −margin_tol) or 3 (``|t*|`` ≤ margin_tol)
    with λ (R + 1 entries, in int K) the barrier's dual of the first block and, last, ρ of
    the row σ − t ≥ 0, which the caller turns into a Farkas certificate: at the optimum
    Aᵀ(λ − θe) = 0 and bᵀλ + ρ = θ(eᵀb + 1), θ the normalisation's multiplier; 0 if neither
    was reached.
    """
    R, n = A.shape
    N = n + 2
    A1 = np.zeros((R + 1, N))
    for r in range(R):
        for c in range(n):
            A1[r, c] = A[r, c]
        A1[r, n] = b[r]
    for j in range(starts.size):
        A1[starts[j], n + 1] = -1.0
    A1[R, n] = 1.0
    A1[R, n + 1] = -1.0
    starts1 = np.empty(starts.size + 1, dtype=np.int64)
    sizes1 = np.empty(sizes.size + 1, dtype=np.int64)
    starts1[:-1] = starts
    sizes1[:-1] = sizes
    starts1[-1] = R
    sizes1[-1] = 1
    aeq = np.zeros(N)
    for j in range(starts.size):
        for c in range(n + 1):
            aeq[c] += A1[starts[j], c]
    aeq[n] += 1.0
    X = np.zeros(N)
    v = aeq[n]
    for c in range(n):
        v += aeq[c] * x0[c]
    if v > 1e-12 * (1.0 + abs(aeq[n])):
        for c in range(n):
            X[c] = x0[c] / v
        X[n] = 1.0 / v
    else:
        norm2 = 0.0
        for c in range(n + 1):
            norm2 += aeq[c] * aeq[c]
        if norm2 == 0.0:
            # aᵀ = 0: Aᵀe = 0 and eᵀb = −1, λ = e is a Farkas certificate as it stands
            for r in range(R + 1):
                lam[r] = 0.0
            for j in range(starts.size):
                lam[starts[j]] = 1.0
            return 2, -math.inf, -math.inf, 0
        for c in range(n + 1):
            X[c] = aeq[c] / norm2
    u = np.empty(R + 1)
    zero_b = np.zeros(R + 1)
    X[n + 1] = 0.0
    rows(A1, zero_b, X, u)
    m0 = min(float(margin(u[:R], starts, sizes)), float(X[n]))
    X[n + 1] = m0 - 1.0
    H = np.zeros((N, N))
    g = np.zeros(N)
    g[n + 1] = -1.0
    nu = degree(sizes1)
    T = nu / max(params[P_INITIAL_GAP] * (abs(X[n + 1]) + 1.0), 1e-300)
    steps = 0
    lam1 = np.empty(R + 1)
    dX = np.empty(N)
    work = np.empty(R + 1)
    tol = params[P_MARGIN]
    for _ in range(int(params[P_MAX_OUTER])):
        code, k = centre(H, g, A1, zero_b, starts1, sizes1, aeq, X, T, params, n + 1, 0.0, dX)
        steps += k
        t = X[n + 1]
        if code == 2 or t > 0.0:
            for c in range(n):
                x_out[c] = X[c] / X[n]
            return 1, t, math.inf, steps
        upper = t + nu / T
        if code == 1 and (upper < -tol or (t > -tol and upper <= tol)):
            rows(A1, zero_b, X, u)
            corrected_duals(A1, u, dX, starts1, sizes1, T, lam1, work)
            for r in range(R + 1):
                lam[r] = lam1[r]
            return (2 if upper < -tol else 3), t, upper, steps
        T *= params[P_FACTOR]
    return 0, X[n + 1], math.inf, steps


@njit(cache=True, error_model="numpy")
def phase_one_many(
    A: F, B: F, starts: Ints, sizes: Ints, params: F, codes: Ints, x_out: F, lam: F,
) -> int:  # fmt: skip
    """:func:`phase_one` from x0 = 0 for each row b of B (N x R), in one call.

    Per row k: codes[k], x_out[k] (meaningful for code 1) and lam[k] (R + 1 entries,
    meaningful for codes 2 and 3), as :func:`phase_one` returns them. Returns the total
    Newton steps.
    """
    N = B.shape[0]
    x0 = np.zeros(A.shape[1])
    x = np.empty(A.shape[1])
    lam1 = np.empty(B.shape[1] + 1)
    total = 0
    for k in range(N):
        code, _, _, steps = phase_one(A, B[k], starts, sizes, x0, params, x, lam1)
        codes[k] = code
        x_out[k] = x
        lam[k] = lam1
        total += steps
    return total
