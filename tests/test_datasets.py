"""Grasp datasets in one process: readers, rows, bad rows, the results folder, resuming.

The oracles: the paper's Example 6 (force closure at θ = 60°, not at θ = 10°; h0 = 3, h = 1),
the library's own public path run in the test on each grasp (parse_spec, build_grasp,
analyse), contacts carried by link placements computed in the test, and the error each
broken line was built to raise. The Dask path is tests/test_datasets_cluster.py.
"""

import io
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import prehensile as ph
from prehensile.outputs.cli import main
from prehensile.outputs.datasets import (
    COLUMN_NAMES,
    COLUMNS,
    LabelOptions,
    analyse_dataset,
    read_dataset,
    read_results,
)
from prehensile.outputs.datasets.command import ProgressLine, summary
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec, parse_spec

ROOT = Path(__file__).parents[1]
GRASPS = ROOT / "examples" / "grasps"
STAR60 = GRASPS / "star_gripper_example6.yaml"
STAR10 = GRASPS / "star_gripper_example6_theta10.yaml"
#: Grasp files of four hands, cheap to analyse, read as JSONL lines.
FILES = [
    STAR60,
    STAR10,
    GRASPS / "parallel_jaw_box.yaml",
    GRASPS / "planar_three_finger_disc.yaml",
    GRASPS / "underactuated_gripper_cylinder.yaml",
]
#: Columns compared with the library's own analysis of each grasp.
VERDICTS = ("force_closure", "prehensile", "status", "form_closure", "h0", "h", "defective")


def grasp_lines(rng: np.random.Generator, count: int) -> list[dict]:
    """count grasp files: the example files in turn, every third at a random friction."""
    bases = [yaml.safe_load(f.read_text()) for f in FILES]
    lines = []
    for k in range(count):
        line = dict(bases[k % len(bases)])
        if k % 3 == 2:
            line["friction"] = float(rng.uniform(0.1, 1.5))
        lines.append(line)
    return lines


def write_jsonl(path: Path, lines: list) -> Path:
    path.write_text("".join((x if isinstance(x, str) else json.dumps(x)) + "\n" for x in lines))
    return path


def test_each_row_is_the_library_analysis_of_its_grasp_and_example_6_holds(tmp_path, rng):
    lines = grasp_lines(rng, 23)
    data = write_jsonl(tmp_path / "grasps.jsonl", lines)
    run = analyse_dataset(read_dataset(data), tmp_path / "out", partition_size=7)
    assert (run.grasps, run.partitions, run.written, run.errors) == (23, 4, 4, 0)
    rows = read_results(tmp_path / "out")
    assert [r["id"] for r in rows] == list(range(23))
    assert all(list(r) == list(COLUMN_NAMES) for r in rows)
    for line, row in zip(lines, rows):
        report = ph.analyse(build_grasp(parse_spec(line)), **line.get("quality", {}))
        fc, g = report.force_closure, report.grasp
        expected = {
            "force_closure": fc.is_force_closure,
            "prehensile": fc.is_prehensile,
            "status": fc.status,
            "form_closure": report.form_closure.is_form_closure,
            "h0": g.h0,
            "h": g.h,
            "defective": g.is_defective,
        }
        assert {k: row[k] for k in VERDICTS} == expected, line["name"]
        assert row["quality"] == report.quality.value
        assert row["epsilon_l1"] == pytest.approx(report.metrics.epsilon_l1, abs=0)
        assert row["certificate"] is True and row["error"] is None
        assert row["hand"] == line["hand"] and row["name"] == line["name"]
        assert row["q"] == pytest.approx(line["q"])
        assert row["capacity"] is None  # no load in these files
    # Example 6 (paper): force closure at θ = 60°, not at θ = 10° (outside 15° < θ < 105°),
    # at the files' μ = 1; the one-motor gripper: h0 = 3, h = 1, defective.
    for k in (0, 1):
        row = rows[k]
        assert row["force_closure"] is (k == 0)
        assert (row["h0"], row["h"], row["defective"]) == (3, 1, True)


