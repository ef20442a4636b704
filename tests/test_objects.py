"""Objects: coal geometry conventions, poses, hulls, meshes, bad input.

Expected distances are closed forms of the shapes (a probe sphere against a face, a side, a
cap), computed here from the dimensions, never read back from the code under test.
"""

import re
from pathlib import Path

import coal
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import prehensile as ph
from prehensile.errors import InvalidInputError, MeshError, PrehensileError
from prehensile.hands.objects import winding_number

PROBE = 0.01  # radius of the probe sphere (m)


def gap(obj, point):
    """coal's signed distance from the object to a probe sphere centred at a world point."""
    res = coal.DistanceResult()
    probe = coal.Transform3s(np.eye(3), np.asarray(point, dtype=float))
    return coal.distance(
        obj.geometry, obj.transform, coal.Sphere(PROBE), probe, coal.DistanceRequest(), res
    )


@pytest.fixture
def pose():
    R = Rotation.from_euler("xyz", [0.3, -0.7, 1.1]).as_matrix()
    return np.array([0.1, -0.2, 0.3]), R


def test_sphere_distance_and_pose(pose):
    p, R = pose
    s = ph.Sphere(0.05, position=p, rotation=R)
    u = np.array([1.0, 2.0, -2.0]) / 3.0
    assert gap(s, p + 0.08 * u) == pytest.approx(0.08 - 0.05 - PROBE, abs=1e-9)
    T = s.pose
    assert (
        np.allclose(T[:3, :3], R) and np.allclose(T[:3, 3], p) and np.allclose(T[3], [0, 0, 0, 1])
    )
    assert s.shape == "sphere" and s.dimensions == {"radius": 0.05}
    assert s.vertices is None and s.faces is None


def test_box_edges_along_its_frame(pose):
    p, R = pose
    b = ph.Box([0.2, 0.4, 0.6], position=p, rotation=R)
    for axis, half in enumerate((0.1, 0.2, 0.3)):
        e = R[:, axis]
        assert gap(b, p + (half + 0.05) * e) == pytest.approx(0.05 - PROBE, abs=1e-9)
        assert gap(b, p - (half + 0.02) * e) == pytest.approx(0.02 - PROBE, abs=1e-9)
    assert b.dimensions == {"size": (0.2, 0.4, 0.6)}
    inside = p + R @ np.array([0.09, -0.19, 0.29])
    outside = p + R @ np.array([0.11, 0.0, 0.0])
    assert b.contains([inside, outside]).tolist() == [True, False]


def test_cylinder_axis_z_and_full_length(pose):
    p, R = pose
    c = ph.Cylinder(0.1, 0.6, position=p, rotation=R)
    # Side: radial distance 0.15 along the frame's x; cap: 0.35 along z, half length 0.3.
    assert gap(c, p + 0.15 * R[:, 0]) == pytest.approx(0.05 - PROBE, abs=1e-9)
    assert gap(c, p + 0.35 * R[:, 2]) == pytest.approx(0.05 - PROBE, abs=1e-9)
    assert c.contains([p + R @ [0.07, 0.07, 0.29], p + R @ [0.08, 0.08, 0.0]]).tolist() == [
        True,
        False,
    ]


def test_capsule_caps_beyond_length(pose):
    p, R = pose
    c = ph.Capsule(0.1, 0.6, position=p, rotation=R)
    # The cap's apex is at half length + radius = 0.4 along z.
    assert gap(c, p + 0.45 * R[:, 2]) == pytest.approx(0.05 - PROBE, abs=1e-9)
    assert gap(c, p + 0.15 * R[:, 1]) == pytest.approx(0.05 - PROBE, abs=1e-9)
    assert c.contains([p + R @ [0.0, 0.0, 0.39], p + R @ [0.08, 0.0, 0.37]]).tolist() == [
        True,
        False,
    ]


def test_penetration_is_negative(pose):
    p, R = pose
    b = ph.Box([0.2, 0.2, 0.2], position=p, rotation=R)
    # Probe centre 0.095 from the centre along x: its surface is 0.005 + PROBE inside.
    assert gap(b, p + 0.095 * R[:, 0]) == pytest.approx(-(0.005 + PROBE), abs=1e-6)


