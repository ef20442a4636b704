"""Standalone meshcat HTML snapshots of a grasp: :func:`snapshot`.

A snapshot is ONE HTML file: meshcat's viewer (three.js) inlined, the scene as meshcat
drawing commands embedded in it, a legend on top. It opens offline from disk; nothing is
fetched from the network and no server or port is involved, neither when writing nor when
viewing.

meshcat's own ``Visualizer.static_html()`` asks a running ZMQ server for the scene.
:class:`SceneRecorder` stands in for that server: it is the ``window`` of a
``meshcat.Visualizer``, keeps the commands it receives in the server's scene tree (same
update rules, same walk order) and writes the server's HTML template around them, byte for
byte what ``static_html()`` would return for the same commands.

What a snapshot shows (paths under ``/meshcat`` in the viewer's scene tree):

* ``hand``: the hand at q with its URDF visual geometry (meshes embedded from their files:
  STL, DAE with its own materials, OBJ; primitives as meshcat primitives);
* ``object``: the grasped object, semi-transparent;
* ``contacts/<i>``: each contact's point, inward normal and friction cone with the true
  half-angle atan μ (a wedge for planar contacts; a soft finger's torsional limit drawn as a
  ring of radius μ_t in the tangent plane), coloured by its friction margin σ_f of Eq. (11)
  when a force-closure result is given: inside, marginal or violated;
* ``forces``: the certificate contact forces of the force-closure result (the forces the
  hand applies to the object), arrows from the contact points, the largest
  :data:`FORCE_LENGTH` grasp radii long;
* ``free_motions``: the rays (and lineality directions) of the free-motion cone: arrows for
  the velocity of the grasp centre, axes for rotations (right-hand rule);
* ``world``: the world axes (x red, y green, z blue).

The camera looks at the grasp: the scene is shifted so that the centre of the contacts, the
object and the fingertips sits at the viewer's orbit target, and the camera is placed far
enough to see a sphere of :data:`FRAME_MARGIN` times the grasp's radius.
"""

from __future__ import annotations

import base64
import functools
import html
import math
import os
import re
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...model.contact import Contact, normal_frame
from ...errors import InvalidInputError

FloatArray = NDArray[np.float64]

#: A contact whose friction margin is within this fraction of its force, |σ_f| ≤ r‖D p‖, is
#: drawn as marginal (about 1° from the cone's surface for a 45° cone).
MARGINAL_RTOL = 0.02
#: A contact carrying less than this fraction of the largest contact force counts as
#: unloaded, hence marginal: it sits at the apex of its cone.
UNLOADED_RTOL = 1e-6
#: Grasps smaller than this (m) are framed as if they had this radius (a single contact).
MIN_RADIUS = 1e-3
#: The camera sees a sphere of this many grasp radii about the grasp centre.
FRAME_MARGIN = 1.8
#: Vertical field of view of meshcat's default camera (degrees).
CAMERA_FOV = 75.0
#: Contacts spread less than this fraction along their second principal direction count
#: as collinear when the camera direction is chosen.
PLANE_RTOL = 1e-6
#: The automatic camera is raised by this much (tangent of the elevation added).
VIEW_TILT = 0.4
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
#: Results must belong to the grasp: certificate forces with ‖G p‖ above this fraction of
#: ‖G‖‖p‖, or a free-motion cone whose constraint columns differ from the grasp's by more
#: than this (as unit vectors), are refused.
RESULT_RTOL = 1e-6
#: Rotation axes farther than this many grasp radii from the centre are not drawn (the
#: motion's velocity at the centre still is).
MAX_AXIS_DISTANCE = 3.0
#: Opacity of the object and of the friction cones.
OBJECT_OPACITY = 0.4
CONE_OPACITY = 0.35

#: Colours (0xRRGGBB) of the contact states and the other glyphs.
COLOURS = {
    "inside": 0x2E7D32,
    "marginal": 0xF9A825,
    "violated": 0xC62828,
    "contact": 0x1E88E5,
    "force": 0x8E24AA,
    "motion": 0x00838F,
    "object": 0xFFCC80,
}
#: Background gradient (top, bottom), RGB in [0, 1]: light, so that dark hands stand out.
BACKGROUND = ((0.98, 0.98, 0.99), (0.78, 0.82, 0.88))

_NAMESPACE = uuid.UUID("6f1c1f4e-7a3b-4c59-9d2e-5b1f0d7c4a21")
# Three.js puts a cylinder's axis along y; URDF and coal put it along z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
_STATUS_TEXT = {
    "inside": "inside its cone",
    "marginal": "on its cone (marginal)",
    "violated": "outside its cone",
    "contact": "no force-closure result",
}


# ====================================================================== recorder


class _Node:
    """One node of the meshcat server's scene tree (meshcat/servers/tree.py)."""

    __slots__ = ("animation", "children", "object", "properties", "transform")

    def __init__(self) -> None:
        self.children: dict[str, _Node] = {}
        self.object: bytes | None = None
        self.properties: list[bytes] = []
        self.transform: bytes | None = None
        self.animation: bytes | None = None

    def find(self, path: Sequence[str]) -> _Node:
        node = self
        for name in path:  # created on the way, as the server's defaultdict does
            node = node.children.setdefault(name, _Node())
        return node

    def walk(self) -> Iterator[_Node]:
        yield self
        for child in self.children.values():
            yield from child.walk()


