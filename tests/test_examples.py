"""Every example reproduces its result and checks it: run them all, as a user would."""

import csv
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

EXAMPLES = Path(__file__).parents[1] / "examples"


def run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_every_example_passes_its_own_checks(tmp_path):
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert len(scripts) >= 8
    extra = {
        "snapshot_allegro.py": [str(tmp_path / "allegro.html")],
        "snapshot_star_gripper.py": [str(tmp_path / "example6.html")],
        "star_gripper_sweep.py": ["--csv", str(tmp_path / "fig9.csv"), "--plot",
                                  str(tmp_path / "fig9.png")],
    }  # fmt: skip
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda s: (s, run(s, *extra.get(s, []))), scripts))
    failed = [(s, r.returncode, (r.stdout + r.stderr)[-600:]) for s, r in results if r.returncode]
    assert not failed, failed
    # Example 6's CSV has the columns the issue asks for, and the paper's range (15°, 105°)
    with (tmp_path / "fig9.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["theta_deg", "force_closure", "quality"]
    theta = np.array([float(r["theta_deg"]) for r in rows])
    closure = np.array([r["force_closure"] == "1" for r in rows])
    np.testing.assert_array_equal(closure, (theta > 15) & (theta < 105))
    assert (tmp_path / "fig9.png").stat().st_size > 10_000
    assert (tmp_path / "allegro.html").stat().st_size < 5_000_000
