"""The ProxSuite wrapper: closed-form LPs/QPs, HiGHS as oracle, status mapping, rechecks."""

import numpy as np
import pytest
from scipy.optimize import linprog

from prehensile import InvalidInputError
from prehensile.numerics.proxqp import (
    DenseSolver,
    LPStatus,
    RowLP,
    SolverSettings,
    solve_lp,
    solve_qp,
)
from prehensile.numerics.simplex import solve_standard_lp


def kkt_residual(c, C, lo, up, x, z, lb=None, ub=None, zb=None):
    """‖c + Cᵀz + z_b‖∞, recomputed here from the returned multipliers."""
    g = np.asarray(c, float) + np.asarray(C, float).T @ z
    if zb is not None:
        g = g + zb
    return float(np.abs(g).max())


def test_small_lp_closed_form():
    # min −x − 2y s.t. x + y ≤ 1, x, y ≥ 0: optimum (0, 1), value −2, multiplier 2 on the row
    res = solve_lp([-1.0, -2.0], C=[[1.0, 1.0]], u=[1.0], lb=[0.0, 0.0])
    assert res.success and res.status is LPStatus.SOLVED
    np.testing.assert_allclose(res.x, [0.0, 1.0], atol=1e-7)
    assert res.objective == pytest.approx(-2.0, abs=1e-7)
    assert res.z[0] == pytest.approx(2.0, abs=1e-6)  # ProxQP sign: > 0 on an active upper
    assert res.z_bounds[0] == pytest.approx(-1.0, abs=1e-6)  # x ≥ 0 active: < 0
    assert kkt_residual([-1, -2], [[1, 1]], None, None, res.x, res.z, zb=res.z_bounds) < 1e-7


def test_equality_constrained_lp():
    # min x1 + 2 x2 + 3 x3 s.t. Σx = 1, x ≥ 0: x = e1
    res = solve_lp([1.0, 2.0, 3.0], A_eq=[[1.0, 1.0, 1.0]], b_eq=[1.0], lb=np.zeros(3))
    assert res.success
    np.testing.assert_allclose(res.x, [1.0, 0.0, 0.0], atol=1e-7)
    assert res.y[0] == pytest.approx(-1.0, abs=1e-6)  # c + A_eqᵀ y + z_b = 0


def test_qp_projection_onto_a_box():
    a = np.array([2.0, -3.0, 0.25])
    res = solve_qp(np.eye(3), -a, lb=-np.ones(3), ub=np.ones(3))
    assert res.success
    np.testing.assert_allclose(res.x, np.clip(a, -1, 1), atol=1e-7)


def test_random_lps_agree_with_highs(rng):
    for _ in range(60):
        n, p = int(rng.integers(2, 8)), int(rng.integers(1, 10))
        C = rng.normal(size=(p, n))
        x0 = rng.uniform(-0.5, 0.5, size=n)  # a feasible point, so the LP is feasible
        lo = C @ x0 - rng.uniform(0, 1, size=p)
        up = C @ x0 + rng.uniform(0, 1, size=p)
        lo[rng.random(p) < 0.3] = -np.inf
        up[rng.random(p) < 0.3] = np.inf
        c = rng.normal(size=n)
        res = solve_lp(c, C=C, l=lo, u=up, lb=-np.ones(n), ub=np.ones(n))
        fin_u, fin_l = np.isfinite(up), np.isfinite(lo)
        ref = linprog(
            c,
            A_ub=np.vstack([C[fin_u], -C[fin_l]]),
            b_ub=np.concatenate([up[fin_u], -lo[fin_l]]),
            bounds=(-1, 1),
            method="highs",
        )
        assert ref.status == 0
        assert res.success, res
        assert res.objective == pytest.approx(ref.fun, abs=1e-6)
        assert res.primal_residual <= 1e-7


def closure_lp(rng, n):
    """max t s.t. Z y ≥ t, 1ᵀZy ≤ 1, t ≥ 0 for a random 6 x n matrix (the closure LP)."""
    A = rng.normal(size=(6, n))
    Z = np.linalg.svd(A)[2][6:].T
    k = Z.shape[1]
    C = np.vstack([np.hstack([Z, -np.ones((n, 1))]), np.append(Z.sum(0), 0.0)])
    lo = np.append(np.zeros(n), -np.inf)
    up = np.append(np.full(n, np.inf), 1.0)
    c = np.append(np.zeros(k), -1.0)
    lb = np.append(np.full(k, -np.inf), 0.0)
    # the same LP in x for HiGHS: max t, A x = 0, x ≥ t, Σx ≤ 1
    A_ub = np.vstack([np.hstack([-np.eye(n), np.ones((n, 1))]), np.append(np.ones(n), 0.0)])
    ref = linprog(
        np.append(np.zeros(n), -1.0),
        A_ub=A_ub,
        b_ub=np.append(np.zeros(n), 1.0),
        A_eq=np.hstack([A, np.zeros((6, 1))]),
        b_eq=np.zeros(6),
        bounds=(0, None),
        method="highs",
    )
    return (c, C, lo, up, lb), ref.fun


