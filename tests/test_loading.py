"""Loading the hand inside a robot: subtrees, locked joints, couplings by name, mimic quirks,
transmissions and effort limits.

The oracles: hand-only URDFs cut out of the whole robot here with lxml, the same hand with
joints made fixed in the XML, yourdfpy's own kinematics of the whole robot, and the numbers of
the files read here with lxml.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from lxml import etree

import prehensile as ph
from prehensile.errors import InvalidInputError, NameNotFoundError, URDFError
from prehensile.hands.catalogue import example_robot_data_dir

ROBOTS = example_robot_data_dir() / "example-robot-data" / "robots"  # type: ignore[operator]
TALOS = ROBOTS / "talos_data" / "robots" / "talos_full_v2.urdf"
TALOS_LEFT_ARM = ROBOTS / "talos_data" / "robots" / "talos_left_arm.urdf"
TALOS_REDUCED = ROBOTS / "talos_data" / "robots" / "talos_reduced.urdf"
PR2 = ROBOTS / "pr2_description" / "urdf" / "pr2.urdf"
G1 = ROBOTS / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf"
TIAGO = ROBOTS / "tiago_description" / "robots" / "tiago.urdf"
PANDA = ROBOTS / "panda_description" / "urdf" / "panda.urdf"

#: Two loadings of the same kinematics agree to round-off: J and placements to this.
SAME = 1e-12
#: yourdfpy and Pinocchio compose the same transforms in another order: placements to this.
ORACLE = 1e-9

#: Whole robots, the link their hand starts from, and its fingertips.
WHOLE = {
    "talos": (TALOS, "gripper_left_base_link", ["gripper_left_fingertip_1_link",
              "gripper_left_fingertip_3_link"]),
    "g1": (G1, "left_hand_palm_link", ["left_hand_thumb_2_link", "left_hand_index_1_link",
           "left_hand_middle_1_link"]),
    "pr2": (PR2, "r_gripper_palm_link", ["r_gripper_l_finger_tip_link",
            "r_gripper_r_finger_tip_link"]),
}  # fmt: skip


def quiet_load(*args, **kwargs) -> ph.Hand:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.PrehensileWarning)
        return ph.load_hand(*args, **kwargs)


def hand_only(robot: Path, root_link: str, folder: Path, fixed: tuple[str, ...] = ()) -> Path:
    """The hand below ``root_link`` cut out of ``robot`` by hand, ``fixed`` joints made fixed."""
    tree = etree.parse(str(robot), etree.XMLParser(remove_comments=True)).getroot()
    joints = tree.findall("joint")
    keep, frontier = {root_link}, [root_link]
    while frontier:
        parent = frontier.pop()
        for j in joints:
            if j.find("parent").get("link") == parent:
                keep.add(j.find("child").get("link"))
                frontier.append(j.find("child").get("link"))
    out = etree.Element("robot", name="hand_only")
    for el in tree:
        if el.tag == "material" or (el.tag == "link" and el.get("name") in keep):
            out.append(el)
        elif el.tag == "joint" and el.find("parent").get("link") in keep:
            if el.get("name") in fixed:
                el.set("type", "fixed")
                for mimic in el.findall("mimic"):
                    el.remove(mimic)
            out.append(el)
    path = folder / f"{robot.stem}_{root_link}.urdf"
    path.write_bytes(etree.tostring(out))
    return path


def contacts_on(hand: ph.Hand, q: np.ndarray, tips: list[str], model: str) -> list[ph.Contact]:
    """A contact at each fingertip's origin, the normal towards the tips' centroid."""
    T = hand.link_placements(q, tips)
    points = np.array([T[t][:3, 3] for t in tips])
    centre = points.mean(axis=0)
    return [
        ph.Contact(p, centre - p, friction=0.8, model=model, link=t, torsional_friction=0.01)
        for p, t in zip(points, tips, strict=True)
    ]


def inside(hand: ph.Hand, rng: np.random.Generator) -> np.ndarray:
    return hand.lower + (hand.upper - hand.lower) * rng.uniform(0.2, 0.8, size=hand.nq)


# ------------------------------------------------------------------------ root_link


@pytest.mark.parametrize("robot", list(WHOLE))
def test_root_link_equals_the_hand_cut_out_by_hand(robot, tmp_path, rng) -> None:
    path, root, tips = WHOLE[robot]
    cut = quiet_load(path, root_link=root, fingertips=tips)
    alone = quiet_load(hand_only(path, root, tmp_path), fingertips=tips)
    assert cut.joint_names == alone.joint_names and cut.nq == alone.nq
    np.testing.assert_array_equal(cut.coupling, alone.coupling)
    for _ in range(3):
        q = inside(cut, rng)
        for model in ("point_with_friction", "soft_finger"):
            contacts = contacts_on(cut, q, tips, model)
            a, b = cut.grasp(q, contacts), alone.grasp(q, contacts)
            np.testing.assert_allclose(a.J, b.J, rtol=0, atol=SAME)
            np.testing.assert_allclose(a.G, b.G, rtol=0, atol=SAME)
            assert a.h == b.h
            np.testing.assert_allclose(a.E @ a.E.T, b.E @ b.E.T, atol=1e-10)  # same range
            fa, fb = ph.force_closure(a), ph.force_closure(b)
            assert fa.is_prehensile == fb.is_prehensile
            assert fa.is_force_closure == fb.is_force_closure


@pytest.mark.parametrize("robot", list(WHOLE))
def test_root_link_placements_equal_yourdfpy_on_the_whole_robot(robot, rng) -> None:
    path, root, _ = WHOLE[robot]
    hand = quiet_load(path, root_link=root)
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    for _ in range(3):
        q = inside(hand, rng)
        urdf.update_cfg(dict(zip(hand.joint_names, q, strict=True)))  # yourdfpy does the mimics
        T = hand.link_placements(q)
        for link in hand.links:
            np.testing.assert_allclose(
                T[link], urdf.get_transform(link, root), rtol=0, atol=ORACLE, err_msg=link
            )


def test_root_link_errors() -> None:
    with pytest.raises(NameNotFoundError, match='"no_such_link" is not a link name'):
        ph.load_hand(PANDA, root_link="no_such_link")
    # The follower is kept, its leader dropped: a coupling is needed.
    with pytest.raises(URDFError, match='mimics "gripper_left_joint", which lies outside'):
        ph.load_hand(TALOS, root_link="gripper_left_inner_double_link")


def test_a_catalogue_hand_takes_another_root_link() -> None:
    hand = ph.load_hand("panda_hand", root_link="panda_link6", fingertips=["panda_leftfinger"])
    assert hand.joint_names == ("panda_joint7", "panda_finger_joint1")
    assert hand.model.frames[1].name == "panda_link6"


# ------------------------------------------------------------------------ locked joints


def test_locked_at_zero_equals_the_joint_made_fixed_in_the_xml(tmp_path, rng) -> None:
    path, root, tips = WHOLE["g1"]
    locks = ("left_hand_thumb_0_joint", "left_hand_index_0_joint")
    locked = ph.load_hand(path, root_link=root, locked_joints=dict.fromkeys(locks, 0.0),
                          fingertips=tips)  # fmt: skip
    fixed = ph.load_hand(hand_only(path, root, tmp_path, fixed=locks), fingertips=tips)
    assert locked.joint_names == fixed.joint_names and not set(locks) & set(locked.joint_names)
    for _ in range(3):
        q = inside(locked, rng)
        contacts = contacts_on(locked, q, tips, "soft_finger")
        np.testing.assert_allclose(
            locked.contact_jacobian(q, contacts), fixed.contact_jacobian(q, contacts), atol=SAME
        )
        Ta, Tb = locked.link_placements(q), fixed.link_placements(q)
        for link in fixed.links:
            np.testing.assert_allclose(Ta[link], Tb[link], rtol=0, atol=SAME)


#: Joints locked at a value: a revolute wrist (Panda), a continuous one (PR2), a prismatic
#: finger leader (Baxter), each with the subtree it is the first joint of.
LOCKS = {
    "revolute": (PANDA, "panda_link5", "panda_joint6", 1.0),
    "continuous": (PR2, "r_wrist_flex_link", "r_wrist_roll_joint", 0.7),
    "prismatic": (ROBOTS / "baxter_description" / "urdf" / "baxter.urdf",
                  "left_gripper_base_link", "l_gripper_l_finger_joint", 0.012),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(LOCKS))
def test_locked_at_a_value_equals_the_free_hand_there(kind, rng) -> None:
    # The free hand with the joint at the value, its column gone, is the locked hand.
    path, root, joint, value = LOCKS[kind]
    free = quiet_load(path, root_link=root)
    locked = quiet_load(path, root_link=root, locked_joints={joint: value})
    assert free.joint_names[0] == joint and locked.joint_names == free.joint_names[1:]
    tips = list(free.fingertips)
    for _ in range(3):
        z = inside(locked, rng)
        q = np.array([value, *z])
        Ta, Tb = locked.link_placements(z), free.link_placements(q)
        assert set(Ta) == set(Tb)
        for link in locked.links:
            np.testing.assert_allclose(Ta[link], Tb[link], rtol=0, atol=SAME, err_msg=link)
        if locked.nq:
            contacts = contacts_on(free, q, tips, "soft_finger")
            np.testing.assert_allclose(
                locked.contact_jacobian(z, contacts),
                free.contact_jacobian(q, contacts)[:, 1:],
                rtol=0,
                atol=SAME,
            )


def test_locking_a_leader_locks_its_mimic_followers() -> None:
    free = ph.load_hand("panda_hand")
    locked = ph.load_hand("panda_hand", locked_joints={"panda_finger_joint1": 0.03})
    assert locked.nq == 0 or locked.joint_names == ()
    T = free.link_placements([0.03])
    for link, M in locked.link_placements(np.zeros(0)).items():
        np.testing.assert_allclose(M, T[link], rtol=0, atol=SAME)
    # The right finger (a mimic of the left) moved by 0.03 m too: 6 cm between the fingers.
    gap = T["panda_leftfinger"][:3, 3] - T["panda_rightfinger"][:3, 3]
    assert np.linalg.norm(gap) == pytest.approx(0.06, abs=1e-12)


def test_locked_joint_errors() -> None:
    hand = "panda_hand"  # below panda_hand: the two finger joints
    with pytest.raises(NameNotFoundError, match='"no_such_joint" is not a joint name'):
        ph.load_hand(hand, locked_joints={"no_such_joint": 0.0})
    with pytest.raises(NameNotFoundError, match='"panda_joint1" is not a joint name of the hand'):
        ph.load_hand(hand, locked_joints={"panda_joint1": 0.0})  # outside the subtree
    with pytest.raises(InvalidInputError, match=r'"panda_finger_joint1"\] = 0.05 is outside'):
        ph.load_hand(hand, locked_joints={"panda_finger_joint1": 0.05})  # limits [0, 0.04]
    with pytest.raises(InvalidInputError, match='follows "panda_finger_joint1"'):
        ph.load_hand(hand, locked_joints={"panda_finger_joint2": 0.01})
    with pytest.raises(InvalidInputError, match="fixed already"):
        ph.load_hand(hand, locked_joints={"panda_hand_tcp_joint": 0.0})
    for bad in (math.nan, "0.1", True):
        with pytest.raises(InvalidInputError, match="panda_finger_joint1"):
            ph.load_hand(hand, locked_joints={"panda_finger_joint1": bad})


# ------------------------------------------------------------------------ coupling by names


def test_coupling_by_joint_names_composes_the_joint_columns(rng) -> None:
    full = ph.load_hand("allegro_right")  # 16 independent joints: S = I
    named = ph.load_hand(
        "allegro_right",
        coupling={"index_curl": {"joint_1.0": 1.0, "joint_2.0": 0.5, "joint_3.0": 0.25}},
    )
    others = [n for n in full.joint_names if n not in ("joint_1.0", "joint_2.0", "joint_3.0")]
    assert named.joint_names == ("joint_0.0", "index_curl", *others[1:])
    assert named.nq == 14
    rates = np.zeros((16, 14))
    rates[0, 0] = 1.0
    rates[1:4, 1] = (1.0, 0.5, 0.25)
    rates[4:, 2:] = np.eye(12)
    np.testing.assert_array_equal(named.coupling, rates)
    z = inside(named, rng)
    contacts = contacts_on(named, z, list(named.fingertips), "point_with_friction")
    np.testing.assert_allclose(
        named.contact_jacobian(z, contacts),
        full.contact_jacobian(rates @ z, contacts) @ rates,
        rtol=0,
        atol=SAME,
    )
    # The DoF drives joint_1.0 with rate 1: its leader, whose effort and limits it takes.
    assert named.effort_limits[1] == full.effort_limits[1]


def test_coupling_by_names_keeps_the_files_mimics() -> None:
    # Naming the Panda's finger 1 as a DoF: finger 2 still mimics it.
    hand = ph.load_hand("panda_hand", coupling={"grip": {"panda_finger_joint1": 2.0}})
    assert hand.joint_names == ("grip",)
    np.testing.assert_array_equal(hand.coupling, [[2.0], [2.0]])
    np.testing.assert_allclose(hand.upper, [0.02])  # 2 z within [0, 0.04]


def test_coupling_by_names_errors() -> None:
    with pytest.raises(NameNotFoundError, match='"nope" is not a joint name of coupling'):
        ph.load_hand("allegro_right", coupling={"a": {"nope": 1.0}})
    with pytest.raises(InvalidInputError, match="only zero rates"):
        ph.load_hand("allegro_right", coupling={"a": {"joint_1.0": 0.0}})
    with pytest.raises(InvalidInputError, match=r'the DoF "joint_2\.0" has the name of a joint'):
        ph.load_hand("allegro_right", coupling={"joint_2.0": {"joint_1.0": 1.0}})
    with pytest.raises(InvalidInputError, match="not finite"):
        ph.load_hand("allegro_right", coupling={"a": {"joint_1.0": math.inf}})


def test_closing_direction_by_dof_name() -> None:
    hand = ph.load_hand("allegro_right", closing_direction={"joint_1.0": 1.0, "joint_5.0": 0.5})
    expected = np.zeros(16)
    expected[[hand.joint_names.index("joint_1.0"), hand.joint_names.index("joint_5.0")]] = (1, 0.5)
    np.testing.assert_array_equal(hand.closing_direction, expected)
    with pytest.raises(NameNotFoundError, match='"joint_99" is not a DoF name'):
        ph.load_hand("allegro_right", closing_direction={"joint_99": 1.0})


# ------------------------------------------------------------------------ mimic quirks

MIMIC_ON_FIXED = """<?xml version="1.0"?>
<robot name="mimic_on_fixed">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="drive" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="3" velocity="1"/>
  </joint>
  <joint name="glued" type="fixed">
    <parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/>
    <mimic joint="drive" multiplier="2"/>
  </joint>
