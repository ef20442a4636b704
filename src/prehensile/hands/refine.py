"""Better grasps, not only verdicts: :func:`refine_grasp` climbs the quality index or the capacity.

From a grasp (a hand at q touching an object), the refiner raises the objective (the
quality index 1/V̄ of Section 4, or the capacity s* of a load,
:mod:`prehensile.hands.refine_objective`) by moving the hand's DoF q and, optionally, a few
of the object's pose coordinates ξ relative to the palm (:mod:`prehensile.hands.refine_pose`),
while every contact stays on the object's surface, the joints within their limits and no
hand geometry inside the object. Each iteration:

1. the ascent direction: the objective's gradient in x = (q, ξ) through the contacts'
   first-order motion (:func:`~prehensile.quality_gradient` or
   :func:`~prehensile.capacity_gradient` along a
   :class:`~prehensile.GraspMotion`), projected so that every contact keeps touching, no
   other link within :data:`NEAR_GAP` of the object closes on it and no DoF leaves an active
   limit (:mod:`prehensile.hands.refine_direction`);
2. a backtracking line search along it: each trial x + t u is projected back onto the
   constraints, q clipped to its limits, the object placed at ξ, the fingers opened along
   the closing direction and closed onto the object again (:func:`~prehensile.close_hand`:
   coal's signed distances, every touching geometry stopped within the contact tolerance),
   the contacts found again; a trial counts only when the same links touch as at the start,
   nothing penetrates, and the objective grows by Armijo's fraction of the slope;
3. stop on a vanishing projected gradient, when no step down to ``min_step`` improves, on a
   relative gain below ``rtol``, where the objective has no gradient (with the gradient's
   reason), or after ``max_iterations``, with the reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, PenetrationError
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..numerics.validation import summary
from ..quality.grip_settings import GripSettings
from ..quality.loads import Load
from .closing import close_hand
from .contact_options import ContactOptions
from .contact_report import ContactReport
from .detector import ContactDetector
from .grasp_derivatives import grasp_motion
from .hand import Hand
from .objects import GraspObject
from .refine_direction import ascent_direction, gap_rows, jacobian_motion, tangent_model
from .refine_objective import CapacityObjective, QualityObjective
from .refine_pose import PoseDof, PoseMap, pose_dofs_of
from .refine_result import RefineIterate, RefineResult, StopReason

__all__ = [
    "ARMIJO",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_MIN_STEP",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "NEAR_GAP",
    "OBJECTIVES",
    "Refinement",
    "State",
    "refine_grasp",
]

FloatArray = NDArray[np.float64]

#: The objectives the refiner climbs: the quality index 1/V̄, the capacity s* of a load.
OBJECTIVES = ("quality", "capacity")

#: Accepted steps at most.
DEFAULT_MAX_ITERATIONS = 40
#: Length of the first trial step ‖Δx‖ (rad and m alike); later ones start at twice the last.
DEFAULT_STEP = 0.05
#: The line search gives up below this step length.
DEFAULT_MIN_STEP = 1e-5
#: Stop when an accepted step gains less than this fraction of the objective.
DEFAULT_RTOL = 1e-10
#: Armijo's fraction: a trial must gain at least this fraction of slope x step.
ARMIJO = 1e-4
#: The projected gradient vanishes when its norm is below this fraction of the gradient's.
STATIONARY_RTOL = 1e-12
#: How far the fingers open along the closing direction before re-closing (rad or m);
#: doubled while the opened hand still penetrates the object.
OPEN_STEP = 0.02
#: Openings tried before a trial is refused.
MAX_OPENINGS = 6
#: A geometry of a link that does not touch, this close to the object (m), is kept from
#: closing its gap by the ascent direction (a link about to touch would change the grasp).
NEAR_GAP = 2e-3


@dataclass(frozen=True, eq=False)
class State:
    """A feasible grasp of the ascent and the objective's result there.

    Attributes:
        q: The configuration.
        xi: The free pose coordinates.
        obj: The object there.
        contacts: The contacts found there.
        grasp: The grasp of those contacts.
        result: The objective's result (a :class:`~prehensile.QualityResult` or a
            :class:`~prehensile.CapacityResult`).
        value: The objective.
    """

    q: FloatArray
    xi: FloatArray
    obj: GraspObject
    contacts: ContactReport
    grasp: Grasp
    result: Any
    value: float


def refine_grasp(
    hand: Hand,
    q: ArrayLike,
    obj: GraspObject,
    *,
    pose_dofs: Sequence[str | PoseDof] | None = None,
    objective: str = "quality",
    f_min: float | None = None,
    f_max: float | None = None,
    kappa: float | None = None,
    load: Load | ArrayLike | None = None,
    effort_limits: ArrayLike | None = None,
    grip_settings: GripSettings | None = None,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    step: float = DEFAULT_STEP,
    min_step: float = DEFAULT_MIN_STEP,
    rtol: float = DEFAULT_RTOL,
    direction: ArrayLike | None = None,
    options: ContactOptions | None = None,
    detector: ContactDetector | None = None,
    **contact_options: Any,
) -> RefineResult:
    """Raise a grasp's quality index (or a load's capacity) by moving q and the object's pose.

    Args:
        hand: The hand.
        q: The initial configuration; the hand must touch the object there (the contacts
            found within the contact tolerance make the initial grasp, e.g. ``hand.close``).
        obj: The object at its initial pose (a :class:`~prehensile.GraspObject`).
        pose_dofs: The object's free pose coordinates: names ``"x"``, ``"y"``, ``"z"``
            (translations along the object's initial axes, m), ``"rx"``, ``"ry"``, ``"rz"``
            (rotations about them through its origin, rad), or :class:`PoseDof`; none if
            None (only q moves).
        objective: ``"quality"``: 1/V̄ of Section 4 (:func:`~prehensile.quality_index`);
            ``"capacity"``: the capacity s* of ``load`` (:func:`~prehensile.load_capacity`,
            the worst of its directions), its gradient from the optimal duals
            (:func:`~prehensile.capacity_gradient`; :data:`OBJECTIVES`).
        f_min: Minimum normal force of the index (its default if None).
        f_max: Maximum contact force of the index.
        kappa: κ of the index.
        load: The load of ``objective="capacity"`` (a :class:`~prehensile.Load` or
            wrenches about the object's origin): fixed in the world, a mass's centre of
            mass riding the object (:mod:`~prehensile.hands.refine_objective`).
        effort_limits: τmax per actuated DoF for the capacity (the hand's if None).
        grip_settings: The capacity's :class:`~prehensile.GripSettings` (f_min, tolerances).
        max_iterations: Accepted steps at most.
        step: Length of the first trial step ‖Δx‖ (rad and m alike).
        min_step: The line search gives up below this step length.
        rtol: Stop when an accepted step gains less than this fraction of the objective.
        direction: The closing direction the fingers re-close along
            (``hand.closing_direction`` if None).
        options: A :class:`~prehensile.ContactOptions` for finding and closing the contacts
            (friction, model, tolerance, links, patches, ...).
        detector: A :class:`~prehensile.ContactDetector` of this hand to reuse.
        **contact_options: Fields of :class:`~prehensile.ContactOptions` by keyword.

    Returns:
        A :class:`~prehensile.RefineResult`: the path of iterates, the improvement, the
        stop reason and the final grasp; ``check()`` certifies it.

    Raises:
        InvalidInputError: naming the argument: an unknown objective or pose coordinate,
            an object that is not a prehensile object, a bad step or iteration bound, an
            initial configuration where the hand does not touch the object, a hand
            with no closing direction, a capacity objective without a load (or a load,
            effort limits or grip settings for the quality index), a bad load or effort
            limits, or an initial grasp whose objective is undecided.
        ConfigurationError: for a q of the wrong size, not finite, or outside the limits.
        PenetrationError: if the hand penetrates the object at q.
    """
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand (ph.load_hand), got {summary(hand)}")
    if not isinstance(obj, GraspObject):
        raise InvalidInputError(
            "obj must be a prehensile object with a pose (Sphere, Box, Cylinder, Capsule, "
            f"ConvexHull, Mesh), got {summary(obj)}"
        )
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise InvalidInputError(
            f"objective must be one of {', '.join(map(repr, OBJECTIVES))}, got {summary(objective)}"
        )
    _objective_arguments(objective, load, effort_limits, grip_settings)
    _positive_int(max_iterations, "max_iterations")
    step = _positive(step, "step")
    min_step = _positive(min_step, "min_step")
    rtol = _positive(rtol, "rtol", allow_zero=True)
    if min_step > step:
        raise InvalidInputError(f"min_step = {min_step} must not exceed step = {step}")
    opts = ContactOptions.of(options, contact_options)
    z0 = hand.check_configuration(q, opts.check_limits)
    rate = _closing_rate(hand, direction)
    dofs = pose_dofs_of(pose_dofs)
    goal = None
    if objective == "capacity":
        assert load is not None  # _objective_arguments refused a capacity without a load
        goal = CapacityObjective(load, effort_limits, grip_settings, PoseMap(obj, dofs))
    problem = Refinement(hand, obj, dofs, opts, rate, detector, f_min, f_max, kappa, goal)
    return problem.run(z0, int(max_iterations), step, min_step, rtol)


class Refinement:
    """One refinement: the hand, the object's pose map, the options, the counters.

    :func:`refine_grasp` makes one and calls :meth:`run`; :meth:`start`, :meth:`project`
    and :meth:`gradient` are its steps (a state at q, a trial put back on the constraints,
    the gradient and the gap rows), public so that a test can check the gradient against
    the objective of re-closed grasps. The objective is the quality index of f_min, f_max
    and κ unless ``objective`` is given (:mod:`prehensile.hands.refine_objective`).
    """

    def __init__(
        self,
        hand: Hand,
        obj: GraspObject,
        dofs: tuple[PoseDof, ...],
        opts: ContactOptions,
        rate: FloatArray,
        detector: ContactDetector | None,
        f_min: float | None,
        f_max: float | None,
        kappa: float | None,
        objective: QualityObjective | CapacityObjective | None = None,
    ) -> None:
        self.hand = hand
        self.pose = PoseMap(obj, dofs)
        self.opts = opts
        self.rate = rate
        self.detector = detector or ContactDetector(hand)
        self.objective = QualityObjective(f_min, f_max, kappa) if objective is None else objective
        self.evaluations = 0
        self.gradients = 0
        self.links: tuple[str, ...] = ()
        self.reason = ""  # why the last gradient was not given

    # ----------------------------------------------------------------- states
    def start(self, z0: FloatArray) -> State:
        """The initial state: the contacts found at z0 (no closing), the object at ξ = 0.

        Raises:
            InvalidInputError: if nothing touches, or the objective is undecided there (the
                index does not converge, the capacity is not decided); a bad load.
            PenetrationError: if the hand is deeper than the tolerance inside the object.
        """
        xi = np.zeros(self.pose.size)
        obj = self.pose.placed(xi)
        found = self.detector.find_contacts(z0, obj, options=self.opts)
        if not len(found):
            raise InvalidInputError(
                f"q: the hand does not touch the object (no geometry within "
                f"{self.opts.tolerance:g} m); close it first (hand.close(q_open, obj))"
            )
        deepest = max(found, key=lambda d: d.depth)
        if deepest.penetrating and deepest.depth > self.opts.tolerance:
            raise PenetrationError(deepest.link, deepest.depth, "at the initial q")
        self.links = tuple(sorted(found.links))
        state = self._state(z0, xi, obj, found, None)
        if state is None:
            what = {"quality": "the quality index does not converge", "capacity":
                    "the load capacity is undecided"}[self.objective.name]  # fmt: skip
            raise InvalidInputError(f"q: {what} at the initial grasp")
        return state

    def _state(
        self,
        z: FloatArray,
        xi: FloatArray,
        obj: GraspObject,
        found: ContactReport,
        warm: Any,
    ) -> State | None:
        grasp = self.hand.grasp(z, found.contacts, object_origin=obj.position, obj=obj)
        result = self.objective.evaluate(grasp, obj, xi, warm)
        if result is None:
            return None
        return State(z, xi, obj, found, grasp, result, self.objective.value(result))

    def project(self, state: State, dx: FloatArray) -> State | None:
        """The trial x + dx put back on the constraints, or None when it is infeasible."""
        self.evaluations += 1
        hand, nq = self.hand, self.hand.nq
        z = np.clip(state.q + dx[:nq], hand.lower, hand.upper)
        xi = state.xi + dx[nq:]
        obj = self.pose.placed(xi)
        opening = OPEN_STEP
        for _ in range(MAX_OPENINGS):
            z_open = np.clip(z - opening * self.rate, hand.lower, hand.upper)
            try:
                closed = close_hand(hand, z_open, obj, self.rate, self.opts, detector=self.detector)
            except PenetrationError:
                opening *= 2
                continue
            break
        else:
            return None
        found = closed.contacts
        if (
            not closed.converged
            or tuple(sorted(found.links)) != self.links
            or any(d.penetrating for d in found)
        ):
            return None
        return self._state(np.array(closed.q), xi, obj, found, state.result)

    # ----------------------------------------------------------------- gradient
    def gradient(self, state: State) -> tuple[FloatArray | None, FloatArray, FloatArray | None]:
        """(∇_x f, A, B): the objective's gradient, the contacts' and the near geometries' gaps.

        ∇_x f is the objective's gradient (:func:`~prehensile.quality_gradient`,
        :func:`~prehensile.capacity_gradient`) along the contacts' first-order motion in x
        (:mod:`prehensile.hands.refine_direction`), None where the objective is not
        differentiable (:attr:`reason` then says why); A the contacts' gap rows, B those of
        the geometries apart from the object but within :data:`NEAR_GAP` of it
        (:meth:`near`), which must not close.
        """
        model = tangent_model(
            self.hand, state.q, self.pose, state.xi, state.obj, state.contacts, self.detector
        )
        nq = self.hand.nq
        riding = grasp_motion(state.grasp)  # q moves, the contacts ride their links
        dc, dn = model.C.transpose(2, 0, 1), model.D.transpose(2, 0, 1)
        slide_c, slide_n = dc.copy(), dn.copy()
        slide_c[:nq] -= riding.positions
        slide_n[:nq] -= riding.normals
        dJ = jacobian_motion(model, state.contacts.contacts, slide_c, slide_n)
        if riding.jacobian is not None:
            dJ[:nq] += riding.jacobian
        names = tuple(self.hand.joint_names) + tuple(d.name for d in self.pose.dofs)
        motion = GraspMotion.from_arrays(dc, dn, dJ, names)
        self.gradients += 1
        result = self.objective.gradient(state.grasp, motion, state.obj, state.xi, state.result)
        self.reason = result.reason
        if result.parameters is None:
            return None, model.A, None
        apart = gap_rows(self.hand, self.pose, state.xi, state.obj, self.near(state))
        return result.parameters, model.A, apart

    def near(self, state: State) -> list[tuple[str, FloatArray, FloatArray]]:
        """The geometries of links apart from the object, within :data:`NEAR_GAP` of it.

        Each as (link, witness point on the hand, unit normal from the object to the hand).
        """
        scene = self.detector.bind(self.hand, state.obj)
        scene.place(self.hand.q_full(state.q))
        out = []
        for i, link in enumerate(scene.links):
            if link in self.links:
                continue
            d, _, p_hand, n_in = scene.distance(i)
            if d <= NEAR_GAP:
                out.append((link, p_hand, -n_in))
        return out

    # ----------------------------------------------------------------- the ascent
    def run(
        self, z0: FloatArray, max_iterations: int, step: float, min_step: float, rtol: float
    ) -> RefineResult:
        """The ascent from z0 (the module docstring's steps), to its stop reason."""
        state = self.start(z0)
        path = [self._iterate(state, 0.0)]
        reason: StopReason = "max_iterations"
        hand = self.hand
        # Steps are measured in q (rad or m), rotations (rad) and translations in units of
        # the object's size: x = scale x̃.
        scale = np.concatenate([np.ones(hand.nq), self.pose.scales])
        for _ in range(max_iterations):
            g, A, B = self.gradient(state)
            if g is None or B is None:
                reason = "not_differentiable"
                break
            d = ascent_direction(g * scale, A * scale, state.q, hand.lower, hand.upper, B * scale)
            norm = float(np.linalg.norm(d))
            if norm <= STATIONARY_RTOL * float(np.linalg.norm(g * scale)) or norm == 0.0:
                reason = "stationary"
                break
            u = scale * d / norm
            slope = float(g @ u)
            t = step
            accepted = None
            while t >= min_step:
                trial = self.project(state, t * u)
                if trial is not None and trial.value >= state.value + ARMIJO * t * slope:
                    if trial.value > state.value:
                        accepted = trial
                        break
                t *= 0.5
            if accepted is None:
                reason = "no_improvement"
                break
            gain = accepted.value - state.value
            state = accepted
            path.append(self._iterate(state, t))
            if gain <= rtol * abs(state.value):
                reason = "small_improvement"
                break
            step = max(min(2 * t, 1.0), min_step)
        return RefineResult(
            path=tuple(path),
            objective=self.objective.name,
            pose_dofs=tuple(d.name for d in self.pose.dofs),
            reason=reason,
            grasp=state.grasp,
            quality=state.result,
            obj=state.obj,
            evaluations=self.evaluations,
            gradients=self.gradients,
            tolerance=self.opts.tolerance,
            detail=self.reason if reason == "not_differentiable" else "",
            _scene=self.detector,
        )

    @staticmethod
    def _iterate(state: State, step: float) -> RefineIterate:
        q = np.array(state.q)
        xi = np.array(state.xi)
        pose = np.array(state.obj.pose)
        for a in (q, xi, pose):
            a.setflags(write=False)
        return RefineIterate(q, pose, xi, state.value, state.contacts, step)


def _objective_arguments(
    objective: str, load: object, effort_limits: object, grip_settings: object
) -> None:
    """A capacity objective has a load; the quality index takes no load arguments."""
    if objective == "capacity":
        if load is None:
            raise InvalidInputError(
                'load: objective="capacity" needs the load whose capacity is raised (a '
                "ph.Load or wrenches)"
            )
        if grip_settings is not None and not isinstance(grip_settings, GripSettings):
            raise InvalidInputError(
                f"grip_settings must be GripSettings, got {summary(grip_settings)}"
            )
        return
    given = [
        name
        for name, value in (
            ("load", load), ("effort_limits", effort_limits), ("grip_settings", grip_settings)
        )
        if value is not None
    ]  # fmt: skip
    if given:
        raise InvalidInputError(
            f'{", ".join(given)}: only objective="capacity" takes them (the quality index '
            "has f_min, f_max and kappa)"
        )


def _closing_rate(hand: Hand, direction: ArrayLike | None) -> FloatArray:
    if direction is None:
        if hand.closing_direction is None:
            raise InvalidInputError(
                f'hand "{hand.name}" has no default closing direction; pass direction= '
                f"({hand.nq} rates, one per joint of {list(hand.joint_names)})"
            )
        return np.array(hand.closing_direction, dtype=float)
    try:
        d = np.array(direction, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"direction is not a vector of numbers: {summary(direction)}"
        ) from None
    if d.shape != (hand.nq,) or not np.isfinite(d).all() or not d.any():
        raise InvalidInputError(
            f"direction must be {hand.nq} finite rates, not all zero (one per joint of "
            f'hand "{hand.name}"), got {summary(direction)}'
        )
    return d


def _positive(value: object, what: str, allow_zero: bool = False) -> float:
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise InvalidInputError(f"{what} is not a number: {summary(value)}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} is not a number: {summary(value)}") from None
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise InvalidInputError(f"{what} = {x} must be a positive finite number")
    return x


def _positive_int(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InvalidInputError(f"{what} = {summary(value)} must be a positive integer")
    return int(value)
