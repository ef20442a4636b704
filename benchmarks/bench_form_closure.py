"""Form-closure test: prehensile against scipy's HiGHS, side by side, same problems.

For each problem family the script times

* ``prehensile.form_closure(A)``: the whole test — SVD (rank and nullspace), the margin LP
  (solved exactly on its optimal basis, ProxQP where that does not check out), and the
  certificate (positive null vector or free motion) checked;
* ``scipy.optimize.linprog(method="highs")`` on the textbook LP of Proposition 2
  (max t s.t. A x = 0, x ≥ t, Σx ≤ 1, t ≥ 0): the LP only, no rank test, no certificate;
* HiGHS on the same nullspace-reduced LP prehensile solves (max t s.t. Z y ≥ t, 1ᵀZy ≤ 1),
  to separate the formulation from the solver;

checks that the verdicts agree, and prints the ratios of median times (rounds of the
sides interleaved, so machine load hits them alike) and how many margin LPs the exact
basis solve decided without ProxQP. It also times the free-motion cone
(``free_motion_cone``: its compiled double description, and Algorithm 1's enumeration)
against cdd's double description for reference; the target rows with their answers compared
are in ``analysis_targets.py``.

Run: ``python benchmarks/bench_form_closure.py`` (about a minute).
"""

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from problems import EXAMPLE1_GN, gn_matrix, random_contacts

import prehensile as ph

ROUNDS = 7


def highs_textbook(A: np.ndarray) -> float:
    d, n = A.shape
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_ub = np.vstack([np.hstack([-np.eye(n), np.ones((n, 1))]), np.append(np.ones(n), 0.0)])
    b_ub = np.append(np.zeros(n), 1.0)
    A_eq = np.hstack([A, np.zeros((d, 1))])
    res = linprog(
        c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.zeros(d), bounds=(0, None), method="highs"
    )
    return n * float(res.x[-1])


def highs_reduced(A: np.ndarray) -> float:
    n = A.shape[1]
    _, s, Vt = np.linalg.svd(A)
    r = int(np.sum(s > 1e-9 * s[0]))
    Z = Vt[r:].T
    k = Z.shape[1]
    if k == 0:
        return 0.0
    c = np.zeros(k + 1)
    c[-1] = -1.0
    A_ub = np.vstack([np.hstack([-Z, np.ones((n, 1))]), np.append(Z.sum(0), 0.0)])
    b_ub = np.append(np.zeros(n), 1.0)
    bounds = [(None, None)] * k + [(0, None)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    return n * float(res.x[-1])


def per_call(
    sides: list[Callable[[np.ndarray], object]], problems: list[np.ndarray]
) -> list[float]:
    """Median time per problem (µs) of each side, rounds interleaved so load hits all alike."""
    times: list[list[float]] = [[] for _ in sides]
    for r in range(ROUNDS):
        order = list(range(len(sides)))
        order = order[r % len(order) :] + order[: r % len(order)]  # rotate who goes first
        for i in order:
            t0 = time.perf_counter()
            for A in problems:
                sides[i](A)
            times[i].append((time.perf_counter() - t0) / len(problems) * 1e6)
    return [float(np.median(t)) for t in times]


def family(rng: np.random.Generator, n: int, planar: bool, count: int) -> list[np.ndarray]:
    spreads = (0.1, 0.3, 1.0)
    return [gn_matrix(*random_contacts(rng, n, planar, spreads[i % 3])) for i in range(count)]


def main() -> int:
    rng = np.random.default_rng(1995)
    families = [("Example 1 cube, 7 contacts", [EXAMPLE1_GN] * 20)]
    for n in (7, 10, 15, 20):
        families.append((f"random 3-D, {n} contacts", family(rng, n, False, 60)))
    for n in (4, 8):
        families.append((f"random planar, {n} contacts", family(rng, n, True, 60)))

    print("form closure: verdict + certificate (prehensile) vs the LP alone (HiGHS)\n")
    head = (
        f"{'problems':28s} {'closed':>7s} {'agree':>6s} {'exact':>6s} {'prehensile':>11s} "
        f"{'HiGHS':>9s} {'ratio':>6s} {'HiGHS-Z':>9s} {'ratio':>6s}"
    )
    print(head)
    print("-" * len(head))
    worst = np.inf
    disagreements = 0
    for name, problems in families:
        ours = [ph.form_closure(A) for A in problems]
        ref = [highs_textbook(A) for A in problems]
        closed = sum(r.is_form_closure for r in ours)
        agree = sum(
            r.is_form_closure == (t > 1e-6 and np.linalg.matrix_rank(A) == A.shape[0])
            for r, t, A in zip(ours, ref, problems)
        )
        assert all(r.check() for r in ours), "a certificate failed its check"
        exact = sum(r.lp is not None and not r.lp.solver_status.startswith("PROXQP") for r in ours)
        t_ours, t_highs, t_red = per_call(
            [ph.form_closure, highs_textbook, highs_reduced], problems
        )
        worst = min(worst, t_highs / t_ours)
        print(
            f"{name:28s} {closed:4d}/{len(problems):<2d} {agree:3d}/{len(problems):<2d}"
            f" {exact:3d}/{len(problems):<2d}"
            f" {t_ours:8.0f} µs {t_highs:6.0f} µs {t_highs / t_ours:5.1f}x"
            f" {t_red:6.0f} µs {t_red / t_ours:5.1f}x"
        )
        if agree != len(problems):
            print(f"  verdicts differ on {len(problems) - agree} problems")
            disagreements += len(problems) - agree
    print(
        f"\nsmallest speed-up over HiGHS (textbook LP): {worst:.1f}x "
        f"(target 10x: {'met' if worst >= 10 else 'not met on this run'})"
    )

    import cdd  # test-only oracle, timed for reference

    def cdd_cone(A: np.ndarray) -> object:
        rows = [[0.0, *A[:, i]] for i in range(A.shape[1])]
        mat = cdd.matrix_from_array(rows, rep_type=cdd.RepType.INEQUALITY)
        return cdd.copy_generators(cdd.polyhedron_from_matrix(mat))

    def enumeration(A: np.ndarray) -> object:
        return ph.free_motion_cone(A, method="enumeration")

    print("\nfree-motion cone: prehensile (double description; Algorithm 1's enumeration) vs cdd")
    for n in (8, 12, 20):
        problems = []
        for _ in range(3):
            points, normals = random_contacts(rng, n, False, 0.2)
            points[:, 2] = -np.abs(points[:, 2])  # contacts below, pushing up: a real cone
            normals[:, 2] = np.abs(normals[:, 2])
            problems.append(gn_matrix(points, normals))
        t_alg, t_enum, t_cdd = per_call([ph.free_motion_cone, enumeration, cdd_cone], problems)
        rays = np.mean([ph.free_motion_cone(A).rays.shape[1] for A in problems])
        print(
            f"  {n:2d} contacts in space: {t_alg / 1e3:6.3f} ms"
            f" (enumeration {t_enum / 1e3:6.2f} ms) vs cdd {t_cdd / 1e3:5.2f} ms:"
            f" {t_cdd / t_alg:4.1f}x  ({rays:.0f} rays on average)"
        )
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
