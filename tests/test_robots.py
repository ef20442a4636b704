"""The hand catalogue: bundled URDFs, example-robot-data hands, geometry and fingertips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import prehensile as ph
from prehensile.hands.catalogue import HANDS, bundled_dir, example_robot_data_dir, spec_urdf_path

# The actuated DoF each hand must have (issue 2: Example 6, Fig. 1-c/d, the real hands).
EXPECTED_DOF = {
    "star_gripper": 1,
    "parallel_jaw": 1,
    "planar_three_finger": 6,
    "underactuated_gripper": 2,
    "allegro_right": 16,
    "allegro_left": 16,
    "panda_hand": 1,
}
# Grippers of whole robots in example-robot-data, cut at their root link: one motor each
# (mimic-coupled linkage) but the G1's Dex3, a 3-joint thumb and two 2-joint fingers.
ROBOT_HANDS = {
    "talos_left_gripper": 1,
    "talos_right_gripper": 1,
    "pr2_gripper": 1,
    "baxter_gripper": 1,
    "g1_dex3_left": 7,
    "g1_dex3_right": 7,
}
BUNDLED = ["star_gripper", "parallel_jaw", "planar_three_finger", "underactuated_gripper"]
PRIMITIVES = {"box", "cylinder", "sphere"}


@pytest.fixture(scope="module")
def hands() -> dict[str, ph.Hand]:
    return {name: ph.load_hand(name) for name in EXPECTED_DOF}


def test_available_hands_lists_every_hand_with_its_dof() -> None:
    listing = ph.available_hands()
    assert set(listing) == set(EXPECTED_DOF) | set(ROBOT_HANDS)
    for name, dof in {**EXPECTED_DOF, **ROBOT_HANDS}.items():
        assert f"({dof} DoF, " in listing[name]


@pytest.mark.parametrize("name", list(EXPECTED_DOF))
def test_hand_dof_and_fingertips(hands, name) -> None:
    hand = hands[name]
    assert hand.nq == EXPECTED_DOF[name] == len(hand.joint_names) == len(hand.lower)
    assert set(hand.fingertips) <= set(hand.links)
    assert hand.closing_direction is not None and hand.closing_direction.shape == (hand.nq,)
    assert hand.urdf_path == spec_urdf_path(HANDS[name]) and hand.urdf_path.is_file()
    if name != "panda_hand":  # yourdfpy counts the Panda's arm joints too
        urdf = yourdfpy.URDF.load(str(hand.urdf_path), build_scene_graph=False, load_meshes=False)
        assert len(urdf.actuated_joint_names) == hand.nq  # mimic joints are not actuated


def test_catalogue_fingertip_names() -> None:
    tips = ("link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip")
    assert HANDS["allegro_right"].fingertips == HANDS["allegro_left"].fingertips == tips
    assert HANDS["panda_hand"].fingertips == ("panda_leftfinger", "panda_rightfinger")


def test_panda_hand_has_no_arm(hands) -> None:
    hand = hands["panda_hand"]
    assert hand.full_joint_names == ("panda_finger_joint1", "panda_finger_joint2")
    assert hand.joint_names == ("panda_finger_joint1",)
    np.testing.assert_array_equal(hand.coupling, [[1.0], [1.0]])  # the finger mimic
    assert hand.model.frames[1].name == "panda_hand"
    assert not any(link.startswith("panda_link") for link in hand.links)


def test_bundled_folder_is_found() -> None:
    folder = bundled_dir()
    for name in BUNDLED:
        assert (folder / f"{name}.urdf").is_file()
    share = example_robot_data_dir()
    assert share is not None and (share / "example-robot-data" / "package.xml").is_file()


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_urdfs_have_primitive_visual_and_collision_geometry(hands, name) -> None:
    urdf = yourdfpy.URDF.load(
        str(hands[name].urdf_path), build_scene_graph=False, load_meshes=False
    )
    n_visual = 0
    for link in urdf.robot.links:
        assert len(link.visuals) == len(link.collisions) >= 1, link.name
        for element in link.visuals + link.collisions:
            g = element.geometry
            kinds = {k for k in PRIMITIVES | {"mesh"} if getattr(g, k) is not None}
            assert kinds and kinds <= PRIMITIVES, (link.name, kinds)
        n_visual += len(link.visuals)
    hand = hands[name]
    assert hand.visual_model.ngeoms == hand.collision_model.ngeoms == n_visual


@pytest.mark.parametrize("name", ["allegro_right", "panda_hand"])
def test_example_robot_data_meshes_resolve(hands, name) -> None:
    visual = hands[name].visual_model
    assert visual.ngeoms > 0
    meshes = [g.meshPath for g in visual.geometryObjects if g.meshPath]
    assert meshes and all(Path(p).is_file() for p in meshes)


def test_base_placement_moves_the_geometry() -> None:
    base = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.7), np.array([0.2, -0.3, 0.5]))
    plain = ph.load_hand("star_gripper")
    moved = ph.load_hand("star_gripper", base=base)
    q = [0.2]

    def placements(hand: ph.Hand) -> list[np.ndarray]:
        data, geometry_data = hand.model.createData(), hand.collision_model.createData()
        pin.updateGeometryPlacements(
            hand.model, data, hand.collision_model, geometry_data, hand.q_full(q)
        )
        return [M.homogeneous for M in geometry_data.oMg]

    for M0, M1 in zip(placements(plain), placements(moved), strict=True):
        np.testing.assert_allclose(M1, base.homogeneous @ M0, atol=1e-12)
