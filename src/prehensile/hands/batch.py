"""Grasps of one contact set at many configurations of a hand: :func:`grasp_batch`.

Row b of the result is :meth:`prehensile.Hand.grasp` at configuration ``Q[b]``, the contacts
carried with their links (:func:`~prehensile.carry_contacts`: fixed in their links' frames)
or fixed in the world. Pinocchio's kinematics run row by row (``computeJointJacobians``
gives every joint's twist and placement at once); the contacts' points, J, G, K and E of
every row come from one compiled pass
(:func:`prehensile.numerics.grasp_kernel.hand_grasp_batch`), the same arithmetic as
:meth:`~prehensile.Hand.grasp`'s. The :class:`~prehensile.GraspBatch` goes straight into
:func:`~prehensile.force_closure_batch`::

    carried = ph.carry_contacts(hand, q_ref, contacts)
    verdicts = ph.force_closure_batch(ph.grasp_batch(hand, Q, carried)).is_force_closure
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.contact import Contact, checked_contacts
from ..model.grasp_batch import GraspBatch
from ..model.grasp_matrix import as_origin
from ..model.stiffness import Stiffness, compliance_model, singular_compliance
from ..numerics.linalg import kernel_tolerances
from .carried import CarriedContacts


def grasp_batch(
    hand: Any,
    Q: ArrayLike,
    contacts: CarriedContacts | Sequence[Contact],
    object_origin: ArrayLike | None = None,
    stiffness: ArrayLike | Stiffness | None = None,
    check_limits: bool = True,
) -> GraspBatch:
    """The grasps of one contact set by a hand at B configurations, for force closure.

    Row b is ``hand.grasp(Q[b], contacts.at(Q[b]), object_origin, stiffness)`` for contacts
    carried with their links, ``hand.grasp(Q[b], contacts, ...)`` for contacts fixed in the
    world (a planar contact, or one without a link, is never carried).

    Args:
        hand: The :class:`~prehensile.Hand` (its method ``grasp_batch`` calls this).
        Q: (B, nq) actuated configurations, one a row (``joint_names`` order).
        contacts: A :class:`~prehensile.CarriedContacts` of this hand, or contacts.
        object_origin: Point wrenches are taken about (world frame); the origin if None.
        stiffness: m x m K or a :class:`~prehensile.Stiffness` (isotropic if None), the
            same for every row.
        check_limits: If False, configurations outside the joint limits are analysed.

    Returns:
        A :class:`~prehensile.GraspBatch`; ``force_closure_batch`` takes it as it is, and
        its ``grasp(b)`` is row b's :class:`~prehensile.Grasp`.

    Raises:
        ConfigurationError: for a Q that is not (B, nq) with B ≥ 1, or its first bad row.
        InvalidInputError: for contacts carried by another hand, a bad ``object_origin``
            or ``stiffness`` (as :meth:`~prehensile.Hand.grasp`).
        NameNotFoundError: for a contact whose link is not a link of the hand.
        ContactError: for an empty or mixed contact set, or items that are not contacts.
    """
    local = None
    if isinstance(contacts, CarriedContacts):
        if contacts.hand is not hand:
            raise InvalidInputError(
                f'these contacts are carried by another hand than "{hand.name}"; carry them '
                "with this one (carry_contacts)"
            )
        cs = contacts.contacts
        local = _local_frames(contacts)
    else:
        cs = checked_contacts(contacts)
    jacobians = hand.jacobians
    prepared = jacobians.prepare(cs)
    layout = prepared[0]
    Z = hand.check_configurations(Q, check_limits)
    if hand.model.nq == hand.model.nv:
        Q_full = Z @ hand.coupling.T + hand.offset  # S z + offset (z itself for S = I)
    else:  # continuous joints: (cos, sin) pairs
        Q_full = np.array([hand.q_full(z) for z in Z])
    springs, C, K_given = compliance_model(stiffness, cs, hand.nq, layout.m)
    origin = as_origin(object_origin, layout.dim)
    try:
        pn, J, G, K, N, E, counts = jacobians.grasp_batch(
            prepared, np.ascontiguousarray(Q_full), local, origin, springs, C, kernel_tolerances()
        )
    except np.linalg.LinAlgError as exc:
        raise singular_compliance(exc) from exc
    if K_given is not None:
        K[:] = K_given
    rank_G, h0, h = (np.ascontiguousarray(c) for c in counts.T)
    return GraspBatch(
        cs, pn, G, J, K, np.ascontiguousarray(E[:, :, : h.max()]),
        np.ascontiguousarray(N[:, :, : h0.max()]), rank_G, h0, h, origin, Z, hand,
    )  # fmt: skip


def _local_frames(carried: CarriedContacts) -> NDArray[np.float64]:
    """Each carried contact's point and normal in its link's frame (n x 6), NaN for others."""
    rows = []
    for p, n, is_carried in zip(
        carried.local_positions, carried.local_normals, carried.carried, strict=True
    ):
        rows.append(np.concatenate([p, n]) if is_carried else np.full(6, np.nan))
    return np.array(rows)
