"""Form closure and partial form closure: the paper's examples, HiGHS as oracle, certificates."""

import numpy as np
import pytest
from problems import (
    EXAMPLE1_GN,
    EXAMPLE1_X,
    EXAMPLE2_GN,
    example1_cube,
    example1_cube_face_interior,
    example2_planar,
    example3_planar,
    example4_planar,
    example5_cube_six,
    gn_matrix,
    random_contacts,
    random_rigid_motion,
)
from scipy.optimize import linprog

import prehensile as ph
from prehensile.numerics.lp import LPStatus
from prehensile.numerics.proxqp import RawSolution

# Oracle decisions are only compared away from the boundary: an oracle margin n·t* in
# (ORACLE_ZERO, ORACLE_MARGIN] is too close to call; at most ORACLE_ZERO it is 0 (not closed).
ORACLE_MARGIN = 1e-6
ORACLE_ZERO = 1e-9


# ------------------------------------------------------------------ independent oracles


def highs_margin(B: np.ndarray) -> float:
    """n·t* of max t s.t. B x = 0, x ≥ t, Σx ≤ 1, t ≥ 0, by HiGHS (straight, no nullspace)."""
    m, n = B.shape
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    A_ub = np.vstack([A_ub, np.append(np.ones(n), 0.0)])
    b_ub = np.append(np.zeros(n), 1.0)
    A_eq = np.hstack([B, np.zeros((m, 1))])
    res = linprog(
        c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.zeros(m), bounds=(0, 1), method="highs"
    )
    assert res.status == 0, res.message
    return n * float(res.x[-1])


def highs_verdict(B: np.ndarray) -> tuple[bool | None, float]:
    """Form closure of B by Proposition 2 with numpy's rank and HiGHS; None if marginal."""
    m, n = B.shape
    if n == 0 or np.linalg.matrix_rank(B) < m:
        return False, 0.0
    t = highs_margin(B)
    if t <= ORACLE_ZERO:
        return False, t
    if t <= ORACLE_MARGIN:
        return None, t
    return True, t


def assert_null_vector(B: np.ndarray, x: np.ndarray) -> None:
    """x > 0 and B x = 0 (to round-off), checked here without the library."""
    assert x.shape == (B.shape[1],)
    assert x.min() > 0
    scale = np.linalg.norm(B, 2) * np.linalg.norm(x)
    assert np.linalg.norm(B @ x) <= 1e-9 * scale


def assert_free_motion(A: np.ndarray, u: np.ndarray, U: np.ndarray | None = None) -> None:
    """u ≠ 0, Aᵀu ≥ 0 (to round-off) and u in span U, checked here without the library."""
    assert u.shape == (A.shape[0],)
    norm = np.linalg.norm(u)
    assert norm > 0.5  # the library returns unit vectors
    if A.shape[1]:
        assert (A.T @ u).min() >= -1e-9 * np.linalg.norm(A, 2) * norm
    if U is not None:
        coef, *_ = np.linalg.lstsq(U, u, rcond=None)
        assert np.linalg.norm(U @ coef - u) <= 1e-9 * norm


def assert_certificate(A: np.ndarray, res: ph.FormClosureResult, U=None) -> None:
    if res.is_form_closure:
        B = A if U is None else np.linalg.qr(U)[0].T @ A
        assert_null_vector(B, res.certificate)
    else:
        assert_free_motion(A, res.certificate, U)
    assert res.check()


# ------------------------------------------------------------------ Example 1 (Fig. 3)


def test_example1_points_reproduce_the_papers_gn():
    points, normals = example1_cube()
    np.testing.assert_array_equal(ph.constraint_matrix(points, normals), EXAMPLE1_GN)
    np.testing.assert_allclose(EXAMPLE1_GN @ EXAMPLE1_X, 0.0, atol=1e-15)


