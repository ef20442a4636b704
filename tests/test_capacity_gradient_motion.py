"""The capacity's gradient along a motion of the grasp, against independent re-evaluations.

Hand grasps: the motion is the hand's joints with the contacts fixed in their links' frames
(``ph.grasp_motion``); every finite difference moves q, carries the contacts there
(``ph.carry_contacts``), rebuilds the grasp with ``hand.grasp`` (G, J and K recomputed at
the new q) and calls ``ph.load_capacity`` with its bounds closed to 1e-10. Grasps without a
hand: a random :class:`~prehensile.GraspMotion` of the contacts and of J, the grasp rebuilt
with ``Grasp.from_matrices`` at the moved contacts and J (so the default stiffness's
K = (I + J Jᵀ)⁻¹ moves with J), or with its K held when the gradient is told the stiffness
is that constant matrix. Directional derivatives must match Richardson-extrapolated central
differences to 1e-6 of ‖g‖‖δ‖ (the conventions of tests/test_capacity_gradient.py).

Closed form (derived here): the parallel jaw's soft pads at (∓a, 0, 0) with normals ±x hold
a mass m whose centre is ℓ off the pads' axis along y, gravity −z. Equilibrium splits the
weight s m g evenly between the pads (moments about y), takes the torsion m_1 − m_2 = ℓ s m g
about x from the pads' twisting moments (m_1 = −m_2 at the optimum, by symmetry and the
cones' strict convexity), and the one DoF pushes both pads, τ = 2 f_n ≤ τmax. Each pad's
cone f_n − f_min ≥ ‖(f_t/μ, m_n/μ_t)‖ binds:

    s*(ℓ) = (τmax − 2 f_min) / (m g √(1/μ² + ℓ²/μ_t²)),
    ds*/dℓ = −s* (ℓ/μ_t²) / (1/μ² + ℓ²/μ_t²),

and ds*/dq = 0 (the jaws' travel changes a, which enters nothing above).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_capacity_gradient import TIGHT, capacity, central, unit

import prehensile as ph
from prehensile import capacity_gradient

F_MIN = ph.GripSettings().min_normal_force
#: Central differences' step along a unit random motion, and the agreement asked.
STEP = 1e-3
RTOL = 1e-6
#: Along a hand's joints: the step per hand (m for the prismatic jaws and fingers, whose
#: contacts' lever arms change fast; rad for the Allegro), the re-evaluations' certified
#: bounds must agree to HAND_REFERENCE_RTOL (the jaws' soft pads close them to about 1e-9;
#: s_lo itself, the interior point, is far more accurate than that gap), and the two
#: quotients (h, 2h) to HAND_KINK_RTOL (their O(h²) curvature term; Richardson removes it,
#: and a stencil across a kink fails the agreement asked instead of passing it).
HAND_STEPS = {"parallel_jaw": 1e-4, "star_gripper": 1e-4, "allegro_right": 2e-4}
HAND_REFERENCE_RTOL = 1e-8
HAND_KINK_RTOL = 1e-3
#: A gradient below this fraction of s* (per unit of θ) is compared absolutely, at that size.
ZERO_FLOOR = 1e-3
#: The closed forms hold to rounding (the gradient's optimum is made exact).
CLOSED_RTOL = 1e-9
#: The derivative of K along J must matter: held constant, the gradient of some defective
#: grasp differs from the default model's by more than this fraction.
K_TERM_MIN = 1e-3
MASS, GRAVITY = 0.3, 9.81


def relative_error(g: float, fd: float, scale: float) -> float:
    """|g − fd| / scale, asserted below RTOL (NaN for a stencil that crossed a kink)."""
    if np.isnan(fd):
        return np.nan
    err = abs(g - fd) / max(scale, 1e-300)
    assert err <= RTOL, f"gradient {g:.12g}, differences {fd:.12g}"
    return err


# ------------------------------------------------------------------ hand grasps


@pytest.fixture(scope="module")
def hands():
    return {n: ph.load_hand(n) for n in ("parallel_jaw", "star_gripper", "allegro_right")}


def jaw_grasp(hand, rng):
    q = float(rng.uniform(0.03, 0.08))
    x = 0.1 - q  # the jaws' faces at ∓x
    contacts = [
        ph.Contact([s * x, *rng.uniform(-0.005, 0.005, 2)], [-s, 0, 0] + 0.05 * rng.normal(size=3),
                   friction=float(rng.uniform(0.3, 0.9)), model="soft_finger",
                   torsional_friction=float(rng.uniform(0.005, 0.02)), link=link)
        for s, link in ((-1, "left_jaw"), (1, "right_jaw"))
    ]  # fmt: skip
    return hand.grasp([q], contacts), np.r_[rng.normal(size=3), 0.01 * rng.normal(size=3)]


def star_grasp(hand, rng):
    q = float(rng.uniform(0.2, 0.5))
    contacts = []
    for tip in hand.fingertips:
        p = hand.link_placement([q], tip)[:3, 3]
        inward = -p / np.linalg.norm(p)
        p = p + np.array([0.0, 0.0, rng.uniform(-0.05, 0.05)])
        contacts.append(
            ph.Contact(p, inward + 0.2 * rng.normal(size=3),
                       friction=float(rng.uniform(0.6, 1.2)), link=tip)
        )  # fmt: skip
    load = np.r_[rng.normal(size=3), 0.05 * rng.normal(size=3)]
    return hand.grasp([q], contacts), load


def allegro_grasp(hand, rng):
    """The four fingertips, half the time each finger's second link too.

    Eight point contacts have 24 force components but the 16 DoF move at most 16 of them
    (rank J ≤ 16 < m − 6): the grasp is defective, F_hc ⊊ N(G), and K's motion with J
    matters.
    """
    q = hand.neutral() + rng.uniform(-0.05, 0.05, size=hand.nq)
    links = list(hand.fingertips)
    if rng.random() < 0.5:
        links += ["link_1.0", "link_5.0", "link_9.0", "link_13.0"]
    points = {t: hand.link_placement(q, t)[:3, 3] for t in links}
    centre = np.mean([points[t] for t in hand.fingertips], axis=0)
    contacts = [
        ph.Contact(p, centre - p + 0.003 * rng.normal(size=3),
                   friction=float(rng.uniform(0.4, 0.9)), link=t)
        for t, p in points.items()
    ]  # fmt: skip
    return hand.grasp(q, contacts, check_limits=False), 0.3 * rng.normal(size=6)


def hand_capacity(grasp, load, limits) -> float:
    """s_lo re-evaluated, NaN unless its certified bounds agree to HAND_REFERENCE_RTOL."""
    r = ph.load_capacity(grasp, load, limits, settings=TIGHT)
    lo, hi = float(r.capacities[0]), float(r.upper_bounds[0])
    certified = r.status in ("bounded", "undecided") and hi - lo <= HAND_REFERENCE_RTOL * hi
    return lo if certified else np.nan


def hand_central(f, h: float) -> float:
    """Richardson's (4 d_h − d_2h)/3, NaN when d_h and d_2h differ by over HAND_KINK_RTOL."""
    d1 = (f(h) - f(-h)) / (2 * h)
    d2 = (f(2 * h) - f(-2 * h)) / (4 * h)
    if not abs(d1 - d2) <= HAND_KINK_RTOL * max(abs(d1), abs(d2), 1e-300):
        return np.nan
    return (4 * d1 - d2) / 3