class SceneRecorder:
    """A meshcat ``window`` that records drawing commands instead of sending them to a server.

    Give it to ``meshcat.Visualizer(window=recorder)`` (or use :attr:`visualizer`) and draw as
    usual; :meth:`static_html` then returns what ``Visualizer.static_html()`` returns from a
    live ZMQ server after the same commands. Nothing is started, no port is opened.
    """

    def __init__(self) -> None:
        self._tree = _Node()

    @property
    def visualizer(self) -> Any:
        """A ``meshcat.Visualizer`` at ``/meshcat`` whose commands this recorder keeps."""
        import meshcat

        return meshcat.Visualizer(window=self)

    def send(self, command: Any) -> None:
        """Record one meshcat command (what ``ViewerWindow.send`` would send over ZMQ).

        Args:
            command: Anything with a ``lower()`` giving the command's dictionary, as
                ``meshcat.commands.SetObject`` and its siblings do.
        """
        import umsgpack

        data = command.lower()
        self.record(data["type"], data["path"], umsgpack.packb(data))

    def record(self, kind: str, path: str, payload: bytes) -> None:
        """Apply one encoded command to the scene tree, as the meshcat server does.

        Args:
            kind: ``"set_object"``, ``"set_transform"``, ``"set_property"``,
                ``"set_animation"`` or ``"delete"``.
            path: The command's path, e.g. ``"/meshcat/hand"``.
            payload: The msgpack-encoded command.

        Raises:
            InvalidInputError: for another kind of command (the server refuses those too).
        """
        parts = [p for p in path.split("/") if p]
        if kind == "set_object":
            node = self._tree.find(parts)
            node.object = payload
            node.properties = []
        elif kind == "set_transform":
            self._tree.find(parts).transform = payload
        elif kind == "set_property":
            self._tree.find(parts).properties.append(payload)
        elif kind == "set_animation":
            self._tree.find(parts).animation = payload
        elif kind == "delete":
            if parts:
                self._tree.find(parts[:-1]).children.pop(parts[-1], None)
            else:
                self._tree = _Node()
        else:
            raise InvalidInputError(f'meshcat command "{kind}" cannot be recorded in a snapshot')

    def commands(self) -> list[bytes]:
        """The encoded commands that rebuild the scene, in the server's order."""
        out: list[bytes] = []
        for node in self._tree.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out

    def static_html(self) -> str:
        """The standalone HTML page of the recorded scene (meshcat's ``static_html()``)."""
        commands = "".join(_fetch_command(c) for c in self.commands())
        return _TEMPLATE.format(mainminjs=_viewer_js(), commands=commands)


def _fetch_command(data: bytes) -> str:
    # meshcat/servers/zmqserver.py create_command: a data: URL, so nothing leaves the page.
    return """
fetch("data:application/octet-binary;base64,{}")
    .then(res => res.arrayBuffer())
    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
    """.format(base64.b64encode(data).decode("utf-8"))


# meshcat/servers/zmqserver.py, ZMQWebSocketBridge.handle_zmq("get_scene"), verbatim.
_TEMPLATE = """
                <!DOCTYPE html>
                <html>
                    <head> <meta charset=utf-8> <title>MeshCat</title> </head>
                    <body>
                        <div id="meshcat-pane">
                        </div>
                        <script>
                            {mainminjs}
                        </script>
                        <script>
                            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
                            {commands}
                        </script>
                         <style>
                            body {{margin: 0; }}
                            #meshcat-pane {{
                                width: 100vw;
                                height: 100vh;
                                overflow: hidden;
                            }}
                        </style>
                        <script id="embedded-json"></script>
                    </body>
                </html>
            """  # noqa: E501


@functools.cache
def _viewer_js() -> str:
    import meshcat

    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


# ====================================================================== meshcat objects


class _Raw:
    """A geometry or material given by its three.js JSON (meshcat's Geometry interface)."""

    def __init__(self, field: str, data: dict[str, Any]) -> None:
        self.field = field
        self.data = data
        self.uuid = data["uuid"]

    def lower_in_object(self, object_data: dict[str, Any]) -> str:
        object_data.setdefault(self.field, []).append(self.data)
        return self.uuid

    def intrinsic_transform(self) -> FloatArray:
        return np.eye(4)