def test_example1_cube_is_form_closure_with_the_papers_x():
    res = ph.form_closure(EXAMPLE1_GN)
    assert res.is_form_closure and res.rank == 6 and res.reuleaux_somov is None
    assert_certificate(EXAMPLE1_GN, res)
    # N(GN) is one-dimensional (rank 6, 7 columns), so x is the paper's x up to scale
    np.testing.assert_allclose(res.certificate / res.certificate[0], EXAMPLE1_X, atol=1e-9)
    # margin = n min(x)/Σx = 7 · 1/8 for the paper's x
    assert res.margin == pytest.approx(7 / 8, abs=1e-9)
    assert res.lp is not None and res.lp.status is LPStatus.SOLVED
    assert "Proposition 2" in res.reason


def test_example1_through_a_grasp_of_frictionless_contacts():
    points, normals = example1_cube()
    contacts = [ph.Contact(p, n, model="frictionless") for p, n in zip(points, normals)]
    grasp = ph.Grasp.from_matrices(contacts)
    res = ph.form_closure(grasp)
    assert res.is_form_closure
    np.testing.assert_allclose(res.A, EXAMPLE1_GN, atol=1e-15)
    # friction plays no part in form closure: the same contacts with friction, same answer
    rough = [ph.Contact(p, n, friction=0.8) for p, n in zip(points, normals)]
    assert ph.form_closure(ph.Grasp.from_matrices(rough)).is_form_closure


def test_example1_with_contacts_inside_the_faces_stays_closed():
    points, normals = example1_cube_face_interior(0.1)
    A = gn_matrix(points, normals)
    res = ph.form_closure(A)
    verdict, t = highs_verdict(A)
    assert verdict is True and res.is_form_closure
    assert res.margin == pytest.approx(t, abs=1e-6)
    assert_certificate(A, res)


# ------------------------------------------------------------------ Examples 2-5 verdicts


@pytest.mark.parametrize(
    "points_normals",
    [
        example2_planar(),
        example2_planar(remove_c4=True),
        example3_planar(),
        example4_planar(),
        example4_planar(remove_c3=True),
        example5_cube_six(),
    ],
    ids=["ex2", "ex2-no-c4", "ex3", "ex4", "ex4-no-c3", "ex5"],
)
def test_examples_2_to_5_are_not_form_closure(points_normals):
    A = gn_matrix(*points_normals)
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.margin == 0.0
    assert_certificate(A, res)


def test_example2_gn_and_free_motion_in_the_y_theta_quadrant():
    A = ph.constraint_matrix(*example2_planar())
    np.testing.assert_allclose(A, EXAMPLE2_GN, atol=1e-15)
    res = ph.form_closure(A)
    u = res.certificate
    # the paper: U_f is the first quadrant of the (y, θ) plane, v_x = 0
    assert abs(u[0]) < 1e-9 and u[1] >= -1e-12 and u[2] >= -1e-12


def test_example5_reuleaux_somov_decides():
    A = gn_matrix(*example5_cube_six())
    np.testing.assert_allclose(A, EXAMPLE1_GN[:, :6])
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.rank == 6
    assert res.reuleaux_somov is not None and "Reuleaux" in res.reuleaux_somov
    assert "Proposition 1" in res.reason
    assert res.lp is None


# ------------------------------------------------------------------ random sets vs HiGHS


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_random_contact_sets_agree_with_highs(rng, planar):
    marginal = agreed = closed = 0
    for trial in range(150):
        n = int(rng.integers(1, 9 if planar else 15))
        spread = [0.2, 0.6, 1.5][trial % 3]
        A = gn_matrix(*random_contacts(rng, n, planar, spread))
        res = ph.form_closure(A)
        assert_certificate(A, res)
        verdict, t = highs_verdict(A)
        if verdict is None:
            marginal += 1
            continue
        assert res.is_form_closure == verdict, (trial, t, res)
        if verdict:
            assert res.margin == pytest.approx(t, abs=1e-6)
            closed += 1
        agreed += 1
    assert agreed >= 140 and closed >= 20  # the sample really exercises both verdicts


