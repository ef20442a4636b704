"""Loads, the grasp stiffness K_o = G K Gᵀ, and the typed errors of bad load inputs.

Expected values are derived here: the weight's wrench (m g, (c − o) × m g) by hand, the
parallel jaw's K_o in closed form from K = (I + J Jᵀ)⁻¹ (the default isotropic stiffness),
and its displacement under a load from that.
"""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest
from problems import example6

import prehensile as ph
from prehensile.quality.loads import STANDARD_GRAVITY

HALF_WIDTH = 0.04  # the box's half width between the parallel jaw's pads (m)


@pytest.fixture(scope="module")
def jaw() -> ph.Grasp:
    """The bundled parallel jaw closed on a box 2 HALF_WIDTH wide: pads at x = ∓HALF_WIDTH."""
    hand = ph.load_hand("parallel_jaw")
    contacts = [
        ph.Contact([-HALF_WIDTH, 0, 0], [1, 0, 0], friction=0.5, link="left_jaw"),
        ph.Contact([HALF_WIDTH, 0, 0], [-1, 0, 0], friction=0.5, link="right_jaw"),
    ]
    return hand.grasp([0.1 - HALF_WIDTH], contacts)


def test_a_weight_is_m_g_at_its_centre_of_mass(jaw):
    origin = np.array([0.01, -0.02, 0.03])
    g = ph.Grasp.from_matrices(jaw.contacts, J=jaw.J, object_origin=origin)
    c = np.array([0.05, 0.01, -0.02])
    gravity = np.array([[0.0, 0.0, -9.81], [1.0, 2.0, -3.0]])
    W = ph.Load(mass=0.3, center_of_mass=c, gravity=gravity).wrenches(g)
    for w, gv in zip(W, gravity, strict=True):
        f = 0.3 * gv
        r = c - origin
        moment = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
        np.testing.assert_allclose(w, np.r_[f, moment], rtol=1e-15, atol=1e-15)


def test_defaults_gravity_down_and_the_centre_at_the_object_origin(jaw):
    w = ph.Load(mass=2.0).wrenches(jaw)
    np.testing.assert_allclose(w, [[0, 0, -2.0 * STANDARD_GRAVITY, 0, 0, 0]])


def test_a_planar_weight_has_the_in_plane_moment():
    contacts = [
        ph.Contact([-1, 0], [1, 0], friction=0.5),
        ph.Contact([1, 0], [-1, 0], friction=0.5),
        ph.Contact([0, -1], [0, 1], friction=0.5),
    ]
    g = ph.Grasp.from_matrices(contacts)
    w = ph.Load(mass=1.5, center_of_mass=[0.2, 0.3], gravity=[1.0, -9.0]).wrenches(g)[0]
    fx, fy = 1.5, -13.5
    np.testing.assert_allclose(w, [fx, fy, 0.2 * fy - 0.3 * fx])
    with pytest.raises(ph.InvalidInputError, match=r"Load\.gravity has 3 coordinates"):
        ph.Load(mass=1.0, gravity=[0, 0, -9.8]).wrenches(g)


def test_gravity_directions_are_spread_over_the_sphere_and_circle():
    D = ph.gravity_directions(500, magnitude=9.81)
    np.testing.assert_allclose(np.linalg.norm(D, axis=1), 9.81)
    assert np.abs(D.mean(axis=0)).max() < 0.1  # the Fibonacci lattice is balanced
    angles = np.arccos(np.clip(D @ D.T / 9.81**2, -1, 1))
    np.fill_diagonal(angles, np.pi)
    assert angles.min(axis=1).max() < 0.2  # every direction has a neighbour within 11°
    P = ph.gravity_directions(8, planar=True, magnitude=1.0)
    np.testing.assert_allclose(P[2], [0.0, 1.0], atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"wrench": [1.0, 2.0]}, "Load.wrench"),
        ({"wrench": [1.0, np.nan, 0, 0, 0, 0]}, "Load.wrench"),
        ({"wrench": "a"}, "Load.wrench"),
        ({"mass": -1.0}, "Load.mass"),
        ({"mass": float("nan")}, "Load.mass"),
        ({"mass": 1.0, "gravity": [0.0, 0.0, 0.0]}, "Load.gravity"),
        ({"mass": 1.0, "gravity": [[0, 0, -9.8], [0, 0, 0]]}, r"Load.gravity\[1\]"),
        ({"mass": 1.0, "gravity": [0.0, np.inf, 1.0]}, "Load.gravity"),
        ({"mass": 1.0, "center_of_mass": [0.0, np.nan, 1.0]}, "Load.center_of_mass"),
        ({"mass": 1.0, "center_of_mass": [0, 0, 0], "gravity": [0, -9.8]}, "center_of_mass"),
        ({"wrench": np.zeros(6), "mass": 1.0}, "not both"),
        ({}, "needs a wrench or a mass"),
    ],
)
def test_bad_loads_raise_naming_the_field(kwargs, field):
    with pytest.raises(ph.InvalidInputError, match=field):
        ph.Load(**kwargs)