class _RawCommand:
    """A meshcat command given by its dictionary (for objects meshcat-python cannot build)."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data


def _uid(path: str, role: str) -> str:
    # Deterministic ids: the same grasp gives the same file, byte for byte.
    return str(uuid.uuid5(_NAMESPACE, f"{path}#{role}"))


def _material(
    path: str, colour: int, opacity: float = 1.0, kind: str = "MeshLambertMaterial"
) -> _Raw:
    transparent = opacity < 1.0
    return _Raw(
        "materials",
        {
            "uuid": _uid(path, "material"),
            "type": kind,
            "color": int(colour),
            "side": 2,  # both faces: cones and wedges are open surfaces
            "transparent": transparent,
            "opacity": float(opacity),
            # Transparent glyphs must not hide what lies behind them.
            "depthWrite": not transparent,
        },
    )


def _geometry(path: str, kind: str, **params: Any) -> _Raw:
    return _Raw("geometries", {"uuid": _uid(path, "geometry"), "type": kind, **params})


def _cylinder(
    path: str, top: float, bottom: float, height: float, segments: int, open_ended: bool = False
) -> _Raw:
    """A three.js cylinder (a cone when ``top`` is 0) along y, centred at the origin."""
    return _geometry(
        path,
        "CylinderGeometry",
        radiusTop=float(top),
        radiusBottom=float(bottom),
        height=float(height),
        radialSegments=segments,
        openEnded=open_ended,
    )


def _sphere(path: str, radius: float, segments: int) -> _Raw:
    return _geometry(
        path,
        "SphereGeometry",
        radius=float(radius),
        widthSegments=segments,
        heightSegments=max(segments * 2 // 3, 8),
    )


def _triangles(path: str, vertices: ArrayLike, faces: ArrayLike) -> _Raw:
    import umsgpack

    v = np.ascontiguousarray(np.asarray(vertices, dtype=np.float32))
    f = np.ascontiguousarray(np.asarray(faces, dtype=np.uint32))
    # meshcat.geometry.pack_numpy_array: typed arrays as msgpack extensions (three.js codes).
    return _geometry(
        path,
        "BufferGeometry",
        data={
            "attributes": {
                "position": {
                    "itemSize": 3,
                    "type": "Float32Array",
                    "array": umsgpack.Ext(0x17, v.tobytes()),
                    "normalized": False,
                }
            },
            "index": {
                "itemSize": 1,
                "type": "Uint32Array",
                "array": umsgpack.Ext(0x16, f.reshape(-1).tobytes()),
                "normalized": False,
            },
        },
    )


def _line_geometry(path: str, points: ArrayLike) -> _Raw:
    import umsgpack

    p = np.ascontiguousarray(np.asarray(points, dtype=np.float32))
    return _geometry(
        path,
        "BufferGeometry",
        data={
            "attributes": {
                "position": {
                    "itemSize": 3,
                    "type": "Float32Array",
                    "array": umsgpack.Ext(0x17, p.tobytes()),
                    "normalized": False,
                }
            }
        },
    )


class _Scene:
    """Drawing helpers on top of a recorder's visualizer."""

    def __init__(self, recorder: SceneRecorder) -> None:
        import meshcat.geometry

        self.recorder = recorder
        self.vis = recorder.visualizer
        self._mg = meshcat.geometry
        self.skipped: list[str] = []

    def put(self, path: str, geometry: _Raw, material: _Raw, kind: str = "Mesh") -> None:
        """set_object at /meshcat/<path> with a deterministic object id."""
        mg = self._mg
        cls = {"Mesh": mg.Mesh, "LineSegments": mg.LineSegments, "LineLoop": mg.LineLoop}[kind]
        obj = cls(geometry, material)
        obj.uuid = _uid(path, "object")
        self.vis[path].set_object(obj)

    def place(self, path: str, T: ArrayLike) -> None:
        self.vis[path].set_transform(np.asarray(T, dtype=float))

    def raw_object(self, path: str, obj: dict[str, Any]) -> None:
        full = self.vis[path].path.lower()
        self.recorder.send(_RawCommand({"type": "set_object", "path": full, "object": obj}))

    def arrow(
        self,
        path: str,
        tail: FloatArray,
        vector: FloatArray,
        colour: int,
        radius: float,
        heads: int = 1,
    ) -> None:
        """An arrow from ``tail`` along ``vector``: a shaft and a cone head (two if heads=2)."""
        length = float(np.linalg.norm(vector))
        if length <= 0:
            return
        head = min(4.0 * radius, 0.4 * length)
        shaft = length - head * heads
        self.place(path, _frame_y(tail, vector / length))
        mat = _material(f"{path}/shaft", colour)
        start = head if heads == 2 else 0.0
        if shaft > 0:
            geo = _cylinder(f"{path}/shaft", radius, radius, shaft, 16)
            self.put(f"{path}/shaft", geo, mat)
            self.place(f"{path}/shaft", _translation(0.0, start + 0.5 * shaft, 0.0))
        cone = _cylinder(f"{path}/head", 0.0, 2.2 * radius, head, 24)
        self.put(f"{path}/head", cone, _material(f"{path}/head", colour))
        self.place(f"{path}/head", _translation(0.0, length - 0.5 * head, 0.0))
        if heads == 2:
            back = _cylinder(f"{path}/tail", 2.2 * radius, 0.0, head, 24)
            self.put(f"{path}/tail", back, _material(f"{path}/tail", colour))
            self.place(f"{path}/tail", _translation(0.0, 0.5 * head, 0.0))


def _translation(x: float, y: float, z: float) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _frame_y(origin: ArrayLike, direction: FloatArray) -> FloatArray:
    """A placement at ``origin`` whose y axis is the unit vector ``direction``."""
    F = normal_frame(np.asarray(direction, dtype=float))  # columns t1, t2, n
    T = np.eye(4)
    T[:3, :3] = np.column_stack([F[:, 0], F[:, 2], -F[:, 1]])  # x = t1, y = n, z = t1 × n
    T[:3, 3] = origin
    return T


def _hex(colour: int) -> str:
    return f"#{colour:06x}"


def _rgba_colour(rgba: ArrayLike) -> tuple[int, float]:
    c = np.clip(np.asarray(rgba, dtype=float).reshape(-1), 0.0, 1.0)
    r, g, b = (round(255 * float(x)) for x in c[:3])
    return (r << 16) | (g << 8) | b, float(c[3]) if c.size > 3 else 1.0


# ====================================================================== the grasp's scene


@dataclass(frozen=True)
class ContactView:
    """How one contact is drawn.

    Attributes:
        label: The contact's label.
        status: ``"inside"``, ``"marginal"``, ``"violated"`` or ``"contact"`` (no result).
        margin: σ_f of Eq. (11) from the force-closure result (negative inside), or None.
        force: The certificate contact force p_i (world frame), or None.
    """

    label: str
    status: str
    margin: float | None
    force: FloatArray | None


