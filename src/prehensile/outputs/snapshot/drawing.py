"""The glyphs of a snapshot, drawn on a :class:`~.recorder.MeshcatScene`.

The hand at q (its URDF visual or collision geometry: meshes embedded from their files, STL,
DAE with its own materials, OBJ; primitives as meshcat primitives), the object, each
contact's point, inward normal and friction cone with the true half-angle atan μ (a wedge for
planar contacts; a soft finger's torsional limit as a ring of radius μ_t), each contact
patch's polygon (outline and fill, its vertices' cones drawn as contacts), the certificate
contact forces, the free-motion cone's rays and lineality, and the world axes. Sizes are in
grasp radii, so that a snapshot reads the same at any scale.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InvalidInputError, MeshError
from ...model.contact import Contact, contact_patches
from .recorder import (
    FloatArray,
    MeshcatScene,
    cylinder_geometry,
    frame_y,
    line_geometry,
    sphere_geometry,
    three_geometry,
    three_material,
    translation,
    triangle_geometry,
    uid,
)
from .views import ContactView, ObjectView, check_constraints, point3

#: Glyph sizes, in grasp radii: contact point radius, normal length, cone slant length.
POINT_RADIUS = 0.045
NORMAL_LENGTH = 0.5
CONE_LENGTH = 0.4
#: Length of the largest certificate force arrow, in grasp radii.
FORCE_LENGTH = 0.7
#: Length of a free-motion arrow or rotation axis, in grasp radii.
MOTION_LENGTH = 0.8
#: The translation or rotation part of a free motion (v; ω) is round-off, and not drawn,
#: below this fraction of the motion's size max(‖v‖, ‖ω‖·radius).
ROTATION_RTOL = 1e-9
#: Rotation axes farther than this many grasp radii from the centre are not drawn (the
#: motion's velocity at the centre still is).
MAX_AXIS_DISTANCE = 3.0
#: Opacity of the object and of the friction cones.
OBJECT_OPACITY = 0.4
CONE_OPACITY = 0.35
#: Opacity of a contact patch's fill, and its depth inside the object (grasp radii).
PATCH_OPACITY = 0.6
PATCH_LIFT = 0.004

#: Colours (0xRRGGBB) of the contact states and the other glyphs.
COLOURS = {
    "inside": 0x2E7D32,
    "marginal": 0xF9A825,
    "violated": 0xC62828,
    "contact": 0x1E88E5,
    "force": 0x8E24AA,
    "motion": 0x00838F,
    "object": 0xFFCC80,
    "patch": 0x3949AB,
    "load": 0x4E342E,
    "grip": 0xEF6C00,
}
#: Background gradient (top, bottom), RGB in [0, 1]: light, so that dark hands stand out.
BACKGROUND = ((0.98, 0.98, 0.99), (0.78, 0.82, 0.88))

# Three.js puts a cylinder's axis along y; URDF and coal put it along z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def set_stage(s: MeshcatScene, centre: FloatArray, distance: float, direction: FloatArray) -> None:
    """Background, hidden default grid and axes, the shift to the centre, the camera."""
    top, bottom = BACKGROUND
    s.vis["/Background"].set_property("top_color", list(top))
    s.vis["/Background"].set_property("bottom_color", list(bottom))
    s.vis["/Grid"].set_property("visible", False)
    s.vis["/Axes"].set_property("visible", False)
    # The viewer orbits about its origin: shift the scene so that the grasp centre is there.
    s.vis.set_transform(translation(*(-centre)))
    cam = s.vis["/Cameras/default/rotated/<object>"]
    x, y, z = distance * direction
    # The camera's parent is rotated by +90° about x (three.js is y-up): world (x, y, z) is
    # (x, z, −y) in its frame.
    cam.set_property("position", [float(x), float(z), float(-y)])
    cam.set_property("near", distance / 100.0)
    cam.set_property("far", distance * 100.0)


def hand_geometry(hand: Any, q: Any, which: str) -> list[tuple[Any, FloatArray]]:
    """The hand's visual (or collision) geometry objects with their world placements at q."""
    import pinocchio as pin

    if q is None:
        raise InvalidInputError(f'the grasp has hand "{hand.name}" but no configuration q')
    model = hand.model
    try:
        gmodel = hand.visual_model if which == "visual" else hand.collision_model
    except (ValueError, RuntimeError) as exc:  # the mesh loader's many-line message
        raise _mesh_error(hand, which, exc) from None
    data = model.createData()  # not the hand's own: a snapshot leaves the hand untouched
    gdata = pin.GeometryData(gmodel)
    pin.forwardKinematics(model, data, hand.q_full(q))
    pin.updateGeometryPlacements(model, data, gmodel, gdata)
    return [
        (go, np.asarray(gdata.oMg[i].homogeneous, dtype=float))
        for i, go in enumerate(gmodel.geometryObjects)
    ]