</robot>
"""


def test_mimic_on_a_fixed_joint_is_ignored_with_a_warning(tmp_path) -> None:
    path = tmp_path / "mimic_on_fixed.urdf"
    path.write_text(MIMIC_ON_FIXED)
    with pytest.warns(ph.PrehensileWarning, match=r"<mimic> ignored on the fixed joint\(s\) glued"):
        hand = ph.load_hand(path)
    assert hand.joint_names == ("drive",) and hand.full_joint_names == ("drive",)
    # b is carried by drive through the fixed joint: 0.1 m out along a's x axis, rotated by q.
    T = hand.link_placement([0.5], "b")
    np.testing.assert_allclose(T[:3, 3], [0.1 * math.cos(0.5), 0.1 * math.sin(0.5), 0], atol=SAME)


@pytest.mark.parametrize("path", [TALOS_LEFT_ARM, TALOS_REDUCED])
def test_talos_files_with_mimics_on_fixed_joints_load(path) -> None:
    with pytest.warns(ph.PrehensileWarning, match="gripper_left_inner_double_joint"):
        hand = ph.load_hand(path, root_link="gripper_left_base_link")
    # In these files the gripper's linkage is fixed: the motor joint alone moves.
    assert hand.joint_names == hand.full_joint_names == ("gripper_left_joint",)


def xml_limits(path: Path, joint: str) -> tuple[float, float]:
    el = next(j for j in etree.parse(str(path)).getroot().iter("joint") if j.get("name") == joint)
    return float(el.find("limit").get("lower")), float(el.find("limit").get("upper"))


def test_pr2_mimic_limits_that_collapse_the_range() -> None:
    leader, follower = "r_gripper_l_finger_joint", "r_gripper_r_parallel_root_joint"
    lo, hi = xml_limits(PR2, leader)
    assert xml_limits(PR2, follower) == (lo, hi) == (0.0, 0.548)  # multiplier -1 in the file
    with pytest.warns(ph.PrehensileWarning, match=f'"{follower}" .* against "{leader}"'):
        auto = ph.load_hand(PR2, root_link="r_gripper_palm_link")
    np.testing.assert_array_equal((auto.lower, auto.upper), ([lo], [hi]))
    row = auto.full_joint_names.index(follower)
    assert (auto.full_lower[row], auto.full_upper[row]) == (-math.inf, math.inf)  # ignored
    auto.check_configuration([0.3])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ph.PrehensileWarning)
        leader_only = ph.load_hand(PR2, root_link="r_gripper_palm_link", mimic_limits="leader")
        strict = ph.load_hand(PR2, root_link="r_gripper_palm_link", mimic_limits="strict")
        catalogue = ph.load_hand("pr2_gripper")
    np.testing.assert_array_equal((leader_only.lower, leader_only.upper), ([lo], [hi]))
    np.testing.assert_array_equal((catalogue.lower, catalogue.upper), ([lo], [hi]))
    # As written, q ∈ [0, 0.548] and -q ∈ [0, 0.548]: only q = 0.
    assert strict.lower[0] == 0.0 and strict.upper[0] == 0.0
    with pytest.raises(ph.ConfigurationError, match=rf"{leader}.* outside its limits \[0, 0\]"):
        strict.check_configuration([0.3])
    with pytest.raises(InvalidInputError, match="mimic_limits must be one of"):
        ph.load_hand(PR2, root_link="r_gripper_palm_link", mimic_limits="loose")


def test_an_empty_range_is_refused_under_strict_and_repaired_under_auto(tmp_path) -> None:
    text = MIMIC_ON_FIXED.replace('type="fixed"', 'type="revolute"').replace(
        '<mimic joint="drive" multiplier="2"/>',
        '<axis xyz="0 0 1"/><limit lower="3" upper="4" effort="1" velocity="1"/>'
        '<mimic joint="drive" multiplier="1"/>',
    )
    path = tmp_path / "empty.urdf"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match='no admissible value of "drive"'):
        ph.load_hand(path, mimic_limits="strict")
    with pytest.warns(ph.PrehensileWarning, match='"glued" \\[3, 4\\]'):
        hand = ph.load_hand(path)
    np.testing.assert_array_equal((hand.lower, hand.upper), ([-1.0], [1.0]))


# ------------------------------------------------------------------------ transmissions


def xml_transmissions(path: Path) -> dict[str, tuple[str, float]]:
    """joint -> (actuator, mechanicalReduction) of the one-joint transmissions, read here."""
    out = {}
    for t in etree.parse(str(path)).getroot().iter("transmission"):
        joints, actuators = t.findall("joint"), t.findall("actuator")
        if len(joints) == len(actuators) == 1:
            out[joints[0].get("name")] = (
                actuators[0].get("name"),
                float(actuators[0].findtext("mechanicalReduction")),
            )
    return out


def test_hey5_transmissions_become_the_coupling() -> None:
    hand = ph.load_hand(TIAGO, root_link="hand_palm_link")
    table = xml_transmissions(TIAGO)
    motors = {"hand_thumb_motor", "hand_index_motor", "hand_mrl_motor"}
    movable = [n for n in hand.full_joint_names]
    assert all(table[n][0] in motors for n in movable)  # every hand joint is on a motor
    assert hand.nq == 3 < len(movable)
    assert set(hand.joint_names) == {"hand_thumb_joint", "hand_index_joint", "hand_mrl_joint"}
    for row, joint in enumerate(movable):
        actuator, rate = table[joint]
        leader = actuator.replace("_motor", "_joint")  # its motor's own joint, rate 1
        assert table[leader] == (actuator, 1.0)
        expected = np.zeros(3)
        expected[hand.joint_names.index(leader)] = rate  # q_joint = rate · q_leader
        np.testing.assert_allclose(hand.coupling[row], expected, rtol=0, atol=0)
    # The whole robot: the hand's 19 joints are 3 DoF there too (the wrist's differential
    # leaves arm_6 and arm_7 independent).
    robot = ph.load_hand(TIAGO)
    assert {"hand_thumb_joint", "arm_6_joint", "arm_7_joint"} <= set(robot.joint_names)
    assert not any(n.startswith(("hand_index_flex", "hand_little")) for n in robot.joint_names)


def test_locking_a_motor_joint_locks_what_it_drives() -> None:
    hand = ph.load_hand(TIAGO, root_link="hand_palm_link", locked_joints={"hand_thumb_joint": 0.0})
    assert hand.joint_names == ("hand_index_joint", "hand_mrl_joint")
    assert not any(n.startswith("hand_thumb") for n in hand.full_joint_names)


UNDERACTUATED = """<?xml version="1.0"?>
<robot name="one_motor_two_joints">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <transmission name="tendon">
    <type>custom/Tendon</type>
    <actuator name="motor"/>
    <joint name="j1"/><joint name="j2"/>
  </transmission>
