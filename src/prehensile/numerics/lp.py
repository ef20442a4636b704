"""The result of a linear (or quadratic) program, shared by every LP solver of prehensile.

Both solvers in :mod:`prehensile.numerics` answer in these terms: ProxQP
(:mod:`prehensile.numerics.proxqp`, whose statuses map one to one onto :class:`LPStatus`) and
the exact basis solver (:mod:`prehensile.numerics.simplex`, whose answers callers certify and
report as an :class:`LPResult` of their own). Multiplier signs follow ProxQP's convention:
H x + g + A_eqᵀ y + Cᵀ z + z_bounds = 0, with z_i > 0 where the upper bound u_i is active
and z_i < 0 where the lower bound l_i is.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

#: A read-only empty vector: the ``y`` or ``z_bounds`` of an :class:`LPResult` whose problem
#: has no equalities or no variable bounds.
NO_MULTIPLIERS = np.zeros(0)
NO_MULTIPLIERS.flags.writeable = False


class LPStatus(enum.Enum):
    """Outcome of a solve, ProxQP's status mapped one to one, plus ``INACCURATE``."""

    SOLVED = "solved"
    """Converged, and the recomputed residuals and duality gap are within tolerance."""
    MAX_ITER_REACHED = "max_iter_reached"
    """The iteration (or pivot) cap was reached (ProxQP: also many infeasible problems)."""
    PRIMAL_INFEASIBLE = "primal_infeasible"
    """Infeasible (ProxQP's certificate is unreliable: pose feasible problems)."""
    DUAL_INFEASIBLE = "dual_infeasible"
    """The problem looks unbounded."""
    SOLVED_CLOSEST_PRIMAL_FEASIBLE = "solved_closest_primal_feasible"
    """Only with ProxQP's ``primal_infeasibility_solving``: x is the closest feasible point,
    not a solution."""
    NOT_RUN = "not_run"
    """The solver was not run (or refused its starting point)."""
    INACCURATE = "inaccurate"
    """The solver reported success but the residuals recomputed here exceed the tolerance."""


@dataclass(frozen=True)
class LPResult:
    """Solution of an LP or QP with residuals recomputed independently of the solver.

    Attributes:
        x: Primal solution (length n). Meaningful only when ``success``.
        status: :class:`LPStatus`; only ``SOLVED`` means x can be used.
        objective: ½ xᵀHx + gᵀx at x.
        primal_residual: Largest violation of A_eq x = b_eq, l ≤ Cx ≤ u, lb ≤ x ≤ ub.
        dual_residual: ‖Hx + g + A_eqᵀy + Cᵀz + z_bounds‖∞, plus any multiplier of the
            wrong sign (on an infinite bound).
        duality_gap: Σ |z_i| × (slack of the bound z_i acts on), the complementarity gap.
        iterations: The solver's iterations (ProxQP's outer ones, or simplex pivots).
        y: Equality multipliers (length of b_eq).
        z: Multipliers of the rows of C (ProxQP signs: > 0 upper active, < 0 lower active).
        z_bounds: Multipliers of the variable bounds lb ≤ x ≤ ub (0 where unbounded).
        solver_status: The solver's own status name, for messages.
    """

    x: NDArray[np.float64]
    status: LPStatus
    objective: float
    primal_residual: float
    dual_residual: float
    duality_gap: float
    iterations: int
    y: NDArray[np.float64] = field(repr=False)
    z: NDArray[np.float64] = field(repr=False)
    z_bounds: NDArray[np.float64] = field(repr=False)
    solver_status: str = ""

    @property
    def success(self) -> bool:
        """True when the status is ``SOLVED`` (converged and rechecked)."""
        return self.status is LPStatus.SOLVED
