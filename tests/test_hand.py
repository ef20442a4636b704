"""Hands on Pinocchio: the contact Jacobian, the coupling, the grasp and every bad input.

Oracles: yourdfpy's own forward kinematics (not Pinocchio) differentiated numerically for J
and the coupling, the paper's Example 6 in closed form, subspace dimensions derived by hand.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import problems
import pytest
import yourdfpy
from scipy.spatial.transform import Rotation

import prehensile as ph
from prehensile.errors import (
    ConfigurationError,
    ContactError,
    HandNotFoundError,
    InvalidInputError,
    NameNotFoundError,
    URDFError,
)

DATA = Path(__file__).parent / "data"
LEADER_LATER = DATA / "mimic_leader_later.urdf"

#: Central-difference step (rad or m) and the agreement asked of J against it.
FD_STEP = 1e-6
FD_TOL = 1e-7

HANDS_3D = [
    "star_gripper",
    "parallel_jaw",
    "planar_three_finger",
    "underactuated_gripper",
    "allegro_right",
    "allegro_left",
    "panda_hand",
    str(LEADER_LATER),
]


class _Cache(dict[Any, Any]):
    """Loads each key once, on first use."""

    def __init__(self, load: Callable[[Any], Any]) -> None:
        super().__init__()
        self._load = load

    def __missing__(self, key: Any) -> Any:
        self[key] = value = self._load(key)
        return value


@pytest.fixture(scope="module")
def hands() -> _Cache:
    return _Cache(ph.load_hand)


@pytest.fixture(scope="module")
def urdfs() -> _Cache:
    return _Cache(
        lambda path: yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    )


# ------------------------------------------------------------------ the yourdfpy oracle


def oracle_transforms(
    urdf: yourdfpy.URDF, hand: ph.Hand, full: dict[str, float], links: list[str]
) -> dict[str, np.ndarray]:
    """World placements of links by yourdfpy, given values of yourdfpy's actuated joints.

    Joints yourdfpy actuates but the hand lacks (the Panda's arm) stay at 0, which is where
    a hand rooted at a link of the arm is cut off; yourdfpy applies the mimics itself.
    """
    urdf.update_cfg({name: full.get(name, 0.0) for name in urdf.actuated_joint_names})
    root = hand.model.frames[1].name  # the hand's root link
    T_root = urdf.get_transform(root, urdf.base_link)
    to_world = hand.base @ np.linalg.inv(T_root)
    return {link: to_world @ urdf.get_transform(link, urdf.base_link) for link in links}


def actuated_values(hand: ph.Hand, z: np.ndarray) -> dict[str, float]:
    return dict(zip(hand.joint_names, z, strict=True))


def random_q(hand: ph.Hand, rng: np.random.Generator) -> np.ndarray:
    lo = np.where(np.isfinite(hand.lower), hand.lower, -math.pi)
    hi = np.where(np.isfinite(hand.upper), hand.upper, math.pi)
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, size=hand.nq)


def contacts_near_links(
    hand: ph.Hand, q: np.ndarray, rng: np.random.Generator, planar: bool = False
) -> list[ph.Contact]:
    """One contact per model on every fingertip, a few mm off the link origin."""
    T = hand.link_placements(q, hand.fingertips)
    models = ["point_with_friction", "frictionless"] if planar else list(ph.CONTACT_MODELS)
    out = []
    for i, link in enumerate(hand.fingertips):
        p = T[link][:3, 3] + rng.normal(scale=0.005, size=3)
        n = rng.normal(size=3)
        if planar:
            p, n = p[:2], n[:2]
        model = models[i % len(models)]
        out.append(ph.Contact(p, n, friction=0.7, model=model, link=link, torsional_friction=0.01))
    return out


def oracle_jacobian(
    urdf: yourdfpy.URDF,
    hand: ph.Hand,
    z: np.ndarray,
    contacts: list[ph.Contact],
    full_values: Callable[[np.ndarray], dict[str, float]] | None = None,
) -> np.ndarray:
    """J by central differences of yourdfpy contact-point positions (and rotations)."""
    values = full_values or (lambda zz: actuated_values(hand, zz))
    links = sorted({c.link for c in contacts})
    T0 = oracle_transforms(urdf, hand, values(z), links)
    planar = contacts[0].dim == 2
    cols = []
    for i in range(len(z)):
        dz = np.zeros(len(z))
        dz[i] = FD_STEP
        Tp = oracle_transforms(urdf, hand, values(z + dz), links)
        Tm = oracle_transforms(urdf, hand, values(z - dz), links)
        col = []
        for c in contacts:
            c3 = np.append(c.position, 0.0) if planar else c.position
            local = np.linalg.solve(T0[c.link], np.append(c3, 1.0))
            v = ((Tp[c.link] - Tm[c.link]) @ local)[:3] / (2 * FD_STEP)
            w = Rotation.from_matrix(Tp[c.link][:3, :3] @ Tm[c.link][:3, :3].T).as_rotvec() / (
                2 * FD_STEP
            )
            n = c.normal
            if c.model == "frictionless":
                col.append([n @ v[: c.dim]])
            elif c.model == "soft_finger":
                col.append(np.append(v, n @ w))
            else:
                col.append(v[: c.dim])
        cols.append(np.concatenate(col))
    return np.column_stack(cols)


# ------------------------------------------------------------------ J against yourdfpy


@pytest.mark.parametrize("name", HANDS_3D)
def test_jacobian_matches_yourdfpy_finite_differences(hands, urdfs, rng, name) -> None:
    hand = hands[name]
    urdf = urdfs[hand.urdf_path]
    q = random_q(hand, rng)
    contacts = contacts_near_links(hand, q, rng)
    J = hand.contact_jacobian(q, contacts)
    assert J.shape == (sum(c.n_components for c in contacts), hand.nq)
    np.testing.assert_allclose(J, oracle_jacobian(urdf, hand, q, contacts), atol=FD_TOL)
    # The link placements agree with yourdfpy too.
    T = hand.link_placements(q, hand.fingertips)
    T_oracle = oracle_transforms(urdf, hand, actuated_values(hand, q), list(hand.fingertips))
    for link in hand.fingertips:
        np.testing.assert_allclose(T[link], T_oracle[link], atol=1e-12)


def test_a_contact_set_seen_before_takes_its_new_points_and_dimensions(hands, urdfs, rng) -> None:
    """The per-contact-set layout kept by the hand (links, models) never reuses old points."""
    hand = hands["underactuated_gripper"]
    urdf = urdfs[hand.urdf_path]
    for _ in range(3):  # the same links and models, new q and points each time
        q = random_q(hand, rng)
        contacts = contacts_near_links(hand, q, rng)
        np.testing.assert_allclose(
            hand.contact_jacobian(q, contacts),
            oracle_jacobian(urdf, hand, q, contacts),
            atol=FD_TOL,
        )
    # The same links as planar contacts, then one of them 3-D: the dimensions are checked anew.
    q = random_q(hand, rng)
    planar = contacts_near_links(hand, q, rng, planar=True)
    np.testing.assert_allclose(
        hand.contact_jacobian(q, planar), oracle_jacobian(urdf, hand, q, planar), atol=FD_TOL
    )
    # The same links and models in 3-D, then planar again: each dimension its own rows.
    spatial = [
        ph.Contact([*c.position, 0.0], [*c.normal, 0.0], model=c.model, link=c.link) for c in planar
    ]
    for cs in (spatial, planar):
        J = hand.grasp(q, cs).J
        np.testing.assert_allclose(J, oracle_jacobian(urdf, hand, q, cs), atol=FD_TOL)
    c0 = planar[0]
    lifted = ph.Contact([*c0.position, 0.0], [*c0.normal, 0.0], model=c0.model, link=c0.link)
    mixed = [lifted, *planar[1:]]
    with pytest.raises(ContactError, match="mix planar"):
        hand.grasp(q, mixed)


@pytest.mark.parametrize("name", HANDS_3D)
def test_hand_grasp_of_point_contacts_matches_independent_matrices(hands, urdfs, rng, name):
    """hand.grasp's one compiled call for 3-D point contacts (J, G, K, E at once), checked
    against yourdfpy finite differences (J), Eq. (7) written out (G), numpy's inverse of the
    default compliance J Jᵀ + I (K) and scipy's null space of G (E, when h = h0)."""
    from scipy.linalg import null_space

    hand = hands[name]
    for _ in range(3):
        q = random_q(hand, rng)
        T = hand.link_placements(q, hand.fingertips)
        contacts = [
            ph.Contact(T[link][:3, 3] + rng.normal(scale=0.005, size=3), rng.normal(size=3),
                       friction=0.7, link=link)
            for link in hand.fingertips
        ]  # fmt: skip
        g = hand.grasp(q, contacts)
        J_fd = oracle_jacobian(urdfs[hand.urdf_path], hand, np.asarray(q), contacts)
        np.testing.assert_allclose(g.J, J_fd, atol=FD_TOL)
        G = np.hstack(
            [np.vstack([np.eye(3), np.cross(c.position, np.eye(3)).T]) for c in contacts]
        )  # [I; S(c)]: column j of S(c) is c × e_j
        np.testing.assert_allclose(g.G, G, atol=1e-15)
        np.testing.assert_allclose(g.K, np.linalg.inv(g.J @ g.J.T + np.eye(g.m)), atol=1e-12)
        N = null_space(G)
        if g.h == g.h0:
            np.testing.assert_allclose(g.E @ g.E.T, N @ N.T, atol=1e-10)
        np.testing.assert_allclose(G @ g.E, 0.0, atol=1e-12)
        np.testing.assert_allclose(g.E.T @ g.E, np.eye(g.h), atol=1e-12)


def test_hand_grasp_sets_every_field_of_the_grasp_dataclass(hands, rng) -> None:
    """hand.grasp builds its Grasp without the dataclass __init__: the same object as with it."""
    import dataclasses

    hand = hands["underactuated_gripper"]
    q = random_q(hand, rng)
    g = hand.grasp(q, contacts_near_links(hand, q, rng))
    names = [f.name for f in dataclasses.fields(ph.Grasp)]
    assert set(names) <= set(vars(g))
    twin = ph.Grasp(**{name: getattr(g, name) for name in names})
    assert all(getattr(twin, name) is getattr(g, name) for name in names)
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.G = None  # type: ignore[misc]


@pytest.mark.parametrize("name", ["parallel_jaw", "planar_three_finger", "underactuated_gripper"])
def test_planar_jacobian_rows_are_the_in_plane_velocities(hands, urdfs, rng, name) -> None:
    hand = hands[name]
    q = random_q(hand, rng)
    contacts = contacts_near_links(hand, q, rng, planar=True)
    J = hand.contact_jacobian(q, contacts)
    oracle = oracle_jacobian(urdfs[hand.urdf_path], hand, q, contacts)
    np.testing.assert_allclose(J, oracle, atol=FD_TOL)


def test_jacobian_with_a_base_placement(urdfs, rng) -> None:
    base = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.1), np.array([0.4, -0.1, 0.25]))
    hand = ph.load_hand("underactuated_gripper", base=base)
    np.testing.assert_allclose(hand.base, base.homogeneous)
    q = random_q(hand, rng)
    contacts = contacts_near_links(hand, q, rng)
    J = hand.contact_jacobian(q, contacts)
    np.testing.assert_allclose(
        J, oracle_jacobian(urdfs[hand.urdf_path], hand, q, contacts), atol=FD_TOL
    )


