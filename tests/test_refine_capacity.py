"""The refiner climbing a load's capacity: the parallel jaw's closed form, an Allegro grasp.

Closed form (derived here). The parallel jaw's flat pads (faces 0.1 x 0.04 m at x = ∓a,
a = 3 cm, normals ±x) hold a box wider than the pads, so each pad touches along its whole
face: one soft finger at the face's centre (``patches="soft_finger"``, μ_t read from the
contact). The box's centre of mass sits ℓ along z from the pads' axis; gravity
g₀ (sin b, −cos b, 0) pushes the left pad away. Equilibrium of the weight s m g: the pads
press f_n2 = f_n1 + s m g₀ sin b; the moments about z and y split the load evenly between
them, f_y,i = s m g₀ cos b / 2 and f_z,1 = −f_z,2 = ℓ s m g₀ sin b / (2a); the moment about
x is taken by the torsions, m_1 = −m_2 = ℓ s m g₀ cos b / 2 (the squeeze is the only
controllable internal force, the torsions follow the stiffness, symmetric); the one DoF
pushes both pads, τ = f_n1 + f_n2 ≤ τmax. The left pad binds, f_n1 − f_min =
‖(f_t/μ, m_1/μ_t)‖, and so does the effort limit:

    s*(ℓ) = (τmax − 2 f_min) / (m g₀ (sin b + R)),
    R(ℓ) = √((cos²b + ℓ² sin²b / a²)/μ² + ℓ² cos²b / μ_t²),
    ds*/dℓ = −s* R'/(sin b + R),   R' = ℓ (sin²b/(a² μ²) + cos²b/μ_t²) / R,

largest at ℓ = 0: s*(0) = (τmax − 2 f_min)/(m g₀ (sin b + cos b / μ)). With the object free
to slide along z (``pose_dofs=["z"]``) the refiner must bring the pads' axis through the
centre of mass. At b = 0 both pads bind at once (the mirror symmetry): no derivative.
"""

from __future__ import annotations

import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml
from test_refine import ROOT, SLOPE_RTOL, SURFACE_TOL, check_slopes, coal_distances

import prehensile as ph
from prehensile.errors import InvalidInputError
from prehensile.hands.refine import Refinement
from prehensile.hands.refine_objective import CapacityObjective
from prehensile.hands.refine_pose import PoseMap, pose_dofs_of

F_MIN = ph.GripSettings().min_normal_force
MU, MASS, G0, TAU_MAX, HALF_WIDTH = 0.6, 0.5, 9.81, 50.0, 0.03
BOX = (0.06, 0.11, 0.2)  # wider than the pads (0.1 x 0.04) along y and z
#: The closed form is met to the capacity's own tolerance (its certified bounds).
CLOSED_RTOL = 1e-6
#: The refiner stops within this of the optimum ℓ = 0 (m).
CENTRE_TOL = 1e-5
PENETRATION_TOL = 1e-9  # m: coal's resolution of a touching distance
PATCHES = {"friction": MU, "patches": "soft_finger"}


def closed_form(ell: float, b: float, mu_t: float) -> tuple[float, float]:
    """(s*, ds*/dℓ) of the module docstring."""
    sb, cb = np.sin(b), np.cos(b)
    R = np.sqrt((cb**2 + ell**2 * sb**2 / HALF_WIDTH**2) / MU**2 + ell**2 * cb**2 / mu_t**2)
    s = (TAU_MAX - 2 * F_MIN) / (MASS * G0 * (sb + R))
    dR = ell * (sb**2 / (HALF_WIDTH**2 * MU**2) + cb**2 / mu_t**2) / R
    return s, -s * dR / (sb + R)


@pytest.fixture(scope="module")
def jaw():
    return ph.load_hand("parallel_jaw")


def gravity(b_deg: float) -> np.ndarray:
    b = np.radians(b_deg)
    return G0 * np.array([np.sin(b), -np.cos(b), 0.0])


def surface_check(hand, q, obj_geometry, obj_pose, contacts):
    """Coal's distances: every contact point on the surface, nothing inside the object."""
    distances = coal_distances(hand, q, obj_geometry, obj_pose)
    assert min(distances.values()) >= -PENETRATION_TOL
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    for d in contacts:
        assert -PENETRATION_TOL <= distances[d.geometry] <= SURFACE_TOL
        probe = coal.Transform3s(np.eye(3), d.point)
        res = coal.DistanceResult()
        point = coal.distance(obj_geometry, obj_pose, coal.Sphere(1e-12), probe, request, res)
        assert abs(point) <= SURFACE_TOL
    q_full = hand.q_full(q)
    assert np.all(hand.model.lowerPositionLimit <= q_full + 1e-12)
    assert np.all(q_full <= hand.model.upperPositionLimit + 1e-12)