@dataclass(frozen=True)
class GraspScene:
    """A grasp drawn with meshcat, ready to be written as one HTML file.

    Attributes:
        recorder: The recorded meshcat scene (delete ``/meshcat`` for an empty scene seen by
            the same camera).
        title: The page title.
        legend: The HTML of the legend laid over the viewer.
        centre: World point the camera looks at (the grasp centre).
        radius: Radius of the grasp about ``centre`` (m); glyphs are sized by it.
        camera: World position of the camera.
        contacts: How each contact is drawn.
        skipped: Hand geometries that could not be drawn (named in the legend too).
    """

    recorder: SceneRecorder
    title: str
    legend: str
    centre: FloatArray
    radius: float
    camera: FloatArray
    contacts: tuple[ContactView, ...] = ()
    skipped: tuple[str, ...] = ()

    def html(self) -> str:
        """The standalone HTML page: meshcat's static page, titled, with the legend."""
        page = self.recorder.static_html()
        page = page.replace(
            "<title>MeshCat</title>", f"<title>{html.escape(self.title)}</title>", 1
        )
        head, sep, tail = page.rpartition("</body>")
        return head + self.legend + sep + tail

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`html` to ``path`` (UTF-8) and return the path.

        Raises:
            InvalidInputError: if the folder of ``path`` does not exist or ``path`` is a
                folder.
        """
        out = Path(path)
        if out.is_dir():
            raise InvalidInputError(f"snapshot path {str(out)!r} is a folder; give a file name")
        if not out.parent.is_dir():
            raise InvalidInputError(
                f"snapshot path {str(out)!r}: folder {str(out.parent)!r} does not exist"
            )
        out.write_text(self.html(), encoding="utf-8")
        return out


def snapshot(
    grasp_or_report: Any,
    path: str | os.PathLike[str],
    *,
    force_closure: Any = None,
    free_motion: Any = None,
    title: str | None = None,
    view: ArrayLike | None = None,
    geometry: str = "visual",
) -> Path:
    """Write a standalone HTML snapshot of a grasp (meshcat viewer, no network, no server).

    Args:
        grasp_or_report: A :class:`~prehensile.Grasp`, or a :class:`~prehensile.GraspReport`
            (anything with ``grasp`` and optionally ``force_closure``, ``free_motion``,
            ``form_closure`` and ``quality``), whose results are drawn.
        path: The HTML file to write.
        force_closure: A force-closure result (``contact_forces``, ``friction_margins``,
            ``is_force_closure``, ``status``) to draw; overrides the report's.
        free_motion: A free-motion cone (``rays``, ``lineality``) computed about the grasp's
            ``object_origin``, as :func:`~prehensile.free_motion_cone` does for a grasp;
            overrides the report's.
        title: The page title and the legend's heading; the hand's name by default.
        view: Direction from the grasp centre towards the camera (world frame). If None:
            along the direction the contacts spread least in (the normal of a planar
            grasp), from the side away from the palm, raised by :data:`VIEW_TILT`.
        geometry: ``"visual"`` or ``"collision"``: which of the hand's geometries to draw.

    Returns:
        The path written.

    Raises:
        InvalidInputError: for something that is not a grasp or a report, results that do
            not belong to the grasp (other contacts or dimension), an object that cannot be
            drawn, a zero ``view``, or a folder that does not exist.
    """
    scene = grasp_scene(
        grasp_or_report,
        force_closure=force_closure,
        free_motion=free_motion,
        title=title,
        view=view,
        geometry=geometry,
    )
    return scene.write(path)


def grasp_scene(
    grasp_or_report: Any,
    *,
    force_closure: Any = None,
    free_motion: Any = None,
    title: str | None = None,
    view: ArrayLike | None = None,
    geometry: str = "visual",
) -> GraspScene:
    """The meshcat scene :func:`snapshot` writes, for inspection before writing.

    Takes the arguments of :func:`snapshot` but ``path``.

    Raises:
        InvalidInputError: as :func:`snapshot`.
    """
    grasp, report = _unpack(grasp_or_report)
    if force_closure is None and report is not None:
        force_closure = getattr(report, "force_closure", None)
    if free_motion is None and report is not None:
        free_motion = getattr(report, "free_motion", None)
    if geometry not in ("visual", "collision"):
        raise InvalidInputError(f'geometry must be "visual" or "collision", got {geometry!r}')
    contacts: tuple[Contact, ...] = tuple(grasp.contacts)
    views = _contact_views(grasp, force_closure)
    hand = getattr(grasp, "hand", None)
    obj = _object_view(getattr(grasp, "obj", None))
    parts = [] if hand is None else _hand_geometry(hand, grasp.q, geometry)
    centre, radius = _framing(contacts, obj, hand, grasp.q)
    # Where the hand's geometry is, to look at the grasp from the other side.
    hand_centre = np.mean([T[:3, 3] for _, T in parts], axis=0) if parts else None
    direction = _view_direction(view, contacts, centre, radius, hand_centre)
    distance = FRAME_MARGIN * radius / math.sin(math.radians(0.5 * CAMERA_FOV))
    camera = centre + distance * direction

    recorder = SceneRecorder()
    s = _Scene(recorder)
    _set_stage(s, centre, distance, direction)
    _draw_hand(s, parts)
    if obj is not None:
        _draw_object(s, obj)
    _draw_contacts(s, contacts, views, radius)
    if force_closure is not None:
        _draw_forces(s, contacts, views, radius)
    if free_motion is not None:
        _draw_free_motions(s, grasp, free_motion, centre, radius)
    _draw_world_axes(s, radius)

    name = title or (getattr(hand, "name", None) if hand is not None else None) or "grasp"
    legend = _legend(name, grasp, report, force_closure, free_motion, views, s.skipped)
    return GraspScene(
        recorder, name, legend, centre, radius, camera, tuple(views), tuple(s.skipped)
    )


# ----------------------------------------------------------------------- inputs


def _unpack(value: Any) -> tuple[Any, Any]:
    """(grasp, report or None) from a Grasp or anything carrying one as ``.grasp``."""
    from ...model.grasp import Grasp

    if isinstance(value, Grasp):
        return value, None
    inner = getattr(value, "grasp", None)
    if isinstance(inner, Grasp):
        return inner, value
    raise InvalidInputError(
        f"snapshot needs a prehensile.Grasp or a GraspReport, got {type(value).__name__}"
    )


def _contact_views(grasp: Any, result: Any) -> list[ContactView]:
    contacts = grasp.contacts
    if result is None:
        return [ContactView(c.label, "contact", None, None) for c in contacts]
    forces = getattr(result, "contact_forces", None)
    margins = getattr(result, "friction_margins", None)
    if forces is None or margins is None:
        raise InvalidInputError(
            "force_closure must be a force-closure result with contact_forces and "
            f"friction_margins, got {type(result).__name__}"
        )
    forces = [np.asarray(f, dtype=float).reshape(-1) for f in forces]
    margins = np.asarray(margins, dtype=float).reshape(-1)
    if len(forces) != len(contacts) or margins.size != len(contacts):
        raise InvalidInputError(
            f"the force-closure result has {len(forces)} contact forces and {margins.size} "
            f"margins, but the grasp has {len(contacts)} contacts"
        )
    loads = []
    for c, f in zip(contacts, forces, strict=True):
        if f.size != c.n_components or not np.isfinite(f).all():
            raise InvalidInputError(
                f"{c.label}: the force-closure result gives {f.tolist()}, not "
                f"{c.n_components} finite force components ({c.model})"
            )
        loads.append(float(np.linalg.norm(c.norm_weights * f)))
    p = np.concatenate(forces)
    residual = float(np.linalg.norm(grasp.G @ p))
    if residual > RESULT_RTOL * float(np.linalg.norm(grasp.G, 2)) * float(np.linalg.norm(p)):
        raise InvalidInputError(
            f"the force-closure result's contact forces are not internal forces of this grasp "
            f"(‖G p‖ = {residual:.3g}): it was computed for another grasp"
        )
    largest = max(loads, default=0.0)
    views = []
    for c, f, sigma, load in zip(contacts, forces, margins, loads, strict=True):
        if load <= UNLOADED_RTOL * largest or abs(sigma) <= MARGINAL_RTOL * load:
            status = "marginal"
        else:
            status = "inside" if sigma < 0 else "violated"  # σ_f < 0 inside (Eq. 11)
        views.append(ContactView(c.label, status, float(sigma), f))
    return views


@dataclass(frozen=True)
class _ObjectView:
    shape: str
    dims: dict[str, Any]
    pose: FloatArray
    vertices: FloatArray | None
    faces: NDArray[np.int64] | None
    name: str

    def world_points(self) -> FloatArray:
        """Points whose bounding box contains the object (world frame)."""
        if self.vertices is not None:
            local = self.vertices
        else:
            h = _half_extents(self.shape, self.dims)
            local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        return np.asarray(local @ self.pose[:3, :3].T + self.pose[:3, 3])


def _half_extents(shape: str, d: dict[str, Any]) -> FloatArray:
    if shape == "sphere":
        return np.full(3, float(d["radius"]))
    if shape == "box":
        return 0.5 * np.asarray(d["size"], dtype=float)
    r, half = float(d["radius"]), 0.5 * float(d["length"])
    return np.array([r, r, half + (r if shape == "capsule" else 0.0)])


def _object_view(obj: Any) -> _ObjectView | None:
    """The drawing interface of an object, as :mod:`prehensile.objects` has it.

    ``shape`` (a name), ``dimensions`` (a dict), ``pose`` (4 x 4) and, for hulls and meshes,
    ``vertices`` and ``faces`` in the object frame.
    """
    if obj is None:
        return None
    shape = getattr(obj, "shape", None)
    if not isinstance(shape, str) or not hasattr(obj, "pose") or not hasattr(obj, "dimensions"):
        raise InvalidInputError(
            f"cannot draw the grasp's object {type(obj).__name__}: it needs a shape name, "
            "dimensions, a pose and (for hulls and meshes) vertices and faces"
        )
    name = str(getattr(obj, "name", None) or shape)
    try:
        pose = np.asarray(obj.pose, dtype=float)
        dims = dict(obj.dimensions)
        vertices = getattr(obj, "vertices", None)
        faces = getattr(obj, "faces", None)
        if vertices is not None:
            vertices = np.asarray(vertices, dtype=float).reshape(-1, 3)
            if faces is None:
                raise ValueError("it has vertices but no faces")
            faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        view = _ObjectView(shape, dims, pose, vertices, faces, name)
        points = view.world_points()
    except (TypeError, ValueError, KeyError) as exc:
        raise InvalidInputError(f"cannot draw the object {name!r} ({shape}): {exc}") from None
    if pose.shape != (4, 4) or not np.isfinite(points).all():
        raise InvalidInputError(f"cannot draw the object {name!r}: its pose or size is not finite")
    return view


def _point3(v: ArrayLike) -> FloatArray:
    a = np.asarray(v, dtype=float).reshape(-1)
    return a if a.size == 3 else np.append(a, 0.0)  # planar contacts lie in z = 0


def _framing(
    contacts: Sequence[Contact], obj: _ObjectView | None, hand: Any, q: Any
) -> tuple[FloatArray, float]:
    """Centre and radius of the bounding box of the contacts, the object and the fingertips."""
    points = [_point3(c.position) for c in contacts]
    if obj is not None:
        points.extend(obj.world_points())
    if hand is not None and q is not None and len(hand.fingertips):
        tips = hand.link_placements(q, hand.fingertips)
        points.extend(T[:3, 3] for T in tips.values())
    P = np.array(points)
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, MIN_RADIUS)
    return centre, radius


def _view_direction(
    view: ArrayLike | None,
    contacts: Sequence[Contact],
    centre: FloatArray,
    radius: float,
    hand_centre: FloatArray | None,
) -> FloatArray:
    """Unit direction from the grasp centre to the camera."""
    if view is not None:
        v = np.asarray(view, dtype=float).reshape(-1)
        norm = float(np.linalg.norm(v)) if v.size == 3 else 0.0
        if not norm > 0 or not np.isfinite(norm):
            raise InvalidInputError(f"view must be a non-zero 3-vector, got {v.tolist()}")
        return v / norm
    up = np.array([0.0, 0.0, 1.0])
    approach = None  # from the hand to the grasp
    if hand_centre is not None:
        a = centre - hand_centre
        if np.linalg.norm(a) > 1e-9 * radius:
            approach = a / np.linalg.norm(a)
    P = np.array([_point3(c.position) for c in contacts])
    N = np.array([_point3(c.normal) for c in contacts])
    # Principal directions of the contact points (in grasp radii) and normals: look along
    # the one they spread least in, so that the contacts are seen side by side.
    _, sv, vt = np.linalg.svd(np.vstack([(P - centre) / radius, N]))
    sv = np.append(sv, np.zeros(3 - sv.size))
    if sv[1] > PLANE_RTOL * sv[0]:
        k = vt[2] if vt.shape[0] > 2 else np.cross(vt[0], vt[1])
    else:  # collinear (two opposing contacts): look across the line and the approach
        k = np.cross(vt[0], approach if approach is not None else up)
        if np.linalg.norm(k) < 1e-6:
            k = np.cross(vt[0], np.array([1.0, 0.0, 0.0]))
    k = k / np.linalg.norm(k)
    if approach is not None:
        if float(k @ approach) < 0:
            k = -k  # look from beyond the grasp: the hand stays behind it
    elif k[2] < 0:
        k = -k
    # Raise the camera a little so that depth shows (for a view from above: move it south).
    lift = up - (up @ k) * k
    if np.linalg.norm(lift) < 0.3:
        south = np.array([0.0, -1.0, 0.0])
        lift = south - (south @ k) * k
    d = k + VIEW_TILT * lift / np.linalg.norm(lift)
    return np.asarray(d / np.linalg.norm(d))


# ----------------------------------------------------------------------- drawing


def _set_stage(s: _Scene, centre: FloatArray, distance: float, direction: FloatArray) -> None:
    """Background, hidden default grid and axes, the shift to the centre, the camera."""
    top, bottom = BACKGROUND
    s.vis["/Background"].set_property("top_color", list(top))
    s.vis["/Background"].set_property("bottom_color", list(bottom))
    s.vis["/Grid"].set_property("visible", False)
    s.vis["/Axes"].set_property("visible", False)
    # The viewer orbits about its origin: shift the scene so that the grasp centre is there.
    s.vis.set_transform(_translation(*(-centre)))
    cam = s.vis["/Cameras/default/rotated/<object>"]
    x, y, z = distance * direction
    # The camera's parent is rotated by +90° about x (three.js is y-up): world (x, y, z) is
    # (x, z, −y) in its frame.
    cam.set_property("position", [float(x), float(z), float(-y)])
    cam.set_property("near", distance / 100.0)
    cam.set_property("far", distance * 100.0)


def _hand_geometry(hand: Any, q: Any, which: str) -> list[tuple[Any, FloatArray]]:
    """The hand's visual (or collision) geometry objects with their world placements at q."""
    import pinocchio as pin

    if q is None:
        raise InvalidInputError(f'the grasp has hand "{hand.name}" but no configuration q')
    model = hand.model
    gmodel = hand.visual_model if which == "visual" else hand.collision_model
    data = model.createData()  # not the hand's own: a snapshot leaves the hand untouched
    gdata = pin.GeometryData(gmodel)
    pin.forwardKinematics(model, data, hand.q_full(q))
    pin.updateGeometryPlacements(model, data, gmodel, gdata)
    return [
        (go, np.asarray(gdata.oMg[i].homogeneous, dtype=float))
        for i, go in enumerate(gmodel.geometryObjects)
    ]


