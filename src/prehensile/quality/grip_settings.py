"""The settings of the optimal grip and of the load capacity: one frozen object, checked.

Every limit and tolerance of :mod:`prehensile.quality.grip` and
:mod:`prehensile.quality.capacity` is a field of :class:`GripSettings`, named once with its
default; the compiled interior-point kernels (:mod:`prehensile.numerics.barrier_kernel`,
:mod:`prehensile.numerics.pd_kernel`) read its fields through
:meth:`GripSettings.kernel_params`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..numerics.validation import (
    MAX_COUNT,
    MAX_FORCE,
    MIN_FORCE,
    is_real_number,
    require_range,
    summary,
)

WarmStart = Literal["pyramid", "phase_one"]

#: The least normal force every contact of a grip presses with (N): a grip is *strictly*
#: inside the friction cones, p_i − f_min n̄_i in the exact cone, so that no contact is on
#: the verge of slipping or of letting go. The analogue of the paper's f_min of Eq. (13)
#: (0.1 N in Example 6, the default of :func:`prehensile.quality_index`).
DEFAULT_MIN_NORMAL_FORCE = 0.1


@dataclass(frozen=True)
class GripSettings:
    """Limits and tolerances of :func:`~prehensile.optimal_grip` and of the capacity.

    Attributes:
        min_normal_force: f_min (N), see :data:`DEFAULT_MIN_NORMAL_FORCE`.
        torque_force_weight: ρ of the torque effort ½‖Jᵀp‖² + ½ ρ ‖J‖_F² ‖p‖²: the tiny
            force term that makes the effort strictly convex in y whatever J (a hand whose
            JᵀE is nearly singular), negligible against the torques (its share of the
            optimum is about ρ).
        pyramid_edges: Edges of the inscribed pyramids of the QP stage (and of
            ``method="pyramid"``).
        pyramid_margin: The QP stage's warm start keeps this relative margin inside the
            pyramids, f_min and the torque limits, so that its optimum is strictly inside
            the exact constraints (the interior-point stage needs such a start).
        penalty: The QP stage is made always feasible by one slack ξ ≥ 0 on its rows (all
            of unit norm), priced ``penalty`` times the largest ``|entry|`` of the objective's
            gradient at y = 0 plus the largest of H: ξ = 0 whenever the pyramid problem is
            feasible and this exceeds its multipliers; otherwise the QP's point only
            warm-starts the exact phase one.
        warm_start: ``"phase_one"``: the exact stage starts from the squeeze along the
            normals, else the compiled phase one (measured the faster, see
            :mod:`prehensile.quality.grip`), or ``"pyramid"``: from the optimum of the QP on
            inscribed pyramids (ProxQP) when it is strictly feasible.
        gap_rtol: The optimal grip stops when its duality gap (checked by the certificate:
            objective minus the dual function at the dual point) is below this fraction of
            the objective.
        capacity_rtol: The capacity stops when its upper bound s_hi (a dual certificate)
            and its lower bound s_lo (a grip held at s_lo w) are within this fraction of
            s_hi.
        margin_tol: The phase one's margin t* (normalised: eᵀu + σ = 1) is taken as 0
            within this tolerance: the load is then ``"marginal"``.
        force_cap: The capacity's maximisation bounds the sum of the cone blocks' first
            coordinates by this factor times their value at its start plus the largest
            scale's share (a bound kept out of its certificate).
        barrier_factor: The barrier weight T grows by this factor per outer iteration.
        centring_tol: Newton's centring stops when half the squared Newton decrement is
            below this (the decrement is invariant under affine changes of variables).
        max_newton: Newton steps allowed per centring.
        max_outer: Outer (barrier weight) iterations allowed.
        armijo: Armijo sufficient-decrease fraction of the damped Newton steps.
        backtrack: Step shrink factor of the line search.
        boundary_fraction: A damped step goes at most this fraction of the way to the
            boundary of the cones.
        initial_gap: The first barrier weight is ν / (initial_gap · scale), scale the
            objective's value (grip) or the capacity's upper bound (capacity).
    """

    min_normal_force: float = DEFAULT_MIN_NORMAL_FORCE
    torque_force_weight: float = 1e-6
    pyramid_edges: int = 8
    pyramid_margin: float = 1e-3
    penalty: float = 1e3
    warm_start: WarmStart = "phase_one"
    gap_rtol: float = 1e-8
    capacity_rtol: float = 1e-6
    margin_tol: float = 1e-9
    force_cap: float = 1e3
    barrier_factor: float = 100.0
    centring_tol: float = 1e-14
    max_newton: int = 100
    max_outer: int = 40
    armijo: float = 0.01
    backtrack: float = 0.5
    boundary_fraction: float = 0.99
    initial_gap: float = 1.0

    def __post_init__(self) -> None:
        if self.warm_start not in ("pyramid", "phase_one"):
            raise InvalidInputError(
                f'warm_start = {self.warm_start!r} must be "pyramid" or "phase_one"'
            )
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if name != "warm_start" and not (
                is_real_number(value) and math.isfinite(value) and abs(value) <= MAX_FORCE
            ):
                raise InvalidInputError(
                    f"GripSettings.{name} = {summary(value)} must be a finite number"
                )
        require_range(float(self.min_normal_force), "min_normal_force", MIN_FORCE, MAX_FORCE)
        positive = (
            "min_normal_force", "gap_rtol", "capacity_rtol", "margin_tol", "force_cap",
            "centring_tol", "initial_gap", "penalty",
        )  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"GripSettings.{name} = {getattr(self, name)} must be > 0")
        for name in ("torque_force_weight", "pyramid_margin"):
            if not 0 <= getattr(self, name) < 1:
                raise InvalidInputError(f"GripSettings.{name} must be in [0, 1)")
        for name in ("armijo", "backtrack", "boundary_fraction"):
            if not 0 < getattr(self, name) < 1:
                raise InvalidInputError(f"GripSettings.{name} must be in (0, 1)")
        if not self.barrier_factor > 1:
            raise InvalidInputError("GripSettings.barrier_factor must be > 1")
        for name, low in (("pyramid_edges", 3), ("max_newton", 1), ("max_outer", 1)):
            value = getattr(self, name)
            if int(value) != value or not low <= value <= MAX_COUNT:
                raise InvalidInputError(
                    f"GripSettings.{name} = {value} must be an integer >= {low}"
                )

    def kernel_params(self, order: tuple[str, ...]) -> NDArray[np.float64]:
        """The kernel's parameter vector, its entries named by ``order``."""
        return np.array([float(getattr(self, name)) for name in order])


#: The defaults.
DEFAULT_GRIP_SETTINGS = GripSettings()