def _mesh_error(hand: Any, which: str, exc: Exception) -> MeshError:
    """One line for a mesh the loader cannot read: the file, and the loader's reason."""
    text = str(exc)
    found = re.search(r"Could not load resource (\S+)", text)
    skip = ("From ", "in function", "at line", "message:", "Hint:")
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    reason = next((line for line in lines if not line.startswith(skip)), type(exc).__name__)
    where = found.group(1) if found else hand.urdf_path
    return MeshError(
        where, f"the mesh loader cannot read the hand's {which} geometry ({reason[:200]})"
    )


def draw_hand(s: MeshcatScene, geometry: list[tuple[Any, FloatArray]]) -> None:
    """Draw the hand's geometry objects at their placements.

    Those that cannot be drawn are named in ``s.skipped``.
    """
    files: dict[str, bytes] = {}
    for i, (go, T) in enumerate(geometry):
        path = "hand/" + re.sub(r"[^A-Za-z0-9_.\-]", "_", go.name or f"geometry_{i}")
        colour, opacity = rgba_colour(go.meshColor)
        if not _draw_geometry(s, path, go, T, colour, opacity, files):
            s.skipped.append(f"{go.name} ({type(go.geometry).__name__})")


def _draw_geometry(
    s: MeshcatScene,
    path: str,
    go: Any,
    T: FloatArray,
    colour: int,
    opacity: float,
    files: dict[str, bytes],
) -> bool:
    """Draw one Pinocchio geometry object at world placement T; False if it cannot."""
    import umsgpack

    g = go.geometry
    kind = type(g).__name__
    mesh_path = str(go.meshPath or "")
    suffix = Path(mesh_path).suffix.lower()
    material = three_material(path, colour, opacity, "MeshPhongMaterial")
    if suffix in (".stl", ".dae", ".obj") and Path(mesh_path).is_file():
        if mesh_path not in files:
            files[mesh_path] = Path(mesh_path).read_bytes()
        content = files[mesh_path]
        scale = np.append(np.asarray(go.meshScale, dtype=float), 1.0)
        s.place(path, T @ np.diag(scale))
        if suffix == ".dae" and not go.overrideMaterial:
            # A COLLADA file brings its own materials: let three.js read them.
            s.raw_object(path, _dae_object(path, content))
            return True
        data: Any = (
            umsgpack.Ext(0x12, content) if suffix == ".stl" else content.decode("utf-8", "replace")
        )
        geo = three_geometry(path, "_meshfile_geometry", format=suffix[1:], data=data)
        s.put(path, geo, material)
        return True
    s.place(path, T)
    if kind == "Box":
        geo = three_geometry(
            path,
            "BoxGeometry",
            **dict(
                zip(("width", "height", "depth"), (2.0 * float(x) for x in g.halfSide), strict=True)
            ),
        )
        s.put(path, geo, material)
    elif kind == "Sphere":
        s.put(
            path,
            sphere_geometry(path, float(g.radius), 24),
            material,
        )
    elif kind in ("Cylinder", "Cone", "Capsule"):
        s.place(path, T @ _Y_TO_Z)
        r, h = float(g.radius), 2.0 * float(g.halfLength)
        top = 0.0 if kind == "Cone" else r
        s.put(
            f"{path}/body",
            cylinder_geometry(f"{path}/body", top, r, h, 32),
            material,
        )
        if kind == "Capsule":
            for end, y in (("cap_top", 0.5 * h), ("cap_bottom", -0.5 * h)):
                sphere = sphere_geometry(f"{path}/{end}", r, 24)
                s.put(f"{path}/{end}", sphere, material)
                s.place(f"{path}/{end}", translation(0.0, y, 0.0))
    elif kind == "Ellipsoid":
        s.put(
            path,
            sphere_geometry(path, 1.0, 24),
            material,
        )
        s.place(path, T @ np.diag(np.append(np.asarray(g.radii, dtype=float), 1.0)))
    elif hasattr(g, "vertices") and hasattr(g, "tri_indices") and g.num_tris > 0:
        V = np.asarray(g.vertices(), dtype=float)
        F = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))])
        s.put(path, triangle_geometry(path, V, F), material)
    else:
        return False
    return True


