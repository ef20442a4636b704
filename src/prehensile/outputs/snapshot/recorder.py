"""A meshcat scene recorded without a server, and the meshcat objects snapshots draw with.

meshcat's own ``Visualizer.static_html()`` asks a running ZMQ server for the scene.
:class:`SceneRecorder` stands in for that server: it is the ``window`` of a
``meshcat.Visualizer``, keeps the commands it receives in the server's scene tree (same
update rules, same walk order) and writes the server's HTML template around them, byte for
byte what ``static_html()`` would return for the same commands.

:class:`MeshcatScene` draws on a recorder's visualizer with deterministic object ids (the
same grasp gives the same file, byte for byte); the functions below build the three.js
geometries and materials it puts. This is the only module of the package that imports
meshcat, and only when a snapshot is drawn (``import prehensile`` does not import it).
"""

from __future__ import annotations

import base64
import functools
import uuid
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...model.contact import normal_frame

FloatArray = NDArray[np.float64]

_NAMESPACE = uuid.UUID("6f1c1f4e-7a3b-4c59-9d2e-5b1f0d7c4a21")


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


class RawGeometry:
    """A geometry or material given by its three.js JSON (meshcat's Geometry interface)."""

    def __init__(self, field: str, data: dict[str, Any]) -> None:
        self.field = field
        self.data = data
        self.uuid = data["uuid"]

    def lower_in_object(self, object_data: dict[str, Any]) -> str:
        """Add the JSON to the object's ``geometries`` or ``materials``; return its uuid."""
        object_data.setdefault(self.field, []).append(self.data)
        return self.uuid

    def intrinsic_transform(self) -> FloatArray:
        """The identity: the JSON is drawn as given."""
        return np.eye(4)


class RawCommand:
    """A meshcat command given by its dictionary (for objects meshcat-python cannot build)."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        """The command's dictionary, as given."""
        return self.data


def uid(path: str, role: str) -> str:
    """A deterministic uuid of a scene path and role (the same grasp gives the same file)."""
    # Deterministic ids: the same grasp gives the same file, byte for byte.
    return str(uuid.uuid5(_NAMESPACE, f"{path}#{role}"))


def three_material(
    path: str, colour: int, opacity: float = 1.0, kind: str = "MeshLambertMaterial"
) -> RawGeometry:
    """A three.js material of colour 0xRRGGBB, both faces drawn; transparent below opacity 1."""
    transparent = opacity < 1.0
    return RawGeometry(
        "materials",
        {
            "uuid": uid(path, "material"),
            "type": kind,
            "color": int(colour),
            "side": 2,  # both faces: cones and wedges are open surfaces
            "transparent": transparent,
            "opacity": float(opacity),
            # Transparent glyphs must not hide what lies behind them.
            "depthWrite": not transparent,
        },
    )


def three_geometry(path: str, kind: str, **params: Any) -> RawGeometry:
    """A three.js geometry of type ``kind`` with these parameters."""
    return RawGeometry("geometries", {"uuid": uid(path, "geometry"), "type": kind, **params})


def cylinder_geometry(
    path: str, top: float, bottom: float, height: float, segments: int, open_ended: bool = False
) -> RawGeometry:
    """A three.js cylinder (a cone when ``top`` is 0) along y, centred at the origin."""
    return three_geometry(
        path,
        "CylinderGeometry",
        radiusTop=float(top),
        radiusBottom=float(bottom),
        height=float(height),
        radialSegments=segments,
        openEnded=open_ended,
    )