def test_a_grasp_with_a_load_has_its_capacity_in_its_row(tmp_path):
    # The parallel jaw holding a box by friction (examples/grasps/parallel_jaw_box_load.yaml):
    # each pad presses f_n = f_min + W / (2 μ) and the one DoF pushes both, 2 f_n ≤ τmax, so
    # the largest weight along the pads is W* = μ (τmax − 2 f_min), τmax = 50 N (URDF).
    base = yaml.safe_load((GRASPS / "parallel_jaw_box_load.yaml").read_text())
    mu, tau_max, f_min = base["friction"], 50.0, 0.1
    weight_held = mu * (tau_max - 2 * f_min)
    heavy = {**base, "load": {**base["load"], "mass": 4.0}}
    push = {**base, "load": {"wrench": [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]}}
    plain = {k: v for k, v in base.items() if k != "load"}
    data = write_jsonl(tmp_path / "loads.jsonl", [base, heavy, push, plain])
    analyse_dataset(read_dataset(data), tmp_path / "out")
    rows = read_results(tmp_path / "out")
    weights = [2.0 * 9.80665, 4.0 * 9.80665, 10.0]  # N along the pads
    for row, w in zip(rows, weights):
        s = weight_held / w
        assert row["capacity"] == pytest.approx(s, rel=1e-6), row
        assert row["capacity"] <= s * (1 + 1e-9) and row["capacity_upper"] >= s * (1 - 1e-9)
        assert row["force_capacity"] == pytest.approx(weight_held, rel=1e-6)
        assert row["held"] is (s >= 1) and row["capacity_status"] == "bounded"
        assert row["certificate"] is True
    # the capacity over 64 orientations is at most the one along the pads
    assert rows[0]["worst_capacity"] <= rows[0]["capacity"] and rows[2]["worst_capacity"] is None
    assert all(rows[3][c] is None for c in ("held", "capacity", "force_capacity"))
    # a template's rows carry its load: the same capacity at the template's own q
    np.save(tmp_path / "q.npy", np.array([[0.07], [0.07]]))
    template = tmp_path / "t.yaml"
    template.write_text(yaml.safe_dump(base))
    analyse_dataset(read_dataset(template, tmp_path / "q.npy"), tmp_path / "t")
    t_rows = read_results(tmp_path / "t")
    assert [r["capacity"] for r in t_rows] == pytest.approx([rows[0]["capacity"]] * 2, rel=1e-9)


def test_parquet_and_jsonl_partitions_hold_the_same_rows_in_the_documented_schema(tmp_path, rng):
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 12))
    dataset = read_dataset(data)
    for fmt in ("parquet", "jsonl"):
        analyse_dataset(dataset, tmp_path / fmt, partition_size=5, file_format=fmt)
    names = sorted(p.name for p in (tmp_path / "parquet").iterdir())
    assert names == ["_manifest.json", *(f"part-{k:06d}.parquet" for k in range(3))]
    assert read_results(tmp_path / "parquet") == read_results(tmp_path / "jsonl")
    # the folder reads as one table (pyarrow skips _manifest.json), in the documented types
    table = pq.read_table(tmp_path / "parquet")
    assert table.num_rows == 12
    types = {"int64": pa.int64(), "int32": pa.int32(), "double": pa.float64(), "bool": pa.bool_(),
             "string": pa.string(), "list<double>": pa.list_(pa.float64())}  # fmt: skip
    assert [(f.name, f.type) for f in table.schema] == [(n, types[t]) for n, t, _ in COLUMNS]
    # each partition k holds ids 5k .. 5k + 4
    for k in range(3):
        ids = pq.read_table(tmp_path / "parquet" / f"part-{k:06d}.parquet").column("id")
        assert ids.to_pylist() == list(range(5 * k, min(5 * k + 5, 12)))


