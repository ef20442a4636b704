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
    from prehensile.numerics.internal_kernel import full_row_rank
    from prehensile.numerics.linalg import FULL_RANK_SCREEN, RANK_RTOL

    def _full_row_rank(A, threshold, scale):
        return full_row_rank(np.ascontiguousarray(A), threshold, scale, FULL_RANK_SCREEN)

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
    from prehensile.numerics import linalg

    def no_svd(*args, **kwargs):
        raise AssertionError("the SVD was called")

    monkeypatch.setattr(linalg, "svd", no_svd)
    rng = np.random.default_rng(11)
    G = rng.normal(size=shape)
    N, rank = linalg.nullspace(G, linalg.RANK_RTOL)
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
    from prehensile.numerics.linalg import RANK_RTOL
    from prehensile.numerics.linalg import nullspace as _nullspace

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


def kernel_run(G, J, C):
    """The compiled kernel with the library's tolerances: K, k_ok, N, g_ok, E, e_ok."""
    from prehensile.numerics import internal_kernel as _internal_kernel
    from prehensile.numerics.linalg import (
        CENTRE_RIDGE,
        FULL_RANK_SCREEN,
        LENGTH_FLOOR,
        MOMENT_FLOOR,
        RANK_RTOL,
    )
    from prehensile.numerics.linalg import TINY as _TINY

    d, m = G.shape
    K, N = np.empty(C.shape), np.empty((m, max(m - d, 0)))
    flags = _internal_kernel.run(
        G, J, C, RANK_RTOL, FULL_RANK_SCREEN, _TINY, CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, K, N
    )
    k_ok, g_ok, e_ok = bool(flags & 1), bool(flags & 2), bool(flags & 4)
    if not g_ok:
        N = np.zeros((m, 0))  # not written
    # On success N is E (signed in place); an unsigned copy is not kept.
    E = N if e_ok else np.zeros((m, 0))
    return K, k_ok, N, g_ok, E, e_ok


def test_kernel_K_and_E_against_numpy_inverse_and_scipy_subspaces(rng):
    """Well-posed grasp: K = numpy's C⁻¹, N = scipy's N(G), E spans Eq. (10)'s intersection."""
    contacts = random_contacts(rng, 4)
    G = ph.grasp_matrix(contacts)
    J = rng.normal(size=(12, 16))
    # An anisotropic SPD compliance: joint springs in series with a random SPD contact part.
    B = rng.normal(size=(12, 12))
    C = J @ J.T / 3.0 + B @ B.T / 12.0 + 0.1 * np.eye(12)
    K, k_ok, N, g_ok, E, e_ok = kernel_run(G, J, C)
    assert k_ok and g_ok and e_ok
    np.testing.assert_allclose(K, np.linalg.inv(C), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(K, K.T)
    null = sla.null_space(G)
    assert N.shape == E.shape == null.shape == (12, 6)
    np.testing.assert_allclose(N.T @ N, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(projector(N), projector(null), atol=1e-10)
    # Eq. (10) by the oracle: N(G) ∩ (R(KJ) + R(KGᵀ)), with K from numpy.
    Kn = np.linalg.inv(C)
    oracle = subspace_intersection(null, np.hstack([Kn @ J, Kn @ G.T]))
    np.testing.assert_allclose(projector(E), projector(oracle), atol=1e-8)
    # The sign convention: each column's largest-magnitude entry is positive.
    assert np.all(E[np.abs(E).argmax(axis=0), np.arange(6)] > 0)
    # The Grasp takes the kernel's K and E.
    g = ph.Grasp.from_matrices(contacts, J=J)
    np.testing.assert_allclose(g.K, np.linalg.inv(J @ J.T + np.eye(12)), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(projector(g.E), projector(null), atol=1e-10)
    assert g.E.flags.c_contiguous and g.rank_G == 6 and g.h == g.h0 == 6


def test_kernel_path_needs_no_svd(monkeypatch, rng):
    """Both certificates hold for a generic G and a J reaching N(G): no SVD is called."""
    from prehensile.numerics import linalg

    def no_svd(*args, **kwargs):
        raise AssertionError("the SVD was called")

    contacts = random_contacts(rng, 4)
    J = rng.normal(size=(12, 16))
    monkeypatch.setattr(linalg, "svd", no_svd)
    g = ph.Grasp.from_matrices(contacts, J=J)
    np.testing.assert_allclose(projector(g.E), projector(sla.null_space(g.G)), atol=1e-10)


def test_kernel_abstains_on_collinear_contacts_and_the_svd_decides(rng):
    """Collinear contacts: G's certificate fails (rank 5), the SVD path gives scipy's subspaces."""
    direction = rng.normal(size=3)
    contacts = [
        ph.Contact(t * direction, rng.normal(size=3), friction=0.5) for t in (-1.0, 0.5, 2.0)
    ]
    G = ph.grasp_matrix(contacts)
    J = rng.normal(size=(9, 3))
    C = J @ J.T + np.eye(9)
    K, k_ok, N, g_ok, E, e_ok = kernel_run(G, J, C)
    assert k_ok and not g_ok and not e_ok and N.shape == E.shape == (9, 0)
    np.testing.assert_allclose(K, np.linalg.inv(C), rtol=1e-10, atol=1e-12)
    g = ph.Grasp.from_matrices(contacts, J=J)
    null = sla.null_space(G, rcond=1e-9)
    assert g.rank_G == 5 and g.h0 == 4 == null.shape[1]
    np.testing.assert_allclose(projector(g.internal.nullspace), projector(null), atol=1e-9)
    oracle = subspace_intersection(null, np.linalg.solve(C, np.hstack([J, G.T])))
    assert g.h == oracle.shape[1] == 3
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-8)


@pytest.mark.parametrize("n_dof", [2, 5])
def test_kernel_abstains_on_a_defective_hand_and_the_svd_decides(rng, n_dof):
    """q < h0 joints: NᵀJ's certificate fails, E is Eq. (10)'s intersection (scipy oracle)."""
    contacts = random_contacts(rng, 4)
    G = ph.grasp_matrix(contacts)
    J = rng.normal(size=(12, n_dof))
    stiffness = ph.Stiffness(normal=2.0, tangential=0.5, joint=3.0)
    C = stiffness.compliance(contacts, J)
    _, k_ok, N, g_ok, E, e_ok = kernel_run(G, J, C)
    assert k_ok and g_ok and not e_ok and E.shape == (12, 0)
    np.testing.assert_allclose(projector(N), projector(sla.null_space(G)), atol=1e-10)
    g = ph.Grasp.from_matrices(contacts, J=J, K=stiffness)
    Kn = np.linalg.inv(C)
    np.testing.assert_allclose(g.K, Kn, rtol=1e-10, atol=1e-12)
    oracle = subspace_intersection(sla.null_space(G), np.hstack([Kn @ J, Kn @ G.T]))
    assert g.is_defective and g.h == oracle.shape[1] == n_dof
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-8)


def test_kernel_abstains_on_a_rank_deficient_NtJ_that_is_square(rng):
    """h0 = q but NᵀJ singular (one joint moves only along G's row space): h = h0 − 1."""
    contacts = random_contacts(rng, 4)
    G = ph.grasp_matrix(contacts)
    null = sla.null_space(G)
    J = rng.normal(size=(12, 6))
    J[:, 0] = G.T @ rng.normal(size=6)  # in R(Gᵀ) = N(G)^⊥: reaches no internal force
    _, _, _, g_ok, _, e_ok = kernel_run(G, J, J @ J.T + np.eye(12))
    assert g_ok and not e_ok
    g = ph.Grasp.from_matrices(contacts, J=J)
    Kn = np.linalg.inv(J @ J.T + np.eye(12))
    oracle = subspace_intersection(null, np.hstack([Kn @ J, Kn @ G.T]))
    assert g.h == oracle.shape[1] == 5
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-8)


