"""The benchmark command still runs, and both sides of every comparison still agree.

``benchmarks/run.py --check-only`` runs each benchmark at its smallest sizes: every
comparison checks its verdicts against the alternative (HiGHS, Clarabel, the paper's
Example 6 range) and exits non-zero on a disagreement. No timing is asserted here.
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
RUN = ROOT / "benchmarks" / "run.py"


def test_benchmarks_run_and_verdicts_agree(tmp_path):
    out = tmp_path / "bench.json"
    md = tmp_path / "bench.md"
    png = tmp_path / "scaling.png"
    r = subprocess.run(
        [
            sys.executable,
            str(RUN),
            "--check-only",
            "--json",
            str(out),
            "--markdown",
            str(md),
            "--plot",
            str(png),
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json.loads(out.read_text())
    assert report["failures"] == []
    benchmarks = {row["benchmark"] for row in report["rows"]}
    assert {
        "form closure",
        "free-motion cone",
        "force closure",
        "hand.grasp",
        "quality index",
        "analyse",
        "Example 6 sweep",
        "optimal grip",
        "capacity",
    } <= benchmarks
    # every comparison with an alternative compared at least one verdict (or was skipped)
    for row in report["rows"]:
        if row["other"] and row["relation"] == "faster" and "skipped" not in row["note"]:
            assert row["compared"] >= 1, row
    assert [p["title"].split(" (")[0] for p in report["scaling"]] == [
        "cost vs contacts",
        "cost vs hand DoF",
        "cost vs batch size",
    ]
    assert png.stat().st_size > 0
    assert "<!-- bench" not in md.read_text()  # markers are added only when rewriting README


def test_readme_rewrite_only_touches_the_marked_section(tmp_path):
    sys.path.insert(0, str(RUN.parent))
    import run

    readme = tmp_path / "README.md"
    readme.write_text("# title\n\nbody\n")
    run.write_readme("first", readme)
    text = readme.read_text()
    assert text.startswith("# title\n\nbody\n") and "## Performance" in text
    assert f"{run.START}\nfirst\n{run.END}" in text
    readme.write_text(text + "\nafter\n")
    run.write_readme("second", readme)
    text = readme.read_text()
    assert "first" not in text and f"{run.START}\nsecond\n{run.END}" in text
    assert text.endswith("\nafter\n") and text.count("## Performance") == 1