def test_convex_hull_drops_inner_points_and_orients_faces(pose):
    p, R = pose
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    pts = np.vstack([cube, [[0.5, 0.5, 0.5], [0.2, 0.3, 0.4]]])
    h = ph.ConvexHull(pts, position=p, rotation=R)
    assert len(h.vertices) == 8 and len(h.faces) == 12
    assert {tuple(v) for v in h.vertices} == {tuple(v) for v in cube}
    tri = h.vertices[h.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    outward = tri.mean(axis=1) - h.vertices.mean(axis=0)
    assert (np.einsum("ij,ij->i", normal, outward) > 0).all()
    # Divergence theorem: the oriented triangles enclose the unit volume.
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    assert volume == pytest.approx(1.0)
    centre = p + R @ [0.5, 0.5, 0.5]
    assert gap(h, centre + 0.7 * R[:, 1]) == pytest.approx(0.2 - PROBE, abs=1e-7)
    assert h.contains([centre, centre + 0.6 * R[:, 2]]).tolist() == [True, False]


def test_moved_keeps_shape_and_leaves_original():
    s = ph.Sphere(0.05)
    t = s.moved(position=[1.0, 0.0, 0.0])
    assert np.allclose(t.position, [1, 0, 0]) and np.allclose(s.position, 0)
    assert t.radius == 0.05
    assert gap(t, [1.2, 0.0, 0.0]) == pytest.approx(0.15 - PROBE, abs=1e-9)


@pytest.mark.parametrize(
    "make, culprit",
    [
        (lambda: ph.Sphere(-1.0), "radius"),
        (lambda: ph.Sphere(float("nan")), "radius"),
        (lambda: ph.Box([1.0, 0.0, 1.0]), "size"),
        (lambda: ph.Box([1.0, 1.0]), "size"),
        (lambda: ph.Cylinder(0.1, 0.0), "length"),
        (lambda: ph.Capsule("a", 1.0), "radius"),
        (lambda: ph.Sphere(0.1, position=[0.0, 0.0]), "position"),
        (lambda: ph.Sphere(0.1, position=[0.0, np.inf, 0.0]), "position"),
        (lambda: ph.Sphere(0.1, rotation=2 * np.eye(3)), "rotation"),
        (lambda: ph.Sphere(0.1, rotation=np.diag([1.0, 1.0, -1.0])), "rotation"),
        (lambda: ph.Sphere(0.1, rotation=np.eye(2)), "rotation"),
        (lambda: ph.ConvexHull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]), "span no volume"),
        (lambda: ph.ConvexHull([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), "n >= 4"),
    ],
)
def test_bad_input(make, culprit):
    with pytest.raises(InvalidInputError, match=culprit):
        make()


# ---------------------------------------------------------------- meshes

