"""Closing a hand until it touches an object: :func:`close_hand` (auto-grasp).

GraspIt!'s auto-grasp: from ``q_open`` every actuated DoF moves along a closing direction at
its own rate; a DoF stops as soon as any link it moves touches the object (so coupled joints,
driven by one DoF, stop together, and a finger whose tip touches stops whole), or when it
reaches a joint limit. Motion is advanced conservatively (the next step is the current
clearance over a bound on the speed of the moving geometry) and the first contact is located
by bisection on the signed distance, so that the hand stops with every touching geometry at a
distance in [0, ``tolerance``]. Geometry that no DoF moves (a palm, a fixed jaw) stops nothing,
but its contacts at the stop are reported with the others. The contacts' friction and model,
the tolerance and the links whose geometry counts are :class:`~prehensile.ContactOptions`, the
same as :func:`~prehensile.find_contacts` takes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, PenetrationError
from .collision import HandCollision
from .contact_detection import detect, selected_geometries
from .contact_options import ContactOptions
from .contact_report import CloseResult, ContactReport, FingerOutcome, StopReason
from .hand_model import HandModel
from .objects import GraspObject

#: Bound on distance evaluations in one :func:`close_hand` (marching and bisection).
DEFAULT_MAX_ITERATIONS = 500

#: Bisection stops refining when the bracket is this small relative to the travel.
BISECTION_RTOL = 1e-14


def close_hand(
    hand: HandModel,
    q_open: ArrayLike,
    obj: GraspObject,
    direction: ArrayLike | None = None,
    options: ContactOptions | None = None,
    *,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    detector: HandCollision | None = None,
    **contact_options: Any,
) -> CloseResult:
    """Close the hand from ``q_open`` until its fingers touch the object (auto-grasp).

    Every actuated DoF k moves at rate ``direction[k]``; it stops when a link it moves
    comes within ``tolerance`` of the object (coupled joints, one DoF, stop together; all
    DoF of a finger stop when its tip touches) or when a joint it drives reaches a limit.
    The first contact is bracketed by conservative advancement and located by bisection on
    the signed distance, so each touching geometry ends at a distance in [0, tolerance].
    The contacts reported are those of :func:`find_contacts` at the final configuration
    with the same options: links that no DoF moves (a palm, a fixed jaw) included.

    Args:
        hand: The hand.
        q_open: Start configuration, apart from the object (and inside the joint limits
            unless ``check_limits`` is False).
        obj: The object.
        direction: Closing direction in the actuated DoF (``hand.closing_direction`` if
            None); only its signs and ratios matter.
        options: A :class:`~prehensile.ContactOptions` (the defaults if None): the
            tolerance, the contacts' friction and model, the links whose geometry counts,
            and whether ``q_open`` may lie outside the joint limits.
        max_iterations: Bound on distance evaluations; DoF still moving when it runs out are
            reported as stopped by ``"iterations"``.
        detector: A :class:`~prehensile.ContactDetector` (or any
            :class:`~prehensile.hands.collision.HandCollision`) of this hand to reuse; one is
            made if None.
        **contact_options: Fields of :class:`~prehensile.ContactOptions` given by keyword,
            over ``options``, as for :func:`find_contacts`: ``tolerance``, ``friction``,
            ``model``, ``torsional_friction``, ``links``, ``all_links``, ``check_limits``.

    Returns:
        A :class:`CloseResult`: q at first contact, the contacts there, which fingers
        touched and which did not (and why), and the links in contact that no DoF moves.

    Raises:
        ConfigurationError: for a bad ``q_open``.
        PenetrationError: if the hand already penetrates the object deeper than
            ``tolerance`` at ``q_open`` (names the link and the depth).
        InvalidInputError: for a missing, zero or mis-sized direction, a bad option or
            iteration bound, or an object that is not a prehensile object.
        ContactError: for a bad friction or contact model.
        NameNotFoundError: for a name in ``links`` that is not a link of the hand.
    """
    opts = ContactOptions.of(options, contact_options)
    tol = opts.tolerance
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, int | np.integer)
        or max_iterations < 1
    ):
        raise InvalidInputError(f"max_iterations = {max_iterations!r} must be a positive integer")
    z0 = hand.check_configuration(q_open, opts.check_limits)
    rate = _direction(hand, direction)
    scene = (detector or HandCollision(hand)).bind(hand, obj)
    chosen = selected_geometries(hand, scene, opts.links)
    S = hand.coupling
    n_geom = len(scene.names)

    # Which actuated DoF move each geometry: those driving a joint on its path to the root.
    moves = np.zeros((n_geom, hand.nq), dtype=bool)
    for i, j in enumerate(scene.joints):
        rows = [int(s) - 1 for s in scene.model.supports[j] if int(s) > 0]
        if rows:
            moves[i] = (S[rows] != 0).any(axis=0)

    scene.place(hand.q_full(z0))
    start = np.full(n_geom, np.inf)
    for i in chosen:
        start[i] = scene.distance(i)[0]
    worst = int(np.argmin(start)) if chosen else -1
    if chosen and start[worst] < -tol:
        raise PenetrationError(scene.links[worst], -start[worst], "at q_open, where closing starts")

    reasons: dict[int, StopReason] = {k: "not moved" for k in range(hand.nq) if rate[k] == 0}
    active = np.array([rate[k] != 0 for k in range(hand.nq)])
    # Geometries already touching at q_open stop the DoF that move them.
    _stop_touching(start <= tol, moves, active, reasons)
    z = z0.copy()
    budget = [max_iterations - 1]

    while active.any():
        velocity_z = np.where(active, rate, 0.0)
        t_limit, limited = _limit_time(hand, z, velocity_z)
        moving = [i for i in chosen if (moves[i] & active).any()]
        if not moving:
            # Nothing an active DoF moves can touch: run to the limits.
            z = _advance(hand, z, t_limit, velocity_z)
            for k in limited:
                reasons[k] = "limit"
                active[k] = False
            continue
        t_hit, near = _first_contact(scene, hand, z, velocity_z, moving, t_limit, tol, budget)
        if t_hit is None:  # budget exhausted
            for dof in np.flatnonzero(active):
                reasons[int(dof)] = "iterations"
            break
        z = _advance(hand, z, t_hit, velocity_z)
        touching = np.zeros(n_geom, dtype=bool)
        touching[[i for i, hit in zip(moving, near, strict=True) if hit]] = True
        if touching.any():
            _stop_touching(touching, moves, active, reasons)
        else:
            for k in limited:
                reasons[k] = "limit"
                active[k] = False

    scene.place(hand.q_full(z))
    contacts = detect(scene, chosen, opts)
    stopped_by = {hand.joint_names[k]: reasons.get(k, "limit") for k in range(hand.nq)}
    fingers = _fingers(hand, scene, moves, contacts, stopped_by)
    unmoved = {scene.names[i] for i in range(n_geom) if not moves[i].any()}
    static = tuple(dict.fromkeys(d.link for d in contacts if d.geometry in unmoved))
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
        static_links=static,
        options=opts,
    )


def _advance(
    hand: HandModel, z: NDArray[np.float64], t: float, velocity_z: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Advance z by t v, within the limits it started within (the limit time's round-off).

    A DoF already outside its range (``check_limits=False``) is not pulled back into it.
    """
    return np.clip(z + t * velocity_z, np.minimum(hand.lower, z), np.maximum(hand.upper, z))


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
    scene: HandCollision,
    hand: HandModel,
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
        scene.place(hand.q_full(z + t * velocity_z), jacobians)
        return [scene.distance(i)[0] for i in moving]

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
        speeds = scene.speeds(velocity_full, moving)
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
    hand: HandModel, z: NDArray[np.float64], velocity_z: NDArray[np.float64]
) -> tuple[float, list[int]]:
    """Time until the first joint limit along z + t v, and the DoF that reach it then."""
    times = np.full(hand.nq, np.inf)
    for k in np.flatnonzero(velocity_z):
        v = velocity_z[k]
        bound = hand.upper[k] if v > 0 else hand.lower[k]
        if np.isfinite(bound):
            times[k] = max(0.0, (bound - z[k]) / v)
    # Joints driven by several DoF at once have limits of their own (``hand.mixed_rows``).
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
    hand: HandModel,
    scene: HandCollision,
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
        # The links its joints move; a fingertip that no joint moves (a fixed jaw) alone.
        links = tuple(
            link
            for link in hand.links
            if link == tip or model.frames[hand.frame_id(link)].parentJoint in chain
        )
        dofs = np.flatnonzero((hand.coupling[[j - 1 for j in sorted(chain)]] != 0).any(axis=0))
        reasons = {hand.joint_names[k]: stopped_by[hand.joint_names[k]] for k in dofs}
        in_contact = tuple(link for link in links if link in touching)
        out[tip] = FingerOutcome(tip, links, bool(in_contact), in_contact, reasons)
    return out


def _direction(hand: HandModel, direction: ArrayLike | None) -> NDArray[np.float64]:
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
