"""MJCF hands (prehensile.hands.mjcf) against MuJoCo's own reading and closed forms.

Oracles: the ``mujoco`` package compiles the same files and its ``mj_kinematics`` gives every
body's and geom's world pose, its ``mj_fwdPosition`` the residuals of the equality constraints;
a URDF written by hand (tests/data/mjcf/two_finger_equivalent.urdf) gives the same grasp; the
contact with a ball between the fingertips, and the limits and efforts, are derived below
from the numbers written in the files.
"""

import math
import os
import shutil
import tempfile
import threading
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from cli_processes import HAND_URDF, binary_stl
from lxml import etree

import prehensile as ph
from prehensile.errors import MJCFError, URDFError
from prehensile.hands.mjcf import is_mjcf, read_mjcf
from prehensile.hands.urdf import check_urdf, mesh_files, read_urdf

DATA = Path(__file__).parent / "data" / "mjcf"
TWO = DATA / "two_finger.xml"
THREE = DATA / "three_finger.xml"
EQUIVALENT = DATA / "two_finger_equivalent.urdf"
#: Poses agree with MuJoCo's to this (m, and entries of rotation matrices).
POSE_TOL = 1e-9
#: Grasp matrices of the MJCF hand and its URDF twin agree to this.
MATRIX_TOL = 1e-12
#: MuJoCo's equality residuals vanish to this (rad or m) at configurations the coupling makes.
EQUALITY_TOL = 1e-12
#: Contact points found by coal agree with the closed form to this (m).
CONTACT_TOL = 1e-8
#: How long (s) a look at a FIFO may take before it counts as blocked on opening it.
FIFO_WAIT = 5.0
#: Two-finger hand (two_finger.xml): tip centre 0.065 above the hinge axis, which is 0.04 from
#: the palm's centre line and 0.005 above the palm frame; pad radius; palm at (0.01, -0.02, 0.1)
#: turned 90° about z, so the palm's x axis is the world's y axis.
TIP_ARM, HINGE_X, HINGE_Z, PAD_RADIUS = 0.065, 0.04, 0.005, 0.01
PALM = np.array([0.01, -0.02, 0.1])


