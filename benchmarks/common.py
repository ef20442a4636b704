"""Timing and reporting helpers shared by the benchmarks.

Every comparison here follows one protocol, so that machine load (this is often a shared
2-core box) hits every side alike:

* all sides run on the SAME inputs, in the same process;
* repetitions are interleaved: round r runs side A, then B, then C, ... (the order rotates
  from round to round), instead of all of A's repetitions followed by all of B's;
* the figure reported is the median over rounds, and comparisons are ratios of medians;
* every side's answers are compared: a benchmark whose sides disagree raises
  :class:`VerdictMismatch`, and ``benchmarks/run.py`` exits non-zero.
"""

from __future__ import annotations

import gc
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"
BENCHMARKS = ROOT / "benchmarks"
for _folder in (TESTS, BENCHMARKS):  # shared problem builders (tests/problems.py) and siblings
    if str(_folder) not in sys.path:
        sys.path.insert(0, str(_folder))

#: A round stops adding repetitions once a case has used this many seconds in total ...
DEFAULT_BUDGET = 2.0
#: ... but never before this many rounds (a median of fewer is too noisy).
MIN_ROUNDS = 5


class VerdictMismatch(RuntimeError):
    """Two sides of a benchmark gave different verdicts on the same input."""


class MissingTool(RuntimeError):
    """A comparison tool of the ``bench`` extra is not installed."""


def need(module: str) -> Any:
    """Import an optional comparison tool, or raise :class:`MissingTool` saying how to get it."""
    try:
        return __import__(module)
    except ImportError as exc:
        raise MissingTool(
            f'{module} is not installed: pip install -e ".[bench]" installs the comparison tools'
        ) from exc


# ====================================================================== timing


@dataclass
class Timing:
    """Wall times of one case, one sample per round (seconds per call of the case)."""

    samples: list[float] = field(default_factory=list)

    @property
    def median(self) -> float:
        """Median over rounds (seconds)."""
        return float(np.median(self.samples)) if self.samples else math.nan

    @property
    def spread(self) -> float:
        """Interquartile range relative to the median: how noisy the rounds were."""
        if len(self.samples) < 4:
            return math.nan
        q1, q3 = np.percentile(self.samples, [25, 75])
        return float((q3 - q1) / self.median)


def interleaved(
    cases: Mapping[str, Callable[[], Any]],
    *,
    rounds: int = 50,
    budget: float = DEFAULT_BUDGET,
    min_rounds: int = MIN_ROUNDS,
    warmup: int = 1,
) -> tuple[dict[str, Timing], dict[str, Any]]:
    """Time several cases, interleaved round by round.

    Each round calls every case once, in an order rotated by one position each round. The
    loop ends after ``rounds`` rounds, or earlier, after at least ``min_rounds``, once the
    slowest case has used ``budget`` seconds. The garbage collector is paused during a round
    (as ``timeit`` does) so that no side pays for another's garbage inside a timed call.

    Args:
        cases: Name -> a callable with no arguments; its return value is kept.
        rounds: Upper bound on rounds.
        budget: Seconds of the slowest case after which no new round starts.
        min_rounds: Rounds always run.
        warmup: Untimed calls of each case first (imports, caches, lazy set-up); 0 for
            cases too long to run twice.

    Returns:
        The timings by name (seconds per call), and each case's return value from its
        first call, for the verdict checks.
    """
    names = list(cases)
    results: dict[str, Any] = {}
    for name in names:
        for _ in range(warmup):
            results[name] = cases[name]()
    timings = {name: Timing() for name in names}
    clock = time.perf_counter
    gc_was_enabled = gc.isenabled()
    try:
        for r in range(max(rounds, min_rounds)):
            order = names[r % len(names) :] + names[: r % len(names)]
            gc.disable()
            for name in order:
                fn = cases[name]
                t0 = clock()
                out = fn()
                timings[name].samples.append(clock() - t0)
                results.setdefault(name, out)
            if gc_was_enabled:
                gc.enable()  # collections happen between rounds, never inside a timed call
            spent = max(sum(t.samples) for t in timings.values())
            if r + 1 >= min_rounds and spent > budget:
                break
    finally:
        if gc_was_enabled:
            gc.enable()
    return timings, results


def ratio(slow: float, fast: float) -> float:
    """Slow / fast: how many times faster ``fast`` is (nan if either is missing)."""
    if not (math.isfinite(slow) and math.isfinite(fast)) or fast <= 0:
        return math.nan
    return slow / fast


# ====================================================================== verdicts


def check_verdicts(
    benchmark: str,
    ours: Sequence[Any],
    theirs: Sequence[Any],
    *,
    other: str,
    decisive: Sequence[bool] | None = None,
    labels: Sequence[str] | None = None,
) -> int:
    """Raise :class:`VerdictMismatch` unless both sides agree on every decisive input.

    Args:
        benchmark: Name of the benchmark, for the message.
        ours: This project's verdict per input.
        theirs: The alternative's verdict per input.
        other: Name of the alternative, for the message.
        decisive: Per input, False where the reference value is too close to the boundary
            for its solver's tolerance to decide (those inputs are not compared).
        labels: Per input, a name for the message.

    Returns:
        The number of inputs compared.
    """
    if len(ours) != len(theirs):
        raise VerdictMismatch(
            f"{benchmark}: {len(ours)} verdicts from prehensile but {len(theirs)} from {other}"
        )
    keep = [True] * len(ours) if decisive is None else list(decisive)
    bad = [i for i, (a, b, k) in enumerate(zip(ours, theirs, keep)) if k and a != b]
    if bad:
        names = [labels[i] if labels is not None else f"input {i}" for i in bad[:5]]
        detail = ", ".join(
            f"{n}: prehensile {ours[i]!r}, {other} {theirs[i]!r}" for n, i in zip(names, bad)
        )
        raise VerdictMismatch(
            f"{benchmark}: prehensile and {other} disagree on {len(bad)} of {sum(keep)} "
            f"inputs ({detail}{', ...' if len(bad) > 5 else ''})"
        )
    return sum(keep)


