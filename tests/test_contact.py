"""Contacts and the grasp matrix: conventions of Eqs. (1), (2), (7) and (11)."""

import numpy as np
import pytest

import prehensile as ph


def test_alpha_is_cosine_of_cone_half_angle():
    # Example 6: 45° cones, μ = 1, α = √2/2.
    assert ph.Contact([0, 0, 0], [0, 0, 1], friction=1.0).alpha == pytest.approx(np.sqrt(2) / 2)
    mu = 0.3
    half_angle = np.arctan(mu)
    assert ph.Contact([0, 0, 0], [1, 0, 0], friction=mu).alpha == pytest.approx(np.cos(half_angle))


def test_normal_is_normalised():
    c = ph.Contact([1, 2, 3], [0, 0, 5])
    np.testing.assert_allclose(c.normal, [0, 0, 1])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"position": [0, 0, 0], "normal": [0, 0, 0]}, "normal"),
        ({"position": [0, 0, 0], "normal": [0, np.nan, 1]}, "not finite"),
        ({"position": [0, np.inf, 0], "normal": [0, 0, 1]}, "position"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "friction": -0.1}, "negative"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "friction": float("nan")}, "friction"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "model": "sticky"}, "sticky"),
        ({"position": [0, 0, 0], "normal": [0, 1]}, "coordinates"),
        ({"position": [0, 0, 0, 1], "normal": [0, 0, 1, 0]}, "coordinates"),
        ({"position": "abc", "normal": [0, 0, 1]}, "position"),
        ({"position": [0, 0, 0], "normal": [0, 0, 1], "model": "soft_finger"}, "torsional"),
        (
            {
                "position": [0, 0],
                "normal": [0, 1],
                "model": "soft_finger",
                "friction": 1,
                "torsional_friction": 0.01,
            },
            "3-D",
        ),
    ],
)
def test_bad_contacts_are_refused_with_their_name(kwargs, message):
    with pytest.raises(ph.ContactError, match=message) as info:
        ph.Contact(name="thumb", **kwargs)
    assert "thumb" in str(info.value)


def test_contact_error_is_a_prehensile_error_and_value_error():
    with pytest.raises(ph.PrehensileError):
        ph.Contact([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError):
        ph.Contact([0, 0, 0], [0, 0, 0])


def test_grasp_matrix_maps_forces_to_wrenches(rng):
    # Eq. (7): w = G p with w = (Σ f_i; Σ (c_i - o) × f_i), built here with np.cross.
    origin = rng.normal(size=3)
    contacts = [ph.Contact(rng.normal(size=3), rng.normal(size=3)) for _ in range(4)]
    G = ph.grasp_matrix(contacts, origin)
    forces = rng.normal(size=(4, 3))
    expected = np.concatenate(
        [
            forces.sum(axis=0),
            sum(np.cross(c.position - origin, f) for c, f in zip(contacts, forces)),
        ]
    )
    np.testing.assert_allclose(G @ forces.ravel(), expected, atol=1e-12)


def test_grasp_matrix_transpose_gives_contact_velocities(rng):
    # Eq. (2)-(3): ċ_i = v + ω × c_i = G_iᵀ u.
    contacts = [ph.Contact(rng.normal(size=3), [0, 0, 1]) for _ in range(3)]
    G = ph.grasp_matrix(contacts)
    v, w = rng.normal(size=3), rng.normal(size=3)
    velocities = (G.T @ np.concatenate([v, w])).reshape(3, 3)
    for c, vel in zip(contacts, velocities):
        np.testing.assert_allclose(vel, v + np.cross(w, c.position), atol=1e-12)


def test_frictionless_and_soft_finger_columns(rng):
    c = rng.normal(size=3)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    frictionless = ph.grasp_matrix([ph.Contact(c, n, model="frictionless")])
    np.testing.assert_allclose(frictionless[:, 0], np.concatenate([n, np.cross(c, n)]))
    soft = ph.grasp_matrix(
        [ph.Contact(c, n, friction=0.5, model="soft_finger", torsional_friction=0.01)]
    )
    assert soft.shape == (6, 4)
    # the fourth component is a pure moment about the normal
    np.testing.assert_allclose(soft[:, 3], np.concatenate([np.zeros(3), n]))


def test_planar_grasp_matrix(rng):
    contacts = [ph.Contact(rng.normal(size=2), rng.normal(size=2)) for _ in range(3)]
    G = ph.grasp_matrix(contacts)
    assert G.shape == (3, 6)
    f = rng.normal(size=(3, 2))
    moment = sum(c.position[0] * fi[1] - c.position[1] * fi[0] for c, fi in zip(contacts, f))
    np.testing.assert_allclose(G @ f.ravel(), [*f.sum(axis=0), moment], atol=1e-12)


def test_mixed_planar_and_spatial_contacts_are_refused():
    with pytest.raises(ph.ContactError, match="mix"):
        ph.grasp_matrix([ph.Contact([0, 0], [1, 0]), ph.Contact([0, 0, 0], [1, 0, 0])])


def test_constraint_matrix_of_paper_example_2():
    # Example 2 as printed (n2 restored from the figure: n2 = [1 0]).
    s = np.sqrt(2) / 2
    points = [[-1, 0], [-s, -s], [0, -1], [1, 0]]
    normals = [[1, 0], [1, 0], [0, 1], [-1, 0]]
    expected = [[1, 1, 0, -1], [0, 0, 1, 0], [0, s, 0, 0]]
    np.testing.assert_allclose(ph.constraint_matrix(points, normals), expected, atol=1e-15)


def test_constraint_matrix_of_paper_example_3():
    r3 = np.sqrt(3) / 2
    points = [[-1, 0], [-0.5, -r3], [0.5, -r3]]
    normals = [[1, 0], [0.5, r3], [-0.5, r3]]
    expected = [[1, 0.5, -0.5], [0, r3, r3], [0, 0, 0]]
    np.testing.assert_allclose(ph.constraint_matrix(points, normals), expected, atol=1e-15)


def test_constraint_matrix_equals_frictionless_grasp_matrix(rng):
    pts, nrm = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    contacts = [ph.Contact(p, n, model="frictionless") for p, n in zip(pts, nrm)]
    origin = rng.normal(size=3)
    np.testing.assert_allclose(
        ph.constraint_matrix(pts, nrm, origin), ph.grasp_matrix(contacts, origin), atol=1e-12
    )
    grasp = ph.Grasp.from_matrices(contacts, object_origin=origin)
    np.testing.assert_allclose(ph.constraint_matrix(grasp), grasp.G, atol=1e-12)


@pytest.mark.parametrize(
    ("points", "normals", "message"),
    [
        ([[0, 0, 0]], [[0, 0, 0]], "normals\\[0\\]"),
        ([[0, 0, np.nan]], [[0, 0, 1]], "points\\[0\\]"),
        ([[0, 0, 0], [1, 1, 1]], [[0, 0, 1]], "shape"),
        ([[0, 0, 0, 0]], [[0, 0, 1, 0]], "n x 3"),
    ],
)
def test_constraint_matrix_bad_input(points, normals, message):
    with pytest.raises(ph.InvalidInputError, match=message):
        ph.constraint_matrix(points, normals)
