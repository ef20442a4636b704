"""A small dense simplex for standard-form LPs with few rows and a good starting basis.

:func:`solve_standard_lp` is Dantzig's self-dual parametric method: on the form-closure LP
with 6 rows and 20 columns it needs about two pivots on average and less than half of
ProxQP's time. The tableau is set up here (one LAPACK solve) and pivoted by the compiled
loop of :mod:`prehensile.numerics.simplex_kernel`. It rechecks nothing; its callers verify
the basis they get (a weak-duality bound, a certificate) and fall back to ProxQP
(:mod:`prehensile.numerics.proxqp`) when it fails. Its statuses are those of
:class:`~prehensile.numerics.lp.LPStatus`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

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
#: The statuses by the codes of :func:`prehensile.numerics.simplex_kernel.pivots`.
_STATUSES = (
    LPStatus.SOLVED,
    LPStatus.MAX_ITER_REACHED,
    LPStatus.PRIMAL_INFEASIBLE,
    LPStatus.DUAL_INFEASIBLE,
)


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
    code, farkas, pivots = _kernel().pivots(W, S, m, n, float(pivot_tol), int(max_pivots))
    status = _STATUSES[code]
    ray = None
    if status is LPStatus.PRIMAL_INFEASIBLE:
        # row p of B⁻¹: yᵀA = (B⁻¹A)_p, yᵀb = (B⁻¹b)_p
        ray = W[farkas, n + 2 :].copy()
    x = np.zeros(n)
    if status is LPStatus.SOLVED:
        x[S] = W[:m, n]
        return BasisSolution(status, S, x, W[m, :n].copy(), None, pivots)
    return BasisSolution(status, S, x, np.zeros(n), ray, pivots)


@functools.lru_cache(maxsize=1)
def _kernel() -> Any:
    """The compiled pivots (:mod:`prehensile.numerics.simplex_kernel`), imported on first use."""
    from . import simplex_kernel

    return simplex_kernel