def test_recheck_never_passes_a_non_optimal_point(rng):
    # Without ProxQP's duality-gap test, its answer can be stationary and feasible but not
    # optimal; the recomputed gap must then refuse SOLVED.
    settings = SolverSettings(check_duality_gap=False)
    for _ in range(60):
        (c, C, lo, up, lb), ref = closure_lp(rng, int(rng.integers(7, 16)))
        res = solve_lp(c, C=C, l=lo, u=up, lb=lb, settings=settings)
        if res.success:
            assert res.objective == pytest.approx(ref, abs=1e-6)
        else:
            assert res.status in (LPStatus.INACCURATE, LPStatus.MAX_ITER_REACHED)
        default = solve_lp(c, C=C, l=lo, u=up, lb=lb)
        assert default.success and default.objective == pytest.approx(ref, abs=1e-7)


def test_status_mapping_max_iter_and_infeasible():
    res = solve_lp(
        [-1.0, -1.0],
        C=[[1.0, 2.0], [3.0, 1.0]],
        u=[1.0, 1.0],
        lb=[0.0, 0.0],
        settings=SolverSettings(max_iter=1),
    )
    assert res.status is LPStatus.MAX_ITER_REACHED and not res.success
    # x ≥ 1 and x ≤ 0 as separate rows: infeasible, must not come back SOLVED
    bad = solve_lp(
        [1.0],
        C=[[1.0], [1.0]],
        l=[1.0, -np.inf],
        u=[np.inf, 0.0],
        settings=SolverSettings(max_iter=200),
    )
    assert not bad.success and bad.primal_residual > 0.1
    # unbounded below: must not come back SOLVED
    unb = solve_lp([-1.0], lb=[0.0], settings=SolverSettings(max_iter=200))
    assert not unb.success


def test_dense_solver_reuse_and_warm_start(rng):
    solver = DenseSolver()
    (c, C, lo, up, lb), ref = closure_lp(rng, 9)
    cold = solver.solve(None, c, C=C, l=lo, u=up, lb=lb)
    warm = solver.solve(None, c, C=C, l=lo, u=up, lb=lb)
    assert cold.success and warm.success
    assert warm.objective == pytest.approx(ref, abs=1e-7)
    assert warm.iterations <= cold.iterations
    # a different shape re-creates the ProxQP object
    other = solver.solve(None, [-1.0, -2.0], C=[[1.0, 1.0]], u=[1.0], lb=[0.0, 0.0])
    assert other.success and other.objective == pytest.approx(-2.0, abs=1e-7)


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError, match="at least one variable"):
        solve_lp([])
    with pytest.raises(InvalidInputError, match="C has shape"):
        solve_lp([1.0, 1.0], C=[[1.0, 1.0, 1.0]])
    with pytest.raises(InvalidInputError, match="non-finite"):
        solve_lp([1.0, np.nan])
    with pytest.raises(InvalidInputError, match="cross"):
        solve_lp([1.0], C=[[1.0]], l=[1.0], u=[0.0])
    with pytest.raises(InvalidInputError, match="without A_eq"):
        solve_lp([1.0], b_eq=[1.0])
    with pytest.raises(InvalidInputError, match="eps"):
        SolverSettings(eps=0.0)


def test_row_lp_reused_across_problems_matches_highs_and_rechecks(rng):
    # one RowLP, C overwritten in place problem after problem: every answer is HiGHS's,
    # and the recheck (no duality-gap stop) refuses the non-optimal points as solve_lp does
    lp = None
    for _ in range(40):
        (c, C, lo, up, _), ref = closure_lp(rng, 10)
        # the t ≥ 0 bound as a row, as RowLP has rows only
        C_rows = np.vstack([C, np.append(np.zeros(C.shape[1] - 1), 1.0)])
        lo_rows, up_rows = np.append(lo, 0.0), np.append(up, np.inf)
        if lp is None:
            lp = RowLP(c, C_rows, lo_rows, up_rows)
        else:
            lp.C[...] = C_rows
        res = lp.solve()
        assert res.success and res.objective == pytest.approx(ref, abs=1e-7)
        assert kkt_residual(c, C_rows, lo_rows, up_rows, res.x, res.z) < 1e-6
        assert res.primal_residual <= 1e-7
    loose = RowLP(c, C_rows, lo_rows, up_rows, SolverSettings(check_duality_gap=False))
    strict = solve_lp(c, C=C_rows, l=lo_rows, u=up_rows, settings=loose.settings)
    res = loose.solve()
    assert res.status is strict.status
    if res.success:
        assert res.objective == pytest.approx(ref, abs=1e-6)


def test_row_lp_status_mapping_and_bad_input():
    # x ≥ 1 and x ≤ 0 as rows: infeasible, must not come back SOLVED
    bad = RowLP(
        np.array([1.0]),
        np.array([[1.0], [1.0]]),
        np.array([1.0, -np.inf]),
        np.array([np.inf, 0.0]),
        SolverSettings(max_iter=200),
    ).solve()
    assert not bad.success and bad.primal_residual > 0.1
    with pytest.raises(InvalidInputError, match="RowLP"):
        RowLP(np.array([1.0]), np.array([[1.0]]), np.array([1.0]), np.array([0.0]))