def mujoco_model(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    return model, mujoco.MjData(model)


def set_qpos(hand, z, model, data):
    """MuJoCo's qpos of the hand's actuated configuration z, joint by joint, by name."""
    values = hand.coupling @ z + hand.offset
    for name, value in zip(hand.full_joint_names, values, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value


def random_configurations(hand, rng, count=6):
    lo = np.where(np.isfinite(hand.lower), hand.lower, -math.pi)
    hi = np.where(np.isfinite(hand.upper), hand.upper, math.pi)
    return [rng.uniform(lo, hi) for _ in range(count)]


def placement(pos, R):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(R).reshape(3, 3), pos
    return T


def mujoco_geoms(model, body, role):
    """The geoms of a body in MuJoCo's order that the translation makes a ``role`` element."""
    out = []
    for g in range(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body]):
        collides = model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0
        visible = model.geom_group[g] < 3 or not collides
        if (role == "collision" and collides) or (role == "visual" and visible):
            out.append(g)
    return out


def check_size(geometry, model, g):
    size = model.geom_size[g]
    kind = type(geometry).__name__
    if kind == "Sphere":
        assert geometry.radius == pytest.approx(size[0], abs=1e-15)
    elif kind == "Box":
        assert np.allclose(geometry.halfSide, size, atol=1e-15)
    elif kind in ("Capsule", "Cylinder"):
        assert (geometry.radius, geometry.halfLength) == pytest.approx(size[:2], abs=1e-15)
    else:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH


@pytest.mark.parametrize("path", [TWO, THREE], ids=["two_finger", "three_finger"])
def test_body_and_geom_poses_equal_mujoco(path, rng):
    hand = ph.load_hand(path)
    model, data = mujoco_model(path)
    types = {
        int(mujoco.mjtGeom.mjGEOM_SPHERE): "Sphere",
        int(mujoco.mjtGeom.mjGEOM_BOX): "Box",
        int(mujoco.mjtGeom.mjGEOM_CAPSULE): "Capsule",
        int(mujoco.mjtGeom.mjGEOM_CYLINDER): "Cylinder",
        int(mujoco.mjtGeom.mjGEOM_MESH): "BVHModelOBBRSS",
    }
    checked = 0
    for z in random_configurations(hand, rng):
        set_qpos(hand, z, model, data)
        mujoco.mj_kinematics(model, data)
        links = hand.link_placements(z, check_limits=False)
        for b in range(model.nbody):
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, data.xquat[b])
            expected = placement(data.xpos[b], R)
            assert np.abs(links[model.body(b).name] - expected).max() < POSE_TOL
        pin.forwardKinematics(hand.model, hand.data, hand.q_full(z))
        for role, gmodel in (("collision", hand.collision_model), ("visual", hand.visual_model)):
            gdata = gmodel.createData()
            pin.updateGeometryPlacements(hand.model, hand.data, gmodel, gdata)
            objects = list(gmodel.geometryObjects)
            for b in range(1, model.nbody):
                name = model.body(b).name
                frames = hand.model.frames
                mine = [i for i, o in enumerate(objects) if frames[o.parentFrame].name == name]
                theirs = mujoco_geoms(model, b, role)
                assert len(mine) == len(theirs), (name, role)
                for i, g in zip(mine, theirs, strict=True):
                    expected = placement(data.geom_xpos[g], data.geom_xmat[g])
                    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
                        # MuJoCo's geom frame of a mesh is the mesh's inertial frame, placed at
                        # (mesh_pos, mesh_quat) in the file's frame, which the URDF places.
                        mesh = model.geom_dataid[g]
                        R = np.zeros(9)
                        mujoco.mju_quat2Mat(R, model.mesh_quat[mesh])
                        expected = expected @ np.linalg.inv(placement(model.mesh_pos[mesh], R))
                    assert type(objects[i].geometry).__name__ == types[int(model.geom_type[g])]
                    assert np.abs(gdata.oMg[i].homogeneous - expected).max() < POSE_TOL
                    check_size(objects[i].geometry, model, g)
                    checked += 1
    assert checked > 0


@pytest.mark.parametrize("path", [TWO, THREE], ids=["two_finger", "three_finger"])
def test_mimics_satisfy_mujoco_equality_constraints(path, rng):
    hand = ph.load_hand(path)
    model, data = mujoco_model(path)
    assert model.neq > 0 and hand.nq == model.njnt - model.neq
    equality = mujoco.mjtConstraint.mjCNSTR_EQUALITY
    for z in random_configurations(hand, rng):
        set_qpos(hand, z, model, data)
        mujoco.mj_fwdPosition(model, data)
        rows = data.efc_type == equality
        assert rows.sum() == model.neq
        assert np.abs(data.efc_pos[rows]).max() < EQUALITY_TOL
    # The residual is live: moving a follower by 0.01 shows in it.
    follower = model.eq_obj1id[0]
    data.qpos[model.jnt_qposadr[follower]] += 0.01
    mujoco.mj_fwdPosition(model, data)
    assert np.abs(data.efc_pos[data.efc_type == equality]).max() == pytest.approx(0.01, rel=1e-9)


