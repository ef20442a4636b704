"""A hand's collision geometry placed at q, and coal's signed distances to an object.

:class:`HandCollision` places the hand's collision geometry (Pinocchio's ``GeometryModel``,
``pin.updateGeometryPlacements``) and asks coal for the signed distance from the object to
each geometry, with the witness points and the unit normal pointing INTO the object (Eq. 1).
Hand collision meshes (``BVHModelOBBRSS``, e.g. the Panda palm) are used through their
convex hulls, so that coal's distance to them is signed.
"""

from __future__ import annotations

from collections.abc import Sequence

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .geometry import coal_convex, convex_hull
from .hand_model import HandModel
from .objects import GraspObject

#: GJK / EPA tolerance handed to coal (m); well below any useful contact tolerance.
GJK_TOLERANCE = 1e-9

#: Witness points closer than this (m) give no direction; the normal comes from elsewhere.
MIN_DIRECTION = 1e-12

#: Points coal samples on a curved edge (a cylinder's cap rim) for a contact patch.
CURVED_SAMPLES = 12

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The ball :meth:`HandCollision.surface_point` asks coal about.
_PROBE = coal.Sphere(GJK_TOLERANCE)
#: Half a turn about x: a cylinder's own symmetry, which turns its z axis over.
_FLIP = np.diag([1.0, -1.0, -1.0])


