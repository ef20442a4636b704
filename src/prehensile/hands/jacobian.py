"""The contact Jacobian J of a contact set on a hand's Pinocchio model, and G beside it.

For a contact on link L at world point c, J_c = Jv − S(c − o_L) Jω is the velocity of the
point of L at c, with [Jv; Jω] the frame Jacobian of L in LOCAL_WORLD_ALIGNED and o_L its
origin. It is computed from the joints' WORLD-frame Jacobian (Pinocchio's ``data.J`` after
``computeJointJacobians``, every joint's twist taken at the world origin) as Jv − S(c) Jω:
one Pinocchio call for the whole contact set. The rows of J match the columns of G (Eq. 7).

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
from numpy.typing import ArrayLike, NDArray

from ..model.contact import Contact
from ..model.grasp_matrix import (
    as_origin,
    contact_dimension,
    grasp_matrix,
    point_grasp_matrix,
)

_EMPTY = np.zeros((0, 0))
_ONE = np.ones(1)  # the homogeneous coordinate appended to stacked contact points

_LAYOUT_CACHE = 256  # contact sets (dimension, links, models) whose layout is kept


@dataclasses.dataclass(frozen=True)
class ContactLayout:
    """What the Jacobian of a contact set needs that depends only on its shape.

    The shape: the contacts' dimension, links and models (the key of
    :attr:`ContactJacobians.layouts`).

    Attributes:
        mask: 3 nc x nv, 1.0 where a joint moves the link of the contact of that row (each
            contact's support mask, repeated for its three point-velocity rows).
        points: Every contact is a point contact with friction.
        m: Number of force components (rows of J).
    """

    mask: NDArray[np.float64]
    points: bool
    m: int


#: A contact set prepared for :meth:`ContactJacobians.assemble`: its layout, its points
#: stacked with a trailing 1, their number and their dimension (2 or 3).
Prepared = tuple[ContactLayout, NDArray[np.float64], int, int]


class ContactJacobians:
    """J (w.r.t. the actuated DoF) and G of contact sets on one Pinocchio model.

    Args:
        model: The Pinocchio model.
        data: The ``pin.Data`` the joint Jacobians are computed in (the hand's own).
        coupling: S, (number of joints) x nq; J_full S is the Jacobian w.r.t. the actuated DoF.
        identity: S is the identity and the offset zero (J_full is returned as is).
        frame_id: The frame index of a link name; raises for a name that is not a link.

    Attributes:
        layouts: The layouts of the contact sets seen, by (dimension, (link, model) ...).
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
        self.coupling = coupling
        self.identity = identity
        self.frame_id = frame_id
        self.support = _support_masks(model)
        self.layouts: dict[tuple[Any, ...], ContactLayout] = {}

    def prepare(self, contacts: tuple[Contact, ...]) -> Prepared:
        """The contact set's layout, points, number and dimension; links and dimensions checked.

        Raises:
            NameNotFoundError: for a contact whose link is not a link of the model.
            ContactError: for an empty or mixed (planar and 3-D) contact set.
        """
        points = [c.position for c in contacts]
        points.append(_ONE)
        r1 = np.concatenate(points)  # the points stacked, and a 1 (homogeneous coordinates)
        nc = len(contacts)
        size = r1.size - 1
        dim = 3 if size == 3 * nc else 2 if size == 2 * nc else contact_dimension(contacts)
        # the dimension is part of the key: it sets the number of force components
        key = (dim, *[(c.link, c.model) for c in contacts])
        layout = self.layouts.get(key)
        if layout is None:
            layout = self._layout(key, contacts)  # checks the links and the dimensions
        return layout, r1, nc, dim

    def joint_jacobians(self, q_full: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every joint's twist at q_full: Pinocchio's WORLD-frame ``data.J``, 6 x nv."""
        pin.computeJointJacobians(self.model, self.data, q_full)
        Jw = self.data.J
        if Jw.ndim != 2:
            Jw = np.reshape(Jw, (6, self.model.nv))  # a one-joint model's data.J is a 6-vector
        return np.asarray(Jw)

    def assemble(
        self,
        contacts: tuple[Contact, ...],
        prepared: Prepared,
        Jw: NDArray[np.float64],
        object_origin: ArrayLike | None,
        with_G: bool,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """J w.r.t. the actuated DoF, G (Eq. 7, if with_G, else empty) and the origin.

        Args:
            contacts: The contacts, as given to :meth:`prepare`.
            prepared: What :meth:`prepare` returned for them.
            Jw: The WORLD-frame joint Jacobians at q (:meth:`joint_jacobians`).
            object_origin: Point wrenches are taken about; the world origin if None.
            with_G: Whether to compute G.
        """
        layout, r1, nc, dim = prepared
        # data.J is the WORLD-frame Jacobian of every joint at once: column k is joint k's twist
        # taken at the world origin. That of a link is the same columns, restricted to the
        # joints that move it (its frame's support mask), the WORLD-frame Jacobian [Jv; Jω]
        # getFrameJacobian would return. Jv is the velocity of the link's point passing through
        # the world origin, so that of its point at c is Jv + ω × c = (Jv − S(c) Jω) q̇
        # (J_c = Jv − S(c − o_L) Jω in LOCAL_WORLD_ALIGNED). For all contacts at once that is
        # G0ᵀ Jw with G0 the grasp matrix of point contacts about the world origin (rows
        # [I, −S(c_i)] of G0ᵀ, S(c)ᵀ = −S(c)), masked: compiled in 3-D, one product in the plane.
        Jc = np.empty((3 * nc, Jw.shape[1]))  # the point velocity rows of every contact
        if dim == 3:
            G0 = np.empty((6, 3 * nc))
            _kernels().point_contacts(Jw, r1, layout.mask, Jc, G0)
        else:  # planar contacts lie in the z = 0 plane
            G0 = point_grasp_matrix(r1[:-1].reshape(nc, 2))
            np.dot(G0.T, Jw, out=Jc)
            Jc *= layout.mask
        G = _EMPTY
        if layout.points and dim == 3:
            J = Jc
            if object_origin is None:
                origin = np.zeros(3)
                G = G0
            else:
                origin = as_origin(object_origin, 3)
                if with_G:
                    G = point_grasp_matrix(r1[:-1].reshape(nc, 3), origin)
        else:
            origin = as_origin(object_origin, dim)
            if with_G:
                G = grasp_matrix(contacts, origin)
            J = self._rows(contacts, Jc, Jw, layout, dim)
        if not self.identity:
            J = J @ self.coupling
        return J, G, origin

    def _rows(
        self,
        contacts: tuple[Contact, ...],
        Jc: NDArray[np.float64],
        Jw: NDArray[np.float64],
        layout: ContactLayout,
        dim: int,
    ) -> NDArray[np.float64]:
        """J's rows of a contact set that is not all 3-D point contacts with friction."""
        J = np.empty((layout.m, Jc.shape[1]))
        row = 0
        for i, c in enumerate(contacts):
            rows = Jc[3 * i : 3 * i + dim]
            if c.model == "frictionless":
                J[row] = c.normal @ rows
            else:
                J[row : row + dim] = rows
                if c.model == "soft_finger":
                    J[row + 3] = (c.normal @ Jw[3:]) * layout.mask[3 * i]
            row += c.n_components
        return J

    def _layout(self, key: tuple[Any, ...], contacts: tuple[Contact, ...]) -> ContactLayout:
        """The contact set's :class:`ContactLayout`, made and kept (links checked here)."""
        contact_dimension(contacts)  # ContactError for an empty or a mixed set
        fids = [self.frame_id(c.link) for c in contacts]  # NameNotFoundError for the culprit
        mask = np.repeat(self.support[fids], 3, axis=0)
        mask.setflags(write=False)
        layout = ContactLayout(
            mask,
            all(c.model == "point_with_friction" for c in contacts),
            sum(c.n_components for c in contacts),
        )
        if len(self.layouts) >= _LAYOUT_CACHE:
            self.layouts.clear()
        return self.layouts.setdefault(key, layout)


@functools.cache
def _kernels() -> Any:
    """The compiled kernels, imported on first use (numba's import is not free)."""
    from ..numerics import internal_kernel

    return internal_kernel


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
