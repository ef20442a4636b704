"""The grasp refiner: Example 6's optimum from five starts, an Allegro grasp made better.

Every expectation is derived here, not read from the refiner: Example 6's optimum from the
paper's symmetry (θ and 120° − θ are mirror grasps, checked below by closing both), the
index of the paper's own matrices at the optimum, distances re-measured with coal on
Pinocchio's placements, the gradient against central differences of the objective of grasps
re-closed onto the object, and the pose map against differences of its placements.
"""

import itertools
import re
import subprocess
import sys
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml
from problems import example6

import prehensile as ph
from prehensile.errors import ConfigurationError, InvalidInputError
from prehensile.hands.catalogue import bundled_dir
from prehensile.hands.refine import Refinement
from prehensile.hands.refine_direction import ascent_direction
from prehensile.hands.refine_pose import PoseMap, pose_dofs_of

ROOT = Path(__file__).parents[1]
S3 = np.sqrt(3.0)
INRADIUS = 1.0 / (2.0 * S3)  # the unit-side triangle's inradius
F_MIN, F_MAX, KAPPA = 0.1, 100.0, 1e-5  # Example 6's index parameters (paper)
MU = 1.0  # 45° cones
POINT_RADIUS = 1e-5  # the point fingers' radius (m)
CLOSE_TOL = 1e-6  # contact tolerance of the Example 6 refinements (m)
THETA_TOL = 0.5  # degrees: the issue's ±0.5°
SURFACE_TOL = 1e-4  # m: the issue's bound on the contacts' distance to the surface
PENETRATION_TOL = 1e-9  # m: coal's resolution of a touching distance
SLOPE_RTOL = 1e-3  # gradient along a direction vs central differences of re-closed grasps
SLOPE_STEP = 3e-4  # the central differences' step along a unit direction of (q, ξ)
POSE_RTOL = 1e-6  # the pose map's velocities vs central differences of its placements


def rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def prism(theta_deg):
    """Example 6's unit-side prism turned by −θ about its axis (the gripper's frame)."""
    corners = [2 * INRADIUS * np.array([np.cos(a), np.sin(a)]) for a in np.radians([90, 210, 330])]
    vertices = [[x, y, z] for x, y in corners for z in (-0.05, 0.05)]
    return ph.ConvexHull(vertices, rotation=rz(-np.radians(theta_deg)), name="prism")


def prism_theta(obj):
    """θ of a prism placed by the refiner, read from its rotation (deg, in (−180, 180])."""
    R = obj.rotation
    assert np.allclose(R[:, 2], [0, 0, 1], atol=1e-12)  # it only turned about its axis
    return -np.degrees(np.arctan2(R[1, 0], R[0, 0]))


@pytest.fixture(scope="module")
def point_star(tmp_path_factory):
    """The bundled star gripper with point fingers: each flat pad replaced by a tiny sphere.

    The bundled pads are 10 cm wide: at θ ≠ 60° a pad's corner touches the face 5 cm off
    the finger's axis, a different grasp from Example 6's point fingers.
    """
    source = (bundled_dir() / "star_gripper.urdf").read_text()
    pad = re.compile(
        r'(<collision>\s*<origin xyz=")0\.2 0 0(" rpy="0 0 0"/>\s*<geometry>\s*)'
        r'<box size="0\.4 0\.1 0\.1"/>'
    )
    text, count = pad.subn(
        rf'\g<1>{POINT_RADIUS} 0 0\g<2><sphere radius="{POINT_RADIUS}"/>', source
    )
    assert count == 3
    path = tmp_path_factory.mktemp("point_star") / "star_points.urdf"
    path.write_text(text)
    return ph.load_hand(path, closing_direction=[1.0])


@pytest.fixture(scope="module")
def star_detector(point_star):
    return ph.ContactDetector(point_star)


def closed_index(hand, detector, theta_deg):
    obj = prism(theta_deg)
    closed = detector.close([0.0], obj, friction=MU, tolerance=CLOSE_TOL)
    g = hand.grasp(closed.q, closed.contacts.contacts, object_origin=obj.position, obj=obj)
    return closed, ph.quality_index(g, F_MIN, F_MAX, KAPPA).value


