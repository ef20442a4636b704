"""What :func:`~prehensile.refine_grasp` climbs: the quality index, or the load capacity.

An objective evaluates a grasp (its value, and the result that certifies it) and gives its
gradient along the refiner's :class:`~prehensile.GraspMotion` over x = (q, ξ)
(:mod:`prehensile.hands.refine_direction`):

* :class:`QualityObjective`: the quality index 1/V̄ of Section 4
  (:func:`~prehensile.quality_index`, :func:`~prehensile.quality_gradient`);
* :class:`CapacityObjective`: the load capacity s* (:func:`~prehensile.load_capacity`, the
  worst of the load's directions; :func:`~prehensile.capacity_gradient` from the optimal
  duals). The load is fixed in the world (gravity does not turn with the object), a mass's
  centre of mass rides the object: at pose ξ it is c(ξ) = p(ξ) + R(ξ) R₀ᵀ (c₀ − p₀), c₀
  given at the initial pose (R₀, p₀). The grasp's wrenches are taken about the object's
  origin p(ξ), so a centre at the origin (the default) gives the constant wrench (m g, 0),
  while an offset r = c − p turns with the object: along a rotation ω of ξ_j the moment
  (r × F) moves by (ω × r) × F, which adds ∇_w s*·(0, (ω × r) × F) to ds*/dξ_j on top of the
  contacts' motion. A wrench given directly is constant (in the world, about the object's
  origin). The origin riding the object, a translation V of ξ_j moves every contact by −V
  relative to it: −Σ_i ∇_r_i s*·V joins ds*/dξ_j (the quality index, which does not depend
  on the origin, needs no such term).

Where the objective is not differentiable (a grasp that is not prehensile; a capacity that
is zero, unbounded, or at a degenerate optimum), the gradient comes with the reason
instead, and the refiner stops with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..quality.capacity import load_capacity
from ..quality.capacity_gradient import capacity_gradient
from ..quality.capacity_result import CapacityResult
from ..quality.grip_settings import DEFAULT_GRIP_SETTINGS, GripSettings
from ..quality.index import QualityResult, quality_index
from ..quality.index_gradient import quality_gradient
from ..quality.loads import Load
from .objects import GraspObject
from .refine_pose import PoseMap

__all__ = ["DECIDED", "CapacityObjective", "Gradient", "QualityObjective"]

FloatArray = NDArray[np.float64]

#: The capacity statuses that decide s* (anything else is a trial the refiner refuses).
DECIDED = ("bounded", "unbounded", "zero_load_not_held", "outside_range")


@dataclass(frozen=True)
class Gradient:
    """An objective's gradient along a motion, or why it has none.

    Attributes:
        parameters: d(objective)/dx along the motion's parameters, or None.
        reason: Why there is none ("" when there is).
    """

    parameters: FloatArray | None
    reason: str


class QualityObjective:
    """The quality index 1/V̄ (Section 4) with its parameters f_min, f_max and κ."""

    name = "quality"

    def __init__(self, f_min: float | None, f_max: float | None, kappa: float | None) -> None:
        self.args = (f_min, f_max, kappa)

    @staticmethod
    def value(result: Any) -> float:
        """The index of a :class:`~prehensile.QualityResult`."""
        return float(result.value)

    def evaluate(
        self, grasp: Grasp, obj: GraspObject, xi: FloatArray, warm: Any
    ) -> QualityResult | None:
        """The index's result at the grasp, or None when the minimisation did not converge."""
        result = quality_index(grasp, *self.args, y0=_warm(warm, grasp))
        return result if result.converged else None

    def gradient(
        self, grasp: Grasp, motion: GraspMotion, obj: GraspObject, xi: FloatArray, warm: Any
    ) -> Gradient:
        """d(1/V̄)/dx along the motion (:func:`~prehensile.quality_gradient`)."""
        result = quality_gradient(grasp, *self.args, motion=motion, y0=_warm(warm, grasp))
        if not result.differentiable or result.parameters is None:
            return Gradient(None, result.reason or "not differentiable")
        return Gradient(np.asarray(result.parameters, dtype=float), "")