def test_broken_lines_are_reported_in_their_rows_and_the_rest_is_analysed(tmp_path, rng):
    good = grasp_lines(rng, 5)
    base = yaml.safe_load(STAR60.read_text())
    unknown_link = {**base, "contacts": [{**base["contacts"][0], "link": "no_such_link"}]}
    bad_hand = {**base, "hand": "no_such_hand"}
    short_q = {**base, "q": [0.5, 0.1]}
    nan_q = json.dumps(base).replace('"q": [0.511324865]', '"q": [NaN]')
    assert "NaN" in nan_q
    twice = '{"hand": "star_gripper", "hand": "parallel_jaw"}'
    lines = [good[0], unknown_link, good[1], nan_q, bad_hand, good[2], "{not json", short_q,
             twice, good[3], good[4]]  # fmt: skip
    text = "".join((x if isinstance(x, str) else json.dumps(x)) + "\n" for x in lines)
    data = tmp_path / "broken.jsonl"
    data.write_text(text.replace("\n", "\n\n", 1))  # a blank line: skipped, no id
    run = analyse_dataset(read_dataset(data), tmp_path / "out", partition_size=4)
    rows = read_results(tmp_path / "out")
    assert len(rows) == len(lines) and run.errors == 6
    # (id, file line, error type, what the message names); line 2 is the blank one
    expected = [
        (1, 3, "SpecError", "contacts[0].link"),
        (3, 5, "SpecError", "NaN is not a JSON number"),
        (4, 6, "SpecError", "hand"),
        (6, 8, "SpecError", "not JSON"),
        (7, 9, "SpecError", "star_gripper has 1 actuated DoF"),
        (8, 10, "SpecError", "given twice"),
    ]
    for grasp_id, line, kind, named in expected:
        row = rows[grasp_id]
        assert row["error_type"] == kind, row
        assert row["error"].startswith(f"{data}:{line}: "), row["error"]
        assert named in row["error"], row["error"]
        assert all(row[c] is None for c in VERDICTS)
    # the good lines' rows are those of a clean dataset of the same grasps
    clean = write_jsonl(tmp_path / "clean.jsonl", good)
    analyse_dataset(read_dataset(clean), tmp_path / "clean")
    reference = read_results(tmp_path / "clean")
    got = [r for r in rows if r["error"] is None]
    assert [{**r, "id": 0} for r in got] == [{**r, "id": 0} for r in reference]


def carried_verdict(hand, ref, q) -> bool:
    """Force closure at q with the contacts fixed in their links' frames, built here."""
    contacts = []
    for c in ref.contacts:
        T0 = hand.link_placement(ref.q, c.link)
        T = hand.link_placement(q, c.link)
        local = T0[:3, :3].T @ (c.position - T0[:3, 3])
        normal = T[:3, :3] @ (T0[:3, :3].T @ c.normal)
        contacts.append(ph.Contact(T[:3, :3] @ local + T[:3, 3], normal, friction=c.friction,
                                   link=c.link))  # fmt: skip
    return ph.force_closure(hand.grasp(q, contacts)).is_force_closure


def test_template_rows_carry_the_contacts_and_read_csv_npy_and_parquet_alike(tmp_path):
    qs = np.array([[0.30], [0.45], [0.511324865], [0.56], [0.70]])
    np.save(tmp_path / "q.npy", qs)
    (tmp_path / "q.csv").write_text(
        "# travel of finger 1 (m)\nfinger_1_joint\n" + "".join(f"{float(q[0])!r}\n" for q in qs)
    )
    tables = ["q.npy", "q.csv"]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.table({"note": ["a"] * 5, "finger_1_joint": qs[:, 0]}),
                       tmp_path / "q.parquet")  # fmt: skip
        tables.append("q.parquet")
    except ImportError:
        pass
    results = []
    for name in tables:
        out = tmp_path / f"out-{name}"
        analyse_dataset(read_dataset(STAR60, tmp_path / name), out, partition_size=2)
        results.append(read_results(out))
    assert all(r == results[0] for r in results[1:])
    hand = ph.load_hand("star_gripper")
    ref = build_grasp(load_spec(STAR60), hand)
    for q, row in zip(qs, results[0]):
        assert row["error"] is None and row["q"] == pytest.approx(q.tolist())
        assert row["force_closure"] is carried_verdict(hand, ref, q)
        assert row["name"] == "star_gripper_example6_theta60"
    # the reference configuration itself is Example 6 at 60°: force closure (paper)
    assert results[0][2]["force_closure"] is True


def test_bad_table_rows_are_reported_in_their_rows(tmp_path):
    (tmp_path / "q.csv").write_text("finger_1_joint\n0.5\nabc\nnan\n0.52\n1.5\n0.4,0.1\n")
    run = analyse_dataset(read_dataset(STAR60, tmp_path / "q.csv"), tmp_path / "out")
    rows = read_results(tmp_path / "out")
    assert len(rows) == 6 and run.errors == 4
    table = str(tmp_path / "q.csv")
    # a text cell, a NaN, a q beyond the upper limit 0.75 (check_limits), two values
    assert rows[1]["error"] == f"{table}, line 3: column finger_1_joint: 'abc' is not a number"
    assert rows[2]["error_type"] == "ConfigurationError" and "line 4" in rows[2]["error"]
    assert rows[3]["error"] is None and rows[0]["error"] is None
    assert rows[4]["error_type"] == "ConfigurationError" and "limit" in rows[4]["error"]
    assert "2 values, expected 1" in rows[5]["error"]
    np.save(tmp_path / "q.npy", np.array([[0.5], [np.nan]]))
    analyse_dataset(read_dataset(STAR60, tmp_path / "q.npy"), tmp_path / "npy")
    rows = read_results(tmp_path / "npy")
    assert rows[1]["error"].startswith(f"{tmp_path / 'q.npy'}, row 1: ")
    assert rows[1]["q"] == [None]  # a NaN is null in a row