def _dae_object(path: str, content: bytes) -> dict[str, Any]:
    matrix = list(np.eye(4).reshape(-1))
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [],
        "materials": [],
        "object": {
            "uuid": uid(path, "object"),
            "type": "_meshfile_object",
            "format": "dae",
            "data": content.decode("utf-8", "replace"),
            "resources": {},
            "matrix": matrix,
        },
    }


def draw_object(s: MeshcatScene, obj: ObjectView) -> None:
    """Draw the grasped object, semi-transparent, at its pose."""
    material = three_material("object", COLOURS["object"], OBJECT_OPACITY)
    s.place("object", obj.pose)
    if obj.vertices is not None and obj.faces is not None:
        s.put("object/shape", triangle_geometry("object/shape", obj.vertices, obj.faces), material)
        return
    d = obj.dims
    if obj.shape == "sphere":
        geo = sphere_geometry("object/shape", float(d["radius"]), 32)
        s.put("object/shape", geo, material)
    elif obj.shape == "box":
        w, h, dp = (float(x) for x in d["size"])
        s.put(
            "object/shape",
            three_geometry("object/shape", "BoxGeometry", width=w, height=h, depth=dp),
            material,
        )
    elif obj.shape in ("cylinder", "capsule"):
        r, length = float(d["radius"]), float(d["length"])
        s.place("object/shape", _Y_TO_Z)
        s.put(
            "object/shape/body",
            cylinder_geometry("object/shape/body", r, r, length, 48),
            material,
        )
        if obj.shape == "capsule":
            for end, y in (("cap_top", 0.5 * length), ("cap_bottom", -0.5 * length)):
                p = f"object/shape/{end}"
                s.put(
                    p,
                    sphere_geometry(p, r, 32),
                    material,
                )
                s.place(p, translation(0.0, y, 0.0))
    else:
        raise InvalidInputError(
            f"cannot draw the object {obj.name!r}: shape {obj.shape!r} has no vertices"
        )


def _contact_frame(c: Contact) -> FloatArray:
    """Placement at the contact whose y axis is the normal (z up for planar contacts)."""
    if c.dim == 2:
        n = point3(c.normal)
        z = np.array([0.0, 0.0, 1.0])
        T = np.eye(4)
        T[:3, :3] = np.column_stack([np.cross(n, z), n, z])
        T[:3, 3] = point3(c.position)
        return T
    return frame_y(c.position, c.normal)


