"""Stiffness and the controllable internal forces of Eq. (10), against direct subspace algebra."""

import numpy as np
import problems
import pytest
import scipy.linalg as sla

import prehensile as ph


def subspace_intersection(U: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Oracle: orthonormal basis of R(U) ∩ R(V) from N([U, -V]) (scipy, no prehensile code)."""
    U, V = sla.orth(U), sla.orth(V)
    if U.shape[1] == 0 or V.shape[1] == 0:
        return np.zeros((U.shape[0], 0))
    null = sla.null_space(np.hstack([U, -V]), rcond=1e-9)
    if null.shape[1] == 0:
        return np.zeros((U.shape[0], 0))
    return sla.orth(U @ null[: U.shape[1]])


def projector(B: np.ndarray) -> np.ndarray:
    return B @ B.T


def random_contacts(rng, n, planar=False):
    k = 2 if planar else 3
    return [ph.Contact(rng.normal(size=k), rng.normal(size=k), friction=0.5) for _ in range(n)]


def example6(theta_deg: float):
    """Example 6 of the paper: contacts and J(θ) exactly as printed (tests/problems.py)."""
    points, normals, J, _ = problems.example6(theta_deg)
    return [ph.Contact(ci, ni, friction=1.0) for ci, ni in zip(points, normals)], J


@pytest.mark.parametrize("theta", [10.0, 40.0, 60.0, 100.0])
def test_example_6_has_one_controllable_internal_force_along_J(theta):
    contacts, J = example6(theta)
    g = ph.Grasp.from_matrices(contacts, J=J)
    # Paper: "the nullspace of the grasp matrix is three-dimensional, the controllable
    # internal force subspace is only one-dimensional ... E(θ) = J(θ)".
    assert (g.h0, g.h, g.is_defective) == (3, 1, True)
    cosine = abs(float(g.E[:, 0] @ J[:, 0])) / np.linalg.norm(J)
    assert cosine == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("n_dof", [1, 2, 3, 5, 9])
@pytest.mark.parametrize("planar", [False, True])
def test_E_matches_direct_intersection(rng, n_dof, planar):
    for _ in range(5):
        contacts = random_contacts(rng, 3, planar)
        G = ph.grasp_matrix(contacts)
        m = G.shape[1]
        J = rng.normal(size=(m, n_dof))
        K = ph.Stiffness(normal=2.0, tangential=0.5, joint=3.0).matrix(contacts, J)
        g = ph.Grasp.from_matrices(contacts, J=J, K=K)
        oracle = subspace_intersection(sla.null_space(G), np.hstack([K @ J, K @ G.T]))
        assert g.h == oracle.shape[1]
        np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-9)
        np.testing.assert_allclose(G @ g.E, 0, atol=1e-12)
        np.testing.assert_allclose(g.E.T @ g.E, np.eye(g.h), atol=1e-12)
        # passive ⊕ E = N(G), orthogonally
        np.testing.assert_allclose(g.E.T @ g.passive, 0, atol=1e-12)
        np.testing.assert_allclose(
            projector(g.E) + projector(g.passive), projector(sla.null_space(G)), atol=1e-9
        )


def test_rank_deficient_G_uses_the_intersection(rng):
    # Two point contacts: G is 6 x 6 of rank 5 (rotation about the line through them is free).
    contacts = random_contacts(rng, 2)
    G = ph.grasp_matrix(contacts)
    assert np.linalg.matrix_rank(G) == 5
    J = rng.normal(size=(6, 1))
    g = ph.Grasp.from_matrices(contacts, J=J)
    assert g.rank_G == 5
    oracle = subspace_intersection(sla.null_space(G), np.hstack([g.K @ J, g.K @ G.T]))
    assert g.h == oracle.shape[1]
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-9)


def test_full_row_rank_J_controls_every_internal_force(rng):
    contacts = random_contacts(rng, 4)
    J = rng.normal(size=(12, 16))
    g = ph.Grasp.from_matrices(contacts, J=J)
    assert g.h == g.h0 == 6 and not g.is_defective


def test_no_J_means_non_defective(rng):
    g = ph.Grasp.from_matrices(random_contacts(rng, 3))
    assert g.h == g.h0 == 3 and g.J is None


def test_isotropic_rigid_stiffness_is_a_scaled_identity(rng):
    contacts = random_contacts(rng, 2)
    K = ph.Stiffness(normal=4.0, tangential=4.0, joint=np.inf).matrix(
        contacts, rng.normal(size=(6, 2))
    )
    np.testing.assert_allclose(K, 4.0 * np.eye(6), atol=1e-12)


def test_contact_stiffness_is_anisotropic_along_the_normal(rng):
    c = ph.Contact([0, 0, 0], [0.0, 0.6, 0.8])
    K = ph.Stiffness(normal=10.0, tangential=1.0, joint=np.inf).matrix([c], None)
    t = np.array([1.0, 0, 0])
    assert c.normal @ K @ c.normal == pytest.approx(10.0)
    assert t @ K @ t == pytest.approx(1.0)


def test_series_composition_with_joints(rng):
    # Cutkosky–Kao: compliances add, K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹; check K⁻¹ directly.
    contacts = random_contacts(rng, 2)
    J = rng.normal(size=(6, 3))
    K = ph.Stiffness(normal=2.0, tangential=2.0, joint=(1.0, 2.0, 4.0)).matrix(contacts, J)
    expected_compliance = np.eye(6) / 2.0 + J @ np.diag([1.0, 0.5, 0.25]) @ J.T
    np.testing.assert_allclose(np.linalg.inv(K), expected_compliance, atol=1e-10)


def test_E_given_directly_is_orthonormalised(rng):
    contacts = random_contacts(rng, 3)
    G = ph.grasp_matrix(contacts)
    N = sla.null_space(G)
    E_raw = N[:, :2] @ np.array([[2.0, 1.0], [0.0, 3.0]])
    g = ph.Grasp.from_matrices(contacts, E=E_raw)
    assert g.h == 2 and g.h0 == 3 and g.is_defective
    np.testing.assert_allclose(projector(g.E), projector(sla.orth(E_raw)), atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"E": "ones"}, "E is not a set of internal forces"),
        ({"J": np.ones((5, 2))}, "J must be 9 x any"),
        ({"J": np.ones((9, 1)), "E": np.ones((9, 1))}, "not both"),
        ({"K": np.ones((9, 9))}, "positive definite"),
        ({"K": np.triu(np.ones((9, 9)))}, "symmetric"),
        ({"G": np.ones((6, 8))}, "G must be 6 x 9"),
        ({"J": np.full((9, 1), np.nan)}, "non-finite"),
        ({"object_origin": [0, 0]}, "object_origin"),
    ],
)
def test_from_matrices_bad_input(rng, kwargs, message):
    contacts = random_contacts(rng, 3)
    if isinstance(kwargs.get("E"), str):
        kwargs["E"] = np.ones((9, 1))
    with pytest.raises(ph.InvalidInputError, match=message):
        ph.Grasp.from_matrices(contacts, **kwargs)


def test_stiffness_rejects_nonpositive_values():
    with pytest.raises(ph.InvalidInputError, match="normal"):
        ph.Stiffness(normal=0.0)
    with pytest.raises(ph.InvalidInputError, match="joint"):
        ph.Stiffness(joint=-1.0)


def test_no_contacts_is_refused():
    with pytest.raises(ph.ContactError, match="at least one contact"):
        ph.Grasp.from_matrices([])


@pytest.mark.parametrize("sigma_min", [1e-12, 1e-9, 1.2e-9, 1e-6, 1e-4, 1e-2, 1.0])
def test_full_rank_screen_never_contradicts_the_singular_values(sigma_min):
    """The Cholesky shortcut for rank(NᵀJ) only ever says "full" when every σ > threshold."""
    from prehensile.internal_forces import RANK_RTOL, _full_row_rank

    rng = np.random.default_rng(7)
    U = sla.qr(rng.normal(size=(6, 6)))[0]
    V = sla.qr(rng.normal(size=(16, 16)))[0][:, :6]
    s = np.array([1.0, 0.7, 0.3, 0.1, 0.05, sigma_min])
    A = U @ np.diag(s) @ V.T
    scale = float(np.linalg.norm(A))
    threshold = RANK_RTOL * scale
    certified = _full_row_rank(A, threshold, scale)
    # Oracle: the singular values as constructed (exact up to the orthogonal factors' rounding).
    if certified:
        assert s.min() > threshold
    if s.min() >= 1e-3 * scale:
        assert certified  # far from the threshold the shortcut applies
    assert not _full_row_rank(A.T, threshold, scale)  # more rows than columns: never claimed


def test_stiffness_K_is_the_inverse_of_the_series_compliance():
    """K = (I/k + J Jᵀ/kq)⁻¹ for isotropic springs (closed form), read once and kept."""
    rng = np.random.default_rng(3)
    contacts = random_contacts(rng, 3)
    J = rng.normal(size=(9, 4))
    g = ph.Grasp.from_matrices(
        contacts, J=J, K=ph.Stiffness(normal=2.0, tangential=2.0, torsional=2.0, joint=3.0)
    )
    C = np.eye(9) / 2.0 + J @ J.T / 3.0
    np.testing.assert_allclose(g.K @ C, np.eye(9), atol=1e-12)
    assert g.K is g.K


@pytest.mark.parametrize("shape", [(6, 12), (6, 7), (3, 9), (6, 60)])
def test_nullspace_of_a_full_row_rank_matrix_skips_the_svd(monkeypatch, shape):
    """A wide, well-conditioned G: N(G) from a QR of Gᵀ, no SVD; it spans scipy's N(G)."""
    from prehensile import internal_forces

    def no_svd(*args, **kwargs):
        raise AssertionError("the SVD was called")

    monkeypatch.setattr(internal_forces, "_svd", no_svd)
    rng = np.random.default_rng(11)
    G = rng.normal(size=shape)
    N, rank = internal_forces._nullspace(G, internal_forces.RANK_RTOL)
    d, m = shape
    oracle = sla.null_space(G)
    assert rank == d and N.shape == (m, m - d) == oracle.shape
    np.testing.assert_allclose(N.T @ N, np.eye(m - d), atol=1e-12)
    np.testing.assert_allclose(G @ N, 0, atol=1e-12)
    np.testing.assert_allclose(projector(N), projector(oracle), atol=1e-10)


@pytest.mark.parametrize("sigma_min", [1e-13, 1e-11, 1e-8, 1e-6, 1e-3, 0.5])
def test_nullspace_rank_is_the_svd_rank_near_and_far_from_the_threshold(sigma_min):
    """Constructed singular values: the rank is the count above RANK_RTOL · σ_max, whichever
    way (QR with its certificate, or the SVD) the null space is found."""
    from prehensile.internal_forces import RANK_RTOL, _nullspace

    rng = np.random.default_rng(5)
    U = sla.qr(rng.normal(size=(6, 6)))[0]
    V = sla.qr(rng.normal(size=(12, 12)))[0]
    s = np.array([1.0, 0.8, 0.5, 0.2, 0.1, sigma_min])
    G = U @ np.diag(s) @ V[:, :6].T
    expected = int(np.count_nonzero(s > RANK_RTOL * s.max()))  # from the construction
    N, rank = _nullspace(G, RANK_RTOL)
    assert rank == expected and N.shape == (12, 12 - expected)
    # N(G) as constructed: the last 6 columns of V, plus V[:, 5] if σ_min counts as zero.
    oracle = V[:, 6:] if expected == 6 else np.hstack([V[:, 5:6], V[:, 6:]])
    np.testing.assert_allclose(projector(N), projector(oracle), atol=1e-9)


def test_collinear_point_contacts_are_rank_deficient_through_the_qr_screen(rng):
    """Three collinear point contacts: G (6 x 9) has rank 5; the QR shortcut must not claim 6."""
    direction = rng.normal(size=3)
    contacts = [
        ph.Contact(t * direction, rng.normal(size=3), friction=0.5) for t in (-1.0, 0.5, 2.0)
    ]
    G = ph.grasp_matrix(contacts)
    g = ph.Grasp.from_matrices(contacts, J=rng.normal(size=(9, 9)))
    assert g.rank_G == np.linalg.matrix_rank(G) == 5
    assert g.h0 == 4 == sla.null_space(G).shape[1]
    np.testing.assert_allclose(
        projector(g.internal.nullspace), projector(sla.null_space(G)), atol=1e-9
    )