</robot>
"""


def test_a_transmission_that_is_no_linear_coupling_is_refused(tmp_path) -> None:
    path = tmp_path / "tendon.urdf"
    path.write_text(UNDERACTUATED)
    refused = r'transmission "tendon" .* drives the joints j1, j2 from 1 actuator\(s\): it cannot'
    with pytest.raises(URDFError, match=refused + " be read as a linear coupling; give one"):
        ph.load_hand(path)
    # Given the coupling (or a lock), the file loads.
    hand = ph.load_hand(path, coupling={"tendon": {"j1": 1.0, "j2": 0.5}})
    assert hand.joint_names == ("tendon",)
    assert ph.load_hand(path, locked_joints={"j2": 0.0}).joint_names == ("j1",)
    assert ph.load_hand(path, coupling=np.eye(2)).nq == 2


SHARED_MOTOR = """<?xml version="1.0"?>
<robot name="one_motor_two_reducers">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="base"/><child link="b"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <transmission name="t1"><joint name="j1"/>
    <actuator name="motor"><mechanicalReduction>R1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="t2"><joint name="j2"/>
    <actuator name="motor"><mechanicalReduction>R2</mechanicalReduction></actuator>
  </transmission>
</robot>
"""


@pytest.mark.parametrize(("r1", "r2"), [("1e-300", "1e300"), ("1e300", "1e-300")])
def test_reductions_whose_ratio_overflows_are_refused(tmp_path, r1, r2) -> None:
    # 1e300 / 1e-300 is inf (a NaN pose), 1e-300 / 1e300 is 0 (a joint that never moves)
    path = tmp_path / "reducers.urdf"
    path.write_text(SHARED_MOTOR.replace("R1", r1).replace("R2", r2))
    with pytest.raises(URDFError, match=r'transmissions "t2" and "t1" share an actuator'):
        ph.load_hand(path)
    path.write_text(SHARED_MOTOR.replace("R1", "2").replace("R2", "0.5"))
    hand = ph.load_hand(path)  # comparable reductions: j2 follows j1 at 0.5 / 2
    np.testing.assert_array_equal(hand.coupling[:, 0], [1.0, 0.25])


# ------------------------------------------------------------------------ effort limits

EFFORTS = """<?xml version="1.0"?>
<robot name="efforts">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="strong" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="7.5" velocity="1"/>
  </joint>
  <joint name="zero" type="prismatic">
    <parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.1" effort="0" velocity="1"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
  </joint>