@pytest.mark.parametrize(
    ("box_z", "centre_z"),
    [(0.02, None), (0.0, 0.015)],  # the box off the pads' axis; its centre of mass off its centre
)
def test_parallel_jaw_refiner_brings_the_pads_axis_through_the_centre_of_mass(jaw, box_z, centre_z):
    box = ph.Box(BOX, position=[0.0, 0.0, box_z])
    com = None if centre_z is None else [0.0, 0.0, centre_z]
    ell0 = box_z if centre_z is None else centre_z
    load = ph.Load(mass=MASS, gravity=gravity(20.0), center_of_mass=com)
    closed = jaw.close([0.0], box, **PATCHES)
    contacts = closed.contacts.contacts
    mu_t = contacts[0].torsional_friction
    assert [c.model for c in contacts] == ["soft_finger"] * 2
    np.testing.assert_allclose([abs(c.position[0]) for c in contacts], HALF_WIDTH, atol=1e-4)
    # the gradient at the start, along the object's slide z: ds*/dℓ
    s0, slope = closed_form(ell0, np.radians(20.0), mu_t)
    goal = CapacityObjective(load, None, None, PoseMap(box, pose_dofs_of(["z"])))
    work = Refinement(
        jaw, box, pose_dofs_of(["z"]), ph.ContactOptions(**PATCHES), jaw.closing_direction,
        None, None, None, None, goal,
    )  # fmt: skip
    state = work.start(np.array(closed.q))
    assert state.value == pytest.approx(s0, rel=CLOSED_RTOL)
    g, _, _ = work.gradient(state)
    assert g[-1] == pytest.approx(slope, rel=1e-9)
    r = ph.refine_grasp(
        jaw, closed.q, box, pose_dofs=["z"], objective="capacity", load=load, **PATCHES
    )
    ell = ell0 + float(r.xi[0])  # the box (and its centre of mass) slid by ξ
    assert abs(ell) <= CENTRE_TOL, (ell, r.reason)
    assert r.obj.position[2] == pytest.approx(box_z + r.xi[0], abs=1e-12)
    best, flat = closed_form(0.0, np.radians(20.0), mu_t)
    b = np.radians(20.0)
    assert flat == 0.0
    assert best == pytest.approx((TAU_MAX - 2 * F_MIN) / (MASS * G0 * (np.sin(b) + np.cos(b) / MU)))
    # the final capacity, recomputed here from the contacts found at the final pose
    found = ph.find_contacts(jaw, r.q, r.obj, **PATCHES)
    final = ph.load_capacity(
        jaw.grasp(r.q, found.contacts, object_origin=r.obj.position),
        ph.Load(mass=MASS, gravity=gravity(20.0), center_of_mass=None
                if com is None else r.obj.position + np.array([0.0, 0.0, centre_z])),
    )  # fmt: skip
    assert final.capacity == pytest.approx(best, rel=CLOSED_RTOL)
    assert r.value == pytest.approx(final.capacity, rel=1e-9)
    assert r.initial_value == pytest.approx(s0, rel=CLOSED_RTOL)
    surface_check(jaw, r.q, coal.Box(*BOX), coal.Transform3s(np.eye(3), r.obj.position), r.contacts)
    assert r.check(), r.check().message
    assert r.objective == "capacity" and r.to_dict()["objective"] == "capacity"


def test_symmetric_jaw_stops_where_both_pads_bind(jaw):
    """b = 0: the mirror x → −x maps the grasp onto itself, both pads' cones bind together
    and the dual is not unique: the refiner stops at once with the gradient's reason."""
    box = ph.Box(BOX, position=[0.0, 0.0, 0.01])
    closed = jaw.close([0.0], box, **PATCHES)
    r = ph.refine_grasp(
        jaw, closed.q, box, pose_dofs=["z"], objective="capacity",
        load=ph.Load(mass=MASS, gravity=gravity(0.0)), **PATCHES,
    )  # fmt: skip
    assert r.reason == "not_differentiable" and r.detail == "dual_not_unique"
    assert r.iterations == 0 and r.to_dict()["detail"] == "dual_not_unique"


# ---------------------------------------------------------------- the Allegro hand


@pytest.fixture(scope="module")
def allegro_grasp():
    spec = yaml.safe_load((ROOT / "examples" / "grasps" / "allegro_sphere.yaml").read_text())
    hand = ph.load_hand(spec["hand"])
    q = np.array([spec["q"][n] for n in hand.joint_names])
    ball = ph.Sphere(spec["object"]["radius"], position=spec["object"]["position"])
    return hand, q, ball, spec["friction"]


