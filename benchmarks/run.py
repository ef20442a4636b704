"""Every benchmark of prehensile in one command, side by side with the alternatives.

Runs the target comparisons (``targets.py``: form closure vs scipy's HiGHS, exact force
closure vs Clarabel and cvxpy, ``hand.grasp`` vs the bare Pinocchio floor, the full
``analyse`` of an Allegro grasp, Example 6's sweep; ``analysis_targets.py``: the free-motion
cone vs cdd, the quality index vs scipy's minimiser) and the scaling sweeps
(``scaling.py``: contacts, hand DoF, batch size), prints one table, and optionally writes it
as markdown, as a log-log PNG, or into README.md between ``<!-- bench:start -->`` and
``<!-- bench:end -->``.

Every comparison also checks that both sides gave the same verdicts; any disagreement is
printed and the command exits with status 1.

Usage::

    pip install -e ".[bench]"      # Clarabel, cvxpy, matplotlib
    python benchmarks/run.py [--quick] [--check-only] [--markdown OUT.md] [--plot OUT.png]
                             [--readme] [--json OUT.json] [--no-scaling]

``--quick`` uses small inputs and few rounds (about a minute); ``--check-only`` runs the
smallest sizes to prove that the benchmark code runs and the verdicts agree (the test suite
does this), skipping tools that are not installed instead of failing.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import analysis_targets
import common
import gradient_targets
import load_shapes
import scaling
import startup_targets
import targets
from common import MissingTool, Row, VerdictMismatch

README = common.ROOT / "README.md"
START, END = "<!-- bench:start -->", "<!-- bench:end -->"
COMMAND = "python benchmarks/run.py"
#: Seconds a module benchmark script may take.
MODULE_TIMEOUT = 600

#: The target comparisons, in report order: (title, function of ``quick``).
SECTIONS: tuple[tuple[str, Callable[[bool], list[Row]]], ...] = (
    ("form closure", targets.form_closure_rows),
    ("free-motion cone", analysis_targets.free_motion_rows),
    ("force closure", targets.force_closure_rows),
    ("hand.grasp", targets.hand_rows),
    ("quality index", analysis_targets.quality_rows),
    ("analyse", targets.analyse_rows),
    ("Example 6 sweep", targets.sweep_rows),
    ("loads", targets.loads_rows),
    ("loads, every call shape", load_shapes.load_shape_rows),
    ("gradients", gradient_targets.gradient_rows),
    ("start-up", startup_targets.startup_rows),
)


def run_sections(
    quick: bool, check_only: bool, only: Sequence[str] = ()
) -> tuple[list[Row], list[str], list[str]]:
    """Run every target section; returns rows, failures (verdicts, crashes) and notes."""
    rows: list[Row] = []
    failures: list[str] = []
    notes: list[str] = []
    for title, fn in SECTIONS:
        if only and title not in only:
            continue
        t0 = time.perf_counter()
        try:
            got = fn(quick)
        except VerdictMismatch as exc:
            failures.append(f"VERDICTS DIFFER in {title}: {exc}")
            continue
        except MissingTool as exc:
            if not check_only:
                raise
            notes.append(f"{title}: skipped, {exc}")
            continue
        except Exception as exc:  # the code under test crashed: report it, run the rest
            failures.append(f"{title} FAILED: {type(exc).__name__}: {exc}")
            traceback.print_exc()
            continue
        rows.extend(got)
        print(f"  {title}: {len(got)} rows in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return rows, failures, notes


#: Module benchmarks reused through their functions by ``targets.py`` (not run again).
REUSED = ("bench_hand_grasp.py",)
#: Arguments for a quick run of a module benchmark.
QUICK_ARGS: dict[str, list[str]] = {
    "bench_force_closure.py": ["--quick"],
    "bench_snapshot.py": ["--repeats", "3"],
}


def module_benchmarks(quick: bool) -> tuple[list[tuple[str, str]], list[str]]:
    """Run each analysis's own ``benchmarks/bench_*.py`` script as it is, in a subprocess.

    Returns (script, its output) pairs and the failures: a non-zero exit status (the
    scripts exit 1 when their sides disagree).
    """
    outputs, failures = [], []
    for script in sorted(common.BENCHMARKS.glob("bench_*.py")):
        if script.name in REUSED:
            continue
        args = QUICK_ARGS.get(script.name, []) if quick else []
        t0 = time.perf_counter()
        try:
            r = subprocess.run(
                [sys.executable, str(script), *args],
                cwd=common.ROOT,
                capture_output=True,
                text=True,
                timeout=MODULE_TIMEOUT,
            )
        except subprocess.TimeoutExpired:
            failures.append(f"{script.name} did not finish in {MODULE_TIMEOUT} s")
            continue
        text = r.stdout.strip()
        outputs.append((script.name, text))
        if r.returncode != 0:
            tail = "\n".join(r.stderr.strip().splitlines()[-5:])
            failures.append(f"{script.name} exited with status {r.returncode}: {tail}")
        print(f"  {script.name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return outputs, failures


def largest_batch_row(panels: Sequence[scaling.Panel]) -> Row | None:
    """The batch path per grasp at the largest measured B against Clarabel per grasp.

    Both from the batch-size sweep of the same run: Clarabel's per-grasp cost is that of
    its loop over the first 100 grasps of a batch (the same random family).
    """
    panel = next((p for p in panels if p.title.startswith("cost vs batch size")), None)
    if panel is None:
        return None
    batch, _, clarabel = panel.series
    if not batch.x or not clarabel.x:
        return None
    B, big = batch.x[-1], batch.seconds[-1]
    per_clarabel = clarabel.seconds[-1] / clarabel.x[-1]
    row = Row(
        "force closure",
        f"batched, per grasp, B = {B:g} (scaling sweep)",
        big / B,
        "Clarabel direct",
        per_clarabel,
        inputs=int(B),
        compared=batch.compared.get(B, 0),
        note=f"Clarabel per grasp from its loop over {clarabel.x[-1]:g} grasps of the same "
        f"family; verdicts compared on the batch's first {min(B, 100):g}",
    )
    return common.speedup_target(row, 50)


def targets_summary(rows: Sequence[Row]) -> str:
    """One line per target row: met or not, with its numbers."""
    lines = []
    for r in rows:
        if r.target is None:
            continue
        value = r.ratio_text or common.fmt_time(r.ours)
        lines.append(
            f"- {'met' if r.met else 'NOT met'}: {r.benchmark}, {r.case}: {value} "
            f"(target {r.target})"
        )
    return "\n".join(lines)


def markdown_report(
    rows: Sequence[Row],
    panels: Sequence[scaling.Panel],
    info: dict[str, str],
    argv: Sequence[str],
    plot: str | None,
    notes: Sequence[str],
    modules: Sequence[tuple[str, str]] = (),
) -> str:
    """The performance section: how to reproduce, machine, tables, targets, figure."""
    flags = " ".join(a for a in argv if a in ("--quick", "--check-only"))
    parts = [
        "Install the comparison tools (Clarabel, cvxpy, matplotlib, pycddlib) and run every "
        "benchmark (about four minutes on two cores):",
        "",
        "```bash",
        'pip install -e ".[bench]"',
        f"{COMMAND} --readme --plot benchmarks/scaling.png",
        "```",
        "",
        f"Generated by `{COMMAND}{' ' + flags if flags else ''}` on {info['date']}: "
        f"{info['cpu']}, {info['cores']} cores, Python {info['python']} "
        f"({info['versions']}). Each row runs prehensile and the alternative on the same inputs "
        "in one process, interleaved, and reports medians; the verdicts of both sides are "
        "compared on every input (a disagreement fails the command).",
        "",
        common.table(rows, markdown=True),
        "",
        "Targets:",
        "",
        targets_summary(rows),
    ]
    if panels:
        parts += ["", "How the cost grows (median seconds; k is the fitted exponent, cost ~ x^k):"]
        for panel in panels:
            parts += ["", scaling.panel_table(panel, markdown=True)]
    if plot:
        parts += ["", f"![cost vs size, log-log]({plot})"]
    if modules:
        parts += [
            "",
            "Each analysis's own benchmark script, run by the same command (output as printed):",
        ]
        for name, text in modules:
            parts += [
                "",
                f"<details><summary><code>benchmarks/{name}</code></summary>",
                "",
                "```text",
                text,
                "```",
                "",
                "</details>",
            ]
    if notes:
        parts += ["", *(f"- note: {n}" for n in notes)]
    return "\n".join(parts)


def write_readme(section: str, readme: Path = README) -> None:
    """Replace the text between the bench markers (appending the section if absent)."""
    text = readme.read_text()
    block = f"{START}\n{section}\n{END}"
    if START in text and END in text:
        pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), flags=re.S)
        text = pattern.sub(lambda _: block, text, count=1)
    else:
        text = text.rstrip("\n") + f"\n\n## Performance\n\n{block}\n"
    readme.write_text(text)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small inputs, few rounds")
    parser.add_argument(
        "--check-only",
        action="store_true",
        help="smallest sizes: check that everything runs and verdicts agree; no timing claims",
    )
    parser.add_argument("--markdown", metavar="OUT.md", help="write the report as markdown")
    parser.add_argument("--plot", metavar="OUT.png", help="write the scaling figure")
    parser.add_argument(
        "--readme", action="store_true", help=f"rewrite README.md between {START} and {END}"
    )
    parser.add_argument("--json", metavar="OUT.json", help="write all numbers as JSON")
    parser.add_argument("--no-scaling", action="store_true", help="skip the scaling sweeps")
    parser.add_argument(
        "--only",
        action="append",
        default=[],
        help="run only this section (repeatable): " + ", ".join(t for t, _ in SECTIONS),
    )
    parser.add_argument(
        "--max-seconds",
        type=float,
        default=scaling.MAX_SECONDS,
        help="cap on the projected seconds of one scaling point",
    )
    args = parser.parse_args(argv)
    quick = args.quick or args.check_only
    if args.readme and args.check_only:
        parser.error("--readme needs real timings: drop --check-only")

    t0 = time.perf_counter()
    info = common.machine()
    print(
        f"prehensile benchmarks on {info['cpu']}, {info['cores']} cores, {info['date']}",
        file=sys.stderr,
    )
    rows, failures, notes = run_sections(quick, args.check_only, args.only)
    panels: list[scaling.Panel] = []
    if not args.no_scaling and not args.only:
        try:
            panels = scaling.run(quick, args.max_seconds)
        except VerdictMismatch as exc:
            failures.append(f"VERDICTS DIFFER in scaling: {exc}")
        except MissingTool as exc:
            if not args.check_only:
                raise
            notes.append(f"scaling: skipped, {exc}")

    derived = largest_batch_row(panels)
    if derived is not None:  # after the other force-closure rows
        at = max((i + 1 for i, r in enumerate(rows) if r.benchmark == "force closure"), default=0)
        rows.insert(at, derived)
    modules: list[tuple[str, str]] = []
    if args.check_only or args.only:
        notes.append("module benchmark scripts not run (--check-only / --only)")
    else:
        modules, module_failures = module_benchmarks(quick)
        failures += module_failures

    print(common.table(rows))
    print()
    print(targets_summary(rows))
    for panel in panels:
        print()
        print(scaling.panel_table(panel))
    for name, text in modules:
        print(f"\n== benchmarks/{name}\n{text}")
    for note in notes:
        print(f"note: {note}")
    if args.plot and panels:
        scaling.plot(panels, args.plot, f"{info['cpu']}, {info['cores']} cores, {info['date']}")
        print(f"wrote {args.plot}")
    plot_link = None
    if args.plot:
        plot_path = Path(args.plot).resolve()
        try:
            plot_link = str(plot_path.relative_to(README.parent))
        except ValueError:
            plot_link = str(plot_path)
    section = markdown_report(rows, panels, info, argv, plot_link, notes, modules)
    if args.markdown:
        Path(args.markdown).write_text(section + "\n")
        print(f"wrote {args.markdown}")
    if args.json:
        payload = {
            "machine": info,
            "rows": [r.to_dict() for r in rows],
            "scaling": [
                {
                    "title": p.title,
                    "series": [
                        {
                            "name": s.name,
                            "x": s.x,
                            "seconds": s.seconds,
                            "exponent": s.exponent,
                            "skipped": s.skipped,
                            "errors": {str(k): v for k, v in s.errors.items()},
                        }
                        for s in p.series
                    ],
                }
                for p in panels
            ],
            "failures": failures,
        }
        Path(args.json).write_text(json.dumps(payload, indent=1, default=str) + "\n")
        print(f"wrote {args.json}")
    if failures:
        print("\n".join(["", "FAILURES:", *failures]), file=sys.stderr)
        return 1
    if args.readme:
        write_readme(section)
        print(f"rewrote the performance section of {README}")
    print(f"done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
