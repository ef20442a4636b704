"""Gradients of the quality index on real hands: (a) contacts on the object, (b) the joints.

(a) the contacts move with the hand's J fixed: re-evaluated as
``Grasp.from_matrices(moved contacts, J=grasp.J)``. (b) the actuated DoF z move with the
contacts fixed in their links' frames: re-evaluated as ``hand.grasp(z ± h δ,
carry_contacts(hand, z, contacts).at(z ± h δ))`` (planar contacts carried here, in the
z = 0 plane, by the links' placements). Both against ``ph.quality_index`` of the rebuilt
grasp by central differences along a random direction δ, relative to ‖∇‖ ‖δ‖.
"""

import numpy as np
import pytest
from test_quality_gradient import FD_RTOL, STEP, TIGHT, directional_error, index, same_J

import prehensile as ph

#: Differentiable random grasps per hand, for (a) and for (b).
PER_HAND = {
    "star_gripper": 30,
    "underactuated_gripper": 30,
    "parallel_jaw": 30,
    "planar_three_finger": 30,
    "allegro_right": 60,
}
#: Random contact offsets from a fingertip link's origin (m), and normal tilt.
OFFSET, TILT = 0.01, 0.3
#: grasp_motion against central differences of the kinematics with step 1e-6: truncation
#: h² ‖third derivative‖ / 6 and rounding eps / h, both ≲ 1e-10 on these unit-sized hands.
KINEMATICS_ATOL = 1e-8


@pytest.fixture(scope="module")
def hands():
    return {name: ph.load_hand(name) for name in PER_HAND}


def random_hand_grasp(hand, rng):
    """A random configuration near the middle of the range, a contact per fingertip."""
    lo, hi = hand.lower, hand.upper
    z = 0.5 * (lo + hi) + 0.15 * (hi - lo) * rng.uniform(-1, 1, size=hand.nq)
    planar = hand.name == "planar_three_finger"
    tips = [hand.link_placement(z, t)[:3, 3] for t in hand.fingertips]
    points = [t + OFFSET * rng.normal(size=3) for t in tips]
    centre = np.mean(points, axis=0)
    contacts = []
    for tip, p in zip(hand.fingertips, points):
        normal = centre - p
        normal = normal / np.linalg.norm(normal) + TILT * rng.normal(size=3)
        model = "point_with_friction"
        if not planar:
            r = rng.random()
            model = "frictionless" if r < 0.1 else ("soft_finger" if r < 0.3 else model)
        if planar:
            p, normal = p[:2], normal[:2]
        contacts.append(
            ph.Contact(p, normal, friction=float(rng.uniform(0.4, 1.2)), model=model, link=tip,
                       torsional_friction=0.01)
        )  # fmt: skip
    origin = centre[:2] if planar else centre
    return z, contacts, origin


def carried(hand, z, contacts):
    """The contacts fixed in their links at z, as a function of the configuration."""
    if contacts[0].dim == 3:
        carry = ph.carry_contacts(hand, z, contacts)
        return lambda w: carry.at(w, check_limits=False)
    local = []
    for c in contacts:
        T = hand.link_placement(z, c.link)
        R, t = T[:3, :3], T[:3, 3]
        local.append((R.T @ (np.append(c.position, 0.0) - t), R.T @ np.append(c.normal, 0.0)))

    def at(w):
        out = []
        for c, (p, n) in zip(contacts, local):
            T = hand.link_placement(w, c.link, check_limits=False)
            out.append(
                ph.Contact((T[:3, :3] @ p + T[:3, 3])[:2], (T[:3, :3] @ n)[:2],
                           friction=c.friction, model=c.model, link=c.link)
            )  # fmt: skip
        return out

    return at


