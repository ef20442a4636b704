"""Grasp files with a ``load`` and ``effort_limits``, through the real command line.

The closed form is tests/test_load_analysis.py's: the bundled parallel jaw holds a box by
friction against gravity along its pads up to a weight of 2 μ (τmax/2 − f_min), τmax its
URDF's effort limit (read here with ElementTree) or the file's override. Each command runs in
its own process (:mod:`cli_processes`); a bad field exits 2 with one line naming the file and
the field.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli_processes import CliProcesses

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec
from prehensile.outputs.load_spec import load_options

ROOT = Path(__file__).parents[1]
EXAMPLE = ROOT / "examples" / "grasps" / "parallel_jaw_box_load.yaml"
URDF = ROOT / "robots" / "parallel_jaw.urdf"
F_MIN = ph.GripSettings().min_normal_force
G0 = 9.80665
#: The capacity's bounds are closed to capacity_rtol = 1e-6 of the upper bound (and the JSON
#: and the text print what they are given).
CAPACITY_RTOL = 2e-6


def urdf_effort() -> float:
    joints = {j.get("name"): j for j in ET.parse(URDF).getroot().iter("joint")}
    return float(joints["left_jaw_joint"].find("limit").get("effort"))


def base() -> dict[str, Any]:
    data = yaml.safe_load(EXAMPLE.read_text())
    assert data["hand"] == "parallel_jaw" and data["contacts"][0]["position"][0] == -0.03
    return data


def weight_capacity(tau_max: float) -> float:
    """The weight (N) the jaw holds along its pads: 2 μ (τmax/2 − f_min)."""
    return 2 * base()["friction"] * (tau_max / 2 - F_MIN)


def write(folder: Path, name: str, data: dict[str, Any]) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def cli():
    processes = CliProcesses()
    yield processes
    processes.close()


def test_the_example_file_holds_its_box_and_reports_the_capacity(cli, tmp_path):
    r = cli.run("analyse", EXAMPLE, "--json", tmp_path / "r.json")
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "r.json").read_text())["load"]
    capacity = weight_capacity(urdf_effort())
    mass = base()["load"]["mass"]
    assert data["held"] is True and data["capacity"]["status"] == "bounded"
    assert data["capacity"]["force_capacity"][0] == pytest.approx(capacity, rel=CAPACITY_RTOL)
    assert data["capacity"]["capacity"] == pytest.approx(capacity / (mass * G0), CAPACITY_RTOL)
    assert len(data["orientations"]["statuses"]) == base()["load"]["gravity_directions"]
    tau = 2 * F_MIN + mass * G0 / base()["friction"]  # the least torque along the pads
    assert data["largest_torque"]["dof"] == "left_jaw_joint"
    assert data["largest_torque"]["fraction"] == pytest.approx(tau / urdf_effort(), rel=1e-7)
    text = r.stdout
    assert "HELD by the least-torque grip (certificate checked)" in text
    assert f"({capacity:.4g} N, 0 N·m)" in text
    assert "worst of 64 gravity directions" in text
    assert f"largest {100 * tau / urdf_effort():.3g}% of its limit: left_jaw_joint" in text


def test_held_or_not_on_either_side_of_the_capacity_with_overrides_and_missing_limits(
    cli, tmp_path
):
    data = base()
    capacity = weight_capacity(urdf_effort())
    files = {}
    for name, factor in (("light", 0.99), ("heavy", 1.01)):
        files[name] = write(tmp_path, name, {**data, "load": {"mass": factor * capacity / G0}})
    # a weaker motor given in the file: 20 N holds 2 μ (10 − f_min), less than 2 kg weighs
    weak = weight_capacity(20.0)
    files["override"] = write(tmp_path, "override", {**data, "effort_limits": {
        "left_jaw_joint": 20.0}, "load": {"mass": 1.01 * weak / G0}})  # fmt: skip
    files["override_list"] = write(tmp_path, "override_list", {**data, "effort_limits": [20.0],
                                   "load": {"mass": 0.99 * weak / G0}})  # fmt: skip
    # no effort limit in the URDF: named, unbounded; a wrench given instead of a mass
    (tmp_path / "jaw.urdf").write_text(URDF.read_text().replace('effort="50"', 'effort="0"'))
    files["missing"] = write(tmp_path, "missing", {**data, "hand": "jaw.urdf",
                             "load": {"wrench": [0, 0, -10 * capacity, 0, 0, 0]}})  # fmt: skip
    files["tiny"] = tmp_path / "tiny.yaml"
    files["tiny"].write_text(EXAMPLE.read_text().replace("mass: 2.0", "mass: 1e-5"))
    runs = cli.run_many(
        [["analyse", p, "--json", tmp_path / f"{n}.json"] for n, p in files.items()]
    )
    out = {}
    for (name, _), r in zip(files.items(), runs, strict=True):
        assert r.returncode == 0, (name, r.stderr)
        out[name] = (json.loads((tmp_path / f"{name}.json").read_text())["load"], r.stdout)
    held = {name: part["held"] for name, (part, _) in out.items()}
    assert held == {"light": True, "heavy": False, "override": False, "override_list": True,
                    "missing": True, "tiny": True}  # fmt: skip
    assert "NOT HELD (not_held; certificate checked)" in out["heavy"][1]
    assert out["override"][0]["effort_limits"] == [20.0]
    part, text = out["missing"]
    assert part["missing_effort_limits"] == ["left_jaw_joint"]
    assert part["capacity"]["status"] == "unbounded"
    assert "no effort limit (unbounded): left_jaw_joint" in text
    assert out["tiny"][0]["load"]["mass"] == 1e-5  # YAML 1.2: 1e-5 is a number


def bad_cases() -> list[tuple[str, dict[str, Any], str]]:
    """(name, changes to the example file, the field the message must name)."""
    mass = {"mass": 1.0}
    return [
        ("load not a mapping", {"load": 3}, "load"),
        ("unknown load field", {"load": {**mass, "colour": 1}}, "load.colour"),
        ("no mass", {"load": {"center_of_mass": [0, 0, 0]}}, "load.mass"),
        ("negative mass", {"load": {"mass": -1.0}}, "load.mass"),
        ("zero mass", {"load": {"mass": 0}}, "load.mass"),
        ("nan mass", {"load": {"mass": math.nan}}, "load.mass"),
        ("string mass", {"load": {"mass": "heavy"}}, "load.mass"),
        ("bad centre", {"load": {**mass, "center_of_mass": [0, "a", 0]}},
         "load.center_of_mass[1]"),
        ("planar centre", {"load": {**mass, "center_of_mass": [0, 0]}}, "load.center_of_mass"),
        ("zero gravity", {"load": {**mass, "gravity": [0, 0, 0]}}, "load.gravity"),
        ("infinite gravity", {"load": {**mass, "gravity": [0, 0, -math.inf]}}, "load.gravity[2]"),
        ("gravity size", {"load": {**mass, "center_of_mass": [0, 0, 0], "gravity": [0, -1]}},
         "load.gravity"),
        ("zero directions", {"load": {**mass, "gravity_directions": 0}},
         "load.gravity_directions"),
        ("many directions", {"load": {**mass, "gravity_directions": 10**6}},
         "load.gravity_directions"),
        ("float directions", {"load": {**mass, "gravity_directions": 2.5}},
         "load.gravity_directions"),
        ("zero direction", {"load": {**mass, "gravity_directions": [[0, 0, -1], [0, 0, 0]]}},
         "load.gravity_directions[1]"),
        ("planar direction", {"load": {**mass, "gravity_directions": [[0, -1]]}},
         "load.gravity_directions[0]"),
        ("wrench length", {"load": {"wrench": [1, 2, 3, 4]}}, "load.wrench"),
        ("planar wrench", {"load": {"wrench": [0, 0, 1]}}, "load.wrench"),
        ("nan wrench", {"load": {"wrench": [0, 0, math.nan, 0, 0, 0]}}, "load.wrench[2]"),
        ("wrench and mass", {"load": {"wrench": [0] * 6, "mass": 1.0}}, "load.mass"),
        ("negative limit", {"effort_limits": {"left_jaw_joint": -5.0}},
         "effort_limits.left_jaw_joint"),
        ("nan limit", {"effort_limits": {"left_jaw_joint": math.nan}},
         "effort_limits.left_jaw_joint"),
        ("unknown dof", {"effort_limits": {"elbow": 5.0}}, "effort_limits.elbow"),
        ("limits length", {"effort_limits": [1.0, 2.0]}, "effort_limits"),
        ("limits type", {"effort_limits": "strong"}, "effort_limits"),
        ("limits without a load", {"load": None, "effort_limits": {"left_jaw_joint": 5.0}},
         "effort_limits"),
    ]  # fmt: skip


def test_bad_load_fields_exit_2_naming_the_file_and_the_field(cli, tmp_path):
    cases = bad_cases()
    paths = []
    for k, (_, changes, _) in enumerate(cases):
        data = base()
        for key, value in changes.items():
            if value is None:
                data.pop(key)
            else:
                data[key] = value
        paths.append(write(tmp_path, f"bad{k}", data))
    runs = cli.run_many([["analyse", p, "--json", tmp_path / f"bad{k}.json"]
                         for k, p in enumerate(paths)])  # fmt: skip
    failures = []
    for (name, _, field), path, r in zip(cases, paths, runs, strict=True):
        line = r.stderr.strip()
        ok = (r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
              and line.startswith(f"prehensile: {path}: {field}: "))  # fmt: skip
        if not ok:
            failures.append((name, r.returncode, line[-300:]))
    assert not failures, failures
    assert not list(tmp_path.glob("bad*.json"))  # nothing written


def test_load_options_give_analyse_the_files_load():
    spec = load_spec(EXAMPLE)
    grasp = build_grasp(spec)
    options = load_options(spec.loads, grasp)
    assert set(options) == {"load", "gravity_directions"}
    assert options["load"].mass == 2.0 and options["gravity_directions"] == 64
    assert load_options(None, grasp) == {}
    report = ph.analyse(grasp, **options)
    assert report.load is not None and report.load.orientations is not None
    assert report.check(), report.check().message
