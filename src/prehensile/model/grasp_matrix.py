"""The grasp matrix G (Eq. 7) and the form-closure constraint matrix GN (Section 2)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ContactError, InvalidInputError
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
    if d == 6 and all(c.model == "point_with_friction" for c in contacts):
        return point_grasp_matrix(np.array([c.position for c in contacts]) - o)
    return np.hstack([c.wrench_basis(o) for c in contacts])


# G = [I ... I; S(r_1) ... S(r_n)] is affine in the stacked points: G.flat = r.flat @ A + B.
# The (A, B) pair by number of contacts, up to _G_MAPS_UP_TO contacts (A is 3n x 18n).
_G_MAPS: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
_G_MAPS_UP_TO = 16
# S(r)[a, b] = sign · r[component] for the six off-diagonal entries (a, b, component, sign).
_S_ENTRIES = (
    (0, 1, 2, -1.0),
    (0, 2, 1, 1.0),
    (1, 0, 2, 1.0),
    (1, 2, 0, -1.0),
    (2, 0, 1, -1.0),
    (2, 1, 0, 1.0),
)


def _g_map(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    cols = 3 * n
    A = np.zeros((cols, 6 * cols))
    B = np.zeros((6, cols))
    for i in range(n):
        B[:3, 3 * i : 3 * i + 3] = np.eye(3)
        for a, b, comp, sign in _S_ENTRIES:
            A[3 * i + comp, (3 + a) * cols + 3 * i + b] = sign
    flat = B.reshape(-1)
    A.setflags(write=False)
    flat.setflags(write=False)
    return A, flat


def point_grasp_matrix(r: NDArray[np.float64]) -> NDArray[np.float64]:
    """G of Eq. (7) for 3-D point contacts with friction at r (n x 3, from the origin).

    The common case, [I ... I; S(r_1) ... S(r_n)], as one product with a cached linear map
    (a loop over the contacts beyond a few).

    Args:
        r: n x 3 contact points relative to the origin of the wrenches.

    Returns:
        6 x 3n grasp matrix.
    """
    n = r.shape[0]
    if n > _G_MAPS_UP_TO:
        return np.hstack([np.vstack([np.eye(3), _cross(v)]) for v in r])
    maps = _G_MAPS.get(n)
    if maps is None:
        maps = _G_MAPS.setdefault(n, _g_map(n))
    A, B = maps
    G = r.reshape(-1) @ A
    G += B
    return G.reshape(6, 3 * n)


def _cross(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """S(v), the cross-product matrix: S(v) x = v × x."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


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