class HandCollision:
    """A hand's collision geometry prepared for repeated distance queries.

    Preparing it (the convex hulls of mesh geometry) is the costly part of a query, so
    :class:`~prehensile.ContactDetector` keeps one. It keeps its own ``pin.Data``, so one
    must not be used from two threads at once.

    Args:
        hand: The hand.

    Attributes:
        hand: The hand.
        names: Name of each collision geometry.
        links: The link of each collision geometry.
        joints: The parent joint (Pinocchio index) of each collision geometry.
        geometries: The coal geometry of each (a mesh's convex hull: signed distances).
        radii: Radius of a sphere about each geometry's origin containing it.
        obj: The object of the current query (set by :meth:`bind`).
    """

    def __init__(self, hand: HandModel) -> None:
        self.hand = hand
        self.model = hand.model
        self.data = hand.model.createData()
        self.gmodel = hand.collision_model
        self.gdata = self.gmodel.createData()
        objects = list(self.gmodel.geometryObjects)
        self.names = [g.name for g in objects]
        self.links = [self.model.frames[g.parentFrame].name for g in objects]
        self.joints = [int(g.parentJoint) for g in objects]
        self.geometries = [_signed_geometry(g.geometry, g.name) for g in objects]
        # Radius of a sphere about each geometry's origin containing it (speed bounds).
        self.radii = np.array([_radius(g) for g in self.geometries])
        self.request = coal.DistanceRequest()
        self.request.gjk_tolerance = GJK_TOLERANCE
        self.request.epa_tolerance = GJK_TOLERANCE
        self.request.enable_signed_distance = True
        self.obj: GraspObject | None = None

    def bind(self, hand: HandModel, obj: GraspObject) -> HandCollision:
        """This scene, for queries about ``obj``.

        Raises:
            InvalidInputError: for an object that is not a prehensile object, or a hand
                other than this scene's.
        """
        if not isinstance(obj, GraspObject):
            raise InvalidInputError(
                f"the object must be a prehensile object (Sphere, Box, Cylinder, Capsule, "
                f"ConvexHull, Mesh), got {type(obj).__name__}"
            )
        if hand is not self.hand:
            raise InvalidInputError(
                f'this detector was made for hand "{self.hand.name}", not "{hand.name}"'
            )
        self.obj = obj
        return self

    def place(self, q_full: NDArray[np.float64], jacobians: bool = False) -> None:
        """Place the geometry at Pinocchio configuration q_full (joint Jacobians too if asked)."""
        if jacobians:
            pin.computeJointJacobians(self.model, self.data, q_full)
        else:
            pin.forwardKinematics(self.model, self.data, q_full)
        pin.updateGeometryPlacements(self.model, self.data, self.gmodel, self.gdata)

    def distance(
        self, i: int
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Signed distance, object point, hand point and normal into the object of geometry i.

        At the placement of the last :meth:`place`, to the object of the last :meth:`bind`.
        """
        obj = self.obj
        assert obj is not None  # set by bind
        M = self.gdata.oMg[i]
        res = coal.DistanceResult()
        d = float(
            coal.distance(obj.geometry, obj.transform, self.geometries[i], M, self.request, res)
        )
        p_obj = np.array(res.getNearestPoint1())
        p_hand = np.array(res.getNearestPoint2())
        gap = p_hand - p_obj
        span = float(np.linalg.norm(gap))
        if not obj.is_convex:
            # coal's distance to a triangle soup is to its surface: the sign comes from
            # whether the hand's witness point lies inside the closed mesh.
            inside = bool(obj.contains(p_hand[None])[0]) and d > 0
            if inside:
                d = -d
            if span > MIN_DIRECTION:
                normal = (gap if inside or d < 0 else -gap) / span
                return d, p_obj, p_hand, normal
            return d, p_obj, p_hand, self._fallback_normal(p_obj, res)
        # The object's own normal where its surface has one (a face, a smooth patch): exact
        # even when the witness points coincide.
        outward = obj.surface_normal(p_obj)
        if outward is not None:
            return d, p_obj, p_hand, -outward
        # At an edge or corner, coal's normal: from the object to the hand geometry
        # (outward), for a gap and for penetration alike.
        n = np.array(res.normal, dtype=float)
        norm = float(np.linalg.norm(n))
        if np.isfinite(norm) and norm > MIN_DIRECTION:
            return d, p_obj, p_hand, -n / norm
        if span > MIN_DIRECTION:
            return d, p_obj, p_hand, (-gap if d >= 0 else gap) / span
        return d, p_obj, p_hand, self._fallback_normal(p_obj, res)

    def patch(
        self, i: int, margin: float, depth: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
        """The contact patch coal finds between geometry i and the object, posed as "touching" is.

        The collision query is inflated by ``margin`` along the normal (coal's security
        margin), so that a geometry at a signed distance in (0, margin] counts as colliding
        exactly as :func:`~prehensile.find_contacts` counts it as touching; the patch is then
        the intersection of the two shapes' support sets within ``depth`` of the separating
        plane (``coal.computeContactPatch``).

        Returns:
            (points on the object (k x 3), points on the hand geometry (k x 3), unit normal
            from the object to the hand), world frame, corners in order around the polygon;
            None when coal finds no collision within the margin or the object is not
            convex (coal's patches are between convex shapes).
        """
        obj = self.obj
        assert obj is not None  # set by bind
        if not obj.is_convex:
            return None
        request = coal.CollisionRequest()
        request.security_margin = margin
        request.gjk_tolerance = GJK_TOLERANCE
        request.epa_tolerance = GJK_TOLERANCE
        request.num_max_contacts = 1
        result = coal.CollisionResult()
        M = self.gdata.oMg[i]
        shapes = [obj.geometry, self.geometries[i]]
        poses = [obj.transform, coal.Transform3s(np.asarray(M.rotation), M.translation)]
        coal.collide(shapes[0], poses[0], shapes[1], poses[1], request, result)
        if not result.isCollision():
            return None
        outward = np.array(result.getContact(0).normal, dtype=float)
        # coal 3.0 finds a cylinder's cap only when the normal runs along the cylinder's +z:
        # a cylinder turned half a turn about its x axis is the same cylinder, with +z there.
        for k, shape in enumerate(shapes):
            if isinstance(shape, coal.Cylinder) and poses[k].getRotation()[:, 2] @ outward < 0:
                poses[k] = coal.Transform3s(
                    poses[k].getRotation() @ _FLIP, poses[k].getTranslation()
                )
        patch_request = coal.ContactPatchRequest(1, CURVED_SAMPLES, depth)
        found = coal.ContactPatchResult(patch_request)
        coal.computeContactPatch(
            shapes[0], poses[0], shapes[1], poses[1], result, patch_request, found
        )
        if found.numContactPatches() == 0:
            return None
        p = found.getContactPatch(0)
        k = p.size()
        on_object = np.array([p.getPointShape1(j) for j in range(k)], dtype=float)
        on_hand = np.array([p.getPointShape2(j) for j in range(k)], dtype=float)
        return on_object, on_hand, np.array(p.getNormal(), dtype=float)

    def surface_point(self, point: NDArray[np.float64]) -> NDArray[np.float64]:
        """The object's surface point nearest to a world point near it (convex objects).

        The witness on the object of coal's signed distance to a ball of radius
        :data:`GJK_TOLERANCE` at the point: the nearest surface point, from outside or
        inside alike; the point itself where coal finds no witness (a point on an edge or a
        corner of the object, where the penetration query degenerates).
        """
        obj = self.obj
        assert obj is not None  # set by bind
        p = np.asarray(point, dtype=float)
        result = coal.DistanceResult()
        probe = coal.Transform3s(np.eye(3), p)
        coal.distance(obj.geometry, obj.transform, _PROBE, probe, self.request, result)
        nearest = np.array(result.getNearestPoint1(), dtype=float)
        return nearest if np.isfinite(nearest).all() else p.copy()

    def _fallback_normal(
        self, p_obj: NDArray[np.float64], res: coal.DistanceResult
    ) -> NDArray[np.float64]:
        obj = self.obj
        assert obj is not None  # set by bind
        faces = obj.faces
        vertices = obj.vertices
        if faces is not None and vertices is not None and 0 <= int(res.b1) < len(faces):
            tri = vertices[faces[int(res.b1)]]
            outward = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            n = -(obj.rotation @ outward)
        else:
            n = obj.position - p_obj
        norm = float(np.linalg.norm(n))
        if norm <= MIN_DIRECTION:
            raise InvalidInputError(
                f"{obj.name}: no contact normal can be found at {p_obj.tolist()}"
            )
        return n / norm

    def speeds(self, velocity: NDArray[np.float64], which: Sequence[int]) -> NDArray[np.float64]:
        """Bounds on the speed of any point of each geometry (after ``place(jacobians=True)``).

        The joints' Jacobians are taken in LOCAL_WORLD_ALIGNED (velocity of the joint origin,
        angular velocity in world axes).

        Args:
            velocity: Joint velocity (tangent space, length nv).
            which: Indices of the geometries.
        """
        out = np.zeros(len(which))
        joint_twist: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        for k, i in enumerate(which):
            j = self.joints[i]
            if j == 0:
                continue
            if j not in joint_twist:
                # A one-DoF model's Jacobian comes back as a 6-vector, not 6 x 1.
                J = np.reshape(pin.getJointJacobian(self.model, self.data, j, _LWA), (6, -1))
                twist = J @ velocity
                joint_twist[j] = (twist[:3], twist[3:])
            v, w = joint_twist[j]
            r = self.gdata.oMg[i].translation - self.data.oMi[j].translation
            v_origin = v + np.cross(w, r)
            out[k] = np.linalg.norm(v_origin) + np.linalg.norm(w) * self.radii[i]
        return out


def _signed_geometry(geometry: coal.CollisionGeometry, name: str) -> coal.CollisionGeometry:
    """The geometry itself, or the convex hull of a mesh (coal signs distances to convexes)."""
    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.array([geometry.vertex(i) for i in range(geometry.num_vertices)])
        corners, faces, _ = convex_hull(vertices, f"collision mesh {name}")
        geometry = coal_convex(corners, faces)
    geometry.computeLocalAABB()
    return geometry


def _radius(geometry: coal.CollisionGeometry) -> float:
    return float(np.linalg.norm(geometry.aabb_center) + geometry.aabb_radius)