def test_margin_invariant_under_rigid_motion_scaling_and_permutation(rng):
    checked = unique = 0
    for planar in (False, True):
        for _ in range(30):
            n = int(rng.integers(4 if planar else 7, 7 if planar else 11))
            points, normals = random_contacts(rng, n, planar, 0.3)
            R, t = random_rigid_motion(rng, planar)
            base = ph.form_closure(gn_matrix(points, normals))
            moved = ph.form_closure(gn_matrix(points @ R.T + t, normals @ R.T))
            scaled = ph.form_closure(gn_matrix(3.7 * points, normals))
            perm = rng.permutation(n)
            permuted = ph.form_closure(gn_matrix(points[perm], normals[perm]))
            for other in (moved, scaled, permuted):
                assert other.is_form_closure == base.is_form_closure
                assert other.margin == pytest.approx(base.margin, abs=1e-7)
            if base.is_form_closure:
                checked += 1
                if n == (3 if planar else 6) + 1:
                    # N(A) is 1-D: x > 0 with Σx = 1 is unique and must follow the contacts
                    np.testing.assert_allclose(
                        permuted.certificate, base.certificate[perm], atol=1e-9
                    )
                    unique += 1
    assert checked >= 10 and unique >= 2


def test_rigid_motion_maps_the_free_motion(rng):
    # a moved grasp's free motion, mapped back by the inverse twist transform, is free for
    # the original grasp: Aᵀu ≥ 0 with A' = T A means u' = T⁻ᵀ u
    for _ in range(20):
        points, normals = random_contacts(rng, 6, False, 1.0)
        R, t = random_rigid_motion(rng, False)
        A = gn_matrix(points, normals)
        A_moved = gn_matrix(points @ R.T + t, normals @ R.T)
        T = np.linalg.lstsq(A.T, A_moved.T, rcond=None)[0].T  # A_moved = T A
        res = ph.form_closure(A_moved)
        assert not res.is_form_closure
        u = T.T @ res.certificate
        assert_free_motion(A, u / np.linalg.norm(u))


# ------------------------------------------------------------------ partial form closure


def test_partial_closure_example2_translation_x_is_restrained():
    A = gn_matrix(*example2_planar())
    res = ph.partial_form_closure(A, [1.0, 0.0, 0.0])
    # v_x ≥ 0 (c1) and −v_x ≥ 0 (c4): every x translation violates one of them
    assert res.is_form_closure
    assert_certificate(A, res, np.array([[1.0], [0.0], [0.0]]))
    # the y translation is free (the paper's (y, θ) quadrant)
    res_y = ph.partial_form_closure(A, [0.0, 1.0, 0.0])
    assert not res_y.is_form_closure
    np.testing.assert_allclose(res_y.certificate, [0.0, 1.0, 0.0], atol=1e-9)


def test_partial_closure_example3_rotation_is_free_translations_not_restrained():
    A = gn_matrix(*example3_planar())
    rot = ph.partial_form_closure(A, [0.0, 0.0, 1.0])
    assert not rot.is_form_closure and "Proposition 3" in rot.reason
    np.testing.assert_allclose(abs(rot.certificate[2]), 1.0, atol=1e-9)
    U = np.eye(3)[:, :2]
    trans = ph.partial_form_closure(A, U)
    assert not trans.is_form_closure
    assert_certificate(A, trans, U)


def test_partial_closure_example4_x_translation_needs_both_sides():
    A = gn_matrix(*example4_planar())
    assert ph.partial_form_closure(A, [1.0, 0.0, 0.0]).is_form_closure
    A2 = gn_matrix(*example4_planar(remove_c3=True))
    res = ph.partial_form_closure(A2, [1.0, 0.0, 0.0])
    assert not res.is_form_closure
    np.testing.assert_allclose(res.certificate, [1.0, 0.0, 0.0], atol=1e-9)


