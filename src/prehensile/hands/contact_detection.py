"""Contacts from geometry: where a hand at q touches an object, and closing a hand until it does.

:func:`find_contacts` places the hand's collision geometry (Pinocchio's ``GeometryModel``,
``pin.updateGeometryPlacements``) and asks coal for the signed distance from the object to
each geometry. Every geometry within ``tolerance`` gives a :class:`DetectedContact`: the
witness point on the object's surface, the unit normal pointing INTO the object (Eq. 1), the
link, and the signed distance, negative when the hand penetrates the object (the depth is
reported, never hidden). Its ``contact`` is a :class:`~prehensile.Contact` ready for
:meth:`prehensile.Hand.grasp`.

:func:`close_hand` is GraspIt!'s auto-grasp: from ``q_open`` every actuated DoF moves along
a closing direction at its own rate; a DoF stops as soon as any link it moves touches the
object (so coupled joints, driven by one DoF, stop together, and a finger whose tip touches
stops whole), or when it reaches a joint limit. Motion is advanced conservatively (the next
step is the current clearance over a bound on the speed of the moving geometry) and the
first contact is located by bisection on the signed distance, so that the hand stops with
every touching geometry at a distance in [0, ``tolerance``].

Hand collision meshes (``BVHModelOBBRSS``, e.g. the Panda palm) are used through their
convex hulls, so that coal's distance to them is signed. Self-collisions of the hand are
not checked.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, overload

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..model.contact import Contact
from ..errors import InvalidInputError, PenetrationError
from .objects import GraspObject, _coal_convex, _hull

if TYPE_CHECKING:
    from .hand import Hand

#: A hand geometry this close to the object (m) touches it.
DEFAULT_TOLERANCE = 1e-4

#: Bound on distance evaluations in one :func:`close_hand` (marching and bisection).
DEFAULT_MAX_ITERATIONS = 500

#: GJK / EPA tolerance handed to coal (m); well below any useful contact tolerance.
GJK_TOLERANCE = 1e-9

#: Witness points closer than this (m) give no direction; the normal comes from elsewhere.
MIN_DIRECTION = 1e-12

#: Bisection stops refining when the bracket is this small relative to the travel.
BISECTION_RTOL = 1e-14

#: Why a DoF stopped in :func:`close_hand`.
StopReason = Literal["contact", "limit", "iterations", "not moved"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, eq=False)
class DetectedContact:
    """One hand geometry near the object.

    Attributes:
        contact: The contact for grasp analysis: the point on the object's surface, the
            normal into the object, the link, the friction and model asked for.
        link: The hand link the geometry belongs to.
        geometry: Name of the collision geometry (Pinocchio's ``GeometryObject.name``).
        distance: Signed distance (m) between the geometry and the object: > 0 a gap,
            < 0 penetration.
        hand_point: The witness point on the hand geometry (world frame); ``hand_point −
            contact.position`` is ``distance`` times the outward normal.
    """

    contact: Contact
    link: str
    geometry: str
    distance: float
    hand_point: NDArray[np.float64]

    @property
    def depth(self) -> float:
        """Penetration depth (m): −distance if the geometry penetrates the object, else 0."""
        return max(0.0, -self.distance)

    @property
    def penetrating(self) -> bool:
        """Whether the geometry penetrates the object: distance below −:data:`GJK_TOLERANCE`.

        coal resolves signed distances to about its GJK/EPA tolerance, so a geometry exactly
        on the surface may come out a few 1e-11 m negative; that is touching, not
        penetrating.
        """
        return self.distance < -GJK_TOLERANCE

    @property
    def point(self) -> NDArray[np.float64]:
        """The contact point on the object's surface (world frame)."""
        return self.contact.position

    @property
    def normal(self) -> NDArray[np.float64]:
        """Unit normal into the object at ``point`` (world frame)."""
        return self.contact.normal


@dataclass(frozen=True, eq=False)
class ContactReport(Sequence[DetectedContact]):
    """The contacts :func:`find_contacts` found, a sequence of :class:`DetectedContact`.

    Attributes:
        detected: The detected contacts, in the order of the hand's collision geometries.
        tolerance: The distance (m) under which a geometry counted as touching.
        penetration_tolerance: Depth (m) beyond which :attr:`penetrating` lists a contact.
    """

    detected: tuple[DetectedContact, ...]
    tolerance: float
    penetration_tolerance: float = 0.0

    @property
    def contacts(self) -> list[Contact]:
        """The contacts as :class:`~prehensile.Contact` (for :meth:`Hand.grasp`)."""
        return [d.contact for d in self.detected]

    @property
    def links(self) -> tuple[str, ...]:
        """The links in contact, without repeats, in order."""
        return tuple(dict.fromkeys(d.link for d in self.detected))

    @property
    def penetrating(self) -> tuple[DetectedContact, ...]:
        """The contacts deeper than ``penetration_tolerance`` inside the object."""
        return tuple(d for d in self.detected if d.depth > self.penetration_tolerance)

    @property
    def max_depth(self) -> float:
        """Largest penetration depth (m), 0 if nothing penetrates."""
        return max((d.depth for d in self.detected), default=0.0)

    def by_link(self) -> dict[str, DetectedContact]:
        """The nearest detected contact of each link."""
        out: dict[str, DetectedContact] = {}
        for d in self.detected:
            if d.link not in out or d.distance < out[d.link].distance:
                out[d.link] = d
        return out

    @overload
    def __getitem__(self, i: int) -> DetectedContact: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[DetectedContact, ...]: ...

    def __getitem__(self, i: int | slice) -> DetectedContact | tuple[DetectedContact, ...]:
        """The i-th detected contact (or a slice of them)."""
        return self.detected[i]

    def __len__(self) -> int:
        return len(self.detected)

    def __iter__(self) -> Iterator[DetectedContact]:
        return iter(self.detected)

    def summary(self) -> str:
        """One line per contact: link, distance or depth, point and normal."""
        if not self.detected:
            return f"no hand geometry within {self.tolerance:g} m of the object"
        lines = []
        for d in self.detected:
            gap = f"penetrates by {d.depth:.3g} m" if d.penetrating else f"gap {d.distance:.3g} m"
            lines.append(
                f"{d.link} ({d.geometry}): {gap}, point {np.round(d.point, 6).tolist()}, "
                f"normal {np.round(d.normal, 6).tolist()}"
            )
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class FingerOutcome:
    """What one finger did in :func:`close_hand`.

    Attributes:
        fingertip: The fingertip link naming the finger.
        links: The links of the finger (those its joints move).
        touched: Whether some link of the finger touches the object at the end.
        contact_links: The finger's links in contact.
        reasons: Why each DoF moving the finger stopped, by actuated joint name.
    """

    fingertip: str
    links: tuple[str, ...]
    touched: bool
    contact_links: tuple[str, ...]
    reasons: dict[str, StopReason]


@dataclass(frozen=True, eq=False)
class CloseResult:
    """The outcome of :func:`close_hand`.

    Attributes:
        q: Actuated configuration where the hand stopped (``hand.joint_names`` order).
        q_open: The configuration it started from.
        direction: The closing direction used.
        contacts: :func:`find_contacts` at ``q`` with the same tolerance.
        fingers: One :class:`FingerOutcome` per fingertip, by fingertip name.
        stopped_by: Why each actuated DoF stopped, by joint name: ``"contact"`` (a link it
            moves touches), ``"limit"`` (a joint limit), ``"iterations"`` (the evaluation
            budget ran out) or ``"not moved"`` (zero rate in ``direction``).
        iterations: Distance evaluations used (marching steps and bisection).
        tolerance: Every touching geometry ends at a distance in [0, tolerance] (m).
    """

    q: NDArray[np.float64]
    q_open: NDArray[np.float64]
    direction: NDArray[np.float64]
    contacts: ContactReport
    fingers: dict[str, FingerOutcome]
    stopped_by: dict[str, StopReason]
    iterations: int
    tolerance: float

    @property
    def touched(self) -> tuple[str, ...]:
        """Fingertips whose finger touches the object."""
        return tuple(f for f, o in self.fingers.items() if o.touched)

    @property
    def untouched(self) -> tuple[str, ...]:
        """Fingertips whose finger does not touch the object."""
        return tuple(f for f, o in self.fingers.items() if not o.touched)

    @property
    def all_touched(self) -> bool:
        """Whether every finger touches the object."""
        return all(o.touched for o in self.fingers.values())

    @property
    def converged(self) -> bool:
        """Whether every DoF stopped for a reason other than the evaluation budget."""
        return "iterations" not in self.stopped_by.values()

    def summary(self) -> str:
        """A few lines saying which fingers touched, and why the others stopped."""
        lines = [
            f"closed in {self.iterations} distance evaluations; "
            f"{len(self.touched)} of {len(self.fingers)} fingers touch the object"
        ]
        for tip, o in self.fingers.items():
            if o.touched:
                lines.append(f"  {tip}: touches with {', '.join(o.contact_links)}")
            else:
                why: list[str] = sorted(set(o.reasons.values())) or ["no DoF moves it"]
                lines.append(f"  {tip}: does not touch (stopped by: {', '.join(why)})")
        return "\n".join(lines)


# ====================================================================== hand geometry


class ContactDetector:
    """A hand's collision geometry prepared for repeated contact queries.

    :func:`find_contacts` and :func:`close_hand` prepare it on every call (the convex hulls
    of mesh geometry are the costly part); planning code that queries one hand many times
    makes one detector and calls its methods instead. A detector keeps its own
    ``pin.Data``, so one detector must not be used from two threads at once.

    Args:
        hand: The hand.
    """

    def __init__(self, hand: Hand) -> None:
        self.hand = hand
        self.model = hand.model
        self.data = hand.model.createData()
        self.gmodel = hand.collision_model
        self.gdata = self.gmodel.createData()
        objects = list(self.gmodel.geometryObjects)
        self.names = [g.name for g in objects]
        self.links = [self.model.frames[g.parentFrame].name for g in objects]
        self.joints = [int(g.parentJoint) for g in objects]
        self.geometries = [_signed_geometry(g.geometry, g.name) for g in objects]
        # Radius of a sphere about each geometry's origin containing it (speed bounds).
        self.radii = np.array([_radius(g) for g in self.geometries])
        self.request = coal.DistanceRequest()
        self.request.gjk_tolerance = GJK_TOLERANCE
        self.request.epa_tolerance = GJK_TOLERANCE
        self.request.enable_signed_distance = True
        self.obj: GraspObject | None = None

    def find_contacts(self, q: ArrayLike, obj: GraspObject, **options: Any) -> ContactReport:
        """:func:`find_contacts` for this detector's hand (same options)."""
        return find_contacts(self.hand, q, obj, detector=self, **options)

    def close(self, q_open: ArrayLike, obj: GraspObject, **options: Any) -> CloseResult:
        """:func:`close_hand` for this detector's hand (same options)."""
        return close_hand(self.hand, q_open, obj, detector=self, **options)

    def _with(self, hand: Hand, obj: GraspObject) -> ContactDetector:
        if not isinstance(obj, GraspObject):
            raise InvalidInputError(
                f"the object must be a prehensile object (Sphere, Box, Cylinder, Capsule, "
                f"ConvexHull, Mesh), got {type(obj).__name__}"
            )
        if hand is not self.hand:
            raise InvalidInputError(
                f'this detector was made for hand "{self.hand.name}", not "{hand.name}"'
            )
        self.obj = obj
        return self

    def _place(self, q_full: NDArray[np.float64], jacobians: bool = False) -> None:
        if jacobians:
            pin.computeJointJacobians(self.model, self.data, q_full)
        else:
            pin.forwardKinematics(self.model, self.data, q_full)
        pin.updateGeometryPlacements(self.model, self.data, self.gmodel, self.gdata)

    def _distance(
        self, i: int
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Signed distance, object point, hand point and normal into the object."""
        obj = self.obj
        assert obj is not None  # set by _with
        M = self.gdata.oMg[i]
        res = coal.DistanceResult()
        d = float(
            coal.distance(obj.geometry, obj.transform, self.geometries[i], M, self.request, res)
        )
        p_obj = np.array(res.getNearestPoint1())
        p_hand = np.array(res.getNearestPoint2())
        gap = p_hand - p_obj
        span = float(np.linalg.norm(gap))
        if not obj.is_convex:
            # coal's distance to a triangle soup is to its surface: the sign comes from
            # whether the hand's witness point lies inside the closed mesh.
            inside = bool(obj.contains(p_hand[None])[0]) and d > 0
            if inside:
                d = -d
            if span > MIN_DIRECTION:
                normal = (gap if inside or d < 0 else -gap) / span
                return d, p_obj, p_hand, normal
            return d, p_obj, p_hand, self._fallback_normal(p_obj, res)
        # The object's own normal where its surface has one (a face, a smooth patch): exact
        # even when the witness points coincide.
        outward = obj.surface_normal(p_obj)
        if outward is not None:
            return d, p_obj, p_hand, -outward
        # At an edge or corner, coal's normal: from the object to the hand geometry
        # (outward), for a gap and for penetration alike.
        n = np.array(res.normal, dtype=float)
        norm = float(np.linalg.norm(n))
        if np.isfinite(norm) and norm > MIN_DIRECTION:
            return d, p_obj, p_hand, -n / norm
        if span > MIN_DIRECTION:
            return d, p_obj, p_hand, (-gap if d >= 0 else gap) / span
        return d, p_obj, p_hand, self._fallback_normal(p_obj, res)

    def _fallback_normal(
        self, p_obj: NDArray[np.float64], res: coal.DistanceResult
    ) -> NDArray[np.float64]:
        obj = self.obj
        assert obj is not None  # set by _with
        faces = obj.faces
        vertices = obj.vertices
        if faces is not None and vertices is not None and 0 <= int(res.b1) < len(faces):
            tri = vertices[faces[int(res.b1)]]
            outward = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            n = -(obj.rotation @ outward)
        else:
            n = obj.position - p_obj
        norm = float(np.linalg.norm(n))
        if norm <= MIN_DIRECTION:
            raise InvalidInputError(
                f"{obj.name}: no contact normal can be found at {p_obj.tolist()}"
            )
        return n / norm

    def _speeds(self, velocity: NDArray[np.float64], which: Sequence[int]) -> NDArray[np.float64]:
        """Bounds on the speed of any point of each geometry (after ``place(jacobians=True)``)."""
        out = np.zeros(len(which))
        joint_twist: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        for k, i in enumerate(which):
            j = self.joints[i]
            if j == 0:
                continue
            if j not in joint_twist:
                J = pin.getJointJacobian(self.model, self.data, j, _LWA)
                twist = J @ velocity
                joint_twist[j] = (twist[:3], twist[3:])
            v, w = joint_twist[j]
            r = self.gdata.oMg[i].translation - self.data.oMi[j].translation
            v_origin = v + np.cross(w, r)
            out[k] = np.linalg.norm(v_origin) + np.linalg.norm(w) * self.radii[i]
        return out


def _signed_geometry(geometry: coal.CollisionGeometry, name: str) -> coal.CollisionGeometry:
    """The geometry itself, or the convex hull of a mesh (coal signs distances to convexes)."""
    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.array([geometry.vertex(i) for i in range(geometry.num_vertices)])
        corners, faces, _ = _hull(vertices, f"collision mesh {name}")
        geometry = _coal_convex(corners, faces)
    geometry.computeLocalAABB()
    return geometry


def _radius(geometry: coal.CollisionGeometry) -> float:
    return float(np.linalg.norm(geometry.aabb_center) + geometry.aabb_radius)


# ====================================================================== find_contacts


def find_contacts(
    hand: Hand,
    q: ArrayLike,
    obj: GraspObject,
    tolerance: float = DEFAULT_TOLERANCE,
    links: Sequence[str] | None = None,
    friction: float = 0.5,
    model: str = "point_with_friction",
    all_links: bool = False,
    torsional_friction: float = 0.0,
    check_limits: bool = True,
    detector: ContactDetector | None = None,
) -> ContactReport:
    """The contacts between a hand at configuration q and an object.

    Every collision geometry of the hand whose signed distance to the object is at most
    ``tolerance`` gives a contact at the witness point on the object's surface, with the
    unit normal into the object. Penetrating geometries are included, with their depth.

    Args:
        hand: The hand.
        q: Actuated configuration (``hand.joint_names`` order).
        obj: The object (:class:`~prehensile.Sphere`, :class:`~prehensile.Box`, ...).
        tolerance: A geometry within this distance (m) of the object touches it.
        links: Only the geometry of these links is considered (all links if None).
        friction: Coulomb μ of the contacts.
        model: Contact model of the contacts (see :class:`~prehensile.Contact`).
        all_links: One contact per touching collision geometry, instead of one per link
            (the link's nearest geometry).
        torsional_friction: μ_t (m) for ``soft_finger`` contacts.
        check_limits: If False, a q outside the joint limits is accepted.
        detector: A :class:`ContactDetector` of this hand to reuse (one is made if None).

    Returns:
        A :class:`ContactReport` (a sequence of :class:`DetectedContact`; ``.contacts`` are
        :class:`~prehensile.Contact` objects for :meth:`Hand.grasp`).

    Raises:
        ConfigurationError: for a bad q.
        NameNotFoundError: for a name in ``links`` that is not a link of the hand.
        InvalidInputError: for a negative or non-finite tolerance, or an object that is not
            a prehensile object.
        ContactError: for a bad friction or contact model.
    """
    tol = _tolerance(tolerance)
    scene = (detector or ContactDetector(hand))._with(hand, obj)
    z = hand.check_configuration(q, check_limits)
    keep = None if links is None else {hand.model.frames[hand.frame_id(n)].name for n in links}
    scene._place(hand.q_full(z))
    found: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]
    found = []
    for i, link in enumerate(scene.links):
        if keep is not None and link not in keep:
            continue
        d, p_obj, p_hand, n = scene._distance(i)
        if d <= tol:
            found.append((d, i, p_obj, p_hand, n))
    if not all_links:
        nearest: dict[str, tuple[float, int]] = {}
        for d, i, *_ in found:
            link = scene.links[i]
            if link not in nearest or d < nearest[link][0]:
                nearest[link] = (d, i)
        chosen = {i for _, i in nearest.values()}
        found = [f for f in found if f[1] in chosen]
    detected = []
    for d, i, p_obj, p_hand, n in found:
        link = scene.links[i]
        name = scene.names[i] if all_links else link
        contact = Contact(
            p_obj,
            n,
            friction=friction,
            model=model,
            link=link,
            torsional_friction=torsional_friction,
            name=name,
        )
        p_hand.setflags(write=False)
        detected.append(DetectedContact(contact, link, scene.names[i], d, p_hand))
    return ContactReport(tuple(detected), tol, tol)


# ====================================================================== close_hand


def close_hand(
    hand: Hand,
    q_open: ArrayLike,
    obj: GraspObject,
    direction: ArrayLike | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    friction: float = 0.5,
    model: str = "point_with_friction",
    detector: ContactDetector | None = None,
) -> CloseResult:
    """Close the hand from ``q_open`` until its fingers touch the object (auto-grasp).

    Every actuated DoF k moves at rate ``direction[k]``; it stops when a link it moves
    comes within ``tolerance`` of the object (coupled joints, one DoF, stop together; all
    DoF of a finger stop when its tip touches) or when a joint it drives reaches a limit.
    The first contact is bracketed by conservative advancement and located by bisection on
    the signed distance, so each touching geometry ends at a distance in [0, tolerance].

    Args:
        hand: The hand.
        q_open: Start configuration, inside the joint limits and apart from the object.
        obj: The object.
        direction: Closing direction in the actuated DoF (``hand.closing_direction`` if
            None); only its signs and ratios matter.
        tolerance: Contact tolerance (m), as in :func:`find_contacts`.
        max_iterations: Bound on distance evaluations; DoF still moving when it runs out are
            reported as stopped by ``"iterations"``.
        friction: Coulomb μ of the contacts reported.
        model: Contact model of the contacts reported.
        detector: A :class:`ContactDetector` of this hand to reuse (one is made if None).

    Returns:
        A :class:`CloseResult`: q at first contact, the contacts there, and which fingers
        touched and which did not (and why).

    Raises:
        ConfigurationError: for a bad ``q_open``.
        PenetrationError: if the hand already penetrates the object deeper than
            ``tolerance`` at ``q_open`` (names the link and the depth).
        InvalidInputError: for a missing, zero or mis-sized direction, a bad tolerance or
            iteration bound, or an object that is not a prehensile object.
    """
    tol = _tolerance(tolerance)
    if not isinstance(max_iterations, int | np.integer) or max_iterations < 1:
        raise InvalidInputError(f"max_iterations = {max_iterations!r} must be a positive integer")
    z0 = hand.check_configuration(q_open)
    rate = _direction(hand, direction)
    scene = (detector or ContactDetector(hand))._with(hand, obj)
    S = hand.coupling
    n_geom = len(scene.names)

    # Which actuated DoF move each geometry: those driving a joint on its path to the root.
    moves = np.zeros((n_geom, hand.nq), dtype=bool)
    for i, j in enumerate(scene.joints):
        rows = [int(s) - 1 for s in scene.model.supports[j] if int(s) > 0]
        if rows:
            moves[i] = (S[rows] != 0).any(axis=0)

    scene._place(hand.q_full(z0))
    start = [scene._distance(i)[0] for i in range(n_geom)]
    worst = int(np.argmin(start)) if n_geom else -1
    if n_geom and start[worst] < -tol:
        raise PenetrationError(scene.links[worst], -start[worst], "at q_open, where closing starts")

    reasons: dict[int, StopReason] = {k: "not moved" for k in range(hand.nq) if rate[k] == 0}
    active = np.array([rate[k] != 0 for k in range(hand.nq)])
    # Geometries already touching at q_open stop the DoF that move them.
    _stop_touching(np.array(start) <= tol, moves, active, reasons)
    z = z0.copy()
    budget = [max_iterations - 1]

    while active.any():
        velocity_z = np.where(active, rate, 0.0)
        t_limit, limited = _limit_time(hand, z, velocity_z)
        moving = [i for i in range(n_geom) if (moves[i] & active).any()]
        if not moving:
            # Nothing an active DoF moves can touch: run to the limits.
            z = z + t_limit * velocity_z
            for k in limited:
                reasons[k] = "limit"
                active[k] = False
            continue
        t_hit, near = _first_contact(scene, hand, z, velocity_z, moving, t_limit, tol, budget)
        if t_hit is None:  # budget exhausted
            for dof in np.flatnonzero(active):
                reasons[int(dof)] = "iterations"
            break
        z = np.clip(z + t_hit * velocity_z, hand.lower, hand.upper)
        touching = np.zeros(n_geom, dtype=bool)
        touching[[i for i, hit in zip(moving, near, strict=True) if hit]] = True
        if touching.any():
            _stop_touching(touching, moves, active, reasons)
        else:
            for k in limited:
                reasons[k] = "limit"
                active[k] = False

    contacts = find_contacts(hand, z, obj, tol, friction=friction, model=model, detector=scene)
    stopped_by = {hand.joint_names[k]: reasons.get(k, "limit") for k in range(hand.nq)}
    fingers = _fingers(hand, scene, moves, contacts, stopped_by)
    z.setflags(write=False)
    z_open = z0.copy()
    z_open.setflags(write=False)
    return CloseResult(
        q=z,
        q_open=z_open,
        direction=rate,
        contacts=contacts,
        fingers=fingers,
        stopped_by=stopped_by,
        iterations=max_iterations - budget[0],
        tolerance=tol,
    )


def _stop_touching(
    touching: NDArray[np.bool_],
    moves: NDArray[np.bool_],
    active: NDArray[np.bool_],
    reasons: dict[int, StopReason],
) -> None:
    if not touching.any():
        return
    for k in np.flatnonzero(moves[touching].any(axis=0) & active):
        active[k] = False
        reasons[int(k)] = "contact"


def _first_contact(
    scene: ContactDetector,
    hand: Hand,
    z: NDArray[np.float64],
    velocity_z: NDArray[np.float64],
    moving: list[int],
    t_limit: float,
    tol: float,
    budget: list[int],
) -> tuple[float | None, list[bool]]:
    """The first t in [0, t_limit] where a moving geometry comes within tol, or t_limit.

    Returns (t, which moving geometries touch at t), or (None, []) when the budget of
    distance evaluations runs out.
    """
    velocity_full = hand.coupling @ velocity_z

    def evaluate(t: float, jacobians: bool) -> list[float] | None:
        if budget[0] <= 0:
            return None
        budget[0] -= 1
        scene._place(hand.q_full(z + t * velocity_z), jacobians)
        return [scene._distance(i)[0] for i in moving]

    t_lo = 0.0
    d_lo = evaluate(0.0, True)
    if d_lo is None:
        return None, []
    while True:
        f_lo = min(d_lo)
        if f_lo <= tol:
            return t_lo, [d <= tol for d in d_lo]
        if t_lo >= t_limit:
            return t_limit, [False] * len(d_lo)
        # Conservative advancement: no point of geometry i moves faster than speeds[i], so
        # none can close its gap d_i before d_i / speeds[i] (to first order in t).
        speeds = scene._speeds(velocity_full, moving)
        with np.errstate(divide="ignore"):
            times = np.where(speeds > 0, (np.array(d_lo) - 0.5 * tol) / speeds, np.inf)
        step = float(times.min())
        t_hi = min(t_limit, t_lo + max(step, 0.0))
        d_hi = evaluate(t_hi, True)
        if d_hi is None:
            return None, []
        if min(d_hi) >= 0.0:
            t_lo, d_lo = t_hi, d_hi
            continue
        # Overshot: the gap closed between t_lo (> tol) and t_hi (< 0); bisect on the signed
        # distance for a t with every gap in [0, tol].
        scale = max(t_hi, 1.0)
        while True:
            t_mid = 0.5 * (t_lo + t_hi)
            d_mid = evaluate(t_mid, False)
            if d_mid is None:
                return None, []
            f_mid = min(d_mid)
            if 0.0 <= f_mid <= tol:
                return t_mid, [d <= tol for d in d_mid]
            if t_hi - t_lo <= BISECTION_RTOL * scale:
                # The gap jumps across [0, tol] (tol below what coal resolves here): stop on
                # the side without penetration, the nearest geometries touching.
                f = min(d_lo)
                return t_lo, [d <= f + tol for d in d_lo]
            if f_mid > tol:
                t_lo, d_lo = t_mid, d_mid
            else:
                t_hi = t_mid


def _limit_time(
    hand: Hand, z: NDArray[np.float64], velocity_z: NDArray[np.float64]
) -> tuple[float, list[int]]:
    """Time until the first joint limit along z + t v, and the DoF that reach it then."""
    times = np.full(hand.nq, np.inf)
    for k in np.flatnonzero(velocity_z):
        v = velocity_z[k]
        bound = hand.upper[k] if v > 0 else hand.lower[k]
        if np.isfinite(bound):
            times[k] = max(0.0, (bound - z[k]) / v)
    # Joints driven by several DoF at once have limits of their own (Hand._mixed_rows).
    mixed: list[tuple[float, list[int]]] = []
    S, off = hand.coupling, hand.offset
    for r in hand.mixed_rows:
        rate = float(S[r] @ velocity_z)
        if rate == 0:
            continue
        value = float(S[r] @ z + off[r])
        bound = hand.full_upper[r] if rate > 0 else hand.full_lower[r]
        if np.isfinite(bound):
            drivers = [int(k) for k in np.flatnonzero((S[r] != 0) & (velocity_z != 0))]
            mixed.append((max(0.0, (bound - value) / rate), drivers))
    t = min([float(times.min()), *(m[0] for m in mixed)])
    if not np.isfinite(t):
        raise InvalidInputError(
            "the closing direction moves a joint without limits; give a direction that only "
            "moves joints with finite limits"
        )
    hit = {int(k) for k in np.flatnonzero(times <= t)}
    for tm, drivers in mixed:
        if tm <= t:
            hit.update(drivers)
    return t, sorted(hit)


def _fingers(
    hand: Hand,
    scene: ContactDetector,
    moves: NDArray[np.bool_],
    contacts: ContactReport,
    stopped_by: dict[str, StopReason],
) -> dict[str, FingerOutcome]:
    model = hand.model
    touching = set(contacts.links)
    out = {}
    for tip in hand.fingertips:
        tip_joint = model.frames[hand.frame_id(tip)].parentJoint
        chain = {int(s) for s in model.supports[tip_joint] if int(s) > 0}
        links = tuple(
            link for link in hand.links if model.frames[hand.frame_id(link)].parentJoint in chain
        )
        dofs = np.flatnonzero((hand.coupling[[j - 1 for j in sorted(chain)]] != 0).any(axis=0))
        reasons = {hand.joint_names[k]: stopped_by[hand.joint_names[k]] for k in dofs}
        in_contact = tuple(link for link in links if link in touching)
        out[tip] = FingerOutcome(tip, links, bool(in_contact), in_contact, reasons)
    return out


def _tolerance(tolerance: float) -> float:
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise InvalidInputError(f"tolerance is not a number: {tolerance!r}") from None
    if not np.isfinite(tol) or tol <= 0:
        raise InvalidInputError(f"tolerance = {tol} must be a positive distance (m)")
    return tol


def _direction(hand: Hand, direction: ArrayLike | None) -> NDArray[np.float64]:
    if direction is None:
        if hand.closing_direction is None:
            raise InvalidInputError(
                f'hand "{hand.name}" has no default closing direction; pass direction= '
                f"({hand.nq} rates, one per joint of {list(hand.joint_names)})"
            )
        d = np.array(hand.closing_direction, dtype=float)
    else:
        try:
            d = np.array(direction, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"direction is not a vector of numbers: {direction!r}"
            ) from None
    if d.shape != (hand.nq,) or not np.isfinite(d).all():
        raise InvalidInputError(
            f'direction must be {hand.nq} finite rates (one per joint of hand "{hand.name}": '
            f"{', '.join(hand.joint_names)}), got {d.tolist()}"
        )
    if not d.any():
        raise InvalidInputError("direction is zero: no DoF would move")
    d.setflags(write=False)
    return d
