"""Contact patches: a pad on a face touches along a polygon, one point contact per corner.

Every expected patch is derived here from the geometry, not from the detector: for the
bundled parallel jaw, the overlap rectangle of the jaw's inner face (read from
robots/parallel_jaw.urdf) and the box's face, in closed form; for the PR2 and TALOS grippers,
the pad's own mesh (the STL the URDF names, read with trimesh) at its placement, whose
vertices within the patch tolerance of the box's face are the corners of the patch. The
verdicts follow from Bicchi's Corollary 1 (a prehensile grasp with G of full rank is force
closure) with the controllable internal forces F_hc = N(G) ∩ (R(KJ) + R(KGᵀ)) of Eq. (10)
built here from those corners, the finite-difference motion of the pads and the default
stiffness K = (I + J Jᵀ)⁻¹ (contact and joint springs of unit stiffness in series).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import dblquad
from scipy.spatial import ConvexHull

import prehensile as ph
from prehensile.errors import ContactError, InvalidInputError
from prehensile.hands.catalogue import bundled_dir
from prehensile.hands.contact_options import DEFAULT_TOLERANCE
from prehensile.model.contact import contact_patches

TOL = DEFAULT_TOLERANCE
#: coal's patch corners and the face planes agree to about its GJK tolerance (m).
COAL_EPS = 1e-9
#: The pads of the robot grippers: mesh vertices (float32 in the STL) against coal's (m).
MESH_EPS = 1e-7
#: A box face placed this far (m) from the nearest point of a pad: within TOL, touching.
GAP = 0.5 * TOL
#: Verdicts are tested this factor on either side of a friction threshold μ*.
THRESHOLD_MARGIN = 1.25
#: Finite-difference step in q (m or rad) for the motion of a pad's corners.
FD_STEP = 1e-7


# ----------------------------------------------------------------- the parallel jaw


def jaw_faces() -> dict[str, dict[str, object]]:
    """Each jaw's inner face from the URDF: x as a function of q, its y and z extents.

    A jaw's collision box (size s, origin o in its link) moves with its prismatic joint
    (origin x0, axis a): the face towards the other jaw sits at x0 + a q + o_x + a s_x / 2.
    """
    root = ET.parse(bundled_dir() / "parallel_jaw.urdf").getroot()
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}  # type: ignore[union-attr]
    out = {}
    for link in root.iter("link"):
        name = link.get("name")
        if name not in ("left_jaw", "right_jaw"):
            continue
        box = link.find("collision/geometry/box")
        size = np.array(box.get("size").split(), dtype=float)  # type: ignore[union-attr]
        origin = np.array(link.find("collision/origin").get("xyz").split(), dtype=float)  # type: ignore[union-attr]
        joint = joints[name]
        x0 = float(joint.find("origin").get("xyz").split()[0])  # type: ignore[union-attr]
        a = float(joint.find("axis").get("xyz").split()[0])  # type: ignore[union-attr]
        out[name] = {
            "x": lambda q, x0=x0, a=a, o=origin[0], s=size[0]: x0 + a * q + o + a * s / 2,
            "normal": np.array([a, 0.0, 0.0]),  # into the object: the way the jaw closes
            "y": (origin[1] - size[1] / 2, origin[1] + size[1] / 2),
            "z": (origin[2] - size[2] / 2, origin[2] + size[2] / 2),
        }
    return out


JAWS = jaw_faces()


def overlap_rectangle(jaw: str, box: ph.Box) -> np.ndarray:
    """The corners of the overlap of the jaw's face and the box's face that meets it."""
    face = JAWS[jaw]
    n = face["normal"]
    x = float(box.position[0] - n[0] * box.size[0] / 2)  # the box face the jaw meets
    y0 = max(face["y"][0], box.position[1] - box.size[1] / 2)
    y1 = min(face["y"][1], box.position[1] + box.size[1] / 2)
    z0 = max(face["z"][0], box.position[2] - box.size[2] / 2)
    z1 = min(face["z"][1], box.position[2] + box.size[2] / 2)
    return np.array([[x, y, z] for y in (y0, y1) for z in (z0, z1)])


def same_points(a: np.ndarray, b: np.ndarray, eps: float) -> bool:
    """Whether two point sets are equal up to order, each point within eps."""
    if len(a) != len(b):
        return False
    used: set[int] = set()
    for p in a:
        d = np.linalg.norm(b - p, axis=1)
        j = int(np.argmin(d))
        if d[j] > eps or j in used:
            return False
        used.add(j)
    return True


@pytest.fixture(scope="module")
def jaw() -> ph.Hand:
    return ph.load_hand("parallel_jaw")


# Box sizes and positions: the face inside the pad, overhanging it in y, in z.
BOXES = [
    ([0.06, 0.04, 0.04], [0.0, 0.0, 0.0]),
    ([0.06, 0.04, 0.06], [0.0, 0.01, 0.005]),
    ([0.06, 0.11, 0.03], [0.0, 0.0, -0.01]),  # clear of the palm (y <= -0.06)
]


@pytest.mark.parametrize("size, position", BOXES)
def test_the_jaw_closing_on_a_box_gives_the_overlap_rectangles(jaw, size, position) -> None:
    box = ph.Box(size, position=position)
    result = jaw.close([0.0], box)
    assert result.all_touched
    patches = {p.link: p for p in result.contacts.patches}
    assert sorted(patches) == ["left_jaw", "right_jaw"] and len(result.contacts) == 8
    for name, patch in patches.items():
        expected = overlap_rectangle(name, box)
        assert len(patch) == 4 and same_points(patch.vertices, expected, COAL_EPS)
        assert np.allclose(patch.normal, JAWS[name]["normal"], atol=1e-12)
        sides = np.ptp(expected, axis=0)
        assert patch.area == pytest.approx(sides[1] * sides[2], rel=1e-9)
        assert np.allclose(patch.centroid, expected.mean(axis=0), atol=COAL_EPS)
        # The jaw's face stopped within the tolerance of the box's face.
        gap = JAWS[name]["normal"][0] * (expected[0, 0] - JAWS[name]["x"](result.q[0]))
        assert 0.0 <= gap <= TOL + COAL_EPS
        for d in result.contacts:
            if d.link == name:
                assert d.contact.patch == name and d.distance == pytest.approx(gap, abs=1e-9)
                assert d.hand_point[0] == pytest.approx(JAWS[name]["x"](result.q[0]), abs=1e-9)


def test_a_hull_or_a_convex_mesh_of_the_box_gives_the_same_rectangles(jaw, tmp_path) -> None:
    """The box as a ConvexHull or a convex STL: the same faces, the same patches. A mesh
    used as triangles (not convex) has no patches from coal: one point per jaw."""
    trimesh = pytest.importorskip("trimesh")
    size = (0.06, 0.04, 0.04)
    box = ph.Box(size)
    corners = [[x, y, z] for x in (-0.03, 0.03) for y in (-0.02, 0.02) for z in (-0.02, 0.02)]
    path = tmp_path / "box.stl"
    trimesh.creation.box(size).export(path)
    for obj in (ph.ConvexHull(corners), ph.Mesh(path, convex=True)):
        patches = jaw.close([0.0], obj).contacts.patches
        assert len(patches) == 2
        for p in patches:
            assert same_points(p.vertices, overlap_rectangle(str(p.link), box), COAL_EPS)
    triangles = jaw.close([0.0], ph.Mesh(path, convex=False)).contacts
    assert triangles.patches == () and len(triangles) == 2


def stacked_normals(contacts: list[ph.Contact]) -> np.ndarray:
    return np.concatenate([c.normal for c in contacts])


def grasp_matrix(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """G of point contacts with friction (forces, moments about origin), built here."""
    blocks = []
    for p in points:
        r = p - origin
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        blocks.append(np.vstack([np.eye(3), skew]))
    return np.hstack(blocks)


@pytest.mark.parametrize("mu", [1e-3, 0.05, 0.5, 2.0])
def test_the_jaws_squeeze_is_force_closure_for_every_friction(jaw, mu) -> None:
    """Corollary 1 on the parallel jaw's eight vertices, for every μ > 0.

    The left patch's four corners r_j and the right patch's four corners r_j' are the same
    rectangle translated along x (the jaws' faces are congruent and the box sits between
    them), with normals n = +x and −x. Let p* put the unit force n_j on every vertex.

    * p* ∈ N(G): Σ n_j = 4x − 4x = 0, and Σ r_j × n_j = 4 (c − c') × x = 0 since the two
      centroids c, c' differ by a vector along x.
    * p* is controllable: each vertex moves with its jaw, at +x or −x per unit q, so the
      hand Jacobian is J = p* (a column), and K J = (I + J Jᵀ)⁻¹ J = J / (1 + ‖J‖²) ∝ p*:
      p* ∈ R(K J) ⊂ F_hc.
    * p* is strictly inside every cone: α‖n‖ − nᵀn = α − 1 < 0 for every μ > 0.
    * G has full rank 6: three non-collinear point contacts with friction already do.

    So the grasp is prehensile, and force closure by Corollary 1, for every μ > 0; the one
    DoF's squeeze (h = 1) is p* itself.
    """
    box = ph.Box([0.06, 0.04, 0.04])
    result = jaw.close([0.0], box, friction=mu)
    contacts = result.contacts.contacts
    corners = np.vstack([overlap_rectangle(j, box) for j in ("left_jaw", "right_jaw")])
    G = grasp_matrix(corners, box.position)
    normals = np.repeat([JAWS["left_jaw"]["normal"], JAWS["right_jaw"]["normal"]], 4, axis=0)
    p_star = normals.reshape(-1)
    assert np.linalg.matrix_rank(G) == 6
    assert np.allclose(G @ p_star, 0.0, atol=1e-15)
    J = p_star[:, None]
    K = np.linalg.inv(np.eye(24) + J @ J.T)
    assert np.linalg.matrix_rank(np.hstack([K @ J, p_star[:, None]]), tol=1e-12) == 1
    alpha = 1.0 / math.hypot(1.0, mu)
    assert alpha - 1.0 < 0.0

    g = jaw.grasp(result.q, contacts, object_origin=box.position, obj=box)
    assert (g.rank_G, g.h) == (6, 1)
    # The code's one squeeze is p* (the detector's vertex order is its own).
    e = g.E[:, 0]
    assert abs(e @ stacked_normals(contacts)) == pytest.approx(np.linalg.norm(p_star), rel=1e-9)
    fc = ph.force_closure(g)
    assert fc.is_force_closure and fc.check()


def test_a_sphere_in_the_jaw_gives_one_point_per_jaw(jaw) -> None:
    r = 0.02
    result = jaw.close([0.0], ph.Sphere(r))
    assert result.contacts.patches == () and len(result.contacts) == 2
    for d in result.contacts:
        n = JAWS[d.link]["normal"]
        assert np.allclose(d.point, -r * n, atol=COAL_EPS)  # the sphere's point facing the jaw
        assert np.allclose(d.normal, n, atol=1e-9) and d.contact.patch is None


@pytest.mark.parametrize("z", [0.0, 0.01])
def test_a_cylinder_side_touches_at_the_middle_of_its_line(jaw, z) -> None:
    """A cylinder (axis z, length 3 cm) on the pads: the line it touches along runs over
    z ∈ [z − 0.015, z + 0.015] ∩ [pad z range]; one point, at that line's midpoint."""
    r, length = 0.015, 0.03
    result = jaw.close([0.0], ph.Cylinder(r, length, position=[0.0, 0.0, z]))
    assert result.contacts.patches == () and len(result.contacts) == 2
    for d in result.contacts:
        lo = max(JAWS[d.link]["z"][0], z - length / 2)
        hi = min(JAWS[d.link]["z"][1], z + length / 2)
        n = JAWS[d.link]["normal"]
        assert np.allclose(d.point, [-r * n[0], 0.0, (lo + hi) / 2], atol=COAL_EPS)
        assert np.allclose(d.normal, n, atol=1e-9)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_cylinder_cap_is_a_face(jaw, sign) -> None:
    """A cylinder lying along x presses its caps on the pads: the patch is the cap's circle
    (radius inside the pad), sampled as a regular polygon, on the plane of the cap."""
    r, length = 0.015, 0.06
    R = np.array([[0.0, 0.0, sign], [0.0, 1.0, 0.0], [-sign, 0.0, 0.0]])  # its axis along ±x
    result = jaw.close([0.0], ph.Cylinder(r, length, rotation=R))
    patches = result.contacts.patches
    assert len(patches) == 2
    for p in patches:
        n = JAWS[str(p.link)]["normal"]
        assert len(p) >= 8
        assert np.allclose(p.vertices[:, 0], -n[0] * length / 2, atol=COAL_EPS)
        assert np.allclose(np.hypot(p.vertices[:, 1], p.vertices[:, 2]), r, atol=COAL_EPS)
        k = len(p)  # a regular k-gon inscribed in the circle
        assert p.area == pytest.approx(0.5 * k * r**2 * math.sin(2 * math.pi / k), rel=1e-9)


def test_single_point_and_soft_finger_options(jaw) -> None:
    box = ph.Box([0.06, 0.04, 0.03])
    q = [JAWS["right_jaw"]["x"](0.0) - 0.03 - GAP]  # both faces GAP from the box
    point = jaw.find_contacts(q, box, patches="point")
    assert len(point) == 2 and point.patches == ()
    for d in point:  # one point of the overlap rectangle, no more
        corners = overlap_rectangle(d.link, box)
        assert d.point[0] == pytest.approx(corners[0, 0], abs=COAL_EPS)
        lo, hi = corners.min(axis=0) - COAL_EPS, corners.max(axis=0) + COAL_EPS
        assert np.all(lo[1:] <= d.point[1:]) and np.all(d.point[1:] <= hi[1:])
    mu = 0.4
    soft = jaw.find_contacts(q, box, patches="soft_finger", friction=mu)
    assert len(soft) == 2 and soft.patches == ()
    # Mean distance from the centre of an a x b rectangle: with A = a/2, B = b/2, d = √(A²+B²),
    # ∫∫ over one quadrant of √(x²+y²) = (2ABd + A³ ln((B+d)/A) + B³ ln((A+d)/B)) / 6, so
    # ρ̄ = 4 · that / (ab).
    a, b = 0.04, 0.03
    A, B = a / 2, b / 2
    d = math.hypot(A, B)
    quadrant = (2 * A * B * d + A**3 * math.log((B + d) / A) + B**3 * math.log((A + d) / B)) / 6
    rho = 4 * quadrant / (a * b)
    for c in soft.contacts:
        corners = overlap_rectangle(str(c.link), box)
        assert c.model == "soft_finger" and c.friction == mu
        assert np.allclose(c.position, corners.mean(axis=0), atol=COAL_EPS)
        assert c.torsional_friction == pytest.approx(mu * rho, rel=1e-9)
    g = jaw.grasp(q, soft.contacts, object_origin=box.position)
    assert g.rank_G == 6 and ph.force_closure(g).is_force_closure


def test_patches_come_through_the_contact_report_and_the_grasp(jaw) -> None:
    box = ph.Box([0.06, 0.04, 0.04])
    report = jaw.close([0.0], box).contacts
    text = report.summary()
    assert text.count("patch of 4 vertices") == 2 and "vertex left_jaw[3]" in text
    assert [c.name for c in report.patches[0].contacts] == [f"left_jaw[{j}]" for j in range(4)]
    assert [p.name for p in contact_patches(report.contacts)] == ["left_jaw", "right_jaw"]


# ----------------------------------------------------------------- ContactPatch itself


def patch_of(points, normal=(0.0, 0.0, 1.0), name="p") -> ph.ContactPatch:
    return ph.ContactPatch(
        name, tuple(ph.Contact(p, normal, name=name, patch=name) for p in points)
    )


def test_patch_geometry_against_quadrature() -> None:
    """Area, centroid and mean radius of an irregular convex pentagon against scipy.

    Each integral is a sum over the triangles (v0, v_k, v_k+1), each mapped from the unit
    triangle u, v ≥ 0, u + v ≤ 1 (Jacobian: twice the triangle's area).
    """
    corners = np.array([[0.0, 0.0], [0.04, -0.005], [0.05, 0.02], [0.02, 0.035], [-0.01, 0.02]])
    patch = patch_of([[x, y, 0.3] for x, y in corners])

    def integral(f) -> float:
        total = 0.0
        for k in range(1, len(corners) - 1):
            a, b, c = corners[0], corners[k], corners[k + 1]
            ab, ac = b - a, c - a
            jac = abs(float(ab[0] * ac[1] - ab[1] * ac[0]))
            total += (
                jac
                * dblquad(
                    lambda v, u, a=a, b=b, c=c: f(*(a + u * (b - a) + v * (c - a))),
                    0.0,
                    1.0,
                    0.0,
                    lambda u: 1.0 - u,
                    epsabs=1e-14,
                    epsrel=1e-11,
                )[0]
            )
        return total

    area = integral(lambda x, y: 1.0)
    assert patch.area == pytest.approx(area, rel=1e-10)
    assert patch.area == pytest.approx(ConvexHull(corners).volume, rel=1e-12)
    cx, cy = integral(lambda x, y: x) / area, integral(lambda x, y: y) / area
    assert np.allclose(patch.centroid, [cx, cy, 0.3], atol=1e-12)
    rho = integral(lambda x, y: math.hypot(x - cx, y - cy)) / area
    assert patch.mean_radius == pytest.approx(rho, rel=1e-8)
    # Orientation does not matter.
    assert patch_of([[x, y, 0.3] for x, y in corners[::-1]]).mean_radius == pytest.approx(
        patch.mean_radius, rel=1e-12
    )


def test_segment_and_point_patches() -> None:
    segment = patch_of([[0.0, 0.0, 0.0], [0.03, 0.04, 0.0]])
    assert segment.area == 0.0 and np.allclose(segment.centroid, [0.015, 0.02, 0.0])
    assert segment.mean_radius == pytest.approx(0.05 / 4)  # mean |s| over [−L/2, L/2]
    soft = segment.soft_finger(0.5)
    assert soft.torsional_friction == pytest.approx(0.5 * 0.05 / 4)
    point = patch_of([[0.0, 0.0, 0.0]])
    assert point.mean_radius == 0.0
    with pytest.raises(ContactError, match="single point"):
        point.soft_finger(0.5)


def test_bad_patches_are_refused() -> None:
    with pytest.raises(ContactError, match="different normals"):
        ph.ContactPatch("p", (ph.Contact([0, 0, 0], [0, 0, 1]), ph.Contact([1, 0, 0], [0, 1, 0])))
    with pytest.raises(ContactError, match="several links"):
        ph.ContactPatch(
            "p", (ph.Contact([0, 0, 0], [0, 0, 1], link="a"), ph.Contact([1, 0, 0], [0, 0, 1]))
        )
    with pytest.raises(ContactError, match="needs one or more"):
        ph.ContactPatch("p", ())
    with pytest.raises(ContactError, match="3-D"):
        ph.ContactPatch("p", (ph.Contact([0, 0], [0, 1]),))
    with pytest.raises(ContactError, match="patch must be"):
        ph.Contact([0, 0, 0], [0, 0, 1], patch=3)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="friction > 0"):
        ph.ContactOptions(patches="soft_finger", friction=0.0)
    with pytest.raises(ContactError, match="friction is not a number"):  # not numpy's error
        ph.ContactOptions(patches="soft_finger", friction=np.array([0.0, 1.0]))  # type: ignore[arg-type]