def test_limits_and_joint_kinds_from_the_compiler_units():
    two = ph.load_hand(TWO)
    # range="-20 45" in degrees (the compiler's default unit), through a default class.
    assert two.full_lower == pytest.approx([math.radians(-20)] * 2, abs=1e-15)
    assert two.full_upper == pytest.approx([math.radians(45)] * 2, abs=1e-15)
    three = ph.load_hand(THREE)
    model, _ = mujoco_model(THREE)
    for row, name in enumerate(three.full_joint_names):
        j = model.joint(name).id
        if model.jnt_limited[j]:
            assert (three.full_lower[row], three.full_upper[row]) == pytest.approx(
                model.jnt_range[j], abs=1e-15
            )
        else:  # finger_3_distal: limited="false", a continuous joint (cos, sin in Pinocchio)
            assert name == "finger_3_distal"
            assert np.isinf(three.full_lower[row]) and np.isinf(three.full_upper[row])
            assert three.model.joints[three.model.getJointId(name)].nq == 2
    # finger_2_distal = 0.2 + 0.8 finger_2_flex (ref 0.2) within [0, 1.1]: flex <= 1.125.
    assert three.upper[three.joint_names.index("finger_2_flex")] == pytest.approx(1.125)
    # finger_1_distal = 0.2 + 0.05 + 0.8 finger_1_flex: flex <= (1.1 - 0.25) / 0.8.
    assert three.upper[three.joint_names.index("finger_1_flex")] == pytest.approx(0.85 / 0.8)


def test_effort_limits_from_joints_and_actuators():
    efforts = {n: j.effort for n, j in read_mjcf(TWO).joints.items() if j.type != "fixed"}
    # left: min(actuatorfrcrange 3, motor gear 2 x ctrlrange 1); right: actuatorfrcrange only.
    assert efforts == {"left_joint": 2.0, "right_joint": 3.0}
    efforts = {n: j.effort for n, j in read_mjcf(THREE).joints.items() if j.type != "fixed"}
    assert efforts["finger_1_flex"] == 1.5  # position actuator: forcerange
    assert efforts["finger_2_flex"] == 0.5 * 3.0  # motor: gear x the larger |ctrlrange|
    assert efforts["finger_3_flex"] == 4.0  # general: gainprm 4 x ctrlrange 1
    assert efforts["finger_1_abduction"] == 0.0  # no actuator: none, written as zero


def test_effort_limits_through_default_classes_equal_mujocos_actuators(tmp_path):
    # A <motor> default shared by the class's actuators; forcerange on a <position>.
    path = tmp_path / "defaults.xml"
    path.write_text(
        '<mujoco><default><motor gear="3" ctrlrange="-2 1.5"/><default class="weak">'
        '<position forcerange="-0.5 0.4" kp="2"/></default></default><worldbody>'
        '<body name="palm"><geom size="0.01"/><body name="a"><joint name="a" range="0 90"/>'
        '<geom size="0.01"/></body><body name="b"><joint name="b" range="0 90"/>'
        '<geom size="0.01"/></body></body></worldbody><actuator><motor joint="a"/>'
        '<position class="weak" joint="b" gear="2"/></actuator></mujoco>'
    )
    model, _ = mujoco_model(path)
    expected = {}
    for i in range(model.nu):
        joint = model.joint(model.actuator_trnid[i, 0]).name
        gear = abs(model.actuator_gear[i, 0])
        if model.actuator_forcelimited[i]:
            expected[joint] = gear * np.abs(model.actuator_forcerange[i]).max()
        else:  # the motor: force = ctrl
            assert model.actuator_ctrllimited[i]
            expected[joint] = gear * np.abs(model.actuator_ctrlrange[i]).max()
    assert expected == {"a": 6.0, "b": 1.0}
    efforts = {n: j.effort for n, j in read_mjcf(path).joints.items() if j.type != "fixed"}
    assert efforts == pytest.approx(expected, abs=1e-15)


def test_loaded_as_an_mjcf_file():
    hand = ph.load_hand(str(TWO))
    assert is_mjcf(TWO) and not is_mjcf(EQUIVALENT) and not is_mjcf(DATA)
    assert hand.urdf_path == TWO.resolve() and hand.name == "two_finger"
    assert hand.joint_names == ("left_joint",) and hand.fingertips == ("left_tip", "right_tip")
    three = ph.load_hand(THREE)
    assert set(three.fingertips) == {f"finger_{i}_tip" for i in (1, 2, 3)}
    assert "world" in three.links and "floor" not in str(three.collision_model)


