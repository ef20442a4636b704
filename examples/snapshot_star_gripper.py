"""Example 6 of Bicchi (1995) at θ = 60°, the optimal grasp, as a standalone HTML snapshot.

Problem. The star gripper (three prismatic fingers at 120°, one actuated DoF through URDF
mimics) is turned by θ = 60° about the centre of a triangular prism of unit side. The paper
places the contacts at c_1 = a(−sin θ, cos θ, 0), c_2 = −a(cos(30°+θ), sin(30°+θ), 0),
c_3 = a(cos(30°−θ), −sin(30°−θ), 0), a = 1/(2√3 sin(30°+θ)), with normals n_1 = (√3/2, −1/2,
0), n_2 = (0, 1, 0), n_3 = (−√3/2, −1/2, 0) and 45° friction cones (μ = 1); at θ = 60° the
fingers meet the middles of the faces, a = 1/(2√3), and the grasp is the best of Fig. 9.

Strategy. Load the bundled ``star_gripper`` URDF with its base turned by θ, close it to
q = 0.8 − a (the fingertips start 0.8 m from the centre), place the paper's contacts, and
take the prism as a convex hull. Force closure by Algorithm 2, the free-motion cone of the
frictionless reading by Algorithm 1, and ``snapshot`` to draw it all in one HTML file.

Cross checks (the script exits non-zero if one fails):
- each contact is the middle of its face (the mean of the face's two corners) and sits on
  its fingertip (the tip link's origin, by Pinocchio's kinematics);
- force closure (the paper: 15° < θ < 105°), with a certificate that checks on its own;
- the frictionless normals all pass through the centre and positively span the plane, so
  the free motions are exactly a lineality space of dimension 4 (translation along z and
  the three rotations about the centre) and no ray;
- the snapshot's cones have half-angle 45°, all contacts are drawn inside their cones.

Run: ``python examples/snapshot_star_gripper.py [OUT.html]`` (default: in the temp folder).
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import umsgpack

import prehensile as ph
from prehensile.outputs.snapshot import COLOURS, grasp_scene

THETA = 60.0
MU = 1.0
OPEN_RADIUS = 0.8
HEIGHT = 0.14  # the prism's length along z (the fingers are 0.1 thick)
S3 = math.sqrt(3.0)

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def example6(theta_deg: float) -> tuple[ph.Grasp, np.ndarray]:
    """The grasp through the URDF, and the prism's three corners in the plane."""
    th = math.radians(theta_deg)
    a = 1.0 / (2.0 * S3 * math.sin(math.radians(30.0) + th))
    base = np.eye(4)
    base[:2, :2] = [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
    hand = ph.load_hand("star_gripper", base=base)
    p30, m30 = math.radians(30.0) + th, math.radians(30.0) - th
    points = a * np.array(
        [
            [-math.sin(th), math.cos(th), 0.0],
            [-math.cos(p30), -math.sin(p30), 0.0],
            [math.cos(m30), -math.sin(m30), 0.0],
        ]
    )
    normals = np.array([[S3 / 2, -0.5, 0.0], [0.0, 1.0, 0.0], [-S3 / 2, -0.5, 0.0]])
    contacts = [
        ph.Contact(p, n, friction=MU, link=f"finger_{i + 1}_tip", name=f"c{i + 1}")
        for i, (p, n) in enumerate(zip(points, normals))
    ]
    # Corners at 1/√3 from the centre, opposite the faces (whose outward normals are −n_i).
    corners = np.array([[math.cos(t), math.sin(t)] for t in np.radians([90, 210, 330])]) / S3
    prism = ph.ConvexHull([[x, y, z] for x, y in corners for z in (-HEIGHT / 2, HEIGHT / 2)])
    return hand.grasp([OPEN_RADIUS - a], contacts, obj=prism), corners


def main() -> int:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.gettempdir()) / "example6.html"
    grasp, corners = example6(THETA)
    hand = grasp.hand
    tips = hand.link_placements(grasp.q, hand.fingertips)
    for c in grasp.contacts:
        # The face a contact pushes on is the one whose outward normal is −n.
        face = [k for k in range(3) if abs((corners[k] - corners[k - 1]) @ c.normal[:2]) < 1e-12]
        k = face[0]
        middle = 0.5 * (corners[k] + corners[k - 1])
        expect(
            np.allclose(c.position[:2], middle, atol=1e-12),
            f"{c.label} = {np.round(c.position, 6).tolist()} is the middle of its face",
        )
        expect(
            np.allclose(tips[c.link][:3, 3], c.position, atol=1e-12),
            f"{c.label} sits on {c.link} (Pinocchio's kinematics at q = {grasp.q[0]:.6f})",
        )

    fc = ph.force_closure(grasp)
    print(
        f"\nforce closure: {fc.is_force_closure} ({fc.status}), σ_f = "
        f"{np.round(fc.friction_margins, 4).tolist()}"
    )
    expect(fc.is_force_closure, "force closure at θ = 60° (the paper: 15° < θ < 105°)")
    expect(bool(fc.check()), "the certificate checks without the solver")
    cone = ph.free_motion_cone(grasp)
    print(f"free-motion cone: {cone.rays.shape[1]} rays, lineality {cone.h}")
    expect(cone.h == 4 and cone.rays.shape[1] == 0, "free motions: lineality 4, no ray")

    ph.snapshot(grasp, out, force_closure=fc, free_motion=cone, title="Example 6, θ = 60°")
    print(f"\nwrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    scene = grasp_scene(grasp, force_closure=fc, free_motion=cone)
    drawn = {}
    for blob in scene.recorder.commands():
        cmd = umsgpack.unpackb(blob)
        if cmd["type"] == "set_object":
            drawn[cmd["path"]] = cmd["object"]
    for i in range(3):
        g = drawn[f"/meshcat/contacts/{i}/cone"]["geometries"][0]
        angle = math.degrees(math.atan2(g["radiusTop"], g["height"]))
        colour = drawn[f"/meshcat/contacts/{i}/point"]["materials"][0]["color"]
        expect(
            abs(angle - 45.0) < 1e-9 and colour == COLOURS["inside"],
            f"c{i + 1}: cone of half-angle {angle:.6f}°, drawn inside its cone",
        )
    print(
        "\nExample 6 snapshot written and checked."
        if not failures
        else f"\n{len(failures)} mismatch(es)."
    )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