def test_allegro_refiner_raises_the_capacity_with_contacts_on_the_ball(allegro_grasp):
    hand, q0, ball, mu = allegro_grasp
    load = ph.Load(mass=0.2, gravity=[0.0, 0.0, -9.81])
    r = ph.refine_grasp(hand, q0, ball, objective="capacity", load=load, friction=mu)
    capacities = []
    for q in (q0, r.q):  # both capacities computed here from the contacts found at q
        found = ph.find_contacts(hand, q, ball, friction=mu)
        assert sorted(found.links) == sorted(hand.fingertips)
        g = hand.grasp(q, found.contacts, object_origin=ball.position)
        capacities.append(ph.load_capacity(g, load).capacity)
    assert capacities[1] > 1.2 * capacities[0]  # a real gain
    assert r.initial_value == pytest.approx(capacities[0], rel=1e-9)
    assert r.value == pytest.approx(capacities[1], rel=1e-9)
    surface_check(
        hand, r.q, coal.Sphere(ball.radius), coal.Transform3s(np.eye(3), ball.position),
        r.contacts,
    )  # fmt: skip
    check = r.check()
    assert check and check["surface_distance"] <= SURFACE_TOL
    values = [it.value for it in r.path]
    assert all(b > a for a, b in itertools.pairwise(values))


@pytest.mark.parametrize("dofs", [None, ["x", "rz"]])
def test_capacity_gradient_is_the_slope_of_the_reclosed_capacity(allegro_grasp, dofs):
    """∇_x s* along tangent directions equals central differences of the capacity at grasps
    re-closed onto the ball. The centre of mass sits 1.5 cm along x off the ball's centre
    and turns with it: turning the ball about z moves no contact (the ball spins under the
    fingertips) but swings the weight's lever arm, (ω × r) × F ≠ 0, so ds*/d(rz) is that
    term alone."""
    hand, q0, ball, mu = allegro_grasp
    load = ph.Load(
        mass=0.2, gravity=[0.0, 0.0, -9.81], center_of_mass=np.add(ball.position, [0.015, 0, 0])
    )
    opts = ph.ContactOptions(friction=mu, tolerance=1e-7)
    goal = CapacityObjective(load, None, None, PoseMap(ball, pose_dofs_of(dofs)))
    work = Refinement(hand, ball, pose_dofs_of(dofs), opts, hand.closing_direction, None,
                      None, None, None, goal)  # fmt: skip
    closed = hand.close(q0 - 0.01 * hand.closing_direction, ball, options=opts)
    state = work.start(np.array(closed.q))
    g, A, _ = work.gradient(state)
    assert g is not None, work.reason
    check_slopes(work, state, g, A, hand)
    if dofs is not None:  # the spin alone: only the weight's lever arm moves
        u = np.zeros(g.size)
        u[-1] = 1.0
        assert A[:, -1] == pytest.approx(0.0, abs=1e-12)  # no gap opens
        plus, minus = work.project(state, 1e-3 * u), work.project(state, -1e-3 * u)
        slope = (plus.value - minus.value) / 2e-3
        assert abs(g[-1]) > 1.0 and g[-1] == pytest.approx(slope, rel=SLOPE_RTOL)


def test_pose_map_of_the_centre_of_mass_rides_the_object():
    box = ph.Box([0.1, 0.2, 0.3], position=[0.1, -0.2, 0.3])
    pose = PoseMap(box, pose_dofs_of(["ry", "x"]))
    load = ph.Load(mass=1.0, center_of_mass=[0.15, -0.2, 0.3])
    goal = CapacityObjective(load, None, None, pose)
    moved = pose.placed(np.array([0.5, 0.01]))
    centre = goal.load_at(moved).center_of_mass
    # 0.5 rad about y through the origin and 1 cm along x: the offset (0.05, 0, 0) turns
    expected = np.array([0.11, -0.2, 0.3]) + np.asarray(pin.exp3(np.array([0.0, 0.5, 0.0]))) @ [
        0.05,
        0,
        0,
    ]
    np.testing.assert_allclose(centre, expected, atol=1e-12)


def test_bad_capacity_arguments_are_refused(allegro_grasp):
    hand, q0, ball, mu = allegro_grasp
    load = ph.Load(mass=0.2)
    with pytest.raises(InvalidInputError, match="load"):
        ph.refine_grasp(hand, q0, ball, objective="capacity", friction=mu)
    with pytest.raises(InvalidInputError, match="load"):
        ph.refine_grasp(hand, q0, ball, load=load, friction=mu)
    with pytest.raises(InvalidInputError, match="effort_limits"):
        ph.refine_grasp(hand, q0, ball, effort_limits=[1.0], friction=mu)
    with pytest.raises(InvalidInputError, match="effort_limits"):
        ph.refine_grasp(
            hand, q0, ball, objective="capacity", load=load, effort_limits=[1.0, 2.0], friction=mu
        )
    with pytest.raises(InvalidInputError, match="grip_settings"):
        ph.refine_grasp(hand, q0, ball, objective="capacity", load=load, grip_settings=3)
    with pytest.raises(InvalidInputError, match=r"Load\.wrench"):
        ph.refine_grasp(hand, q0, ball, objective="capacity", load=[1.0, 2.0], friction=mu)
