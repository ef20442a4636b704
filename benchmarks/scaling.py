"""How the cost grows with the number of contacts, the hand's DoF and the batch size.

Three sweeps, each side by side with the alternative on the same inputs (``common.py``'s
interleaved medians, verdicts compared at every point):

* contacts n = 2 … 20 (random 3-D contacts): ``form_closure`` vs scipy's HiGHS, exact
  ``force_closure`` vs Clarabel called directly (the margin SOCP), per call;
* hand DoF 1 … 64: ``hand.grasp`` with 4 fingertip contacts on generated URDF hands of four
  serial fingers, vs the bare Pinocchio floor (``targets.ContactFrameFloor``);
* batch size B = 1 … 10⁵: ``force_closure_batch`` on 3-contact grasps from plain arrays, vs
  a loop of ``force_closure`` and a loop of Clarabel calls (time per batch).

For each series the growth exponent k of cost ~ x^k is fitted by least squares in log-log.
Sizes whose projected time exceeds ``--max-seconds`` are skipped (the run stays within a few
minutes on a 2-core machine); skipped points are listed.

Run: ``python benchmarks/scaling.py [--quick] [--plot OUT.png] [--max-seconds S]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import common
import numpy as np
import targets
from common import check_verdicts, fit_exponent, fmt_time, interleaved

import prehensile as ph

#: Default cap on the projected seconds of one point of a sweep.
MAX_SECONDS = 15.0
CONTACTS = (2, 3, 4, 5, 6, 7, 8, 10, 12, 14, 16, 18, 20)
CONTACTS_QUICK = (3, 7)
DOFS = (1, 2, 4, 8, 16, 32, 64)
DOFS_QUICK = (1, 4)
BATCHES = (1, 10, 100, 1_000, 10_000, 100_000)
BATCHES_QUICK = (1, 10)


@dataclass
class Series:
    """One curve: cost (seconds) against a size, with its fitted exponent.

    Attributes:
        name: Legend label.
        x: Sizes measured.
        seconds: Median cost at each size.
        fit_from: Only sizes >= fit_from enter the fit (e.g. form closure solves an LP only
            from d + 1 = 7 contacts on; below, Proposition 1 decides without one).
        skipped: Sizes not measured because their projected time exceeded the cap.
    """

    name: str
    x: list[float] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    fit_from: float = 0.0
    skipped: list[float] = field(default_factory=list)
    errors: dict[float, str] = field(default_factory=dict)
    compared: dict[float, int] = field(default_factory=dict)

    def add(self, x: float, seconds: float) -> None:
        """Record one point."""
        self.x.append(x)
        self.seconds.append(seconds)

    @property
    def exponent(self) -> float:
        """K of seconds ~ x^k over the sizes >= fit_from."""
        pts = [(x, s) for x, s in zip(self.x, self.seconds) if x >= self.fit_from]
        return fit_exponent([p[0] for p in pts], [p[1] for p in pts])

    def at(self, x: float) -> float:
        """The cost at size x (nan if not measured)."""
        return self.seconds[self.x.index(x)] if x in self.x else math.nan


@dataclass
class Panel:
    """One sweep: a size axis and its series."""

    title: str
    xlabel: str
    ylabel: str
    series: list[Series]
    note: str = ""


# ====================================================================== contacts


def contact_sweep(quick: bool) -> Panel:
    """Form and force closure cost against the number of contacts.

    ``count`` random sets of 20 contacts on ellipsoids (``tests/problems.random_contacts``,
    inward normals tilted at random, μ in [0.3, 1]); size n takes the first n contacts of
    every set, so the geometry grows with n instead of being redrawn. Force closure is on
    non-defective grasps (every internal force controllable, h = 3n − 6 for n ≥ 3).
    """
    from problems import gn_matrix, random_contacts

    sizes = CONTACTS_QUICK if quick else CONTACTS
    count = 3 if quick else 12
    rng = np.random.default_rng(2)
    sets = [random_contacts(rng, max(sizes), spread=0.3) for _ in range(count)]
    mus = [rng.uniform(0.3, 1.0, size=max(sizes)) for _ in range(count)]
    fc, highs = Series("form_closure", fit_from=7), Series("HiGHS form closure", fit_from=7)
    exact, clar = Series("force_closure (exact)", fit_from=3), Series("Clarabel SOCP", fit_from=3)
    for n in sizes:
        problems = [gn_matrix(p[:n], nrm[:n]) for p, nrm in sets]
        row = targets._form_closure_row(f"{n} contacts", problems, _highs(), quick)
        fc.add(n, row.ours)
        highs.add(n, row.theirs)
        grasps = [
            ph.Grasp.from_matrices([ph.Contact(p[i], nrm[i], friction=mu[i]) for i in range(n)])
            for (p, nrm), mu in zip(sets, mus)
        ]
        _, per = targets.force_closure_pair(grasps, quick, batch=False, case=f", {n} contacts")
        exact.add(n, per["ours"])
        clar.add(n, per["clarabel"])
    return Panel(
        "cost vs contacts (3-D)",
        "contacts n",
        "seconds per grasp",
        [fc, highs, exact, clar],
        "Below d + 1 = 7 contacts form closure is decided by Proposition 1 without an LP. "
        "Exact force closure stops at the first interior point of a prehensile grasp; the more "
        "contacts, the more of these grasps are prehensile (all of them from 10 on), so its "
        "cost grows more slowly than the SOCP's.",
    )


def _highs() -> Callable[[np.ndarray], float]:
    from bench_form_closure import highs_textbook

    return highs_textbook


# ====================================================================== hand DoF


def finger_hand_urdf(dof: int, fingers: int = 4) -> str:
    """A URDF hand: a palm and ``fingers`` serial fingers sharing ``dof`` revolute joints.

    Finger f starts on a circle of radius 5 cm and gets ⌈dof/fingers⌉ or ⌊dof/fingers⌋
    joints (none: its tip is fixed to the palm); links are 3 cm long, the first joint of a
    finger turns about z (spread), the others about the finger's own y axis (curl).
    Fingertip links are ``finger_{f}_tip``.
    """
    counts = [dof // fingers + (1 if f < dof % fingers else 0) for f in range(fingers)]
    inertial = (
        '<inertial><mass value="0.01"/>'
        '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>'
    )
    parts = ['<?xml version="1.0"?>', f'<robot name="fingers_{dof}dof">']
    parts.append(f'<link name="palm">{inertial}</link>')
    for f, k in enumerate(counts):
        angle = 2 * math.pi * f / fingers
        parent, xyz = "palm", f"{0.05 * math.cos(angle):.6f} {0.05 * math.sin(angle):.6f} 0"
        rpy = f"0 0 {angle:.6f}"
        for j in range(k):
            link = f"finger_{f}_link_{j}"
            axis = "0 0 1" if j == 0 else "0 1 0"
            parts.append(f'<link name="{link}">{inertial}</link>')
            parts.append(
                f'<joint name="finger_{f}_joint_{j}" type="revolute">'
                f'<parent link="{parent}"/><child link="{link}"/>'
                f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                '<limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>'
            )
            parent, xyz, rpy = link, "0.03 0 0", "0 0 0"
        parts.append(f'<link name="finger_{f}_tip">{inertial}</link>')
        parts.append(
            f'<joint name="finger_{f}_tip_joint" type="fixed"><parent link="{parent}"/>'
            f'<child link="finger_{f}_tip"/><origin xyz="{xyz}" rpy="{rpy}"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts)


def finger_hand_grasp(dof: int, folder: Path) -> tuple[ph.Hand, np.ndarray, list[ph.Contact]]:
    """The generated hand, curled (every joint at 0.3 rad), and its fingertip contacts.

    One point contact with friction per fingertip, its normal towards the fingertips'
    centroid (raised by 2 cm).
    """
    path = folder / f"fingers_{dof}dof.urdf"
    path.write_text(finger_hand_urdf(dof))
    hand = ph.load_hand(path, fingertips=[f"finger_{f}_tip" for f in range(4)])
    q = np.full(hand.nq, 0.3)
    tips = hand.link_placements(q, hand.fingertips)
    centre = np.mean([T[:3, 3] for T in tips.values()], axis=0) + np.array([0, 0, 0.02])
    contacts = [
        ph.Contact(T[:3, 3], centre - T[:3, 3], friction=0.5, link=tip) for tip, T in tips.items()
    ]
    return hand, q, contacts


def dof_sweep(quick: bool) -> Panel:
    """hand.grasp and the Pinocchio floor against the hand's DoF (4 contacts)."""
    ours, floor = Series("hand.grasp"), Series("Pinocchio floor")
    with tempfile.TemporaryDirectory() as tmp:
        for dof in DOFS_QUICK if quick else DOFS:
            hand, q, contacts = finger_hand_grasp(dof, Path(tmp))
            try:
                row = targets.hand_grasp_row(hand, q, contacts, quick, f"{dof} DoF")
            except common.VerdictMismatch:
                raise
            except Exception as exc:  # a crash of the code under test: shown, not hidden
                ours.errors[dof] = f"{type(exc).__name__}: {exc}"
                continue
            ours.add(dof, row.ours)
            floor.add(dof, row.theirs)
    return Panel(
        "cost vs hand DoF (4 contacts)",
        "actuated DoF",
        "seconds per call",
        [ours, floor],
        "Generated URDF hands of four serial fingers. hand.grasp's cost is that of G, K and "
        "E (Eq. 10) on the 12 force components. Where the compiled kernel cannot certify that "
        "the joints reach every internal force (rank NᵀJ = 6 with a margin: not so for the "
        "defective hands of fewer than 6 DoF, nor for the nearly defective 8-DoF one) E takes "
        "the SVD path of Eq. (10).",
    )