# ----------------------------------------------------------------- PR2 and TALOS


def pad_meshes(hand: ph.Hand, q: np.ndarray) -> dict[str, np.ndarray]:
    """Each fingertip's collision mesh (the file its URDF names, read with trimesh) in the
    world, at q: the convex hull's vertices placed where Pinocchio places the geometry."""
    trimesh = pytest.importorskip("trimesh")
    cm = hand.collision_model
    data, gdata = hand.model.createData(), cm.createData()
    pin.updateGeometryPlacements(hand.model, data, cm, gdata, hand.q_full(q))
    out = {}
    for i, g in enumerate(cm.geometryObjects):
        link = hand.model.frames[g.parentFrame].name
        if link in hand.fingertips:
            V = trimesh.load(g.meshPath, force="mesh").convex_hull.vertices * g.meshScale
            M = gdata.oMg[i]
            out[link] = V @ M.rotation.T + M.translation
    return out


def local_points(hand: ph.Hand, q: np.ndarray, link: str, points: np.ndarray) -> np.ndarray:
    T = hand.link_placement(q, link)
    return (points - T[:3, 3]) @ T[:3, :3]


def expected_patch(W: np.ndarray, face_y: float, depth: float) -> np.ndarray:
    """The corners of a pad's patch on the face y = face_y of a box larger than the pad.

    The pad (on one side of y = 0, facing it) reaches the face with its vertices of least
    ``|y|``; its support set is its hull vertices within ``depth`` of that, projected onto
    the face; their convex polygon (or segment) is the patch, the face containing it.
    """
    away = np.abs(W[:, 1])  # how far each vertex stays from the mid-plane y = 0
    support = W[away <= away.min() + depth][:, [0, 2]]
    if len(support) >= 3:
        support = support[ConvexHull(support).vertices]
    elif len(support) == 2 and np.linalg.norm(support[1] - support[0]) == 0:
        support = support[:1]
    return np.column_stack([support[:, 0], np.full(len(support), face_y), support[:, 1]])


