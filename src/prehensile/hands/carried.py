"""Contacts carried with their links: given at one configuration, found at any other.

A contact given at a reference configuration q_ref on link L keeps its position and normal
in L's frame at every configuration: with T_L(q) = (R, t) the world placement of L's frame,

    p_L = R(q_ref)ᵀ (p − t(q_ref)),   n_L = R(q_ref)ᵀ n,

and at q the contact is at p(q) = R(q) p_L + t(q) with normal n(q) = R(q) n_L (world frame).
This is what a sweep or a batch over configurations needs when the contacts are fingertip
points rather than points of an object: ``prehensile batch`` uses it, and so can Python
callers of :func:`~prehensile.sweep`.

A contact without a link, or a planar (2-D) one, has no link frame to ride in: it stays where
it was given.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..model.contact import Contact


class LinkPlacements(Protocol):
    """What carrying contacts needs of a hand: the world placements of its links at q."""

    def link_placements(
        self, q: ArrayLike, links: Sequence[str] | None = None, check_limits: bool = True
    ) -> dict[str, NDArray[np.float64]]:
        """World placements (4 x 4) of the links at actuated configuration q."""
        ...


@dataclass(frozen=True)
class CarriedContacts:
    """Contacts fixed in their links' frames; :meth:`at` gives them at any configuration.

    Make one with :func:`carry_contacts`.

    Attributes:
        hand: The hand whose links carry the contacts.
        contacts: The contacts as given at the reference configuration.
        local_positions: Each contact's point in its link's frame (the given point for a
            contact that is not carried).
        local_normals: Each contact's normal in its link's frame (likewise).
        carried: Whether each contact rides with its link (3-D, with a link).
    """

    hand: LinkPlacements
    contacts: tuple[Contact, ...]
    local_positions: tuple[NDArray[np.float64], ...]
    local_normals: tuple[NDArray[np.float64], ...]
    carried: tuple[bool, ...]

    def at(self, q: ArrayLike, check_limits: bool = True) -> list[Contact]:
        """The contacts at actuated configuration q (world frame).

        Each carried contact keeps its friction, model, link, torsional friction, name and
        patch; the others are returned as given.

        Args:
            q: Actuated configuration (the hand's ``joint_names`` order).
            check_limits: If False, a q outside the joint limits is accepted.

        Raises:
            ConfigurationError: for a bad q (limits only if ``check_limits``).
        """
        placements = _placements(self.hand, q, self.contacts, self.carried, check_limits)
        out = []
        for c, p_local, n_local, carried in zip(
            self.contacts, self.local_positions, self.local_normals, self.carried, strict=True
        ):
            if not carried:
                out.append(c)
                continue
            T = placements[str(c.link)]
            out.append(
                Contact(
                    T[:3, :3] @ p_local + T[:3, 3],
                    T[:3, :3] @ n_local,
                    friction=c.friction,
                    model=c.model,
                    link=c.link,
                    torsional_friction=c.torsional_friction,
                    name=c.name,
                    patch=c.patch,
                )
            )
        return out


def carry_contacts(
    hand: LinkPlacements,
    q_ref: ArrayLike,
    contacts: Sequence[Contact],
    check_limits: bool = True,
) -> CarriedContacts:
    """Fix contacts given at ``q_ref`` in their links' frames, to move them with the links.

    Args:
        hand: The hand (a :class:`~prehensile.Hand`).
        q_ref: The actuated configuration the contacts are given at.
        contacts: The contacts (world frame at ``q_ref``); each carried contact's ``link``
            must be a link of the hand.
        check_limits: If False, a ``q_ref`` outside the joint limits is accepted.

    Returns:
        A :class:`CarriedContacts`; ``carry_contacts(hand, q_ref, cs).at(q_ref)`` gives the
        contacts back (to round-off).

    Raises:
        ConfigurationError: for a bad ``q_ref``.
        NameNotFoundError: for a contact whose link is not a link of the hand.
    """
    contacts = tuple(contacts)
    carried = tuple(c.link is not None and c.dim == 3 for c in contacts)
    placements = _placements(hand, q_ref, contacts, carried, check_limits)
    positions, normals = [], []
    for c, is_carried in zip(contacts, carried, strict=True):
        if not is_carried:
            positions.append(c.position)
            normals.append(c.normal)
            continue
        T = placements[str(c.link)]
        R, t = T[:3, :3], T[:3, 3]
        positions.append(R.T @ (c.position - t))
        normals.append(R.T @ c.normal)
    return CarriedContacts(hand, contacts, tuple(positions), tuple(normals), carried)


def _placements(
    hand: LinkPlacements,
    q: ArrayLike,
    contacts: Sequence[Contact],
    carried: Sequence[bool],
    check_limits: bool,
) -> dict[str, NDArray[np.float64]]:
    """The placements of the links carrying contacts, from one forward kinematics."""
    links = sorted(
        {str(c.link) for c, is_carried in zip(contacts, carried, strict=True) if is_carried}
    )
    return hand.link_placements(q, links, check_limits=check_limits) if links else {}
