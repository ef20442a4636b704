"""What a grasp holds under one given load, for :func:`~prehensile.analyse`: :func:`analyse_load`.

Given a load (a :class:`~prehensile.Load` of one wrench, or a mass under one gravity vector)
and the joints' effort limits, the :class:`LoadReport` gathers the quality layer's answers:

* the optimal grip under the load (:func:`~prehensile.optimal_grip`): held or not, the contact
  forces and joint torques τ = Jᵀp, each ``|τ_j|`` as a fraction of its limit, with its
  certificate;
* the capacity (:func:`~prehensile.load_capacity`): the largest multiple s* of the load that
  the grasp holds (s* ≥ 1 exactly when the load itself is held), in N and N·m;
* over a set of gravity directions (the object in N orientations, a mass load only): the
  capacity of each and the worst one;
* the grasp stiffness K_o = G K Gᵀ (:func:`~prehensile.grasp_stiffness`): its principal
  stiffnesses and the object's small displacement under the load.

Effort limits come from the hand (the URDF's ``<limit effort>``; a missing or zero one is
unbounded and named in :attr:`LoadReport.missing_effort_limits`), overridden by the caller's:
one value per actuated DoF, or a mapping {DoF name: value} that replaces only the DoF it
names (inf: unbounded; 0: the joint exerts no torque).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..numerics.validation import MAX_FORCE, is_real_number, summary
from ..quality.capacity import load_capacity
from ..quality.capacity_result import CapacityResult
from ..quality.grasp_stiffness import GraspStiffness, grasp_stiffness
from ..quality.grip import GripResult, optimal_grip
from ..quality.grip_problem import effort_limits_of
from ..quality.loads import STANDARD_GRAVITY, Load
from ..quality.loads import gravity_directions as spread_directions
from ..results import CertificateCheck

FloatArray = NDArray[np.float64]

#: The grip's verdict and the capacity agree when a held load has s_hi ≥ 1 − this and a
#: load not held has s_lo ≤ 1 + this (the capacity's bounds are closed to ``capacity_rtol``
#: = 1e-6 of s_hi, so a load this close to its capacity may go either way).
VERDICT_RTOL = 1e-5


@dataclass(frozen=True, eq=False)
class LoadReport:
    """What the grasp does under the load :func:`~prehensile.analyse` was given.

    Attributes:
        load: The load, as given (one wrench).
        wrench: Its wrench w about the grasp's ``object_origin`` (force; moment).
        dof_names: The actuated DoF the torques and limits refer to (the hand's joint
            names, ``dof[j]`` for a grasp without a hand).
        effort_limits: τmax per DoF used (N or N·m; inf: unbounded).
        missing_effort_limits: The DoF left unbounded: no (or a zero) effort limit in the
            hand's description and none given.
        grip: The least-torque grip under the load, or its certificate of failure.
        capacity: The largest multiple of the load held (one direction).
        orientations: The capacity over the gravity directions, or None when none were
            asked for (its ``worst_direction`` indexes ``gravity``).
        gravity: The gravity vectors of ``orientations`` (N x 3, or N x 2 planar), or None.
        stiffness: The grasp stiffness K_o and its principal stiffnesses.
    """

    load: Load
    wrench: FloatArray
    dof_names: tuple[str, ...]
    effort_limits: FloatArray
    missing_effort_limits: tuple[str, ...]
    grip: GripResult
    capacity: CapacityResult
    orientations: CapacityResult | None
    gravity: FloatArray | None
    stiffness: GraspStiffness

    @property
    def held(self) -> bool:
        """True when the optimal grip holds the load (status ``"held"``)."""
        return bool(self.grip.held)

    @property
    def displacement(self) -> FloatArray:
        """δ = K_o⁺ w: the object's small displacement under the load (m; rad)."""
        return self.grip.displacement

    @property
    def largest_torque(self) -> tuple[str, float, float] | None:
        """(DoF name, τ, ``|τ|``/τmax) of the joint closest to its limit, or None.

        None when the load is not held or no joint has a finite limit (all fractions 0).
        """
        frac = self.grip.torque_fractions
        if not self.held or frac.size == 0 or not float(frac.max()) > 0:
            return None
        j = int(np.argmax(frac))
        return self.dof_names[j], float(self.grip.joint_torques[j]), float(frac[j])

    def check(self) -> CertificateCheck:
        """The grip's, the capacities' and the stiffness's certificates, and their agreement.

        Valid when each part's certificate holds and the grip's verdict agrees with the
        capacity (held: s_hi ≥ 1; not held: s_lo ≤ 1, to :data:`VERDICT_RTOL`). ``values``:
        each part's validity (1.0 or 0.0) by name, and ``consistent``.
        """
        parts: dict[str, Any] = {
            "grip": self.grip,
            "capacity": self.capacity,
            "orientations": self.orientations,
            "stiffness": self.stiffness,
        }
        checks = {name: r.check() for name, r in parts.items() if r is not None}
        failed = [f"{name}: {c.message}" for name, c in checks.items() if not c]
        cap = self.capacity
        consistent = True
        if self.grip.status == "held":
            consistent = cap.upper_bound >= 1.0 - VERDICT_RTOL
        elif self.grip.status in ("not_held", "outside_range"):
            consistent = cap.capacity <= 1.0 + VERDICT_RTOL
        if not consistent:
            failed.append(
                f"the grip says {self.grip.status} but the capacity is in "
                f"[{cap.capacity:.6g}, {cap.upper_bound:.6g}] times the load"
            )
        values = {name: float(bool(c)) for name, c in checks.items()}
        values["consistent"] = float(consistent)
        message = "; ".join(failed) if failed else f"{len(checks)} certificates hold and agree"
        return CertificateCheck(not failed, "load", message, values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (an unbounded limit, inf, becomes None)."""
        top = self.largest_torque
        out: dict[str, Any] = jsonable(
            {
                "load": self.load.to_dict(),
                "wrench": self.wrench,
                "held": self.held,
                "status": self.grip.status,
                "reason": self.grip.reason,
                "dof_names": list(self.dof_names),
                "effort_limits": self.effort_limits,
                "missing_effort_limits": list(self.missing_effort_limits),
                "largest_torque": None
                if top is None
                else {"dof": top[0], "torque": top[1], "fraction": top[2]},
                "grip": self.grip.to_dict(),
                "capacity": self.capacity.to_dict(),
                "orientations": None
                if self.orientations is None
                else {**self.orientations.to_dict(), "gravity": self.gravity},
                "stiffness": self.stiffness.to_dict(),
                "displacement": self.displacement,
            }
        )
        return out


def analyse_load(
    grasp: Grasp,
    load: Load | ArrayLike,
    effort_limits: ArrayLike | Mapping[str, float] | None = None,
    gravity_directions: int | ArrayLike | None = None,
) -> LoadReport:
    """The grip, capacity and stiffness of a grasp under one load (module docstring).

    Args:
        grasp: The grasp.
        load: A :class:`~prehensile.Load` of one wrench (a mass under one gravity vector,
            by default (0, 0, −g₀)), or the wrench itself (d entries about
            ``grasp.object_origin``).
        effort_limits: Overrides of the hand's effort limits: one per actuated DoF, or
            {DoF name: value}; inf leaves a DoF unbounded.
        gravity_directions: For a mass load, the object's orientations whose capacity is
            wanted: a count (spread evenly, :func:`~prehensile.gravity_directions`, with the
            load's gravity magnitude) or the gravity vectors themselves (N x 3, N x 2 planar).

    Raises:
        InvalidInputError: naming the argument: a load of several wrenches, gravity
            directions for a wrench load, an unknown DoF name, a negative or NaN limit.
    """
    load = load if isinstance(load, Load) else Load(wrench=load)
    if load.count != 1:
        raise InvalidInputError(
            f"load has {load.count} wrenches; analyse takes one load (a mass under one "
            "gravity vector): give the object's orientations as gravity_directions"
        )
    w = load.wrenches(grasp)[0]
    names, limits, missing = effort_limits_for(grasp, effort_limits)
    grip = optimal_grip(grasp, load, effort_limits=limits)
    capacity = load_capacity(grasp, load, effort_limits=limits)
    gravity = orientations = None
    if gravity_directions is not None:
        gravity = _directions(grasp, load, gravity_directions)
        turned = Load(mass=load.mass, center_of_mass=load.center_of_mass, gravity=gravity)
        orientations = load_capacity(grasp, turned, effort_limits=limits)
    return LoadReport(
        load=load,
        wrench=w,
        dof_names=names,
        effort_limits=limits,
        missing_effort_limits=missing,
        grip=grip,
        capacity=capacity,
        orientations=orientations,
        gravity=gravity,
        stiffness=grasp_stiffness(grasp),
    )


def effort_limits_for(
    grasp: Grasp, overrides: ArrayLike | Mapping[str, float] | None
) -> tuple[tuple[str, ...], FloatArray, tuple[str, ...]]:
    """The DoF names, the effort limits with the overrides applied, and the DoF unbounded.

    Raises:
        InvalidInputError: naming ``effort_limits`` (or ``effort_limits.NAME``): a name that
            is not an actuated DoF, a value that is not a number ≥ 0, limits for a grasp
            without a Jacobian, a list of the wrong length.
    """
    q = 0 if grasp.J is None else int(grasp.J.shape[1])
    hand = grasp.hand
    names: tuple[str, ...] = (
        tuple(hand.joint_names)
        if hand is not None and len(getattr(hand, "joint_names", ())) == q
        else tuple(f"dof[{j}]" for j in range(q))
    )
    if isinstance(overrides, Mapping):
        limits = np.array(effort_limits_of(grasp, None), dtype=float)
        if overrides and q == 0:
            raise InvalidInputError("effort_limits: this grasp has no Jacobian J (no joints)")
        for name, value in overrides.items():
            if name not in names:
                shown = name if isinstance(name, str) and len(name) <= 60 else summary(name)
                raise InvalidInputError(
                    f"effort_limits.{shown}: not an actuated DoF of this grasp's hand; "
                    f"expected one of {list(names)}"
                )
            limits[names.index(name)] = _limit(value, f"effort_limits.{name}")
    else:
        limits = np.array(effort_limits_of(grasp, overrides), dtype=float)
    missing = tuple(n for n, x in zip(names, limits, strict=True) if x == math.inf)
    limits.setflags(write=False)
    return names, limits, missing


def _limit(value: Any, what: str) -> float:
    """One effort limit: a number in [0, MAX_FORCE], or inf (unbounded)."""
    if not is_real_number(value):
        raise InvalidInputError(f"{what} is not a number: {summary(value)}")
    x = float(value)
    if not (x >= 0):  # NaN fails this too
        raise InvalidInputError(f"{what} = {x} must be >= 0 (inf for an unbounded joint)")
    if math.isfinite(x) and x > MAX_FORCE:
        raise InvalidInputError(f"{what} = {x:.3g} is above {MAX_FORCE:.0e}")
    return x


def _directions(grasp: Grasp, load: Load, value: int | ArrayLike) -> FloatArray:
    """The gravity vectors of ``gravity_directions`` (a count, or the vectors), checked."""
    if load.mass is None:
        raise InvalidInputError(
            "gravity_directions go with a mass load (Load(mass=..., center_of_mass=...)), "
            "not with a wrench"
        )
    planar = grasp.d == 3
    try:
        if is_real_number(value) and np.ndim(value) == 0:
            g = STANDARD_GRAVITY if load.gravity is None else float(np.linalg.norm(load.gravity[0]))
            return spread_directions(value, planar=planar, magnitude=g)  # type: ignore[arg-type]
        checked = Load(mass=1.0, gravity=value).gravity  # its rows checked as Load.gravity
    except InvalidInputError as exc:
        raise InvalidInputError(f"gravity_directions: {exc}") from exc
    assert checked is not None
    k = 2 if planar else 3
    if checked.shape[1] != k:
        raise InvalidInputError(
            f"gravity_directions have {checked.shape[1]} coordinates; this grasp needs {k}"
        )
    return np.array(checked)
