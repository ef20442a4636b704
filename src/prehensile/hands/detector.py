"""A hand's collision geometry kept for repeated contact queries: :class:`ContactDetector`."""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from .closing import close_hand
from .collision import HandCollision
from .contact_detection import find_contacts
from .contact_report import CloseResult, ContactReport
from .objects import GraspObject


class ContactDetector(HandCollision):
    """A hand's collision geometry prepared for repeated contact queries.

    :func:`~prehensile.find_contacts` and :func:`~prehensile.close_hand` prepare it on every
    call (the convex hulls of mesh geometry are the costly part); planning code that queries
    one hand many times makes one detector and calls its methods instead. A detector keeps
    its own ``pin.Data``, so one detector must not be used from two threads at once.

    Args:
        hand: The hand.
    """

    def find_contacts(self, q: ArrayLike, obj: GraspObject, **options: Any) -> ContactReport:
        """:func:`~prehensile.find_contacts` for this detector's hand (same options).

        ``options`` are those of :func:`~prehensile.find_contacts`: a
        :class:`~prehensile.ContactOptions` as ``options=``, or its fields by keyword.
        """
        return find_contacts(self.hand, q, obj, detector=self, **options)

    def close(self, q_open: ArrayLike, obj: GraspObject, **options: Any) -> CloseResult:
        """:func:`~prehensile.close_hand` for this detector's hand (same options).

        ``options`` are those of :func:`~prehensile.close_hand`: ``direction``,
        ``max_iterations``, ``slide_object``, and the contact options (a
        :class:`~prehensile.ContactOptions` as ``options=``, or its fields by keyword).
        """
        return close_hand(self.hand, q_open, obj, detector=self, **options)
