"""Contact detection and closing a hand, against closed forms of the geometry.

Expected points, normals and distances come from the URDF's dimensions and elementary
geometry (a flat fingertip against a plane, a sphere against a sphere, the prism of
Example 6), or from an independent LP (scipy's HiGHS) for the force-closure verdict.
"""

import importlib
import re

import numpy as np
import pytest
from scipy.optimize import linprog

import prehensile as ph
from prehensile.errors import InvalidInputError, NameNotFoundError, PenetrationError
from prehensile.hands.catalogue import bundled_dir
from prehensile.hands.contact_detection import DEFAULT_TOLERANCE
from prehensile.model.contact import normal_frame

TOL = DEFAULT_TOLERANCE
# Star gripper (robots/star_gripper.urdf): finger i's flat face, 0.1 x 0.1, sits at its link
# origin, at radius 0.8 - q from the centre along the finger's line.
STAR_RADIUS = 0.8
STAR_HALF_WIDTH = 0.05
STAR_ANGLES = np.radians([90.0, 210.0, 330.0])
# Example 6: unit-side equilateral triangle, inradius r.
INRADIUS = 1.0 / (2.0 * np.sqrt(3.0))


def rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def star():
    return ph.load_hand("star_gripper")


@pytest.fixture(scope="module")
def allegro():
    return ph.load_hand("allegro_right")


@pytest.fixture(scope="module")
def panda():
    return ph.load_hand("panda_hand")


# ---------------------------------------------------------------- find_contacts


@pytest.mark.parametrize("clearance", [5e-5, 0.0, -2e-3])
def test_flat_finger_on_box_face(star, clearance):
    # Box top face at y = y0 + 0.1; finger 1's face at y = 0.8 - q. One point of the face
    # (patches="point"; tests/test_patches.py has the whole patch).
    q = 0.3
    top = STAR_RADIUS - q - clearance
    box = ph.Box([0.2, 0.2, 0.1], position=[0.0, top - 0.1, 0.0])
    report = star.find_contacts([q], box, patches="point")
    assert [d.link for d in report] == ["finger_1_tip"]
    d = report[0]
    assert d.distance == pytest.approx(clearance, abs=1e-9)
    assert d.point[1] == pytest.approx(top, abs=1e-9)
    assert abs(d.point[0]) <= STAR_HALF_WIDTH + 1e-9
    assert np.allclose(d.normal, [0.0, -1.0, 0.0], atol=1e-9)  # into the box, through the top
    assert d.penetrating == (clearance < 0)
    assert d.depth == pytest.approx(max(0.0, -clearance), abs=1e-9)
    assert report.max_depth == pytest.approx(max(0.0, -clearance), abs=1e-9)
    assert len(report.penetrating) == (1 if clearance < -TOL else 0)
    assert isinstance(d.contact, ph.Contact) and d.contact.link == "finger_1_tip"


def test_gap_above_tolerance_is_no_contact(star):
    q = 0.3
    box = ph.Box([0.2, 0.2, 0.1], position=[0.0, STAR_RADIUS - q - 3 * TOL - 0.1, 0.0])
    report = star.find_contacts([q], box)
    assert len(report) == 0 and report.contacts == [] and report.patches == ()
    assert "no hand geometry" in report.summary()
    # A larger tolerance finds it, at the gap.
    wide = star.find_contacts([q], box, tolerance=5 * TOL)
    assert wide[0].distance == pytest.approx(3 * TOL, abs=1e-9)


# allegro_right_hand.urdf: each link_*_tip has one collision <sphere radius="0.012"/> at its
# origin.
ALLEGRO_TIP_RADIUS = 0.012


def fingertip_centre(hand, q, link):
    """World centre and radius of a fingertip's collision sphere: the link's origin."""
    return hand.link_placement(q, link)[:3, 3], ALLEGRO_TIP_RADIUS


