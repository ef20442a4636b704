"""The contact Jacobian J of a contact set on a hand's Pinocchio model, and G beside it.

For a contact on link L at world point c, J_c = Jv − S(c − o_L) Jω is the velocity of the
point of L at c, with [Jv; Jω] the frame Jacobian of L in LOCAL_WORLD_ALIGNED and o_L its
origin. It is computed from the joints' WORLD-frame Jacobian (Pinocchio's ``data.J`` after
``computeJointJacobians``, every joint's twist taken at the world origin) as Jv − S(c) Jω:
one Pinocchio call for the whole contact set. The rows of J match the columns of G (Eq. 7).
J, G, K and E of Eq. (10) then come from one compiled call
(:mod:`prehensile.numerics.grasp_kernel`), whatever the contact models, the reference point
of the moments, the coupling or the stiffness.

What depends only on the contact set's shape (its dimension, links and contact models) is
kept in a :class:`ContactLayout`, made once per shape.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..model.contact import Contact, checked_contacts
from ..model.grasp_matrix import MODEL_CODES, contact_dimension

_NO_COUPLING = np.zeros((0, 0))  # the kernel's "J_full itself"

_LAYOUT_CACHE = 256  # contact sets (dimension, links, models) whose layout is kept


@dataclasses.dataclass(frozen=True)
class ContactLayout:
    """What the Jacobian of a contact set needs that depends only on its shape.

    The shape: the contacts' dimension, links and models (the key of
    :attr:`ContactJacobians.layouts`).

    Attributes:
        mask: n x nv, 1.0 where a joint moves the link of that contact (its support).
        codes: The contacts' model codes (:data:`~prehensile.model.grasp_matrix.MODEL_CODES`).
        frames: Each contact's link frame (its Pinocchio frame index).
        joints: The joint each contact's link hangs from (its frame's parent joint).
        m: Number of force components (rows of J).
        dim: Dimension of the contact points (3, or 2 in the plane).
    """

    mask: NDArray[np.float64]
    codes: NDArray[np.int64]
    frames: tuple[int, ...]
    joints: tuple[int, ...]
    m: int
    dim: int


#: A contact set prepared for the kernels: its layout, and its points and normals (n x 2k,
#: :attr:`~prehensile.Contact.point_normal`).
Prepared = tuple[ContactLayout, NDArray[np.float64]]


class ContactJacobians:
    """J (w.r.t. the actuated DoF), G, K and E of contact sets on one Pinocchio model.

    Args:
        model: The Pinocchio model.
        data: The ``pin.Data`` the joint Jacobians are computed in (the hand's own).
        coupling: S, (number of joints) x nq; J_full S is the Jacobian w.r.t. the actuated DoF.
        identity: S is the identity and the offset zero (J_full is returned as is).
        frame_id: The frame index of a link name; raises for a name that is not a link.

    Attributes:
        layouts: The layouts of the contact sets seen, by (dimension, (link, model) ...).
        S: The coupling as the kernels take it (a 0 x 0 array when it is the identity).
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        coupling: NDArray[np.float64],
        identity: bool,
        frame_id: Callable[[str | None], int],
    ) -> None:
        self.model = model
        self.data = data
        # a writeable copy: read-only arrays would compile second kernels
        self.S = _NO_COUPLING if identity else np.array(coupling, dtype=np.float64, order="C")
        self.nq = int(coupling.shape[1])
        self.single = model.nv == 1
        self.frame_id = frame_id
        self.support = _support_masks(model)
        self.layouts: dict[tuple[Any, ...], ContactLayout] = {}

    def prepare(self, contacts: tuple[Contact, ...]) -> Prepared:
        """The contact set's layout, points and normals; links and dimensions checked.

        An item that is not a Contact is named, not an AttributeError: the type of each
        contact is checked only when reading it fails, so the valid path pays nothing.

        Raises:
            NameNotFoundError: for a contact whose link is not a link of the model.
            ContactError: for an empty or mixed (planar and 3-D) contact set, or an item
                that is not a :class:`~prehensile.Contact`.
        """
        try:
            return self._prepare(contacts)
        except AttributeError:
            checked_contacts(contacts)  # raises ContactError naming the item that is not a Contact
            raise

    def _prepare(self, contacts: tuple[Contact, ...]) -> Prepared:
        nc = len(contacts)
        if not nc:
            contact_dimension(contacts)  # ContactError: no contacts
        pn = np.concatenate([c.point_normal for c in contacts])
        size = pn.size
        dim = 3 if size == 6 * nc else 2 if size == 4 * nc else contact_dimension(contacts)
        # the dimension is part of the key: it sets the number of force components
        key = (dim, *[(c.link, c.model) for c in contacts])
        layout = self.layouts.get(key)
        if layout is None:
            layout = self._layout(key, contacts)  # checks the links and the dimensions
        return layout, pn.reshape(nc, 2 * dim)

    def joint_jacobians(self, q_full: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every joint's twist at q_full: Pinocchio's WORLD-frame ``data.J``, 6 x nv."""
        pin.computeJointJacobians(self.model, self.data, q_full)
        Jw: NDArray[np.float64] = self.data.J
        if self.single:
            Jw = np.reshape(Jw, (6, 1))  # a one-DoF model's data.J is a 6-vector
        return Jw

    def jacobian(self, prepared: Prepared, Jw: NDArray[np.float64]) -> NDArray[np.float64]:
        """J (m x nq) of a prepared contact set from the joint twists Jw (one compiled call).

        J_c = Jv − S(c) Jω of L's WORLD-frame Jacobian restricted to the joints that move
        L (its support mask): the velocity of L's point at c, taken as the contact model
        asks (:func:`prehensile.numerics.grasp_kernel.contact_rows`); then J_full S.
        """
        layout, pn = prepared
        J: NDArray[np.float64] = _kernels().contact_rows(Jw, pn, layout.codes, layout.mask, self.S)
        return J

    def grasp(
        self,
        prepared: Prepared,
        Jw: NDArray[np.float64],
        origin: NDArray[np.float64],
        springs: NDArray[np.float64],
        C: NDArray[np.float64],
        tol: NDArray[np.float64],
        bounds: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    ) -> tuple[Any, ...]:
        """J, G (about ``origin``), K, N(G), E, rank G and the kernel's flags, in one call.

        See :func:`prehensile.numerics.grasp_kernel.hand_grasp` (``springs``, ``C``,
        ``tol`` and ``bounds`` = (z, lo, hi) as it takes them). With flags, the arrays are
        not written.
        """
        layout, pn = prepared
        m = layout.m
        J = np.empty((m, self.nq))
        G = np.empty((6 if layout.dim == 3 else 3, m))
        K = np.empty((m, m))
        NE = np.empty(2 * m * m)
        rank_G, h0, h, same, flags = _kernels().hand_grasp(
            Jw, pn, layout.codes, layout.mask, self.S, origin, springs, C, tol, *bounds,
            J, G, K, NE,
        )  # fmt: skip
        N = NE[: m * h0].reshape(m, h0)
        E = N if same else NE[m * h0 : m * (h0 + h)].reshape(m, h)
        return J, G, K, N, E, rank_G, flags

    def grasp_batch(
        self,
        prepared: Prepared,
        Q_full: NDArray[np.float64],
        local: NDArray[np.float64] | None,
        origin: NDArray[np.float64],
        springs: NDArray[np.float64],
        C: NDArray[np.float64],
        tol: NDArray[np.float64],
    ) -> tuple[NDArray[Any], ...]:
        """:meth:`grasp` at every row of Q_full, contacts carried with their links.

        Pinocchio's kinematics row by row (``computeJointJacobians``: the joint twists and
        the joints' placements), everything else in one compiled call
        (:func:`prehensile.numerics.grasp_kernel.hand_grasp_batch`).

        Args:
            prepared: The contacts (at some configuration) and their layout.
            Q_full: (B, model.nq) Pinocchio configurations.
            local: n x 6, each contact's point and normal in its link's frame, NaN for a
                contact that is not carried (it keeps its prepared point and normal); None
                when none is carried.
            origin: The checked reference point of the moments.
            springs: The stiffness model
                (:func:`~prehensile.numerics.grasp_kernel.internal_forces`).
            C: A given compliance, or 0 x 0.
            tol: The kernel's tolerances.

        Returns:
            The (B, n, 2k) points and normals, J, G, K, N, E (N and E (B, m, m), zero
            padded) and the (B, 3) ranks of G, h0 and h.
        """
        layout, pn0 = prepared
        model, data = self.model, self.data
        B, n, m = Q_full.shape[0], len(layout.joints), layout.m
        rows = [] if local is None else [i for i in range(n) if not np.isnan(local[i, 0])]
        carrying = sorted({layout.joints[i] for i in rows})
        index = np.full(n, -1, dtype=np.int64)
        in_joint = np.zeros((n, 6))
        for i in rows:
            assert local is not None
            index[i] = carrying.index(layout.joints[i])
            # the contact in its joint's frame: the link frame's placement in the joint
            M = model.frames[layout.frames[i]].placement
            in_joint[i, :3] = M.rotation @ local[i, :3] + M.translation
            in_joint[i, 3:] = M.rotation @ local[i, 3:]
        oMi, joint_jacobians = data.oMi, pin.computeJointJacobians
        twists, placements = [], []  # lists, stacked once: cheaper than B small copies
        for z in Q_full:
            joint_jacobians(model, data, z)  # data.J and the joints' placements data.oMi
            twists.append(data.J.copy())
            if carrying:
                joints = oMi.tolist()  # one call for every placement: cheaper than indexing
                placements.extend([joints[j].homogeneous for j in carrying])
        Jw = np.array(twists).reshape(B, 6, model.nv)  # a one-DoF model's data.J is a 6-vector
        T = np.array(placements).reshape(B, len(carrying), 4, 4)
        pn = np.array(np.broadcast_to(pn0, (B, *pn0.shape)))
        J = np.empty((B, m, self.nq))
        G = np.empty((B, 6 if layout.dim == 3 else 3, m))
        K, N, E = np.empty((B, m, m)), np.empty((B, m, m)), np.empty((B, m, m))
        counts = np.empty((B, 3), dtype=np.int64)
        _kernels().hand_grasp_batch(
            Jw, T, index if rows else index[:0], in_joint, pn, layout.codes, layout.mask,
            self.S, origin, springs, C, tol, J, G, K, N, E, counts,
        )  # fmt: skip
        return pn, J, G, K, N, E, counts

    def _layout(self, key: tuple[Any, ...], contacts: tuple[Contact, ...]) -> ContactLayout:
        """The contact set's :class:`ContactLayout`, made and kept (links checked here)."""
        contact_dimension(contacts)  # ContactError for an empty or a mixed set
        fids = [self.frame_id(c.link) for c in contacts]  # NameNotFoundError for the culprit
        mask = np.ascontiguousarray(self.support[fids])
        codes = np.array([MODEL_CODES[c.model] for c in contacts], dtype=np.int64)
        joints = tuple(int(self.model.frames[f].parentJoint) for f in fids)
        layout = ContactLayout(
            mask, codes, tuple(fids), joints, sum(c.n_components for c in contacts), int(key[0])
        )
        if len(self.layouts) >= _LAYOUT_CACHE:
            self.layouts.clear()
        return self.layouts.setdefault(key, layout)


@functools.cache
def _kernels() -> Any:
    """The compiled kernels, imported on first use (numba's import is not free)."""
    from ..numerics import grasp_kernel

    return grasp_kernel


def _support_masks(model: pin.Model) -> NDArray[np.float64]:
    """One row per frame: 1.0 in the velocity columns of the joints that move the frame."""
    joints = np.zeros((model.njoints, model.nv))
    for j in range(1, model.njoints):
        for k in model.supports[j]:
            if k > 0:
                joints[j, model.idx_vs[k] : model.idx_vs[k] + model.nvs[k]] = 1.0
    masks = joints[[f.parentJoint for f in model.frames]]
    masks.setflags(write=False)
    return masks