def test_user_synergy_coupling_matches_yourdfpy(hands, urdfs, rng) -> None:
    plain = hands["allegro_right"]
    n = len(plain.full_joint_names)
    S = rng.normal(scale=0.3, size=(n, 2))
    offset = plain.neutral()  # the synergy moves about the mid-range posture
    hand = ph.load_hand("allegro_right", coupling=S, offset=offset)
    assert hand.nq == 2 and hand.joint_names == ("synergy_0", "synergy_1")
    z = np.array([0.1, -0.2])
    contacts = contacts_near_links(hand, z, rng)
    J = hand.contact_jacobian(z, contacts, check_limits=False)

    def full_values(zz: np.ndarray) -> dict[str, float]:
        return dict(zip(plain.full_joint_names, S @ zz + offset, strict=True))

    oracle = oracle_jacobian(urdfs[hand.urdf_path], hand, z, contacts, full_values)
    np.testing.assert_allclose(J, oracle, atol=FD_TOL)


# ------------------------------------------------------------------ coupling and limits


def test_mimic_leader_later_in_the_tree_loads_through_the_coupling(hands) -> None:
    hand = hands[str(LEADER_LATER)]
    # finger_a mimics finger_b and finger_a_distal mimics finger_b_distal: 3 actuated DoF.
    assert set(hand.joint_names) == {"wrist", "finger_b_joint", "finger_b_distal_joint"}
    assert hand.model.nq == 6 and hand.model.nv == 5  # the continuous wrist is (cos, sin)
    i = hand.joint_names.index("finger_b_joint")
    # finger_b in [0, 0.04] and finger_a = -finger_b + 0.02 in [-0.01, 0.05]: finger_b <= 0.03.
    assert hand.lower[i] == pytest.approx(0.0) and hand.upper[i] == pytest.approx(0.03)
    j = hand.joint_names.index("finger_b_distal_joint")
    # finger_a_distal = 0.5 finger_b_distal in [-0.4, 0.4]: finger_b_distal in [-0.8, 0.8].
    assert hand.lower[j] == pytest.approx(-0.8) and hand.upper[j] == pytest.approx(0.8)
    assert np.isinf(hand.lower[hand.joint_names.index("wrist")])


