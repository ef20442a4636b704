"""What contact detection and closing need of a hand, as a :class:`typing.Protocol`.

:class:`~prehensile.Hand` is one; contact detection (:mod:`prehensile.hands.contact_detection`,
:mod:`prehensile.hands.closing`) is written against this protocol, so that it never imports
the hand module (whose ``find_contacts`` and ``close`` call into detection).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray


class HandModel(Protocol):
    """A hand's Pinocchio model and collision geometry, its coupling, limits and fingertips.

    The coupling maps the actuated DoF z to the joints: q_full = S z + offset in the joints'
    tangent space (S = ``coupling``, one row per joint of ``model``).
    """

    @property
    def name(self) -> str:
        """The hand's name (for messages)."""

    @property
    def model(self) -> Any:
        """The Pinocchio model (``pin.Model``)."""

    @property
    def collision_model(self) -> Any:
        """Pinocchio collision geometry (``pin.GeometryModel``), placed like the model."""

    @property
    def nq(self) -> int:
        """Number of actuated DoF."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated DoF, in the order of q."""

    @property
    def links(self) -> tuple[str, ...]:
        """Names of all the hand's links."""

    @property
    def fingertips(self) -> tuple[str, ...]:
        """Names of the fingertip links."""

    @property
    def coupling(self) -> NDArray[np.float64]:
        """S, (number of joints) x nq."""

    @property
    def offset(self) -> NDArray[np.float64]:
        """The coupling's offset, one entry per joint."""

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower limits of the actuated DoF."""

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper limits of the actuated DoF."""

    @property
    def full_lower(self) -> NDArray[np.float64]:
        """Lower limit of every joint (a row of S)."""

    @property
    def full_upper(self) -> NDArray[np.float64]:
        """Upper limit of every joint."""

    @property
    def mixed_rows(self) -> NDArray[np.intp]:
        """Joints (rows of S) driven by more than one DoF, whose limits are their own."""

    @property
    def closing_direction(self) -> NDArray[np.float64] | None:
        """Direction in q that closes the hand, or None if unknown."""

    def check_configuration(self, q: ArrayLike, check_limits: bool = True) -> NDArray[np.float64]:
        """``q`` as a float vector, checked (length, finite, limits if ``check_limits``)."""
        ...

    def q_full(self, q: ArrayLike) -> NDArray[np.float64]:
        """The Pinocchio configuration of actuated configuration q (limits not checked)."""
        ...

    def frame_id(self, link: str | None) -> int:
        """Pinocchio frame index of a link; raises NameNotFoundError for another name."""
        ...
