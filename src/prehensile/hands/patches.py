"""Contact patches: where a hand geometry meets the object along a face or an edge.

A flat pad on a flat face touches along a polygon, not at a point; the distance query
reports one witness point of it, an arbitrary one (a corner, wherever GJK lands), on which
the verdict would then depend. :func:`touching_region` asks coal for the whole patch
(``coal.computeContactPatch``: the intersection of the two shapes' support sets in the
separating plane) and cleans it into a convex polygon, a segment or a point:

* the collision query is posed as "touching" is: inflated by the contact tolerance along the
  normal (coal's security margin), so that a geometry :func:`~prehensile.find_contacts`
  counts as touching (signed distance ≤ tolerance) has a patch; its points within
  ``patch_tolerance`` of the separating plane belong to it;
* corners closer than :data:`MERGE_RTOL` times the patch's extent are one, and a corner on
  the line through its neighbours is dropped (it adds no wrench the others lack);
* curved surfaces touch at one point: a sphere's patch is its witness point; a cylinder's,
  cone's or capsule's side on a pad touches along a line whose points differ only in where
  a curved body would roll, and is reported as one point at that line's midpoint (the same
  wherever the pad slides along it). A cylinder's flat cap is a face like any other;
* coal's patches are between convex shapes: an object meshed as triangles (a non-convex
  :class:`~prehensile.Mesh`) touches at its witness point.

The object's points of the patch are the contact positions, on its surface: where the
patch lies on a face of the object, coal's corners moved onto the face's plane and the
normal into the object the face's; on an edge or a corner of the object, each corner its
nearest surface point and the normal coal's (the pad's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from .collision import GJK_TOLERANCE, HandCollision

__all__ = ["AXIS_TOL", "MERGE_RTOL", "TouchRegion", "touching_region"]

#: Patch corners closer than this fraction of the patch's extent are one corner; a corner
#: this close (relative) to the line through its neighbours is on an edge and dropped.
MERGE_RTOL = 1e-6

#: Shapes whose support set is always one point: they touch at the witness point.
_STRICTLY_CONVEX = (coal.Sphere, coal.Ellipsoid)

#: A cylinder or cone touches with its flat cap when its axis is this close (1 − ``|cos|``)
#: to the normal; otherwise with its curved side.
AXIS_TOL = 1e-6


@dataclass(frozen=True)
class TouchRegion:
    """Where one hand geometry touches the object.

    Attributes:
        points: Points on the object's surface (k x 3, world frame): the polygon's corners in
            order around it (k ≥ 3), a segment's ends (k = 2), or one point.
        hand_points: The matching points on the hand geometry (k x 3).
        normal: Unit normal INTO the object.
        curved: Whether one point stands for a line on a curved surface.
    """

    points: NDArray[np.float64]
    hand_points: NDArray[np.float64]
    normal: NDArray[np.float64]
    curved: bool = False

    @property
    def is_patch(self) -> bool:
        """Whether the region is a polygon or a segment (more than one point)."""
        return len(self.points) > 1


def touching_region(
    scene: HandCollision,
    i: int,
    witness: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    tolerance: float,
    depth: float,
) -> TouchRegion:
    """The region where geometry i of a placed, bound scene touches the object.

    Args:
        scene: The scene (placed at q, bound to the object).
        i: The geometry, touching: its signed distance is at most ``tolerance``.
        witness: The distance query's object point, hand point and normal into the object,
            the region when coal gives no patch (a single point).
        tolerance: The contact tolerance (m): the inflation of coal's collision query.
        depth: The patch tolerance (m): points this close to the separating plane belong
            to the patch.
    """
    p_obj, p_hand, n = witness
    point = TouchRegion(p_obj[None], p_hand[None], n)
    obj = scene.obj
    assert obj is not None  # bound
    if isinstance(obj.geometry, _STRICTLY_CONVEX) or isinstance(
        scene.geometries[i], _STRICTLY_CONVEX
    ):
        return point  # touches at one point whatever the other shape: no query
    raw = scene.patch(i, tolerance + GJK_TOLERANCE, depth)
    if raw is None:
        return point
    on_object, on_hand, outward = raw
    keep = _corners(on_object, outward)
    if len(keep) <= 1:
        return point
    on_object, on_hand = on_object[keep], on_hand[keep]
    rotation = np.asarray(scene.gdata.oMg[i].rotation)
    if _curved(obj.geometry, obj.rotation, outward) or _curved(
        scene.geometries[i], rotation, outward
    ):
        # A line on a curved surface: one point, at its middle (on the object's surface).
        middle = on_object.mean(axis=0)
        surface = obj.surface_normal(middle)
        normal = n if surface is None else -surface
        return TouchRegion(middle[None], on_hand.mean(axis=0)[None], normal, curved=True)
    outward = outward / np.linalg.norm(outward)
    # coal's corners lie on the separating plane, off a face of the object it is not
    # parallel to (a pad tilted on it) by up to the patch tolerance: on the object's face,
    # they are moved onto its plane along its normal (exact for the face, whatever the
    # tilt); on an edge or a corner of the object, each onto its nearest surface point.
    centre = scene.surface_point(on_object.mean(axis=0))
    surface = obj.surface_normal(centre)
    if surface is not None:
        on_object = on_object - np.outer((on_object - centre) @ surface, surface)
        return TouchRegion(on_object, on_hand, -surface)
    on_object = np.array([scene.surface_point(p) for p in on_object])
    return TouchRegion(on_object, on_hand, -outward)


def _corners(points: NDArray[np.float64], normal: NDArray[np.float64]) -> list[int]:
    """Indices of the polygon's corners: duplicates merged, corners on an edge dropped."""
    uv = [(float(u), float(v)) for u, v in (points - points[0]) @ _plane_axes(normal)]
    if not uv:
        return []
    us, vs = [u for u, _ in uv], [v for _, v in uv]
    extent = max(max(us) - min(us), max(vs) - min(vs))
    if extent <= 0:
        return [0]
    tol = MERGE_RTOL * extent
    keep: list[int] = []
    for j, (u, v) in enumerate(uv):
        if not keep or math.hypot(u - uv[keep[-1]][0], v - uv[keep[-1]][1]) > tol:
            keep.append(j)
    if len(keep) > 1 and math.dist(uv[keep[0]], uv[keep[-1]]) <= tol:
        keep.pop()
    changed = len(keep) > 2
    while changed and len(keep) > 2:
        changed = False
        for k in range(len(keep)):
            (ax, ay), (bx, by), (cx, cy) = (uv[keep[(k + s) % len(keep)]] for s in (-1, 0, 1))
            acx, acy = cx - ax, cy - ay
            span = math.hypot(acx, acy)
            off = abs(acx * (by - ay) - acy * (bx - ax)) / span if span else 0.0
            between = (bx - ax) * acx + (by - ay) * acy >= 0 and (cx - bx) * acx + (
                cy - by
            ) * acy >= 0
            if off <= tol and between:
                del keep[k]
                changed = True
                break
    return keep


def _plane_axes(normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """Two orthonormal axes (3 x 2) of the plane normal to ``normal`` (plain floats)."""
    x, y, z = (float(c) for c in normal)
    r = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / r, y / r, z / r
    # t1: the axis least along n, made normal to it; t2 = n × t1.
    if abs(x) < 0.9:
        a, b, c = 1.0 - x * x, -x * y, -x * z
    else:
        a, b, c = -y * x, 1.0 - y * y, -y * z
    s = math.sqrt(a * a + b * b + c * c)
    a, b, c = a / s, b / s, c / s
    return np.array([[a, y * c - z * b], [b, z * a - x * c], [c, x * b - y * a]])


def _curved(
    geometry: coal.CollisionGeometry, rotation: NDArray[np.float64], normal: NDArray[np.float64]
) -> bool:
    """Whether the shape is curved across the patch (a sphere, a side of a cylinder, ...)."""
    if isinstance(geometry, coal.Sphere | coal.Ellipsoid | coal.Capsule):
        return True
    if isinstance(geometry, coal.Cylinder | coal.Cone):
        axis = rotation[:, 2]
        cos = abs(float(axis @ normal)) / float(np.linalg.norm(normal))
        return cos < 1.0 - AXIS_TOL
    return False
