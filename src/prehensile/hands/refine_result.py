"""What :func:`~prehensile.refine_grasp` returns: the path of iterates and the final grasp.

:class:`RefineIterate` is one accepted grasp of the ascent (q, the object's pose, the
objective, the contacts found there); :class:`RefineResult` holds the path, the improvement,
why the ascent stopped, and the final grasp. Its :meth:`RefineResult.check` re-verifies the
final grasp without trusting the refiner: the objective's own certificate (the quality
index's, or every direction's of the capacity), every
contact's distance to the object measured again with coal, the joints within their limits,
no hand geometry inside the object, and an objective that did not decrease.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..results import CertificateCheck
from .collision import GJK_TOLERANCE, HandCollision
from .contact_report import ContactReport
from .hand import Hand
from .objects import GraspObject

__all__ = ["RefineIterate", "RefineResult", "StopReason"]

FloatArray = NDArray[np.float64]

#: Why the ascent stopped: the projected gradient vanished (``"stationary"``), no improving
#: feasible step was found down to the smallest step (``"no_improvement"``), an accepted step
#: gained less than the relative tolerance (``"small_improvement"``), the objective has no
#: gradient at the grasp (``"not_differentiable"``: :func:`~prehensile.quality_gradient` or
#: :func:`~prehensile.capacity_gradient` says why, :attr:`RefineResult.detail`), or the
#: iterations ran out (``"max_iterations"``).
StopReason = Literal[
    "stationary", "no_improvement", "small_improvement", "not_differentiable", "max_iterations"
]


@dataclass(frozen=True, eq=False)
class RefineIterate:
    """One accepted grasp of the ascent.

    Attributes:
        q: The actuated configuration (the fingers closed onto the object).
        pose: The object's placement, 4 x 4 (world frame).
        xi: The free pose coordinates (rad or m, in the order of ``pose_dofs``).
        value: The objective there.
        contacts: The contacts found there (coal's signed distances, points on the surface).
        step: The length of the step that led here (0 for the start).
    """

    q: FloatArray
    pose: FloatArray
    xi: FloatArray
    value: float
    contacts: ContactReport
    step: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (the contacts as points, normals, links and distances)."""
        out: dict[str, Any] = jsonable(
            {
                "q": self.q,
                "pose": self.pose,
                "xi": self.xi,
                "value": self.value,
                "step": self.step,
                "contacts": [
                    {
                        "link": d.link,
                        "point": d.point,
                        "normal": d.normal,
                        "distance": d.distance,
                    }
                    for d in self.contacts
                ],
            }
        )
        return out


@dataclass(frozen=True, eq=False)
class RefineResult:
    """The outcome of :func:`~prehensile.refine_grasp`.

    Attributes:
        path: The accepted iterates, the start first.
        objective: ``"quality"`` (1/V̄ of Section 4) or ``"capacity"`` (the load's s*).
        pose_dofs: The names of the free pose coordinates.
        reason: Why the ascent stopped (:data:`StopReason`).
        grasp: The final grasp (hand, q, contacts, the object where it ended).
        quality: The objective's own result at the final grasp (a
            :class:`~prehensile.QualityResult`, or a :class:`~prehensile.CapacityResult`
            for the capacity).
        obj: The object at its final pose.
        evaluations: Trial grasps closed onto the object (the line searches' trials).
        gradients: Gradients of the objective taken (one per iteration).
        tolerance: The contact tolerance (m): every contact ends within it of the object.
        detail: Why the objective has no gradient, for ``reason == "not_differentiable"``
            (the gradient's own reason: ``"dual_not_unique"``, ``"zero_capacity"``, ...);
            "" otherwise.
    """

    path: tuple[RefineIterate, ...]
    objective: str
    pose_dofs: tuple[str, ...]
    reason: StopReason
    grasp: Grasp
    quality: Any
    obj: GraspObject
    evaluations: int
    gradients: int
    tolerance: float
    detail: str = ""
    _scene: HandCollision | None = field(default=None, repr=False)

    @property
    def initial_value(self) -> float:
        """The objective at the start."""
        return self.path[0].value

    @property
    def value(self) -> float:
        """The objective at the final grasp."""
        return self.path[-1].value

    @property
    def improvement(self) -> float:
        """The gain, value − initial_value (≥ 0: only improving iterates are accepted)."""
        return self.value - self.initial_value

    @property
    def q(self) -> FloatArray:
        """The final configuration."""
        return self.path[-1].q

    @property
    def xi(self) -> FloatArray:
        """The final pose coordinates."""
        return self.path[-1].xi

    @property
    def contacts(self) -> ContactReport:
        """The final contacts."""
        return self.path[-1].contacts

    @property
    def iterations(self) -> int:
        """Accepted steps."""
        return len(self.path) - 1

    @property
    def status(self) -> Literal["converged", "not_converged"]:
        """``"converged"`` unless the iterations ran out."""
        return "not_converged" if self.reason == "max_iterations" else "converged"

    def check(self) -> CertificateCheck:
        """Re-verify the final grasp from the hand, the object and q alone.

        * the objective's own certificate (:meth:`~prehensile.QualityResult.check`);
        * each contact point lies on the object's surface: its distance to the object's
          nearest surface point, asked of coal again, is at most ``tolerance``
          (``surface_distance``);
        * each contact's hand geometry is within ``tolerance`` of the object and none
          penetrates it (signed distances from coal again, ``gap_max`` and ``depth_max``
          over every geometry of the hand);
        * q inside the joint limits (``limit_violation``: 0 inside);
        * the final objective is no lower than the first (``improvement`` ≥ 0).
        """
        final = self.path[-1]
        hand = self.grasp.hand
        own = self.quality.check() if hasattr(self.quality, "check") else None
        if not isinstance(hand, Hand):
            return CertificateCheck(False, "none", "the final grasp has no hand to check against")
        scene = (self._scene or HandCollision(hand)).bind(hand, self.obj)
        scene.place(hand.q_full(final.q))
        depths = [scene.distance(i)[0] for i in range(len(scene.names))]
        by_geometry = dict(zip(scene.names, depths, strict=True))
        gap = max((by_geometry[d.geometry] for d in final.contacts), default=np.inf)
        surface = max(
            (float(np.linalg.norm(scene.surface_point(d.point) - d.point)) for d in final.contacts),
            default=np.inf,
        )
        depth = max(0.0, -min(depths))
        violation = float(
            np.max(np.maximum(hand.lower - final.q, 0) + np.maximum(final.q - hand.upper, 0))
        )
        values = {
            "surface_distance": surface,
            "gap_max": gap,
            "depth_max": depth,
            "limit_violation": violation,
            "improvement": self.improvement,
        }
        problems = []
        if own is not None and not own:
            problems.append(f"the objective's certificate fails ({own.message})")
        if not surface <= self.tolerance:
            problems.append(f"a contact is {surface:.3g} m from the surface")
        if not gap <= self.tolerance:
            problems.append(f"a contact geometry is {gap:.3g} m from the object")
        if depth > GJK_TOLERANCE:
            problems.append(f"the hand penetrates the object by {depth:.3g} m")
        if violation > 0:
            problems.append(f"q leaves its limits by {violation:.3g}")
        if self.improvement < 0:
            problems.append(f"the objective decreased by {-self.improvement:.3g}")
        ok = not problems
        message = (
            f"{len(final.contacts)} contacts within {max(surface, gap):.2g} m of the surface, "
            f"no penetration, q within limits, objective {self.initial_value:.6g} -> "
            f"{self.value:.6g}"
            if ok
            else "; ".join(problems)
        )
        return CertificateCheck(ok, "refined_grasp", message, values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary: the path, the reason, the values."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "objective": self.objective,
                "pose_dofs": self.pose_dofs,
                "reason": self.reason,
                "detail": self.detail,
                "initial_value": self.initial_value,
                "value": self.value,
                "improvement": self.improvement,
                "iterations": self.iterations,
                "evaluations": self.evaluations,
                "gradients": self.gradients,
                "tolerance": self.tolerance,
                "path": [it.to_dict() for it in self.path],
            }
        )
        return out