def test_penalty_settings_are_validated_and_keep_the_optimum(rng):
    with pytest.raises(InvalidInputError, match="initial_mu_in"):
        SolverSettings(initial_mu_in=0.0)
    with pytest.raises(InvalidInputError, match="bcl_beta"):
        SolverSettings(bcl_beta=1.5)
    (c, C, lo, up, lb), ref = closure_lp(rng, 12)
    res = solve_lp(
        c, C=C, l=lo, u=up, lb=lb, settings=SolverSettings(initial_mu_in=1e-3, bcl_beta=0.5)
    )
    assert res.success and res.objective == pytest.approx(ref, abs=1e-7)


# ------------------------------------------------------------------ basis (simplex) solver


def random_standard_lp(rng, m, n):
    """A feasible, bounded min cᵀx, A x = b, x ≥ 0 (b from a positive x, c > 0)."""
    A = rng.normal(size=(m, n))
    b = A @ rng.uniform(0.1, 1.0, size=n)
    c = rng.uniform(0.5, 2.0, size=n)
    return A, b, c


def test_standard_lp_matches_highs_from_any_starting_basis():
    rng = np.random.default_rng(5)
    for _ in range(40):
        m = int(rng.integers(2, 7))
        n = int(rng.integers(m + 1, 30))
        A, b, c = random_standard_lp(rng, m, n)
        ref = linprog(c, A_eq=A, b_eq=b, bounds=(0, None), method="highs")
        assert ref.status == 0
        start = rng.choice(n, size=m, replace=False)
        sol = solve_standard_lp(A, b, c, start)
        assert sol.status is LPStatus.SOLVED, sol
        # checked here: primal feasible, dual feasible, equal objectives (strong duality)
        assert sol.x.min() >= -1e-9 and np.abs(A @ sol.x - b).max() <= 1e-8
        r = sol.reduced_costs
        v, *_ = np.linalg.lstsq(A.T, c - r, rcond=None)
        assert r.min() >= -1e-9 and np.abs(A.T @ v + r - c).max() <= 1e-8  # r = c − Aᵀv
        assert c @ sol.x == pytest.approx(b @ v, abs=1e-8)
        assert c @ sol.x == pytest.approx(ref.fun, abs=1e-7)


def test_standard_lp_infeasible_gives_a_farkas_ray():
    rng = np.random.default_rng(6)
    for _ in range(20):
        m, n = 4, 12
        A = rng.normal(size=(m, n))
        A[0] = np.abs(A[0]) + 0.1  # row 0 of A x is > 0 for any x ≥ 0, x ≠ 0 ...
        b = A @ rng.uniform(0.1, 1.0, size=n)
        b[0] = -1.0  # ... but must equal −1: infeasible
        assert linprog(np.ones(n), A_eq=A, b_eq=b, method="highs").status == 2
        sol = solve_standard_lp(A, b, np.ones(n), rng.choice(n, size=m, replace=False))
        assert sol.status is LPStatus.PRIMAL_INFEASIBLE and sol.ray is not None
        # Farkas: yᵀA ≥ 0 and yᵀb < 0 rule out every x ≥ 0 with A x = b
        y = sol.ray
        assert (y @ A).min() >= -1e-9 * np.linalg.norm(y) and y @ b < 0


def test_standard_lp_unbounded_singular_start_and_pivot_cap():
    # min −x₂ s.t. x₁ − x₂ = 1: x₂ → ∞ stays feasible
    sol = solve_standard_lp(np.array([[1.0, -1.0]]), np.array([1.0]), np.array([0.0, -1.0]), [0])
    assert sol.status is LPStatus.DUAL_INFEASIBLE
    # a starting basis of two equal columns is singular: not run
    A = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])
    sol = solve_standard_lp(A, np.array([1.0, 2.0]), np.ones(3), [0, 1])
    assert sol.status is LPStatus.NOT_RUN
    # ... and so is one singular to working precision (LU pivots 1e-13 apart)
    A = np.array([[1.0, 1.0 + 1e-13, 0.0], [1.0, 1.0, 1.0]])
    sol = solve_standard_lp(A, np.array([1.0, 2.0]), np.ones(3), [0, 1])
    assert sol.status is LPStatus.NOT_RUN
    # min x₁ + 2x₂ + x₃ ... from a non-optimal basis with no pivots allowed
    A = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    b = np.array([1.0, 1.0])
    c = np.array([1.0, 3.0, 1.0])  # optimum x = (1, 0, 1), value 2; basis {1, 0} is not
    assert solve_standard_lp(A, b, c, [1, 0], max_pivots=0).status is LPStatus.MAX_ITER_REACHED
    sol = solve_standard_lp(A, b, c, [1, 0])
    assert sol.status is LPStatus.SOLVED
    np.testing.assert_allclose(sol.x, [1.0, 0.0, 1.0], atol=1e-12)