@pytest.mark.parametrize("depth", [-5e-5, 0.0, 1e-3])
def test_sphere_on_fingertip_sphere(allegro, depth):
    q = allegro.neutral()
    tip, rho = fingertip_centre(allegro, q, "link_7.0_tip")
    r = 0.03
    u = np.array([1.0, 0.5, -0.2]) / np.linalg.norm([1.0, 0.5, -0.2])
    centre = tip + (r + rho - depth) * u
    report = allegro.find_contacts(q, ph.Sphere(r, position=centre), links=["link_7.0_tip"])
    (d,) = report
    assert d.distance == pytest.approx(-depth, abs=1e-9)
    assert np.allclose(d.point, centre - r * u, atol=1e-9)  # on the sphere, towards the tip
    assert np.allclose(d.normal, u, atol=1e-9)  # into the object: towards its centre
    assert np.linalg.norm(d.hand_point - tip) == pytest.approx(rho, abs=1e-9)


def test_links_filter_and_unknown_link(star):
    box = ph.Box([0.2, 0.2, 0.1], position=[0.0, STAR_RADIUS - 0.3 - 0.1, 0.0])
    assert len(star.find_contacts([0.3], box, links=["finger_2_tip"])) == 0
    with pytest.raises(NameNotFoundError, match="finger_9_tip"):
        star.find_contacts([0.3], box, links=["finger_9_tip"])


def test_one_contact_per_link_unless_all(panda):
    # Everything within 5 cm: each finger's four boxes; one contact per link by default,
    # the nearest of them.
    box = ph.Box([0.03, 0.03, 0.03], position=[0.0, 0.0, 0.1])
    per_link = panda.find_contacts([0.03], box, tolerance=0.05)
    every = panda.find_contacts([0.03], box, tolerance=0.05, all_links=True)
    assert sorted(per_link.links) == sorted(every.links)
    for link in ("panda_leftfinger", "panda_rightfinger"):
        d = per_link.by_link()[link]
        mine = [e.distance for e in every if e.link == link]
        assert len(mine) >= 2 and d.distance == pytest.approx(min(mine))
    assert len(every) > len(per_link)


def test_friction_and_model_reach_the_contact(star):
    box = ph.Box([0.2, 0.2, 0.1], position=[0.0, STAR_RADIUS - 0.3 - 0.1, 0.0])
    report = star.find_contacts(
        [0.3], box, friction=0.8, model="soft_finger", torsional_friction=0.01
    )
    assert len(report) == 4  # the corners of the finger's face on the box
    for d in report:
        assert d.contact.friction == 0.8 and d.contact.model == "soft_finger"
        assert d.contact.torsional_friction == 0.01