def test_partial_closure_reuleaux_somov_proposition4():
    A = gn_matrix(*example1_cube())[:, :2]
    res = ph.partial_form_closure(A, np.eye(6)[:, :2])
    assert not res.is_form_closure
    assert res.reuleaux_somov is not None and "Proposition 4" in res.reuleaux_somov


def test_partial_closure_with_identity_is_form_closure(rng):
    for _ in range(20):
        A = gn_matrix(*random_contacts(rng, 9, False, 0.3))
        full = ph.form_closure(A)
        part = ph.partial_form_closure(A, 2.0 * np.eye(6))  # scaling of U is irrelevant
        assert part.is_form_closure == full.is_form_closure
        assert part.margin == pytest.approx(full.margin, abs=1e-7)


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_random_partial_closure_agrees_with_highs(rng, planar):
    d = 3 if planar else 6
    agreed = closed = 0
    for _ in range(80):
        n = int(rng.integers(2, 8 if planar else 12))
        A = gn_matrix(*random_contacts(rng, n, planar, 0.8))
        m = int(rng.integers(1, d + 1))
        U = rng.normal(size=(d, m))
        res = ph.partial_form_closure(A, U)
        assert_certificate(A, res, U)
        # oracle: Eq. (6) as form closure of QᵀA with Q an orthonormal basis of span U
        verdict, _ = highs_verdict(np.linalg.qr(U)[0].T @ A)
        if verdict is None:
            continue
        assert res.is_form_closure == verdict
        agreed += 1
        closed += verdict
    assert agreed >= 70 and closed >= 5


def test_partial_closure_refuses_bad_subspaces():
    A = EXAMPLE1_GN
    with pytest.raises(ph.InvalidInputError, match="zero motion"):
        ph.partial_form_closure(A, np.zeros((6, 2)))
    with pytest.raises(ph.InvalidInputError, match="6 x m"):
        ph.partial_form_closure(A, np.eye(3))
    with pytest.raises(ph.InvalidInputError, match="non-finite"):
        ph.partial_form_closure(A, np.full((6, 1), np.nan))


# ------------------------------------------------------------------ degenerate input


def test_no_contacts():
    for d in (3, 6):
        res = ph.form_closure(np.zeros((d, 0)))
        assert not res.is_form_closure and res.rank == 0
        assert_free_motion(np.zeros((d, 0)), res.certificate)
        assert res.check()


def test_one_contact_reuleaux_somov():
    A = gn_matrix(np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]]))
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.reuleaux_somov is not None
    assert_certificate(A, res)


def test_coincident_contacts_change_nothing():
    points, normals = example1_cube()
    A = gn_matrix(np.vstack([points, points]), np.vstack([normals, normals]))
    res = ph.form_closure(A)
    assert res.is_form_closure
    assert_certificate(A, res)
    verdict, t = highs_verdict(A)
    assert verdict and res.margin == pytest.approx(t, abs=1e-6)


def test_collinear_points_leave_the_rotation_about_their_line_free(rng):
    # points on the x axis: c × n has no x component, so ω about the axis is free
    s = rng.uniform(-1, 1, size=10)
    points = np.column_stack([s, np.zeros(10), np.zeros(10)])
    normals = rng.normal(size=(10, 3))
    A = gn_matrix(points, normals)
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.rank == 5
    np.testing.assert_allclose(np.abs(res.certificate), [0, 0, 0, 1, 0, 0], atol=1e-9)
    assert_certificate(A, res)


def test_planar_collinear_points_with_parallel_normals(rng):
    s = rng.uniform(-1, 1, size=6)
    points = np.column_stack([s, np.zeros(6)])
    normals = np.tile([[0.0, 1.0]], (6, 1)) * np.sign(rng.normal(size=(6, 1)))
    A = gn_matrix(points, normals)
    res = ph.form_closure(A)
    assert not res.is_form_closure
    # the x translation touches no constraint
    np.testing.assert_allclose(np.abs(res.certificate), [1, 0, 0], atol=1e-9)