def tip_centres(theta):
    """World centres of the two pads at q = theta (closed form from two_finger.xml)."""
    x = HINGE_X - TIP_ARM * math.sin(theta)  # distance from the palm's centre line
    z = HINGE_Z + TIP_ARM * math.cos(theta)
    # Palm frame -> world: (x, y, z) -> (-y, x, z) + PALM.
    return PALM + np.array([0.0, -x, z]), PALM + np.array([0.0, x, z])


def ball_between_tips(theta, gap=0.0):
    left, right = tip_centres(theta)
    centre = 0.5 * (left + right)
    radius = 0.5 * np.linalg.norm(right - left) - PAD_RADIUS - gap
    return centre, radius


def test_find_contacts_on_a_ball_between_the_pads():
    theta = 0.2
    hand = ph.load_hand(TWO)
    centre, radius = ball_between_tips(theta)
    report = hand.find_contacts([theta], ph.Sphere(radius, position=centre))
    found = {d.link: d for d in report}
    assert set(found) == {"left_tip", "right_tip"}
    for link, side in (("left_tip", -1.0), ("right_tip", 1.0)):
        d = found[link]
        assert abs(d.distance) < CONTACT_TOL
        assert np.abs(d.point - (centre + side * radius * np.array([0.0, 1.0, 0.0]))).max() < (
            CONTACT_TOL
        )
        assert np.abs(d.normal - [0.0, -side, 0.0]).max() < CONTACT_TOL  # into the ball
    # A ball 1 mm smaller touches nothing.
    centre, radius = ball_between_tips(theta, gap=1e-3)
    assert len(hand.find_contacts([theta], ph.Sphere(radius, position=centre))) == 0


@pytest.mark.parametrize("model", ["point_with_friction", "soft_finger"])
def test_grasp_equals_the_same_grasp_on_the_equivalent_urdf(model):
    theta = 0.2
    mjcf, urdf = ph.load_hand(TWO), ph.load_hand(EQUIVALENT)
    centre, _ = ball_between_tips(theta)
    left, right = tip_centres(theta)
    contacts = [
        ph.Contact(
            link=link,
            position=tip + PAD_RADIUS * (centre - tip) / np.linalg.norm(centre - tip),
            normal=centre - tip,
            friction=0.5,
            model=model,
            torsional_friction=0.01 if model == "soft_finger" else 0.0,
        )
        for link, tip in (("left_tip", left), ("right_tip", right))
    ]
    a, b = (hand.grasp([theta], contacts, object_origin=centre) for hand in (mjcf, urdf))
    for name in ("G", "J", "K"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() < MATRIX_TOL, name
    assert np.abs(a.E @ a.E.T - b.E @ b.E.T).max() < MATRIX_TOL  # the same subspace
    assert (a.h0, a.h) == (b.h0, b.h)
    fa, fb = ph.force_closure(a), ph.force_closure(b)
    assert (fa.is_prehensile, fa.is_force_closure) == (fb.is_prehensile, fb.is_force_closure)
    # Two opposing contacts squeezed by the one motor: prehensile; with point contacts the
    # ball turns freely about the line through them, soft fingers resist that turn.
    assert fa.is_prehensile
    assert fa.is_force_closure == (model == "soft_finger")


def test_include_splices_the_hand(tmp_path):
    (tmp_path / "scene.xml").write_text(
        f'<mujoco model="scene"><include file="{TWO}"/>'
        '<worldbody><body name="ball" pos="0 0 0.3"><freejoint/><geom size="0.02"/></body>'
        "</worldbody></mujoco>"
    )
    hand = ph.load_hand(tmp_path / "scene.xml")
    alone = ph.load_hand(TWO)
    assert hand.joint_names == alone.joint_names
    for link in ("left_tip", "right_tip", "palm"):
        difference = hand.link_placement([0.3], link) - alone.link_placement([0.3], link)
        assert np.abs(difference).max() < POSE_TOL
    # The free top-level ball stays at its pose, as a link of the world.
    assert hand.link_placement([0.0], "ball")[:3, 3] == pytest.approx([0.0, 0.0, 0.3])


# ---------------------------------------------------------------- orientations and units


@pytest.mark.parametrize(
    ("compiler", "orientation"),
    [
        ('angle="degree"', 'euler="30 -45 60"'),
        ('angle="radian"', 'euler="0.5 -0.7 1.1"'),
        ('angle="degree" eulerseq="XYZ"', 'euler="30 -45 60"'),
        ('angle="radian" eulerseq="zyx"', 'euler="0.5 -0.7 1.1"'),
        ('angle="degree" eulerseq="ZXZ"', 'euler="30 -45 60"'),
        ('angle="degree"', 'axisangle="1 2 -2 100"'),
        ('angle="radian"', 'axisangle="1 2 -2 1.7"'),
        ('angle="degree"', 'quat="0.3 -0.2 0.9 0.1"'),
        ('angle="degree"', 'xyaxes="1 1 0 -2 1 0.5"'),
        ('angle="degree"', 'zaxis="0 0 -1"'),
        ('angle="degree"', 'zaxis="0.3 -0.4 0.5"'),
    ],
)
def test_orientations_in_the_compiler_units_equal_mujoco(tmp_path, compiler, orientation):
    path = tmp_path / "turned.xml"
    path.write_text(
        f'<mujoco><compiler {compiler}/><worldbody><body name="palm" pos="0.1 0.2 0.3" '
        f'{orientation}><geom size="0.01"/><body name="tip" pos="0 0 0.05" {orientation}>'
        '<joint name="j" axis="0 1 0" range="-1 1" ref="10"/><geom type="capsule" '
        'fromto="0 0 0 0.01 0.02 0.03" size="0.005"/></body></body></worldbody></mujoco>'
    )
    hand = ph.load_hand(path)
    model, data = mujoco_model(path)
    data.qpos[0] = 0.3
    mujoco.mj_kinematics(model, data)
    links = hand.link_placements([0.3], check_limits=False)
    for b in (1, 2):
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, data.xquat[b])
        assert np.abs(links[model.body(b).name] - placement(data.xpos[b], R)).max() < POSE_TOL


