"""``analyse`` under a load: the grip, the capacity and the stiffness, against closed forms.

The bundled parallel jaw (robots/parallel_jaw.urdf, read here with ElementTree) closes both
jaws with one prismatic DoF: the right jaw's joint mimics the left's (multiplier 1), their
axes are +x and −x, so a DoF torque is τ = N_L + N_R, the sum of the pads' normal forces,
and the URDF's ``effort`` bounds it. A box held between soft-finger pads at x = ∓a (μ, its
centre of mass at the origin) under gravity g u: equilibrium along x gives N_L − N_R =
−m g u_x; the moments about y and z of the tangential forces at x = ∓a cancel only if both
pads carry the same tangential force, half the weight's tangential part, T = m g √(1 − u_x²)/2
(a torsion about the pads' normal x cannot balance those moments). Each pad must press f_min
strictly inside its cone: T ≤ μ (N_i − f_min). So the least torque is

    τ* = 2 f_min + m g (|u_x| + √(1 − u_x²)/μ),

held iff τ* ≤ τmax, and the capacity (the largest multiple s of the weight held) is
s* = (τmax − 2 f_min) / (m g (|u_x| + √(1 − u_x²)/μ)): along the pads (u_x = 0), a weight of
2 μ (τmax/2 − f_min) newtons.

The stiffness with the default unit stiffnesses (contacts and joint 1 N/m, 1 N·m/rad): a
translation moves both pads rigidly, which the joint does not resist (Jᵀ(δ, δ) = 0), so K_o's
translational block is 2 I; a rotation about x twists both soft fingers (2), about y or z it
slides the pads ∓a θ tangentially (2 a²).

Example 6 (tests/problems.example6, no hand): an in-plane force f gets −f/3 at each finger,
the squeeze s per finger asks s ≥ f_min + (n_iᵀf + |t_iᵀf|/μ)/3 and τ = 3 s:
τ* = 3 f_min + max_i (n_iᵀf + |t_iᵀf|/μ) (derived in tests/test_grip.py's docstring).
"""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from problems import example6

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec

ROOT = Path(__file__).parents[1]
URDF = ROOT / "robots" / "parallel_jaw.urdf"
BOX = ROOT / "examples" / "grasps" / "parallel_jaw_box.yaml"
F_MIN = ph.GripSettings().min_normal_force
G0 = 9.80665
#: The capacity's bounds are closed to capacity_rtol = 1e-6 of the upper bound.
CAPACITY_RTOL = 2e-6
#: The optimal grip is optimal to gap_rtol = 1e-8 of its effort.
GRIP_RTOL = 1e-7


def jaw_urdf() -> dict[str, float]:
    """The jaw's effort limit, mimic multiplier and axes, read from its URDF."""
    joints = {j.get("name"): j for j in ET.parse(URDF).getroot().iter("joint")}
    left, right = joints["left_jaw_joint"], joints["right_jaw_joint"]
    mimic = right.find("mimic")
    assert mimic is not None and mimic.get("joint") == "left_jaw_joint"
    axes = [np.array(j.find("axis").get("xyz").split(), dtype=float) for j in (left, right)]
    return {
        "effort": float(left.find("limit").get("effort")),
        "multiplier": float(mimic.get("multiplier")),
        "left_axis_x": float(axes[0][0]),
        "right_axis_x": float(axes[1][0]),
    }


@pytest.fixture(scope="module")
def box() -> tuple[ph.Grasp, dict[str, float]]:
    """The example file's jaw on its box (soft fingers, μ = 0.6), with its URDF data."""
    spec = load_spec(BOX)
    g = build_grasp(spec)
    urdf = jaw_urdf()
    # τ = N_L + N_R needs both axes to point into the box and equal rates
    assert urdf["left_axis_x"] == 1.0 and urdf["right_axis_x"] == -1.0
    assert urdf["multiplier"] == 1.0
    urdf["mu"] = spec.contacts[0].friction
    urdf["a"] = abs(spec.contacts[0].position[0])
    return g, urdf


def least_torque(m: float, u: np.ndarray, mu: float) -> float:
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    return 2 * F_MIN + m * G0 * (abs(u[0]) + math.sqrt(max(0.0, 1 - u[0] ** 2)) / mu)


def test_the_box_held_or_not_on_either_side_of_its_closed_form_capacity(box):
    g, urdf = box
    tau_max, mu = urdf["effort"], urdf["mu"]
    weight = 2 * mu * (tau_max / 2 - F_MIN)  # N, along the pads
    down = [0.0, 0.0, -G0]
    for factor, held in ((0.98, True), (1.02, False)):
        m = factor * weight / G0
        report = ph.analyse(g, load=ph.Load(mass=m, gravity=down))
        L = report.load
        assert L.held is held and L.grip.status == ("held" if held else "not_held")
        assert report.check(), report.check().message
        assert L.check()["consistent"] == 1.0
        assert L.capacity.capacity == pytest.approx(1 / factor, rel=CAPACITY_RTOL)
        assert L.capacity.force_capacity[0] == pytest.approx(weight, rel=CAPACITY_RTOL)
        assert L.missing_effort_limits == ()
        assert L.effort_limits.tolist() == [tau_max]
        if held:
            tau = least_torque(m, np.array(down), mu)
            assert L.grip.joint_torques[0] == pytest.approx(tau, rel=GRIP_RTOL)
            name, _, fraction = L.largest_torque
            assert name == "left_jaw_joint" and fraction == pytest.approx(tau / tau_max, GRIP_RTOL)
        else:
            assert L.largest_torque is None and L.grip.check().kind == "farkas"