def check_along_joints(grasp, load, rng) -> tuple[float, bool]:
    """ds*/dq·δ vs central differences of re-built grasps; (error, defective)."""
    hand = grasp.hand
    limits = np.asarray(hand.effort_limits, dtype=float)
    grad = capacity_gradient(grasp, load, limits, motion=ph.grasp_motion(grasp))
    assert grad.differentiable, grad.reason
    assert grad.parameter_names == tuple(hand.joint_names)
    carried = ph.carry_contacts(hand, grasp.q, grasp.contacts, check_limits=False)
    dq = unit(rng.normal(size=hand.nq))

    def f(e):
        q = grasp.q + e * dq
        moved = hand.grasp(q, carried.at(q, check_limits=False), check_limits=False)
        return hand_capacity(moved, load, limits)

    fd = hand_central(f, HAND_STEPS[hand.name])
    scale = max(float(np.linalg.norm(grad.parameters)), ZERO_FLOOR * grad.capacity)
    return relative_error(float(grad.parameters @ dq), fd, scale), grasp.h < grasp.h0


def test_gradient_along_the_joints_matches_reclosed_differences(hands, rng):
    builders = [  # (hand, builder, wanted, tries)
        ("parallel_jaw", jaw_grasp, 35, 150),
        ("star_gripper", star_grasp, 30, 120),
        ("allegro_right", allegro_grasp, 45, 120),
    ]
    results = []
    for name, make, want, tries in builders:
        found = 0
        for _ in range(tries):
            g, load = make(hands[name], rng)
            if not capacity_gradient(g, load, hands[name].effort_limits).differentiable:
                continue
            results.append((name, *check_along_joints(g, load, rng)))
            found += 1
            if found == want:
                break
    verified = [r for r in results if not np.isnan(r[1])]
    by_hand = {n: sum(1 for r in verified if r[0] == n) for n, *_ in builders}
    defective = sum(1 for r in verified if r[2] and r[0] == "allegro_right")
    worst = max(r[1] for r in verified)
    print(
        f"verified {len(verified)}/{len(results)}", by_hand, "defective Allegro", defective, worst
    )
    assert len(verified) >= 100 and min(by_hand.values()) >= 25, by_hand
    assert defective >= 10  # J, G and K all moving with q
    assert worst <= RTOL


