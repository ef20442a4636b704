"""No command writes over a file it reads or a path that is not a regular file or a new file.

Each command runs as a real process (:mod:`cli_processes`); a refusal is exit 2 with one line on
stderr naming the option and the path, and no file changed.
"""

import os
import stat
from pathlib import Path

import pytest
from cli_processes import CliProcesses, Completed, python_m, small_hand

from prehensile.errors import InvalidInputError
from prehensile.outputs import files


@pytest.fixture(scope="module")
def cli():
    processes = CliProcesses()
    yield processes
    processes.close()


@pytest.fixture
def hand(tmp_path):
    return small_hand(tmp_path)


def state(folder: Path) -> dict[str, tuple]:
    """Every entry of a folder: kind, bytes (regular files), link target, mode, mtime."""
    out = {}
    for p in sorted(folder.rglob("*")):
        st = p.lstat()
        content = p.read_bytes() if stat.S_ISREG(st.st_mode) else None
        link = os.readlink(p) if p.is_symlink() else None
        out[str(p)] = (stat.S_IFMT(st.st_mode), content, link, st.st_mode, st.st_mtime_ns)
    return out


def assert_refused(r: Completed, option: str, path: object, fragment: str = "") -> None:
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"prehensile: {option}: "), r.stderr
    assert str(path) in r.stderr and fragment in r.stderr, r.stderr


def test_every_command_refuses_each_of_its_inputs_as_its_output(cli, hand, tmp_path):
    g, urdf, mesh, configs = hand["grasp"], hand["urdf"], hand["mesh"], hand["configs"]
    # Other names of the inputs: a symbolic link and hard links with the suffixes batch wants.
    (tmp_path / "g_link.json").symlink_to(g)
    os.link(g, tmp_path / "g_hard.csv")
    os.link(urdf, tmp_path / "urdf_hard.jsonl")
    (tmp_path / "mesh_link.csv").symlink_to(mesh)
    cases = []
    for out in (g, urdf, mesh, tmp_path / "g_link.json"):
        cases.append((["analyse", g, "--json", out], "--json", out))
        cases.append((["analyse", g, "--html", out], "--html", out))
        cases.append((["snapshot", g, out], "OUT", out))
    for out in (configs, tmp_path / "g_hard.csv", tmp_path / "urdf_hard.jsonl",
                tmp_path / "mesh_link.csv"):  # fmt: skip
        cases.append((["batch", g, "--configs", configs, "--out", out], "--out", out))
    before = state(tmp_path)
    results = cli.run_many([c[0] for c in cases])
    for (_, option, out), r in zip(cases, results, strict=True):
        assert_refused(r, option, out, "must not overwrite an input")
    assert state(tmp_path) == before


def test_the_issue_s_batch_command_through_python_m(hand, tmp_path):
    g, configs = hand["grasp"], hand["configs"]
    before = state(tmp_path)
    r = python_m("batch", g, "--configs", configs, "--out", configs)
    assert_refused(r, "--out", configs, "is the configurations")
    assert state(tmp_path) == before


def test_two_outputs_of_one_command_must_differ(cli, hand, tmp_path):
    out = tmp_path / "r.out"
    r = cli.run("analyse", hand["grasp"], "--json", out, "--html", out)
    assert_refused(r, "--html", out, "also the --json output")
    assert not out.exists()


