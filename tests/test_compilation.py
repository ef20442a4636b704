"""The kernels' first compilation: announced once, and done whole by ``prehensile compile``.

Each test runs its processes with a fresh ``NUMBA_CACHE_DIR``, so that what they compile or
load is decided by them alone (not by what the rest of the suite has compiled already).
numba's event API tells, independently of prehensile's own listener, which kernels a process
compiles rather than loads.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from prehensile.numerics.compilation import COMPILING_MESSAGE
from prehensile.outputs.warmup import FAMILIES

ROOT = Path(__file__).parents[1]
#: A process that reports (on its last stdout line) the prehensile kernels it COMPILED, as seen
#: by its own numba listener, after running the code in argv[1].
_COUNTING = r"""
import sys
from numba.core import event
compiled = []
class Count(event.Listener):
    def on_start(self, ev):
        module = ev.data["dispatcher"].py_func.__module__
        if module.startswith("prehensile."):
            compiled.append(module + "." + ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev):
        pass
event.register("numba:compile", Count())
exec(sys.argv[1])
print("COMPILED", sorted(set(compiled)))
"""
#: Every bundled grasp file through the command line, and the paper's examples 1-5: calls the
#: warm-up does not make itself.
_USER_CALLS = r"""
import contextlib, glob, io, runpy
from prehensile.outputs.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    for path in sorted(glob.glob("examples/grasps/*.yaml")):
        assert main(["analyse", path]) == 0, path
    for path in sorted(glob.glob("examples/example_[1-5]_*.py")):
        try:
            runpy.run_path(path, run_name="__main__")
        except SystemExit as stop:
            assert stop.code in (None, 0), path
"""


def _run(code: str, cache: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return subprocess.run(
        [sys.executable, *args] if args else [sys.executable, "-c", _COUNTING, code],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout, check=False,
    )  # fmt: skip


def _compiled(result: subprocess.CompletedProcess) -> list[str]:
    assert result.returncode == 0, result.stderr[-3000:]
    last = result.stdout.strip().splitlines()[-1]
    assert last.startswith("COMPILED "), result.stdout[-2000:]
    return eval(last.removeprefix("COMPILED "))  # a list of str, printed by repr


def test_first_compilation_is_announced_once_and_a_warm_process_is_silent(tmp_path):
    code = (
        "import prehensile as ph\n"
        "for x in (1.0, 2.0):\n"
        "    ph.grasp_matrix([ph.Contact(position=[x, 0, 0], normal=[-1.0, 0, 0]),\n"
        "                     ph.Contact(position=[-x, 0, 0], normal=[1.0, 0, 0])])\n"
    )
    cold = _run(code, tmp_path)
    assert _compiled(cold), "a fresh cache must compile something"
    assert cold.stderr.count(COMPILING_MESSAGE) == 1, cold.stderr
    warm = _run(code, tmp_path)
    assert _compiled(warm) == []
    assert COMPILING_MESSAGE not in warm.stderr


def test_prehensile_compile_leaves_nothing_for_the_users_calls_to_compile(tmp_path):
    done = _run("", tmp_path, "-m", "prehensile", "compile", "--jobs", "2")
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.strip().splitlines()
    assert [line.split(" s  ", 1)[1] for line in lines[:-1]] == list(FAMILIES)
    assert COMPILING_MESSAGE not in done.stderr  # compiling was what was asked
    assert _compiled(_run(_USER_CALLS, tmp_path, timeout=300)) == []


def test_compile_refuses_a_bad_job_count(tmp_path):
    bad = _run("", tmp_path, "-m", "prehensile", "compile", "--jobs", "0")
    assert bad.returncode == 2
    assert "jobs must be a positive integer" in bad.stderr
    assert not any(tmp_path.iterdir()), "nothing compiled, nothing cached"