class CapacityObjective:
    """The load capacity s* of a load (module docstring), the worst of its directions.

    Args:
        load: A :class:`~prehensile.Load` or wrenches (as :func:`~prehensile.load_capacity`).
        effort_limits: τmax per actuated DoF (the hand's if None).
        settings: The :class:`~prehensile.GripSettings` (f_min, tolerances).
        pose: The object's pose map (its initial pose carries the centre of mass).
    """

    name = "capacity"

    def __init__(
        self,
        load: Load | ArrayLike,
        effort_limits: ArrayLike | None,
        settings: GripSettings | None,
        pose: PoseMap,
    ) -> None:
        self.load = load
        self.limits = effort_limits
        self.settings = DEFAULT_GRIP_SETTINGS if settings is None else settings
        self.pose = pose

    @staticmethod
    def value(result: Any) -> float:
        """The worst direction's certified s_lo of a :class:`~prehensile.CapacityResult`."""
        return float(result.capacity)

    def load_at(self, obj: GraspObject) -> Load | ArrayLike:
        """The load with the object at ``obj``'s pose: a centre of mass rides the object."""
        load = self.load
        if not isinstance(load, Load) or load.center_of_mass is None:
            return load
        start = self.pose.obj
        local = np.asarray(start.rotation).T @ (load.center_of_mass - np.asarray(start.position))
        centre = np.asarray(obj.position) + np.asarray(obj.rotation) @ local
        return Load(mass=load.mass, center_of_mass=centre, gravity=load.gravity)

    def evaluate(
        self, grasp: Grasp, obj: GraspObject, xi: FloatArray, warm: Any
    ) -> CapacityResult | None:
        """The capacity's result at the grasp, or None when it is undecided."""
        result = load_capacity(grasp, self.load_at(obj), self.limits, settings=self.settings)
        return result if result.status in DECIDED else None

    def gradient(
        self, grasp: Grasp, motion: GraspMotion, obj: GraspObject, xi: FloatArray, warm: Any
    ) -> Gradient:
        """ds*/dx along the motion, with the centre of mass turning with the object."""
        load = self.load_at(obj)
        result = capacity_gradient(grasp, load, self.limits, motion=motion, settings=self.settings)
        if not result.differentiable or result.parameters is None:
            return Gradient(None, result.reason or "not differentiable")
        out = np.asarray(result.parameters, dtype=float).copy()
        if not self.pose.size:
            return Gradient(out, "")
        assert result.positions is not None and result.wrench is not None
        nq = out.size - self.pose.size
        origin, turning = self.pose.velocities(xi)
        # the wrenches' origin rides the object: moving it by δ moves every contact by −δ
        out[nq:] -= result.positions.sum(axis=0) @ origin
        if isinstance(load, Load) and load.center_of_mass is not None:
            force = load.wrenches(grasp)[result.direction][:3]
            r = np.asarray(load.center_of_mass) - np.asarray(grasp.object_origin)
            for j in range(self.pose.size):
                moment = np.cross(np.cross(turning[:, j], r), force)
                out[nq + j] += float(result.wrench[3:] @ moment)
        return Gradient(out, "")


def _warm(previous: Any, grasp: Grasp) -> QualityResult | None:
    """The previous index result as a warm start, if its contacts are laid out as the grasp's.

    A trial can touch with another number of contacts than its start (a pad flush with a
    face gives the corners of a patch, its edge two): the previous forces do not apply.
    """
    if not isinstance(previous, QualityResult):
        return None
    sizes = [f.size for f in previous.contact_forces]
    return (
        previous if sum(sizes) == grasp.G.shape[1] and len(sizes) == len(grasp.contacts) else None
    )