def paper_index(theta_deg):
    """The index of Example 6's printed c_i, n_i and J(θ) (no URDF, no closing)."""
    points, normals, J, _ = example6(theta_deg)
    contacts = [ph.Contact(c, n, friction=MU) for c, n in zip(points, normals, strict=True)]
    return ph.quality_index(ph.Grasp.from_matrices(contacts, J=J), F_MIN, F_MAX, KAPPA).value


def test_example6_mirror_symmetry_puts_the_optimum_at_60_degrees(point_star, star_detector):
    """θ and 120° − θ are mirror grasps (the reflection maps the finger star and the prism
    onto themselves), so the index is symmetric about 60° and its optimum, unique by the
    paper's Fig. 9, sits at the mirror's fixed point θ = 60°: checked by closing both."""
    for theta in (20.0, 41.0, 55.0):
        _, a = closed_index(point_star, star_detector, theta)
        _, b = closed_index(point_star, star_detector, 120.0 - theta)
        assert a == pytest.approx(b, rel=1e-9)


@pytest.mark.parametrize("theta0", [20.0, 40.0, 55.0, 80.0, 100.0])
def test_example6_refiner_turns_the_prism_to_60_degrees(point_star, star_detector, theta0):
    theta_opt = 120.0 / 2  # the mirror's fixed point (test above; paper, Fig. 9-b)
    closed, start = closed_index(point_star, star_detector, theta0)
    r = ph.refine_grasp(
        point_star, closed.q, prism(theta0), pose_dofs=["rz"], f_min=F_MIN, f_max=F_MAX,
        kappa=KAPPA, friction=MU, tolerance=CLOSE_TOL, detector=star_detector,
    )  # fmt: skip
    theta = prism_theta(r.obj)
    assert abs(theta - theta_opt) <= THETA_TOL, (theta, r.reason)
    assert r.initial_value == pytest.approx(start, rel=1e-12)
    assert r.value > start
    # At least as good as the paper's own grasp half a degree from the optimum, and no
    # better than its optimum (point fingers of radius 1e-5 m: within 1e-4 relative).
    assert r.value >= paper_index(theta_opt - THETA_TOL) * (1 - 1e-4)
    assert r.value <= paper_index(theta_opt) * (1 + 1e-4)
    assert r.check(), r.check().message
    values = [it.value for it in r.path]
    assert all(b > a for a, b in itertools.pairwise(values))
    # θ of each iterate read from its pose, the reported coordinate consistent with it
    assert theta == pytest.approx(theta0 - np.degrees(r.xi[0]), abs=1e-9)


@pytest.fixture(scope="module")
def flat_star():
    hand = ph.load_hand("star_gripper")
    return hand, ph.ContactDetector(hand)


@pytest.mark.parametrize("theta0", [40.0, 80.0])
def test_bundled_flat_pads_also_reach_60_degrees_where_they_start_in_force_closure(
    flat_star, theta0
):
    """The bundled gripper's 10 cm pads touch with a corner (the mirror symmetry holds all
    the same): from a force-closure start the refiner ends at 60° too."""
    hand, detector = flat_star
    closed = detector.close([0.0], prism(theta0), friction=MU, tolerance=CLOSE_TOL)
    r = ph.refine_grasp(
        hand, closed.q, prism(theta0), pose_dofs=["rz"], f_min=F_MIN, f_max=F_MAX,
        kappa=KAPPA, friction=MU, tolerance=CLOSE_TOL, detector=detector,
    )  # fmt: skip
    assert abs(prism_theta(r.obj) - 120.0 / 2) <= THETA_TOL
    assert r.value > r.initial_value and r.check()


def test_a_start_that_is_not_force_closure_is_returned_unchanged(flat_star):
    """At θ = 20° the pads' corner contacts leave the cones: the index is at most κ²/3
    (Section 4), it has no gradient, and the refiner says so instead of moving."""
    hand, detector = flat_star
    closed = detector.close([0.0], prism(20.0), friction=MU, tolerance=CLOSE_TOL)
    g = hand.grasp(closed.q, closed.contacts.contacts, object_origin=[0, 0, 0])
    assert ph.quality_index(g, F_MIN, F_MAX, KAPPA).value <= KAPPA**2 / 3
    r = ph.refine_grasp(
        hand, closed.q, prism(20.0), pose_dofs=["rz"], f_min=F_MIN, f_max=F_MAX,
        kappa=KAPPA, friction=MU, tolerance=CLOSE_TOL, detector=detector,
    )  # fmt: skip
    assert r.reason == "not_differentiable" and r.iterations == 0
    np.testing.assert_array_equal(r.q, closed.q)