def test_non_convex_mesh_signs_the_inside(allegro, tmp_path):
    # Two 10 cm cubes 10 cm apart; the index fingertip sphere wholly inside the first.
    q = allegro.neutral()
    tip, rho = fingertip_centre(allegro, q, "link_3.0_tip")
    lines = []
    for shift in (0.0, 0.2):
        lines += [f"v {x + shift} {y} {z}" for x in (0, 0.1) for y in (0, 0.1) for z in (0, 0.1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    for base in (1, 9):
        for a, b, c, d in quads:
            lines += [f"f {a + base} {b + base} {c + base}", f"f {a + base} {c + base} {d + base}"]
    f = tmp_path / "two_cubes.obj"
    f.write_text("\n".join(lines) + "\n")
    inside = ph.Mesh(f, position=tip - 0.05)
    assert not inside.is_convex
    assert inside.contains([tip]).tolist() == [True]
    (d,) = allegro.find_contacts(q, inside, links=["link_3.0_tip"])
    # The sphere's clearance to the nearest face is 0.05 - rho: a lower bound on its depth.
    assert d.distance == pytest.approx(-(0.05 - rho), abs=1e-6)
    assert d.penetrating


# ---------------------------------------------------------------- close: star gripper


def prism(theta):
    """Example 6's prism in the gripper frame: the object turned by -theta about z."""
    corners = [[2 * INRADIUS * np.cos(a), 2 * INRADIUS * np.sin(a)] for a in STAR_ANGLES]
    # 10 cm thick, clear of the palm disc (z in [-0.125, -0.075]).
    vertices = [[x, y, z] for x, y in corners for z in (-0.05, 0.05)]
    return ph.ConvexHull(vertices, rotation=rz(-theta), name="prism")


def face_geometry(theta, i):
    """Finger i's line direction u, and the outward normal of the face it meets."""
    u = np.array([np.cos(STAR_ANGLES[i]), np.sin(STAR_ANGLES[i]), 0.0])
    # Paper frame: outward normals at 150, 270, 30 deg for fingers 1, 2, 3 (n_i of Example 6
    # point into the object); the gripper sees them turned by -theta.
    psi = np.radians([150.0, 270.0, 30.0])[i] - theta
    return u, np.array([np.cos(psi), np.sin(psi), 0.0])


THETAS = [20.0, 35.0, 50.0, 60.0, 75.0, 90.0, 100.0]


@pytest.mark.parametrize("theta_deg", THETAS)
def test_star_gripper_on_prism_box_fingers(star, theta_deg):
    """The bundled gripper's flat fingers: the leading corner of each face touches first."""
    theta = np.radians(theta_deg)
    result = star.close([0.0], prism(theta))
    assert result.all_touched and result.stopped_by == {"finger_1_joint": "contact"}
    beta = theta - np.radians(60.0)  # angle between a finger's line and its face normal
    # The face n.p = r meets the finger face first at lateral offset w: radial travel
    # t = (r + w |sin beta|) / cos beta (w -> 0 gives Example 6's a(theta)).
    t = (INRADIUS + STAR_HALF_WIDTH * abs(np.sin(beta))) / np.cos(beta)
    assert STAR_RADIUS - result.q[0] == pytest.approx(t, abs=TOL / np.cos(beta) + 1e-9)
    by_link = result.contacts.by_link()
    for i in range(3):
        d = by_link[f"finger_{i + 1}_tip"]
        u, n_out = face_geometry(theta, i)
        assert np.allclose(d.normal, -n_out, atol=1e-7)
        assert n_out @ d.point == pytest.approx(INRADIUS, abs=1e-9)  # on the face
        assert 0.0 <= d.distance <= TOL
        # Along the finger's line, the face point is at the corner's radius; beside it, at
        # the corner's offset (anywhere on the face when the faces are parallel).
        lateral = np.cross(u, d.point)[2]
        assert u @ d.point == pytest.approx(t, abs=2 * TOL)
        if abs(beta) > 1e-9:
            assert abs(lateral) == pytest.approx(STAR_HALF_WIDTH, abs=2 * TOL)
        else:
            assert abs(lateral) <= STAR_HALF_WIDTH + 1e-9


@pytest.fixture(scope="module")
def pointed_star(tmp_path_factory):
    """The bundled star gripper with each flat fingertip replaced by a tiny sphere."""
    source = (bundled_dir() / "star_gripper.urdf").read_text()
    rho = POINT_RADIUS
    collision = re.compile(
        r'(<collision>\s*<origin xyz=")0\.2 0 0(" rpy="0 0 0"/>\s*<geometry>\s*)'
        r'<box size="0\.4 0\.1 0\.1"/>'
    )
    text, count = collision.subn(rf'\g<1>{rho} 0 0\g<2><sphere radius="{rho}"/>', source)
    assert count == 3
    path = tmp_path_factory.mktemp("pointed") / "star_pointed.urdf"
    path.write_text(text)
    return ph.load_hand(path)


POINT_RADIUS = 1e-5


@pytest.mark.parametrize("theta_deg", THETAS)
def test_star_gripper_point_fingers_match_example_6(pointed_star, theta_deg):
    """Point-like fingertips reproduce Example 6: c_i at a(θ) = 1/(2√3 sin(30° + θ))."""
    theta = np.radians(theta_deg)
    a = 1.0 / (2.0 * np.sqrt(3.0) * np.sin(np.radians(30.0) + theta))
    tol = 1e-6
    result = pointed_star.close([0.0], prism(theta), direction=[1.0], tolerance=tol)
    assert len(result.touched) == 3
    # The paper's c_i (object frame), turned into the gripper frame.
    paper_points = [
        [-a * np.sin(theta), a * np.cos(theta), 0.0],
        [-a * np.cos(np.radians(30) + theta), -a * np.sin(np.radians(30) + theta), 0.0],
        [a * np.cos(np.radians(30) - theta), -a * np.sin(np.radians(30) - theta), 0.0],
    ]
    paper_normals = [[np.sqrt(3) / 2, -0.5, 0.0], [0.0, 1.0, 0.0], [-np.sqrt(3) / 2, -0.5, 0.0]]
    by_link = result.contacts.by_link()
    beta = theta - np.radians(60.0)
    # A tip sphere of radius rho touches the face at most rho tan|beta| beside the line,
    # and the stop is within tol / cos(beta) along it.
    slack = POINT_RADIUS * (1 + abs(np.tan(beta))) + tol / np.cos(beta) + 1e-9
    for i in range(3):
        d = by_link[f"finger_{i + 1}_tip"]
        assert np.linalg.norm(d.point[:2]) == pytest.approx(a, abs=slack)
        assert np.allclose(d.point, rz(-theta) @ paper_points[i], atol=slack)
        assert np.allclose(d.normal, rz(-theta) @ paper_normals[i], atol=1e-7)
    assert STAR_RADIUS - result.q[0] == pytest.approx(a, abs=slack)


# ---------------------------------------------------------------- close: real hands


def allegro_open(hand):
    """A fingertip pre-shape: flexed middle and distal joints, thumb turned to oppose."""
    values = {"joint_12.0": 0.86, "joint_13.0": 0.1, "joint_14.0": 0.35, "joint_15.0": 0.08}
    for f in (0, 4, 8):
        values |= {f"joint_{f + 1}.0": 0.05, f"joint_{f + 2}.0": 0.92, f"joint_{f + 3}.0": 0.62}
    q = np.clip(np.zeros(hand.nq), hand.lower, hand.upper)
    for name, value in values.items():
        q[hand.joint_names.index(name)] = value
    return q


def pyramid_squeeze_exists(contacts, origin, mu, sides=8):
    """Independent LP: a strictly positive combination of inscribed friction-pyramid edges
    with zero net wrench, i.e. an internal force strictly inside every friction cone."""
    inner = mu * np.cos(np.pi / sides)  # the inscribed pyramid lies inside the cone
    cols = []
    for c in contacts:
        F = normal_frame(c.normal)
        for j in range(sides):
            phi = 2 * np.pi * j / sides
            e = F[:, 2] + inner * (np.cos(phi) * F[:, 0] + np.sin(phi) * F[:, 1])
            cols.append(np.concatenate([e, np.cross(c.position - origin, e)]))
    A = np.array(cols).T
    res = linprog(np.zeros(A.shape[1]), A_eq=A, b_eq=np.zeros(6), bounds=[(1, None)] * A.shape[1])
    return res.status == 0


def test_allegro_closes_four_fingertips_on_sphere(allegro):
    centre, r = np.array([0.088, 0.0, 0.024]), 0.043
    ball = ph.Sphere(r, position=centre)
    q_open = allegro_open(allegro)
    assert len(allegro.find_contacts(q_open, ball)) == 0  # apart at the start
    result = allegro.close(q_open, ball, friction=0.5)
    assert result.all_touched and result.converged
    assert sorted(result.touched) == sorted(allegro.fingertips)
    assert sorted(result.contacts.links) == sorted(allegro.fingertips)
    for d in result.contacts:
        assert abs(np.linalg.norm(d.point - centre) - r) < TOL
        # The fingertip sphere's surface stops within [0, TOL] of the ball's.
        assert 0.0 <= np.linalg.norm(d.hand_point - centre) - r <= TOL + 1e-9
        to_centre = (centre - d.point) / np.linalg.norm(centre - d.point)
        assert d.normal @ to_centre == pytest.approx(1.0, abs=1e-9)
    # Every closing DoF that moves a fingertip stopped on contact, none ran to a limit.
    for name, why in result.stopped_by.items():
        closing = result.direction[allegro.joint_names.index(name)] != 0
        assert why == ("contact" if closing else "not moved")
    assert result.iterations <= 100

    # End to end: the grasp of the detected contacts.
    contacts = result.contacts.contacts
    g = allegro.grasp(result.q, contacts, object_origin=centre)
    assert g.G.shape == (6, 12) and g.J.shape == (12, 16)
    assert np.allclose(g.G @ g.E, 0.0, atol=1e-12)
    # J full row rank: every internal force is controllable (E spans N(G), dim 12 - 6).
    assert np.linalg.matrix_rank(g.J) == 12 and g.E.shape == (12, 6)
    assert pyramid_squeeze_exists(contacts, centre, mu=0.5)
    try:
        force_closure = importlib.import_module("prehensile.closure.force").force_closure
    except (ImportError, AttributeError):
        return
    fc = force_closure(g)
    assert fc.is_force_closure
    f = np.concatenate(fc.contact_forces)
    assert np.allclose(g.G @ f, 0.0, atol=1e-9 * np.abs(f).max())
    for c, fi in zip(contacts, fc.contact_forces):
        assert c.alpha * np.linalg.norm(fi) < c.normal @ fi  # strictly inside the cone


def test_panda_closes_two_parallel_contacts_on_box(panda):
    width = 0.04
    box = ph.Box([0.03, width, 0.03], position=[0.0, 0.0, 0.1])
    result = panda.close([0.04], box, patches="point")
    assert sorted(result.touched) == ["panda_leftfinger", "panda_rightfinger"]
    assert result.stopped_by == {"panda_finger_joint1": "contact"}
    # The finger pads (panda_leftfinger_3: origin y 0.0076, half size 0.0076) have their
    # inner faces on the joint's plane, so they touch the box at q = width / 2.
    assert width / 2 <= result.q[0] <= width / 2 + TOL + 1e-9
    by_link = result.contacts.by_link()
    left, right = by_link["panda_leftfinger"], by_link["panda_rightfinger"]
    assert np.allclose(left.normal, [0, -1, 0], atol=1e-9)
    assert np.allclose(right.normal, [0, 1, 0], atol=1e-9)
    assert left.point[1] == pytest.approx(width / 2, abs=1e-9)
    assert right.point[1] == pytest.approx(-width / 2, abs=1e-9)
    g = panda.grasp(result.q, result.contacts.contacts, object_origin=box.position)
    assert g.G.shape == (6, 6)


def test_panda_on_mesh_box_matches_primitive(panda, tmp_path):
    trimesh = pytest.importorskip("trimesh")
    f = tmp_path / "box.stl"
    trimesh.creation.box((0.03, 0.04, 0.03)).export(f)
    result = panda.close([0.04], ph.Mesh(f, position=[0.0, 0.0, 0.1]))
    assert len(result.touched) == 2 and 0.02 <= result.q[0] <= 0.02 + TOL + 1e-9


# ---------------------------------------------------------------- close: bad input


def test_already_penetrated_is_refused(star):
    box = ph.Box([0.2, 0.2, 0.1], position=[0.0, STAR_RADIUS - 0.1 + 0.01, 0.0])
    with pytest.raises(PenetrationError, match="finger_1_tip") as info:
        star.close([0.0], box)
    assert info.value.depth == pytest.approx(0.01, abs=1e-9)
    assert "q_open" in str(info.value)
    # find_contacts reports the same depth instead of refusing.
    report = star.find_contacts([0.0], box)
    assert report.penetrating[0].depth == pytest.approx(0.01, abs=1e-9)


def test_fingers_that_never_touch(star):
    # Fully closed, the finger faces stop at radius 0.8 - 0.75 = 0.05 > 0.01.
    result = star.close([0.0], ph.Sphere(0.01))
    assert result.touched == () and sorted(result.untouched) == [
        "finger_1_tip",
        "finger_2_tip",
        "finger_3_tip",
    ]
    assert result.stopped_by == {"finger_1_joint": "limit"}
    assert result.q[0] == pytest.approx(star.upper[0])
    assert result.converged and len(result.contacts) == 0
    assert "does not touch (stopped by: limit)" in result.summary()


def test_object_out_of_reach_allegro(allegro):
    result = allegro.close(allegro_open(allegro), ph.Sphere(0.05, position=[1.0, 0.0, 0.0]))
    assert result.touched == ()
    assert set(result.stopped_by.values()) <= {"limit", "not moved"}
    assert result.iterations < 100


def test_iteration_budget_is_reported(allegro):
    ball = ph.Sphere(0.043, position=[0.088, 0.0, 0.024])
    result = allegro.close(allegro_open(allegro), ball, max_iterations=3)
    assert not result.converged and "iterations" in result.stopped_by.values()
    assert result.iterations <= 3


@pytest.mark.parametrize(
    "kwargs, culprit",
    [
        ({"direction": [1.0, 0.0]}, "direction"),
        ({"direction": [0.0]}, "zero"),
        ({"direction": [np.nan]}, "direction"),
        ({"tolerance": -1.0}, "tolerance"),
        ({"tolerance": "a"}, "tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
    ],
)
def test_bad_close_arguments(star, kwargs, culprit):
    with pytest.raises(InvalidInputError, match=culprit):
        star.close([0.0], ph.Sphere(0.1), **kwargs)


def test_not_an_object(star):
    with pytest.raises(InvalidInputError, match="prehensile object"):
        star.find_contacts([0.0], "sphere")


def test_hand_without_default_direction(pointed_star):
    with pytest.raises(InvalidInputError, match="closing direction"):
        pointed_star.close([0.0], ph.Sphere(0.1))


def test_detector_reuse_matches_one_off_calls(panda, star):
    box = ph.Box([0.03, 0.04, 0.03], position=[0.0, 0.0, 0.1])
    detector = ph.ContactDetector(panda)
    for q in (0.03, 0.0205, 0.02):
        once = panda.find_contacts([q], box, tolerance=0.01)
        again = detector.find_contacts([q], box, tolerance=0.01)
        assert [d.geometry for d in once] == [d.geometry for d in again]
        assert np.allclose([d.distance for d in once], [d.distance for d in again])
    assert detector.close([0.04], box).q[0] == pytest.approx(panda.close([0.04], box).q[0])
    with pytest.raises(InvalidInputError, match="panda_hand"):
        ph.find_contacts(star, [0.0], box, detector=detector)


def test_palm_mesh_distance_is_signed(panda):
    """The Panda palm is a collision mesh; its distance is taken to its convex hull."""
    trimesh = pytest.importorskip("trimesh")
    palm = next(g for g in panda.collision_model.geometryObjects if g.name == "panda_hand_0")
    assert np.allclose(palm.placement.homogeneous, np.eye(4))  # the mesh is in the hand frame
    top = trimesh.load(palm.meshPath, force="mesh").vertices[:, 2].max()
    for gap in (2e-3, 5e-5, -1e-3):
        # A wide slab whose lower face is `gap` above the palm's highest point.
        slab = ph.Box([0.5, 0.5, 0.02], position=[0.0, 0.0, top + gap + 0.01])
        (d,) = panda.find_contacts(
            [0.04], slab, links=["panda_hand"], tolerance=0.01, patches="point"
        )
        assert d.distance == pytest.approx(gap, abs=1e-7)
        assert np.allclose(d.normal, [0, 0, 1], atol=1e-7)  # into the slab, upwards