def sphere_geometry(path: str, radius: float, segments: int) -> RawGeometry:
    """A three.js sphere centred at the origin."""
    return three_geometry(
        path,
        "SphereGeometry",
        radius=float(radius),
        widthSegments=segments,
        heightSegments=max(segments * 2 // 3, 8),
    )


def triangle_geometry(path: str, vertices: ArrayLike, faces: ArrayLike) -> RawGeometry:
    """A three.js BufferGeometry of triangles (vertices n x 3, faces k x 3)."""
    return three_geometry(
        path,
        "BufferGeometry",
        data={
            "attributes": {"position": _typed_array(vertices, np.float32, 3)},
            "index": _typed_array(faces, np.uint32, 1),
        },
    )


def line_geometry(path: str, points: ArrayLike) -> RawGeometry:
    """A three.js BufferGeometry of points, for line segments or loops."""
    return three_geometry(
        path,
        "BufferGeometry",
        data={"attributes": {"position": _typed_array(points, np.float32, 3)}},
    )


# three.js typed arrays by numpy type: their name and msgpack extension code
_TYPED_ARRAYS = {
    np.dtype(np.float32): ("Float32Array", 0x17),
    np.dtype(np.uint32): ("Uint32Array", 0x16),
}


def _typed_array(values: ArrayLike, dtype: type[np.generic], item_size: int) -> dict[str, Any]:
    """A three.js buffer attribute: ``values`` as a typed array, ``item_size`` numbers an item.

    As meshcat.geometry.pack_numpy_array packs it: the array's bytes as a msgpack
    extension whose code is the three.js type's.
    """
    import umsgpack

    a = np.ascontiguousarray(np.asarray(values, dtype=dtype))
    kind, code = _TYPED_ARRAYS[a.dtype]
    return {
        "itemSize": item_size,
        "type": kind,
        "array": umsgpack.Ext(code, a.reshape(-1).tobytes()),
        "normalized": False,
    }


class MeshcatScene:
    """Drawing helpers on top of a recorder's visualizer."""

    def __init__(self, recorder: SceneRecorder) -> None:
        import meshcat.geometry

        self.recorder = recorder
        self.vis = recorder.visualizer
        self._mg = meshcat.geometry
        self.skipped: list[str] = []

    def put(
        self, path: str, geometry: RawGeometry, material: RawGeometry, kind: str = "Mesh"
    ) -> None:
        """set_object at /meshcat/<path> with a deterministic object id."""
        mg = self._mg
        cls = {"Mesh": mg.Mesh, "LineSegments": mg.LineSegments, "LineLoop": mg.LineLoop}[kind]
        obj = cls(geometry, material)
        obj.uuid = uid(path, "object")
        self.vis[path].set_object(obj)

    def place(self, path: str, T: ArrayLike) -> None:
        """set_transform at /meshcat/<path>: the 4 x 4 placement T in its parent."""
        self.vis[path].set_transform(np.asarray(T, dtype=float))

    def raw_object(self, path: str, obj: dict[str, Any]) -> None:
        """set_object at /meshcat/<path> with a three.js object given as JSON."""
        full = self.vis[path].path.lower()
        self.recorder.send(RawCommand({"type": "set_object", "path": full, "object": obj}))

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
        self.place(path, frame_y(tail, vector / length))
        mat = three_material(f"{path}/shaft", colour)
        start = head if heads == 2 else 0.0
        if shaft > 0:
            geo = cylinder_geometry(f"{path}/shaft", radius, radius, shaft, 16)
            self.put(f"{path}/shaft", geo, mat)
            self.place(f"{path}/shaft", translation(0.0, start + 0.5 * shaft, 0.0))
        cone = cylinder_geometry(f"{path}/head", 0.0, 2.2 * radius, head, 24)
        self.put(f"{path}/head", cone, three_material(f"{path}/head", colour))
        self.place(f"{path}/head", translation(0.0, length - 0.5 * head, 0.0))
        if heads == 2:
            back = cylinder_geometry(f"{path}/tail", 2.2 * radius, 0.0, head, 24)
            self.put(f"{path}/tail", back, three_material(f"{path}/tail", colour))
            self.place(f"{path}/tail", translation(0.0, 0.5 * head, 0.0))


def translation(x: float, y: float, z: float) -> FloatArray:
    """The 4 x 4 placement translating by (x, y, z)."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def frame_y(origin: ArrayLike, direction: FloatArray) -> FloatArray:
    """A placement at ``origin`` whose y axis is the unit vector ``direction``."""
    F = normal_frame(np.asarray(direction, dtype=float))  # columns t1, t2, n
    T = np.eye(4)
    T[:3, :3] = np.column_stack([F[:, 0], F[:, 2], -F[:, 1]])  # x = t1, y = n, z = t1 × n
    T[:3, 3] = origin
    return T
