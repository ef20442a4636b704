"""An Allegro hand grasp, analysed and written as one standalone HTML snapshot.

Problem. The Allegro right hand (16 DoF, example-robot-data URDF with STL meshes) closes on
a sphere of radius 4.5 cm held in front of its palm. Which fingers touch, is the grasp
force closure, which motions does the frictionless reading leave free, and what does it
all look like?

Strategy. ``close_hand`` closes the fingers from an open pose (thumb turned towards the
palm) until each touches the sphere; the contacts it finds (μ = 0.8) make the grasp. Force
closure by Algorithm 2 (certificate: the contact forces p = E y), form closure and the
free-motion cone by Section 2 (Algorithm 1). ``snapshot`` draws hand, sphere, contacts,
friction cones of half-angle atan 0.8 ≈ 38.7°, certificate forces and free motions into one
HTML file with meshcat's viewer inlined.

Cross checks (the script exits non-zero if one fails):
- all four fingers touch, every contact on the sphere (|c − o| = r to the detection
  tolerance) with its normal pointing to the centre;
- the force-closure certificate checks from E, G and the contacts alone;
- the file is one page under 5 MB with no http(s) URL but XML namespace names; the cones
  drawn have half-angle atan μ.

Run: ``python examples/snapshot_allegro.py [OUT.html]`` (default: in the temp folder), then
open OUT.html in a browser (offline is fine).
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import prehensile as ph
from prehensile.outputs.snapshot import grasp_scene

MU = 0.8
RADIUS = 0.045
CENTRE = (0.11, 0.0, 0.0)  # in front of the palm (the hand's fingers point along +z)
THUMB_OPEN = 1.0  # joint_12.0: the thumb turned towards the palm
MAX_BYTES = 5_000_000

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def main() -> int:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.gettempdir()) / "allegro.html"
    hand = ph.load_hand("allegro_right")
    ball = ph.Sphere(RADIUS, position=CENTRE)
    q_open = np.clip(np.zeros(hand.nq), hand.lower, hand.upper)
    q_open[hand.joint_names.index("joint_12.0")] = THUMB_OPEN
    closed = ph.close_hand(hand, q_open, ball, friction=MU)
    print(f"closed at q = {np.round(closed.q, 4).tolist()}")
    print(f"fingers touching: {', '.join(closed.touched)}")
    expect(len(closed.touched) == 4, "all four fingers touch the sphere")
    contacts = closed.contacts.contacts
    for c in contacts:
        gap = abs(np.linalg.norm(c.position - ball.position) - RADIUS)
        inward = (ball.position - c.position) / np.linalg.norm(ball.position - c.position)
        expect(
            gap <= closed.tolerance and np.allclose(c.normal, inward, atol=1e-6),
            f"{c.label}: on the sphere (gap {gap:.1e} m), normal to the centre",
        )

    grasp = hand.grasp(closed.q, contacts, object_origin=ball.position, obj=ball)
    fc = ph.force_closure(grasp)
    cone = ph.free_motion_cone(grasp)
    print(
        f"\nforce closure: {fc.is_force_closure} ({fc.status}); margins σ_f = "
        f"{np.round(fc.friction_margins, 4).tolist()}"
    )
    expect(bool(fc.check()), "the force-closure certificate checks without the solver")
    print(f"free-motion cone: {cone.rays.shape[1]} rays, lineality {cone.h}")

    t0 = time.perf_counter()
    ph.snapshot(grasp, out, force_closure=fc, free_motion=cone)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    ph.snapshot(grasp, out, force_closure=fc, free_motion=cone)
    again = time.perf_counter() - t0
    size = out.stat().st_size
    print(
        f"\nwrote {out}: {size / 1e6:.2f} MB in {first:.3f} s (first call, with meshcat's "
        f"import and the meshes), {again:.3f} s again"
    )
    expect(size < MAX_BYTES, "one file under 5 MB")
    page = out.read_text(encoding="utf-8")
    urls = set(re.findall(r"https?://[^\s\"'<>)]*", page)) - {"http://www.w3.org/1999/xhtml"}
    expect(not urls, f"no URL a browser would fetch (found {sorted(urls)})")
    scene = grasp_scene(grasp, force_closure=fc, free_motion=cone)
    half_angles = [math.atan2(g["radiusTop"], g["height"]) for g in _cones(scene)]
    expect(
        len(half_angles) == 4 and np.allclose(half_angles, math.atan(MU)),
        f"four cones of half-angle atan {MU} = {math.degrees(math.atan(MU)):.2f}°",
    )
    print(
        "\nAllegro snapshot written and checked."
        if not failures
        else f"\n{len(failures)} mismatch(es)."
    )
    return 1 if failures else 0


def _cones(scene: object) -> list[dict[str, float]]:
    import umsgpack

    found = []
    for blob in scene.recorder.commands():  # type: ignore[attr-defined]
        cmd = umsgpack.unpackb(blob)
        if cmd["type"] == "set_object" and cmd["path"].endswith("/cone"):
            found.append(cmd["object"]["geometries"][0])
    return found


if __name__ == "__main__":
    sys.exit(main())
