"""The grasp matrix G (Eq. 7) and the form-closure constraint matrix GN (Section 2)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ContactError, InvalidInputError
from ..numerics.linalg import internal_kernel_module
from ..numerics.validation import as_point, as_points
from .contact import Contact


def contact_dimension(contacts: Sequence[Contact]) -> int:
    """Wrench-space dimension d of a contact set: 6 for 3-D contacts, 3 for planar ones.

    Raises:
        ContactError: if the set mixes planar and 3-D contacts, or is empty.
    """
    if len(contacts) == 0:
        raise ContactError("a grasp needs at least one contact; got none")
    dims = {c.dim for c in contacts}
    if len(dims) > 1:
        raise ContactError("contacts mix planar (2-D) and 3-D positions; use one kind")
    return 6 if dims.pop() == 3 else 3


def grasp_matrix(
    contacts: Sequence[Contact], origin: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Grasp matrix G of Eq. (7): w = G p, wrenches (force; moment) about ``origin``.

    Args:
        contacts: The contacts, in the order of the columns of G.
        origin: Point about which moments are taken (world frame); the world origin if None.

    Returns:
        d x m matrix, d = 6 (or 3 for planar contacts), m = Σ contact force components.
    """
    d = contact_dimension(contacts)
    return checked_grasp_matrix(contacts, d, as_origin(origin, 3 if d == 6 else 2))


def checked_grasp_matrix(
    contacts: Sequence[Contact], d: int, o: NDArray[np.float64]
) -> NDArray[np.float64]:
    """:func:`grasp_matrix` of checked contacts (dimension d) about a checked origin o.

    Args:
        contacts: The contacts, all of dimension ``d`` (:func:`contact_dimension`).
        d: The wrench-space dimension, 6 or 3.
        o: The reference point of the moments, from :func:`as_origin`.

    Returns:
        The d x m grasp matrix of Eq. (7).
    """
    # One compiled pass for every contact model (the blocks of Contact.wrench_basis).
    r = np.array([c.position for c in contacts])
    nrm = np.array([c.normal for c in contacts])
    codes = np.array([MODEL_CODES[c.model] for c in contacts], dtype=np.int64)
    G: NDArray[np.float64] = internal_kernel_module().grasp_matrix(r, nrm, codes, o)
    return G


#: The compiled kernels' code of each contact model
#: (:data:`prehensile.numerics.internal_kernel.POINT`, ...).
MODEL_CODES = {"point_with_friction": 0, "frictionless": 1, "soft_finger": 2}


def contact_arrays(contacts: Sequence[Contact]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The contacts' points and normals (n x 2k) and model codes, as the kernels take them.

    Each row is a :attr:`Contact.point_normal`; the codes are :data:`MODEL_CODES`'s. The
    contacts must share one dimension k (:func:`contact_dimension`).
    """
    pn = np.concatenate([c.point_normal for c in contacts]).reshape(len(contacts), -1)
    codes = np.array([MODEL_CODES[c.model] for c in contacts], dtype=np.int64)
    return pn, codes


def constraint_matrix(
    points: ArrayLike | Any,
    normals: ArrayLike | None = None,
    origin: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The paper's constraint matrix GN of Section 2 (columns (n_i; c_i × n_i)).

    Form closure treats every contact as frictionless: column i is the wrench of a unit
    normal force at c_i. ``constraint_matrix(grasp)`` takes the points and normals of a
    :class:`~prehensile.Grasp` and its object origin.

    Args:
        points: n x 3 (or n x 2 for planar) contact points, or a ``Grasp``.
        normals: n x 3 (n x 2) normals pointing into the object; normalised here, zero or
            non-finite normals are refused.
        origin: Reference point for moments; the world origin if None.

    Returns:
        d x n matrix, d = 6 (3-D) or 3 (planar).
    """
    if normals is None and hasattr(points, "contacts"):
        grasp: Any = points
        pts = np.array([c.position for c in grasp.contacts])
        nrm = np.array([c.normal for c in grasp.contacts])
        origin = grasp.object_origin if origin is None else origin
    else:
        if normals is None:
            raise InvalidInputError("constraint_matrix needs normals (or a Grasp)")
        pts = as_points(points, "points")
        nrm = as_points(normals, "normals")
    if pts.shape != nrm.shape:
        raise InvalidInputError(
            f"constraint_matrix: points have shape {pts.shape} but normals {nrm.shape}"
        )
    n, k = pts.shape
    if n == 0:
        return np.zeros((6 if k == 3 else 3, 0))
    lengths = np.linalg.norm(nrm, axis=1)
    bad = np.flatnonzero(~(lengths > 1e-9))
    if bad.size:
        raise ContactError(f"normals[{int(bad[0])}] = {nrm[bad[0]].tolist()} is zero")
    nrm = nrm / lengths[:, None]
    r = pts - as_origin(origin, k)
    if k == 2:
        moment = r[:, 0] * nrm[:, 1] - r[:, 1] * nrm[:, 0]
        return np.vstack([nrm.T, moment[None, :]])
    return np.vstack([nrm.T, np.cross(r, nrm).T])


def as_origin(origin: ArrayLike | None, k: int) -> NDArray[np.float64]:
    """Check and return a k-vector reference point (zeros when None)."""
    return as_point(origin, k, "object_origin")