# ====================================================================== batch size


def random_batch(
    rng: np.random.Generator, B: int, n: int = 3
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """B grasps of n point contacts with friction on the unit sphere, as plain arrays.

    Normals point inwards, tilted at random; μ in [0.2, 1]; every internal force
    controllable (E an orthonormal basis of N(G)). Returns points (B, n, 3), normals
    (B, n, 3), μ (B, n), G (B, 6, 3n) and E (B, 3n, 3n − 6).
    """
    points = rng.normal(size=(B, n, 3))
    points /= np.linalg.norm(points, axis=2, keepdims=True)
    normals = -points + 0.5 * rng.normal(size=(B, n, 3))
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    mu = rng.uniform(0.2, 1.0, size=(B, n))
    G = np.zeros((B, 6, 3 * n))
    for i in range(n):
        x, y, z = points[:, i].T
        zero = np.zeros(B)
        G[:, :3, 3 * i : 3 * i + 3] = np.eye(3)
        # moment of a force f at r: r × f = S(r) f (Eq. 7)
        G[:, 3:, 3 * i : 3 * i + 3] = np.stack(
            [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)],
            axis=1,
        )
    _, _, Vt = np.linalg.svd(G)
    E = np.ascontiguousarray(np.swapaxes(Vt[:, 6:, :], 1, 2))
    return points, normals, mu, G, E


