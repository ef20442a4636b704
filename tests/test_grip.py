"""The optimal grip against closed forms derived here, and its verdicts on special grasps.

Parallel jaw (the bundled URDF, one actuated DoF q closing both jaws): pads at x = ∓w with
normals ±e_x, μ, the default isotropic stiffness K = (I + J Jᵀ)⁻¹ = I − J Jᵀ/3 (J = (e_x,
−e_x)). A load f (no moment about the box's centre) gets p_w,i = −f/2 at each pad (K is I
on the directions the joint does not move, and G (δ, δ) = 2δ), and the squeeze E y =
(y/√2)(e_x, −e_x) adds the normal force y/√2 at both pads. With f = m g (cos a, −sin a, 0):
pad i's normal force is y/√2 ∓ (m g/2) cos a, its tangential force (m g/2) |sin a|, so the
cone with f_min asks y/√2 ≥ f_min + (m g/2)(|cos a| + |sin a|/μ), and τ = Jᵀp = √2 y. The
least torque is τ* = 2 f_min + m g (|cos a| + |sin a|/μ).

Example 6 (tests/problems.example6 at θ = 60°: three fingers at the prism's mid-faces,
normals through its centre, J = the stacked normals, one motor): Σ n_i = 0 and Σ c_i = 0,
so a force f in the plane with no moment gets p_w,i = −f/3 (K = I − J Jᵀ/4 acts as I on
(δ, δ, δ)), E y = (y/√3) J, τ = Jᵀp = √3 y = 3 s with s = y/√3 the squeeze per finger,
and finger i's cone asks s ≥ f_min + (n_iᵀf + |t_iᵀf|/μ)/3 (t_i the in-plane tangent):
τ* = 3 f_min + max_i (n_iᵀf + |t_iᵀf|/μ).

A frictionless grasp holds exactly the loads −w ∈ G(f_min 1 + cone), checked with scipy's
non-negative least squares.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from jaw_grasp import F_MIN, GRAVITY, MASS, MU
from problems import example6
from scipy.optimize import nnls

import prehensile as ph

#: The closed forms hold to the grip's optimality gap (gap_rtol = 1e-8) and rounding.
RTOL = 1e-7


def jaw_gravity(a_deg: float) -> np.ndarray:
    a = np.radians(a_deg)
    return GRAVITY * np.array([np.cos(a), -np.sin(a), 0.0])


@pytest.mark.parametrize("a_deg", [90.0, 0.0, 30.0, 63.43, 135.0, 250.0])
def test_parallel_jaw_least_torque_in_closed_form(jaw, a_deg):
    a = np.radians(a_deg)
    r = ph.optimal_grip(jaw, ph.Load(mass=MASS, gravity=jaw_gravity(a_deg)), effort_limits=[50.0])
    assert r.held and r.check(), r.check().message
    tau = 2 * F_MIN + MASS * GRAVITY * (abs(np.cos(a)) + abs(np.sin(a)) / MU)
    assert r.joint_torques[0] == pytest.approx(tau, rel=RTOL)
    assert r.torque_fractions[0] == pytest.approx(tau / 50.0, rel=RTOL)
    # each pad: −f/2 plus the squeeze τ/2 along its normal
    f = MASS * jaw_gravity(a_deg)
    np.testing.assert_allclose(r.contact_forces[0], -f / 2 + [tau / 2, 0, 0], rtol=RTOL, atol=1e-9)
    np.testing.assert_allclose(r.contact_forces[1], -f / 2 - [tau / 2, 0, 0], rtol=RTOL, atol=1e-9)
    assert r.gap <= 1e-8 * r.effort


def test_parallel_jaw_the_effort_limits_come_from_the_hand(jaw):
    assert np.asarray(jaw.hand.effort_limits).tolist() == [50.0]
    load = ph.Load(mass=MASS * 40, gravity=jaw_gravity(90.0))  # needs τ = 0.2 + 235.4 > 50
    assert ph.optimal_grip(jaw, load).status == "not_held"
    unlimited = ph.optimal_grip(jaw, load, effort_limits=[np.inf])
    assert unlimited.held and unlimited.check()
    stub = ph.Grasp.from_matrices(jaw.contacts, J=jaw.J, hand=object())  # no effort_limits
    assert ph.optimal_grip(stub, load).held


def test_parallel_jaw_too_heavy_or_too_weak_is_refuted_by_a_farkas_certificate(jaw):
    heavy = ph.optimal_grip(jaw, ph.Load(mass=30.0, gravity=jaw_gravity(90.0)), [50.0])
    assert heavy.status == "not_held" and not heavy.held
    check = heavy.check()
    assert check and check.kind == "farkas" and check["value"] < 0
    assert "left_jaw" in heavy.reason and "effort limits" in heavy.reason
    weak = ph.optimal_grip(jaw, np.zeros(6), [2 * F_MIN * 0.99])  # cannot even squeeze f_min
    assert weak.status == "not_held" and weak.check()


def test_parallel_jaw_on_the_limit_exactly_is_marginal(jaw):
    r = ph.optimal_grip(jaw, np.zeros(6), [2 * F_MIN])  # the squeeze f_min needs τ = 2 f_min
    assert r.status in ("marginal", "not_held") and not r.held
    assert r.check(), r.check().message


def test_parallel_jaw_a_moment_about_the_pads_axis_is_outside_the_range_of_G(jaw):
    load = ph.Load(mass=MASS, center_of_mass=[0, 0.01, 0], gravity=[0, 0, -GRAVITY])
    r = ph.optimal_grip(jaw, load, [50.0])
    assert r.status == "outside_range" and r.check()
    u = r.motion / np.linalg.norm(r.motion)
    assert abs(u[3]) == pytest.approx(1.0)  # the free rotation about the line of the pads
    assert float(u @ r.wrench) > 0


@pytest.mark.parametrize("angle", [0.0, 20.0, 75.0, 150.0, 260.0])
def test_example6_star_gripper_under_a_load_in_its_plane(angle):
    points, normals, J, _ = example6(60.0)
    contacts = [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals, strict=True)]
    g = ph.Grasp.from_matrices(contacts, J=J)
    assert g.is_defective and g.h == 1
    f = 0.7 * np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle)), 0.0])
    w = np.r_[f, 0.0, 0.0, 0.0]
    tangents = np.array([[-n[1], n[0], 0.0] for n in normals])
    worst = max(n @ f + abs(t @ f) for n, t in zip(normals, tangents, strict=True))
    r = ph.optimal_grip(g, w, effort_limits=[10.0])
    assert r.held and r.check(), r.check().message
    assert r.joint_torques[0] == pytest.approx(3 * F_MIN + worst, rel=RTOL)
    np.testing.assert_allclose(r.particular_forces, np.tile(-f / 3, 3), atol=1e-12)
    force = ph.optimal_grip(g, w, effort_limits=[10.0], effort="force")
    assert force.effort_kind == "force"  # ½‖p‖² is least at the same squeeze (y ≥ 0 binds)
    assert force.joint_torques[0] == pytest.approx(3 * F_MIN + worst, rel=RTOL)


def frictionless_grasp(rng: np.random.Generator) -> ph.Grasp:
    """A planar frictionless grasp of 4–6 contacts on a circle, normals tilted inward."""
    n = int(rng.integers(4, 7))
    angles = rng.uniform(0, 2 * np.pi, n)
    points = np.column_stack([np.cos(angles), np.sin(angles)])
    normals = -points + 0.8 * rng.normal(size=(n, 2))
    contacts = [
        ph.Contact(c, d, model="frictionless") for c, d in zip(points, normals, strict=True)
    ]
    return ph.Grasp.from_matrices(contacts)


def test_a_frictionless_grasp_holds_exactly_the_loads_in_the_cone_of_its_normals():
    rng = np.random.default_rng(6)
    held = refused = 0
    for _ in range(150):
        g = frictionless_grasp(rng)
        w = rng.normal(size=3)
        # −w − f_min G 1 ∈ cone(G): the non-negative least squares leaves no residual
        _, residual = nnls(g.G, -w - F_MIN * g.G.sum(axis=1))
        r = ph.optimal_grip(g, w)
        assert r.check(), r.check().message
        if residual > 1e-6 * np.linalg.norm(w):
            assert not r.held, residual
            refused += 1
        elif residual < 1e-12:
            if r.status == "marginal":
                continue  # on the cone's boundary: held by forces on f_min exactly
            assert r.held
            held += 1
            assert min(float(p[0]) for p in r.contact_forces) >= F_MIN
    assert held >= 20 and refused >= 20, (held, refused)


def test_a_point_contact_without_friction_acts_as_a_frictionless_one():
    rng = np.random.default_rng(8)
    compared = 0
    for _ in range(60):
        n = int(rng.integers(3, 6))
        points = rng.normal(size=(n, 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
        normals = -points + 0.3 * rng.normal(size=(n, 3))
        mus = [0.0 if i % 2 == 0 else float(rng.uniform(0.3, 1.0)) for i in range(n)]
        as_points = [
            ph.Contact(c, d, friction=mu) for c, d, mu in zip(points, normals, mus, strict=True)
        ]
        as_frictionless = [
            ph.Contact(c, d, model="frictionless") if mu == 0 else ph.Contact(c, d, friction=mu)
            for c, d, mu in zip(points, normals, mus, strict=True)
        ]  # fmt: skip
        a, b = ph.Grasp.from_matrices(as_points), ph.Grasp.from_matrices(as_frictionless)
        w = 0.3 * rng.normal(size=6)
        ra, rb = ph.optimal_grip(a, w), ph.optimal_grip(b, w)
        assert ra.check(), ra.check().message
        assert rb.check(), rb.check().message
        if "marginal" in (ra.status, rb.status) or "undecided" in (ra.status, rb.status):
            continue
        assert ra.held == rb.held, (ra.status, rb.status)
        if ra.held:
            assert ra.effort == pytest.approx(rb.effort, rel=1e-6)
            compared += 1
        ca, cb = ph.load_capacity(a, w), ph.load_capacity(b, w)
        assert ca.check(), ca.check().message
        assert ca.status == cb.status
        if ca.status == "bounded":
            assert ca.capacity == pytest.approx(cb.capacity, rel=2e-6)
    assert compared >= 10


def test_results_follow_the_result_protocol(jaw):
    r = ph.optimal_grip(jaw, ph.Load(mass=MASS, gravity=jaw_gravity(45.0)), [50.0])
    assert isinstance(r, ph.Result)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["status"] == "held" and d["effort_kind"] == "torque" and len(d["contact_forces"]) == 2
    assert r.p.shape == (6,)


def test_a_result_has_every_field_of_its_dataclass(jaw):
    import dataclasses

    r = ph.optimal_grip(jaw, ph.Load(mass=MASS, gravity=jaw_gravity(45.0)), [50.0])
    names = {f.name for f in dataclasses.fields(ph.GripResult)}
    assert set(vars(r)) == names
    rebuilt = ph.GripResult(**{n: getattr(r, n) for n in names})
    assert rebuilt.to_dict() == r.to_dict() and rebuilt.check()