def draw_contacts(
    s: MeshcatScene, contacts: Sequence[Contact], views: Sequence[ContactView], radius: float
) -> None:
    """Draw each contact: point, inward normal, friction cone, torsion ring.

    The cone has the true half-angle atan μ; all are coloured by the contact's state.
    """
    for i, (c, v) in enumerate(zip(contacts, views, strict=True)):
        base = f"contacts/{i}"
        colour = COLOURS[v.status]
        s.place(base, _contact_frame(c))
        point = sphere_geometry(f"{base}/point", POINT_RADIUS * radius, 20)
        s.put(f"{base}/point", point, three_material(f"{base}/point", colour))
        s.arrow(
            f"{base}/normal",
            np.zeros(3),
            np.array([0.0, NORMAL_LENGTH * radius, 0.0]),
            colour,
            0.012 * radius,
        )
        if c.model != "frictionless" and c.friction > 0:
            phi = math.atan(c.friction)  # the cone's true half-angle
            slant = CONE_LENGTH * radius
            h, rho = slant * math.cos(phi), slant * math.sin(phi)
            cone_path = f"{base}/cone"
            material = three_material(cone_path, colour, CONE_OPACITY)
            if c.dim == 2:
                wedge = np.array([[0.0, 0.0, 0.0], [-rho, h, 0.0], [rho, h, 0.0]])
                s.put(cone_path, triangle_geometry(cone_path, wedge, [[0, 1, 2]]), material)
            else:
                geo = cylinder_geometry(cone_path, rho, 0.0, h, 48, open_ended=True)
                s.put(cone_path, geo, material)
                s.place(cone_path, translation(0.0, 0.5 * h, 0.0))  # apex at the contact
            rim = (
                _rim(rho, h, 64)
                if c.dim == 3
                else np.array([[-rho, h, 0.0], [0, 0, 0], [rho, h, 0.0]])
            )
            s.put(
                f"{base}/rim",
                line_geometry(f"{base}/rim", rim),
                three_material(f"{base}/rim", colour, kind="LineBasicMaterial"),
                "LineLoop" if c.dim == 3 else "LineSegments",
            )
        if c.model == "soft_finger":
            # |m_n| ≤ μ_t f_n: a ring of radius μ_t in the tangent plane marks the limit.
            mu_t = c.torsional_friction
            ring = cylinder_geometry(
                f"{base}/torsion", mu_t, mu_t, 0.02 * radius, 64, open_ended=True
            )
            s.put(f"{base}/torsion", ring, three_material(f"{base}/torsion", colour))


def draw_patches(s: MeshcatScene, contacts: Sequence[Contact], radius: float) -> None:
    """Draw each contact patch: its polygon's outline and a translucent fill.

    The patch's vertex contacts (point, normal, cone) are drawn by :func:`draw_contacts`;
    the outline joins them in order, sunk :data:`PATCH_LIFT` grasp radii into the
    (translucent) object: the pad in front of the patch hides anything outside it.
    """
    for k, patch in enumerate(contact_patches(tuple(contacts))):
        base = f"patches/{k}"
        lift = PATCH_LIFT * radius * patch.normal  # just inside the object's face
        V = patch.vertices + lift
        material = three_material(f"{base}/outline", COLOURS["patch"], kind="LineBasicMaterial")
        s.put(f"{base}/outline", line_geometry(f"{base}/outline", V), material, "LineLoop")
        if len(V) >= 3:
            fan = [[0, j, j + 1] for j in range(1, len(V) - 1)]
            fill = three_material(f"{base}/fill", COLOURS["patch"], PATCH_OPACITY)
            s.put(f"{base}/fill", triangle_geometry(f"{base}/fill", V, fan), fill)


def _rim(rho: float, h: float, k: int) -> FloatArray:
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    return np.column_stack([rho * np.cos(t), np.full(k, h), rho * np.sin(t)])


def force_vector(c: Contact, f: FloatArray) -> FloatArray:
    """The force p_i of a contact as a world 3-vector (a frictionless one is along n)."""
    if c.model == "frictionless":
        return point3(c.normal) * float(f[0])
    return point3(f[: c.dim])


def draw_forces(
    s: MeshcatScene, contacts: Sequence[Contact], views: Sequence[ContactView], radius: float
) -> None:
    """Draw the certificate contact forces as arrows from the contact points.

    The largest is :data:`FORCE_LENGTH` grasp radii long.
    """
    vectors = [
        force_vector(c, v.force) if v.force is not None else np.zeros(3)
        for c, v in zip(contacts, views, strict=True)
    ]
    largest = max((float(np.linalg.norm(f)) for f in vectors), default=0.0)
    if largest <= 0:
        return
    scale = FORCE_LENGTH * radius / largest  # m per N
    for i, (c, f) in enumerate(zip(contacts, vectors, strict=True)):
        # The force the hand applies to the object, from the contact point into the object.
        s.arrow(f"forces/{i}", point3(c.position), scale * f, COLOURS["force"], 0.02 * radius)


