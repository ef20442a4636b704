"""The load capacity against closed forms derived here, and its verdicts on special grasps.

Parallel jaw (closed form of tests/test_grip.py): the least torque for s w is
2 f_min + s m g (|cos a| + |sin a|/μ) ≤ τmax, so s* = (τmax − 2 f_min) / (m g (|cos a| +
|sin a|/μ)), worst where |cos a| + |sin a|/μ is largest: tan a = 1/μ. Example 6 likewise:
s* = (τmax − 3 f_min) / max_i (n_iᵀf + |t_iᵀf|/μ) for an in-plane force f.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from jaw_grasp import F_MIN, GRAVITY, MASS, MU
from problems import example6

import prehensile as ph

TAU_MAX = 50.0
#: The capacity's bounds are closed to capacity_rtol = 1e-6 of the upper bound.
RTOL = 2e-6


def test_parallel_jaw_capacity_over_gravity_directions(jaw):
    a = np.radians([90.0, 0.0, 30.0, np.degrees(np.arctan(1 / MU)), 135.0, 200.0, 300.0])
    gravity = GRAVITY * np.column_stack([np.cos(a), -np.sin(a), np.zeros_like(a)])
    r = ph.load_capacity(jaw, ph.Load(mass=MASS, gravity=gravity), effort_limits=[TAU_MAX])
    assert r.check(), r.check().message
    assert r.status == "bounded" and set(r.statuses) == {"bounded"}
    expected = (TAU_MAX - 2 * F_MIN) / (MASS * GRAVITY * (abs(np.cos(a)) + abs(np.sin(a)) / MU))
    np.testing.assert_allclose(r.capacities, expected, rtol=RTOL)
    assert np.all(r.capacities <= expected * (1 + 1e-12))  # a lower bound: a grip exists there
    assert np.all(r.upper_bounds >= expected * (1 - 1e-12))  # an upper bound: a dual proves it
    assert r.worst_direction == 3  # tan a = 1/μ
    assert r.capacity == pytest.approx(expected.min(), rel=RTOL)
    np.testing.assert_allclose(r.force_capacity, r.capacities * MASS * GRAVITY)
    np.testing.assert_allclose(r.worst_wrench, r.wrenches[3])
    assert json.loads(json.dumps(r.to_dict()))["worst_direction"] == 3


def test_parallel_jaw_without_the_strength_to_squeeze_has_capacity_zero(jaw):
    r = ph.load_capacity(jaw, ph.Load(mass=MASS), effort_limits=[2 * F_MIN * 0.5])
    assert r.status == "zero_load_not_held" and r.capacity == 0.0
    assert r.check(), r.check().message


def test_parallel_jaw_a_load_off_the_pads_axis_has_capacity_zero(jaw):
    load = ph.Load(mass=MASS, center_of_mass=[0, 0.01, 0], gravity=[0, 0, -GRAVITY])
    r = ph.load_capacity(jaw, load, effort_limits=[TAU_MAX])
    assert r.status == "outside_range" and r.capacity == 0.0 and r.check()


def test_without_effort_limits_a_force_closure_grasp_holds_any_multiple():
    # four contacts on the vertices of a regular tetrahedron, normals to the centre, μ = 0.8:
    # force closure, and no joint limits: unbounded
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    g = ph.Grasp.from_matrices([ph.Contact(p, -p, friction=0.8) for p in v])
    assert ph.force_closure(g).is_force_closure
    W = np.random.default_rng(3).normal(size=(20, 6))
    r = ph.load_capacity(g, W)
    assert r.status == "unbounded" and np.isinf(r.capacity)
    assert r.check(), r.check().message
    zero = ph.load_capacity(g, np.zeros(6))
    assert zero.status == "unbounded" and zero.check()


@pytest.mark.parametrize("angle", [0.0, 40.0, 100.0, 215.0])
def test_example6_capacity_in_closed_form(angle):
    points, normals, J, _ = example6(60.0)
    g = ph.Grasp.from_matrices(
        [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals)], J=J
    )
    f = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle)), 0.0])
    tangents = np.array([[-n[1], n[0], 0.0] for n in normals])
    worst = max(n @ f + abs(t @ f) for n, t in zip(normals, tangents, strict=True))
    r = ph.load_capacity(g, np.r_[f, 0, 0, 0], effort_limits=[10.0])
    assert r.status == "bounded" and r.check(), r.check().message
    assert r.capacity == pytest.approx((10.0 - 3 * F_MIN) / worst, rel=RTOL)


def test_allegro_capacity_over_100_orientations_is_certified():
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [ph.Contact(p, centre - p, friction=0.5, link=t) for t, p in tips.items()]
    g = hand.grasp(q, contacts)
    load = ph.Load(mass=0.2, center_of_mass=centre, gravity=ph.gravity_directions(100))
    r = ph.load_capacity(g, load)  # the hand's effort limits from its URDF
    assert r.check(), r.check().message
    assert r.capacities.shape == (100,) and r.capacity == r.capacities.min()
    assert r.worst_direction == int(np.argmin(r.capacities))
    # each direction's grip at its lower bound is an optimal grip's feasible load
    k = r.worst_direction
    grip = ph.optimal_grip(g, ph.Load(wrench=0.999 * r.capacity * r.wrenches[k]))
    assert grip.held and grip.check()
    over = ph.optimal_grip(g, ph.Load(wrench=1.001 * r.upper_bound * r.wrenches[k]))
    assert over.status == "not_held" and over.check()


@pytest.mark.parametrize("size", [1e-200, 1e-12, 1e12, 1e29])
def test_the_capacity_is_that_of_the_loads_direction_whatever_its_size(jaw, size):
    # s* is homogeneous of degree -1 in w: the closed form of the module docstring for a
    # weight m g scaled by `size`, in two directions of different size (different norms)
    a = np.radians([90.0, 30.0])
    gravity = GRAVITY * np.column_stack([np.cos(a), -np.sin(a), np.zeros_like(a)])
    gravity[1] *= 3.0
    r = ph.load_capacity(jaw, ph.Load(mass=MASS * size, gravity=gravity), effort_limits=[TAU_MAX])
    assert r.statuses == ("bounded", "bounded"), r.statuses
    assert r.check(), r.check().message
    weight = MASS * size * np.array([1.0, 3.0]) * GRAVITY
    expected = (TAU_MAX - 2 * F_MIN) / (weight * (abs(np.cos(a)) + abs(np.sin(a)) / MU))
    np.testing.assert_allclose(r.capacities, expected, rtol=RTOL)
    assert r.worst_direction == int(np.argmin(expected))