def test_mimic_chain_is_resolved() -> None:
    hand = ph.load_hand(DATA / "mimic_chain.urdf")
    assert hand.joint_names == ("j1",)
    z = 0.3
    q_full = dict(zip(hand.full_joint_names, hand.q_full([z]), strict=True))
    # q2 = 2 q1 + 0.1 and q3 = -q2 + 0.05, from the file's mimic tags.
    assert q_full["j1"] == pytest.approx(z)
    assert q_full["j2"] == pytest.approx(2 * z + 0.1)
    assert q_full["j3"] == pytest.approx(-(2 * z + 0.1) + 0.05)


def test_underactuated_limits_come_through_the_coupling(hands) -> None:
    hand = hands["underactuated_gripper"]
    assert hand.joint_names == ("left_proximal_joint", "right_proximal_joint")
    # proximal in [-0.2, 0.8] and distal = 0.6 proximal + 0.1 in [0, 0.5]: the distal range
    # binds at both ends, proximal in [-1/6, 2/3].
    np.testing.assert_allclose(hand.lower, [-1 / 6, -1 / 6], atol=1e-12)
    np.testing.assert_allclose(hand.upper, [2 / 3, 2 / 3], atol=1e-12)


@pytest.mark.parametrize("name", HANDS_3D)
def test_neutral_is_inside_the_limits(hands, name) -> None:
    hand = hands[name]
    q = hand.neutral()
    finite = np.isfinite(hand.lower) & np.isfinite(hand.upper)
    np.testing.assert_allclose(q[finite], 0.5 * (hand.lower[finite] + hand.upper[finite]))
    np.testing.assert_array_equal(q[~finite], 0.0)
    hand.check_configuration(q)  # no error