# ------------------------------------------------------------------ random motions of J


def random_grasp(rng):
    """4–5 contacts on the unit sphere, point or soft, and a J of m − 8 or m − 7 DoF.

    Defective: rank J < m − 6 = dim N(G) leaves N(G) ∩ N(Jᵀ) ≠ {0}. The first DoF pushes
    every contact along its normal (a closing DoF, so that the hand can squeeze), the others
    are random.
    """
    n = int(rng.integers(4, 6))
    contacts = []
    for _ in range(n):
        pos = unit(rng.normal(size=3))
        contacts.append(
            ph.Contact(pos, -pos + 0.2 * rng.normal(size=3), friction=float(rng.uniform(0.4, 1)),
                       model="soft_finger" if rng.random() < 0.35 else "point_with_friction",
                       torsional_friction=float(rng.uniform(0.05, 0.2)))
        )  # fmt: skip
    m = sum(c.n_components for c in contacts)
    closing = np.concatenate([np.r_[c.normal, [0.0] * (c.n_components - 3)] for c in contacts])
    J = np.column_stack([closing, rng.normal(size=(m, int(rng.integers(m - 9, m - 7))))])
    return ph.Grasp.from_matrices(contacts, J=J)


def random_motion(grasp, rng):
    """A unit random motion: the points, the normals (tangentially) and J."""
    n = len(grasp.contacts)
    normals = np.array([c.normal for c in grasp.contacts])
    dn = rng.normal(size=(1, n, 3))
    dn -= np.sum(dn * normals, axis=2)[..., None] * normals
    parts = [rng.normal(size=(1, n, 3)), dn, rng.normal(size=(1, *grasp.J.shape))]
    size = np.sqrt(sum(float((x**2).sum()) for x in parts))
    return ph.GraspMotion.from_arrays(*(x / size for x in parts))


def moved(grasp, motion, e, K=None):
    contacts = [
        ph.Contact(c.position + e * motion.positions[0, i], c.normal + e * motion.normals[0, i],
                   friction=c.friction, model=c.model, torsional_friction=c.torsional_friction)
        for i, c in enumerate(grasp.contacts)
    ]  # fmt: skip
    return ph.Grasp.from_matrices(contacts, J=grasp.J + e * motion.jacobian[0], K=K)


def test_default_stiffness_moves_with_J_on_defective_grasps():
    rng = np.random.default_rng(21)
    errors, k_terms = [], []
    for _ in range(150):
        g = random_grasp(rng)
        limits = rng.uniform(20.0, 60.0, size=g.J.shape[1])
        load = rng.normal(size=6) * rng.uniform(0.2, 2.0)
        motion = random_motion(g, rng)
        grad = capacity_gradient(g, load, limits, motion=motion)
        if not grad.differentiable:
            continue
        assert g.h < g.h0
        held = capacity_gradient(g, load, limits, motion=motion, stiffness=g.K)
        assert held.differentiable, held.reason
        for gr, K in ((grad, None), (held, g.K)):

            def f(e, g=g, motion=motion, K=K, load=load, limits=limits):
                return capacity(moved(g, motion, e, K), load, limits)

            fd = central(f, STEP)
            scale = max(
                float(np.linalg.norm(gr.positions)) + float(np.linalg.norm(gr.jacobian)),
                ZERO_FLOOR * gr.capacity,
            )
            err = relative_error(float(gr.parameters[0]), fd, scale)
            if not np.isnan(err):
                errors.append(err)
        k_terms.append(abs(grad.parameters[0] - held.parameters[0]) / max(grad.capacity, 1e-300))
        if len(errors) >= 70:
            break
    print(f"{len(errors)} verified, worst {max(errors):.2g}, K term up to {max(k_terms):.2g}")
    assert len(errors) >= 60
    assert max(k_terms) > K_TERM_MIN  # the test would see K's derivative missing