def test_a_killed_run_resumes_and_keeps_its_finished_partitions(tmp_path, rng):
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 17))
    dataset = read_dataset(data)
    out = tmp_path / "out"

    class Killed(Exception):
        pass

    def kill_after_two(progress):
        if progress.done == 8:  # two partitions of 4 written
            raise Killed

    with pytest.raises(Killed):
        analyse_dataset(dataset, out, partition_size=4, progress=kill_after_two)
    parts = sorted(p for p in out.iterdir() if p.name.startswith("part-"))
    assert [p.name for p in parts] == ["part-000000.parquet", "part-000001.parquet"]
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts}
    stale = out / ".part-000002.parquet.x1y2.tmp"  # a write the kill interrupted
    stale.write_bytes(b"half a partition")
    run = analyse_dataset(dataset, out)  # the folder's partition size (4) is taken
    assert (run.resumed, run.written, run.analysed, run.partition_size) == (2, 3, 9, 4)
    assert run.removed == (stale.name,) and not stale.exists()
    assert {p: (out / p).stat().st_ino for p in before} == {p: v[0] for p, v in before.items()}
    assert {p: (out / p).stat().st_mtime_ns for p in before} == {p: v[1] for p, v in before.items()}
    rows = read_results(out)
    assert [r["id"] for r in rows] == list(range(17))  # every grasp exactly once
    analyse_dataset(dataset, tmp_path / "once", partition_size=4)
    assert rows == read_results(tmp_path / "once")
    again = analyse_dataset(dataset, out)
    assert (again.resumed, again.written, again.analysed) == (5, 0, 0)


def test_a_folder_of_another_run_or_of_other_files_is_refused(tmp_path, rng):
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 4))
    out = tmp_path / "out"
    analyse_dataset(read_dataset(data), out, partition_size=2, options=LabelOptions(metrics=False))
    with pytest.raises(ph.OutputError, match="partition_size: 2 there, 3 now"):
        analyse_dataset(read_dataset(data), out, partition_size=3)
    with pytest.raises(ph.OutputError, match="options"):
        analyse_dataset(read_dataset(data), out)
    write_jsonl(data, grasp_lines(rng, 5))
    with pytest.raises(ph.OutputError, match="dataset sha256"):
        analyse_dataset(read_dataset(data), out, options=LabelOptions(metrics=False))
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ph.OutputError, match=r"notes\.txt"):
        analyse_dataset(read_dataset(data), other)
    with pytest.raises(ph.OutputError, match="not a folder"):
        analyse_dataset(read_dataset(data), data)
    with pytest.raises(ph.InvalidInputError, match="partition_size"):
        analyse_dataset(read_dataset(data), tmp_path / "new", partition_size=0)
    assert not (tmp_path / "new").exists()
    with pytest.raises(ph.SpecError, match="no grasps"):
        read_dataset(write_jsonl(tmp_path / "empty.jsonl", ["", "  "]))
    with pytest.raises(ph.SpecError, match="table of configurations"):
        read_dataset(STAR60)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda data, out: read_dataset(3), "path"),
        (lambda data, out: read_dataset(STAR60, 3), "configs"),
        (lambda data, out: analyse_dataset(read_dataset(data), 3), "out"),
        (lambda data, out: analyse_dataset(read_dataset(data), out, file_format=["jsonl"]),
         "file_format"),
        (lambda data, out: analyse_dataset(read_dataset(data), out, options=3), "options"),
        (lambda data, out: analyse_dataset(read_dataset(data), out, progress=3), "progress"),
        (lambda data, out: LabelOptions(quality="yes"), "LabelOptions.quality"),
    ],
)  # fmt: skip
def test_arguments_of_the_wrong_type_are_refused_before_any_work(tmp_path, rng, call, field):
    # before, numpy/pathlib raised TypeError or AttributeError (progress only after the
    # first partition was analysed, options from its to_dict)
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 2))
    with pytest.raises(ph.InvalidInputError, match=field):
        call(data, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_batch_command_writes_a_results_folder(tmp_path, rng, capsys):
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 6))
    out = tmp_path / "results"
    assert main(["batch", str(data), "--out", str(out), "--format", "jsonl"]) == 0
    text = capsys.readouterr().out
    assert "6 grasps analysed" in text and "0 with an error" in text
    assert len(read_results(out)) == 6 and (out / "part-000000.jsonl").is_file()
    assert main(["batch", str(data), "--out", str(out), "--format", "jsonl"]) == 0
    assert "1 already finished" in capsys.readouterr().out
    assert main(["batch", str(data), "--out", str(tmp_path / "r.csv")]) == 2
    assert "name a folder" in capsys.readouterr().err
    assert main(["batch", str(STAR60), "--out", str(tmp_path / "r.csv")]) == 2
    assert "--configs" in capsys.readouterr().err


