"""Geometry of convex hulls and triangle meshes, as the grasped objects and coal need it.

Convex hulls come from SciPy's Qhull binding (the coal build used here has no Qhull) as
corners, outward-oriented triangles and facet planes n·p + b ≤ 0; :func:`coal_convex` hands
them to ``coal.Convex``. Contact detection uses the same two functions for the convex hulls
of a hand's collision meshes, so that coal's distances to them are signed.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError, MeshError

#: A point counts as inside a convex hull when it is at most this far outside each face's
#: plane, relative to the hull's size (m for a unit hull).
INSIDE_TOL = 1e-6

#: A point this close to a face's plane (m) lies on that face (see ``face_normal``).
SURFACE_TOL = 1e-7

#: Vectors shorter than this give no direction (:func:`unit_or_none`).
MIN_NORM = 1e-12


def winding_number(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Generalised winding number of a closed triangle mesh at points (n x 3).

    The sum of the solid angles of the outward triangles seen from each point over 4π
    (Van Oosterom and Strackee's formula): 1 inside, 0 outside, ½ on the surface.
    """
    tri = vertices[faces]  # k x 3 x 3
    out = np.empty(len(points))
    for i, p in enumerate(points):
        a, b, c = (tri[:, j] - p for j in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", b, c) * la
            + np.einsum("ij,ij->i", c, a) * lb
        )
        out[i] = np.arctan2(det, den).sum() / (2.0 * np.pi)
    return out


def read_mesh(path: Path) -> tuple[NDArray[np.float64], NDArray[np.int64], bool]:
    """Vertices, triangles and convexity of a mesh file, or a MeshError naming it."""
    if not path.is_file():
        raise MeshError(path, "mesh file not found")
    import trimesh  # deferred: only meshes need it, and it is slow to import

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises ValueError, NotImplementedError, KeyError, ...
        raise MeshError(path, f"not a mesh file trimesh can read: {exc}") from None
    vertices = np.asarray(getattr(mesh, "vertices", ()), dtype=float).reshape(-1, 3)
    faces = np.asarray(getattr(mesh, "faces", ()), dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0 or len(vertices) < 4:
        raise MeshError(
            path, f"holds no solid triangle mesh ({len(vertices)} vertices, {len(faces)} faces)"
        )
    if not np.isfinite(vertices).all():
        raise MeshError(path, "has non-finite vertex coordinates")
    return vertices, faces, bool(getattr(mesh, "is_convex", False))


def convex_hull(
    points: NDArray[np.float64], label: str
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Corners, outward triangles and facet planes (n·p + b ≤ 0 inside) of a point set."""
    from scipy.spatial import ConvexHull, QhullError  # deferred: only hulls need it

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InvalidInputError(
            f"{label}: the vertices span no volume (coplanar or too few points): {first}"
        ) from None
    index = -np.ones(len(points), dtype=np.int64)
    index[hull.vertices] = np.arange(len(hull.vertices))
    corners = np.array(points[hull.vertices])
    faces = index[hull.simplices]
    # Qhull does not orient its simplices; flip those whose normal disagrees with the facet's.
    tri = corners[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", normal, hull.equations[:, :3]) < 0
    faces[flip] = faces[flip][:, ::-1]
    corners.setflags(write=False)
    faces.setflags(write=False)
    return corners, faces, np.array(hull.equations)


def inside_planes(planes: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which points p (n x 3) lie inside every facet plane (within :data:`INSIDE_TOL`)."""
    scale = max(1.0, float(np.abs(planes[:, 3]).max()))
    return np.asarray((p @ planes[:, :3].T + planes[:, 3] <= INSIDE_TOL * scale).all(axis=1))


def face_normal(planes: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """The outward normal of the one face plane through p (coplanar facets agree), or None."""
    on = planes[np.abs(planes[:, :3] @ p + planes[:, 3]) <= SURFACE_TOL, :3]
    if len(on) == 0 or np.abs(on - on[0]).max() > SURFACE_TOL:
        return None
    return unit_or_none(on[0])


def unit_or_none(v: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``v`` scaled to unit length, or None if it is shorter than :data:`MIN_NORM`."""
    norm = float(np.linalg.norm(v))
    return v / norm if norm > MIN_NORM else None


def coal_convex(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> coal.Convex:
    """A ``coal.Convex`` of corners and outward triangles (as :func:`convex_hull` gives)."""
    points = coal.StdVec_Vec3s()
    for v in vertices:
        points.append(np.array(v))
    triangles = coal.StdVec_Triangle()
    for f in faces:
        triangles.append(coal.Triangle(int(f[0]), int(f[1]), int(f[2])))
    return coal.Convex(points, triangles)