def test_star_gripper_fingertips_close_along_their_rays(hands) -> None:
    hand = hands["star_gripper"]
    for q in (0.0, 0.3, 0.75):
        T = hand.link_placements([q], hand.fingertips)
        for angle, link in zip((90, 210, 330), hand.fingertips, strict=True):
            a = math.radians(angle)
            # Fingertip surface at radius 0.8 - q on its ray, in the z = 0 plane.
            np.testing.assert_allclose(
                T[link][:3, 3], (0.8 - q) * np.array([math.cos(a), math.sin(a), 0]), atol=1e-12
            )


@pytest.mark.parametrize(
    "name",
    [
        "star_gripper",
        "parallel_jaw",
        "planar_three_finger",
        "underactuated_gripper",
        "panda_hand",
        "allegro_right",
    ],
)
def test_closing_direction_brings_the_fingertips_together(hands, name) -> None:
    hand = hands[name]
    q = hand.neutral()

    def spread(z: np.ndarray) -> float:
        p = np.array([T[:3, 3] for T in hand.link_placements(z, hand.fingertips).values()])
        return float(np.linalg.norm(p - p.mean(axis=0), axis=1).sum())

    step = 0.01 * hand.closing_direction
    assert spread(q + step) < spread(q)


# ------------------------------------------------------------------ grasps