def batch_sweep(quick: bool, max_seconds: float) -> Panel:
    """Time per batch call against the batch size B (3 contacts, non-defective)."""
    from prehensile.closure.force import (
        ForceClosureProblem,
        force_closure,
        force_closure_batch,
    )

    rng = np.random.default_rng(3)
    sizes = BATCHES_QUICK if quick else BATCHES
    batch, loop, clar = (
        Series("force_closure_batch", fit_from=1000),
        Series("loop of force_closure", fit_from=10),
        Series("loop of Clarabel", fit_from=10),
    )
    per_grasp = {"batch": math.nan, "loop": math.nan, "clarabel": math.nan}
    for B in sizes:
        points, normals, mu, _, E = random_batch(rng, B)
        grasps: list[list[ph.Contact]] = []
        sample = min(B, 100)
        for b in range(sample):
            grasps.append(
                [ph.Contact(points[b, i], normals[b, i], friction=mu[b, i]) for i in range(3)]
            )

        def run_batch(
            E: np.ndarray = E, normals: np.ndarray = normals, mu: np.ndarray = mu
        ) -> np.ndarray:
            problem = ForceClosureProblem.from_arrays(E, normals, mu, full_rank=True)
            return force_closure_batch(problem).is_prehensile

        def run_loop(
            E: np.ndarray = E,
            normals: np.ndarray = normals,
            mu: np.ndarray = mu,
            sample: int = sample,
        ) -> list[bool]:
            return [
                force_closure(
                    ForceClosureProblem.from_arrays(E[b], normals[b], mu[b], full_rank=True)
                ).is_prehensile
                for b in range(sample)
            ]

        def run_clarabel(E: np.ndarray = E, grasps: list[list[ph.Contact]] = grasps) -> list[float]:
            return [targets.clarabel_margin(E[b], c) for b, c in enumerate(grasps)]

        cases: dict[str, Callable[[], object]] = {}
        plans = (
            ("batch", run_batch, batch),
            ("loop", run_loop, loop),
            ("clarabel", run_clarabel, clar),
        )
        for key, fn, series in plans:
            expected = per_grasp[key] * B
            if key != "batch" and B > sample:
                series.skipped.append(B)  # loops: one point per size up to the sample size
            elif math.isfinite(expected) and expected > max_seconds:
                series.skipped.append(B)
            else:
                cases[key] = fn
        if not cases:
            continue
        # the largest sizes run once, untimed warm-up included in the budget
        rounds = 1 if B >= 100_000 else (3 if B >= 10_000 else (11 if B >= 1_000 else 41))
        timings, results = interleaved(
            cases,
            rounds=2 if quick else rounds,
            min_rounds=2 if quick else min(rounds, 3),
            budget=0.05 if quick else max_seconds,
            warmup=0 if B >= 100_000 else 1,
        )
        # verdicts on the sample: Clarabel's (timed or not) against each of ours
        margins = results.get("clarabel") or run_clarabel()
        decisive = targets._decisive(margins)
        ref = [t > 0 for t in margins]
        verdicts = results.get("batch")
        if verdicts is None:
            verdicts = force_closure_batch(
                ForceClosureProblem.from_arrays(
                    E[:sample], normals[:sample], mu[:sample], full_rank=True
                )
            ).is_prehensile
        batch.compared[B] = check_verdicts(
            f"batch of {B}", list(verdicts[:sample]), ref, other="Clarabel", decisive=decisive
        )
        if "loop" in results:
            check_verdicts(
                f"loop of {B}", results["loop"], ref, other="Clarabel", decisive=decisive
            )
        for key, _, series in plans:
            if key in timings:
                series.add(B, timings[key].median)
                per_grasp[key] = timings[key].median / B
    return Panel(
        "cost vs batch size (3 contacts)",
        "grasps B",
        "seconds per batch",
        [batch, loop, clar],
        "The loops run on the first 100 grasps of a batch only (larger sizes: skipped); the "
        "batch path's cost per grasp falls until the fixed cost of a call (gathering the arrays, "
        "building the result) is amortised; then it is that of the compiled kernel.",
    )