def test_a_symlink_is_written_through_and_modes_are_kept(cli, hand, tmp_path):
    g, configs = hand["grasp"], hand["configs"]
    real = tmp_path / "real"
    real.mkdir()
    targets = {}
    for name, mode in (("r.json", 0o644), ("s.html", 0o640), ("b.csv", 0o604)):
        targets[name] = real / name
        targets[name].write_text("old\n")
        targets[name].chmod(mode)
        (tmp_path / name).symlink_to(targets[name])
    fresh = tmp_path / "fresh.jsonl"
    results = cli.run_many(
        [
            ["analyse", g, "--quiet", "--json", tmp_path / "r.json"],
            ["snapshot", g, tmp_path / "s.html"],
            ["batch", g, "--configs", configs, "--out", tmp_path / "b.csv"],
            ["batch", g, "--configs", configs, "--out", fresh],
        ]
    )
    for r in results:
        assert r.returncode == 0, r.stderr
    for name, mode in (("r.json", 0o644), ("s.html", 0o640), ("b.csv", 0o604)):
        link = tmp_path / name
        assert link.is_symlink() and Path(os.readlink(link)) == targets[name]
        assert stat.S_IMODE(targets[name].stat().st_mode) == mode, name
        assert targets[name].read_text() != "old\n", name
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o666 & ~umask
    assert '"row": 1' in fresh.read_text()
    assert sorted(p.name for p in real.iterdir()) == ["b.csv", "r.json", "s.html"]  # no temps


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_device_nodes_are_refused_and_stay_devices(cli, hand, tmp_path):
    g, configs = hand["grasp"], hand["configs"]
    node = tmp_path / "full.csv"  # a second /dev/full, with a suffix batch accepts
    os.mknod(node, stat.S_IFCHR | 0o666, os.stat("/dev/full").st_rdev)
    devices = [Path("/dev/full"), Path("/dev/null"), node]
    before = {d: os.stat(d) for d in devices}
    cases = []
    for dev in devices:
        cases.append((["analyse", g, "--json", dev], "--json", dev))
        cases.append((["analyse", g, "--html", dev], "--html", dev))
        cases.append((["snapshot", g, dev], "OUT", dev))
    cases.append((["batch", g, "--configs", configs, "--out", node], "--out", node))
    results = cli.run_many([args for args, _, _ in cases])
    for (_, option, dev), r in zip(cases, results, strict=True):
        assert_refused(r, option, dev, "is a character device, not a regular file")
    for dev, st in before.items():
        now = os.stat(dev)
        assert stat.S_ISCHR(now.st_mode) and (now.st_ino, now.st_rdev) == (st.st_ino, st.st_rdev)


def test_directories_fifos_and_link_loops_are_refused(cli, hand, tmp_path):
    g, configs = hand["grasp"], hand["configs"]
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    fifo = tmp_path / "pipe.jsonl"
    os.mkfifo(fifo)
    loop = tmp_path / "loop.csv"
    loop.symlink_to(loop)
    cases = []
    for out, fragment in ((folder, "is a directory"), (fifo, "is a FIFO"),
                          (loop, "symbolic link loop")):  # fmt: skip
        cases.append((["analyse", g, "--json", out], "--json", out, fragment))
        cases.append((["analyse", g, "--html", out], "--html", out, fragment))
        cases.append((["snapshot", g, out], "OUT", out, fragment))
        cases.append((["batch", g, "--configs", configs, "--out", out], "--out", out, fragment))
    before = state(tmp_path)
    results = cli.run_many([c[0] for c in cases])
    for (_, option, out, fragment), r in zip(cases, results, strict=True):
        assert_refused(r, option, out, fragment)
    assert state(tmp_path) == before
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and folder.is_dir() and loop.is_symlink()


def test_a_failed_write_leaves_the_target_and_no_temporary_file(cli, hand, tmp_path):
    out = tmp_path / "r.json"
    out.write_text("old\n")
    before = state(tmp_path)
    r = cli.run("analyse", hand["grasp"], "--quiet", "--json", out, fsize=1000)  # report: 2+ kB
    assert_refused(r, "--json", out, "cannot write")
    assert state(tmp_path) == before


def test_json_to_stdout_still_works(cli, hand, tmp_path):
    before = state(tmp_path)
    r = cli.run("analyse", hand["grasp"], "--json", "-")
    assert r.returncode == 0 and r.stdout.lstrip().startswith("{"), r.stderr
    assert state(tmp_path) == before


def test_write_text_removes_its_temporary_file_when_the_rename_fails(tmp_path, monkeypatch):
    target = tmp_path / "r.json"
    target.write_text("old\n")
    out = files.output_file(target, "--json")

    def fail(*_):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(InvalidInputError, match=r"--json: cannot write .*No space left"):
        files.write_text(out, "new\n")
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"] and target.read_text() == "old\n"


