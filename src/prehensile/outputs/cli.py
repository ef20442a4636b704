"""prehensile: what a robot grasp can and cannot do, after Bicchi (IJRR 1995).

Exit codes: 0 success, 2 bad input (file, schema, URDF, q, output path), 1 internal error.
An output (--json, --html, OUT, --out) is a new file or a regular one (a symbolic link to one
is written through), never an input, a directory or a device; it is written whole or not at
all, keeping the permissions of the file it replaces.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..closure.force import force_closure
from ..errors import PrehensileError, SpecError
from ..hands.carried import carry_contacts
from ..hands.urdf import mesh_files
from ..model.contact import contact_patches
from ..quality.index import quality_index
from .analysis import GraspReport, analyse
from .configs import read_configs
from .datasets.command import run_batch_folder, wants_folder
from .files import STDOUT, OutputFile, output_file, refuse_same, write_text
from .grasp_builder import build_grasp
from .grasp_file import GraspSpec, load_spec
from .load_spec import load_options
from .load_text import load_block

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
#: Force components below this fraction of the contact's largest are printed as 0.
PRINT_ZERO = 1e-12
#: The installed distribution's version (the package root is a layer below; not imported).
__version__ = version("prehensile")


class _ArgumentParser(argparse.ArgumentParser):
    """Argparse that reports usage errors with exit code 2 and one line on stderr."""

    def error(self, message: str) -> Any:
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"prehensile: error: {message}\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``prehensile`` command."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.run(args))
    except PrehensileError as exc:
        if args.debug:
            raise
        print(f"prehensile: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("prehensile: interrupted", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"prehensile: internal error: {type(exc).__name__}: {exc} (run with --debug "
            "for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="prehensile", description=__doc__)
    parser.add_argument("--version", action="version", version=f"prehensile {__version__}")
    common = _ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", parser_class=_ArgumentParser)

    p = sub.add_parser("analyse", parents=[common], help="analyse a grasp file and report")
    p.add_argument("file", type=Path, help="grasp file (.yaml, .yml or .json)")
    p.add_argument("--json", metavar="OUT", help="write the report as JSON to OUT (- for stdout)")
    p.add_argument("--html", metavar="OUT", type=Path, help="write a meshcat HTML snapshot")
    p.add_argument("--quiet", action="store_true", help="print no text report")
    p.set_defaults(run=_cmd_analyse)

    p = sub.add_parser("snapshot", parents=[common], help="write a grasp's HTML snapshot")
    p.add_argument("file", type=Path, help="grasp file")
    p.add_argument("out", type=Path, help="HTML file to write")
    p.set_defaults(run=_cmd_snapshot)

    p = sub.add_parser("hands", parents=[common], help="list the hands known by name")
    p.set_defaults(run=_cmd_hands)

    p = sub.add_parser(
        "batch",
        parents=[common],
        help="analyse one grasp file at many configurations",
        description="Contacts move with their links: a contact given at the file's q keeps its "
        "position and normal in its link's frame at every configuration.",
    )
    p.add_argument(
        "file", type=Path, help="grasp file (its q is the reference configuration), or a .jsonl "
        "dataset of grasp files")  # fmt: skip
    p.add_argument("--configs", type=Path, help="configurations: .csv, .npy (or .parquet)")
    p.add_argument("--out", type=Path, required=True, help="results: .csv, .jsonl, or a folder")
    p.add_argument("--no-quality", action="store_true", help="skip the quality index")
    # Datasets into a results folder (prehensile.outputs.datasets), on Dask if asked.
    p.add_argument("--workers", type=int, help="a local Dask cluster of N worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--partition-size", type=int, help="grasps per partition (folder output)")
    p.add_argument("--format", choices=("parquet", "jsonl"), default="parquet",
                   help="partition files of a results folder")  # fmt: skip
    p.add_argument("--no-metrics", action="store_true", help="skip the classic metrics (folder)")
    p.set_defaults(run=_cmd_batch)

    p = sub.add_parser(
        "compile",
        parents=[common],
        help="compile the numerical kernels ahead (once after installing)",
        description="Compiles every numba kernel into numba's cache, so that no later command "
        "waits for a compilation. Runs once after installing; later runs load the cache.",
    )
    p.add_argument("--jobs", type=int, help="processes (default: 2, at most the CPUs)")
    p.set_defaults(run=_cmd_compile)

    for name in ("analyse", "snapshot", "hands", "batch", "compile"):
        sub.choices[name].set_defaults(debug=False)
    parser.set_defaults(debug=False)
    return parser


# ------------------------------------------------------------------------- commands
def _cmd_analyse(args: argparse.Namespace) -> int:
    inputs = [("the grasp file", args.file)]
    json_out = None if args.json in (None, STDOUT) else output_file(args.json, "--json", inputs)
    html_out = None if args.html is None else output_file(args.html, "--html", inputs)
    refuse_same([json_out, html_out])
    t0 = time.perf_counter()
    spec = load_spec(args.file)
    grasp = build_grasp(spec)
    _refuse_hand_files(grasp, json_out, html_out)
    report = analyse(grasp, **_quality_options(spec), **load_options(spec.loads, grasp))
    # The snapshot is drawn before anything is written: a grasp it cannot draw leaves no
    # JSON behind either.
    page = None if html_out is None else _snapshot_html(report, spec)
    elapsed = time.perf_counter() - t0
    if args.json == STDOUT:
        sys.stdout.write(_report_json(report))
    elif json_out is not None:
        write_text(json_out, _report_json(report))
    if html_out is not None and page is not None:
        write_text(html_out, page)
    if not args.quiet and args.json != STDOUT:
        sys.stdout.write(format_report(report, spec, elapsed))
    return EXIT_OK


def _cmd_snapshot(args: argparse.Namespace) -> int:
    out = output_file(args.out, "OUT", [("the grasp file", args.file)])
    spec = load_spec(args.file)
    grasp = build_grasp(spec)
    _refuse_hand_files(grasp, out)
    report = analyse(grasp, **_quality_options(spec), **load_options(spec.loads, grasp))
    write_text(out, _snapshot_html(report, spec))
    print(f"wrote {args.out}")
    return EXIT_OK


def _cmd_hands(args: argparse.Namespace) -> int:
    from ..hands.catalogue import HANDS
    from ..hands.loading import load_hand

    out = io.StringIO()
    for name, entry in HANDS.items():
        try:
            hand = load_hand(name)
            tips = ", ".join(hand.fingertips)
            out.write(f"{name:24s} {hand.nq:2d} DoF  {entry.source:18s} {entry.description}\n")
            out.write(f"{'':24s} fingertips: {tips}\n")
        except PrehensileError as exc:
            out.write(f"{name:24s} unavailable: {exc}\n")
    sys.stdout.write(out.getvalue())
    return EXIT_OK


def _cmd_compile(args: argparse.Namespace) -> int:
    from .warmup import compile_kernels

    t0 = time.perf_counter()
    times = compile_kernels(args.jobs)
    for t in times:
        print(f"{t.seconds:7.1f} s  {t.name}")
    print(f"{time.perf_counter() - t0:7.1f} s  in all: the kernels are compiled and cached")
    return EXIT_OK


def _cmd_batch(args: argparse.Namespace) -> int:
    if wants_folder(args):
        return run_batch_folder(args)
    if args.configs is None:
        raise SpecError(f"--configs: give the table of configurations for {args.file}")
    suffix = args.out.suffix.lower()
    if suffix not in (".csv", ".jsonl"):
        raise SpecError(f"--out: {args.out} must end in .csv or .jsonl")
    out = output_file(
        args.out, "--out", [("the grasp file", args.file), ("the configurations", args.configs)]
    )
    spec = load_spec(args.file)
    reference = build_grasp(spec)
    _refuse_hand_files(reference, out)
    hand = reference.hand
    configs = read_configs(args.configs, list(hand.joint_names))
    assert reference.q is not None  # build_grasp always grasps with the file's hand at q
    # Contacts ride with their links: fixed in the link frames at the file's q.
    carried = carry_contacts(hand, reference.q, reference.contacts, check_limits=False)
    show = sys.stderr.isatty()
    rows: list[dict[str, Any]] = []
    y_force = y_quality = None
    for k, q in enumerate(configs):
        contacts = carried.at(q, check_limits=False)
        try:
            grasp = hand.grasp(
                q,
                contacts,
                object_origin=reference.object_origin,
                stiffness=None if spec.stiffness is None else reference.K,
                check_limits=spec.check_limits,
            )
        except PrehensileError as exc:
            raise SpecError(f"{args.configs}: row {k}: {exc}") from exc
        fc = force_closure(grasp, y0=y_force if _same_h(y_force, grasp) else None)
        y_force = fc.y
        row: dict[str, Any] = {"row": k}
        row.update({name: float(v) for name, v in zip(hand.joint_names, q, strict=True)})
        row.update(
            {
                "force_closure": bool(fc.is_force_closure),
                "prehensile": bool(fc.is_prehensile),
                "status": str(fc.status),
                "h0": grasp.h0,
                "h": grasp.h,
                "rank_G": grasp.rank_G,
                "iterations": int(fc.iterations),
            }
        )
        if not args.no_quality:
            qr = quality_index(
                grasp,
                y0=y_quality if _same_h(y_quality, grasp) else None,
                **_quality_options(spec),
            )
            y_quality = qr.y
            row["quality"] = float(qr.value)
        rows.append(row)
        if show:
            _progress(k + 1, len(configs))
    if show:
        sys.stderr.write("\n")
    if suffix == ".csv":
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        write_text(out, buffer.getvalue())
    else:
        write_text(out, "".join(json.dumps(r) + "\n" for r in rows))
    n_fc = sum(r["force_closure"] for r in rows)
    print(f"{len(rows)} configurations, {n_fc} force closure; wrote {args.out}")
    return EXIT_OK


# ------------------------------------------------------------------------- report text
def format_report(report: GraspReport, spec: GraspSpec | None = None, seconds: float = 0.0) -> str:
    """The human-readable report printed by ``prehensile analyse``."""
    g = report.grasp
    fc = report.force_closure
    out = io.StringIO()
    w = out.write
    title = spec.name if spec is not None else "grasp"
    w(f"prehensile {__version__} — {title}\n")
    if g.hand is not None and g.q is not None:
        q = ", ".join(f"{n}={v:.4g}" for n, v in zip(g.hand.joint_names, g.q, strict=True))
        w(f"hand        {g.hand.name} ({g.hand.nq} actuated DoF)  {g.hand.urdf_path}\n")
        w(f"q           {q}\n")
    w(f"contacts    {len(g.contacts)} ({', '.join(sorted({c.model for c in g.contacts}))})\n")
    for patch in contact_patches(g.contacts):
        w(
            f"patch       {patch.name}: {len(patch)} vertices, area {patch.area:.3g} m², "
            f"mean radius {patch.mean_radius:.3g} m\n"
        )
    rank_j = "-" if g.rank_J is None else str(g.rank_J)
    w(f"ranks       G {g.rank_G}/{g.d}   J {rank_j}\n")
    kind = "DEFECTIVE: the hand cannot apply every squeeze" if g.is_defective else "non-defective"
    w(f"internal    h0 = {g.h0} (dim N(G)), h = {g.h} controllable — {kind}\n")
    form = report.form_closure
    w(f"form        {'FORM CLOSURE' if form.is_form_closure else 'not form closure'}")
    w(f" (margin {form.margin:.3g}){'' if form.is_form_closure else ': ' + form.reason}\n")
    if report.free_motion is not None:
        cone = report.free_motion
        access = (
            "S.A.D." if cone.is_strongly_accessible else "A.D." if cone.is_accessible else "none"
        )
        w(
            f"free motion {cone.lineality.shape[1]}-dim free subspace, "
            f"{cone.rays.shape[1]} rays; accessible: {access}\n"
        )
    verdict = (
        "FORCE CLOSURE"
        if fc.is_force_closure
        else "prehensile, not force closure"
        if fc.is_prehensile
        else f"NOT force closure ({fc.status})"
    )
    w(f"force       {verdict} in {fc.iterations} Newton steps\n")
    if not fc.is_prehensile and fc.reason:
        w(f"            {fc.reason}\n")
    if report.quality is not None:
        w(f"quality     1/V̄ = {report.quality.value:.6g}\n")
    if report.metrics is not None:
        m = report.metrics
        w(
            f"classic     σ_min(G) {m.min_singular_value:.3g}, isotropy {m.isotropy:.3g}, "
            f"ε_L1 {m.epsilon_l1:.3g} (kinematics-blind)\n"
        )
    if fc.is_prehensile:
        w("certificate internal forces p = E y (N); friction margin σ_f < 0: inside the cone\n")
    else:
        w("best internal forces found p = E y (N); σ_f > 0: outside the cone\n")
    for i, c in enumerate(g.contacts):
        p = np.asarray(fc.contact_forces[i], dtype=float)
        p = np.where(np.abs(p) > PRINT_ZERO * max(float(np.abs(p).max()), 1e-300), p, 0.0)
        force = ", ".join(f"{x:+.4g}" for x in p)
        w(f"  [{i}] {c.label:28s} [{force}]  σ_f {fc.friction_margins[i]:+.3g}\n")
    if report.load is not None:
        w(load_block(report.load, g.contacts, g.hand))
    w(f"time        {seconds * 1e3:.1f} ms (analysis {report.seconds['total'] * 1e3:.2f} ms)\n")
    return out.getvalue()


# ------------------------------------------------------------------------- helpers
def _quality_options(spec: GraspSpec) -> dict[str, Any]:
    """The grasp file's quality settings (f_min, f_max, kappa) as keyword arguments."""
    return dict(spec.quality)


def _report_json(report: GraspReport) -> str:
    return json.dumps(report.to_dict(), indent=2, allow_nan=False) + "\n"


def _snapshot_html(report: GraspReport, spec: GraspSpec) -> str:
    """The snapshot page of an analysed grasp (its q outside the limits or not)."""
    from .snapshot import grasp_scene

    return grasp_scene(report, title=spec.name).html()


def _refuse_hand_files(grasp: Any, *outputs: OutputFile | None) -> None:
    """Refuse an output that is the grasp's URDF or one of its meshes (known once loaded)."""
    hand = grasp.hand
    if hand is None:
        return
    inputs: list[tuple[str, Any]] = [("the hand's URDF", hand.urdf_path)]
    inputs += [("a mesh of the hand", m) for m in mesh_files(hand.urdf_path)]
    for out in outputs:
        if out is not None:
            out.refuse_inputs(inputs)


def _same_h(y: Any, grasp: Any) -> bool:
    return y is not None and np.asarray(y).shape == (grasp.h,)


def _progress(done: int, total: int, out: TextIO = sys.stderr) -> None:
    width = 30
    filled = int(width * done / total)
    out.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    out.flush()