def differentiable_hand_grasps(hand, count, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        z, contacts, origin = random_hand_grasp(hand, rng)
        g = hand.grasp(z, contacts, object_origin=origin)
        grad = ph.quality_gradient(g, motion=ph.grasp_motion(g), settings=TIGHT)
        if grad.differentiable:
            out.append((g, grad, origin))
    return out, rng


@pytest.mark.parametrize("name", list(PER_HAND))
def test_object_centric_gradient_on_hands(hands, name):
    """(a): the contacts move on the object, J fixed."""
    cases, rng = differentiable_hand_grasps(hands[name], PER_HAND[name], 100)
    errors = [directional_error(grad, same_J, g, rng) for g, grad, _ in cases]
    assert max(errors) <= FD_RTOL, max(errors)


@pytest.mark.parametrize("name", list(PER_HAND))
def test_hand_centric_gradient_on_hands(hands, name):
    """(b): the actuated DoF move, the contacts ride with their links, the object is fixed."""
    hand = hands[name]
    cases, rng = differentiable_hand_grasps(hand, PER_HAND[name], 200)
    defective = 0
    for g, grad, origin in cases:
        at = carried(hand, g.q, g.contacts)
        dz = rng.normal(size=hand.nq)

        def f(w, at=at, origin=origin):
            return index(hand.grasp(w, at(w), object_origin=origin, check_limits=False))

        fd = (f(g.q + STEP * dz) - f(g.q - STEP * dz)) / (2 * STEP)
        exact = float(grad.parameters @ dz)
        scale = np.linalg.norm(grad.parameters) * np.linalg.norm(dz)
        assert abs(fd - exact) <= FD_RTOL * scale, (fd, exact)
        assert grad.parameter_names == hand.joint_names
        defective += g.is_defective
    if name == "star_gripper":
        assert defective == len(cases)  # one DoF: h = 1 < h0 = 3


def test_star_gripper_closing_is_a_scaling_so_the_index_does_not_change(hands):
    """Example 6: the one DoF slides the three fingers radially at one rate, so the contacts
    (carried) scale about the prism's axis: N(G), J and the cones are unchanged, and so is
    the index: d(1/V̄)/dz = 0."""
    hand = hands["star_gripper"]
    a = 1 / (2 * np.sqrt(3))
    tips = [(90, "finger_1_tip"), (210, "finger_2_tip"), (330, "finger_3_tip")]
    contacts = [
        ph.Contact([a * np.cos(np.radians(t)), a * np.sin(np.radians(t)), 0],
                   [-np.cos(np.radians(t)), -np.sin(np.radians(t)), 0], friction=1.0, link=link)
        for t, link in tips
    ]  # fmt: skip
    g = hand.grasp([0.8 - a], contacts)
    grad = ph.quality_gradient(g, motion=ph.grasp_motion(g), settings=TIGHT)
    assert grad.differentiable and g.is_defective
    assert abs(grad.parameters[0]) <= 1e-9 * grad.value


def test_grasp_motion_matches_differences_of_the_kinematics(hands):
    """d c/dz, d n/dz and dJ/dz of the Allegro hand against central differences of
    carry_contacts and hand.contact_jacobian (Pinocchio's Hessian read in the right order)."""
    hand = hands["allegro_right"]
    rng = np.random.default_rng(4)
    z, contacts, origin = random_hand_grasp(hand, rng)
    g = hand.grasp(z, contacts, object_origin=origin)
    motion = ph.grasp_motion(g)
    at = carried(hand, z, contacts)
    h = 1e-6
    for k in range(hand.nq):
        e = np.zeros(hand.nq)
        e[k] = h
        plus, minus = at(z + e), at(z - e)
        dc = np.array([(p.position - m.position) / (2 * h) for p, m in zip(plus, minus)])
        dn = np.array([(p.normal - m.normal) / (2 * h) for p, m in zip(plus, minus)])
        dJ = (hand.contact_jacobian(z + e, plus) - hand.contact_jacobian(z - e, minus)) / (2 * h)
        assert np.abs(motion.positions[k] - dc).max() <= 1e-8
        assert np.abs(motion.normals[k] - dn).max() <= 1e-8
        assert np.abs(motion.jacobian[k] - dJ).max() <= 1e-8


def test_grasp_motion_needs_a_hand():
    contacts = [ph.Contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], friction=0.5)]
    with pytest.raises(ph.InvalidInputError, match=r"Hand\.grasp"):
        ph.grasp_motion(ph.Grasp.from_matrices(contacts))
    with pytest.raises(ph.InvalidInputError, match="Grasp"):
        ph.grasp_motion(None)


@pytest.mark.parametrize("name", ["underactuated_gripper", "allegro_right"])
def test_grasp_motion_of_contacts_sharing_a_link_matches_differences(hands, name):
    """Three contacts per fingertip link (one of each model), on a coupled hand (S is 4 x 2)
    and on the Allegro hand: each link's Hessian is read once and serves all three contacts.
    d c/dz, d n/dz and dJ/dz against central differences of carry_contacts and
    hand.contact_jacobian."""
    hand = hands[name]
    rng = np.random.default_rng(12)
    lo, hi = hand.lower, hand.upper
    z = 0.5 * (lo + hi) + 0.15 * (hi - lo) * rng.uniform(-1, 1, size=hand.nq)
    contacts = []
    for tip in hand.fingertips:
        origin = hand.link_placement(z, tip)[:3, 3]
        for model in ("point_with_friction", "frictionless", "soft_finger"):
            normal = rng.normal(size=3)
            contacts.append(
                ph.Contact(origin + OFFSET * rng.normal(size=3), normal / np.linalg.norm(normal),
                           friction=0.8, model=model, link=tip, torsional_friction=0.01)
            )  # fmt: skip
    g = hand.grasp(z, contacts)
    motion = ph.grasp_motion(g)
    assert motion.jacobian.shape == (hand.nq, g.m, hand.nq)
    at = carried(hand, z, contacts)
    h = 1e-6
    for k in range(hand.nq):
        e = np.zeros(hand.nq)
        e[k] = h
        plus, minus = at(z + e), at(z - e)
        dc = np.array([(p.position - m.position) / (2 * h) for p, m in zip(plus, minus)])
        dn = np.array([(p.normal - m.normal) / (2 * h) for p, m in zip(plus, minus)])
        dJ = (hand.contact_jacobian(z + e, plus) - hand.contact_jacobian(z - e, minus)) / (2 * h)
        assert np.abs(motion.positions[k] - dc).max() <= KINEMATICS_ATOL
        assert np.abs(motion.normals[k] - dn).max() <= KINEMATICS_ATOL
        assert np.abs(motion.jacobian[k] - dJ).max() <= KINEMATICS_ATOL