def _draw_hand(s: _Scene, geometry: list[tuple[Any, FloatArray]]) -> None:
    files: dict[str, bytes] = {}
    for i, (go, T) in enumerate(geometry):
        path = "hand/" + re.sub(r"[^A-Za-z0-9_.\-]", "_", go.name or f"geometry_{i}")
        colour, opacity = _rgba_colour(go.meshColor)
        if not _draw_geometry(s, path, go, T, colour, opacity, files):
            s.skipped.append(f"{go.name} ({type(go.geometry).__name__})")


def _draw_geometry(
    s: _Scene,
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
    material = _material(path, colour, opacity, "MeshPhongMaterial")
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
        geo = _geometry(path, "_meshfile_geometry", format=suffix[1:], data=data)
        s.put(path, geo, material)
        return True
    s.place(path, T)
    if kind == "Box":
        geo = _geometry(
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
            _sphere(path, float(g.radius), 24),
            material,
        )
    elif kind in ("Cylinder", "Cone", "Capsule"):
        s.place(path, T @ _Y_TO_Z)
        r, h = float(g.radius), 2.0 * float(g.halfLength)
        top = 0.0 if kind == "Cone" else r
        s.put(
            f"{path}/body",
            _cylinder(f"{path}/body", top, r, h, 32),
            material,
        )
        if kind == "Capsule":
            for end, y in (("cap_top", 0.5 * h), ("cap_bottom", -0.5 * h)):
                sphere = _sphere(f"{path}/{end}", r, 24)
                s.put(f"{path}/{end}", sphere, material)
                s.place(f"{path}/{end}", _translation(0.0, y, 0.0))
    elif kind == "Ellipsoid":
        s.put(
            path,
            _sphere(path, 1.0, 24),
            material,
        )
        s.place(path, T @ np.diag(np.append(np.asarray(g.radii, dtype=float), 1.0)))
    elif hasattr(g, "vertices") and hasattr(g, "tri_indices") and g.num_tris > 0:
        V = np.asarray(g.vertices(), dtype=float)
        F = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))])
        s.put(path, _triangles(path, V, F), material)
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
            "uuid": _uid(path, "object"),
            "type": "_meshfile_object",
            "format": "dae",
            "data": content.decode("utf-8", "replace"),
            "resources": {},
            "matrix": matrix,
        },
    }


