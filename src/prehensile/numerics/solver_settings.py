"""The settings of a ProxQP solve (:mod:`prehensile.numerics.proxqp`), one frozen object.

Plain data, checked on construction: the wrapper maps each field onto ProxQP's own settings,
and its residual recheck uses ``eps`` and ``residual_factor``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

#: ProxQP's absolute stopping tolerance (primal, dual and duality-gap residuals).
DEFAULT_EPS = 1e-9
#: ProxQP's outer-iteration cap.
DEFAULT_MAX_ITER = 10_000
#: A solution is accepted when every recomputed residual is below
#: ``RESIDUAL_FACTOR * eps * (1 + data scale)``; the slack covers ProxQP measuring its
#: residuals on its own (scaled) iterate.
RESIDUAL_FACTOR = 100.0


@dataclass(frozen=True)
class SolverSettings:
    """ProxQP settings used by :func:`solve_qp` and :class:`DenseSolver`.

    Attributes:
        eps: Absolute tolerance handed to ProxQP (``eps_abs`` and the duality-gap
            tolerance); ``eps_rel`` is 0.
        max_iter: Outer-iteration cap.
        check_duality_gap: Let ProxQP stop only once the duality gap is small too. Needed
            on LPs (see the module docstring); turn off only for strictly convex QPs.
        residual_factor: Acceptance slack of the residual recheck, see
            :data:`RESIDUAL_FACTOR`.
        preconditioner: Run ProxQP's Ruiz equilibration (slower on small, well-scaled
            problems; worth it on badly scaled ones).
        primal_dual_backend: Use the primal-dual LDLᵀ dense backend (fast on LPs with many
            inequalities); False lets ProxQP choose.
        regularization: ρ_H ≥ 0 added to H's diagonal (turns an LP into a strictly convex QP
            whose solution is the least-norm optimum when ρ_H → 0; 0 keeps the LP exact).
        infeasibility_tol: ProxQP's ``eps_primal_inf`` and ``eps_dual_inf``. The default 0
            switches its infeasibility tests off: at ProxQP's own default (1e-4) they
            declared about one in ten random feasible, bounded LPs PRIMAL_INFEASIBLE (and
            still 1 % at 1e-12). Infeasible problems then run to ``max_iter``.
        initial_mu_in: ProxQP's starting inequality penalty ``default_mu_in`` (None keeps
            ProxQP's 0.1). Smaller starts need fewer outer (μ-update) iterations on
            well-scaled LPs: 1e-3 saves about 40 % of them on the form-closure LPs.
        bcl_beta: ProxQP's ``beta_bcl`` in (0, 1), the exponent of its tolerance schedule
            between μ updates (None keeps ProxQP's 0.9); 0.5 saves about 6 % of the
            iterations on the form-closure LPs.
    """

    eps: float = DEFAULT_EPS
    max_iter: int = DEFAULT_MAX_ITER
    check_duality_gap: bool = True
    residual_factor: float = RESIDUAL_FACTOR
    preconditioner: bool = False
    primal_dual_backend: bool = True
    regularization: float = 0.0
    infeasibility_tol: float = 0.0
    initial_mu_in: float | None = None
    bcl_beta: float | None = None

    def __post_init__(self) -> None:
        if self.bcl_beta is not None and not (0 < self.bcl_beta < 1):
            raise InvalidInputError(f"SolverSettings.bcl_beta = {self.bcl_beta} must be in (0, 1)")
        if self.initial_mu_in is not None and not (
            np.isfinite(self.initial_mu_in) and self.initial_mu_in > 0
        ):
            raise InvalidInputError(
                f"SolverSettings.initial_mu_in = {self.initial_mu_in} must be finite and > 0"
            )
        if not (np.isfinite(self.eps) and self.eps > 0):
            raise InvalidInputError(f"SolverSettings.eps = {self.eps} must be finite and > 0")
        if self.max_iter < 1:
            raise InvalidInputError(f"SolverSettings.max_iter = {self.max_iter} must be >= 1")
        if not (np.isfinite(self.infeasibility_tol) and self.infeasibility_tol >= 0):
            raise InvalidInputError(
                f"SolverSettings.infeasibility_tol = {self.infeasibility_tol} must be >= 0"
            )
        if not (np.isfinite(self.regularization) and self.regularization >= 0):
            raise InvalidInputError(
                f"SolverSettings.regularization = {self.regularization} must be finite, >= 0"
            )