# ---------------------------------------------------------------- the Allegro hand


@pytest.fixture(scope="module")
def allegro_grasp():
    spec = yaml.safe_load((ROOT / "examples" / "grasps" / "allegro_sphere.yaml").read_text())
    hand = ph.load_hand(spec["hand"])
    q = np.array([spec["q"][n] for n in hand.joint_names])
    ball = ph.Sphere(spec["object"]["radius"], position=spec["object"]["position"])
    return hand, q, ball, spec["friction"]


def coal_distances(hand, q, obj_geometry, obj_pose):
    """Signed distance from the object to every collision geometry of the hand, straight
    from coal on Pinocchio's placements."""
    gmodel = hand.collision_model
    gdata = gmodel.createData()
    data = hand.model.createData()
    pin.framesForwardKinematics(hand.model, data, hand.q_full(q))
    pin.updateGeometryPlacements(hand.model, data, gmodel, gdata)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    out = {}
    for i, g in enumerate(gmodel.geometryObjects):
        res = coal.DistanceResult()
        out[g.name] = coal.distance(obj_geometry, obj_pose, g.geometry, gdata.oMg[i], request, res)
    return out


def test_allegro_refiner_raises_the_index_with_contacts_on_the_ball(allegro_grasp):
    hand, q0, ball, mu = allegro_grasp
    r = ph.refine_grasp(hand, q0, ball, friction=mu)
    before = ph.find_contacts(hand, q0, ball, friction=mu)
    start = ph.quality_index(hand.grasp(q0, before.contacts, object_origin=ball.position))
    found = ph.find_contacts(hand, r.q, ball, friction=mu)
    final = ph.quality_index(hand.grasp(r.q, found.contacts, object_origin=ball.position))
    assert final.value > 1.2 * start.value  # a real gain, both indices computed here
    assert final.value == pytest.approx(r.value, rel=1e-9)
    assert r.initial_value == pytest.approx(start.value, rel=1e-12)
    assert sorted(found.links) == sorted(hand.fingertips)
    distances = coal_distances(
        hand, r.q, coal.Sphere(ball.radius), coal.Transform3s(np.eye(3), ball.position)
    )
    assert min(distances.values()) >= -PENETRATION_TOL  # nothing inside the ball
    probe = coal.Sphere(1e-12)
    for d in r.contacts:
        assert -PENETRATION_TOL <= distances[d.geometry] <= SURFACE_TOL
        res = coal.DistanceResult()
        request = coal.DistanceRequest()
        request.enable_signed_distance = True
        point = coal.distance(
            coal.Sphere(ball.radius), coal.Transform3s(np.eye(3), ball.position), probe,
            coal.Transform3s(np.eye(3), d.point), request, res,
        )  # fmt: skip
        assert abs(point) <= SURFACE_TOL
    q_full = hand.q_full(r.q)
    assert np.all(hand.model.lowerPositionLimit <= q_full + 1e-12)
    assert np.all(q_full <= hand.model.upperPositionLimit + 1e-12)
    check = r.check()
    assert check and check["surface_distance"] <= SURFACE_TOL
    assert r.to_dict()["path"][-1]["value"] == pytest.approx(r.value)


def check_slopes(work, state, g, A, hand, count=3):
    """g along ``count`` random feasible unit directions = the re-closed objective's slope."""
    rng = np.random.default_rng(7)
    for _ in range(count):
        d = ascent_direction(rng.normal(size=g.size), A, state.q, hand.lower, hand.upper)
        u = d / np.linalg.norm(d)
        t = SLOPE_STEP
        plus, minus = work.project(state, t * u), work.project(state, -t * u)
        slope = (plus.value - minus.value) / (2 * t)
        assert g @ u == pytest.approx(slope, rel=SLOPE_RTOL, abs=SLOPE_RTOL * np.linalg.norm(g))


