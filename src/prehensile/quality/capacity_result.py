"""The result of :func:`~prehensile.load_capacity`: each direction's bounds and certificates.

Its :meth:`CapacityResult.check` re-verifies every direction from the grasp's matrices alone
(:mod:`prehensile.quality.grip_certificates`): a grip held at the lower bound, a dual
bounding s from above, a recession direction, a Farkas certificate or a motion outside R(G).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..numerics.jsonable import jsonable
from ..results import CertificateCheck
from .capacity_certificates import capacity_bound, check_recession
from .grip_certificates import (
    CHECK_RTOL,
    DUAL_RTOL,
    check_farkas,
    check_grip,
    check_outside_range,
    particular_residual,
)
from .grip_problem import GripProblem
from .grip_settings import DEFAULT_GRIP_SETTINGS

FloatArray = NDArray[np.float64]
CapacityStatus = Literal[
    "bounded", "unbounded", "zero_load_not_held", "outside_range", "marginal", "undecided"
]
#: Besides ``capacity_rtol`` · s_hi, the bounds may differ by this much in s ‖w‖ (a multiple
#: of the unit load w/‖w‖, whatever the load's size): a capacity of 0 is closed to 1e-12 of
#: the unit load.
CAPACITY_ATOL = 1e-12
#: A certified upper bound s_hi may fall below the lower bound s_lo by this fraction of s_lo;
#: below that, the two certificates contradict each other and the check fails. s_hi is a
#: bound only up to its dual's residual ‖Eᵀv‖, which the check admits up to DUAL_RTOL
#: (relative), so the two may cross by as much: 1e-12 failed certificates whose crossing,
#: 1.2e-11 of s_lo, came from a residual of 7.2e-12.
BOUND_ORDER_RTOL = DUAL_RTOL
#: The statuses from worst to best: the worst direction is the first by this order, then
#: the smallest capacity.
STATUS_ORDER = (
    "undecided", "marginal", "zero_load_not_held", "outside_range", "bounded", "unbounded",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class CapacityResult:
    """The capacity of a grasp for one load or a set of load directions, certified.

    Attributes:
        status: The worst direction's: ``"bounded"`` (s_lo ≤ s* ≤ s_hi, both certified),
            ``"unbounded"`` (every multiple is held: a grip at 0 and a recession direction),
            ``"zero_load_not_held"`` (capacity 0: no grip even without load, a Farkas
            certificate), ``"outside_range"`` (capacity 0: w ∉ R(G)), ``"marginal"`` or
            ``"undecided"`` (no certificate).
        capacity: The worst direction's s* (its certified lower bound s_lo; inf if
            unbounded, 0 if nothing but the zero load is held).
        upper_bound: The worst direction's certified upper bound s_hi.
        worst_direction: Index of the worst direction.
        wrenches: The load's wrenches, N x d (the loads s multiplies).
        capacities: s_lo per direction (N,).
        upper_bounds: s_hi per direction (N,).
        statuses: The status of each direction.
        force_capacity: s_lo ‖f‖ per direction (N: the largest force of the load's line
            held).
        moment_capacity: s_lo ‖m‖ per direction (N·m).
        grips: The forces at s_lo per direction (N x m; NaN rows where there is none).
        duals: (λ, ν⁺, ν⁻) of each direction's upper bound, arrays N x m, N x q, N x q (NaN
            rows where there is none); for a zero-load failure, the Farkas certificate.
        recession: The recession direction d per unbounded direction (N x m, NaN otherwise).
        motions: u per direction outside R(G) (N x d, NaN otherwise).
        zero_grip: A grip at s = 0 (m,), or None when the zero load is not held.
        iterations: Newton steps of the compiled stages.
        capacity_rtol: The tolerance the bounds were closed to (the settings').
        load_norms: ‖w‖ per direction (1 for a zero load): the bounds were closed on the
            unit loads w/‖w‖ (:data:`CAPACITY_ATOL` is in their units).
    """

    status: CapacityStatus
    capacity: float
    upper_bound: float
    worst_direction: int
    wrenches: FloatArray
    capacities: FloatArray
    upper_bounds: FloatArray
    statuses: tuple[str, ...]
    force_capacity: FloatArray
    moment_capacity: FloatArray
    grips: FloatArray
    duals: tuple[FloatArray, FloatArray, FloatArray]
    recession: FloatArray
    motions: FloatArray
    zero_grip: FloatArray | None
    iterations: int
    capacity_rtol: float = DEFAULT_GRIP_SETTINGS.capacity_rtol
    load_norms: FloatArray | None = None
    _problem: GripProblem | None = field(default=None, repr=False)
    _loads: FloatArray | None = field(default=None, repr=False)

    @property
    def worst_wrench(self) -> FloatArray:
        """The wrench of the worst direction."""
        return self.wrenches[self.worst_direction]

    def check(self) -> CertificateCheck:
        """Verify every direction's certificates from the grasp's matrices alone.

        Per status: ``"bounded"`` and ``"unbounded"``: the unit load's particular forces
        p_w1 (:func:`~prehensile.quality.grip_certificates.particular_residual`);
        ``"bounded"``: the grip at s_lo w (equilibrium, cones, torques), the
        upper bound recomputed from its dual (λ ∈ K*, ν admissible, ‖Eᵀv‖ ≤ DUAL_RTOL ‖v‖)
        and s_hi − s_lo ≤ ``capacity_rtol`` · s_hi; ``"unbounded"``: the grip at 0 and the
        recession direction; ``"zero_load_not_held"``: the Farkas certificate at p_w = 0;
        ``"outside_range"``: the motion u. ``values``: ``directions``, ``failed``, and the
        largest relative gap (s_hi − s_lo)/s_hi of the bounded directions.
        """
        problem, P1 = self._problem, self._loads
        if problem is None or P1 is None:
            return CertificateCheck(False, "none", "no grasp data", {})
        data = problem.data
        rtol = self.capacity_rtol
        failed: list[tuple[int, str]] = []
        worst_gap = 0.0
        zero = np.zeros(data.E.shape[0])
        norms = (
            np.linalg.norm(self.wrenches, axis=1) if self.load_norms is None else self.load_norms
        )
        for k, status in enumerate(self.statuses):
            dual = tuple(d[k] for d in self.duals)
            atol = CAPACITY_ATOL / max(float(norms[k]), 1e-300)
            if status in ("bounded", "unbounded"):  # the loads s multiplies: w's p_w1
                particular = particular_residual(data, self.wrenches[k], P1[k])
                if not particular <= CHECK_RTOL:
                    failed.append((k, f"particular forces: residual {particular:.1e}"))
                    continue
            if status == "bounded":
                s_lo = float(self.capacities[k])
                grip = check_grip(
                    data, s_lo * self.wrenches[k], s_lo * P1[k], self.grips[k], None, 0.0
                )
                s_hi, residual, ok = capacity_bound(data, P1[k], dual)
                gap = (s_hi - s_lo) / s_hi if s_hi > 0 else 0.0
                worst_gap = max(worst_gap, gap)
                if not grip.valid:
                    failed.append((k, grip.message))
                elif not (ok and residual <= DUAL_RTOL and s_hi >= s_lo * (1 - BOUND_ORDER_RTOL)):
                    failed.append((k, f"upper bound: residual {residual:.1e}, admissible {ok}"))
                elif not (s_hi - s_lo <= rtol * s_hi + atol):
                    failed.append((k, f"s_hi − s_lo = {s_hi - s_lo:.3g} > {rtol} s_hi"))
            elif status == "unbounded":
                assert self.zero_grip is not None
                base = check_grip(data, 0 * self.wrenches[k], zero, self.zero_grip, None, 0.0)
                rec = check_recession(data, P1[k], self.recession[k])
                for c in (base, rec):
                    if not c.valid:
                        failed.append((k, c.message))
            elif status == "zero_load_not_held":
                c = check_farkas(data, zero, dual)
                if not c.valid:
                    failed.append((k, c.message))
            elif status == "outside_range":
                c = check_outside_range(data.G, self.wrenches[k], self.motions[k])
                if not c.valid:
                    failed.append((k, c.message))
            else:
                failed.append((k, f"{status}: no certificate"))
        values = {
            "directions": float(len(self.statuses)),
            "failed": float(len(failed)),
            "capacity_gap": worst_gap,
        }
        if failed:
            k, msg = failed[0]
            return CertificateCheck(
                False, "capacity", f"{len(failed)} directions fail; direction {k}: {msg}", values
            )
        return CertificateCheck(
            True, "capacity", f"all {len(self.statuses)} directions certified", values
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "capacity": self.capacity,
                "upper_bound": self.upper_bound,
                "worst_direction": self.worst_direction,
                "worst_wrench": self.worst_wrench,
                "wrenches": self.wrenches,
                "capacities": self.capacities,
                "upper_bounds": self.upper_bounds,
                "statuses": list(self.statuses),
                "force_capacity": self.force_capacity,
                "moment_capacity": self.moment_capacity,
                "iterations": self.iterations,
            }
        )
        return out