GRIPPERS = {"pr2_gripper": np.array([0.3]), "talos_left_gripper": np.array([-0.36])}


@pytest.mark.parametrize("name", list(GRIPPERS))
@pytest.mark.parametrize("depth", [TOL, 7e-4])
def test_robot_gripper_patches_and_verdicts_by_hand(name: str, depth: float) -> None:
    """The pads of PR2 and TALOS on a box face: the patch corners from the pad's mesh, and
    the verdict from F_hc built here.

    The box's faces y = ±w are put GAP from the nearest point of the pads (which face ∓y),
    its other faces far beyond the pads: each pad's patch is its support set within the
    patch tolerance, projected onto the face (:func:`expected_patch`). With the corners r_k
    and normals n_k = ∓y, G (forces, moments about the box's centre) is built here; J from
    the corners' finite-difference motion with their pads; K = (I + J Jᵀ)⁻¹. F_hc =
    N(G) ∩ (R(KJ) + R(KGᵀ)) is one-dimensional (one motor): its vector p pushes every
    corner the same way along its normal or every one the other, and ±p is strictly
    inside every cone exactly when μ > μ* = max_k ‖p_k,t‖ / p_k,n. With G of rank 6, the
    grasp is force closure exactly then (Corollary 1): the code's verdict at μ* × 1.25 and
    μ* / 1.25.
    """
    hand = ph.load_hand(name)
    q = GRIPPERS[name]
    meshes = pad_meshes(hand, q)
    side = {link: float(np.sign(W[:, 1].mean())) for link, W in meshes.items()}
    near = {link: float(np.abs(W[:, 1]).min()) for link, W in meshes.items()}
    # The pads are symmetric about y = 0: one half-width for the box.
    assert max(near.values()) - min(near.values()) < 1e-9
    half = min(near.values()) - GAP
    every = np.vstack(list(meshes.values()))
    box = ph.Box([0.2, 2 * half, 0.2], position=[every[:, 0].mean(), 0.0, every[:, 2].mean()])
    report = hand.find_contacts(q, box, links=list(hand.fingertips), patch_tolerance=depth)
    patches = {str(p.link): p for p in report.patches}
    assert sorted(patches) == sorted(hand.fingertips)
    corners, normals, owners = [], [], []
    for link, W in meshes.items():
        expected = expected_patch(W, side[link] * half, depth)
        normal = [0.0, -side[link], 0.0]  # into the box: towards y = 0
        assert same_points(patches[link].vertices, expected, MESH_EPS), link
        assert np.allclose(patches[link].normal, normal, atol=1e-12)
        corners += list(expected)
        normals += [normal] * len(expected)
        owners += [link] * len(expected)
    P, N = np.array(corners), np.array(normals)
    m = 3 * len(P)
    G = grasp_matrix(P, box.position)
    assert np.linalg.matrix_rank(G) == 6
    # J: velocity of each corner, carried by its pad, per unit of the one DoF.
    J = np.zeros((m, 1))
    for k, (p, link) in enumerate(zip(P, owners, strict=True)):
        local = local_points(hand, q, link, p[None])[0]
        moved = []
        for dq in (FD_STEP, -FD_STEP):
            T = hand.link_placement(q + dq, link)
            moved.append(T[:3, :3] @ local + T[:3, 3])
        J[3 * k : 3 * k + 3, 0] = (moved[0] - moved[1]) / (2 * FD_STEP)
    K = np.linalg.inv(np.eye(m) + J @ J.T)
    null_G = np.linalg.svd(G)[2][6:].T
    reach_basis = np.linalg.svd(np.hstack([K @ J, K @ G.T]), full_matrices=False)[0]
    # F_hc: the vectors N a = R b, from the null space of [N, −R].
    stacked = np.hstack([null_G, -reach_basis])
    s = np.linalg.svd(stacked)[1]
    k_null = stacked.shape[1] - int(np.sum(s > 1e-10 * s[0]))
    assert k_null == 1
    a = np.linalg.svd(stacked)[2][-1][: null_G.shape[1]]
    p = (null_G @ a).reshape(-1, 3)
    pn = np.einsum("ij,ij->i", p, N)
    assert np.all(pn > 0) or np.all(pn < 0)  # every corner squeezed, the same way
    tangential = np.linalg.norm(p - pn[:, None] * N, axis=1)
    mu_star = float(np.max(tangential / np.abs(pn)))
    assert 0.0 < mu_star < 0.2
    for mu, closes in ((mu_star * THRESHOLD_MARGIN, True), (mu_star / THRESHOLD_MARGIN, False)):
        found = hand.find_contacts(
            q, box, links=list(hand.fingertips), patch_tolerance=depth, friction=mu
        )
        g = hand.grasp(q, found.contacts, object_origin=box.position)
        assert (g.rank_G, g.h) == (6, 1)
        fc = ph.force_closure(g)
        assert fc.is_force_closure is closes, (mu, mu_star)
        assert fc.check()


