"""Meshcat HTML snapshots: the recorder against meshcat's own server, the drawn scene against
the paper, and the written file in a real browser (headless Chromium).

Oracles: meshcat's ZMQ server code (its scene tree and HTML template, driven without sockets)
for the recorder; Example 6 (45° cones for μ = 1, force closure at θ = 60° and not at θ = 5°)
and Example 2's free-motion cone for the glyphs; the certificate forces' own check; pixels of
Chromium's screenshot for what a reader sees.
"""

from __future__ import annotations

import base64
import json
import math
import re
import runpy
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import problems
import pytest
import umsgpack
from browser import chromium, screenshot_grid

import prehensile as ph
from prehensile.closure.force import force_closure
from prehensile.errors import InvalidInputError
from prehensile.hands.objects import Box, ConvexHull, Sphere
from prehensile.outputs.snapshot import (
    CAMERA_FOV,
    COLOURS,
    FORCE_LENGTH,
    FRAME_MARGIN,
    SceneRecorder,
    grasp_scene,
    snapshot,
)

S3 = math.sqrt(3.0)
#: Screenshot size (px).
WIDTH, HEIGHT = 800, 600
#: A pixel "changed" when some channel differs by more than this (0-255).
PIXEL_TOL = 24


# ====================================================================== builders