# ====================================================================== report


def run(quick: bool = False, max_seconds: float = MAX_SECONDS) -> list[Panel]:
    """All three sweeps."""
    return [contact_sweep(quick), dof_sweep(quick), batch_sweep(quick, max_seconds)]


def panel_table(panel: Panel, markdown: bool = False) -> str:
    """One sweep as a table: a row per size, a column per series, then the exponents."""
    sizes = sorted(
        {x for s in panel.series for x in s.x} | {x for s in panel.series for x in s.skipped}
    )
    header = [panel.xlabel] + [s.name for s in panel.series]
    body = []
    for x in sizes:
        cells = [f"{x:g}"]
        for s in panel.series:
            if x in s.errors:
                cells.append("error")
            elif x in s.skipped and x not in s.x:
                cells.append("skipped")
            else:
                cells.append(fmt_time(s.at(x)))
        body.append(cells)
    body.append(
        ["exponent k"]
        + [
            ("—" if math.isnan(s.exponent) else f"{s.exponent:.2f}")
            + (f" (x ≥ {s.fit_from:g})" if s.fit_from > min(s.x, default=0) else "")
            for s in panel.series
        ]
    )
    errors = [f"{s.name} at {x:g}: {msg}" for s in panel.series for x, msg in s.errors.items()]
    if markdown:
        lines = [f"**{panel.title}** ({panel.ylabel})", "", "| " + " | ".join(header) + " |"]
        lines.append("|" + "---|" * len(header))
        lines += ["| " + " | ".join(c) + " |" for c in body]
        lines += ["", *(f"- error: {e}" for e in errors)] if errors else []
        lines += ["", panel.note] if panel.note else []
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in [header, *body]) for i in range(len(header))]
    lines = [f"{panel.title} ({panel.ylabel})"]
    lines.append("  ".join(h.rjust(w) for h, w in zip(header, widths)))
    lines += ["  ".join(c.rjust(w) for c, w in zip(cells, widths)) for cells in body]
    lines += [f"  ERROR {e}" for e in errors]
    lines += [f"  ({panel.note})"] if panel.note else []
    return "\n".join(lines)


def plot(panels: Sequence[Panel], path: str | Path, subtitle: str = "") -> None:
    """A log-log PNG, one subplot per sweep, exponents in the legends."""
    common.need("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4))
    for ax, panel in zip(np.atleast_1d(axes), panels):
        for s in panel.series:
            if not s.x:
                continue
            k = s.exponent
            label = s.name + ("" if math.isnan(k) else f"  (k = {k:.2f})")
            ax.loglog(s.x, s.seconds, "o-", label=label, markersize=4)
        sizes = sorted({x for s in panel.series for x in s.x})
        ax.set_xticks(sizes, [f"{x:g}" for x in sizes], fontsize=7)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(panel.title, fontsize=10)
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel(panel.ylabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    if subtitle:
        fig.suptitle(subtitle, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes, a few rounds")
    parser.add_argument("--plot", metavar="OUT.png", help="write the log-log figure")
    parser.add_argument(
        "--max-seconds",
        type=float,
        default=MAX_SECONDS,
        help="skip sizes projected to take longer than this (default %(default)s)",
    )
    args = parser.parse_args(argv)
    try:
        panels = run(args.quick, args.max_seconds)
    except common.VerdictMismatch as exc:
        print(f"VERDICTS DIFFER: {exc}", file=sys.stderr)
        return 1
    for panel in panels:
        print(panel_table(panel))
        print()
    if args.plot:
        info = common.machine()
        plot(panels, args.plot, f"{info['cpu']}, {info['cores']} cores, {info['date']}")
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
