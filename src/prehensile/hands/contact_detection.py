"""Contacts from geometry: where a hand at q touches an object (:func:`find_contacts`).

Every collision geometry of the hand within ``tolerance`` of the object (signed distances
from coal, :class:`~prehensile.hands.collision.HandCollision`) gives a
:class:`~prehensile.DetectedContact`: the witness point on the object's surface, the unit
normal pointing INTO the object (Eq. 1), the link, and the signed distance, negative when the
hand penetrates the object (the depth is reported, never hidden). Its ``contact`` is a
:class:`~prehensile.Contact` ready for :meth:`prehensile.Hand.grasp`. Self-collisions of the
hand are not checked.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.contact import Contact
from .collision import GJK_TOLERANCE, MIN_DIRECTION, HandCollision
from .contact_report import ContactReport, DetectedContact
from .hand_model import HandModel
from .objects import GraspObject

__all__ = [
    "DEFAULT_TOLERANCE",
    "GJK_TOLERANCE",
    "MIN_DIRECTION",
    "ContactReport",
    "DetectedContact",
    "check_tolerance",
    "find_contacts",
]

#: A hand geometry this close to the object (m) touches it.
DEFAULT_TOLERANCE = 1e-4


def find_contacts(
    hand: HandModel,
    q: ArrayLike,
    obj: GraspObject,
    tolerance: float = DEFAULT_TOLERANCE,
    links: Sequence[str] | None = None,
    friction: float = 0.5,
    model: str = "point_with_friction",
    all_links: bool = False,
    torsional_friction: float = 0.0,
    check_limits: bool = True,
    detector: HandCollision | None = None,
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
        detector: A :class:`~prehensile.ContactDetector` (or any
            :class:`~prehensile.hands.collision.HandCollision`) of this hand to reuse; one is
            made if None.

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
    tol = check_tolerance(tolerance)
    scene = (detector or HandCollision(hand)).bind(hand, obj)
    z = hand.check_configuration(q, check_limits)
    keep = None if links is None else {hand.model.frames[hand.frame_id(n)].name for n in links}
    scene.place(hand.q_full(z))
    found: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]
    found = []
    for i, link in enumerate(scene.links):
        if keep is not None and link not in keep:
            continue
        d, p_obj, p_hand, n = scene.distance(i)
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


def check_tolerance(tolerance: float) -> float:
    """A contact tolerance (m) as a float, checked.

    Raises:
        InvalidInputError: for a value that is not a positive, finite number.
    """
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise InvalidInputError(f"tolerance is not a number: {tolerance!r}") from None
    if not np.isfinite(tol) or tol <= 0:
        raise InvalidInputError(f"tolerance = {tol} must be a positive distance (m)")
    return tol
