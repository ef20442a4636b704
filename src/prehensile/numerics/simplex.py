"""A small dense simplex for standard-form LPs with few rows and a good starting basis.

:func:`solve_standard_lp` is Dantzig's self-dual parametric method: on the form-closure LP
with 6 rows and 20 columns it needs about two pivots on average and less than half of
ProxQP's time. It rechecks nothing; its callers verify the basis they get (a weak-duality
bound, a certificate) and fall back to ProxQP (:mod:`prehensile.numerics.proxqp`) when it
fails. Its statuses are those of :class:`~prehensile.numerics.lp.LPStatus`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from .linalg import identity
from .lp import LPStatus

#: Tableau entries of magnitude at most ``PIVOT_TOL`` are not used as pivots in
#: :func:`solve_standard_lp`. Absolute: the tableau B⁻¹[A | b] does not change when the
#: rows of A and b are scaled.
PIVOT_TOL = 1e-11
#: :func:`solve_standard_lp` refuses a starting basis whose LU factors have pivots
#: smaller than ``BASIS_RCOND`` times the largest (singular to working precision).
BASIS_RCOND = 1e-10
#: Pivot cap of :func:`solve_standard_lp` (then ``MAX_ITER_REACHED``; cycling on a
#: degenerate problem ends there too).
MAX_PIVOTS = 64


@dataclass(frozen=True)
class BasisSolution:
    """Outcome of :func:`solve_standard_lp`: a basis and what it proves, not rechecked.

    Attributes:
        status: ``SOLVED`` (the basis looked optimal), ``PRIMAL_INFEASIBLE`` (see ``ray``),
            ``DUAL_INFEASIBLE`` (unbounded below), ``MAX_ITER_REACHED``, or ``NOT_RUN``
            (the starting basis was singular, see :data:`BASIS_RCOND`).
        basis: The m column indices of the final basis.
        x: For ``SOLVED``, the basic solution (length n, read from the tableau); zeros
            otherwise.
        reduced_costs: For ``SOLVED``, c − Aᵀv with v = B⁻ᵀc_B the dual solution (length
            n, read from the tableau: ≥ 0 at an optimum, 0 on the basis); zeros otherwise.
        ray: For ``PRIMAL_INFEASIBLE``, a Farkas vector y (length m, a row of B⁻¹) with
            yᵀA ≥ 0 and yᵀb < 0 as the tableau saw it; None otherwise.
        pivots: Number of pivots made.
    """

    status: LPStatus
    basis: NDArray[np.intp]
    x: NDArray[np.float64]
    reduced_costs: NDArray[np.float64]
    ray: NDArray[np.float64] | None
    pivots: int


def solve_standard_lp(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    c: NDArray[np.float64],
    basis: ArrayLike,
    *,
    max_pivots: int = MAX_PIVOTS,
    pivot_tol: float = PIVOT_TOL,
) -> BasisSolution:
    """Minimise cᵀx s.t. A x = b, x ≥ 0 by a dense simplex from a starting basis.

    For LPs with few rows (m ≤ 6, say) and a good guess of the optimal basis, where a
    handful of pivots on an (m + 2) x (n + m + 2) tableau costs less than one interior-point
    solve. The method is Dantzig's self-dual parametric simplex: b and the reduced costs
    are perturbed by μ·1 on the starting basis, which is optimal for μ large enough; each
    pivot (a primal one on a reduced cost, or a dual one on a basic value, whichever
    limits μ) lowers the smallest μ at which the basis stays optimal, until μ ≤ 0. No
    phase 1 is needed, from any non-singular starting basis.

    Nothing here is rechecked: x and the reduced costs are the tableau's (round-off
    accumulates over the pivots), for the caller to verify (x ≥ 0, A x = b, reduced costs
    ≥ 0, or a bound of its own), and a ``PRIMAL_INFEASIBLE`` answer comes with a Farkas
    ray to check.

    Args:
        A: m x n constraint matrix (float), n > m.
        b: Right-hand side (length m).
        c: Cost (length n).
        basis: m distinct column indices whose columns of A are independent.
        max_pivots: Pivot cap, see :data:`MAX_PIVOTS`.
        pivot_tol: Pivot and feasibility tolerance, see :data:`PIVOT_TOL`.

    Returns:
        The :class:`BasisSolution`.
    """
    m, n = A.shape
    S = np.array(basis, dtype=np.intp)
    # tableau rows 0..m−1: B⁻¹[A | b | B·1 | I] (the last block B⁻¹ itself, for a Farkas
    # ray); row m: reduced costs [c − c_Bᵀ B⁻¹A | −c_Bᵀ B⁻¹b | ·]; row m + 1: the cost
    # perturbation, 1 on the starting non-basic columns
    W = np.zeros((m + 2, n + 2 + m))
    W[:m, :n] = A
    W[:m, n] = b
    W[:m, n + 2 :] = identity(m)
    tol = pivot_tol
    lu, _, T, info = lapack.dgesv(A[:, S], W[:m])
    diag = np.abs(lu.diagonal())
    # singular to working precision: LU's pivots spread over more than 1/BASIS_RCOND
    if info != 0 or not float(diag.min()) > BASIS_RCOND * float(diag.max()):
        return BasisSolution(LPStatus.NOT_RUN, S, np.zeros(n), np.zeros(n), None, 0)
    W[:m] = T
    W[:m, n + 1] = 1.0
    W[m, :n] = c
    W[m] -= c[S] @ W[:m]
    W[m + 1, :n] = 1.0
    W[m + 1, S] = 0.0
    status = LPStatus.MAX_ITER_REACHED
    ray = None
    pivots = 0
    rows = range(m)
    cols = range(n)
    # the ratio tests run on Python floats: for these few rows and columns a loop is
    # cheaper than a dozen numpy calls on tiny arrays
    while True:
        b_now = W[:m, n].tolist()
        b_pert = W[:m, n + 1].tolist()
        r_now = W[m, :n].tolist()
        r_pert = W[m + 1, :n].tolist()
        # μ at which the basis stops being optimal: the larger of the two, primal
        # feasibility (b + μβ ≥ 0) and dual feasibility (r + μγ ≥ 0)
        mu_b, p = _critical_mu(b_now, b_pert, tol)
        mu_r, q = _critical_mu(r_now, r_pert, tol)
        if mu_b <= 0.0 and mu_r <= 0.0:
            status = LPStatus.SOLVED
            break
        if pivots >= max_pivots:
            break
        if mu_b >= mu_r:
            # dual pivot: basic variable p leaves; entering column by the dual ratio test
            # (the smallest (r_j + μγ_j)/(−W_pj) over W_pj < 0)
            row = W[p, :n].tolist()
            best = -math.inf
            q = -1
            for j in cols:
                if row[j] < -tol:
                    ratio = (r_now[j] + mu_b * r_pert[j]) / row[j]
                    if ratio > best:
                        best, q = ratio, j
            if q < 0:
                # row p reads (B⁻¹A)_p ≥ 0 with (B⁻¹b)_p < 0: infeasible (Farkas)
                status = LPStatus.PRIMAL_INFEASIBLE
                ray = W[p, n + 2 :].copy()  # row p of B⁻¹: yᵀA = (B⁻¹A)_p, yᵀb = (B⁻¹b)_p
                break
        else:
            # primal pivot: column q enters; leaving row by the primal ratio test
            col = W[:m, q].tolist()
            best = math.inf
            p = -1
            for i in rows:
                if col[i] > tol:
                    ratio = (b_now[i] + mu_r * b_pert[i]) / col[i]
                    if ratio < best:
                        best, p = ratio, i
            if p < 0:
                status = LPStatus.DUAL_INFEASIBLE
                break
        pivot = W[p] / W[p, q]
        W -= W[:, q, None] * pivot
        W[p] = pivot
        S[p] = q
        pivots += 1
    x = np.zeros(n)
    if status is LPStatus.SOLVED:
        x[S] = W[:m, n]
        return BasisSolution(status, S, x, W[m, :n].copy(), None, pivots)
    return BasisSolution(status, S, x, np.zeros(n), ray, pivots)


def _critical_mu(now: list[float], pert: list[float], tol: float) -> tuple[float, int]:
    """The smallest μ ≥ 0 with now + μ·pert ≥ 0 on every entry of pert > tol, and its entry.

    max of −now_i/pert_i over the pert_i > tol, clipped at 0 from below (which is all the
    test μ ≤ 0 needs), with the first entry reaching it (0 if none does). On Python
    floats: for these few entries a loop is cheaper than numpy calls on tiny arrays.
    """
    mu = 0.0
    at = 0
    for i in range(len(pert)):
        if pert[i] > tol:
            ratio = -now[i] / pert[i]
            if ratio > mu:
                mu, at = ratio, i
    return mu, at
