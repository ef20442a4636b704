"""The README stays true: CI runs its test command verbatim, and its Python example runs."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()


def fenced(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_readme_starts_with_two_commands_and_ci_runs_the_second():
    bash = fenced("bash")
    install_and_run, install_and_test = bash[0].strip(), bash[1].strip()
    assert README.index(install_and_run) < README.index(install_and_test) < README.index("---")
    assert "prehensile analyse examples/grasps/" in install_and_run
    assert "pytest" in install_and_test
    assert install_and_test in (ROOT / ".ci" / "run").read_text()
    grasp = install_and_run.split("prehensile analyse ")[1].split()[0]
    assert (ROOT / grasp).is_file()


def test_python_example_runs(tmp_path):
    code = fenced("python")[0]
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    # the example prints Example 6's h0, h and defectiveness: "3 1 True" (paper text)
    assert r.stdout.splitlines()[0] == "3 1 True"
    assert (tmp_path / "grasp.html").is_file()


def test_your_own_hand_example_runs_on_the_installed_whole_robot(tmp_path):
    """The "Your own hand" lines, on example-robot-data's whole Baxter URDF.

    The gripper's two flat pads close on a box face: two contact patches, squeezed along their
    normals by the one DoF, so with G of full rank the grasp is force closure for any μ > 0
    (Corollary 1). The certificate is checked, not the solver trusted.
    """
    from importlib.metadata import distribution

    section = README.split("## Your own hand\n")[1].split("\n## ")[0]
    code = re.findall(r"```python\n(.*?)```", section, flags=re.S)[0]
    files = distribution("example-robot-data").files or []
    urdf = next(f.locate() for f in files if str(f).endswith("baxter_description/urdf/baxter.urdf"))
    code = code.replace('"baxter.urdf"', repr(str(urdf)))
    code += (
        "report = ph.analyse(hand.grasp(closed.q, closed.contacts.contacts, obj=box))\n"
        "print(len(closed.contacts.patches), report.force_closure.is_force_closure,"
        " report.check().valid)\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["2", "True", "True"]
    assert (tmp_path / "grasp.html").is_file()


def test_layout_section_maps_every_folder_and_module_of_the_package():
    section = README.split("## Layout\n")[1].split("\n## ")[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    package = ROOT / "src" / "prehensile"
    listed: dict[str, set[str]] = {}
    for row in rows:
        folder, modules = (cell.strip() for cell in row.strip("|").split("|")[:2])
        listed[folder.strip("`").rstrip("/")] = set(re.findall(r"`(\w+)`", modules))
    folders = {
        p.parent.relative_to(package).as_posix()
        for p in package.rglob("__init__.py")
        if p.parent != package
    }
    assert set(listed) == folders
    for folder, names in listed.items():
        modules = {p.stem for p in (package / folder).glob("*.py")} - {"__init__"}
        # the row names its modules (and may name a result type or two beside them)
        assert modules <= names, (folder, modules - names)