def _draw_object(s: _Scene, obj: _ObjectView) -> None:
    material = _material("object", COLOURS["object"], OBJECT_OPACITY)
    s.place("object", obj.pose)
    if obj.vertices is not None and obj.faces is not None:
        s.put("object/shape", _triangles("object/shape", obj.vertices, obj.faces), material)
        return
    d = obj.dims
    if obj.shape == "sphere":
        geo = _sphere("object/shape", float(d["radius"]), 32)
        s.put("object/shape", geo, material)
    elif obj.shape == "box":
        w, h, dp = (float(x) for x in d["size"])
        s.put(
            "object/shape",
            _geometry("object/shape", "BoxGeometry", width=w, height=h, depth=dp),
            material,
        )
    elif obj.shape in ("cylinder", "capsule"):
        r, length = float(d["radius"]), float(d["length"])
        s.place("object/shape", _Y_TO_Z)
        s.put(
            "object/shape/body",
            _cylinder("object/shape/body", r, r, length, 48),
            material,
        )
        if obj.shape == "capsule":
            for end, y in (("cap_top", 0.5 * length), ("cap_bottom", -0.5 * length)):
                p = f"object/shape/{end}"
                s.put(
                    p,
                    _sphere(p, r, 32),
                    material,
                )
                s.place(p, _translation(0.0, y, 0.0))
    else:
        raise InvalidInputError(
            f"cannot draw the object {obj.name!r}: shape {obj.shape!r} has no vertices"
        )