def test_all_normals_parallel(rng):
    points = rng.normal(size=(12, 3))
    normals = np.tile([0.0, 0.0, 1.0], (12, 1)) * np.sign(rng.normal(size=(12, 1)))
    A = gn_matrix(points, normals)
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.rank <= 3
    assert_certificate(A, res)


def test_non_unit_normals_are_normalised_by_constraint_matrix():
    points, normals = example1_cube()
    A = ph.constraint_matrix(points, normals * np.arange(1, 8)[:, None])
    np.testing.assert_allclose(A, EXAMPLE1_GN, atol=1e-15)
    with pytest.raises(ph.ContactError, match="zero"):
        ph.constraint_matrix(points, np.vstack([normals[:6], np.zeros(3)]))


def test_unnormalised_columns_keep_the_verdict_not_the_margin(rng):
    A = gn_matrix(*example1_cube())
    scaled = A * rng.uniform(0.5, 3.0, size=7)
    res = ph.form_closure(scaled)
    assert res.is_form_closure
    assert_certificate(scaled, res)


def test_nan_and_malformed_input_raise_typed_errors():
    A = EXAMPLE1_GN.copy()
    A[2, 4] = np.nan
    with pytest.raises(ph.InvalidInputError, match=r"A\[2, 4\]"):
        ph.form_closure(A)
    with pytest.raises(ph.InvalidInputError):
        ph.form_closure(np.ones(6))
    with pytest.raises(ph.InvalidInputError):
        ph.form_closure([["a", "b"]])
    with pytest.raises(ph.InvalidInputError, match="not finite"):
        ph.constraint_matrix([[0, 0, np.nan]], [[0, 0, 1]])


def test_check_rejects_a_tampered_certificate():
    res = ph.form_closure(EXAMPLE1_GN)
    bad_x = res.certificate.copy()
    bad_x[0] = -bad_x[0]
    tampered = ph.FormClosureResult(True, res.margin, 6, bad_x, "", EXAMPLE1_GN)
    assert not tampered.check()
    bad_u = ph.FormClosureResult(False, 0.0, 6, np.eye(6)[0], "", EXAMPLE1_GN)
    assert not bad_u.check()  # e_1 violates the contacts pushing −x


# ------------------------------------------------------------------ fallback paths


def form_closure_module():
    import sys

    return sys.modules["prehensile.closure.form_closure"]


def lp_module():
    """The LPs of form closure (margin LP, free-motion LP), patched below by module."""
    from prehensile.closure import form_closure_lp

    return form_closure_lp


def certificates_module():
    from prehensile.closure import certificates

    return certificates


def test_free_motion_lp_fallback_finds_a_certified_motion():
    fc, lp = form_closure_module(), lp_module()
    A = gn_matrix(*example2_planar())
    U, s, Vt = np.linalg.svd(A)  # rank 3 = d: the whole SVD is the range part
    v = lp.free_motion_lp(A, U, s, Vt[:3], fc.CERTIFICATE_TOL, s[0])
    assert v is not None
    assert_free_motion(A, v)
    U, s, Vt = np.linalg.svd(EXAMPLE1_GN)
    assert lp.free_motion_lp(EXAMPLE1_GN, U, s, Vt[:6], fc.CERTIFICATE_TOL, s[0]) is None


