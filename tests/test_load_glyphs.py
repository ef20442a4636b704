"""Snapshots of a grasp under a load: the load's arrow, the grip's forces, the torque fractions.

The bundled parallel jaw on its box (examples/grasps/parallel_jaw_box.yaml: soft fingers,
μ = 0.6, the URDF's 50 N) under a weight m g along the pads: each pad presses
N = f_min + m g/(2 μ) along its normal and carries m g/2 against the weight (the closed form of
tests/test_load_analysis.py), the DoF pushes τ = 2 N. The arrows are checked against those
forces, the legend against τ/τmax, and the page in headless Chromium (as tests/test_snapshot.py
does): the load's glyphs and the torque table change pixels where they should.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from browser import chromium, screenshot_grid
from test_snapshot import decode, geometry_of, objects_by_path, transforms_by_path, world_transform

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec
from prehensile.outputs.snapshot import COLOURS, FORCE_LENGTH, grasp_scene

ROOT = Path(__file__).parents[1]
BOX = ROOT / "examples" / "grasps" / "parallel_jaw_box.yaml"
F_MIN = ph.GripSettings().min_normal_force
G0 = 9.80665
TAU_MAX = 50.0  # robots/parallel_jaw.urdf, <limit effort="50">
#: The least-torque grip is optimal to its gap (1e-8 relative) and drawn in float64.
RTOL = 1e-7
#: Screenshot size (px), and the channel difference (0-255) above which a pixel changed.
WIDTH, HEIGHT = 800, 600
PIXEL_TOL = 24


@pytest.fixture(scope="module")
def box() -> ph.Grasp:
    g = build_grasp(load_spec(BOX))
    assert np.asarray(g.hand.effort_limits).tolist() == [TAU_MAX]
    return g


def arrow(commands: list[dict[str, Any]], path: str) -> tuple[np.ndarray, np.ndarray, float]:
    """An arrow's tail, unit direction and length, from its placement and its head."""
    transforms, objects = transforms_by_path(commands), objects_by_path(commands)
    T = world_transform(transforms, path)
    head = transforms[f"{path}/head"][1, 3]
    length = head + 0.5 * geometry_of(objects[f"{path}/head"])["height"]
    return T[:3, 3], T[:3, 1], float(length)


def paths(commands: list[dict[str, Any]]) -> set[str]:
    return {c["path"] for c in commands}


def test_the_load_arrow_and_the_grip_forces_balance_on_one_scale(box):
    m, mu = 1.2, box.contacts[0].friction
    centre = np.array([0.0, 0.0, 0.004])  # on the weight's line through the origin: no moment
    report = ph.analyse(box, load=ph.Load(mass=m, center_of_mass=centre, gravity=[0, 0, -G0]))
    assert report.load.held
    scene = grasp_scene(report)
    commands = decode(scene.recorder)
    N = F_MIN + m * G0 / (2 * mu)
    pads = [np.array([N, 0.0, m * G0 / 2]), np.array([-N, 0.0, m * G0 / 2])]  # onto the box
    largest = max(m * G0, *(np.linalg.norm(p) for p in pads))
    unit = FORCE_LENGTH * scene.radius / largest  # m per N
    tail, direction, length = arrow(commands, "/meshcat/load/weight")
    np.testing.assert_allclose(tail, centre, atol=1e-12)
    np.testing.assert_allclose(direction, [0, 0, -1], atol=1e-12)
    assert length == pytest.approx(unit * m * G0, rel=RTOL)
    for i, (c, p) in enumerate(zip(box.contacts, pads, strict=True)):
        tail, direction, length = arrow(commands, f"/meshcat/load/forces/{i}")
        np.testing.assert_allclose(tail, c.position, atol=1e-12)
        np.testing.assert_allclose(direction, p / np.linalg.norm(p), atol=1e-6)
        assert length == pytest.approx(unit * np.linalg.norm(p), rel=RTOL)
    colours = {c["path"]: c["object"]["materials"][0]["color"] for c in commands
               if c["type"] == "set_object" and c["path"].endswith("/shaft")}  # fmt: skip
    assert colours["/meshcat/load/weight/shaft"] == COLOURS["load"]
    assert colours["/meshcat/load/forces/0/shaft"] == COLOURS["grip"] != COLOURS["force"]
    # the legend: held, and τ/τmax of the least-torque grip, τ = 2 N
    legend = scene.legend
    assert 'id="prehensile-load"' in legend and "<b>held</b>" in legend
    assert f"{100 * 2 * N / TAU_MAX:.3g}%" in legend and 'id="prehensile-torques"' in legend