def test_the_pr2_points_of_a_face_are_not_force_closure_its_patches_are() -> None:
    """The two witness points alone are two point contacts: rank G = 5, never force closure
    (the rotation about their line is free); the patches close it at a friction far below."""
    hand = ph.load_hand("pr2_gripper")
    q = GRIPPERS["pr2_gripper"]
    meshes = pad_meshes(hand, q)
    w = min(float(np.min(np.abs(W[:, 1]))) for W in meshes.values())
    every = np.vstack(list(meshes.values()))
    centre = [every[:, 0].mean(), 0.0, every[:, 2].mean()]
    box = ph.Box([0.2, 2 * (w - GAP), 0.2], position=centre)
    links = list(hand.fingertips)
    point = hand.find_contacts(q, box, links=links, patches="point", friction=0.3)
    g = hand.grasp(q, point.contacts, object_origin=box.position)
    assert np.linalg.matrix_rank(g.G) == 5 and not ph.force_closure(g).is_force_closure
    patch = hand.find_contacts(q, box, links=links, friction=0.1)
    g = hand.grasp(q, patch.contacts, object_origin=box.position)
    assert np.linalg.matrix_rank(g.G) == 6 and ph.force_closure(g).is_force_closure


# ----------------------------------------------------------------- reports and snapshots