@pytest.mark.parametrize(
    ("dofs", "model"),
    [(None, "point_with_friction"), (["x", "rz"], "point_with_friction"), (["ry"], "soft_finger")],
)
def test_gradient_is_the_slope_of_the_reclosed_objective(allegro_grasp, dofs, model):
    """The refiner's ∇_x f along tangent directions equals the central difference of the
    objective at grasps put back on the ball by closing (an independent re-evaluation)."""
    hand, q0, ball, mu = allegro_grasp
    opts = ph.ContactOptions(
        friction=mu, tolerance=1e-7, model=model,
        torsional_friction=0.005 if model == "soft_finger" else 0.0,
    )  # fmt: skip
    work = Refinement(hand, ball, pose_dofs_of(dofs), opts, hand.closing_direction, None,
                      None, None, None)  # fmt: skip
    closed = hand.close(q0 - 0.01 * hand.closing_direction, ball, options=opts)
    state = work.start(np.array(closed.q))
    g, A, _ = work.gradient(state)
    check_slopes(work, state, g, A, hand)


def test_pose_map_velocities_are_its_placements_derivatives():
    box = ph.Box([0.1, 0.2, 0.3], position=[0.1, -0.2, 0.3], rotation=rz(0.4))
    dofs = pose_dofs_of(["x", "ry", ph.PoseDof.about("rotation", [1, 1, 0], "tilt"), "rz", "z"])
    pose = PoseMap(box, dofs)
    xi = np.array([0.01, 0.3, -0.2, 0.5, 0.02])
    V, W = pose.velocities(xi)
    h = 1e-6
    for k in range(pose.size):
        e = np.zeros(pose.size)
        e[k] = h
        a, b = pose.placed(xi + e), pose.placed(xi - e)
        v = (a.position - b.position) / (2 * h)
        w = np.asarray(pin.log3(a.rotation @ b.rotation.T)) / (2 * h)
        np.testing.assert_allclose(v, V[:, k], atol=POSE_RTOL)
        np.testing.assert_allclose(w, W[:, k], atol=POSE_RTOL)


# ---------------------------------------------------------------- bad input


def test_bad_input_is_refused_with_a_typed_error_naming_it(allegro_grasp):
    hand, q0, ball, _ = allegro_grasp
    with pytest.raises(InvalidInputError, match="pose coordinate"):
        ph.refine_grasp(hand, q0, ball, pose_dofs=["roll"])
    with pytest.raises(InvalidInputError, match="axis"):
        ph.PoseDof.about("rotation", [0, 0, 0])
    bad = q0.copy()
    bad[3] = np.nan
    with pytest.raises(ConfigurationError, match=r"q\[3\]"):
        ph.refine_grasp(hand, bad, ball)
    with pytest.raises(InvalidInputError, match="obj must be a prehensile object with a pose"):
        ph.refine_grasp(hand, q0, coal.Sphere(0.043))
    with pytest.raises(InvalidInputError, match="obj"):
        ph.refine_grasp(hand, q0, None)
    with pytest.raises(InvalidInputError, match="objective"):
        ph.refine_grasp(hand, q0, ball, objective="grip")
    with pytest.raises(InvalidInputError, match="does not touch"):
        ph.refine_grasp(hand, q0, ball.moved(position=[0.5, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match="step"):
        ph.refine_grasp(hand, q0, ball, step=-1.0)
    with pytest.raises(InvalidInputError, match="max_iterations"):
        ph.refine_grasp(hand, q0, ball, max_iterations=0)
    with pytest.raises(InvalidInputError, match="direction"):
        ph.refine_grasp(hand, q0, ball, direction=np.zeros(hand.nq))
    with pytest.raises(InvalidInputError, match="twice"):
        ph.refine_grasp(hand, q0, ball, pose_dofs=["x", ph.PoseDof.about("translation", [2, 0, 0])])
    with pytest.raises(InvalidInputError, match="friction"):
        ph.refine_grasp(hand, q0, ball, friction=-1.0)


def test_example_script_writes_before_and_after_snapshots(tmp_path):
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "refine_allegro.py"), "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    for name in ("before.html", "after.html"):
        assert (tmp_path / name).stat().st_size > 100_000