def test_bad_inputs_of_the_grip_and_the_capacity_name_the_field(jaw):
    w = np.zeros(6)
    cases = [
        (lambda: ph.optimal_grip(jaw, np.zeros(3)), "Load.wrench has 3 entries"),
        (lambda: ph.optimal_grip(jaw, w, effort_limits=[1.0, 2.0]), "effort_limits has 2"),
        (lambda: ph.optimal_grip(jaw, w, effort_limits=[-1.0]), r"effort_limits\[0\] = -1"),
        (lambda: ph.optimal_grip(jaw, w, effort_limits=[np.nan]), r"effort_limits\[0\] = nan"),
        (lambda: ph.optimal_grip(jaw, w, effort="joules"), "effort"),
        (lambda: ph.optimal_grip(jaw, w, method="cones"), "method"),
        (lambda: ph.optimal_grip(jaw, w, settings={"gap_rtol": 1}), "settings"),
        (lambda: ph.optimal_grip("grasp", w), "grasp must be a Grasp"),
        (lambda: ph.optimal_grip(jaw, ph.Load(mass=1.0, gravity=[[0, 0, -1], [0, 1, 0]])), "one"),
        (lambda: ph.load_capacity(jaw, w, effort_limits=[-2.0]), r"effort_limits\[0\]"),
        (lambda: ph.load_capacity(jaw, np.ones(5)), "Load.wrench"),
    ]
    for call, message in cases:
        with pytest.raises(ph.InvalidInputError, match=message):
            call()
    no_hand = ph.Grasp.from_matrices(jaw.contacts)  # no J: no joints, no torques
    with pytest.raises(ph.InvalidInputError, match="no Jacobian"):
        ph.optimal_grip(no_hand, w, effort_limits=[1.0])
    with pytest.raises(ph.InvalidInputError, match="needs the grasp's Jacobian"):
        ph.optimal_grip(no_hand, w, effort="torque")


@pytest.mark.parametrize(
    "kwargs",
    [
        {"gap_rtol": 0.0},
        {"min_normal_force": -1.0},
        {"min_normal_force": "a"},
        {"pyramid_edges": 2},
        {"barrier_factor": 1.0},
        {"warm_start": "none"},
        {"torque_force_weight": 1.5},
    ],
)
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(ph.InvalidInputError):
        ph.GripSettings(**kwargs)


def test_the_parallel_jaws_stiffness_in_closed_form(jaw):
    # K = (I + J Jᵀ)⁻¹ = I − J Jᵀ/3 with J = (e_x, −e_x): the translational block Σ_ij K_ij
    # = 2 I (the joint's term cancels), the rotational Σ_i S(r_i) S(r_i)ᵀ = 2 w² (I − e_x e_xᵀ).
    k = ph.grasp_stiffness(jaw)
    assert k.check()
    assert k.status == "rank_deficient" and k.rank == 5 and not k.assumed_identity
    np.testing.assert_allclose(k.translational, [2.0, 2.0, 2.0], rtol=1e-12)
    np.testing.assert_allclose(k.rotational, [0.0, 2 * HALF_WIDTH**2, 2 * HALF_WIDTH**2],
                               atol=1e-15, rtol=1e-12)  # fmt: skip
    assert abs(k.rotational_axes[0, 0]) == pytest.approx(1.0)  # the free rotation about x
    json.dumps(k.to_dict())


def test_the_displacement_under_a_load_and_its_particular_forces(jaw):
    # K_o δ = w with the translational stiffness 2: δ = w/2; p_w = −K Gᵀ δ, half the weight
    # on each pad (K acts as I on the y components)
    w = np.array([0.0, -2.943, 0.0, 0.0, 0.0, 0.0])
    r = ph.optimal_grip(jaw, w, effort_limits=[50.0])
    np.testing.assert_allclose(r.displacement, w / 2, atol=1e-15)
    np.testing.assert_allclose(r.particular_forces, [0, 1.4715, 0, 0, 1.4715, 0], atol=1e-12)
    assert not r.assumed_identity_stiffness


