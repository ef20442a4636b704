"""The command line, driven as a user would: subprocesses, exit codes, files."""

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import yaml

import prehensile as ph
from prehensile.outputs.cli import main
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec

ROOT = Path(__file__).parents[1]
GRASPS = sorted((ROOT / "examples" / "grasps").glob("*.y*ml")) + sorted(
    (ROOT / "examples" / "grasps").glob("*.json")
)
STAR = ROOT / "examples" / "grasps" / "star_gripper_example6.yaml"
DATA = Path(__file__).parent / "data"


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "prehensile", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )


def test_version():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"prehensile {ph.__version__}"


def test_shipped_grasp_files_analyse_and_match_the_library(tmp_path):
    assert len(GRASPS) >= 4

    def one(path: Path):
        out = tmp_path / f"{path.stem}.json"
        return path, out, run("analyse", path, "--json", out)

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(one, GRASPS))
    for path, out, r in results:
        assert r.returncode == 0, (path, r.stderr)
        assert "force" in r.stdout and "internal" in r.stdout
        report = json.loads(out.read_text())
        expected = ph.analyse(build_grasp(load_spec(path))).to_dict()
        for key in ("d", "m", "rank_G", "rank_J", "h0", "h", "is_defective"):
            assert report[key] == expected[key], (path, key)
        for part in ("form_closure", "force_closure"):
            for key, value in expected[part].items():
                if isinstance(value, bool):
                    assert report[part][key] == value, (path, part, key)
        if expected["quality"] is not None:
            assert report["quality"]["value"] == pytest.approx(expected["quality"]["value"])


def test_json_to_stdout_is_pure_json():
    r = run("analyse", STAR, "--json", "-")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["hand"]["name"] == "star_gripper"
    assert (report["h0"], report["h"]) == (3, 1)


def test_quiet_prints_nothing(tmp_path):
    r = run("analyse", STAR, "--quiet", "--json", tmp_path / "r.json")
    assert r.returncode == 0 and r.stdout == ""


def test_hands_lists_catalogue():
    r = run("hands")
    assert r.returncode == 0
    for name in ("star_gripper", "parallel_jaw", "planar_three_finger", "allegro_right",
                 "allegro_left", "panda_hand"):  # fmt: skip
        assert name in r.stdout
    assert "link_3.0_tip" in r.stdout


def test_batch_csv_and_npy(tmp_path):
    hand = ph.load_hand("star_gripper")
    qs = np.array([[0.50], [0.511324865], [0.52]])
    np.save(tmp_path / "q.npy", qs)
    (tmp_path / "q.csv").write_text("finger_1_joint\n" + "\n".join(f"{q[0]}" for q in qs) + "\n")
    for configs, out in (("q.npy", "r.csv"), ("q.csv", "r.jsonl")):
        r = run("batch", STAR, "--configs", tmp_path / configs, "--out", tmp_path / out)
        assert r.returncode == 0, r.stderr
        assert "[" not in r.stderr  # no progress bar when piped
    rows = [json.loads(line) for line in (tmp_path / "r.jsonl").read_text().splitlines()]
    assert [row["finger_1_joint"] for row in rows] == pytest.approx(qs[:, 0].tolist())
    csv_lines = (tmp_path / "r.csv").read_text().splitlines()
    assert len(csv_lines) == 4 and "force_closure" in csv_lines[0]
    # each row's verdict equals the library's on the grasp with contacts carried by the links
    spec = load_spec(STAR)
    ref = build_grasp(spec, hand)
    for q, row in zip(qs, rows):
        contacts = []
        for c in ref.contacts:
            T0 = hand.link_placement(ref.q, c.link)
            T = hand.link_placement(q, c.link)
            local = T0[:3, :3].T @ (c.position - T0[:3, 3])
            contacts.append(ph.Contact(T[:3, :3] @ local + T[:3, 3], c.normal, friction=1.0,
                                       link=c.link))  # fmt: skip
        expected = ph.force_closure(hand.grasp(q, contacts))
        assert row["force_closure"] == expected.is_force_closure