def jaw_box_grasp(jaw: ph.Hand) -> tuple[ph.Grasp, ph.Box]:
    box = ph.Box([0.06, 0.04, 0.04])
    result = jaw.close([0.0], box, friction=0.3)
    return jaw.grasp(result.q, result.contacts.contacts, object_origin=box.position, obj=box), box


def test_the_snapshot_draws_each_patch_and_its_vertex_cones(jaw) -> None:
    umsgpack = pytest.importorskip("umsgpack")
    from prehensile.outputs.snapshot import grasp_scene
    from prehensile.outputs.snapshot.drawing import PATCH_LIFT

    g, box = jaw_box_grasp(jaw)
    scene = grasp_scene(ph.analyse(g))
    commands = [umsgpack.unpackb(c) for c in scene.recorder.commands()]
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    for k, name in enumerate(("left_jaw", "right_jaw")):
        outline = objects[f"/meshcat/patches/{k}/outline"]
        assert outline["object"]["type"] == "LineLoop"
        data = outline["geometries"][0]["data"]["attributes"]["position"]["array"]
        drawn = np.frombuffer(data.data, np.float32).reshape(-1, 3).astype(float)
        # The overlap rectangle, sunk PATCH_LIFT grasp radii into the box along the normal.
        sunk = overlap_rectangle(name, box) + PATCH_LIFT * scene.radius * JAWS[name]["normal"]
        assert same_points(drawn, sunk, 1e-7)  # float32 coordinates
        assert f"/meshcat/patches/{k}/fill" in objects
    for i in range(8):  # every vertex is a contact with its cone
        assert f"/meshcat/contacts/{i}/cone" in objects
    assert "2 patches: left_jaw (4 vertices, 16 cm²), right_jaw (4 vertices, 16 cm²)" in (
        scene.legend
    )