# ====================================================================== results


@dataclass
class Row:
    """One line of the report: a measurement, optionally against an alternative and a target.

    Attributes:
        benchmark: Group (e.g. ``"force closure"``).
        case: What was measured (e.g. ``"single grasp, 3 contacts"``).
        ours: Median seconds per unit of this project (per grasp, per call, ...).
        other: Name of the alternative, or None for an absolute measurement.
        theirs: Median seconds per unit of the alternative.
        target: The goal, e.g. ``">= 5x"`` or ``"< 1 s"``, or None.
        met: Whether the goal is met (None without a target).
        inputs: How many inputs each side ran on.
        compared: How many verdicts were compared (and agreed).
        note: Anything the reader should know (skipped marginal inputs, breakdown).
        relation: ``"faster"`` (the alternative is a competitor: report theirs/ours),
            ``"floor"`` (the alternative is a lower bound: report ours/theirs) or
            ``"absolute"`` (no alternative).
    """

    benchmark: str
    case: str
    ours: float
    other: str | None = None
    theirs: float = math.nan
    target: str | None = None
    met: bool | None = None
    inputs: int = 1
    compared: int = 0
    note: str = ""
    relation: str = "faster"

    @property
    def speedup(self) -> float:
        """Theirs / ours (> 1: this project is faster)."""
        return ratio(self.theirs, self.ours)

    @property
    def overhead(self) -> float:
        """Ours / theirs: how many times the floor this project takes."""
        return ratio(self.ours, self.theirs)

    @property
    def ratio_text(self) -> str:
        """The ratio as the reader wants it: ``12x faster`` or ``3.1x floor``."""
        if self.relation == "faster" and self.other:
            if self.speedup < 1:
                return f"{fmt_ratio(1 / self.speedup)} slower"
            return f"{fmt_ratio(self.speedup)} faster"
        if self.relation == "floor":
            return f"{fmt_ratio(self.overhead)} floor"
        return ""

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["speedup"] = self.speedup
        out["overhead"] = self.overhead
        return out


def speedup_target(row: Row, at_least: float) -> Row:
    """Set ``row.target``/``row.met`` for a goal "at least ``at_least`` times faster"."""
    row.target = f">= {at_least:g}x"
    row.met = bool(row.speedup >= at_least)
    return row


def fmt_time(seconds: float) -> str:
    """A duration with a readable unit (ns, µs, ms, s)."""
    if not math.isfinite(seconds):
        return "—"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def fmt_ratio(x: float) -> str:
    """A ratio as ``12.3x`` (— when missing)."""
    return "—" if not math.isfinite(x) else f"{x:.3g}x"


def _verdict(row: Row) -> str:
    if row.met is None:
        return ""
    return "met" if row.met else "NOT met"


def table(rows: Iterable[Row], markdown: bool = False) -> str:
    """The rows as a fixed-width text table (notes listed below it) or a markdown table."""
    rows = list(rows)
    header = ["benchmark", "case", "prehensile", "alternative", "its time", "ratio", "target", ""]
    body = [
        [
            r.benchmark,
            r.case,
            fmt_time(r.ours),
            r.other or "",
            fmt_time(r.theirs) if r.other else "",
            r.ratio_text,
            r.target or "",
            _verdict(r),
        ]
        for r in rows
    ]
    if markdown:
        header[-1] = "status"
        lines = ["| " + " | ".join([*header, "notes"]) + " |", "|" + "---|" * (len(header) + 1)]
        lines += [
            "| " + " | ".join([*cells, r.note.replace("|", "/")]) + " |"
            for cells, r in zip(body, rows)
        ]
        return "\n".join(lines)
    widths = [max(len(str(c)) for c in col) for col in zip(header, *body)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip() for cells in body]
    notes = [f"  {r.benchmark}, {r.case}: {r.note}" for r in rows if r.note]
    return "\n".join(lines + (["", "notes:", *notes] if notes else []))


# ====================================================================== scaling


def fit_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """Least-squares slope of log y against log x: y ~ x^k returns k (nan if < 2 points)."""
    lx = np.log(np.asarray(x, dtype=float))
    ly = np.log(np.asarray(y, dtype=float))
    ok = np.isfinite(lx) & np.isfinite(ly)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(lx[ok], ly[ok], 1)[0])


# ====================================================================== machine


def machine() -> dict[str, str]:
    """The CPU model (``lscpu``), core count, date and the versions that matter."""
    model = platform.processor() or platform.machine()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in out.splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except (OSError, subprocess.SubprocessError):
        pass
    versions = []
    for dist in ("prehensile", "numpy", "numba", "pin", "proxsuite", "scipy", "clarabel", "cvxpy"):
        try:
            versions.append(f"{dist} {metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            pass
    return {
        "cpu": model,
        "cores": str(os.cpu_count() or "?"),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "python": platform.python_version(),
        "versions": ", ".join(versions),
    }
