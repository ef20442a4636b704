"""The grippers of whole robots in the catalogue, and grasp files that cut a hand out of one.

Each catalogue hand loads without a warning; its fingertips are pads a DoF moves; its
closing direction brings them together. Verdicts on hand-placed contacts (positions from
forward kinematics) are derived here in closed form: two opposing point contacts with
friction squeeze along their line (one internal force) but leave the moment about it
unresisted, so the grasp is prehensile, not force closure; soft fingers resist that moment,
so it is force closure; contacts moved off the line by ±δ across it squeeze at an angle
θ = atan(2δ/d) to their normals, prehensile exactly when μ > tan θ.
"""

from __future__ import annotations

import itertools
import json
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from cli_processes import CliProcesses, Completed

import prehensile as ph
from prehensile.errors import SpecError
from prehensile.hands.catalogue import HANDS, example_robot_data_dir
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec, parse_spec

ROBOTS = example_robot_data_dir() / "example-robot-data" / "robots"  # type: ignore[operator]
TALOS = ROBOTS / "talos_data" / "robots" / "talos_full_v2.urdf"
G1 = ROBOTS / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf"

#: The catalogue's grippers of whole robots, and two pads on opposing fingers of each.
NEW_HANDS = {
    "talos_left_gripper": (0, 2),
    "talos_right_gripper": (1, 2),
    "pr2_gripper": (0, 1),
    "baxter_gripper": (0, 1),
    "g1_dex3_left": (0, 1),
    "g1_dex3_right": (0, 2),
}
#: A finite-difference step in q (rad or m) and the motion of a link it must show (m or rad).
FD_STEP, MOVED = 1e-6, 1e-9
#: Closing along the direction for a quarter of the range brings the pads together by at
#: least this much in total (m), and moves no pair apart by more than this (m).
CLOSER, APART = 5e-3, 1e-3
#: The friction coefficient of the verdict tests, and the factor the threshold tests take
#: on either side of μ* = tan θ (a clear margin: the verdicts are exact, not near it).
MU, THRESHOLD_MARGIN = 0.5, 1.25


@pytest.fixture(scope="module")
def hands() -> dict[str, ph.Hand]:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ph.PrehensileWarning)
        return {name: ph.load_hand(name) for name in NEW_HANDS}


def pad_centres(hand: ph.Hand, q: np.ndarray) -> dict[str, np.ndarray]:
    """World centre of each fingertip's collision geometry (the mean of its boxes' centres)."""
    cm = hand.collision_model
    data, gdata = hand.model.createData(), cm.createData()
    pin.updateGeometryPlacements(hand.model, data, cm, gdata, hand.q_full(q))
    out: dict[str, list[np.ndarray]] = {}
    for i, g in enumerate(cm.geometryObjects):
        link = hand.model.frames[g.parentFrame].name
        if link in hand.fingertips:
            g.geometry.computeLocalAABB()
            out.setdefault(link, []).append(gdata.oMg[i].act(np.array(g.geometry.aabb_center)))
    return {link: np.mean(points, axis=0) for link, points in out.items()}


# ------------------------------------------------------------------------ the catalogue


@pytest.mark.parametrize("name", list(NEW_HANDS))
def test_fingertips_are_pads_moved_by_a_dof(hands, name) -> None:
    hand = hands[name]
    assert HANDS[name].root_link == hand.model.frames[1].name
    q = hand.neutral()
    assert set(pad_centres(hand, q)) == set(hand.fingertips)  # each has collision geometry
    T0 = hand.link_placements(q, hand.fingertips)
    for tip in hand.fingertips:
        motion = 0.0
        for i in range(hand.nq):
            dq = np.zeros(hand.nq)
            dq[i] = FD_STEP if q[i] + FD_STEP <= hand.upper[i] else -FD_STEP
            motion = max(motion, np.abs(hand.link_placement(q + dq, tip) - T0[tip]).max())
        assert motion > MOVED, tip