def test_tendon_equality_is_a_mimic(tmp_path):
    # Two fixed tendons of one joint each: 2 (a - 0.1) = 0.05 + 0.5 (-(b - 0.3)).
    path = tmp_path / "tendon.xml"
    path.write_text(
        '<mujoco><compiler angle="radian"/><worldbody><body name="palm"><geom size="0.01"/>'
        '<body name="a_link"><joint name="a" axis="1 0 0" range="-1 1" ref="0.1"/>'
        '<geom size="0.01"/></body><body name="b_link" pos="0.03 0 0">'
        '<joint name="b" axis="1 0 0" range="-2 2" ref="0.3"/><geom size="0.01"/></body>'
        '</body></worldbody><tendon><fixed name="ta"><joint joint="a" coef="2"/></fixed>'
        '<fixed name="tb"><joint joint="b" coef="-1"/></fixed></tendon><equality>'
        '<tendon tendon1="ta" tendon2="tb" polycoef="0.05 0.5 0 0 0"/></equality></mujoco>'
    )
    hand = ph.load_hand(path)
    assert hand.joint_names == ("b",)
    model, data = mujoco_model(path)
    for b in (-0.5, 0.2, 0.9):
        set_qpos(hand, np.array([b]), model, data)
        mujoco.mj_fwdPosition(model, data)
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 1 and abs(data.efc_pos[rows][0]) < EQUALITY_TOL


def test_a_tendon_range_is_not_translated_and_says_so(tmp_path):
    path = tmp_path / "limited_tendon.xml"
    path.write_text(
        '<mujoco><worldbody><body name="palm"><geom size="0.01"/><body name="f">'
        '<joint name="a" range="-10 10"/><geom size="0.01"/></body></body></worldbody>'
        '<tendon><fixed name="ta" range="-0.1 0.1"><joint joint="a" coef="1"/></fixed>'
        "</tendon></mujoco>"
    )
    with pytest.warns(ph.PrehensileWarning, match='<fixed name="ta">'):
        ph.load_hand(path)