def test_kernel_reports_a_compliance_without_cholesky_factor(rng):
    """A C that is not positive definite: no K from the kernel (k_ok False); E unaffected."""
    contacts = random_contacts(rng, 4)
    G = ph.grasp_matrix(contacts)
    J = rng.normal(size=(12, 16))
    C = np.diag(np.r_[-1.0, np.ones(11)])
    _, k_ok, _, g_ok, E, e_ok = kernel_run(G, J, C)
    assert not k_ok and g_ok and e_ok
    np.testing.assert_allclose(projector(E), projector(sla.null_space(G)), atol=1e-10)
    _, k_ok, *_ = kernel_run(G, J, np.zeros((0, 0)))  # K not wanted
    assert not k_ok


def test_explicit_K_matrix_gives_eq_10_with_that_K(rng):
    """A given K matrix (not a Stiffness): E is N(G) ∩ (R(KJ) + R(KGᵀ)) for that K."""
    contacts = random_contacts(rng, 4)
    G = ph.grasp_matrix(contacts)
    J = rng.normal(size=(12, 3))
    B = rng.normal(size=(12, 12))
    K = B @ B.T + np.eye(12)
    g = ph.Grasp.from_matrices(contacts, J=J, K=K)
    np.testing.assert_array_equal(g.K, K)
    oracle = subspace_intersection(sla.null_space(G), np.hstack([K @ J, K @ G.T]))
    assert g.h == oracle.shape[1] == 3
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-8)


@pytest.mark.parametrize("dim", [3, 2])
def test_compiled_grasp_matrix_is_the_contacts_wrench_bases(rng, dim):
    """grasp_matrix (one compiled pass, every model) equals the stacked wrench_basis blocks."""
    models = ["point_with_friction", "frictionless"] + (["soft_finger"] if dim == 3 else [])
    for _ in range(20):
        contacts = [
            ph.Contact(
                rng.normal(size=dim),
                rng.normal(size=dim),
                model=str(rng.choice(models)),
                torsional_friction=0.1,
            )
            for _ in range(int(rng.integers(1, 6)))
        ]
        origin = rng.normal(size=dim)
        G = ph.grasp_matrix(contacts, origin)
        np.testing.assert_array_equal(G, np.hstack([c.wrench_basis(origin) for c in contacts]))
