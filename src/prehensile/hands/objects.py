"""Grasped objects: primitive shapes, convex hulls and meshes, as coal collision geometry.

Every object has a pose in the world frame (``position`` (3,), ``rotation`` 3 x 3, identity
by default) and a coal geometry in its own frame, so that
:func:`prehensile.find_contacts` and :func:`prehensile.close_hand` can ask coal for the
signed distance between the object and each collision geometry of a hand.

=================  ==========================  =============================================
class              coal geometry               object frame
=================  ==========================  =============================================
``Sphere``         ``coal.Sphere``             centre at the origin
``Box``            ``coal.Box``                centred, edges along x, y, z
``Cylinder``       ``coal.Cylinder``           centred, axis z (as a URDF ``<cylinder>``)
``Capsule``        ``coal.Capsule``            centred, axis z, ``length`` between the caps
``ConvexHull``     ``coal.Convex``             the given vertices
``Mesh``           ``coal.Convex`` (convex     the file's coordinates times ``scale``
                   mesh) or ``BVHModelOBBRSS``
=================  ==========================  =============================================

Drawing code (snapshots) reads the same small interface from every object: ``shape`` (a
name), ``dimensions`` (a dict), ``pose`` (4 x 4) and, for hulls and meshes, ``vertices``
and ``faces`` in the object frame.

The coal build used here has no Qhull, so convex hulls are computed with SciPy's Qhull
binding and handed to ``coal.Convex`` as points and outward-oriented triangles.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, ClassVar

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.contact import ROTATION_TOL, is_rotation
from .geometry import (
    SURFACE_TOL,
    coal_convex,
    convex_hull,
    face_normal,
    inside_planes,
    read_mesh,
    unit_or_none,
    winding_number,
)

#: A point counts as inside a non-convex mesh when its winding number exceeds this.
WINDING_INSIDE = 0.5

#: Mesh files :class:`Mesh` is documented for (trimesh reads more; these are tested).
MESH_SUFFIXES = (".stl", ".obj")


class GraspObject:
    """Base class of the grasped objects: a coal geometry with a world pose.

    Attributes:
        shape: Name of the kind of shape (``"sphere"``, ``"box"``, ``"cylinder"``,
            ``"capsule"``, ``"convex_hull"`` or ``"mesh"``).
        position: Origin of the object frame in the world frame (m), shape (3,).
        rotation: Orientation of the object frame in the world frame, 3 x 3.
        geometry: The coal collision geometry, in the object frame.
        name: Label used in messages and reports.
    """

    shape: ClassVar[str] = "object"

    def __init__(
        self,
        geometry: coal.CollisionGeometry,
        position: ArrayLike | None,
        rotation: ArrayLike | None,
        name: str | None,
    ) -> None:
        self.name = name or self.shape
        self.position = _position(position, self.name)
        self.rotation = _rotation(rotation, self.name)
        geometry.computeLocalAABB()
        self.geometry = geometry
        self.transform = coal.Transform3s(self.rotation, self.position)

    # ----------------------------------------------------------------- drawing interface
    @property
    def pose(self) -> NDArray[np.float64]:
        """The object frame in the world frame, as a 4 x 4 homogeneous matrix."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position
        return T

    @property
    def dimensions(self) -> dict[str, Any]:
        """The shape's size parameters (m), by name, e.g. ``{"radius": 0.03}``."""
        return {}

    @property
    def vertices(self) -> NDArray[np.float64] | None:
        """Vertices in the object frame (n x 3) for hulls and meshes, None for primitives."""
        return None

    @property
    def faces(self) -> NDArray[np.int64] | None:
        """Triangles (k x 3 vertex indices, counter-clockwise seen from outside), or None."""
        return None

    # ----------------------------------------------------------------- geometry
    @property
    def is_convex(self) -> bool:
        """Whether coal's distance to this object is a true signed distance (convex shape)."""
        return True

    @property
    def bounding_radius(self) -> float:
        """Radius of a sphere about ``position`` that contains the object (m)."""
        g = self.geometry
        return float(np.linalg.norm(g.aabb_center) + g.aabb_radius)

    def to_local(self, points: ArrayLike) -> NDArray[np.float64]:
        """World points (n x 3 or (3,)) in the object frame."""
        p = np.asarray(points, dtype=float)
        return (p - self.position) @ self.rotation

    def to_world(self, points: ArrayLike) -> NDArray[np.float64]:
        """Object-frame points (n x 3 or (3,)) in the world frame."""
        p = np.asarray(points, dtype=float)
        return p @ self.rotation.T + self.position

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether world points (n x 3) lie inside the object or on its surface."""
        return self._contains_local(np.atleast_2d(self.to_local(points)))

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        raise NotImplementedError

    def surface_normal(self, point: ArrayLike) -> NDArray[np.float64] | None:
        """The outward unit normal at a surface point (world frame), None where it has none.

        A point on a face (within :data:`SURFACE_TOL`) or on a smooth surface has one
        normal; an edge or a corner has none (contact detection then takes the direction
        between the witness points).
        """
        n = self._normal_local(self.to_local(np.asarray(point, dtype=float)))
        return None if n is None else self.rotation @ n

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return None

    def moved(self, position: ArrayLike | None = None, rotation: ArrayLike | None = None) -> Any:
        """The same object at another pose (arguments left None keep the current one).

        The copy shares the coal geometry, which is never modified.
        """
        out = copy.copy(self)
        out.position = self.position if position is None else _position(position, self.name)
        out.rotation = self.rotation if rotation is None else _rotation(rotation, self.name)
        out.transform = coal.Transform3s(out.rotation, out.position)
        return out

    def __repr__(self) -> str:
        dims = ", ".join(f"{k}={_short(v)}" for k, v in self.dimensions.items())
        return f"{type(self).__name__}({dims}, position={self.position.tolist()})"


class Sphere(GraspObject):
    """A sphere of radius ``radius`` (m) centred at ``position``."""

    shape: ClassVar[str] = "sphere"

    def __init__(
        self,
        radius: float,
        *,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        self.radius = _positive(radius, "radius", name or self.shape)
        super().__init__(coal.Sphere(self.radius), position, rotation, name)

    @property
    def dimensions(self) -> dict[str, Any]:
        """``{"radius": r}``."""
        return {"radius": self.radius}

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.asarray(np.linalg.norm(p, axis=1) <= self.radius)

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return unit_or_none(p)


class Box(GraspObject):
    """A box of edge lengths ``size`` = (x, y, z) (m), centred at ``position``."""

    shape: ClassVar[str] = "box"

    def __init__(
        self,
        size: ArrayLike,
        *,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        label = name or self.shape
        s = _vector3(size, "size", label)
        if (s <= 0).any():
            raise InvalidInputError(f"{label}: size {s.tolist()} needs three positive lengths (m)")
        self.size = s
        s.setflags(write=False)
        super().__init__(coal.Box(*s), position, rotation, name)

    @property
    def dimensions(self) -> dict[str, Any]:
        """``{"size": (x, y, z)}``."""
        return {"size": tuple(float(x) for x in self.size)}

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.asarray((np.abs(p) <= 0.5 * self.size).all(axis=1))

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        on = np.flatnonzero(np.abs(np.abs(p) - 0.5 * self.size) <= SURFACE_TOL)
        if on.size != 1:
            return None
        n = np.zeros(3)
        n[on[0]] = np.sign(p[on[0]])
        return n


class _AxialShape(GraspObject):
    """A shape of ``radius`` and ``length`` (m) about the frame's z axis, centred.

    The constructor and ``dimensions`` of :class:`Cylinder` and :class:`Capsule`, which
    differ only in their coal geometry (:attr:`_coal_shape`) and their surface.
    """

    _coal_shape: ClassVar[type[coal.CollisionGeometry]]

    def __init__(
        self,
        radius: float,
        length: float,
        *,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        label = name or self.shape
        self.radius = _positive(radius, "radius", label)
        self.length = _positive(length, "length", label)
        super().__init__(self._coal_shape(self.radius, self.length), position, rotation, name)

    @property
    def dimensions(self) -> dict[str, Any]:
        """``{"radius": r, "length": l}`` (a capsule's ``length`` between its caps' centres)."""
        return {"radius": self.radius, "length": self.length}


class Cylinder(_AxialShape):
    """A solid cylinder of ``radius`` and ``length`` (m), centred, axis along the frame's z."""

    shape: ClassVar[str] = "cylinder"
    _coal_shape = coal.Cylinder

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        radial = np.hypot(p[:, 0], p[:, 1]) <= self.radius
        return np.asarray(radial & (np.abs(p[:, 2]) <= 0.5 * self.length))

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        side = abs(float(np.hypot(p[0], p[1])) - self.radius) <= SURFACE_TOL
        cap = abs(abs(float(p[2])) - 0.5 * self.length) <= SURFACE_TOL
        if side == cap:
            return None  # on a rim, or not on the surface
        if side:
            return unit_or_none(np.array([p[0], p[1], 0.0]))
        return np.array([0.0, 0.0, np.sign(p[2])])