def test_a_missing_folder_and_a_read_only_file_are_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist"):
        files.output_file(tmp_path / "no" / "r.json", "--json")
    if os.geteuid() != 0:  # root writes read-only files
        ro = tmp_path / "ro.json"
        ro.write_text("old\n")
        ro.chmod(0o444)
        with pytest.raises(InvalidInputError, match="permission denied"):
            files.output_file(ro, "--json")


def test_library_snapshots_write_like_the_command_line(tmp_path):
    """ph.snapshot keeps a target's mode, writes through a link, and refuses device nodes."""
    from problems import example6

    import prehensile as ph

    points, normals, J, _ = example6(60.0)
    g = ph.Grasp.from_matrices(
        [ph.Contact(p, n, friction=1.0) for p, n in zip(points, normals)], J=J
    )
    target = tmp_path / "page.html"
    target.write_text("old")
    target.chmod(0o640)
    link = tmp_path / "link.html"
    link.symlink_to(target)
    ph.snapshot(g, link)
    assert link.is_symlink() and "<!DOCTYPE html>" in target.read_text()
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    with pytest.raises(ph.InvalidInputError, match="/dev/full"):
        ph.snapshot(g, "/dev/full")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".page")]


def test_refused_outputs_are_output_errors(tmp_path):
    """Every refusal of an output path is an OutputError, which is an InvalidInputError."""
    import prehensile as ph

    for path in (tmp_path, "/dev/full", tmp_path / "missing" / "out.json"):
        with pytest.raises(ph.OutputError):
            files.output_file(path, "--json")
    assert issubclass(ph.OutputError, ph.InvalidInputError)


def test_an_mjcf_hand_s_mesh_is_refused_as_an_output(cli, tmp_path):
    """The meshes of an MJCF hand (its <mesh> assets, meshdir relative to the file) are inputs."""
    import shutil

    import yaml

    data = Path(__file__).parent / "data" / "mjcf"
    (tmp_path / "meshes").mkdir()
    shutil.copy(data / "three_finger.xml", tmp_path / "hand.xml")
    mesh = tmp_path / "meshes" / "palm_shell.obj"
    shutil.copy(data / "meshes" / "palm_shell.obj", mesh)
    names = ["finger_1_abduction", "finger_1_flex", "finger_2_flex", "finger_3_slide",
             "finger_3_flex", "finger_3_distal"]  # fmt: skip
    grasp = {
        "hand": "hand.xml",
        "q": [0.0, 0.4, 0.4, 0.0025, 0.5, 0.0],
        "contacts": [{"link": "finger_1_tip", "position": [0, 0, 0.1], "normal": [0, 0, 1]}],
    }
    g = tmp_path / "g.yaml"
    g.write_text(yaml.safe_dump(grasp))
    configs = tmp_path / "q.csv"
    configs.write_text(",".join(names) + "\n" + ",".join(map(str, grasp["q"])) + "\n")
    (tmp_path / "shell_link.json").symlink_to(mesh)
    os.link(mesh, tmp_path / "shell_hard.csv")
    cases = []
    for out in (mesh, tmp_path / "shell_link.json"):
        cases.append((["analyse", g, "--json", out], "--json", out))
        cases.append((["analyse", g, "--html", out], "--html", out))
        cases.append((["snapshot", g, out], "OUT", out))
    out = tmp_path / "shell_hard.csv"
    cases.append((["batch", g, "--configs", configs, "--out", out], "--out", out))

    # The meshes folder's own mtime moves (the writer's probe of the folder comes and goes);
    # every entry and every file's bytes, link and mode must not.
    def entries() -> dict[str, tuple]:
        return {k: v[:4] if v[0] == stat.S_IFDIR else v for k, v in state(tmp_path).items()}

    before = entries()
    results = cli.run_many([c[0] for c in cases])
    for (_, option, out), r in zip(cases, results, strict=True):
        assert_refused(r, option, out, "must not overwrite an input")
        assert "a mesh of the hand" in r.stderr, r.stderr
    assert entries() == before
