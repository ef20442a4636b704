"""The real command line in many processes, without paying an interpreter start for each.

One helper process imports prehensile once and runs a few commands itself (lazy imports and
numba's cached kernels loaded once); for each command it then forks a child that runs
``python -m prehensile ARGS`` as the interpreter does (``runpy`` of ``prehensile.__main__``
with ``sys.argv`` set), its standard output and error sent at the file-descriptor level to
files (so that native libraries' output is caught too), its exit code the process's own.
A child runs at most ``TIMEOUT`` seconds (SIGALRM). :func:`python_m` is the literal
``python -m prehensile`` subprocess, for the cases that check the two agree.
"""

from __future__ import annotations

import dataclasses
import json
import os
import struct
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

TIMEOUT = 120

_HELPER = r"""
import json, os, runpy, signal, sys
import prehensile, prehensile.outputs.cli  # the imports every command pays, paid once

def child(job):
    os.chdir(job["cwd"])
    for fd, name in ((1, "out"), (2, "err")):
        f = os.open(job[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(f, fd)
        os.close(f)
    if job.get("fsize"):  # a file-size limit: writes past it fail with EFBIG
        import resource
        resource.setrlimit(resource.RLIMIT_FSIZE, (job["fsize"], job["fsize"]))
    signal.alarm(job["timeout"])
    sys.argv = ["prehensile", *job["args"]]
    code = 0
    try:
        runpy.run_module("prehensile", run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        import traceback
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)

def warm_up(commands):
    # Commands run in the helper itself, output discarded: lazy imports and numba's cache
    # loads happen once, not in every child.
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    for fd in (1, 2):
        os.dup2(null, fd)
    try:
        for args in commands:
            prehensile.outputs.cli.main(args)
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)

warm_up(json.loads(sys.stdin.readline()))
print("[]", flush=True)
for line in sys.stdin:
    jobs = json.loads(line)
    sys.stdout.flush()
    pids = []
    for job in jobs:
        pid = os.fork()
        if pid == 0:
            child(job)
        pids.append(pid)
    codes = [os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) for pid in pids]
    print(json.dumps(codes), flush=True)
"""


@dataclasses.dataclass(frozen=True)
class Completed:
    """A finished command: its exit code and what it printed."""

    returncode: int
    stdout: str
    stderr: str


class CliProcesses:
    """Run ``prehensile`` commands, each in its own process forked from a warm helper."""

    def __init__(self) -> None:
        env = {**os.environ, "PYTHONWARNINGS": "ignore", "OMP_NUM_THREADS": "1",
               "OPENBLAS_NUM_THREADS": "1"}  # fmt: skip
        self._helper = subprocess.Popen(
            [sys.executable, "-c", _HELPER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        self._tmp = tempfile.TemporaryDirectory(prefix="prehensile-cli-")
        self._count = 0
        warm = Path(self._tmp.name) / "warm"
        warm.mkdir()
        paths = {k: str(v) for k, v in small_hand(warm).items()}
        out = str(warm / "out")
        self._send([
            ["analyse", paths["grasp"], "--json", out + ".json", "--html", out + ".html"],
            ["batch", paths["grasp"], "--configs", paths["configs"], "--out", out + ".csv"],
        ])  # fmt: skip

    def run(self, *args: object, cwd: Path | None = None, fsize: int = 0) -> Completed:
        """Run one command (arguments as for ``python -m prehensile``).

        ``fsize`` > 0 limits the size of the files the command writes (RLIMIT_FSIZE).
        """
        return self.run_many([args], cwd=cwd, fsize=fsize)[0]

    def run_many(
        self, commands: Sequence[Sequence[object]], cwd: Path | None = None, fsize: int = 0
    ) -> list[Completed]:
        """Run commands concurrently, each in its own process; results in their order."""
        jobs = []
        for args in commands:
            self._count += 1
            base = Path(self._tmp.name) / str(self._count)
            jobs.append({"args": [str(a) for a in args], "cwd": str(cwd or Path.cwd()),
                         "out": f"{base}.out", "err": f"{base}.err", "timeout": TIMEOUT,
                         "fsize": fsize})  # fmt: skip
        codes = self._send(jobs)
        out = []
        for job, code in zip(jobs, codes, strict=True):
            text = [Path(job[k]).read_text(errors="replace") for k in ("out", "err")]
            out.append(Completed(code, *text))
        return out

    def _send(self, message: list) -> list[int]:
        assert self._helper.stdin is not None and self._helper.stdout is not None
        self._helper.stdin.write(json.dumps(message) + "\n")
        self._helper.stdin.flush()
        line = self._helper.stdout.readline()
        if not line:
            raise RuntimeError("the command-line helper process died")
        return list(json.loads(line))

    def close(self) -> None:
        """Stop the helper process and remove the captured output."""
        if self._helper.stdin is not None:
            self._helper.stdin.close()
        self._helper.wait(timeout=30)
        self._tmp.cleanup()


def python_m(*args: object, cwd: Path | None = None) -> Completed:
    """The literal ``python -m prehensile ARGS`` in a fresh interpreter."""
    r = subprocess.run(
        [sys.executable, "-m", "prehensile", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    return Completed(r.returncode, r.stdout, r.stderr)


#: A one-joint hand whose tip carries a mesh (a binary STL tetrahedron).
HAND_URDF = """<?xml version="1.0"?>
<robot name="small_hand">
  <link name="base"/>
  <link name="tip">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="tip.stl"/></geometry></visual>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="tip"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""
GRASP = """hand: hand.urdf
q: [0.0]
contacts:
  - link: tip
    position: [0.0, 0.0, 0.1]
    normal: [0.0, 0.0, 1.0]
"""


def binary_stl() -> bytes:
    """A tetrahedron of 1 cm as a binary STL."""
    v = [(0, 0, 0), (0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.01)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    out = bytearray(b"small hand tip".ljust(80, b" ") + struct.pack("<I", len(faces)))
    for face in faces:
        out += struct.pack("<3f", 0, 0, 0)
        for i in face:
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return bytes(out)


def small_hand(folder: Path) -> dict[str, Path]:
    """Write the small hand, its mesh, a grasp file and a configuration table into ``folder``.

    Returns:
        ``grasp``, ``urdf``, ``mesh`` and ``configs`` paths.
    """
    paths = {name: folder / file for name, file in
             (("grasp", "g.yaml"), ("urdf", "hand.urdf"), ("mesh", "tip.stl"),
              ("configs", "q.csv"))}  # fmt: skip
    paths["urdf"].write_text(HAND_URDF)
    paths["mesh"].write_bytes(binary_stl())
    paths["grasp"].write_text(GRASP)
    paths["configs"].write_text("slide\n0.0\n0.1\n")
    return paths