def test_multiplier_certificate_failure_falls_back_then_reports_marginal(monkeypatch):
    lp, cert = lp_module(), certificates_module()
    A = gn_matrix(*random_contacts(np.random.default_rng(3), 9, False, 1.5))
    assert highs_verdict(A)[0] is False and np.linalg.matrix_rank(A) == 6
    # the free motion from ProxQP's multipliers (the basis solve would give a Farkas ray)
    monkeypatch.setattr(lp, "basis_margin", lambda *args: None)
    calls = []
    real_lp, real_escape = lp.free_motion_lp, cert.unit_free_motion

    def spy(*args):
        calls.append(1)
        return real_lp(*args)

    escapes = []

    def first_fails(*args):  # the motion from the LP multipliers "fails", later ones do not
        escapes.append(1)
        return None if len(escapes) == 1 else real_escape(*args)

    monkeypatch.setattr(cert, "unit_free_motion", first_fails)
    monkeypatch.setattr(lp, "free_motion_lp", spy)
    res = ph.form_closure(A)
    assert calls and not res.is_form_closure and not res.marginal
    assert_free_motion(A, res.certificate)
    monkeypatch.setattr(lp, "free_motion_lp", lambda *args: None)
    escapes.clear()
    res = ph.form_closure(A)
    assert not res.is_form_closure and res.marginal and "marginal" in res.reason


def test_purify_makes_near_active_constraints_exact():
    cert = certificates_module()
    A = gn_matrix(*example2_planar())
    # e3 + a tiny push against c2 (a2ᵀu < 0 by 1e-9): cleaned to an exact free motion
    u = np.array([0.0, 0.0, 1.0]) + 1e-9 * np.array([-1.0, 0.0, 0.0])
    assert (A.T @ u).min() < 0
    clean = cert._purify(A, u, np.linalg.norm(A, 2))
    assert clean is not None and (A.T @ clean).min() >= -1e-15
    assert np.linalg.norm(clean - u / np.linalg.norm(u)) < 1e-8


def test_margin_lp_answer_is_accepted_only_with_a_weak_duality_bound(monkeypatch):
    lp = lp_module()
    rng = np.random.default_rng(11)
    while True:  # a decisive form closure with a 4-D nullspace
        A = gn_matrix(*random_contacts(rng, 10, False, 1.0))
        verdict, t = highs_verdict(A)
        if verdict and t > 0.05:
            break
    Z = np.linalg.svd(A)[2][6:].T
    result, x = lp.proxqp_margin(Z)
    C = np.vstack([np.hstack([Z, -np.ones((10, 1))]), np.append(Z.sum(axis=0), 0.0)])
    assert result.success and 10 * x.min() / x.sum() == pytest.approx(t, abs=1e-6)
    # multipliers thrown away: no dual bound, refused
    raw = RawSolution(LPStatus.SOLVED, result.x, np.zeros_like(result.z), 1, "test")
    assert lp._certify_margin(Z, C, raw) is None
    # a feasible but non-optimal point (the projection of 1 onto N(A)) with the optimal
    # multipliers: its margin is below the bound by more than the tolerance, refused
    y = Z.T @ np.ones(10)
    y /= (Z @ y).sum()
    x_ls = Z @ y
    assert 10 * x_ls.min() < t - 1e-3  # HiGHS's optimum is strictly better
    raw = RawSolution(LPStatus.SOLVED, np.append(y, x_ls.min()), result.z, 1, "test")
    assert lp._certify_margin(Z, C, raw) is None
    # whenever the bound refuses, the full residual recheck decides, with the same answer
    monkeypatch.setattr(lp, "_certify_margin", lambda Z, C, raw: None)
    res = ph.form_closure(A)
    assert res.is_form_closure and res.check() and res.margin == pytest.approx(t, abs=1e-6)
    assert res.lp is not None and res.lp.success


def test_basis_path_and_proxqp_path_agree_with_highs(rng, monkeypatch):
    lp = lp_module()
    cases = []
    for trial in range(90):
        planar = trial % 3 == 0
        n = int(rng.integers(4 if planar else 7, 12 if planar else 26))
        A = gn_matrix(*random_contacts(rng, n, planar, [0.1, 0.3, 1.0][trial % 3]))
        cases.append((A, highs_verdict(A), ph.form_closure(A)))
    by_basis = sum(r.lp is not None and r.lp.solver_status.startswith("SIMPLEX") for *_, r in cases)
    assert by_basis >= 80  # the exact basis solve decides almost all of them
    monkeypatch.setattr(lp, "basis_margin", lambda *args: None)
    for A, (verdict, t), res in cases:
        slow = ph.form_closure(A)  # ProxQP's interior-point LP alone
        assert_certificate(A, res)
        assert_certificate(A, slow)
        if verdict is None:
            continue
        assert res.is_form_closure == slow.is_form_closure == verdict
        assert res.margin == pytest.approx(t, abs=1e-6)
        assert slow.margin == pytest.approx(t, abs=1e-6)