# ---------------------------------------------------------------- what is refused


def test_a_closed_loop_names_the_loop():
    model, _ = mujoco_model(DATA / "four_bar.xml")  # MuJoCo takes it: a valid linkage
    assert model.neq == 1
    with pytest.raises(MJCFError) as info:
        ph.load_hand(DATA / "four_bar.xml")
    message = str(info.value)
    assert '<connect name="pin"> (line' in message
    assert "coupler -> crank -> base -> rocker -> coupler" in message
    assert isinstance(info.value, ph.URDFError)  # the command line's exit 2


HAND = (
    '<mujoco><worldbody><body name="palm"><geom name="palm_box" type="box" size="0.02 0.02 '
    '0.01"/><body name="finger"><joint name="knuckle" range="0 60"/><geom size="0.01"/>'
    "{body}</body>{palm}</body>{world}</worldbody>{sections}</mujoco>"
)


def hand_text(body="", palm="", world="", sections=""):
    return HAND.format(body=body, palm=palm, world=world, sections=sections)


REFUSED = {
    "ball joint": (
        hand_text(body='<body name="tip"><joint name="wrist" type="ball"/></body>'),
        '<joint name="wrist"> (line 1): a ball joint is not supported',
    ),
    "free joint inside": (
        hand_text(body='<body name="tip"><freejoint name="loose"/></body>'),
        '<freejoint name="loose"> (line 1): a free joint in body "tip", below the top level',
    ),
    "ellipsoid": (
        hand_text(palm='<geom name="egg" type="ellipsoid" size="0.01 0.02 0.03"/>'),
        '<geom name="egg"> (line 1): an ellipsoid has no URDF equivalent',
    ),
    "plane in the hand": (
        hand_text(palm='<geom name="table" type="plane" size="1 1 1"/>'),
        '<geom name="table"> (line 1): geom type "plane" is not one of',
    ),
    "fromto on a sphere": (
        hand_text(palm='<geom name="ball" fromto="0 0 0 0 0 1" size="0.01"/>'),
        '<geom name="ball"> (line 1): fromto does not apply to a sphere',
    ),
    "missing include": (
        hand_text(sections='<include file="missing_hand.xml"/>'),
        '<include file="missing_hand.xml"> (line 1):',
    ),
    "replicate": (
        hand_text(palm='<replicate count="3" euler="0 0 120"><geom size="0.01"/></replicate>'),
        "<replicate> (line 1): <replicate> is not supported",
    ),
    "joint in a frame": (
        hand_text(palm='<frame name="f"><joint name="slip"/></frame>'),
        '<joint name="slip"> (line 1): a joint inside <frame> is not supported',
    ),
    "nonlinear coupling": (
        hand_text(
            body='<body name="tip"><joint name="distal" range="0 60"/></body>',
            sections='<equality><joint name="curl" joint1="distal" joint2="knuckle" '
            'polycoef="0 1 0.5 0 0"/></equality>',
        ),
        '<joint name="curl"> (line 1): polycoef="0 1 0.5 0 0" couples the joints nonlinearly',
    ),
    "joint held still": (
        hand_text(sections='<equality><joint name="hold" joint1="knuckle"/></equality>'),
        '<joint name="hold"> (line 1): holds joint "knuckle" at a fixed value; lock it',
    ),
    "unknown joint": (
        hand_text(
            sections='<equality><joint name="ghost" joint1="knuckle" joint2="nope"/></equality>'
        ),
        '<joint name="ghost"> (line 1): joint2="nope" is not a hinge or slide joint',
    ),
    "weld to the world": (
        hand_text(sections='<equality><weld name="glue" body1="finger"/></equality>'),
        '<weld name="glue"> (line 1): closes a kinematic loop finger -> palm -> world -> finger',
    ),
    "spatial tendon coupling": (
        hand_text(
            body='<site name="s1"/>',
            palm='<site name="s0"/>',
            sections='<tendon><spatial name="cable"><site site="s0"/><site site="s1"/></spatial>'
            '<fixed name="t"><joint joint="knuckle" coef="1"/></fixed></tendon><equality>'
            '<tendon name="pull" tendon1="t" tendon2="cable"/></equality>',
        ),
        '<tendon name="pull"> (line 1): tendon "cable" (a spatial tendon) couples the joints',
    ),
    "unknown class": (
        hand_text(palm='<geom name="pad" class="soft" size="0.01"/>'),
        '<geom name="pad"> (line 1): class "soft" is not a <default> class',
    ),
    "two orientations": (
        hand_text(palm='<body name="thumb" quat="1 0 0 0" euler="0 0 10"/>'),
        '<body name="thumb"> (line 1): gives two orientations (quat, euler)',
    ),
    "not finite": (
        hand_text(palm='<geom name="pad" size="nan"/>'),
        '<geom name="pad"> (line 1): size="nan": nan is not a finite number',
    ),
    "unlimited slide": (
        hand_text(body='<body name="tip"><joint name="extend" type="slide"/></body>'),
        '<joint name="extend"> (line 1): an unlimited slide joint',
    ),
    "missing mesh": (
        hand_text(sections='<asset><mesh name="shell" file="shell.stl"/></asset>'),
        '<mesh name="shell"> (line 1): mesh file "shell.stl" not found',
    ),
    "primitive fitted to a mesh": (
        hand_text(
            palm='<geom name="hull" type="box" mesh="shell"/>',
            sections=f'<asset><mesh name="shell" file="{DATA / "meshes" / "palm_shell.obj"}"/>'
            "</asset>",
        ),
        '<geom name="hull"> (line 1): a box fitted to mesh "shell" is not supported',
    ),
    "bad angle unit": (
        '<mujoco><compiler angle="grad"/></mujoco>',
        '<compiler> (line 1): angle="grad" is neither degree nor radian',
    ),
    "range without autolimits": (
        '<mujoco><compiler autolimits="false"/><worldbody><body name="b"><joint name="j" '
        'range="0 1"/><geom size="0.1"/></body></worldbody></mujoco>',
        '<joint name="j"> (line 1): range is given but limited is auto',
    ),
    "not well-formed": ("<mujoco><worldbody>", "is not well-formed XML"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused_constructs_name_the_element(tmp_path, case):
    text, expected = REFUSED[case]
    path = tmp_path / "hand.xml"
    path.write_text(text)
    with pytest.raises(MJCFError) as info:
        ph.load_hand(path)
    assert str(info.value).startswith(f"{path}: ")
    assert expected in str(info.value)


def test_an_include_cycle_is_refused(tmp_path):
    (tmp_path / "a.xml").write_text('<mujoco><include file="b.xml"/></mujoco>')
    (tmp_path / "b.xml").write_text('<mujoco><include file="a.xml"/></mujoco>')
    with pytest.raises(MJCFError, match=r'<include file="a.xml"> .*a\.xml is included twice'):
        ph.load_hand(tmp_path / "a.xml")


def test_an_error_in_an_included_file_names_that_file(tmp_path):
    (tmp_path / "parts.xml").write_text(
        '<mujoco><worldbody><body name="b">\n<joint name="j" type="ball"/>'
        '<geom size="0.1"/></body></worldbody></mujoco>'
    )
    (tmp_path / "scene.xml").write_text('<mujoco><include file="parts.xml"/></mujoco>')
    with pytest.raises(MJCFError, match=r'<joint name="j"> \(parts.xml, line 2\)'):
        ph.load_hand(tmp_path / "scene.xml")


# ---------------------------------------------------------------- files read, none written


def test_read_mjcf_writes_no_file(tmp_path, monkeypatch):
    """The translation is checked in memory: no temporary file, even for a hand with a mesh."""
    empty = tmp_path / "tmp"
    empty.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(empty))
    for path in (TWO, THREE):
        read_mjcf(path)
    ph.load_hand(THREE)
    assert list(empty.iterdir()) == []


def test_relative_meshes_resolve_against_the_mjcf_folder(tmp_path, monkeypatch):
    """A copy of the three-finger hand elsewhere finds its meshdir="meshes" beside the copy."""
    folder = tmp_path / "hand"
    (folder / "meshes").mkdir(parents=True)
    shutil.copy(THREE, folder / "hand.xml")
    shutil.copy(DATA / "meshes" / "palm_shell.obj", folder / "meshes" / "palm_shell.obj")
    monkeypatch.chdir(tmp_path)  # not the hand's folder
    expected = (folder / "meshes" / "palm_shell.obj").resolve()
    assert list(read_mjcf("hand/hand.xml").meshes.values()) == [str(expected)]
    hand = ph.load_hand("hand/hand.xml")
    assert [Path(g.meshPath) for g in hand.visual_model.geometryObjects if "/" in g.meshPath] == [
        expected
    ]
    assert mesh_files("hand/hand.xml") == [expected]


def test_check_urdf_checks_a_parsed_tree_as_read_urdf_checks_the_file(tmp_path):
    """The same facts from the file and from its parsed tree; errors and relative meshes are
    those of the path given, which need not exist."""
    one = Path(__file__).parent / "data" / "one_joint.urdf"
    from_file = read_urdf(one)
    from_tree = check_urdf(one, etree.fromstring(one.read_bytes()))
    assert from_tree.joints == from_file.joints and from_tree.root_link == from_file.root_link
    (tmp_path / "tip.stl").write_bytes(binary_stl())
    text = HAND_URDF.encode()
    checked = check_urdf(tmp_path / "not_written.urdf", etree.fromstring(text))
    assert checked.meshes == {"tip.stl": str(tmp_path / "tip.stl")}
    with pytest.raises(URDFError, match=r"elsewhere\.urdf: .*tip\.stl.* not found"):
        check_urdf(tmp_path / "sub" / "elsewhere.urdf", etree.fromstring(text))
    with pytest.raises(URDFError, match=r"x\.urdf: the root element is <mujoco>"):
        check_urdf(tmp_path / "x.urdf", etree.fromstring(b"<mujoco/>"))


def test_mesh_files_of_an_mjcf_hand_include_its_included_assets(tmp_path):
    mesh = (DATA / "meshes" / "palm_shell.obj").resolve()
    assert mesh_files(THREE) == [mesh]
    assert mesh_files(TWO) == []  # primitives only
    (tmp_path / "assets.xml").write_text(
        f'<mujoco><asset><mesh name="shell" file="{mesh}"/></asset></mujoco>'
    )
    (tmp_path / "scene.xml").write_text(
        '<mujoco><include file="assets.xml"/><compiler meshdir="m"/>'
        '<asset><mesh name="gone" file="missing.stl"/></asset></mujoco>'
    )
    assert mesh_files(tmp_path / "scene.xml") == [mesh]  # a missing file is not listed


def test_is_mjcf_opens_no_fifo_and_reads_no_folder(tmp_path):
    fifo = tmp_path / "hand.xml"
    os.mkfifo(fifo)
    (tmp_path / "link.xml").symlink_to(fifo)
    (tmp_path / "folder.xml").mkdir()
    answers: list[bool] = []
    # Opening a FIFO blocks until a writer comes: a thread, so that a regression fails
    # instead of hanging the run.
    worker = threading.Thread(
        target=lambda: answers.extend(
            [is_mjcf(fifo), is_mjcf(tmp_path / "link.xml"), mesh_files(fifo) == []]
        ),
        daemon=True,
    )
    worker.start()
    worker.join(FIFO_WAIT)
    assert not worker.is_alive(), "is_mjcf or mesh_files opened the FIFO"
    assert answers == [False, False, True]
    assert not is_mjcf(tmp_path / "folder.xml") and not is_mjcf(tmp_path / "none.xml")
    assert not is_mjcf("bad\0name.xml")
    assert mesh_files(tmp_path / "folder.xml") == []