def test_a_wrench_is_drawn_on_its_line_of_action_with_its_pitch(box):
    w = np.array([0.0, 0.0, -5.0, 0.1, 0.0, 0.02])
    report = ph.analyse(box, load=w, quality=False, metrics=False, free_motion=False)
    commands = decode(grasp_scene(report).recorder)
    tail, direction, _ = arrow(commands, "/meshcat/load/weight")
    f, moment = w[:3], w[3:]
    np.testing.assert_allclose(direction, f / np.linalg.norm(f), atol=1e-12)
    # the force through the tail gives the wrench's moment but for its part along f
    along = (moment @ direction) * direction
    np.testing.assert_allclose(np.cross(tail - box.object_origin, f), moment - along, atol=1e-12)
    assert "/meshcat/load/moment" in paths(commands)
    T = world_transform(transforms_by_path(commands), "/meshcat/load/moment")
    np.testing.assert_allclose(T[:3, 1], along / np.linalg.norm(along), atol=1e-12)


def test_a_load_not_held_has_no_grip_forces_and_says_so(box):
    mu = box.contacts[0].friction
    heavy = 1.05 * 2 * mu * (TAU_MAX / 2 - F_MIN) / G0  # above the capacity along the pads
    report = ph.analyse(box, load=ph.Load(mass=heavy, gravity=[0, 0, -G0]))
    assert not report.load.held
    scene = grasp_scene(report)
    drawn = paths(decode(scene.recorder))
    assert "/meshcat/load/weight" in drawn
    assert not any(p.startswith("/meshcat/load/forces") for p in drawn)
    assert "not held (not_held)" in scene.legend and "prehensile-torques" not in scene.legend


def test_without_a_load_the_snapshot_has_no_load(box):
    scene = grasp_scene(ph.analyse(box))
    assert not any(p.startswith("/meshcat/load") for p in paths(decode(scene.recorder)))
    assert "prehensile-load" not in scene.legend


def test_a_planar_grasp_under_its_weight():
    g = build_grasp(load_spec(ROOT / "examples" / "grasps" / "planar_three_finger_disc.yaml"))
    assert g.d == 3
    report = ph.analyse(g, load=ph.Load(mass=0.01), quality=False, metrics=False)
    commands = decode(grasp_scene(report).recorder)
    tail, direction, _ = arrow(commands, "/meshcat/load/weight")
    np.testing.assert_allclose(direction, [0, -1, 0], atol=1e-12)  # planar gravity: −y
    np.testing.assert_allclose(tail[:2], g.object_origin, atol=1e-12)


# ====================================================================== in a browser


def test_the_browser_shows_the_load_the_grip_and_the_torque_bar(box, tmp_path):
    exe = chromium()
    load = ph.Load(mass=1.0, center_of_mass=[0, 0, 0.01], gravity=[0, -G0, 0])
    scene = grasp_scene(ph.analyse(box, load=load))
    pages = {"full": scene.html()}
    marker = '<details id="prehensile-torques" open>'
    assert pages["full"].count(marker) == 1
    pages["no_torques"] = pages["full"].replace(
        marker, '<details id="prehensile-torques" open style="visibility:hidden">'
    )
    scene.recorder.visualizer["load"].delete()
    pages["no_load"] = scene.html()
    tiles = screenshot_grid(exe, pages, tmp_path, (WIDTH, HEIGHT), columns=3)
    full, no_torques, no_load = tiles["full"], tiles["no_torques"], tiles["no_load"]
    # the load's glyphs: pixels in the scene (right of the legend's column), in their colours
    glyphs = np.abs(full - no_load).max(axis=2) > PIXEL_TOL
    glyphs[:, : WIDTH // 2 - 40] = False
    assert glyphs.mean() > 0.002, "the load's arrows are not drawn"
    drawn = full[glyphs]
    orange = (drawn[:, 0] > 180) & (drawn[:, 1] > 60) & (drawn[:, 1] < 170) & (drawn[:, 2] < 90)
    assert orange.mean() > 0.1  # the grip's arrows (COLOURS["grip"], lit)
    # the torque table: in the legend (top left), with the grip's orange bar
    table = np.abs(full - no_torques).max(axis=2) > PIXEL_TOL
    rows, cols = np.nonzero(table)
    assert rows.size and rows.max() < HEIGHT // 2 and cols.max() < WIDTH // 2
    bar = full[table]
    assert np.mean((bar[:, 0] > 200) & (bar[:, 2] < 80)) > 0.05