def test_basis_margin_returns_the_optimum_with_its_multipliers(rng):
    fc, margin_lps = form_closure_module(), lp_module()
    found = {True: 0, False: 0}
    while min(found.values()) < 3:
        A = gn_matrix(*random_contacts(rng, 15, False, 0.3))
        verdict, t = highs_verdict(A)
        if verdict is None:
            continue
        _, s, Vt = np.linalg.svd(A)
        Z = Vt[6:].T
        got = margin_lps.basis_margin(
            A, Z, s, fc.MARGIN_TOL, fc.CERTIFICATE_TOL, fc.RANK_RTOL, s[0]
        )
        assert got is not None
        lp, x, u = got
        assert lp.success
        lam, rho = -lp.z[:15], lp.z[15]
        # dual feasibility of the margin LP, checked here: λ ≥ 0, Σλ = 1, Zᵀ(λ − ρ1) = 0
        assert lam.min() >= 0 and lam.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.abs(Z.T @ (lam - rho)).max() <= 1e-10
        if verdict:
            assert_null_vector(A, x)
            # the primal margin, the dual value n·ρ and HiGHS's optimum agree
            assert 15 * x.min() / x.sum() == pytest.approx(t, abs=1e-7)
            assert 15 * rho == pytest.approx(t, abs=1e-7)
            assert u is None
        else:
            assert rho == 0.0 and not x.any()
            assert_free_motion(A, u)
        found[verdict] += 1


def test_one_dimensional_nullspace_in_closed_form(rng):
    # Example 1: N(GN) is the line through the paper's x, which is positive
    res = ph.form_closure(EXAMPLE1_GN)
    assert res.lp is not None and res.lp.solver_status == "NULLSPACE_LINE"
    assert res.margin == pytest.approx(7 / 8, abs=1e-12)
    # N(B) = line through (1, 1, 0): x ≥ 0 but not > 0; u = e₂ pushes only contact 3
    B = np.array([[1.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    res = ph.form_closure(B)
    assert not res.is_form_closure and res.rank == 2
    assert_free_motion(B, res.certificate)
    # mixed signs: random 7-contact sets, verdicts and margins against HiGHS
    seen = {True: 0, False: 0}
    while min(seen.values()) < 5:
        A = gn_matrix(*random_contacts(rng, 7, False, 0.2))
        verdict, t = highs_verdict(A)
        if verdict is None:
            continue
        res = ph.form_closure(A)
        assert res.is_form_closure == verdict and res.margin == pytest.approx(t, abs=1e-6)
        assert_certificate(A, res)
        assert res.lp is not None and res.lp.solver_status == "NULLSPACE_LINE"
        seen[verdict] += 1


def test_repeated_contacts_are_solved_on_an_independent_basis(rng):
    # a third of the contacts repeated: the guessed basis holds copies of one column, so
    # the basis solve starts from columns chosen by pivoted QR instead
    exact = 0
    for trial in range(30):
        points, normals = random_contacts(rng, 15, trial % 3 == 0, [0.1, 0.3][trial % 2])
        points[:5], normals[:5] = points[-5:], normals[-5:]
        A = gn_matrix(points, normals)
        verdict, t = highs_verdict(A)
        res = ph.form_closure(A)
        assert_certificate(A, res)
        if verdict is not None:
            assert res.is_form_closure == verdict and res.margin == pytest.approx(t, abs=1e-6)
        exact += res.lp is not None and res.lp.solver_status == "SIMPLEX_OPTIMAL_BASIS"
    assert exact >= 25