def example6(theta_deg: float) -> tuple[list[ph.Contact], np.ndarray, float]:
    """Example 6 of the paper: contacts, normals and J for gripper angle θ."""
    points, normals, J, a = problems.example6(theta_deg)
    contacts = [
        ph.Contact(p, n, friction=1.0, link=f"finger_{i}_tip")
        for i, (p, n) in enumerate(zip(points, normals, strict=True), start=1)
    ]
    return contacts, J[:, 0], a


@pytest.mark.parametrize("theta", [20.0, 60.0, 100.0])
def test_example_6_star_gripper(theta) -> None:
    t = math.radians(theta)
    base = np.eye(4)
    base[:2, :2] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
    hand = ph.load_hand("star_gripper", base=base)  # the fingers rotated by θ
    contacts, J_paper, a = example6(theta)
    q = [0.8 - a]  # fingertips at distance a from the centre
    T = hand.link_placements(q, hand.fingertips)
    for c in contacts:
        np.testing.assert_allclose(T[c.link][:3, 3], c.position, atol=1e-12)
    g = hand.grasp(q, contacts)
    assert g.hand is hand and g.J is not None
    np.testing.assert_allclose(g.J[:, 0], J_paper, atol=1e-12)
    assert contacts[0].alpha == pytest.approx(math.sqrt(2) / 2)  # 45° cones, μ = 1
    assert (g.h0, g.h, g.rank_G) == (3, 1, 6)
    assert g.is_defective
    # Isotropic elasticity: E(θ) = J(θ) up to scale (paper text).
    cosine = abs(g.E[:, 0] @ J_paper) / np.linalg.norm(J_paper)
    assert cosine == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(g.G @ g.E, 0.0, atol=1e-12)