def test_progress_line_and_summary_count_grasps_per_second(tmp_path, rng):
    out = io.StringIO()
    line = ProgressLine(out)
    seen = []

    def progress(p):
        seen.append(p)
        line(p)

    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 5))
    run = analyse_dataset(read_dataset(data), tmp_path / "out", partition_size=2, progress=progress)
    line.end()
    assert [p.done for p in seen] == [2, 4, 5] and all(p.total == 5 for p in seen)
    last = seen[-1]
    assert last.grasps_per_second == pytest.approx(last.done / last.seconds)
    text = out.getvalue()
    assert text.count("\r") == 3 and text.endswith("grasps/s, 0 errors\n")
    assert "5/5 grasps (100 %)" in text
    assert f"{run.analysed} grasps analysed in" in summary(run)
    assert "3 partitions of 2: 3 written, 0 already finished" in summary(run)


def test_a_hand_given_by_a_path_is_found_beside_the_dataset(tmp_path):
    shutil.copy(ROOT / "robots" / "star_gripper.urdf", tmp_path / "star.urdf")
    line = {**yaml.safe_load(STAR60.read_text()), "hand": "star.urdf"}
    (tmp_path / "sub").mkdir()
    data = write_jsonl(tmp_path / "sub" / "g.jsonl", [{**line, "hand": "../star.urdf"}])
    analyse_dataset(read_dataset(data), tmp_path / "out")
    row = read_results(tmp_path / "out")[0]
    assert row["error"] is None and row["force_closure"] is True  # Example 6 at 60° (paper)


BLOCK_DASK = """
import sys
import prehensile
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("dask", "distributed", "pyarrow"):
            raise ImportError(f"{name} is not installed")
sys.meta_path.insert(0, Block())
"""


def test_import_prehensile_imports_no_dask_and_one_process_runs_without_it(tmp_path, rng):
    data = write_jsonl(tmp_path / "g.jsonl", grasp_lines(rng, 3))
    out = tmp_path / "out"
    code = f"""
import sys
import prehensile, prehensile.outputs.cli, prehensile.outputs.datasets
def loaded():
    return sorted(m for m in ("dask", "distributed", "pyarrow") if m in sys.modules)
print(loaded())
from prehensile.outputs.datasets import analyse_dataset, read_dataset, read_results
run = analyse_dataset(read_dataset({str(data)!r}), {str(out)!r}, file_format="jsonl")
print(run.analysed, len(read_results({str(out)!r})), loaded())
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["[]", "3 3 []"]
    # without dask, distributed and pyarrow installed: Dask and Parquet say what to install
    code = (
        BLOCK_DASK
        + f"""
from prehensile.outputs.cli import main
from prehensile.outputs.datasets import analyse_dataset, read_dataset
try:
    analyse_dataset(read_dataset({str(data)!r}), {str(tmp_path / "p")!r})
except prehensile.OutputError as exc:
    print(exc)
sys.exit(main(["batch", {str(data)!r}, "--out", {str(tmp_path / "w")!r}, "--workers", "2"]))
"""
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert "--format parquet needs pyarrow" in r.stdout, r.stderr
    assert r.returncode == 2 and "pip install 'prehensile[dask]'" in r.stderr
    assert not (tmp_path / "p").exists() and not (tmp_path / "w").exists()


def test_rows_hold_no_nan(tmp_path):
    # not prehensile at θ = 10°: its quality index is tiny but finite; every float finite or None
    data = write_jsonl(tmp_path / "g.jsonl", [yaml.safe_load(STAR10.read_text())])
    analyse_dataset(read_dataset(data), tmp_path / "out", file_format="jsonl")
    text = (tmp_path / "out" / "part-000000.jsonl").read_text()
    row = json.loads(text)
    assert "NaN" not in text and "Infinity" not in text
    assert all(not isinstance(v, float) or math.isfinite(v) for v in row.values())