def test_the_capacity_over_gravity_directions_matches_the_closed_form(box):
    g, urdf = box
    tau_max, mu = urdf["effort"], urdf["mu"]
    m = 1.5
    report = ph.analyse(g, load=ph.Load(mass=m), gravity_directions=40)
    cap = report.load.orientations
    gravity = report.load.gravity
    assert gravity.shape == (40, 3)
    np.testing.assert_allclose(np.linalg.norm(gravity, axis=1), G0)
    expected = np.array([(tau_max - 2 * F_MIN) / (least_torque(m, u, mu) - 2 * F_MIN)
                         for u in gravity])  # fmt: skip
    np.testing.assert_allclose(cap.capacities, expected, rtol=CAPACITY_RTOL)
    assert cap.worst_direction == int(np.argmin(expected))
    # no direction is worse than the sphere's worst, tan(angle to the pads) = μ
    assert cap.capacity >= (tau_max - 2 * F_MIN) / (m * G0 * math.sqrt(1 + 1 / mu**2)) * (
        1 - CAPACITY_RTOL
    )
    assert report.check(), report.check().message
    # a list of gravity vectors: the same capacities
    again = ph.analyse(g, load=ph.Load(mass=m), gravity_directions=gravity[:5])
    np.testing.assert_allclose(again.load.orientations.capacities, expected[:5], rtol=CAPACITY_RTOL)


def test_effort_limit_overrides_by_name_or_list_and_a_missing_limit(box, tmp_path):
    g, urdf = box
    mu = urdf["mu"]
    load = ph.Load(mass=1.0)
    for limits in ({"left_jaw_joint": 20.0}, [20.0]):
        L = ph.analyse(g, load=load, effort_limits=limits).load
        assert L.effort_limits.tolist() == [20.0]
        assert L.capacity.force_capacity[0] == pytest.approx(2 * mu * (10 - F_MIN), CAPACITY_RTOL)
    unbounded = ph.analyse(g, load=load, effort_limits={"left_jaw_joint": math.inf}).load
    assert unbounded.capacity.status == "unbounded" and unbounded.check()
    assert unbounded.missing_effort_limits == ("left_jaw_joint",)
    # the same jaw with effort="0" in its URDF: reported missing, unbounded unless given
    text = URDF.read_text().replace('effort="50"', 'effort="0"')
    (tmp_path / "jaw.urdf").write_text(text)
    spec = load_spec(BOX)
    spec = dataclasses.replace(spec, hand=str(tmp_path / "jaw.urdf"))
    weak = build_grasp(spec)
    assert weak.hand.missing_effort_limits == ("left_jaw_joint",)
    L = ph.analyse(weak, load=load).load
    assert L.missing_effort_limits == ("left_jaw_joint",) and L.capacity.status == "unbounded"
    assert L.held and L.largest_torque is None and L.check()
    given = ph.analyse(weak, load=load, effort_limits={"left_jaw_joint": 50.0}).load
    assert given.missing_effort_limits == ()
    assert given.capacity.force_capacity[0] == pytest.approx(2 * mu * (25 - F_MIN), CAPACITY_RTOL)


def test_the_stiffness_and_the_displacement_under_the_weight(box):
    g, urdf = box
    a = urdf["a"]
    m = 0.7
    L = ph.analyse(g, load=ph.Load(mass=m, gravity=[0, 0, -G0])).load
    np.testing.assert_allclose(L.stiffness.translational, [2.0, 2.0, 2.0], rtol=1e-12)
    np.testing.assert_allclose(L.stiffness.rotational, sorted([2 * a * a, 2 * a * a, 2.0]),
                               rtol=1e-12)  # fmt: skip
    # K_o δ = w: the box sinks m g / 2 metres under unit spring stiffnesses
    np.testing.assert_allclose(L.displacement, [0, 0, -m * G0 / 2, 0, 0, 0], atol=1e-12)
    assert L.stiffness.check()