def test_parallel_jaw_with_three_contacts_is_defective(hands) -> None:
    hand = hands["parallel_jaw"]
    q = [0.06]  # inner faces at x = ∓0.04
    half = 0.1 - q[0]
    contacts = [
        ph.Contact([-half, 0.0], [1, 0], friction=0.5, link="left_jaw"),
        ph.Contact([half, 0.03], [-1, 0], friction=0.5, link="right_jaw"),
        ph.Contact([half, -0.03], [-1, 0], friction=0.5, link="right_jaw"),
    ]
    g = hand.grasp(q, contacts)
    # m = 6 planar force components, rank G = 3: h0 = 3; one joint, and its J is no rigid
    # motion of the object, so exactly one controllable internal force: h = 1.
    assert (g.d, g.m, g.rank_G, g.h0, g.h, g.rank_J) == (3, 6, 3, 3, 1, 1)
    assert g.is_defective
    assert g.J is not None
    # Left jaw closes along +x, the right one along -x, at unit rate.
    np.testing.assert_allclose(g.J[:, 0], [1, 0, -1, 0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(g.G @ g.E, 0.0, atol=1e-12)


def test_planar_three_finger_hand_is_not_defective(hands) -> None:
    hand = hands["planar_three_finger"]
    q = hand.neutral()
    T = hand.link_placements(q, hand.fingertips)
    tips = {link: T[link][:2, 3] for link in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [ph.Contact(p, centre - p, friction=0.5, link=link) for link, p in tips.items()]
    g = hand.grasp(q, contacts, object_origin=centre)
    # Six joints, six contact components, J of full rank (no finger is straight): R(KJ) is
    # all of R^6, so every internal force is controllable.
    assert g.rank_J == 6
    assert (g.h0, g.h) == (3, 3)
    assert not g.is_defective
    np.testing.assert_allclose(g.G @ g.E, 0.0, atol=1e-12)


@pytest.mark.parametrize("planar", [False, True])
def test_grasp_matrix_matches_the_math_core(hands, rng, planar) -> None:
    hand = hands["underactuated_gripper"]
    q = random_q(hand, rng)
    contacts = contacts_near_links(hand, q, rng, planar=planar) * 2
    origin = rng.normal(size=2 if planar else 3)
    g = hand.grasp(q, contacts, object_origin=origin, obj="box")
    np.testing.assert_allclose(g.G, ph.grasp_matrix(contacts, origin), atol=1e-15)
    np.testing.assert_allclose(g.object_origin, origin)
    assert g.obj == "box" and g.hand is hand
    np.testing.assert_array_equal(g.q, q)
    np.testing.assert_allclose(g.J, hand.contact_jacobian(q, contacts))


def test_point_contacts_take_the_fast_path_and_agree(hands, rng) -> None:
    hand = hands["allegro_right"]
    q = random_q(hand, rng)
    tips = hand.link_placements(q, hand.fingertips)
    contacts = [ph.Contact(T[:3, 3], -T[:3, 3], link=link) for link, T in tips.items()]
    g = hand.grasp(q, contacts, object_origin=[0.01, 0.02, 0.1])
    np.testing.assert_allclose(g.G, ph.grasp_matrix(contacts, [0.01, 0.02, 0.1]), atol=1e-15)
    np.testing.assert_allclose(g.G @ g.E, 0.0, atol=1e-12)
    # The same contacts as frictionless ones take the general path: rows nᵀJ_c.
    frictionless = [
        ph.Contact(c.position, c.normal, model="frictionless", link=c.link) for c in contacts
    ]
    J = hand.contact_jacobian(q, contacts)
    J1 = hand.contact_jacobian(q, frictionless)
    expected = np.array([c.normal @ J[3 * i : 3 * i + 3] for i, c in enumerate(contacts)])
    np.testing.assert_allclose(J1, expected, atol=1e-15)


# ------------------------------------------------------------------ bad input


def test_wrong_length_q(hands) -> None:
    hand = hands["planar_three_finger"]
    with pytest.raises(
        ConfigurationError, match=r"shape \(2,\).*6 actuated DoF.*finger_1_proximal"
    ):
        hand.check_configuration([0.1, 0.2])
    with pytest.raises(ConfigurationError, match="not a vector of numbers"):
        hand.check_configuration(["a"] * 6)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_q(hands, bad) -> None:
    hand = hands[str(LEADER_LATER)]  # the wrist has no limits: inf must still be refused
    q = hand.neutral()
    q[0] = bad
    with pytest.raises(ConfigurationError, match=rf'q\[0\] \("wrist"\) = {bad} is not finite'):
        hand.q_full(q)
    with pytest.raises(ConfigurationError, match="not finite"):
        hand.grasp(q, [ph.Contact([0, 0, 0], [1, 0, 0], link="finger_a_tip")], check_limits=False)


def test_out_of_limits_q_is_refused_unless_asked(hands) -> None:
    hand = hands["star_gripper"]
    contacts, _, _ = example6(60.0)
    with pytest.raises(
        ConfigurationError, match=r'"finger_1_joint"\) = 0.9 is outside its limits \[0, 0.75\]'
    ):
        hand.grasp([0.9], contacts)
    g = hand.grasp([0.9], contacts, check_limits=False)
    assert g.q is not None and g.q[0] == 0.9


def test_out_of_limits_through_a_mixed_coupling() -> None:
    # One synergy drives both jaws' joints: j_left = z, j_right = z + 0.05 (rows mix nothing)
    # and a second column mixes into the right jaw: its limit is checked on q_full.
    S = np.array([[1.0, 0.0], [1.0, 1.0]])
    hand = ph.load_hand("parallel_jaw", coupling=S)
    assert hand.joint_names == ("left_jaw_joint", "synergy_1")
    with pytest.raises(ConfigurationError, match=r'joint "right_jaw_joint" = 0.1 .*\[0, 0.09\]'):
        hand.check_configuration([0.05, 0.05])
    hand.check_configuration([0.05, 0.03])


def test_unknown_link(hands) -> None:
    hand = hands["star_gripper"]
    bad = ph.Contact([0, 0, 0], [1, 0, 0], link="finger_4_tip")
    with pytest.raises(
        NameNotFoundError, match=r'"finger_4_tip" is not a link .*star_gripper.*finger_1_tip'
    ):
        hand.grasp([0.3], [bad])
    with pytest.raises(NameNotFoundError, match='"None" is not a link'):
        hand.contact_jacobian([0.3], [ph.Contact([0, 0, 0], [1, 0, 0])])
    with pytest.raises(NameNotFoundError, match="palmm"):
        hand.link_placement([0.3], "palmm")
    with pytest.raises(NameNotFoundError, match='"tip_9"'):
        ph.load_hand("star_gripper", fingertips=["tip_9"])


def test_bad_contact_sets(hands) -> None:
    hand = hands["parallel_jaw"]
    with pytest.raises(ContactError, match="at least one contact"):
        hand.grasp([0.05], [])
    mixed = [
        ph.Contact([0, 0], [1, 0], link="left_jaw"),
        ph.Contact([0, 0, 0], [1, 0, 0], link="right_jaw"),
    ]
    with pytest.raises(ContactError, match="mix planar"):
        hand.grasp([0.05], mixed)


def test_unknown_hand_name() -> None:
    with pytest.raises(HandNotFoundError, match=r'"stra_gripper".*star_gripper') as info:
        ph.load_hand("stra_gripper")
    assert "allegro_right" in str(info.value)


def test_urdf_file_missing(tmp_path) -> None:
    missing = tmp_path / "nothing_here.urdf"
    with pytest.raises(URDFError, match=rf"{re.escape(str(missing))}: file not found"):
        ph.load_hand(missing)


BROKEN_URDFS = [
    ("broken_xml.urdf", r"broken_xml\.urdf: not well-formed XML: .*line 11"),
    (
        "missing_mesh.urdf",
        r'link "finger" \(line 9\): collision mesh "meshes/no_such_finger.stl" not found',
    ),
    (
        "mimic_unknown_joint.urdf",
        r'joint "finger_joint": <mimic joint="no_such_joint"> names a joint that is not',
    ),
    ("mimic_cycle.urdf", r"mimic joints form a cycle: j1 -> j2 -> j1"),
    ("unknown_link.urdf", r'joint "finger_joint" \(line 6\): child link "fingre" is not'),
    ("missing_limit.urdf", r'joint "finger_joint" \(line 6\) \(revolute\) has no <limit>'),
]


@pytest.mark.parametrize(("file", "pattern"), BROKEN_URDFS)
def test_broken_urdf_names_the_file_and_the_element(file, pattern) -> None:
    with pytest.raises(URDFError, match=pattern) as info:
        ph.load_hand(DATA / file)
    assert info.value.path == str(DATA / file)


def test_bad_coupling_and_base() -> None:
    with pytest.raises(InvalidInputError, match=r"coupling must be 3 x k .* got \(2, 1\)"):
        ph.load_hand("star_gripper", coupling=[[1.0], [1.0]])
    with pytest.raises(InvalidInputError, match="offset must be 3 finite numbers"):
        ph.load_hand("star_gripper", offset=[0.0, math.nan, 0.0])
    with pytest.raises(InvalidInputError, match="rigid placement"):
        ph.load_hand("star_gripper", base=np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="4 x 4"):
        ph.load_hand("star_gripper", base=np.eye(3))
    with pytest.raises(InvalidInputError, match='no admissible value of "left_jaw_joint"'):
        ph.load_hand("parallel_jaw", offset=[0.0, 0.2])  # right jaw pushed past its range


def test_one_joint_hand():
    # a single prismatic joint along x: the tip's point moves with velocity (q̇, 0, 0)
    hand = ph.load_hand(Path(__file__).parent / "data" / "one_joint.urdf")
    g = hand.grasp([0.2], [ph.Contact([0.2, 0.0, 0.1], [1, 0, 0], link="tip")])
    np.testing.assert_allclose(g.J, [[1.0], [0.0], [0.0]], atol=1e-15)