def draw_free_motions(
    s: MeshcatScene, grasp: Any, cone: Any, centre: FloatArray, radius: float
) -> None:
    """Draw the free-motion cone's rays and lineality.

    Each motion shows the velocity of the grasp centre and, if it turns, its screw axis.
    """
    rays = np.asarray(getattr(cone, "rays", np.zeros((grasp.d, 0))), dtype=float)
    lineality = np.asarray(getattr(cone, "lineality", np.zeros((grasp.d, 0))), dtype=float)
    for name, M in (("rays", rays), ("lineality", lineality)):
        if M.ndim != 2 or M.shape[0] != grasp.d or not np.isfinite(M).all():
            raise InvalidInputError(
                f"free_motion.{name} must be {grasp.d} x k for this grasp, got shape {M.shape}"
            )
    A = getattr(cone, "A", None)
    if A is not None:
        check_constraints(grasp, np.asarray(A, dtype=float))
    origin = point3(grasp.object_origin)
    items = [(f"ray_{k}", u, 1) for k, u in enumerate(rays.T)]
    items += [(f"line_{k}", u, 2) for k, u in enumerate(lineality.T)]
    for name, u, heads in items:
        if grasp.d == 3:  # planar (vx, vy, ω_z)
            v, w = np.array([u[0], u[1], 0.0]), np.array([0.0, 0.0, u[2]])
        else:
            v, w = np.asarray(u[:3]), np.asarray(u[3:])
        path = f"free_motions/{name}"
        length = MOTION_LENGTH * radius
        v_centre = v + np.cross(w, centre - origin)  # velocity of the grasp centre
        nv, nw = float(np.linalg.norm(v_centre)), float(np.linalg.norm(w))
        if nv > ROTATION_RTOL * max(nv, nw * radius):
            tail = centre if heads == 1 else centre - 0.5 * length * v_centre / nv
            s.arrow(
                f"{path}/velocity",
                tail,
                length * v_centre / nv,
                COLOURS["motion"],
                0.015 * radius,
                heads,
            )
        if nw * radius > ROTATION_RTOL * max(float(np.linalg.norm(v)), nw * radius):
            axis = origin + np.cross(w, v) / nw**2  # a point of the screw axis
            if np.linalg.norm(axis - centre) <= MAX_AXIS_DISTANCE * radius:
                # Nearest point of the axis to the centre, the axis drawn through it.
                wh = w / nw
                foot = axis + ((centre - axis) @ wh) * wh
                s.arrow(
                    f"{path}/axis",
                    foot - 0.5 * length * wh,
                    length * wh,
                    COLOURS["motion"],
                    0.008 * radius,
                    heads,
                )
                ring = cylinder_geometry(
                    f"{path}/axis/ring",
                    0.12 * radius,
                    0.12 * radius,
                    0.02 * radius,
                    48,
                    open_ended=True,
                )
                s.put(
                    f"{path}/axis/ring",
                    ring,
                    three_material(f"{path}/axis/ring", COLOURS["motion"]),
                )
                s.place(f"{path}/axis/ring", translation(0.0, 0.75 * length, 0.0))


def draw_world_axes(s: MeshcatScene, radius: float) -> None:
    """Draw the world axes (x red, y green, z blue), half a grasp radius long."""
    L = 0.5 * radius
    points = np.array([[0, 0, 0], [L, 0, 0], [0, 0, 0], [0, L, 0], [0, 0, 0], [0, 0, L]])
    for k, (axis, colour) in enumerate((("x", 0xE53935), ("y", 0x43A047), ("z", 0x1E88E5))):
        path = f"world/{axis}"
        s.put(
            path,
            line_geometry(path, points[2 * k : 2 * k + 2]),
            three_material(path, colour, kind="LineBasicMaterial"),
            "LineSegments",
        )


def rgba_colour(rgba: ArrayLike) -> tuple[int, float]:
    """An RGBA colour in [0, 1] as (0xRRGGBB, opacity)."""
    c = np.clip(np.asarray(rgba, dtype=float).reshape(-1), 0.0, 1.0)
    r, g, b = (round(255 * float(x)) for x in c[:3])
    return (r << 16) | (g << 8) | b, float(c[3]) if c.size > 3 else 1.0
