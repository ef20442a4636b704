"""Contacts from geometry: where a hand at q touches an object (:func:`find_contacts`).

Every collision geometry of the hand within ``tolerance`` of the object (signed distances
from coal, :class:`~prehensile.hands.collision.HandCollision`) gives a
:class:`~prehensile.DetectedContact` per contact point: the point on the object's surface,
the unit normal pointing INTO the object (Eq. 1), the link, and the signed distance, negative
when the hand penetrates the object (the depth is reported, never hidden). Its ``contact`` is
a :class:`~prehensile.Contact` ready for :meth:`prehensile.Hand.grasp`. A geometry that meets
the object along a face or an edge gives its contact patch (:mod:`prehensile.hands.patches`):
by default one contact at each corner of the patch polygon, the vertices of one
:class:`~prehensile.ContactPatch` (``ContactReport.patches``); ``patches="point"`` gives the
distance query's witness point alone, ``patches="soft_finger"`` one soft finger at the
patch's centroid. Self-collisions of the
hand are not checked. What the contacts are (friction, model) and which geometry may make
them are :class:`~prehensile.ContactOptions`, shared with :func:`~prehensile.close_hand`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..model.contact import Contact, ContactPatch
from .collision import GJK_TOLERANCE, MIN_DIRECTION, HandCollision
from .contact_options import DEFAULT_TOLERANCE, ContactOptions, check_tolerance
from .contact_report import ContactReport, DetectedContact
from .hand_model import HandModel
from .objects import GraspObject
from .patches import touching_region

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
    ``tolerance`` gives contacts on the object's surface, with the unit normal into the
    object: one at each corner of its contact patch where it meets the object along a face
    or an edge, one at the witness point where it touches a curved surface or a corner (see
    ``patches`` of :class:`~prehensile.ContactOptions`). Penetrating geometries are included,
    with their depth.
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
            ``torsional_friction``, ``links``, ``all_links``, ``check_limits``,
            ``patches``, ``patch_tolerance``.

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
    detected: list[DetectedContact] = []
    for d, i, p_obj, p_hand, n in found:
        link, geometry = scene.links[i], scene.names[i]
        base = geometry if opts.all_links else link
        if opts.patches == "point":
            detected.append(_detected(opts.contact(p_obj, n, link, base), geometry, d, p_hand))
            continue
        region = touching_region(scene, i, (p_obj, p_hand, n), tol, opts.patch_depth)
        if not region.is_patch:
            contact = opts.contact(region.points[0], region.normal, link, base)
            detected.append(_detected(contact, geometry, d, region.hand_points[0]))
            continue
        vertices = [
            opts.contact(p, region.normal, link, f"{base}[{j}]", patch=base)
            for j, p in enumerate(region.points)
        ]
        if opts.patches == "soft_finger":
            contact = ContactPatch(base, tuple(vertices)).soft_finger(opts.friction)
            detected.append(_detected(contact, geometry, d, region.hand_points.mean(axis=0)))
            continue
        for c, h in zip(vertices, region.hand_points, strict=True):
            detected.append(_detected(c, geometry, d, h))
    return ContactReport(tuple(detected), tol, tol)


def _detected(
    contact: Contact, geometry: str, d: float, hand_point: NDArray[np.float64]
) -> DetectedContact:
    hand_point = np.array(hand_point, dtype=float)
    hand_point.setflags(write=False)
    return DetectedContact(contact, str(contact.link), geometry, d, hand_point)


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
