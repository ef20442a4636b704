"""Contacts carried with their links (prehensile.carry_contacts), against yourdfpy's kinematics.

The oracle is yourdfpy's forward kinematics of the same URDF (its own parser and scene
graph, not Pinocchio): a contact fixed in link L at q_ref is at T_L(q) T_L(q_ref)⁻¹ p at q,
with normal R_L(q) R_L(q_ref)ᵀ n.
"""

import numpy as np
import pytest
import yourdfpy

import prehensile as ph
from prehensile.errors import ConfigurationError


@pytest.fixture(scope="module")
def allegro():
    return ph.load_hand("allegro_right")


@pytest.fixture(scope="module")
def oracle(allegro):
    urdf = yourdfpy.URDF.load(str(allegro.urdf_path), build_scene_graph=True, load_meshes=False)
    assert urdf.base_link == "palm_link"  # the hand's root, placed at the identity

    def placement(q, link):
        urdf.update_cfg(dict(zip(allegro.joint_names, q, strict=True)))
        return urdf.get_transform(frame_to=link, frame_from=urdf.base_link)

    return placement


def _configurations(hand, rng, n):
    lo, hi = hand.lower, hand.upper
    return [lo + rng.random(hand.nq) * (hi - lo) for _ in range(n)]


def test_carried_contacts_follow_the_links_as_yourdfpy_moves_them(allegro, oracle):
    rng = np.random.default_rng(7)
    q_ref, *others = _configurations(allegro, rng, 6)
    contacts = []
    for k, tip in enumerate(allegro.fingertips):
        position = rng.normal(size=3) * 0.05
        normal = rng.normal(size=3)
        contacts.append(
            ph.Contact(position, normal / np.linalg.norm(normal), friction=0.3 + 0.1 * k, link=tip)
        )
    carried = ph.carry_contacts(allegro, q_ref, contacts)
    for q in others:
        moved = carried.at(q)
        for c, m in zip(contacts, moved, strict=True):
            T = oracle(q, c.link) @ np.linalg.inv(oracle(q_ref, c.link))
            np.testing.assert_allclose(m.position, T[:3, :3] @ c.position + T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(m.normal, T[:3, :3] @ c.normal, atol=1e-12)
            assert (m.link, m.friction, m.model, m.name) == (c.link, c.friction, c.model, c.name)


def test_at_the_reference_configuration_the_contacts_come_back(allegro):
    q = allegro.neutral()
    c = ph.Contact([0.01, 0.02, 0.1], [0, 0, -1], link="link_3.0_tip", model="soft_finger",
                   torsional_friction=0.01, name="thumb")  # fmt: skip
    (back,) = ph.carry_contacts(allegro, q, [c]).at(q)
    np.testing.assert_allclose(back.position, c.position, atol=1e-15)
    np.testing.assert_allclose(back.normal, c.normal, atol=1e-15)
    assert (back.model, back.torsional_friction, back.name) == ("soft_finger", 0.01, "thumb")


def test_contacts_without_a_link_stay_where_they_were_given(allegro):
    free = ph.Contact([0.0, 0.0, 0.1], [0, 0, 1])
    planar = ph.Contact([0.1, 0.0], [-1.0, 0.0], link="link_3.0_tip")
    carried = ph.carry_contacts(allegro, allegro.neutral(), [free, planar])
    assert carried.carried == (False, False)
    assert carried.at(allegro.upper) == [free, planar]


def test_limits_are_checked_unless_told_otherwise(allegro):
    c = ph.Contact([0.0, 0.0, 0.1], [0, 0, 1], link="link_3.0_tip")
    carried = ph.carry_contacts(allegro, allegro.neutral(), [c])
    outside = allegro.upper + 0.5
    with pytest.raises(ConfigurationError, match="outside its limits"):
        carried.at(outside)
    assert carried.at(outside, check_limits=False)[0].link == "link_3.0_tip"