@pytest.mark.parametrize("angle", [0.0, 75.0, 215.0])
def test_example6_without_a_hand_names_its_dof_and_holds_in_closed_form(angle):
    points, normals, J, _ = example6(60.0)
    g = ph.Grasp.from_matrices(
        [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals, strict=True)], J=J
    )
    f = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.0])
    tangents = np.array([[-n[1], n[0], 0.0] for n in normals])
    worst = max(n @ f + abs(t @ f) for n, t in zip(normals, tangents, strict=True))
    free = ph.analyse(g, load=np.r_[f, 0, 0, 0]).load
    assert free.dof_names == ("dof[0]",) and free.missing_effort_limits == ("dof[0]",)
    assert free.capacity.status == "unbounded"
    L = ph.analyse(g, load=np.r_[f, 0, 0, 0], effort_limits=[10.0]).load
    assert L.capacity.capacity == pytest.approx((10.0 - 3 * F_MIN) / worst, rel=CAPACITY_RTOL)
    assert L.grip.joint_torques[0] == pytest.approx(3 * F_MIN + worst, rel=GRIP_RTOL)
    assert L.check(), L.check().message


def test_the_json_carries_the_verdict_the_capacity_and_unbounded_limits_as_null(box):
    g, _ = box
    report = ph.analyse(g, load=ph.Load(mass=1.0), effort_limits=[math.inf], gravity_directions=8)
    data = json.loads(json.dumps(report.to_dict(), allow_nan=False))
    part = data["load"]
    assert part["held"] is True and part["status"] == "held"
    assert part["effort_limits"] == [None] and part["missing_effort_limits"] == ["left_jaw_joint"]
    assert part["capacity"]["status"] == "unbounded" and part["capacity"]["capacity"] is None
    assert len(part["orientations"]["gravity"]) == 8
    assert part["load"]["mass"] == 1.0
    assert part["wrench"] == pytest.approx([0, 0, -G0, 0, 0, 0])
    assert part["stiffness"]["translational"] == pytest.approx([2, 2, 2])
    assert "load" in report.seconds


def test_without_a_load_nothing_more_is_computed(box):
    g, _ = box
    report = ph.analyse(g)
    assert report.load is None and report.to_dict()["load"] is None
    assert "load" not in report.seconds and "load" not in report.check().values


def test_the_report_check_catches_a_tampered_grip_and_disagreeing_parts(box):
    g, urdf = box
    report = ph.analyse(g, load=ph.Load(mass=1.0))
    L = report.load
    forged = dataclasses.replace(
        L.grip, contact_forces=tuple(0.5 * p for p in L.grip.contact_forces)
    )
    bad = dataclasses.replace(report, load=dataclasses.replace(L, grip=forged))
    check = bad.check()
    assert not check and check["load"] == 0.0 and "grip" in check.message
    # a capacity below 1 beside a held grip: both certified, but they disagree
    heavy = ph.analyse(g, load=ph.Load(mass=2.5 * urdf["effort"] / G0)).load
    assert heavy.capacity.capacity < 1 and heavy.capacity.check()
    mixed = dataclasses.replace(L, capacity=heavy.capacity)
    assert not mixed.check() and mixed.check()["consistent"] == 0.0


def test_bad_load_arguments_raise_errors_naming_them(box):
    g, _ = box
    load = ph.Load(mass=1.0)
    cases = [
        (dict(effort_limits=[1.0]), "effort_limits"),
        (dict(gravity_directions=4), "gravity_directions"),
        (dict(load=ph.Load(mass=1.0, gravity=[[0, 0, -1], [0, 1, 0]])), "gravity_directions"),
        (dict(load=[1.0, 2.0, 3.0]), "Load.wrench"),
        (dict(load=[1.0, 2.0, 3.0, 4.0]), "Load.wrench"),
        (dict(load=[0, 0, float("nan"), 0, 0, 0]), "Load.wrench"),
        (dict(load=np.zeros(6), gravity_directions=3), "gravity_directions"),
        (dict(load=load, effort_limits={"elbow": 1.0}), "effort_limits.elbow"),
        (dict(load=load, effort_limits={"left_jaw_joint": -1.0}), "effort_limits.left_jaw_joint"),
        (dict(load=load, effort_limits={"left_jaw_joint": float("nan")}), "effort_limits"),
        (dict(load=load, effort_limits={"left_jaw_joint": "strong"}), "effort_limits"),
        (dict(load=load, effort_limits=[1.0, 2.0]), "effort_limits"),
        (dict(load=load, gravity_directions=0), "gravity_directions"),
        (dict(load=load, gravity_directions=[[0.0, 0.0, 0.0]]), "gravity_directions"),
        (dict(load=load, gravity_directions=[[0.0, -9.8]]), "gravity_directions"),
    ]
    for kwargs, field in cases:
        with pytest.raises(ph.InvalidInputError, match=field.replace(".", r"\.")):
            ph.analyse(g, quality=False, metrics=False, free_motion=False, **kwargs)
    for value in (-1.0, float("nan")):
        with pytest.raises(ph.InvalidInputError, match=r"Load\.mass"):
            ph.Load(mass=value)
    with pytest.raises(ph.InvalidInputError, match=r"Load\.gravity"):
        ph.Load(mass=1.0, gravity=[0, 0, 0])