def example6(theta_deg: float, mu: float = 1.0) -> ph.Grasp:
    """Example 6: the star gripper turned by θ on the unit-side prism (paper's c_i, n_i)."""
    th = math.radians(theta_deg)
    base = np.eye(4)
    base[:2, :2] = [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
    hand = ph.load_hand("star_gripper", base=base)
    points, normals, _, a = problems.example6(theta_deg)
    contacts = [
        ph.Contact(p, n, friction=mu, link=f"finger_{k + 1}_tip")
        for k, (p, n) in enumerate(zip(points, normals))
    ]
    r = 1.0 / S3  # the prism's corners, opposite its faces
    corners = [[r * math.cos(t), r * math.sin(t)] for t in np.radians([90.0, 210.0, 330.0])]
    prism = ConvexHull([[x, y, z] for x, y in corners for z in (-0.07, 0.07)])
    return hand.grasp([0.8 - a], contacts, obj=prism)


def allegro_grasp() -> ph.Grasp:
    """The Allegro hand's four fingertips on a sphere (contacts towards the tip spheres)."""
    hand = ph.load_hand("allegro_right")
    q = np.array([0, 0.81, 0.81, 0.81, 1.29, 0.29, 0.29, 0.29, 0, 0.68, 0.68, 0.68,
                  0, 0.81, 0.81, 0.81])  # fmt: skip
    ball = Sphere(0.045, position=(0.11, 0.0, 0.0))
    tips = hand.link_placements(q, hand.fingertips)
    contacts = []
    for link, T in tips.items():
        u = T[:3, 3] - ball.position
        u /= np.linalg.norm(u)
        contacts.append(ph.Contact(ball.position + ball.radius * u, -u, friction=0.8, link=link))
    return hand.grasp(q, contacts, object_origin=ball.position, obj=ball)


def panda_grasp() -> ph.Grasp:
    """The Panda gripper's fingers on a 3 cm cube between them."""
    hand = ph.load_hand("panda_hand")
    w = 0.015
    cube = Box([2 * w] * 3, position=(0.0, 0.0, 0.1034))
    contacts = [
        ph.Contact(np.add(cube.position, [0, s * w, 0]), [0, -s, 0], friction=0.5, link=link)
        for s, link in ((1.0, "panda_leftfinger"), (-1.0, "panda_rightfinger"))
    ]
    return hand.grasp([w], contacts, object_origin=cube.position, obj=cube)


def decode(recorder: SceneRecorder) -> list[dict[str, Any]]:
    return [umsgpack.unpackb(c) for c in recorder.commands()]


def objects_by_path(commands: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def transforms_by_path(commands: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    return {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def world_transform(transforms: dict[str, np.ndarray], path: str) -> np.ndarray:
    """The composed placement of a path (the /meshcat shift excluded)."""
    T = np.eye(4)
    parts = path.strip("/").split("/")
    for k in range(2, len(parts) + 1):
        T = T @ transforms.get("/" + "/".join(parts[:k]), np.eye(4))
    return T


def geometry_of(obj: dict[str, Any]) -> dict[str, Any]:
    return obj["geometries"][0]


def colour_of(obj: dict[str, Any]) -> int:
    return int(obj["materials"][0]["color"])


# ====================================================================== the recorder


class _ServerStandIn:
    """Just what meshcat's ZMQWebSocketBridge.handle_zmq touches, with no socket behind it."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.websocket_pool: set[Any] = set()
        self.replies: list[bytes] = []
        self.zmq_socket = SimpleNamespace(send=self.replies.append)

    def forward_to_websockets(self, frames: list[bytes]) -> None:
        pass


class _ServerWindow:
    """A Visualizer window that hands each command to meshcat's server code, as ZMQ would."""

    def __init__(self) -> None:
        self.server = _ServerStandIn()

    def send(self, command: Any) -> None:
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        data = command.lower()
        frames = [data["type"].encode(), data["path"].encode(), umsgpack.packb(data)]
        ZMQWebSocketBridge.handle_zmq(self.server, frames)
        assert self.server.replies.pop() == b"ok"

    def scene(self) -> str:
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        ZMQWebSocketBridge.handle_zmq(self.server, [b"get_scene"])
        return self.server.replies.pop().decode("utf-8")


def _draw_some(window: Any) -> None:
    import meshcat
    import meshcat.geometry as g

    vis = meshcat.Visualizer(window=window)
    box = g.Mesh(g.Box([0.1, 0.2, 0.3]), g.MeshLambertMaterial(color=0xFF0000))
    box.uuid = box.geometry.uuid = box.material.uuid = "0"  # equal on both sides
    vis["a/b"].set_object(box)
    vis["a"].set_transform(np.diag([1.0, 2.0, 3.0, 1.0]))
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(box)  # a new object drops the node's properties
    vis["c"].set_property("position", [1, 2, 3])
    vis["x/y"].delete()  # creates x on the way, as the server does
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.1, 0.2, 0.3])
    vis["c"].delete()
    vis["d"].set_object(box)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # meshcat's server imports
def test_recorder_writes_what_meshcat_server_writes() -> None:
    recorder, server = SceneRecorder(), _ServerWindow()
    _draw_some(recorder)
    _draw_some(server)
    assert recorder.static_html() == server.scene()


def test_recorder_refuses_commands_the_server_refuses() -> None:
    with pytest.raises(InvalidInputError, match="capture_image"):
        SceneRecorder().record("capture_image", "", b"")


def test_only_the_snapshot_module_imports_meshcat() -> None:
    src = Path(ph.__file__).parent
    importers = sorted(
        p.relative_to(src).as_posix()
        for p in src.rglob("*.py")
        if re.search(r"^\s*(import|from) meshcat", p.read_text(), re.M)
    )
    assert importers == ["outputs/snapshot/recorder.py"]
    code = "import sys, prehensile; sys.exit('meshcat' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


# ====================================================================== the scene


@pytest.fixture(scope="module")
def ex6_60() -> tuple[ph.Grasp, Any]:
    g = example6(60.0)
    return g, force_closure(g)


def test_cones_have_the_true_half_angle_and_margin_colours(ex6_60: tuple[ph.Grasp, Any]) -> None:
    g, fc = ex6_60
    assert fc.is_force_closure and fc.check()  # the paper: θ = 60° is force closure
    scene = grasp_scene(g, force_closure=fc)
    objects = objects_by_path(decode(scene.recorder))
    for i in range(3):
        cone = geometry_of(objects[f"/meshcat/contacts/{i}/cone"])
        # Example 6: α = √2/2, 45° cones.
        half_angle = math.atan2(cone["radiusTop"], cone["height"])
        assert half_angle == pytest.approx(math.pi / 4, abs=1e-12)
        assert colour_of(objects[f"/meshcat/contacts/{i}/point"]) == COLOURS["inside"]
    assert [v.status for v in scene.contacts] == ["inside"] * 3


def test_a_grasp_that_is_not_force_closure_shows_a_contact_off_its_cone() -> None:
    g = example6(5.0)  # the paper: 0° < θ < 15° are not force closure
    fc = force_closure(g)
    assert not fc.is_prehensile
    scene = grasp_scene(g, force_closure=fc)
    objects = objects_by_path(decode(scene.recorder))
    colours = {colour_of(objects[f"/meshcat/contacts/{i}/point"]) for i in range(3)}
    # Were every contact strictly inside its cone, these forces would prove prehensility.
    assert colours & {COLOURS["violated"], COLOURS["marginal"]}
    assert f"{fc.status}" in scene.legend and "force closure: <b>no</b>" in scene.legend


def test_soft_finger_torsion_ring_and_planar_wedge() -> None:
    mu, mu_t = 0.5, 0.01
    soft = ph.Contact([0.0, 0.0, 0.05], [0, 0, -1], friction=mu, model="soft_finger",
                      torsional_friction=mu_t)  # fmt: skip
    other = ph.Contact([0.0, 0.0, -0.05], [0, 0, 1], friction=mu)
    scene = grasp_scene(ph.Grasp.from_matrices([soft, other]))
    objects = objects_by_path(decode(scene.recorder))
    ring = geometry_of(objects["/meshcat/contacts/0/torsion"])
    assert ring["radiusTop"] == ring["radiusBottom"] == pytest.approx(mu_t)
    assert "/meshcat/contacts/1/torsion" not in objects
    cone = geometry_of(objects["/meshcat/contacts/0/cone"])
    assert math.atan2(cone["radiusTop"], cone["height"]) == pytest.approx(math.atan(mu))

    planar = [ph.Contact([-1.0, 0.0], [1.0, 0.0], friction=1.0),
              ph.Contact([1.0, 0.0], [-1.0, 0.0], friction=1.0)]  # fmt: skip
    objects = objects_by_path(decode(grasp_scene(ph.Grasp.from_matrices(planar)).recorder))
    wedge = geometry_of(objects["/meshcat/contacts/0/cone"])["data"]
    v = np.frombuffer(wedge["attributes"]["position"]["array"].data, np.float32).reshape(-1, 3)
    apex, left, right = v.astype(float)
    assert np.allclose(apex, 0) and np.allclose(left[2], 0) and np.allclose(right[2], 0)
    angle = math.acos(left @ right / (np.linalg.norm(left) * np.linalg.norm(right)))
    assert angle == pytest.approx(2 * math.atan(1.0))  # a 90° wedge for μ = 1


def test_forces_are_the_certificate_scaled_to_the_scene(ex6_60: tuple[ph.Grasp, Any]) -> None:
    g, fc = ex6_60
    assert fc.check()  # the forces drawn are a valid certificate
    scene = grasp_scene(g, force_closure=fc)
    commands = decode(scene.recorder)
    transforms, objects = transforms_by_path(commands), objects_by_path(commands)
    forces = [np.asarray(f[:3]) for f in fc.contact_forces]
    largest = max(np.linalg.norm(f) for f in forces)
    for i, (c, f) in enumerate(zip(g.contacts, forces)):
        T = world_transform(transforms, f"/meshcat/forces/{i}")
        assert np.allclose(T[:3, 3], c.position)  # from the contact point
        assert np.allclose(T[:3, 1], f / np.linalg.norm(f))  # along the force
        head = transforms[f"/meshcat/forces/{i}/head"][1, 3]
        height = geometry_of(objects[f"/meshcat/forces/{i}/head"])["height"]
        length = head + 0.5 * height
        expected = FORCE_LENGTH * scene.radius * np.linalg.norm(f) / largest
        assert length == pytest.approx(expected, rel=1e-9)


def test_free_motion_rays_of_example2() -> None:
    # Example 2: four planar contacts; U_f is the cone of (0, 1, 0) and (0, 0, 1) (paper).
    points = np.array([[-1.0, 0.0], [-math.sqrt(0.5), -math.sqrt(0.5)], [0.0, -1.0], [1.0, 0.0]])
    normals = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    g = ph.Grasp.from_matrices([ph.Contact(p, n, friction=0.0, model="frictionless")
                                for p, n in zip(points, normals)])  # fmt: skip
    cone = SimpleNamespace(
        rays=np.array([[0, 1, 0], [0, 0, 1]], float).T, lineality=np.zeros((3, 0))
    )
    scene = grasp_scene(g, free_motion=cone)
    transforms = transforms_by_path(decode(scene.recorder))
    # (0, 1, 0): translation along +y, drawn at the grasp centre.
    T = world_transform(transforms, "/meshcat/free_motions/ray_0/velocity")
    assert np.allclose(T[:3, 3], scene.centre) and np.allclose(T[:3, 1], [0, 1, 0])
    assert "/meshcat/free_motions/ray_0/axis" not in transforms
    # (0, 0, 1): rotation about the z axis through the origin (ω × c is the centre's velocity).
    T = world_transform(transforms, "/meshcat/free_motions/ray_1/axis")
    assert np.allclose(T[:3, 1], [0, 0, 1]) and np.allclose(T[:2, 3], 0, atol=1e-12)
    T = world_transform(transforms, "/meshcat/free_motions/ray_1/velocity")
    v = np.cross([0, 0, 1], scene.centre)
    assert np.allclose(T[:3, 1], v / np.linalg.norm(v))


def test_camera_frames_example6(ex6_60: tuple[ph.Grasp, Any]) -> None:
    g, _ = ex6_60
    scene = grasp_scene(g)
    a = 1 / (2 * S3)
    # The prism's bounding box holds the contacts: x ∈ ±1/2, y ∈ [−a, 2a], z ∈ ±0.07.
    extent = np.array([1.0, 3 * a, 0.14])
    assert np.allclose(scene.centre, [0.0, a / 2, 0.0])
    assert scene.radius == pytest.approx(np.linalg.norm(extent) / 2)
    commands = decode(scene.recorder)
    shift = transforms_by_path(commands)["/meshcat"]
    assert np.allclose(shift[:3, 3], -scene.centre)  # the viewer orbits about the centre
    cam = next(c for c in commands if c["path"] == "/Cameras/default/rotated/<object>"
               and c["property"] == "position")  # fmt: skip
    x, y, z = cam["value"]  # in the y-up frame of meshcat's camera: world (x, −z, y)
    offset = np.array([x, -z, y])
    assert np.allclose(scene.centre + offset, scene.camera)
    half_fov = math.radians(CAMERA_FOV / 2)
    assert np.linalg.norm(offset) * math.sin(half_fov) == pytest.approx(FRAME_MARGIN * scene.radius)
    assert offset[2] > 0  # a planar grasp seen from above, the palm (z = −0.1) behind it


def test_report_is_read_like_its_parts(ex6_60: tuple[ph.Grasp, Any]) -> None:
    g, fc = ex6_60
    cone = ph.free_motion_cone(g)
    report = SimpleNamespace(grasp=g, force_closure=fc, free_motion=cone)
    a = grasp_scene(report).html()
    b = grasp_scene(g, force_closure=fc, free_motion=cone).html()
    assert a == b  # deterministic: the same grasp gives the same file
    assert a != grasp_scene(g).html()
    assert "star_gripper" in a and "0.5113" in a and "force closure: <b>yes</b>" in a


def test_bad_input(ex6_60: tuple[ph.Grasp, Any], tmp_path: Path) -> None:
    g, fc = ex6_60
    with pytest.raises(InvalidInputError, match="Grasp or a GraspReport"):
        grasp_scene(g.G)
    other = example6(60.0)
    two = ph.Grasp.from_matrices(other.contacts[:2])
    with pytest.raises(InvalidInputError, match="2 contacts"):
        grasp_scene(two, force_closure=fc)
    with pytest.raises(InvalidInputError, match="6 x k"):
        grasp_scene(
            g, free_motion=SimpleNamespace(rays=np.zeros((3, 1)), lineality=np.zeros((3, 0)))
        )
    with pytest.raises(InvalidInputError, match="another grasp"):
        grasp_scene(example6(40.0), force_closure=fc)  # same contact count, other grasp
    with pytest.raises(InvalidInputError, match="another constraint matrix"):
        grasp_scene(example6(40.0), free_motion=ph.free_motion_cone(g))
    with pytest.raises(InvalidInputError, match="view"):
        grasp_scene(g, view=[0, 0, 0])
    with pytest.raises(InvalidInputError, match="geometry"):
        grasp_scene(g, geometry="both")
    with pytest.raises(InvalidInputError, match="does not exist"):
        snapshot(g, tmp_path / "missing" / "g.html")
    with pytest.raises(InvalidInputError, match="folder"):
        snapshot(g, tmp_path)
    import dataclasses

    with pytest.raises(InvalidInputError, match="shape"):
        grasp_scene(dataclasses.replace(g, obj=object()))


# ====================================================================== the file


URL = re.compile(rb"https?://[^\s\"'<>)]*")
#: XML namespace names, which no browser fetches.
NAMESPACES = {b"http://www.w3.org/1999/xhtml", b"http://www.collada.org/2005/11/COLLADASchema"}


def _urls(blob: bytes) -> set[bytes]:
    found = set()
    for m in URL.finditer(blob):
        url = m.group().rstrip(b".,;")
        before = blob[max(0, m.start() - 12) : m.start()]
        if url in NAMESPACES or b"xmlns" in before:
            continue
        found.add(url)
    return found


@pytest.mark.parametrize("build", [allegro_grasp, panda_grasp], ids=["allegro", "panda"])
def test_one_offline_file(build: Any, tmp_path: Path) -> None:
    g = build()
    out = snapshot(g, tmp_path / "grasp.html", force_closure=force_closure(g))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grasp.html"]
    page = out.read_bytes()
    assert out.stat().st_size < 5e6
    assert not _urls(page), "the page names a URL a browser would fetch"
    assert not re.search(rb"<(script|link|img|iframe)[^>]+(src|href)=", page, re.I)
    fetched = re.findall(rb'fetch\("([^"]*)"\)', page)
    assert fetched and all(f.startswith(b"data:") for f in fetched)
    # Inside the commands too (meshes, DAE text): no URL but XML namespaces.
    for blob in fetched:
        data = base64.b64decode(blob.split(b",", 1)[1])
        assert not _urls(data)
    assert b"allegro_right" in page or b"panda_hand" in page


# ====================================================================== in a browser


@pytest.fixture(scope="module")
def screens(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """Screenshots (HEIGHT x WIDTH x 3) of four snapshots, taken in ONE browser run.

    ``allegro`` and ``allegro_empty`` (everything under /meshcat deleted: same camera and
    legend); ``panda`` and ``panda_bare`` (the hand's meshes deleted). Each page is shown
    in an iframe of the window's size, a tile of a 2 x 2 grid: one Chromium start-up
    instead of four.
    """
    exe = chromium()
    folder = tmp_path_factory.mktemp("snapshots")
    allegro, panda = grasp_scene(allegro_grasp()), grasp_scene(panda_grasp())
    pages = {"allegro": allegro.write(folder / "allegro.html")}
    allegro.recorder.visualizer.delete()
    pages["allegro_empty"] = allegro.write(folder / "allegro_empty.html")
    pages["panda"] = panda.write(folder / "panda.html")
    panda.recorder.visualizer["hand"].delete()
    pages["panda_bare"] = panda.write(folder / "panda_bare.html")
    return screenshot_grid(exe, pages, folder, (WIDTH, HEIGHT), columns=2)


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > PIXEL_TOL


def test_allegro_snapshot_shows_the_grasp(screens: dict[str, np.ndarray]) -> None:
    full, empty = screens["allegro"], screens["allegro_empty"]
    packed = (full[..., 0].astype(np.int64) << 16) | (full[..., 1] << 8) | full[..., 2]
    assert len(np.unique(packed)) > 100  # not one colour
    changed = _changed(full, empty)
    assert changed.mean() > 0.03  # the grasp covers a visible part of the frame
    rows, cols = np.nonzero(changed)
    # The camera looks at the grasp: its pixels gather about the middle of the frame.
    assert abs(cols.mean() - WIDTH / 2) < 0.15 * WIDTH
    assert abs(rows.mean() - HEIGHT / 2) < 0.15 * HEIGHT
    assert changed[HEIGHT // 2 - 20 : HEIGHT // 2 + 20, WIDTH // 2 - 20 : WIDTH // 2 + 20].any()


def test_panda_meshes_render(screens: dict[str, np.ndarray]) -> None:
    changed = _changed(screens["panda"], screens["panda_bare"])  # the COLLADA meshes alone
    assert changed.mean() > 0.03
    cols = np.nonzero(changed)[1]
    assert abs(cols.mean() - WIDTH / 2) < 0.1 * WIDTH  # a symmetric gripper, seen face on
    # Both fingers: hand pixels either side of the cube, at the height of the grasp.
    middle = changed[HEIGHT // 3 : 2 * HEIGHT // 3]
    assert middle[:, : WIDTH // 2 - 40].any() and middle[:, WIDTH // 2 + 40 :].any()


@pytest.mark.parametrize("name", ["snapshot_allegro.py", "snapshot_star_gripper.py"])
def test_examples_reproduce_their_checks(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    example = runpy.run_path(str(Path(__file__).parents[1] / "examples" / name))
    out = tmp_path / "out.html"
    monkeypatch.setattr(sys, "argv", [name, str(out)])
    assert example["main"]() == 0
    assert out.is_file()


def test_hand_meshes_placed_as_yourdfpy_places_them() -> None:
    import yourdfpy

    g = allegro_grasp()
    hand = g.hand
    transforms = transforms_by_path(decode(grasp_scene(g).recorder))
    urdf = yourdfpy.URDF.load(str(hand.urdf_path), build_scene_graph=True, load_meshes=False)
    urdf.update_cfg(dict(zip(hand.full_joint_names, hand.q_full(g.q))))
    drawn = 0
    for name, link in urdf.link_map.items():
        for k, visual in enumerate(link.visuals):
            origin = np.eye(4) if visual.origin is None else visual.origin
            expected = urdf.get_transform(name) @ origin  # world (= base) frame
            assert np.allclose(transforms[f"/meshcat/hand/{name}_{k}"], expected, atol=1e-9)
            drawn += 1
    assert drawn == len(hand.visual_model.geometryObjects) > 0


# ====================================================================== outside the limits

STAR_URDF = Path(__file__).parents[1] / "robots" / "star_gripper.urdf"


def star_limits() -> tuple[float, float]:
    """finger_1_joint's limits, read from the URDF's XML."""
    import xml.etree.ElementTree as ET

    joint = next(
        j for j in ET.parse(STAR_URDF).getroot().iter("joint") if j.get("name") == "finger_1_joint"
    )
    limit = joint.find("limit")
    assert limit is not None
    return float(limit.get("lower", "nan")), float(limit.get("upper", "nan"))


#: How far past the upper limit the star gripper is closed (m).
PAST_LIMIT = 0.02


def star_past_its_limit(check: bool = False) -> ph.Grasp:
    """The star gripper closed 2 cm past its upper limit onto a small ball (its fingertip
    faces at radius 0.8 - q, the URDF's comment), analysed with check_limits=False."""
    hand = ph.load_hand("star_gripper")
    q = star_limits()[1] + PAST_LIMIT
    r = 0.8 - q
    contacts = []
    for k, t in enumerate(np.radians([90.0, 210.0, 330.0])):
        u = np.array([math.cos(t), math.sin(t), 0.0])
        contacts.append(ph.Contact(r * u, -u, friction=0.5, link=f"finger_{k + 1}_tip"))
    return hand.grasp([q], contacts, obj=Sphere(r), check_limits=check)


def test_a_grasp_outside_the_limits_is_drawn_and_its_joints_named(tmp_path: Path) -> None:
    lower, upper = star_limits()
    g = star_past_its_limit()
    q = upper + PAST_LIMIT
    report = ph.analyse(g)
    scene = grasp_scene(report)
    (violation,) = scene.out_of_limits  # the one DoF; its mimics follow it
    assert (violation.joint, violation.lower, violation.upper) == ("finger_1_joint", lower, upper)
    assert violation.value == pytest.approx(q, abs=1e-15)
    line = f"outside the joint limits: finger_1_joint = {q:.4g} (limits [{lower:.4g}, {upper:.4g}])"
    assert line in scene.legend
    # The hand is drawn where q puts it: finger 1's box (centred 0.2 beyond its face along
    # the finger) at y = 1.0 - q.
    transforms = transforms_by_path(decode(scene.recorder))
    T = world_transform(transforms, "/meshcat/hand/finger_1_tip_0")
    assert np.allclose(T[:3, 3], [0.0, 1.0 - q, 0.0], atol=1e-12)
    # Through the public entry point and the report alike.
    assert ph.snapshot(report, tmp_path / "past.html").is_file()
    assert line in (tmp_path / "past.html").read_text()


def test_a_grasp_within_the_limits_has_no_such_line() -> None:
    scene = grasp_scene(example6(60.0))
    assert scene.out_of_limits == () and "outside the joint limits" not in scene.legend


def test_a_joint_two_dof_drive_is_checked_against_its_own_limits() -> None:
    # The planar three-finger hand with finger 1's joints driven by two DoF: its distal
    # joint is their sum, and has limits of its own (read from the URDF).
    import xml.etree.ElementTree as ET

    urdf = Path(__file__).parents[1] / "robots" / "planar_three_finger.urdf"
    limits = {
        j.get("name"): (float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
        for j in ET.parse(urdf).getroot().iter("joint")
        if j.find("limit") is not None
    }
    base = ph.load_hand("planar_three_finger")
    rows = list(base.full_joint_names)
    S = np.zeros((len(rows), 2))
    S[rows.index("finger_1_proximal_joint"), 0] = 1.0
    S[rows.index("finger_1_distal_joint"), :] = 1.0
    hand = ph.load_hand("planar_three_finger", coupling=S)
    lo, hi = limits["finger_1_distal_joint"]
    lo0, hi0 = limits["finger_1_proximal_joint"]
    z = [0.5 * (lo0 + hi0), 0.0]
    z[1] = hi + 0.1 - z[0]  # the sum 0.1 past the distal joint's upper limit
    tip = hand.link_placement(z, "finger_1_tip", check_limits=False)[:3, 3]
    contact = ph.Contact(tip[:2], [1.0, 0.0], friction=0.5, link="finger_1_tip")
    g = hand.grasp(z, [contact], check_limits=False)
    scene = grasp_scene(g)
    names = [v.joint for v in scene.out_of_limits]
    assert "finger_1_distal_joint" in names
    (distal,) = [v for v in scene.out_of_limits if v.joint == "finger_1_distal_joint"]
    assert distal.value == pytest.approx(hi + 0.1) and (distal.lower, distal.upper) == (lo, hi)


@pytest.fixture(scope="module")
def cli() -> Any:
    from cli_processes import CliProcesses

    processes = CliProcesses()
    yield processes
    processes.close()


def star_past_its_limit_file(folder: Path, check_limits: bool) -> Path:
    g = star_past_its_limit()
    lines = [
        "name: star_past_its_limit",
        "hand: star_gripper",
        f"q: [{float(g.q[0])!r}]",
        f"check_limits: {'true' if check_limits else 'false'}",
        "friction: 0.5",
        "contacts:",
    ]
    for c in g.contacts:
        lines += [
            f"  - link: {c.link}",
            f"    position: {[float(x) for x in c.position]}",
            f"    normal: {[float(x) for x in c.normal]}",
        ]
    path = folder / f"past_{check_limits}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_command_line_snapshots_a_grasp_outside_the_limits(cli: Any, tmp_path: Path) -> None:
    lower, upper = star_limits()
    q = upper + PAST_LIMIT
    line = f"outside the joint limits: finger_1_joint = {q:.4g} (limits [{lower:.4g}, {upper:.4g}])"
    unchecked = star_past_its_limit_file(tmp_path, check_limits=False)
    out = tmp_path / "out"
    out.mkdir()
    analysed, alone = cli.run_many(
        [
            ["analyse", unchecked, "--json", out / "r.json", "--html", out / "a.html", "--quiet"],
            ["snapshot", unchecked, out / "s.html"],
        ],
        cwd=tmp_path,
    )
    assert analysed.returncode == 0, analysed.stderr
    assert alone.returncode == 0, alone.stderr
    assert json.loads((out / "r.json").read_text())["h0"] == 3  # three point contacts
    for page in ("a.html", "s.html"):
        assert line in (out / page).read_text()
    # Checked against the limits, the same file is refused, and nothing is written.
    checked = star_past_its_limit_file(tmp_path, check_limits=True)
    refused = cli.run(
        "analyse", checked, "--json", tmp_path / "no.json", "--html", tmp_path / "no.html"
    )
    assert refused.returncode == 2 and "finger_1_joint" in refused.stderr
    assert not (tmp_path / "no.json").exists() and not (tmp_path / "no.html").exists()


def test_the_browser_shows_the_hand_and_the_limits_line(tmp_path: Path) -> None:
    """The out-of-limits line renders, in red, where the legend is; the hand is drawn."""
    exe = chromium()
    scene = grasp_scene(ph.analyse(star_past_its_limit()))
    pages = {"full": scene.html()}
    # The same page with the line's text made transparent (layout unchanged), and with the
    # scene emptied (legend unchanged).
    marker = 'id="prehensile-limits" style="color:'
    assert pages["full"].count(marker) == 1
    head, tail = pages["full"].split(marker)
    pages["no_line"] = head + marker + "transparent;x:" + tail
    scene.recorder.visualizer.delete()
    pages["empty"] = scene.html()
    tiles = screenshot_grid(exe, pages, tmp_path, (WIDTH, HEIGHT), columns=3)
    full, no_line, empty = tiles["full"], tiles["no_line"], tiles["empty"]
    line = _changed(full, no_line)
    assert line.any(), "the out-of-limits line is not drawn"
    rows, cols = np.nonzero(line)
    # In the legend (top left), and red: the violated colour's channel dominates.
    assert rows.max() < HEIGHT // 3 and cols.max() < WIDTH // 2
    red = full[line]
    assert np.mean((red[:, 0] > red[:, 1] + 40) & (red[:, 0] > red[:, 2] + 40)) > 0.5
    # The hand and the object at the out-of-range q are drawn.
    assert _changed(full, empty).mean() > 0.03
