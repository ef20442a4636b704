"""Start-up: what a new process pays before its first answer (issue targets of the cold start).

Each case is a whole process (``python -c ...`` or the ``prehensile`` command), run
interleaved with the others, so that load hits them alike:

* ``import prehensile`` against ``import pinocchio`` (the floor a hand library pays anyway);
* the first verdict of a script that loads a hand (Pinocchio, coal, numba's cached kernels);
* a warm ``prehensile analyse`` of Example 6, the whole command;
* unless ``quick``: one cold first ``prehensile analyse`` with an empty ``NUMBA_CACHE_DIR``
  (a fresh install: every kernel it calls is compiled), and ``prehensile compile`` the same way.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common
from common import Row, interleaved

PYTHON = sys.executable
COMMAND = str(Path(PYTHON).with_name("prehensile"))
EXAMPLE6 = str(common.ROOT / "examples" / "grasps" / "star_gripper_example6.yaml")
FIRST_VERDICT = (
    "import numpy as np, prehensile as ph\n"
    "hand = ph.load_hand('star_gripper')\n"
    "a = 1 / (2 * np.sqrt(3))\n"
    "cs = [ph.Contact(link=f'finger_{i + 1}_tip', position=[a * np.cos(t), a * np.sin(t), 0],\n"
    "                 normal=[-np.cos(t), -np.sin(t), 0], friction=1.0)\n"
    "      for i, t in enumerate(np.radians([90, 210, 330]))]\n"
    "assert ph.force_closure(hand.grasp([0.8 - a], cs)).is_force_closure\n"
)


def _run(*argv: str, env: dict[str, str] | None = None) -> None:
    done = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        raise common.VerdictMismatch(f"{' '.join(argv)[:80]} failed: {done.stderr[-500:]}")


def _once(*argv: str, env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    _run(*argv, env=env)
    return time.perf_counter() - t0


def startup_rows(quick: bool = False) -> list[Row]:
    """Import, first verdict and warm command against the interpreter's floors; cold start."""
    timings, _ = interleaved(
        {
            "python": lambda: _run(PYTHON, "-c", "pass"),
            "pinocchio": lambda: _run(PYTHON, "-c", "import pinocchio"),
            "prehensile": lambda: _run(PYTHON, "-c", "import prehensile"),
            "first verdict": lambda: _run(PYTHON, "-c", FIRST_VERDICT),
            "analyse": lambda: _run(COMMAND, "analyse", EXAMPLE6),
        },
        rounds=3 if quick else 9,
        budget=20.0,
        min_rounds=3,
    )
    t = {name: timing.median for name, timing in timings.items()}
    rows = [
        Row("start-up", "import prehensile", t["prehensile"], "import pinocchio",
            t["pinocchio"], "<= 1.3x", t["prehensile"] <= 1.3 * t["pinocchio"],
            relation="floor", note=f"python -c pass: {common.fmt_time(t['python'])}"),
        Row("start-up", "script: load_hand, grasp, force_closure (warm cache)",
            t["first verdict"], "import pinocchio", t["pinocchio"], relation="floor"),
        Row("start-up", "prehensile analyse Example 6 (warm cache), whole command", t["analyse"],
            target="<= 1.5 s", met=t["analyse"] <= 1.5, relation="absolute"),
    ]  # fmt: skip
    if not quick:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            cold = _once(COMMAND, "analyse", EXAMPLE6, env=env)
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            ahead = _once(COMMAND, "compile", env=env)
            after = _once(COMMAND, "analyse", EXAMPLE6, env=env)
        rows += [
            Row("start-up", "fresh install: first prehensile analyse (compiles its kernels)",
                cold, target="<= 10 s", met=cold <= 10.0, relation="absolute",
                note="one run, empty NUMBA_CACHE_DIR"),
            Row("start-up", "fresh install: prehensile compile (every kernel, 2 processes)",
                ahead, relation="absolute", note="one run, empty NUMBA_CACHE_DIR"),
            Row("start-up", "first prehensile analyse after prehensile compile", after,
                target="<= 10 s", met=after <= 10.0, relation="absolute", note="one run"),
        ]  # fmt: skip
    return rows