@pytest.mark.parametrize("name", list(NEW_HANDS))
def test_closing_direction_brings_the_pads_together(hands, name) -> None:
    hand = hands[name]
    d = np.asarray(hand.closing_direction)
    assert d.shape == (hand.nq,) and d.any()
    q = hand.neutral()
    t = 0.25 * np.min((hand.upper - hand.lower)[d != 0] / np.abs(d[d != 0]))
    opened, closed = pad_centres(hand, q - t * d), pad_centres(hand, q + t * d)
    pairs = list(itertools.combinations(hand.fingertips, 2))
    before = np.array([np.linalg.norm(opened[a] - opened[b]) for a, b in pairs])
    after = np.array([np.linalg.norm(closed[a] - closed[b]) for a, b in pairs])
    assert (after - before).max() < APART and (before - after).sum() > CLOSER, (before, after)


def test_hands_command_lists_the_new_hands(cli) -> None:
    r = cli.run("hands")
    assert r.returncode == 0, r.stderr
    for name in NEW_HANDS:
        assert name in r.stdout and f"{name:24s} unavailable" not in r.stdout
    assert "gripper_left_fingertip_3_link" in r.stdout


# ------------------------------------------------------------------------ verdicts


def opposing(hand: ph.Hand, pads: tuple[int, int], q: np.ndarray, model: str, mu: float,
             shift: float = 0.0) -> ph.Grasp:  # fmt: skip
    """Two contacts at the pads' centres, normals along the line between them (into the
    object), each moved by ±shift across that line."""
    a, b = (hand.fingertips[i] for i in pads)
    P = pad_centres(hand, q)
    line = P[b] - P[a]
    n = line / np.linalg.norm(line)
    across = np.cross(n, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    contacts = [
        ph.Contact(P[a] + shift * across, n, friction=mu, model=model, link=a,
                   torsional_friction=0.01),
        ph.Contact(P[b] - shift * across, -n, friction=mu, model=model, link=b,
                   torsional_friction=0.01),
    ]  # fmt: skip
    return hand.grasp(q, contacts, object_origin=(P[a] + P[b]) / 2)


@pytest.mark.parametrize("name", list(NEW_HANDS))
def test_two_opposing_point_contacts_are_prehensile_not_force_closure(hands, name) -> None:
    hand = hands[name]
    g = opposing(hand, NEW_HANDS[name], hand.neutral(), "point_with_friction", MU)
    # Two forces on one line: rank G = 5 (no moment about the line), one internal force.
    assert (g.m, np.linalg.matrix_rank(g.G), g.h0, g.h) == (6, 5, 1, 1)
    fc = ph.force_closure(g)
    assert fc.is_prehensile and not fc.is_force_closure
    assert fc.check()


@pytest.mark.parametrize("name", list(NEW_HANDS))
def test_two_opposing_soft_fingers_are_force_closure(hands, name) -> None:
    hand = hands[name]
    g = opposing(hand, NEW_HANDS[name], hand.neutral(), "soft_finger", MU)
    # The torsional moments about the normals give the missing moment: rank G = 6, and the
    # two opposite torsions are a second internal force (h0 = 8 - 6).
    assert (g.m, np.linalg.matrix_rank(g.G), g.h0) == (8, 6, 2)
    assert 1 <= g.h <= min(g.h0, hand.nq)
    fc = ph.force_closure(g)
    assert fc.is_force_closure
    assert fc.check()


@pytest.mark.parametrize("name", list(NEW_HANDS))
def test_friction_threshold_of_a_symmetric_grasp(hands, name) -> None:
    hand = hands[name]
    q = hand.neutral()
    P = pad_centres(hand, q)
    a, b = (hand.fingertips[i] for i in NEW_HANDS[name])
    d = np.linalg.norm(P[b] - P[a])
    shift = 0.1 * d
    threshold = 2 * shift / d  # μ* = tan θ: the squeeze's line at θ to the normals
    for mu, expected in [
        (threshold / THRESHOLD_MARGIN, False),
        (threshold * THRESHOLD_MARGIN, True),
    ]:
        g = opposing(hand, NEW_HANDS[name], q, "point_with_friction", mu, shift)
        assert g.h == 1
        fc = ph.force_closure(g)
        assert fc.is_prehensile is expected, (mu, threshold)
        assert fc.check()


# ------------------------------------------------------------------------ grasp files


@pytest.fixture(scope="module")
def cli():
    processes = CliProcesses()
    yield processes
    processes.close()


def talos_grasp(model: str = "soft_finger") -> dict:
    """Two opposing contacts on the TALOS left gripper, cut out of the whole robot."""
    hand = ph.load_hand(TALOS, root_link="gripper_left_base_link")
    q = np.array([-0.5])
    tips = ["gripper_left_fingertip_1_link", "gripper_left_fingertip_3_link"]
    T = hand.link_placements(q, tips)
    p1, p2 = (T[t][:3, 3] for t in tips)
    n = (p2 - p1) / np.linalg.norm(p2 - p1)
    return {
        "hand": str(TALOS),
        "root_link": "gripper_left_base_link",
        "closing_direction": {"gripper_left_joint": -1.0},
        "package_dirs": ["meshes"],
        "mimic_limits": "auto",
        "q": {"gripper_left_joint": float(q[0])},
        "model": model,
        "friction": 0.5,
        "torsional_friction": 0.01,
        "contacts": [
            {"link": tips[0], "position": p1.tolist(), "normal": n.tolist()},
            {"link": tips[1], "position": p2.tolist(), "normal": (-n).tolist()},
        ],
    }


def write(folder: Path, data: dict, name: str = "grasp.yaml") -> Path:
    (folder / "meshes").mkdir(exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_grasp_file_cuts_the_hand_out_of_a_robot_end_to_end(cli, tmp_path) -> None:
    soft, point = (write(tmp_path, talos_grasp(m), f"{m}.yaml")
                   for m in ("soft_finger", "point_with_friction"))  # fmt: skip
    r_soft, r_point = cli.run_many([["analyse", soft, "--json", "-"],
                                    ["analyse", point, "--json", "-"]])  # fmt: skip
    for r in (r_soft, r_point):
        assert r.returncode == 0, r.stderr
    soft_report, point_report = json.loads(r_soft.stdout), json.loads(r_point.stdout)
    assert soft_report["hand"]["joint_names"] == ["gripper_left_joint"]
    assert soft_report["hand"]["dof"] == 1
    # The closed forms of the module docstring: soft fingers close, point contacts do not.
    assert (soft_report["rank_G"], soft_report["h0"]) == (6, 2)
    assert soft_report["force_closure"]["is_force_closure"] is True
    assert (point_report["rank_G"], point_report["h0"]) == (5, 1)
    assert point_report["force_closure"]["is_prehensile"] is True
    assert point_report["force_closure"]["is_force_closure"] is False


def test_grasp_file_locks_joints_and_couples_by_name(tmp_path) -> None:
    hand = ph.load_hand(G1, root_link="left_hand_palm_link")
    q = hand.neutral()
    tips = ["left_hand_thumb_2_link", "left_hand_index_1_link"]
    T = hand.link_placements(q, tips)
    values = dict(zip(hand.joint_names, q.tolist(), strict=True))
    data = {
        "hand": str(G1),
        "root_link": "left_hand_palm_link",
        "locked_joints": {"left_hand_thumb_0_joint": values["left_hand_thumb_0_joint"]},
        "coupling": {"index": {"left_hand_index_0_joint": 1.0, "left_hand_index_1_joint": 1.0}},
        "q": [0.0] * 5,
        "contacts": [
            {"link": t, "position": T[t][:3, 3].tolist(), "normal": [0, 0, 1]} for t in tips
        ],
    }
    g = build_grasp(parse_spec(data, source=tmp_path / "g.yaml"))
    # 7 joints, thumb_0 locked, index_0 and index_1 one DoF: 5 DoF, index first.
    assert g.hand.joint_names == ("index", "left_hand_middle_0_joint", "left_hand_middle_1_joint",
                                  "left_hand_thumb_1_joint", "left_hand_thumb_2_joint")  # fmt: skip
    assert g.J.shape == (6, 5)
    np.testing.assert_array_equal(g.hand.coupling[:2, 0], [1.0, 1.0])


def test_grasp_file_hand_options_are_parsed(tmp_path) -> None:
    data = talos_grasp()
    data["locked_joints"] = {"on": 1e-3}  # YAML 1.2: 'on' is a name, 1e-3 a number
    text = yaml.safe_dump(data).replace("'on'", "on").replace("0.001", "1e-3")
    path = tmp_path / "g.yaml"
    path.write_text(text)
    assert "on: 1e-3" in text
    options = load_spec(path).hand_options
    assert options.locked_joints == {"on": 1e-3}
    assert options.root_link == "gripper_left_base_link"
    assert options.closing_direction == {"gripper_left_joint": -1.0}
    assert options.package_dirs == (str(tmp_path / "meshes"),)
    with pytest.raises(SpecError, match=r"g\.yaml: locked_joints\.on: .*not a joint name"):
        build_grasp(load_spec(path))


def test_a_hand_file_named_xml_is_found_beside_the_grasp_file(tmp_path, monkeypatch) -> None:
    folder = tmp_path / "grasp"
    folder.mkdir()
    urdf = Path(__file__).parent / "data" / "one_joint.urdf"
    (folder / "hand.xml").write_text(urdf.read_text())
    contact = {"link": "tip", "position": [0, 0, 0.1], "normal": [0, 0, 1]}
    data = {"hand": "hand.xml", "q": [0.0], "contacts": [contact]}
    (folder / "g.yaml").write_text(yaml.safe_dump(data))
    monkeypatch.chdir(tmp_path)  # not the grasp file's folder
    spec = load_spec(folder / "g.yaml")
    assert spec.hand == str(folder / "hand.xml")
    assert build_grasp(spec).hand.joint_names == ("slide",)


def assert_one_line(r: Completed, *fragments: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout[-300:], r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("prehensile: "), r.stderr
    for fragment in fragments:
        assert fragment in r.stderr, (fragment, r.stderr)


#: A bad hand option, and the field path the one-line message must name.
BAD = [
    ({"root_link": "no_such_link"}, "root_link: "),
    ({"root_link": ["a"]}, "root_link: expected a non-empty string"),
    ({"locked_joints": {"nope": 0.0}}, "locked_joints.nope: "),
    ({"locked_joints": {"gripper_left_joint": 5.0}}, "locked_joints: "),
    ({"locked_joints": [1]}, "locked_joints: expected a mapping"),
    ({"locked_joints": {"gripper_left_joint": "x"}}, "locked_joints.gripper_left_joint: "),
    ({"coupling": {"a": {"nope": 1.0}}}, "coupling.a.nope: "),
    ({"coupling": {"a": {"gripper_left_joint": 0.0}}}, "coupling.a: "),
    ({"coupling": [[1.0]]}, "coupling: expected a mapping"),
    ({"closing_direction": [1.0, 2.0]}, "closing_direction: "),
    ({"closing_direction": {"nope": 1.0}}, "closing_direction.nope: "),
    ({"closing_direction": "in"}, "closing_direction: expected one rate per DoF"),
    ({"package_dirs": "meshes"}, "package_dirs: expected a list"),
    ({"package_dirs": [3]}, "package_dirs[0]: "),
    ({"mimic_limits": "loose"}, "mimic_limits: expected one of"),
]


def test_bad_hand_options_exit_2_naming_the_file_and_field(cli, tmp_path) -> None:
    paths = []
    for i, (change, _) in enumerate(BAD):
        data = talos_grasp()
        data.update(change)
        paths.append(write(tmp_path, data, f"bad_{i}.yaml"))
    results = cli.run_many([["analyse", p, "--quiet"] for p in paths])
    for path, (_, field), r in zip(paths, BAD, results, strict=True):
        assert_one_line(r, f"{path}: {field}")