def broken_cases(tmp: Path) -> list[tuple[str, list[str], str]]:
    base = yaml.safe_load(STAR.read_text())

    def variant(name: str, **changes) -> Path:
        data = json.loads(json.dumps(base))
        for key, value in changes.items():
            if value is None:
                data.pop(key, None)
            else:
                data[key] = value
        p = tmp / f"{name}.yaml"
        p.write_text(yaml.safe_dump(data))
        return p

    def contact(i: int, **changes) -> list:
        cs = json.loads(json.dumps(base["contacts"]))
        cs[i].update(changes)
        return cs

    (tmp / "syntax.yaml").write_text("hand: star_gripper\nq: [0.5\n")
    (tmp / "syntax.json").write_text('{"hand": "star_gripper",}')
    (tmp / "list.yaml").write_text("- 1\n- 2\n")
    (tmp / "bad_urdf.urdf").write_text("<robot name='x'><link name='a'></robot>")
    ok = str(STAR)
    cases = [
        ("missing file", ["analyse", str(tmp / "nope.yaml")], "no such grasp file"),
        ("yaml syntax", ["analyse", str(tmp / "syntax.yaml")], "not valid YAML"),
        ("json syntax", ["analyse", str(tmp / "syntax.json")], "not valid JSON"),
        ("not a mapping", ["analyse", str(tmp / "list.yaml")], "top level must be a mapping"),
        ("no hand", ["analyse", str(variant("nohand", hand=None))], "hand: required"),
        ("no q", ["analyse", str(variant("noq", q=None))], "q: required"),
        ("no contacts", ["analyse", str(variant("nocontacts", contacts=None))], "contacts:"),
        ("hand type", ["analyse", str(variant("handtype", hand=[1]))], "hand: expected"),
        ("unknown hand", ["analyse", str(variant("unknownhand", hand="robotiq_9000"))],
         "robotiq_9000"),
        ("urdf missing", ["analyse", str(variant("urdfmissing", hand="nothere.urdf"))],
         "nothere.urdf"),
        ("urdf malformed", ["analyse", str(variant("urdfbad", hand="bad_urdf.urdf"))],
         "bad_urdf.urdf"),
        ("q too long", ["analyse", str(variant("qlong", q=[0.5, 0.5]))], "1 actuated DoF"),
        ("q nan", ["analyse", str(variant("qnan", q=[float("nan")]))], "q[0]"),
        ("q string", ["analyse", str(variant("qstr", q=["a"]))], "q[0]: expected a number"),
        ("q out of limits", ["analyse", str(variant("qlim", q=[2.0]))], "limits"),
        ("unknown joint", ["analyse", str(variant("qjoint", q={"elbow": 0.5}))], "q.elbow"),
        ("unknown link", ["analyse", str(variant("link", contacts=contact(0, link="thumb")))],
         "contacts[0].link"),
        ("zero normal", ["analyse", str(variant("zn", contacts=contact(1, normal=[0, 0, 0])))],
         "contacts[1].normal"),
        ("nan position", ["analyse",
                          str(variant("np", contacts=contact(2, position=[0, ".nan", 0])))],
         "contacts[2].position"),
        ("negative friction", ["analyse", str(variant("nf", friction=-0.2))], "friction"),
        ("negative contact friction",
         ["analyse", str(variant("ncf", contacts=contact(1, friction=-1)))],
         "contacts[1].friction"),
        ("unknown model", ["analyse", str(variant("um", model="magnetic"))], "model"),
        ("unknown field", ["analyse", str(variant("uf", colour="red"))], "colour"),
        ("bad object", ["analyse", str(variant("bo", object={"shape": "sphere"}))],
         "object.radius"),
        ("unwritable json", ["analyse", ok, "--json", "/proc/prehensile-report.json"],
         "cannot write"),
        ("json into missing folder", ["analyse", ok, "--json", str(tmp / "no" / "r.json")],
         "does not exist"),
        ("html is a directory", ["analyse", ok, "--html", str(tmp)], "is a directory"),
        ("batch bad suffix", ["batch", ok, "--configs", str(tmp / "q.npy"), "--out",
                              str(tmp / "r.txt")], ".csv or .jsonl"),
        ("batch missing configs", ["batch", ok, "--configs", str(tmp / "absent.csv"), "--out",
                                   str(tmp / "r.csv")], "absent.csv"),
        ("unknown command", ["fly"], "invalid choice"),
    ]  # fmt: skip
    if DATA.joinpath("missing_mesh.urdf").exists():
        cases.append(("mesh missing", ["analyse", str(variant("mesh",
                      hand=str(DATA / "missing_mesh.urdf")))], "mesh"))  # fmt: skip
    return cases


def test_broken_inputs_exit_2_with_a_clear_message(tmp_path, capsys):
    # The corpus runs through main(), the console script's entry point, in this process (an
    # interpreter start costs seconds here); the subprocess tests below cover the real one.
    cases = broken_cases(tmp_path)
    assert len(cases) >= 25
    before = set(tmp_path.rglob("*"))
    failures = []
    for name, args, message in cases:
        try:
            code = main(args)
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        except Exception as exc:  # an escaped exception is a traceback for the user
            code = f"raised {type(exc).__name__}: {exc}"
        err = capsys.readouterr().err
        if code != 2 or message not in err or err.count("\n") > 3:
            failures.append((name, code, err[-400:]))
    assert not failures, failures
    # nothing half-written
    assert set(tmp_path.rglob("*")) == before


def test_bad_input_through_the_real_command(tmp_path):
    cases = {name: (args, message) for name, args, message in broken_cases(tmp_path)}
    picked = ["yaml syntax", "unknown hand", "q nan", "zero normal", "unknown command"]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda n: (n, run(*cases[n][0])), picked))
    for name, r in results:
        assert r.returncode == 2, (name, r.stderr)
        assert cases[name][1] in r.stderr and "Traceback" not in r.stderr, (name, r.stderr)


def test_debug_shows_the_traceback(tmp_path):
    r = run("analyse", tmp_path / "nope.yaml", "--debug")
    assert r.returncode != 0 and "Traceback" in r.stderr


def test_snapshot_and_html_outputs(tmp_path):
    r = run("snapshot", STAR, tmp_path / "s.html")
    assert r.returncode == 0, r.stderr
    r2 = run("analyse", STAR, "--quiet", "--html", tmp_path / "a.html")
    assert r2.returncode == 0, r2.stderr
    for name in ("s.html", "a.html"):
        html = (tmp_path / name).read_text()
        assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:200]
        assert "star_gripper" in html
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.html", "s.html"]  # no leftovers


def test_batch_shows_progress_on_a_terminal(tmp_path):
    pty = pytest.importorskip("pty")
    np.save(tmp_path / "q.npy", np.array([[0.50], [0.51], [0.52]]))
    args = [sys.executable, "-m", "prehensile", "batch", str(STAR), "--configs",
            str(tmp_path / "q.npy"), "--out", str(tmp_path / "r.csv")]  # fmt: skip
    chunks: list[bytes] = []

    def read(fd: int) -> bytes:
        data = os.read(fd, 1024)
        chunks.append(data)
        return data

    status = pty.spawn(args, read)
    output = b"".join(chunks).decode(errors="replace")
    assert os.waitstatus_to_exitcode(status) == 0, output
    assert "[" in output and "3/3" in output  # the bar, drawn on the terminal
