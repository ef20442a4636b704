"""Contacts from geometry: where a hand at q touches an object (:func:`find_contacts`).

Every collision geometry of the hand within ``tolerance`` of the object (signed distances
from coal, :class:`~prehensile.hands.collision.HandCollision`) gives a
:class:`~prehensile.DetectedContact`: the witness point on the object's surface, the unit
normal pointing INTO the object (Eq. 1), the link, and the signed distance, negative when the
hand penetrates the object (the depth is reported, never hidden). Its ``contact`` is a
:class:`~prehensile.Contact` ready for :meth:`prehensile.Hand.grasp`. Self-collisions of the
hand are not checked. What the contacts are (friction, model) and which geometry may make
them are :class:`~prehensile.ContactOptions`, shared with :func:`~prehensile.close_hand`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .collision import GJK_TOLERANCE, MIN_DIRECTION, HandCollision
from .contact_options import DEFAULT_TOLERANCE, ContactOptions, check_tolerance
from .contact_report import ContactReport, DetectedContact
from .hand_model import HandModel
from .objects import GraspObject

__all__ = [
    "DEFAULT_TOLERANCE",
    "GJK_TOLERANCE",
    "MIN_DIRECTION",
    "ContactOptions",
    "ContactReport",
    "DetectedContact",
    "check_tolerance",
    "detect",
    "find_contacts",
    "selected_geometries",
]


def find_contacts(
    hand: HandModel,
    q: ArrayLike,
    obj: GraspObject,
    options: ContactOptions | None = None,
    *,
    detector: HandCollision | None = None,
    **contact_options: Any,
) -> ContactReport:
    """The contacts between a hand at configuration q and an object.

    Every collision geometry of the hand whose signed distance to the object is at most
    ``tolerance`` gives a contact at the witness point on the object's surface, with the
    unit normal into the object. Penetrating geometries are included, with their depth.
    Links that no DoF moves (a palm, a fixed jaw) are geometry like any other.

    Args:
        hand: The hand.
        q: Actuated configuration (``hand.joint_names`` order).
        obj: The object (:class:`~prehensile.Sphere`, :class:`~prehensile.Box`, ...).
        options: A :class:`~prehensile.ContactOptions` (the defaults if None).
        detector: A :class:`~prehensile.ContactDetector` (or any
            :class:`~prehensile.hands.collision.HandCollision`) of this hand to reuse; one is
            made if None.
        **contact_options: Fields of :class:`~prehensile.ContactOptions` given by keyword,
            over ``options``: ``tolerance``, ``friction``, ``model``,
            ``torsional_friction``, ``links``, ``all_links``, ``check_limits``.

    Returns:
        A :class:`ContactReport` (a sequence of :class:`DetectedContact`; ``.contacts`` are
        :class:`~prehensile.Contact` objects for :meth:`Hand.grasp`).

    Raises:
        ConfigurationError: for a bad q.
        NameNotFoundError: for a name in ``links`` that is not a link of the hand.
        InvalidInputError: for a bad option (an unknown name, a negative or non-finite
            tolerance), or an object that is not a prehensile object.
        ContactError: for a bad friction or contact model.
    """
    opts = ContactOptions.of(options, contact_options)
    scene = (detector or HandCollision(hand)).bind(hand, obj)
    z = hand.check_configuration(q, opts.check_limits)
    chosen = selected_geometries(hand, scene, opts.links)
    scene.place(hand.q_full(z))
    return detect(scene, chosen, opts)


def detect(scene: HandCollision, chosen: list[int], opts: ContactOptions) -> ContactReport:
    """The contacts of the geometries ``chosen`` of a placed, bound scene."""
    tol = opts.tolerance
    found: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]
    found = []
    for i in chosen:
        d, p_obj, p_hand, n = scene.distance(i)
        if d <= tol:
            found.append((d, i, p_obj, p_hand, n))
    if not opts.all_links:
        nearest: dict[str, tuple[float, int]] = {}
        for d, i, *_ in found:
            link = scene.links[i]
            if link not in nearest or d < nearest[link][0]:
                nearest[link] = (d, i)
        kept = {i for _, i in nearest.values()}
        found = [f for f in found if f[1] in kept]
    detected = []
    for d, i, p_obj, p_hand, n in found:
        link = scene.links[i]
        contact = opts.contact(p_obj, n, link, scene.names[i] if opts.all_links else link)
        p_hand.setflags(write=False)
        detected.append(DetectedContact(contact, link, scene.names[i], d, p_hand))
    return ContactReport(tuple(detected), tol, tol)


def selected_geometries(
    hand: HandModel, scene: HandCollision, links: tuple[str, ...] | None
) -> list[int]:
    """Indices of the scene's collision geometries on ``links`` (all if None).

    Raises:
        NameNotFoundError: for a name that is not a link of the hand.
    """
    if links is None:
        return list(range(len(scene.names)))
    keep = {hand.model.frames[hand.frame_id(n)].name for n in links}
    return [i for i, link in enumerate(scene.links) if link in keep]