def _contact_frame(c: Contact) -> FloatArray:
    """Placement at the contact whose y axis is the normal (z up for planar contacts)."""
    if c.dim == 2:
        n = _point3(c.normal)
        z = np.array([0.0, 0.0, 1.0])
        T = np.eye(4)
        T[:3, :3] = np.column_stack([np.cross(n, z), n, z])
        T[:3, 3] = _point3(c.position)
        return T
    return _frame_y(c.position, c.normal)


def _draw_contacts(
    s: _Scene, contacts: Sequence[Contact], views: Sequence[ContactView], radius: float
) -> None:
    for i, (c, v) in enumerate(zip(contacts, views, strict=True)):
        base = f"contacts/{i}"
        colour = COLOURS[v.status]
        s.place(base, _contact_frame(c))
        point = _sphere(f"{base}/point", POINT_RADIUS * radius, 20)
        s.put(f"{base}/point", point, _material(f"{base}/point", colour))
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
            material = _material(cone_path, colour, CONE_OPACITY)
            if c.dim == 2:
                wedge = np.array([[0.0, 0.0, 0.0], [-rho, h, 0.0], [rho, h, 0.0]])
                s.put(cone_path, _triangles(cone_path, wedge, [[0, 1, 2]]), material)
            else:
                geo = _cylinder(cone_path, rho, 0.0, h, 48, open_ended=True)
                s.put(cone_path, geo, material)
                s.place(cone_path, _translation(0.0, 0.5 * h, 0.0))  # apex at the contact
            rim = (
                _rim(rho, h, 64)
                if c.dim == 3
                else np.array([[-rho, h, 0.0], [0, 0, 0], [rho, h, 0.0]])
            )
            s.put(
                f"{base}/rim",
                _line_geometry(f"{base}/rim", rim),
                _material(f"{base}/rim", colour, kind="LineBasicMaterial"),
                "LineLoop" if c.dim == 3 else "LineSegments",
            )
        if c.model == "soft_finger":
            # |m_n| ≤ μ_t f_n: a ring of radius μ_t in the tangent plane marks the limit.
            mu_t = c.torsional_friction
            ring = _cylinder(f"{base}/torsion", mu_t, mu_t, 0.02 * radius, 64, open_ended=True)
            s.put(f"{base}/torsion", ring, _material(f"{base}/torsion", colour))


def _rim(rho: float, h: float, k: int) -> FloatArray:
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    return np.column_stack([rho * np.cos(t), np.full(k, h), rho * np.sin(t)])


def _force_vector(c: Contact, f: FloatArray) -> FloatArray:
    if c.model == "frictionless":
        return _point3(c.normal) * float(f[0])
    return _point3(f[: c.dim])


def _draw_forces(
    s: _Scene, contacts: Sequence[Contact], views: Sequence[ContactView], radius: float
) -> None:
    vectors = [
        _force_vector(c, v.force) if v.force is not None else np.zeros(3)
        for c, v in zip(contacts, views, strict=True)
    ]
    largest = max((float(np.linalg.norm(f)) for f in vectors), default=0.0)
    if largest <= 0:
        return
    scale = FORCE_LENGTH * radius / largest  # m per N
    for i, (c, f) in enumerate(zip(contacts, vectors, strict=True)):
        # The force the hand applies to the object, from the contact point into the object.
        s.arrow(f"forces/{i}", _point3(c.position), scale * f, COLOURS["force"], 0.02 * radius)


def _draw_free_motions(s: _Scene, grasp: Any, cone: Any, centre: FloatArray, radius: float) -> None:
    rays = np.asarray(getattr(cone, "rays", np.zeros((grasp.d, 0))), dtype=float)
    lineality = np.asarray(getattr(cone, "lineality", np.zeros((grasp.d, 0))), dtype=float)
    for name, M in (("rays", rays), ("lineality", lineality)):
        if M.ndim != 2 or M.shape[0] != grasp.d or not np.isfinite(M).all():
            raise InvalidInputError(
                f"free_motion.{name} must be {grasp.d} x k for this grasp, got shape {M.shape}"
            )
    A = getattr(cone, "A", None)
    if A is not None:
        _check_constraints(grasp, np.asarray(A, dtype=float))
    origin = _point3(grasp.object_origin)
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
                ring = _cylinder(
                    f"{path}/axis/ring",
                    0.12 * radius,
                    0.12 * radius,
                    0.02 * radius,
                    48,
                    open_ended=True,
                )
                s.put(f"{path}/axis/ring", ring, _material(f"{path}/axis/ring", COLOURS["motion"]))
                s.place(f"{path}/axis/ring", _translation(0.0, 0.75 * length, 0.0))


def _check_constraints(grasp: Any, A: FloatArray) -> None:
    """Refuse a free-motion cone computed from another constraint matrix than the grasp's."""
    from ...model.grasp_matrix import constraint_matrix

    own = constraint_matrix(grasp)
    if A.shape == own.shape:
        unit = A / np.maximum(np.linalg.norm(A, axis=0), np.finfo(float).tiny)
        own_unit = own / np.linalg.norm(own, axis=0)
        if np.abs(unit - own_unit).max() <= RESULT_RTOL:
            return
    raise InvalidInputError(
        "free_motion was computed for another constraint matrix than this grasp's (other "
        "contacts, or moments about another point than object_origin)"
    )


