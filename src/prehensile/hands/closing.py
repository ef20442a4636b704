"""Closing a hand until it touches an object: :func:`close_hand` (auto-grasp).

GraspIt!'s auto-grasp: from ``q_open`` every actuated DoF moves along a closing direction at
its own rate; a DoF stops as soon as any link it moves touches the object (so coupled joints,
driven by one DoF, stop together, and a finger whose tip touches stops whole), or when it
reaches a joint limit (:mod:`prehensile.hands.marching`: conservative advancement, then
bisection on the signed distance, so that the hand stops with every touching geometry at a
distance in [0, ``tolerance``]). Geometry that no DoF moves (a palm, a fixed jaw) stops
nothing, but its contacts at the stop are reported with the others. The contacts' friction
and model, the tolerance, the patches and the links whose geometry counts are
:class:`~prehensile.ContactOptions`, the same as :func:`~prehensile.find_contacts` takes.

By default the object is fixed: a DoF driving coupled jaws stops on the first jaw's touch,
so the object must sit on the jaws' midline for all of them to touch. With
``slide_object=True`` it is pushed instead (:mod:`prehensile.hands.sliding`): it slides
along the first jaw's normal until every jaw touches, and the result reports the shift.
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
from .marching import BISECTION_RTOL, March, dof_moves, march
from .objects import GraspObject
from .sliding import MAX_SLIDES, coupled_jaws, finger_links, slide_step

__all__ = ["BISECTION_RTOL", "DEFAULT_MAX_ITERATIONS", "close_hand"]

#: Bound on distance evaluations in one :func:`close_hand` (marching and bisection).
DEFAULT_MAX_ITERATIONS = 500


def close_hand(
    hand: HandModel,
    q_open: ArrayLike,
    obj: GraspObject,
    direction: ArrayLike | None = None,
    options: ContactOptions | None = None,
    *,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    slide_object: bool = False,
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
        slide_object: If True, the object is not fixed: when a DoF driving several fingers
            (coupled jaws) stops on the first jaw's touch, the object slides along that
            jaw's normal and the closing resumes, until every jaw of every such DoF touches
            (what a compliant wrist or a real squeeze does; :mod:`prehensile.hands.sliding`).
            ``object_shift`` reports how far it moved and ``obj`` where it ended. If False
            (the default) the object stays where it is and a coupled DoF stops at its
            first jaw's touch: a box off the jaws' midline is touched by one jaw only.
        detector: A :class:`~prehensile.ContactDetector` (or any
            :class:`~prehensile.hands.collision.HandCollision`) of this hand to reuse; one is
            made if None.
        **contact_options: Fields of :class:`~prehensile.ContactOptions` given by keyword,
            over ``options``, as for :func:`find_contacts`: ``tolerance``, ``friction``,
            ``model``, ``torsional_friction``, ``links``, ``all_links``, ``check_limits``,
            ``patches``, ``patch_tolerance``.

    Returns:
        A :class:`CloseResult`: q at first contact, the contacts there, which fingers
        touched and which did not (and why), the links in contact that no DoF moves, and
        the object's shift (zero unless ``slide_object``).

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
    if not isinstance(slide_object, bool | np.bool_):
        raise InvalidInputError(f"slide_object must be True or False, got {slide_object!r}")
    z0 = hand.check_configuration(q_open, opts.check_limits)
    rate = _direction(hand, direction)
    scene = (detector or HandCollision(hand)).bind(hand, obj)
    chosen = selected_geometries(hand, scene, opts.links)
    moves = dof_moves(hand, scene)
    state = March(scene, hand, rate, chosen, moves, tol, int(max_iterations))

    start = state.distances(z0)
    worst = int(np.argmin(start)) if chosen else -1
    if chosen and start[worst] < -tol:
        raise PenetrationError(scene.links[worst], -start[worst], "at q_open, where closing starts")
    # Geometries already touching at q_open stop the DoF that move them.
    state.stop_touching(start <= tol)
    z = march(state, z0.copy())
    shift = np.zeros(3)
    if slide_object:
        jaws = coupled_jaws(state)
        for _ in range(MAX_SLIDES):
            step = slide_step(state, z, jaws)
            if step is None:
                break
            shift = shift + step
            obj = obj.moved(position=obj.position + step)
            scene.bind(hand, obj)
            # Every DoF a contact stopped closes on again; those still touching stop at once.
            for k in [k for k, why in state.reasons.items() if why == "contact"]:
                del state.reasons[k]
                state.active[k] = True
            state.stop_touching(state.distances(z) <= tol)
            z = march(state, z)

    scene.place(hand.q_full(z))
    contacts = detect(scene, chosen, opts)
    stopped_by = {hand.joint_names[k]: state.reasons.get(k, "limit") for k in range(hand.nq)}
    fingers = _fingers(hand, moves, contacts, stopped_by)
    unmoved = {scene.names[i] for i in range(len(scene.names)) if not moves[i].any()}
    static = tuple(dict.fromkeys(d.link for d in contacts if d.geometry in unmoved))
    z.setflags(write=False)
    z_open = z0.copy()
    z_open.setflags(write=False)
    shift.setflags(write=False)
    return CloseResult(
        q=z,
        q_open=z_open,
        direction=rate,
        contacts=contacts,
        fingers=fingers,
        stopped_by=stopped_by,
        iterations=max_iterations - max(state.budget, 0),
        tolerance=tol,
        static_links=static,
        options=opts,
        object_shift=shift,
        obj=obj,
    )


def _fingers(
    hand: HandModel,
    moves: NDArray[np.bool_],
    contacts: ContactReport,
    stopped_by: dict[str, StopReason],
) -> dict[str, FingerOutcome]:
    touching = set(contacts.links)
    out = {}
    for tip, (links, dofs) in finger_links(hand).items():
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
