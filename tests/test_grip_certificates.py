"""Every certificate's check fails once the certificate is tampered with.

A held load, a load no grip holds, a load outside R(G) and a capacity (bounded and
unbounded): the valid certificate passes, and each falsified copy (made with
dataclasses.replace, the grasp's data unchanged) fails its check.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from problems import example6

import prehensile as ph


@pytest.fixture(scope="module")
def jaw() -> ph.Grasp:
    hand = ph.load_hand("parallel_jaw")
    contacts = [
        ph.Contact([-0.04, 0, 0], [1, 0, 0], friction=0.5, link="left_jaw"),
        ph.Contact([0.04, 0, 0], [-1, 0, 0], friction=0.5, link="right_jaw"),
    ]
    return hand.grasp([0.06], contacts)


@pytest.fixture(scope="module")
def held(jaw) -> ph.GripResult:
    r = ph.optimal_grip(jaw, ph.Load(mass=0.3, gravity=[3.0, -9.0, 1.0]), effort_limits=[50.0])
    assert r.held and r.check()
    return r


def test_a_grip_with_moved_forces_fails(held):
    shifted = (held.contact_forces[0] + [0, 0.01, 0], held.contact_forces[1])
    assert not replace(held, contact_forces=shifted).check()  # no longer balances the load
    out = (held.contact_forces[0] * [0.01, 1, 1], held.contact_forces[1])
    assert not replace(held, contact_forces=out).check()  # out of the friction cone


def test_a_grip_with_a_tampered_dual_or_gap_fails(held):
    lam, nu_plus, nu_minus = held.dual
    assert not replace(held, gap=0.5 * held.gap - 1e-6 * held.effort).check()
    bigger = lam.copy()
    bigger[:3] *= 50.0
    assert not replace(held, dual=(bigger, nu_plus, nu_minus)).check()  # a far weaker bound
    outside = lam.copy()
    outside[1] = 10 * abs(lam).max()  # tangential part beyond μ times the normal one
    assert not replace(held, dual=(outside, nu_plus, nu_minus)).check()
    assert not replace(held, dual=(lam, nu_plus - 1.0, nu_minus)).check()  # ν < 0


def test_a_farkas_certificate_tampered_with_fails(jaw):
    r = ph.optimal_grip(jaw, ph.Load(mass=30.0, gravity=[0, -9.81, 0]), effort_limits=[50.0])
    assert r.status == "not_held" and r.check()
    lam, nu_plus, nu_minus = r.dual
    assert not replace(r, dual=(lam, 0 * nu_plus, 0 * nu_minus)).check()  # value ≥ 0
    assert not replace(r, dual=(-lam, nu_plus, nu_minus)).check()  # λ ∉ K*
    skew = lam.copy()
    skew[0] += 0.1 * np.abs(lam).max()
    assert not replace(r, dual=(skew, nu_plus, nu_minus)).check()  # Eᵀv ≠ 0


def test_a_motion_certificate_tampered_with_fails(jaw):
    load = ph.Load(mass=0.3, center_of_mass=[0, 0.01, 0], gravity=[0, 0, -9.81])
    r = ph.optimal_grip(jaw, load, [50.0])
    assert r.status == "outside_range" and r.check()
    assert not replace(r, motion=r.motion + np.array([0, 0, 0, 0, 1e-3, 0])).check()  # Gᵀu ≠ 0
    assert not replace(r, motion=-r.motion).check()  # uᵀw < 0


def test_capacity_certificates_tampered_with_fail(jaw):
    gravity = [[0, -9.81, 0], [9.81, 0, 0]]
    r = ph.load_capacity(jaw, ph.Load(mass=0.3, gravity=gravity), effort_limits=[50.0])
    assert r.status == "bounded" and r.check()
    lifted = r.capacities * [1.01, 1.0]  # a lower bound above what its grip holds
    assert not replace(r, capacities=lifted).check()
    lam, nu_plus, nu_minus = r.duals
    assert not replace(r, duals=(lam, 0.1 * nu_plus, 0.1 * nu_minus)).check()  # s_hi < s_lo
    assert not replace(r, duals=(-lam, nu_plus, nu_minus)).check()
    loose = replace(r, capacities=0.9 * r.capacities, grips=0.9 * r.grips)
    assert not loose.check()  # bounds 10 % apart are not closed


def test_an_unbounded_capacity_with_a_bad_recession_direction_fails():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    g = ph.Grasp.from_matrices([ph.Contact(p, -p, friction=0.8) for p in v])
    r = ph.load_capacity(g, [0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    assert r.status == "unbounded" and r.check()
    assert not replace(r, recession=-r.recession).check()  # outside the cones
    assert not replace(r, recession=r.recession + 0.01).check()  # not p_w1 + E dy


def example6_grasp() -> ph.Grasp:
    """Example 6 at 60° (tests/problems.py): 9 force components, rank G = 6, h = 1."""
    points, normals, J, _ = example6(60.0)
    contacts = [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals, strict=True)]
    return ph.Grasp.from_matrices(contacts, J=J)


def uncontrollable_internal_force(g: ph.Grasp) -> np.ndarray:
    """A unit n with G n = 0 and Eᵀn = 0: an internal force the hand cannot command."""
    null = np.linalg.svd(g.G)[2][np.linalg.matrix_rank(g.G) :].T  # N(G), from numpy
    n = null[:, 0] - g.E @ (g.E.T @ null[:, 0])
    if np.linalg.norm(n) < 1e-6:
        n = null[:, 1] - g.E @ (g.E.T @ null[:, 1])
    return n / np.linalg.norm(n)


def test_a_grip_stated_with_other_particular_forces_fails():
    # p' = p + n and p_w' = p_w + n, n an internal force outside R(E): G p' + w = 0 and
    # p' − p_w' ∈ R(E) still hold, but p' is not a force the hand produces (p_w' is not
    # −K Gᵀ δ); small enough to stay inside the cones
    g = example6_grasp()
    w = np.array([0.3, -0.2, 0.0, 0.0, 0.0, 0.0])
    r = ph.optimal_grip(g, w, effort_limits=[10.0])
    assert r.held and r.check()
    n = 1e-3 * uncontrollable_internal_force(g)
    forged = replace(
        r,
        particular_forces=r.particular_forces + n,
        contact_forces=tuple((r.p + n)[s] for s in g.slices),
    )
    check = forged.check()
    assert not check, check.message
    assert check.values["particular_residual"] > 1e-6


def test_a_farkas_certificate_or_capacity_with_other_particular_forces_fails():
    g = example6_grasp()
    w = np.array([30.0, -20.0, 0.0, 0.0, 0.0, 0.0])
    r = ph.optimal_grip(g, w, effort_limits=[1.0])
    assert r.status == "not_held" and r.check()
    n = uncontrollable_internal_force(g)
    assert not replace(r, particular_forces=r.particular_forces + n).check()
    cap = ph.load_capacity(g, w, effort_limits=[10.0])
    assert cap.status == "bounded" and cap.check(), cap.check().message
    assert not replace(cap, _loads=cap._loads + n).check()


@pytest.mark.parametrize("stiff", [1e6, 1e12])
def test_the_particular_forces_check_holds_with_a_badly_conditioned_stiffness(stiff):
    # three components `stiff` times stiffer than the rest: p_w is exact (its own test in
    # tests/test_loads.py), and the check must not fail it for K's conditioning; a forged
    # p_w still fails
    points, normals, J, _ = example6(60.0)
    contacts = [ph.Contact(c, n, friction=1.0) for c, n in zip(points, normals, strict=True)]
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(9, 9)))[0]
    K = np.diag(np.r_[stiff * np.ones(3), np.ones(6)])
    for k in (K, rotation @ K @ rotation.T):
        g = ph.Grasp.from_matrices(contacts, J=J, K=0.5 * (k + k.T))
        r = ph.optimal_grip(g, np.array([0.3, -0.2, 0.0, 0.0, 0.0, 0.0]), effort_limits=[10.0])
        assert r.held and r.check(), r.check().message
        n = 1e-3 * uncontrollable_internal_force(g)
        forged = replace(
            r,
            particular_forces=r.particular_forces + n,
            contact_forces=tuple((r.p + n)[s] for s in g.slices),
        )
        assert not forged.check()