class Capsule(_AxialShape):
    """A capsule: the points within ``radius`` of a z-axis segment of ``length`` (m), centred."""

    shape: ClassVar[str] = "capsule"
    _coal_shape = coal.Capsule

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        z = np.clip(p[:, 2], -0.5 * self.length, 0.5 * self.length)
        return np.asarray(np.linalg.norm(p - np.outer(z, [0, 0, 1]), axis=1) <= self.radius)

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        z = float(np.clip(p[2], -0.5 * self.length, 0.5 * self.length))
        return unit_or_none(p - np.array([0.0, 0.0, z]))


class ConvexHull(GraspObject):
    """The convex hull of ``vertices`` (n x 3, object frame, m), n ≥ 4 not coplanar.

    Points inside the hull are dropped: ``vertices`` holds the hull's corners only.
    """

    shape: ClassVar[str] = "convex_hull"

    def __init__(
        self,
        vertices: ArrayLike,
        *,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        label = name or self.shape
        points = _points(vertices, f"{label}: vertices")
        self._vertices, self._faces, self._planes = convex_hull(points, label)
        super().__init__(coal_convex(self._vertices, self._faces), position, rotation, name)

    @property
    def vertices(self) -> NDArray[np.float64]:
        """The hull's corners in the object frame, n x 3."""
        return self._vertices

    @property
    def faces(self) -> NDArray[np.int64]:
        """The hull's triangles, outward (counter-clockwise seen from outside)."""
        return self._faces

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        return inside_planes(self._planes, p)

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return face_normal(self._planes, p)


class Mesh(GraspObject):
    """A triangle mesh read from an STL or OBJ file with trimesh.

    A convex mesh becomes a ``coal.Convex`` (its hull), whose distance to a hand geometry is
    signed: negative when they overlap, by the penetration depth. A non-convex mesh becomes
    a ``coal.BVHModelOBBRSS``: coal's distance is then to the surface, and a hand geometry
    found inside the mesh (winding number, :data:`WINDING_INSIDE`) is given the negative of
    its clearance to the surface, a lower bound on its depth.

    Args:
        path: The mesh file (``.stl`` or ``.obj``).
        scale: Factor (or one per axis) applied to the file's coordinates, e.g. 0.001 for a
            file in millimetres.
        convex: Use the mesh's convex hull (True), its triangles (False), or decide from the
            mesh (None: the hull if trimesh finds the mesh convex).
        position: Origin of the object frame in the world frame.
        rotation: Orientation of the object frame in the world frame.
        name: Label for messages; the file name by default.

    Raises:
        MeshError: naming the file if it does not exist, cannot be read as a mesh, or holds
            no triangles.
    """

    shape: ClassVar[str] = "mesh"

    def __init__(
        self,
        path: str | Path,
        *,
        scale: float | ArrayLike = 1.0,
        convex: bool | None = None,
        position: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        self.path = Path(path).expanduser()
        label = name or self.path.name
        factor = np.broadcast_to(np.asarray(scale, dtype=float), (3,)).copy()
        if not np.isfinite(factor).all() or (factor <= 0).any():
            raise InvalidInputError(f"{label}: scale {factor.tolist()} must be positive")
        self.scale = factor
        vertices, faces, found_convex = read_mesh(self.path)
        vertices = vertices * factor
        self._convex = found_convex if convex is None else bool(convex)
        self._planes: NDArray[np.float64] | None = None
        if self._convex:
            vertices, faces, self._planes = convex_hull(vertices, label)
            geometry: coal.CollisionGeometry = coal_convex(vertices, faces)
        else:
            geometry = coal.BVHModelOBBRSS()
            geometry.beginModel(len(faces), len(vertices))
            geometry.addVertices(vertices)
            geometry.addTriangles(faces)
            geometry.endModel()
        vertices.setflags(write=False)
        faces.setflags(write=False)
        self._vertices, self._faces = vertices, faces
        super().__init__(geometry, position, rotation, label)

    @property
    def dimensions(self) -> dict[str, Any]:
        """``{"path": str, "scale": (sx, sy, sz)}``."""
        return {"path": str(self.path), "scale": tuple(float(x) for x in self.scale)}

    @property
    def vertices(self) -> NDArray[np.float64]:
        """Vertices in the object frame (scaled; the hull's corners if used as convex)."""
        return self._vertices

    @property
    def faces(self) -> NDArray[np.int64]:
        """Triangles, k x 3 vertex indices."""
        return self._faces

    @property
    def is_convex(self) -> bool:
        """Whether the mesh is used through its convex hull (signed distances from coal)."""
        return self._convex

    def _contains_local(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        if self._planes is not None:
            return inside_planes(self._planes, p)
        return np.asarray(winding_number(self._vertices, self._faces, p) > WINDING_INSIDE)

    def _normal_local(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return None if self._planes is None else face_normal(self._planes, p)


# ====================================================================== argument checks


def _positive(value: object, what: str, label: str) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{label}: {what} is not a number: {value!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise InvalidInputError(f"{label}: {what} = {x} must be a positive length (m)")
    return x


def _vector3(value: ArrayLike, what: str, label: str) -> NDArray[np.float64]:
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{label}: {what} is not a vector of numbers: {value!r}") from None
    if v.shape != (3,) or not np.isfinite(v).all():
        raise InvalidInputError(f"{label}: {what} must be 3 finite numbers, got {v.tolist()}")
    return v


def _points(value: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        p = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} is not an n x 3 array of numbers") from None
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 4:
        raise InvalidInputError(f"{what} must be n x 3 with n >= 4, got shape {p.shape}")
    if not np.isfinite(p).all():
        raise InvalidInputError(f"{what} has non-finite coordinates")
    return p


def _position(value: ArrayLike | None, label: str) -> NDArray[np.float64]:
    p = np.zeros(3) if value is None else _vector3(value, "position", label)
    p = np.array(p)
    p.setflags(write=False)
    return p


def _rotation(value: ArrayLike | None, label: str) -> NDArray[np.float64]:
    if value is None:
        R = np.eye(3)
    else:
        try:
            R = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(f"{label}: rotation is not a 3 x 3 matrix") from None
        if R.shape != (3, 3) or not np.isfinite(R).all():
            raise InvalidInputError(f"{label}: rotation must be a finite 3 x 3 matrix")
        if not is_rotation(R):
            raise InvalidInputError(
                f"{label}: rotation is not a rotation matrix (orthonormal, det +1) to "
                f"{ROTATION_TOL:g}"
            )
        # The nearest rotation, so that coal gets an exactly orthonormal matrix.
        u, _, vt = np.linalg.svd(R)
        R = u @ vt
    R.setflags(write=False)
    return R


def _short(v: Any) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) + ")"
    return f"{v:g}" if isinstance(v, float) else repr(v)