def _draw_world_axes(s: _Scene, radius: float) -> None:
    L = 0.5 * radius
    points = np.array([[0, 0, 0], [L, 0, 0], [0, 0, 0], [0, L, 0], [0, 0, 0], [0, 0, L]])
    for k, (axis, colour) in enumerate((("x", 0xE53935), ("y", 0x43A047), ("z", 0x1E88E5))):
        path = f"world/{axis}"
        s.put(
            path,
            _line_geometry(path, points[2 * k : 2 * k + 2]),
            _material(path, colour, kind="LineBasicMaterial"),
            "LineSegments",
        )


# ----------------------------------------------------------------------- legend


def _legend(
    name: str,
    grasp: Any,
    report: Any,
    fc: Any,
    cone: Any,
    views: Sequence[ContactView],
    skipped: Sequence[str],
) -> str:
    e = html.escape
    lines = [f'<div style="font-weight:bold;font-size:13px">{e(name)}</div>']
    hand = grasp.hand
    if hand is not None:
        q = ", ".join(f"{x:.4g}" for x in np.asarray(grasp.q, dtype=float))
        joints = e(", ".join(hand.joint_names))
        lines.append(
            f'<div title="{joints}">hand <b>{e(str(hand.name))}</b> ({hand.nq} DoF) at '
            f"q = [{e(q)}]</div>"
        )
    else:
        lines.append("<div>no hand model (grasp from matrices)</div>")
    lines.append(
        f"<div>{len(grasp.contacts)} contacts · rank G = {grasp.rank_G}/{grasp.d} · "
        f"h = {grasp.h} of h₀ = {grasp.h0}{' (defective)' if grasp.is_defective else ''}</div>"
    )
    verdicts = []
    if fc is not None:
        status = str(getattr(fc, "status", ""))
        yes = bool(getattr(fc, "is_force_closure", False))
        verdicts.append(
            f"force closure: <b>{'yes' if yes else 'no'}</b>"
            + (f" ({e(status)})" if status else "")
        )
    formc = getattr(report, "form_closure", None) if report is not None else None
    if formc is not None:
        verdicts.append(
            f"form closure: <b>{'yes' if getattr(formc, 'is_form_closure', False) else 'no'}</b>"
        )
    if cone is not None:
        k = np.asarray(cone.rays).shape[1]
        h = np.asarray(cone.lineality).shape[1]
        kinds = []
        if getattr(cone, "is_strongly_accessible", False):
            kinds.append("strongly accessible")
        elif getattr(cone, "is_accessible", False):
            kinds.append("accessible")
        else:
            kinds.append("no free motion")
        verdicts.append(
            f"free motions: {k} ray{'s' if k != 1 else ''}, lineality {h} ({', '.join(kinds)})"
        )
    quality = getattr(report, "quality", None) if report is not None else None
    value = getattr(quality, "value", None)
    if value is not None:
        verdicts.append(f"quality 1/V̄ = {float(value):.4g}")
    if verdicts:
        lines.append(f"<div>{' · '.join(verdicts)}</div>")
    reason = getattr(fc, "reason", None) if fc is not None else None
    if reason:
        lines.append(f'<div style="color:#444">{e(str(reason))}</div>')
    rows = []
    for i, (c, v) in enumerate(zip(grasp.contacts, views, strict=True)):
        dot = f'<span style="color:{_hex(COLOURS[v.status])}">&#9679;</span>'
        mu = f"μ {c.friction:g}" + (
            f", μ_t {c.torsional_friction:g} m" if c.model == "soft_finger" else ""
        )
        sigma = "" if v.margin is None else f"σ_f {v.margin:+.3g}"
        force = "" if v.force is None else f"|f| {np.linalg.norm(_force_vector(c, v.force)):.3g} N"
        rows.append(
            f"<tr><td>{dot}&nbsp;{i}</td><td>{e(c.label)}</td><td>{e(c.model)}</td>"
            f"<td>{e(mu)}</td><td>{e(force)}</td><td>{e(sigma)}</td></tr>"
        )
    key = [
        f'<span style="color:{_hex(COLOURS[s])}">&#9679;</span> {_STATUS_TEXT[s]}'
        for s in (("inside", "marginal", "violated") if fc is not None else ("contact",))
    ]
    key.append("cones: half-angle atan μ")
    if any(c.model == "soft_finger" for c in grasp.contacts):
        key.append("ring: torsion limit μ_t")
    if fc is not None:
        key.append(
            f'<span style="color:{_hex(COLOURS["force"])}">&#10148;</span> '
            "certificate contact forces"
        )
    if cone is not None:
        key.append(
            f'<span style="color:{_hex(COLOURS["motion"])}">&#10148;</span> '
            "free motions (arrow: velocity of the centre; ringed axis: rotation)"
        )
    lines.append(f'<div style="margin-top:3px;color:#333">{" · ".join(key)}</div>')
    if skipped:
        lines.append(f"<div>not drawn: {e(', '.join(skipped))}</div>")
    lines.append(
        f"<details><summary>contacts ({len(rows)})</summary>"
        '<table style="border-collapse:collapse" cellpadding="1">'
        + "".join(rows)
        + "</table></details>"
    )
    return (
        '<div id="prehensile-legend" style="position:absolute;left:6px;top:6px;'
        "max-width:min(40vw,480px);max-height:92vh;overflow:auto;padding:5px 8px;"
        "background:rgba(255,255,255,0.82);border-radius:5px;color:#111;"
        'font:11px/1.35 sans-serif;box-shadow:0 1px 3px rgba(0,0,0,0.25)">'
        + "".join(lines)
        + "</div>"
    )
