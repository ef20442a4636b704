"""A Jacobian column far below the others: the capacity as if the joint exerted no torque.

Scale one column J_j of the Allegro grasp's Jacobian to ε ‖J_j‖ with ε from 1e-12 to 1e-6.
Its effort limit |J_jᵀp| ≤ τmax_j can bind only for forces of ``‖p‖ ≥ τmax_j / (ε‖J_j‖)``
(above 1e6 N here), while the capacity's grips press a few tens of newtons; so the limit is
inactive, and the capacity is the one with J_j = 0 (the joint exerts no torque at all).
E does not change (h depends on R(NᵀJ), spanned without that joint). Each answer must also
certify itself on both sides (s_lo a held grip, s_hi a dual bound, checked from the
matrices), and the test checks that the joint's torque at the returned grips is far
inside its limit, the premise of the derivation.
"""

from __future__ import annotations

import numpy as np
import pytest

import prehensile as ph

#: Both capacities are certified to ``capacity_rtol`` (1e-6) of their upper bounds; the two
#: brackets must overlap, so they agree to twice that.
AGREE_RTOL = 2e-6


@pytest.fixture(scope="module")
def allegro():
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [ph.Contact(p, centre - p, friction=0.5, link=t) for t, p in tips.items()]
    g = hand.grasp(q, contacts)
    load = ph.Load(mass=0.2, center_of_mass=centre, gravity=ph.gravity_directions(6))
    return g, load, np.asarray(hand.effort_limits, dtype=float)


def _with_column(g: ph.Grasp, j: int, scale: float) -> ph.Grasp:
    J = g.J.copy()
    J[:, j] *= scale
    return ph.Grasp.from_matrices(g.contacts, g.G, J=J, object_origin=g.object_origin)


@pytest.mark.parametrize("eps", [1e-12, 1e-10, 1e-9, 1e-8, 1e-6])
def test_a_tiny_column_gives_the_capacity_of_a_joint_without_torque(allegro, eps):
    g, load, limits = allegro
    j = limits.size - 1
    zero = ph.load_capacity(_with_column(g, j, 0.0), load, limits)
    small_g = _with_column(g, j, eps)
    small = ph.load_capacity(small_g, load, limits)
    assert zero.check(), zero.check().message
    assert small.check(), small.check().message
    assert small.statuses == zero.statuses == ("bounded",) * len(zero.statuses)
    assert small_g.h == g.h
    # the premise: the tiny joint's torque at every returned grip is far inside its limit
    assert np.all(np.abs(zero.grips @ small_g.J[:, j]) < 1e-3 * limits[j])
    assert np.allclose(small.capacities, zero.capacities, rtol=AGREE_RTOL, atol=0)
    # the brackets overlap: each lower bound is below the other's upper bound
    assert np.all(small.capacities <= zero.upper_bounds * (1 + 1e-12))
    assert np.all(zero.capacities <= small.upper_bounds * (1 + 1e-12))