def exact_particular_forces(G: np.ndarray, k: np.ndarray, w: np.ndarray) -> np.ndarray:
    """p_w = −K Gᵀ (G K Gᵀ)⁻¹ w for K = diag(k), in exact rational arithmetic (G full rank)."""
    Gf = [[Fraction(x) for x in row] for row in G.tolist()]
    kf = [Fraction(x) for x in k.tolist()]
    d, m = G.shape
    A = [[sum(Gf[i][a] * kf[a] * Gf[j][a] for a in range(m)) for j in range(d)] for i in range(d)]
    A = [[*row, Fraction(x)] for row, x in zip(A, w.tolist(), strict=True)]
    for c in range(d):  # Gauss–Jordan on [K_o | w]
        pivot = next(r for r in range(c, d) if A[r][c] != 0)
        A[c], A[pivot] = A[pivot], A[c]
        for r in range(d):
            if r != c and A[r][c] != 0:
                f = A[r][c] / A[c][c]
                A[r] = [x - f * y for x, y in zip(A[r], A[c], strict=True)]
    delta = [A[i][d] / A[i][i] for i in range(d)]
    return np.array([float(-kf[a] * sum(Gf[i][a] * delta[i] for i in range(d))) for a in range(m)])


def test_the_particular_forces_balance_the_load_with_a_badly_conditioned_stiffness():
    # Example 6 with three components a billion times stiffer than the rest: the capacity's
    # unit-load forces are refined against G p + w = 0 (a refinement of the wrong sign
    # doubled the residual, 2e-8 here, and the capacity's grip failed its check)
    points, normals, J, _ = example6(60.0)
    contacts = [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals, strict=True)]
    k = np.r_[1e9 * np.ones(3), np.ones(6)]
    g = ph.Grasp.from_matrices(contacts, J=J, K=np.diag(k))
    w = np.array([0.3, -0.2, 0.0, 0.0, 0.0, 0.0])
    cap = ph.load_capacity(g, w, effort_limits=[10.0])
    assert cap.status == "bounded" and cap.check(), cap.check().message
    grip, s = cap.grips[0], cap.capacity
    assert np.linalg.norm(g.G @ grip + s * w) <= 1e-13 * np.linalg.norm(s * w)
    expected = exact_particular_forces(g.G, k, w)
    r = ph.optimal_grip(g, w, effort_limits=[10.0])
    np.testing.assert_allclose(r.particular_forces, expected, rtol=0, atol=1e-14)


def test_a_grasp_given_by_E_uses_the_identity_stiffness(jaw):
    g = ph.Grasp.from_matrices(jaw.contacts, E=jaw.E)
    k = ph.grasp_stiffness(g)
    assert k.assumed_identity
    np.testing.assert_allclose(k.matrix, g.G @ g.G.T, rtol=1e-14)
    r = ph.optimal_grip(g, np.array([0, -1.0, 0, 0, 0, 0]))
    assert r.assumed_identity_stiffness and r.effort_kind == "force" and r.check()


def test_loads_are_json_safe():
    assert json.loads(json.dumps(ph.Load(mass=1.0, gravity=[0, 0, -9.8]).to_dict()))["mass"] == 1
    assert ph.Load(wrench=np.ones(6)).count == 1


@pytest.mark.parametrize(
    ("count", "magnitude"),
    [(0, 9.81), (2.5, 9.81), ("3", 9.81), (3, 0.0), (3, -1.0), (3, np.nan), (np.nan, 9.81),
     (np.inf, 9.81), (-np.inf, 9.81)],
)  # fmt: skip
def test_bad_gravity_directions_are_refused(count, magnitude):
    with pytest.raises(ph.InvalidInputError, match=r"count|magnitude"):
        ph.gravity_directions(count, magnitude=magnitude)


def test_gravity_directions_planar_must_be_a_bool():
    with pytest.raises(ph.InvalidInputError, match="planar"):
        ph.gravity_directions(3, planar="no")  # type: ignore[arg-type]


def test_one_effort_limit_applies_to_every_joint(jaw):
    w = np.array([0.0, -2.943, 0.0, 0.0, 0.0, 0.0])
    one = ph.optimal_grip(jaw, w, effort_limits=50.0)
    assert one.held and one.torque_fractions[0] == pytest.approx(one.joint_torques[0] / 50.0)
