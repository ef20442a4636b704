"""Exact force closure: prehensile (Algorithm 2) against Clarabel and cvxpy, side by side.

On the same random grasps, in one process, rounds interleaved (``common.interleaved``), the
script times

* ``ph.force_closure(grasp)``: the whole test from a Grasp, certificate included;
* ``ph.force_closure(problem)`` with the ``ForceClosureProblem`` built once (what a
  planner that re-tests a grasp, or sweeps it with warm starts, pays);
* ``ph.force_closure_batch(grasps)``, per grasp;
* Clarabel called directly on the margin SOCP of ``tests/socp_oracle.py``
  (max t s.t. ‖f_t,i‖ ≤ μ_i f_n,i − t, Σ f_n = 1, p = E y; prehensile iff t* > 0),
  problem set-up included;
* the same SOCP written in cvxpy and solved by Clarabel, a new Problem per grasp;

compares every verdict with Clarabel's (grasps with |t*| ≤ 1e-6 are within the solvers'
tolerances and not compared) and exits with status 1 on any disagreement. Medians per
grasp and ratios are printed, split by verdict, with the Newton iteration counts.

Run: ``python benchmarks/bench_force_closure.py [--quick] [--count N] [--contacts n]
[--large N]`` (about a minute).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common
from common import VerdictMismatch, check_verdicts, fmt_ratio, fmt_time, interleaved
from socp_oracle import margin, random_grasp
from targets import cvxpy_margin

import prehensile as ph

DECISIVE = 1e-6


def grasps_3d(rng: np.random.Generator, count: int, n: int) -> list[ph.Grasp]:
    """Random 3-D grasps of n point contacts with friction, 1-DoF to full-rank hands."""
    return [
        random_grasp(rng, n=n, planar=False, models="point_with_friction") for _ in range(count)
    ]


def defective_grasps(rng: np.random.Generator, count: int, n: int) -> list[ph.Grasp]:
    """Random 3-D grasps of n point contacts by defective hands: 0 < h < h0 (Eq. 10).

    Hand Jacobians of fewer DoF than the internal forces, so that the hand controls only
    part of N(G); drawn until ``count`` are defective with some controllable force.
    """
    out: list[ph.Grasp] = []
    while len(out) < count:
        g = random_grasp(rng, n=n, planar=False, models="point_with_friction")
        dof = int(rng.integers(1, g.h0 + 1))
        g = ph.Grasp.from_matrices(g.contacts, J=rng.normal(size=(g.m, dof)))
        if 0 < g.h < g.h0:
            out.append(g)
    return out


def allegro_grasps(count: int) -> list[ph.Grasp]:
    """``count`` copies of the Allegro grasp of ``targets.allegro_setup`` (hand.grasp, 16 DoF).

    4 fingertip contacts, object origin at the fingertips' centroid (as planners pass it).
    """
    from targets import allegro_setup

    hand, q, contacts = allegro_setup()
    centre = np.mean([c.position for c in contacts], axis=0)
    g = hand.grasp(q, contacts, object_origin=centre)
    return [g] * count


def call_shapes(rng: np.random.Generator, count: int) -> list[tuple[str, list[ph.Grasp]]]:
    """The call shapes users make, each a family of ``count`` grasps (named for the report).

    Point contacts with friction at 4, 10 and 20 contacts; soft fingers; frictionless
    contacts (10 and 20: in space fewer than 7 leave no internal force); a planar grasp; a
    defective hand's grasp; and the Allegro hand's grasp from its URDF. Hands range from
    1 DoF to full rank (``tests/socp_oracle.random_grasp``).
    """

    def family(n: int, models: str, planar: bool = False) -> list[ph.Grasp]:
        return [random_grasp(rng, n=n, planar=planar, models=models) for _ in range(count)]

    return [
        ("point, 4 contacts", family(4, "point_with_friction")),
        ("point, 10 contacts", family(10, "point_with_friction")),
        ("point, 20 contacts", family(20, "point_with_friction")),
        ("soft finger, 4 contacts", family(4, "soft_finger")),
        ("frictionless, 10 contacts", family(10, "frictionless")),
        ("frictionless, 20 contacts", family(20, "frictionless")),
        ("planar, 4 contacts", family(4, "point_with_friction", planar=True)),
        ("defective hand, 4 contacts", defective_grasps(rng, count, 4)),
        ("Allegro hand.grasp, 4 contacts", allegro_grasps(count)),
    ]


def run(count: int, n: int, rounds: int, budget: float, cvxpy_count: int, large: int) -> int:
    rng = np.random.default_rng(4)
    grasps = grasps_3d(rng, count, n)
    problems = [ph.ForceClosureProblem.from_grasp(g) for g in grasps]

    batch_problem = ph.ForceClosureProblem.from_grasps(grasps)
    cases = {
        "force_closure(grasp)": lambda: [ph.force_closure(g) for g in grasps],
        "force_closure(problem)": lambda: [ph.force_closure(p) for p in problems],
        "force_closure_batch": lambda: ph.force_closure_batch(grasps),
        "force_closure_batch(problem)": lambda: ph.force_closure_batch(batch_problem),
        "Clarabel direct": lambda: [margin(g.E, g.contacts).t for g in grasps],
    }
    timings, results = interleaved(cases, rounds=rounds, budget=budget)
    t_star = np.array(results["Clarabel direct"])
    decisive = [math.isfinite(t) and abs(t) > DECISIVE for t in t_star]
    reference = [bool(t > 0) for t in t_star]
    single = results["force_closure(grasp)"]
    verdicts = {
        "force_closure(grasp)": [r.is_prehensile for r in single],
        "force_closure(problem)": [r.is_prehensile for r in results["force_closure(problem)"]],
        "force_closure_batch": list(results["force_closure_batch"].is_prehensile),
        "force_closure_batch(problem)": list(results["force_closure_batch(problem)"].is_prehensile),
    }
    failures = 0
    for name, v in verdicts.items():
        try:
            compared = check_verdicts(name, v, reference, other="Clarabel", decisive=decisive)
        except VerdictMismatch as exc:
            print(f"VERDICT MISMATCH: {exc}")
            failures += 1
            continue
        print(f"{name}: verdicts agree with Clarabel on {compared}/{count} grasps")
    bad = [i for i, r in enumerate(single) if not r.check()]
    if bad:
        print(f"CERTIFICATE CHECK FAILED on grasps {bad[:10]}")
        failures += 1

    per = {k: v.median / count for k, v in timings.items()}
    clarabel = per["Clarabel direct"]
    print(f"\n{count} grasps, {n} point contacts, median of rounds, per grasp:")
    for name, seconds in per.items():
        ratio = (
            "" if name == "Clarabel direct" else f"  {fmt_ratio(clarabel / seconds)} vs Clarabel"
        )
        print(f"  {name:26s} {fmt_time(seconds):>10s}{ratio}")

    # by verdict: time each subset alone (the batch splits its work differently)
    its = np.array([r.iterations for r in single])
    prehensile = np.array([r.is_prehensile for r in single])
    statuses = {
        s: int(sum(r.status == s for r in single))
        for s in ("prehensile", "not_prehensile", "marginal", "undecided")
    }
    print(
        f"\nstatuses {statuses}; Newton steps: mean {its.mean():.2f}, "
        f"median {np.median(its):.0f}, max {its.max()} "
        f"(prehensile mean {its[prehensile].mean() if prehensile.any() else math.nan:.2f}, "
        f"not prehensile mean {its[~prehensile].mean() if (~prehensile).any() else math.nan:.2f})"
    )
    for label, mask in (("prehensile", prehensile), ("not prehensile", ~prehensile)):
        idx = np.flatnonzero(mask)
        if idx.size < 2:
            continue
        sub = [problems[i] for i in idx]
        subg = [grasps[i] for i in idx]
        tm, _ = interleaved(
            {
                "ours": lambda sub=sub: [ph.force_closure(p) for p in sub],
                "clarabel": lambda subg=subg: [margin(g.E, g.contacts).t for g in subg],
            },
            rounds=rounds,
            budget=budget / 2,
        )
        ours, theirs = tm["ours"].median / idx.size, tm["clarabel"].median / idx.size
        print(
            f"  {label:15s} ({idx.size:4d}): force_closure(problem) {fmt_time(ours)}, "
            f"Clarabel {fmt_time(theirs)}, ratio {fmt_ratio(theirs / ours)}"
        )

    # a large batch, where the fixed cost of a batched Newton step is shared by many grasps
    big = grasps_3d(np.random.default_rng(5), large, n)
    big_problem = ph.ForceClosureProblem.from_grasps(big)
    sample = big[:200]
    tm, res = interleaved(
        {
            "batch": lambda: ph.force_closure_batch(big),
            "batch(problem)": lambda: ph.force_closure_batch(big_problem),
            "clarabel": lambda: [margin(g.E, g.contacts).t for g in sample],
        },
        rounds=max(3, rounds // 4),
        budget=budget,
    )
    t_big = [margin(g.E, g.contacts).t for g in big]
    try:
        check_verdicts(
            f"batch of {large}",
            list(res["batch"].is_prehensile),
            [t > 0 for t in t_big],
            other="Clarabel",
            decisive=[math.isfinite(t) and abs(t) > DECISIVE for t in t_big],
        )
    except VerdictMismatch as exc:
        print(f"VERDICT MISMATCH: {exc}")
        failures += 1
    per_cl = tm["clarabel"].median / len(sample)
    for name in ("batch", "batch(problem)"):
        per_b = tm[name].median / large
        print(
            f"\nforce_closure_{name} of {large}: {fmt_time(per_b)} per grasp, "
            f"{fmt_ratio(per_cl / per_b)} vs Clarabel ({fmt_time(per_cl)})",
            end="",
        )
    print()

    few = grasps[:cvxpy_count]
    try:
        common.need("cvxpy")
    except common.MissingTool as exc:
        print(f"\ncvxpy skipped: {exc}")
        return failures
    tm, res = interleaved(
        {
            "ours": lambda: [ph.force_closure(g) for g in few],
            "cvxpy": lambda: [cvxpy_margin(g.E, g.contacts) for g in few],
        },
        rounds=rounds,
        budget=budget,
    )
    t_cvx = res["cvxpy"]
    try:
        check_verdicts(
            "force closure vs cvxpy",
            [r.is_prehensile for r in res["ours"]],
            [t > 0 for t in t_cvx],
            other="cvxpy",
            decisive=[math.isfinite(t) and abs(t) > DECISIVE for t in t_cvx],
        )
    except VerdictMismatch as exc:
        print(f"VERDICT MISMATCH: {exc}")
        failures += 1
    ours, theirs = tm["ours"].median / len(few), tm["cvxpy"].median / len(few)
    print(
        f"\ncvxpy + Clarabel ({len(few)} grasps): {fmt_time(theirs)} per grasp; "
        f"force_closure(grasp) {fmt_time(ours)}: {fmt_ratio(theirs / ours)}"
    )
    return failures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="few grasps and rounds")
    parser.add_argument("--count", type=int, default=300, help="number of grasps")
    parser.add_argument("--contacts", type=int, default=3, help="contacts per grasp")
    parser.add_argument("--large", type=int, default=4000, help="size of the large batch")
    args = parser.parse_args()
    if args.quick:
        failures = run(30, args.contacts, rounds=3, budget=0.5, cvxpy_count=5, large=200)
    else:
        failures = run(
            args.count, args.contacts, rounds=21, budget=3.0, cvxpy_count=40, large=args.large
        )
    if failures:
        print(f"\n{failures} check(s) FAILED")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
