"""Refining an Allegro grasp of a ball: a better quality index, contacts kept on the surface.

Problem. The Allegro right hand holds a ball of radius 4.3 cm with its four fingertips
(``examples/grasps/allegro_sphere.yaml``: q found by closing the hand onto the ball). Can
the fingers be moved so that the grasp's quality index 1/V̄ (Section 4) grows, while every
fingertip stays on the ball, the joints within their limits and no link inside the ball?

Strategy. ``ph.refine_grasp`` climbs 1/V̄ in q: the gradient along contacts that roll and
slide on the ball (their first-order motion from the hand's Jacobians and the ball's
curvature), projected so that each contact keeps touching, then a backtracking line search
whose trials are re-closed onto the ball (``close_hand``: coal's signed distances) and
accepted only when they improve. The snapshots show the grasp before and after.

Cross checks (the script exits non-zero if one fails):
- the index grows, and every accepted iterate is better than the one before;
- the final grasp's certificate checks (the index's own, the contacts re-measured);
- measured here again, with coal and Pinocchio directly: each contact point within 1e-4 m
  of the ball's surface, each fingertip geometry within 1e-4 m of the ball and none of the
  hand's geometry inside it, q within the URDF's limits;
- the final index equals the index of the grasp rebuilt from the contacts found at the
  final q.

Run: ``python examples/refine_allegro.py [--out DIR]`` (DIR gets ``before.html`` and
``after.html``; nothing is written without it).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import yaml

import prehensile as ph

GRASP_FILE = Path(__file__).parent / "grasps" / "allegro_sphere.yaml"
SURFACE_TOL = 1e-4  # m: contacts within this of the ball's surface
PENETRATION_TOL = 1e-9  # m: coal's resolution of a touching distance

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, help="folder for before.html and after.html")
    args = parser.parse_args()

    spec = yaml.safe_load(GRASP_FILE.read_text())
    hand = ph.load_hand(spec["hand"])
    q0 = np.array([spec["q"][name] for name in hand.joint_names])
    ball = ph.Sphere(spec["object"]["radius"], position=spec["object"]["position"])
    mu = spec["friction"]

    t0 = time.perf_counter()
    r = ph.refine_grasp(hand, q0, ball, friction=mu)
    elapsed = time.perf_counter() - t0
    print(
        f"1/V̄ {r.initial_value:.6g} -> {r.value:.6g} ({r.value / r.initial_value - 1:+.1%}) in "
        f"{r.iterations} steps, {r.evaluations} evaluations, {elapsed:.2f} s; stopped: {r.reason}"
    )
    print(f"q moved by {np.round(r.q - q0, 4).tolist()}")
    values = [it.value for it in r.path]
    expect(r.value > r.initial_value, "the quality index grows")
    expect(all(b > a for a, b in itertools.pairwise(values)), "every iterate improves on the last")
    check = r.check()
    print(f"  certificate: {check.message}")
    expect(bool(check), "the final grasp's certificate checks")

    # Measured again without the refiner: coal distances on Pinocchio's placements.
    gmodel = hand.collision_model
    gdata = gmodel.createData()
    pin.framesForwardKinematics(hand.model, hand.data, hand.q_full(r.q))
    pin.updateGeometryPlacements(hand.model, hand.data, gmodel, gdata)
    ball_geometry = coal.Sphere(ball.radius)
    ball_pose = coal.Transform3s(np.eye(3), ball.position)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    distance = {}
    for i, g in enumerate(gmodel.geometryObjects):
        result = coal.DistanceResult()
        distance[g.name] = coal.distance(
            ball_geometry, ball_pose, g.geometry, gdata.oMg[i], request, result
        )
    for d in r.contacts:
        on_surface = abs(np.linalg.norm(d.point - ball.position) - ball.radius)
        expect(
            on_surface <= SURFACE_TOL and -PENETRATION_TOL <= distance[d.geometry] <= SURFACE_TOL,
            f"{d.link}: point {on_surface:.1e} m from the surface, geometry at "
            f"{distance[d.geometry]:.1e} m",
        )
    expect(min(distance.values()) >= -PENETRATION_TOL, "no hand geometry inside the ball")
    model = hand.model
    expect(
        bool(np.all(model.lowerPositionLimit <= hand.q_full(r.q) + 1e-12))
        and bool(np.all(hand.q_full(r.q) <= model.upperPositionLimit + 1e-12)),
        "q within the URDF's joint limits",
    )
    found = ph.find_contacts(hand, r.q, ball, friction=mu)
    rebuilt = ph.quality_index(hand.grasp(r.q, found.contacts, object_origin=ball.position))
    expect(
        abs(rebuilt.value - r.value) <= 1e-9 * r.value,
        f"the index of the grasp rebuilt at the final q: {rebuilt.value:.9g}",
    )

    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        before = hand.grasp(q0, r.path[0].contacts.contacts, object_origin=ball.position, obj=ball)
        ph.snapshot(before, args.out / "before.html")
        ph.snapshot(r.grasp, args.out / "after.html")
        print(f"wrote {args.out / 'before.html'} and {args.out / 'after.html'}")

    print("\nrefined and checked." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