</robot>
"""


def test_effort_limits_per_dof(tmp_path) -> None:
    path = tmp_path / "efforts.urdf"
    path.write_text(EFFORTS)
    hand = ph.load_hand(path)
    assert hand.joint_names == ("strong", "zero", "spin")
    np.testing.assert_array_equal(hand.effort_limits, [7.5, math.inf, math.inf])
    assert hand.missing_effort_limits == ("zero", "spin")
    synergy = ph.load_hand(path, coupling=[[1.0], [0.5], [0.0]])
    assert synergy.joint_names == ("strong",) and synergy.effort_limits[0] == 7.5
    mixed = ph.load_hand(path, coupling=[[2.0], [0.5], [0.0]])
    assert mixed.missing_effort_limits == ("synergy_0",)


def test_effort_limit_is_the_leaders_not_a_followers() -> None:
    # TALOS: the motor joint's effort is 1 N·m, each linkage joint that mimics it says 100.
    hand = ph.load_hand("talos_left_gripper")
    efforts = {
        j.get("name"): float(j.find("limit").get("effort"))
        for j in etree.parse(str(TALOS)).getroot().iter("joint")
        if j.get("name", "").startswith("gripper_left") and j.find("limit") is not None
    }
    assert efforts["gripper_left_joint"] == 1.0
    assert efforts["gripper_left_inner_double_joint"] == 100.0
    np.testing.assert_array_equal(hand.effort_limits, [1.0])
    assert hand.missing_effort_limits == ()


def test_negative_effort_is_refused(tmp_path) -> None:
    path = tmp_path / "negative.urdf"
    path.write_text(EFFORTS.replace('effort="7.5"', 'effort="-2"'))
    with pytest.raises(URDFError, match=r'joint "strong" .*<limit effort="-2"> is negative'):
        ph.load_hand(path)
