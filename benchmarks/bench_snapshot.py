"""Cost of an Allegro grasp snapshot, against meshcat's own server-based ``static_html()``.

Side by side in one run, on the same scene (the Allegro hand's STL meshes, a sphere, four
contacts with cones, certificate forces and free motions):

* ``grasp_scene``: drawing the scene into the recorder (no file);
* ``snapshot``: all of it, the HTML file written;
* meshcat's way: the same commands sent to a running meshcat ZMQ server, then
  ``Visualizer.static_html()`` asks it for the page (the server's start-up is printed
  apart). Its page must equal the recorder's, byte for byte (else the script exits 1).

Also prints the first call in a fresh process state (meshcat's import, the hand's visual
meshes loaded by Pinocchio) and the file size. The meshcat server is a subprocess this
script starts and stops; nothing else is left running.

Run: ``python benchmarks/bench_snapshot.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import prehensile as ph
from prehensile.outputs.snapshot import grasp_scene

MU = 0.8


def allegro_grasp() -> ph.Grasp:
    hand = ph.load_hand("allegro_right")
    ball = ph.Sphere(0.045, position=(0.11, 0.0, 0.0))
    q_open = np.clip(np.zeros(hand.nq), hand.lower, hand.upper)
    q_open[hand.joint_names.index("joint_12.0")] = 1.0
    closed = ph.close_hand(hand, q_open, ball, friction=MU)
    return hand.grasp(closed.q, closed.contacts.contacts, object_origin=ball.position, obj=ball)


def median_seconds(fn: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()

    grasp = allegro_grasp()
    fc, cone = ph.force_closure(grasp), ph.free_motion_cone(grasp)
    out = Path(tempfile.mkdtemp()) / "allegro.html"

    t0 = time.perf_counter()
    ph.snapshot(grasp, out, force_closure=fc, free_motion=cone)
    first = time.perf_counter() - t0
    size = out.stat().st_size

    scene_t = median_seconds(
        lambda: grasp_scene(grasp, force_closure=fc, free_motion=cone), args.repeats
    )
    write_t = median_seconds(
        lambda: ph.snapshot(grasp, out, force_closure=fc, free_motion=cone), args.repeats
    )

    import meshcat
    import umsgpack

    recorder = grasp_scene(grasp, force_closure=fc, free_motion=cone).recorder
    frames = []
    for blob in recorder.commands():
        cmd = umsgpack.unpackb(blob)
        frames.append([cmd["type"].encode(), cmd["path"].encode(), blob])
    t0 = time.perf_counter()
    vis = meshcat.Visualizer()  # starts meshcat-server as a subprocess
    startup = time.perf_counter() - t0
    try:
        socket = vis.window.zmq_socket

        def server_page() -> str:
            for f in frames:
                socket.send_multipart(f)
                socket.recv()
            return str(vis.static_html())

        same = server_page() == recorder.static_html()
        server_t = median_seconds(server_page, args.repeats)
    finally:
        proc = vis.window.server_proc
        proc.kill()
        proc.wait()

    print(f"Allegro snapshot: {size / 1e6:.2f} MB, {len(frames)} meshcat commands")
    print(f"first call (meshcat import, Pinocchio loads the meshes): {first * 1e3:8.1f} ms")
    print(f"grasp_scene (recorder, no file)                        : {scene_t * 1e3:8.1f} ms")
    print(f"snapshot (file written)                                : {write_t * 1e3:8.1f} ms")
    print(
        f"meshcat server: send the commands + static_html()      : {server_t * 1e3:8.1f} ms"
        f"  ({server_t / write_t:.1f}x snapshot; server start-up {startup:.2f} s)"
    )
    print(f"server page identical to the recorder's: {same}")
    if not same:
        print("MISMATCH: the meshcat server's page differs from the recorder's")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