@pytest.fixture(scope="module")
def cli():
    from cli_processes import CliProcesses

    processes = CliProcesses()
    yield processes
    processes.close()


def test_the_command_line_reports_the_patches(cli, tmp_path) -> None:
    """Contacts given by link alone find the jaws' patches; JSON and text name them."""
    import yaml

    grasp = {
        "name": "jaw_patches",
        "hand": "parallel_jaw",
        "q": [float(JAWS["right_jaw"]["x"](0.0) - 0.03 - GAP)],  # both faces GAP from the box
        "friction": 0.3,
        "contacts": [{"link": "left_jaw"}, {"link": "right_jaw"}],
        "object": {"shape": "box", "size": [0.06, 0.04, 0.04]},
    }
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(grasp))
    as_json, as_text = cli.run_many([["analyse", path, "--json", "-"], ["analyse", path]])
    assert as_json.returncode == 0, as_json.stderr
    report = json.loads(as_json.stdout)
    box = ph.Box([0.06, 0.04, 0.04])
    assert [p["name"] for p in report["patches"]] == [
        "contacts[0]:left_jaw",
        "contacts[1]:right_jaw",
    ]
    for entry, jaw_name in zip(report["patches"], ("left_jaw", "right_jaw"), strict=True):
        points = np.array([report["contacts"][i]["position"] for i in entry["contacts"]])
        assert len(points) == 4 and same_points(points, overlap_rectangle(jaw_name, box), COAL_EPS)
        assert entry["area"] == pytest.approx(0.04 * 0.04, rel=1e-9)
        assert all(report["contacts"][i]["patch"] == entry["name"] for i in entry["contacts"])
    assert report["force_closure"]["is_force_closure"] is True  # Corollary 1, any μ > 0
    assert as_text.returncode == 0, as_text.stderr
    assert as_text.stdout.count("patch       contacts[") == 2
    assert "4 vertices, area 0.0016 m²" in as_text.stdout