CUBE_OBJ = """# unit cube, corner at the origin, outward faces
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3
f 1 3 2
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""


def two_cubes_obj(path: Path) -> Path:
    """Two unit cubes side by side with a gap of 1 between them: not convex."""
    lines = CUBE_OBJ.splitlines()
    verts = [ln for ln in lines if ln.startswith("v ")]
    faces = [ln for ln in lines if ln.startswith("f ")]
    shifted = [
        "v "
        + " ".join(str(float(c) + (2.0 if i == 0 else 0.0)) for i, c in enumerate(v.split()[1:]))
        for v in verts
    ]
    second = ["f " + " ".join(str(int(i) + 8) for i in f.split()[1:]) for f in faces]
    path.write_text("\n".join([*verts, *shifted, *faces, *second]) + "\n")
    return path


def test_mesh_obj_convex_matches_box(tmp_path, pose):
    p, R = pose
    f = tmp_path / "cube_mm.obj"
    f.write_text(CUBE_OBJ)
    m = ph.Mesh(f, scale=0.1, position=p, rotation=R)  # a 0.1 m cube
    assert m.is_convex and m.shape == "mesh" and str(f) in m.dimensions["path"]
    assert len(m.vertices) == 8 and np.isclose(m.vertices.max(), 0.1)
    centre = p + R @ [0.05, 0.05, 0.05]
    assert gap(m, centre + 0.09 * R[:, 0]) == pytest.approx(0.04 - PROBE, abs=1e-7)
    assert gap(m, centre + 0.045 * R[:, 0]) == pytest.approx(-0.005 - PROBE, abs=1e-6)


def test_mesh_stl_round_trip(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    f = tmp_path / "box.stl"
    trimesh.creation.box((0.2, 0.4, 0.6)).export(f)
    m = ph.Mesh(f)
    assert m.is_convex
    assert gap(m, [0.0, 0.25, 0.0]) == pytest.approx(0.05 - PROBE, abs=1e-7)


def test_non_convex_mesh_inside_test(tmp_path):
    m = ph.Mesh(two_cubes_obj(tmp_path / "two.obj"))
    assert not m.is_convex
    pts = np.array([[0.5, 0.5, 0.5], [2.5, 0.5, 0.5], [1.5, 0.5, 0.5], [0.5, 0.5, 1.5]])
    assert m.contains(pts).tolist() == [True, True, False, False]
    w = winding_number(m.vertices, m.faces, pts)
    assert np.allclose(w, [1, 1, 0, 0], atol=1e-9)
    # Between the cubes, 0.5 from each: coal's distance is to the nearer face.
    assert gap(m, [1.5, 0.5, 0.5]) == pytest.approx(0.5 - PROBE, abs=1e-7)
    # Forcing the hull fills the gap between them.
    hull = ph.Mesh(tmp_path / "two.obj", convex=True)
    assert hull.is_convex and hull.contains([[1.5, 0.5, 0.5]]).tolist() == [True]


def test_mesh_missing_file(tmp_path):
    f = tmp_path / "nothing.stl"
    with pytest.raises(MeshError, match=r"nothing\.stl") as info:
        ph.Mesh(f)
    assert "not found" in str(info.value) and isinstance(info.value, PrehensileError)


@pytest.mark.parametrize(
    "name, text", [("garbage.stl", "this is not a mesh"), ("notes.txt", "1 2 3"), ("e.obj", "")]
)
def test_mesh_not_a_mesh(tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(MeshError, match=re.escape(name)):
        ph.Mesh(f)


def test_mesh_bad_scale(tmp_path):
    f = tmp_path / "cube.obj"
    f.write_text(CUBE_OBJ)
    with pytest.raises(InvalidInputError, match="scale"):
        ph.Mesh(f, scale=0.0)


def test_surface_normals(pose):
    p, R = pose
    b = ph.Box([0.2, 0.4, 0.6], position=p, rotation=R)
    assert np.allclose(b.surface_normal(p + R @ [0.05, 0.2, 0.1]), R[:, 1])
    assert b.surface_normal(p + R @ [0.1, 0.2, 0.1]) is None  # an edge
    c = ph.Cylinder(0.1, 0.6, position=p, rotation=R)
    side = np.array([0.06, 0.08, 0.1])
    assert np.allclose(c.surface_normal(p + R @ side), R @ [0.6, 0.8, 0.0])
    assert np.allclose(c.surface_normal(p + R @ [0.02, 0.0, -0.3]), -R[:, 2])
    assert c.surface_normal(p + R @ [0.1, 0.0, 0.3]) is None  # the rim
    k = ph.Capsule(0.1, 0.6, position=p, rotation=R)
    assert np.allclose(k.surface_normal(p + R @ [0.0, 0.06, 0.38]), R @ [0.0, 0.6, 0.8])
    s = ph.Sphere(0.1, position=p)
    assert np.allclose(s.surface_normal(p + np.array([0.0, 0.0, 0.1])), [0, 0, 1])
    cube = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    h = ph.ConvexHull(cube, position=p, rotation=R)
    assert np.allclose(h.surface_normal(p + R @ [0.3, 0.6, 1.0]), R[:, 2])
    assert h.surface_normal(p + R @ [1.0, 0.6, 1.0]) is None  # an edge
