"""Hostile configuration tables and URDFs: exit 2, one line naming the file and the field.

Each case runs the real command line (:mod:`cli_processes`) and checks that no file changed.
"""

import os
import stat
from pathlib import Path

import numpy as np
import pytest
from cli_processes import CliProcesses, Completed, python_m, small_hand

import prehensile as ph
from prehensile.errors import MeshError, URDFError


@pytest.fixture(scope="module")
def cli():
    processes = CliProcesses()
    yield processes
    processes.close()


def snapshot_of(folder: Path) -> dict[str, tuple]:
    return {
        str(p): (p.read_bytes() if p.is_file() else None, p.lstat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
    }


def assert_one_line(r: Completed, *fragments: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout[-300:], r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("prehensile: "), r.stderr
    for fragment in fragments:
        assert fragment in r.stderr, (fragment, r.stderr)


# --------------------------------------------------------------------- configuration tables
CSV = {
    "ragged.csv": (b"slide\n0.1\n0.1,0.2\n", "row 1 (line 3) has 2 values, expected 1 (slide)"),
    "ragged_bare.csv": (b"0.1\n0.2,0.3\n", "row 1 (line 2) has 2 values, expected 1"),
    "columns.csv": (b"0.1,0.2\n0.3,0.4\n", "row 0 (line 1) has 2 values, expected 1"),
    "latin1.csv": (b"slide\n0.1\n0,\xe9\n", "not UTF-8 text"),
    "nan.csv": (b"slide\nnan\n", "row 0, column slide: nan is not a finite number"),
    "inf.csv": (b"slide\n0.1\n-inf\n", "row 1, column slide: -inf is not a finite number"),
    "huge.csv": (b"slide\n1e400\n", "row 0, column slide: inf is not a finite number"),
    "word.csv": (b"slide\n0.1\nabc\n", "row 1 (line 3), column slide: 'abc' is not a number"),
    "nul.csv": (b"slide\n0.1\x00\n", "column slide: '0.1\\x00' is not a number"),
    "empty.csv": (b"", "no configurations"),
    "header_only.csv": (b"slide\n", "no configurations"),
    "twice.csv": (b"slide,slide\n0.1,0.2\n", "header names joint slide twice"),
}
NPY = {
    "strings.npy": (np.array([["0.1"]]), "dtype <U3 (strings)"),
    "structured.npy": (np.zeros(2, dtype=[("slide", "f8")]), "(structured)"),
    "empty.npy": (np.zeros((0, 1)), "no configurations"),
    "complex.npy": (np.array([[0.1 + 0j]]), "dtype complex128 (complex)"),
    "datetime.npy": (np.array(["2020-01-01"], dtype="datetime64[D]"), "(datetime)"),
    "bool.npy": (np.array([[True]]), "dtype bool (bool)"),
    "object.npy": (np.array([[0.1]], dtype=object), "dtype object (object)"),
    "nan.npy": (np.array([[0.1], [np.nan]]), "row 1, column slide: nan is not a finite number"),
    "columns.npy": (np.zeros((2, 2)), "got an array of shape (2, 2)"),
    "cube.npy": (np.zeros((1, 1, 1)), "shape (1, 1, 1)"),
}


def test_hostile_configuration_tables(cli, tmp_path):
    g = small_hand(tmp_path)["grasp"]
    cases = []
    for name, (content, message) in CSV.items():
        (tmp_path / name).write_bytes(content)
        cases.append((name, message))
    for name, (array, message) in NPY.items():
        np.save(tmp_path / name, array, allow_pickle=True)  # object.npy holds a pickle
        cases.append((name, message))
    np.save(tmp_path / "truncated.npy", np.zeros((100, 1)))
    with open(tmp_path / "truncated.npy", "r+b") as f:
        f.truncate(200)
    cases.append(("truncated.npy", "truncated"))
    (tmp_path / "not_numpy.npy").write_text("slide\n0.1\n")
    cases.append(("not_numpy.npy", "not a .npy array"))
    before = snapshot_of(tmp_path)
    out = tmp_path / "r.csv"
    results = cli.run_many(
        [["batch", g, "--configs", tmp_path / n, "--out", out] for n, _ in cases]
    )
    for (name, message), r in zip(cases, results, strict=True):
        assert_one_line(r, f"{tmp_path / name}: ", message)
    assert snapshot_of(tmp_path) == before  # no output, nothing changed


def test_good_tables_still_read(cli, tmp_path):
    g = small_hand(tmp_path)["grasp"]
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf# a comment\nother, slide\n1, 0.1\n2, 0.2\n")
    np.save(tmp_path / "ints.npy", np.array([[0], [1]], dtype=np.int32))
    np.save(tmp_path / "f32.npy", np.array([0.1, 0.2], dtype=">f4")[:, None])
    names = ["bom.csv", "ints.npy", "f32.npy"]
    outs = [tmp_path / f"{n}.jsonl" for n in names]
    results = cli.run_many(
        [["batch", g, "--configs", tmp_path / n, "--out", o] for n, o in zip(names, outs)]
    )
    for r, o in zip(results, outs, strict=True):
        assert r.returncode == 0, r.stderr
        assert len(o.read_text().splitlines()) == 2


# --------------------------------------------------------------------------------- URDFs
def urdf_variant(folder: Path, name: str, old: str, new: str) -> Path:
    """A grasp file whose hand is the small hand's URDF with ``old`` replaced by ``new``."""
    text = (folder / "hand.urdf").read_text()
    assert old in text, old
    (folder / f"{name}.urdf").write_text(text.replace(old, new))
    grasp = folder / f"{name}.yaml"
    grasp.write_text((folder / "g.yaml").read_text().replace("hand.urdf", f"{name}.urdf"))
    return grasp


URDF_CASES = {
    # name: (old, new, fragments of the message)
    "origin_1e400": ('<origin xyz="0 0 0.1"/>', '<origin xyz="0 0 1e400"/>',
                     ['joint "slide" <origin> xyz = "0 0 1e400" (line 10)', "not a finite"]),
    "axis_nan": ('<axis xyz="1 0 0"/>', '<axis xyz="nan 0 0"/>',
                 ['joint "slide" <axis> xyz = "nan 0 0"', "nan is not a finite number"]),
    "limit_inf": ('upper="1"', 'upper="inf"',
                  ['joint "slide" <limit> upper = "inf"', "inf is not a finite number"]),
    "visual_rpy": ('rpy="0 0 0"', 'rpy="0 -inf 0"',
                   ['link "tip" <visual><origin> rpy = "0 -inf 0"', "not a finite"]),
    "axis_count": ('<axis xyz="1 0 0"/>', '<axis xyz="1 0"/>',
                   ['joint "slide" <axis> xyz = "1 0"', "expected 3 numbers, got 2"]),
    "axis_word": ('<axis xyz="1 0 0"/>', '<axis xyz="1 0 x"/>', ['"x" is not a number']),
    "axis_zero": ('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>',
                  ['joint "slide" <axis xyz="0 0 0"> (line 10)', "the joint cannot move"]),
    "mesh_text": ('filename="tip.stl"', 'filename="text.stl"',
                  ["text.stl: neither a binary STL", 'link "tip" visual mesh of']),
    "mesh_empty": ('filename="tip.stl"', 'filename="empty.obj"', ["empty.obj: an empty file"]),
    "mesh_obj": ('filename="tip.stl"', 'filename="words.obj"',
                 ["words.obj: no vertex line", "(line 6)"]),
    "mesh_dae": ('filename="tip.stl"', 'filename="html.dae"',
                 ["html.dae: the root element is <html>, not <COLLADA>"]),
}  # fmt: skip


def test_hostile_urdfs(cli, tmp_path):
    small_hand(tmp_path)
    (tmp_path / "text.stl").write_text("hello, not a mesh\n" * 10)
    (tmp_path / "empty.obj").write_bytes(b"")
    (tmp_path / "words.obj").write_text("# a comment\nthis is not an OBJ file\n")
    (tmp_path / "html.dae").write_text("<html><body>no</body></html>")
    cases = []
    for name, (old, new, fragments) in URDF_CASES.items():
        grasp = urdf_variant(tmp_path, name, old, new)
        path = tmp_path / f"{name}.urdf"
        cases.append((grasp, [str(path) if not name.startswith("mesh") else "", *fragments]))
    before = snapshot_of(tmp_path)
    results = cli.run_many([["analyse", g, "--json", tmp_path / "r.json"] for g, _ in cases])
    for (_, fragments), r in zip(cases, results, strict=True):
        assert_one_line(r, *fragments)
    assert snapshot_of(tmp_path) == before


def test_a_mesh_the_loader_cannot_read_is_one_line_in_the_snapshot(cli, tmp_path):
    # Looks like an ASCII STL to the URDF checks; the mesh loader refuses it.
    small_hand(tmp_path)
    (tmp_path / "odd.stl").write_text("solid x\n facet garbage\nendsolid x\n")
    grasp = urdf_variant(tmp_path, "odd", 'filename="tip.stl"', 'filename="odd.stl"')
    before = snapshot_of(tmp_path)
    r = cli.run("snapshot", grasp, tmp_path / "s.html")
    assert_one_line(r, f"{tmp_path / 'odd.stl'}: the mesh loader cannot read")
    assert snapshot_of(tmp_path) == before


def test_a_urdf_symlink_loop(tmp_path):
    loop = tmp_path / "loop.urdf"
    loop.symlink_to(loop)
    with pytest.raises(URDFError, match=r"loop\.urdf: cannot resolve the path"):
        ph.load_hand(loop)


def test_a_urdf_symlink_loop_through_the_cli(cli, tmp_path):
    small_hand(tmp_path)
    (tmp_path / "loop.urdf").symlink_to(tmp_path / "loop.urdf")
    grasp = tmp_path / "loop.yaml"
    grasp.write_text((tmp_path / "g.yaml").read_text().replace("hand.urdf", "loop.urdf"))
    assert_one_line(cli.run("analyse", grasp), "loop.urdf")


def test_a_urdf_that_is_a_fifo_or_a_folder(tmp_path):
    os.mkfifo(tmp_path / "fifo.urdf")
    (tmp_path / "folder.urdf").mkdir()
    for name in ("fifo.urdf", "folder.urdf"):
        with pytest.raises(URDFError, match=rf"{name}: not a regular file"):
            ph.load_hand(tmp_path / name)
    assert stat.S_ISFIFO((tmp_path / "fifo.urdf").lstat().st_mode)


def test_the_library_raises_a_mesh_error(tmp_path):
    small_hand(tmp_path)
    (tmp_path / "text.stl").write_text("not a mesh")
    urdf = tmp_path / "hand.urdf"
    urdf.write_text(urdf.read_text().replace("tip.stl", "text.stl"))
    with pytest.raises(MeshError, match=r"text\.stl: neither a binary STL"):
        ph.load_hand(urdf)


def test_the_real_interpreter_agrees(tmp_path):
    small_hand(tmp_path)
    grasp = urdf_variant(tmp_path, "origin_1e400", *URDF_CASES["origin_1e400"][:2])
    assert_one_line(python_m("analyse", grasp), *URDF_CASES["origin_1e400"][2])