def test_an_anisotropic_stiffness_moves_with_the_normals_and_J():
    """K = (Ks⁻¹(n) + J Kq⁻¹ Jᵀ)⁻¹ of a stiffness model with k_n ≠ k_t and joint springs ≠ 1:
    re-built with the same model at the moved contacts and J (K recomputed)."""
    rng = np.random.default_rng(8)
    model = ph.Stiffness(normal=3.0, tangential=0.5, torsional=2.0, joint=1.7)
    errors = []
    for _ in range(60):
        g0 = random_grasp(rng)
        g = ph.Grasp.from_matrices(g0.contacts, J=g0.J, K=model)
        limits = rng.uniform(20.0, 60.0, size=g.J.shape[1])
        load = rng.normal(size=6) * rng.uniform(0.2, 2.0)
        motion = random_motion(g, rng)
        grad = capacity_gradient(g, load, limits, motion=motion, stiffness=model)
        if not grad.differentiable:
            continue

        def f(e, g=g, motion=motion, load=load, limits=limits):
            return capacity(moved(g, motion, e, model), load, limits)

        scale = max(
            float(np.linalg.norm(grad.positions)) + float(np.linalg.norm(grad.jacobian)),
            ZERO_FLOOR * grad.capacity,
        )
        err = relative_error(float(grad.parameters[0]), central(f, STEP), scale)
        if not np.isnan(err):
            errors.append(err)
        if len(errors) >= 15:
            break
    assert len(errors) >= 12, len(errors)


def test_jacobian_gradient_is_the_motion_of_J_alone():
    """``jacobian`` contracts with any dJ: a motion of J alone gives ⟨∂s*/∂J, dJ⟩."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        g = random_grasp(rng)
        limits = rng.uniform(20.0, 60.0, size=g.J.shape[1])
        load = rng.normal(size=6)
        dJ = rng.normal(size=(2, *g.J.shape))
        n = len(g.contacts)
        motion = ph.GraspMotion.from_arrays(np.zeros((2, n, 3)), np.zeros((2, n, 3)), dJ)
        grad = capacity_gradient(g, load, limits, motion=motion)
        if grad.differentiable:
            np.testing.assert_allclose(
                grad.parameters, np.einsum("mq,kmq->k", grad.jacobian, dJ), rtol=1e-12
            )
            return
    pytest.fail("no differentiable grasp among 40")


# ------------------------------------------------------------------ closed form


@pytest.mark.parametrize("offset", [0.0, 0.004, -0.01, 0.02])
def test_parallel_jaw_pads_moved_against_the_centre_of_mass(hands, offset):
    hand = hands["parallel_jaw"]
    tau = 50.0
    pads = ((-1, "left_jaw", 0.6, 0.008), (1, "right_jaw", 0.7, 0.010))  # (side, link, μ, μ_t)
    contacts = [
        ph.Contact([s * 0.03, 0, 0], [-s, 0, 0], friction=mu, model="soft_finger",
                   torsional_friction=mu_t, link=link)
        for s, link, mu, mu_t in pads
    ]  # fmt: skip
    g = hand.grasp([0.07], contacts)
    load = ph.Load(mass=MASS, center_of_mass=[0.0, offset, 0.0], gravity=[0, 0, -GRAVITY])
    # the left pad binds (smaller μ and μ_t: the larger root); the right one keeps a margin
    _, _, mu, mu_t = pads[0]
    root = np.sqrt(1 / mu**2 + offset**2 / mu_t**2)
    s_star = (tau - 2 * F_MIN) / (MASS * GRAVITY * root)
    ds_dl = -s_star * (offset / mu_t**2) / root**2
    # both pads slid along +y by δ: the centre is ℓ − δ off their axis
    slide = ph.GraspMotion.from_arrays(np.array([[[0, 1.0, 0], [0, 1.0, 0]]]), np.zeros((1, 2, 3)))
    grad = capacity_gradient(g, load, [tau], motion=slide)
    assert grad.differentiable, grad.reason
    assert grad.capacity == pytest.approx(s_star, rel=CLOSED_RTOL)
    assert grad.parameters[0] == pytest.approx(-ds_dl, rel=CLOSED_RTOL, abs=CLOSED_RTOL * s_star)
    joints = capacity_gradient(g, load, [tau], motion=ph.grasp_motion(g))
    assert joints.differentiable, joints.reason
    assert joints.parameters[0] == pytest.approx(0.0, abs=CLOSED_RTOL * s_star)
    # J scaled by 1 + ε: τ = (1 + ε) 2 f_n, so s* = (τmax/(1 + ε) − 2 f_min)/(m g √…) and
    # ds*/dε = −τmax/(m g √…) (R(J), hence F_hc, unchanged; K moves but matters not)
    scaled = ph.GraspMotion.from_arrays(np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), g.J[None])
    along_J = capacity_gradient(g, load, [tau], motion=scaled)
    assert along_J.parameters[0] == pytest.approx(-tau / (MASS * GRAVITY * root), rel=CLOSED_RTOL)


# ------------------------------------------------------------------ not differentiable, bad input


def test_a_motion_that_makes_a_passive_force_controllable_is_reported():
    """A DoF no contact moves (a zero column of J) that the motion sets moving: F_hc gains
    a dimension at once, so the capacity jumps and has no derivative along it."""
    rng = np.random.default_rng(3)
    for _ in range(60):
        g0 = random_grasp(rng)
        J = np.hstack([g0.J, np.zeros((g0.m, 1))])
        g = ph.Grasp.from_matrices(g0.contacts, J=J)
        limits = rng.uniform(20.0, 60.0, size=J.shape[1])
        load = rng.normal(size=6)
        if g.h == g.h0 or not capacity_gradient(g, load, limits).differentiable:
            continue
        dJ = np.zeros((1, *J.shape))
        dJ[0, :, -1] = rng.normal(size=g.m)
        n = len(g.contacts)
        motion = ph.GraspMotion.from_arrays(np.zeros((1, n, 3)), np.zeros((1, n, 3)), dJ)
        grad = capacity_gradient(g, load, limits, motion=motion)
        assert not grad.differentiable and grad.reason == "controllable_dimension"
        assert grad.parameters is None and grad.effort_limits is not None
        # the jump: a column of size 1e-6 adds a controllable internal force and raises the
        # capacity by far more than 1e-6 times any slope
        nudged = ph.Grasp.from_matrices(g.contacts, J=J + 1e-6 * dJ[0])
        assert nudged.h == g.h + 1
        s0 = ph.load_capacity(g, load, limits).capacity
        s1 = ph.load_capacity(nudged, load, limits).capacity
        assert s1 - s0 > 1e-3 * s0
        return
    pytest.fail("no defective differentiable grasp among 60")


def test_bad_motions_and_stiffnesses_are_refused(hands):
    hand = hands["parallel_jaw"]
    g, load = jaw_grasp(hand, np.random.default_rng(2))
    with pytest.raises(ph.InvalidInputError, match="motion must be a GraspMotion"):
        capacity_gradient(g, load, [50.0], motion="q")
    wrong = ph.GraspMotion.from_arrays(np.zeros((1, 3, 3)), np.zeros((1, 3, 3)))
    with pytest.raises(ph.InvalidInputError, match=r"motion\.positions"):
        capacity_gradient(g, load, [50.0], motion=wrong)
    bad_J = ph.GraspMotion.from_arrays(
        np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), np.zeros((1, 3, 1))
    )
    with pytest.raises(ph.InvalidInputError, match=r"motion\.jacobian"):
        capacity_gradient(g, load, [50.0], motion=bad_J)
    with pytest.raises(ph.InvalidInputError, match="stiffness"):
        capacity_gradient(g, load, [50.0], motion=ph.grasp_motion(g), stiffness=2 * g.K)
    with pytest.raises(ph.InvalidInputError, match="stiffness"):
        capacity_gradient(g, load, [50.0], stiffness=ph.Stiffness(normal=3.0))
