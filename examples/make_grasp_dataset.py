"""A synthetic grasp dataset: hands closing on objects of random size and pose, as JSONL.

Problem. A learning pipeline needs many labelled grasps (hand, configuration, object,
contacts). Make them: each bundled hand closes on objects of random size and pose, and every
closing is written as a grasp file, one JSON line each, at several friction coefficients (μ
is rarely known: labelling each grasp over a range of μ is what a dataset wants), ready for
``prehensile batch grasps.jsonl --out results/``.

Strategy. ``Hand.close`` drives each DoF until the hand touches the object (coal distances);
the contacts it finds (points with friction; a pad flat on a face gives the patch's corners)
are written with their links, positions and normals, the object in the grasp-file schema,
the lines in a random order (any run of lines mixes the hands).
Objects are placed so that the jaws of a coupled DoF touch together: centrally symmetric
objects centred between the parallel jaw's pads and the Panda hand's fingers, a prism with
the star gripper's three-fold symmetry at its centre, a cylinder anywhere between the
underactuated gripper's independent fingers.

- ``parallel_jaw``: a box (random edges, yaw), a sphere or a cylinder, centred on x = 0;
- ``panda_hand``: a box (random edges, yaw) between the fingers;
- ``star_gripper``: an equilateral prism (random side, random turn about z), centred;
- ``underactuated_gripper``: a cylinder (random radius, position) between the fingers.

Cross checks (the script exits non-zero if one fails):
- the parallel jaw stops where its pads meet the object's support along x, q = 0.1 − h(e_x)
  with h(e_x) = Σ_j |R_xj| s_j / 2 for a box, r for a sphere or a z cylinder (closed form);
- every contact lies on its object's surface (a box's faces, a sphere, a cylinder's side or
  cap, a prism's faces: closed forms) to the closing's tolerance, with its normal into it;
- every line reads back as a valid grasp file (``parse_spec``).

Run: ``python examples/make_grasp_dataset.py [OUT.jsonl] [--count N] [--frictions K]
[--seed S] [--hands a,b]`` (default: 1,000 lines in the temp folder).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import nnls

import prehensile as ph
from prehensile.outputs.grasp_file import parse_spec

HANDS = ("parallel_jaw", "panda_hand", "star_gripper", "underactuated_gripper")
#: μ drawn log-uniformly in this range for each line.
FRICTION_RANGE = (0.1, 1.5)
#: The parallel jaw's pads start 0.1 m from its centre (the URDF's joint origins).
JAW_OPEN = 0.1
#: A contact's normal agrees with the surface's to this (closed forms vs coal's patch).
NORMAL_TOL = 1e-6
#: A point is on a face when its distance to the face's plane is within this of the largest (m).
ON_SURFACE = 1e-9

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    if not ok:
        print(f"  [MISMATCH] {what}")
        failures.append(what)


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_object(hand: str, rng: np.random.Generator) -> tuple[ph.GraspObject, dict[str, Any]]:
    """An object for ``hand`` and its grasp-file entry."""
    yaw = float(rng.uniform(-0.4, 0.4))
    if hand == "parallel_jaw":
        kind = rng.choice(["box", "sphere", "cylinder"])
        position = [0.0, float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-0.01, 0.01))]
        if kind == "box":
            size = [float(rng.uniform(0.02, 0.1)), float(rng.uniform(0.02, 0.05)), 0.03]
            box = ph.Box(size, position=position, rotation=rot_z(yaw))
            return box, {"shape": "box", "size": size, "position": position, "rpy": [0, 0, yaw]}
        radius = float(rng.uniform(0.012, 0.05))
        if kind == "sphere":
            return ph.Sphere(radius, position=position), {
                "shape": "sphere",
                "radius": radius,
                "position": position,
            }
        entry = {"shape": "cylinder", "radius": radius, "length": 0.03, "position": position}
        return ph.Cylinder(radius, 0.03, position=position), entry
    if hand == "panda_hand":
        size = [float(rng.uniform(0.01, 0.03)), float(rng.uniform(0.01, 0.06)), 0.02]
        position = [0.0, 0.0, float(rng.uniform(0.1, 0.11))]
        box = ph.Box(size, position=position, rotation=rot_z(yaw))
        return box, {"shape": "box", "size": size, "position": position, "rpy": [0, 0, yaw]}
    if hand == "star_gripper":
        side, turn = float(rng.uniform(0.5, 1.2)), float(rng.uniform(0, 2 * math.pi / 3))
        radius = side / math.sqrt(3)
        corners = [turn + a for a in (-math.pi / 2, math.pi / 6, 5 * math.pi / 6)]
        vertices = [
            [radius * math.cos(a), radius * math.sin(a), z] for a in corners for z in (-0.04, 0.04)
        ]
        return ph.ConvexHull(vertices), {"shape": "convex_hull", "vertices": vertices}
    radius = float(rng.uniform(0.015, 0.035))
    position = [float(rng.uniform(-0.005, 0.005)), float(rng.uniform(0.09, 0.11)), 0.0]
    entry = {"shape": "cylinder", "radius": radius, "length": 0.03, "position": position}
    return ph.Cylinder(radius, 0.03, position=position), entry


def surface_gap(entry: dict[str, Any], p: np.ndarray, n: np.ndarray) -> tuple[float, float]:
    """Distance of p to the object's surface, and how far n is from an inward normal there.

    Closed forms in the object's frame: the outward normals u_f of the faces (or the curved
    side) through p; on an edge or a corner, where a patch's vertices sit, any inward normal
    −Σ a_f u_f with a_f ≥ 0 fits, and the misfit is the residual of that cone (NNLS).
    """
    centre = np.array(entry.get("position", [0.0, 0.0, 0.0]))
    yaw = float(entry.get("rpy", [0, 0, 0])[2])
    local = rot_z(yaw).T @ (p - centre)
    n_local = rot_z(yaw).T @ n
    shape = entry["shape"]
    faces: list[tuple[np.ndarray, float]] = []  # (outward unit normal, signed distance)
    if shape == "sphere":
        r = float(entry["radius"])
        faces.append((local / np.linalg.norm(local), float(np.linalg.norm(local) - r)))
    elif shape == "box":
        half = np.array(entry["size"]) / 2
        faces += [(s * np.eye(3)[j], s * local[j] - half[j]) for j in range(3) for s in (1, -1)]
    elif shape == "cylinder":
        r, h = float(entry["radius"]), float(entry["length"]) / 2
        radial = float(np.linalg.norm(local[:2]))
        faces.append((np.array([local[0], local[1], 0.0]) / radial, radial - r))
        faces += [(np.array([0.0, 0.0, s]), s * local[2] - h) for s in (1, -1)]
    else:  # the star gripper's prism: three sides and two caps
        vertices = np.array(entry["vertices"])
        top = float(vertices[:, 2].max())
        ring = vertices[vertices[:, 2] == top][:, :2]
        for i in range(3):
            a, b = ring[i], ring[(i + 1) % 3]
            u = np.array([b[1] - a[1], a[0] - b[0]])
            u = u / np.linalg.norm(u) * (1 if u @ a > 0 else -1)
            faces.append((np.array([u[0], u[1], 0.0]), float(u[:2] @ local[:2] - u @ a)))
        faces += [(np.array([0.0, 0.0, s]), s * local[2] - top) for s in (1, -1)]
    gap = max(d for _, d in faces)
    active = np.array([u for u, d in faces if abs(d - gap) <= ON_SURFACE]).T
    _, misfit = nnls(active, -n_local)
    return abs(gap), float(misfit)


def closings(hand_name: str, count: int, rng: np.random.Generator, stats: dict[str, int]) -> list:
    """``count`` closings of the hand on random objects: (q, contacts, object entry)."""
    hand = ph.load_hand(hand_name)
    q_open = hand.upper.copy() if hand_name == "panda_hand" else np.zeros(hand.nq)
    out = []
    while len(out) < count:
        obj, entry = random_object(hand_name, rng)
        try:
            closed = hand.close(q_open, obj)
        except ph.PenetrationError:  # the object meets the palm before the fingers move
            stats["redrawn"] = stats.get("redrawn", 0) + 1
            continue
        contacts = closed.contacts.contacts
        if len(closed.touched) < 2:  # the coupled jaws met no object together: draw again
            stats["redrawn"] = stats.get("redrawn", 0) + 1
            continue
        for c in contacts:
            gap, misfit = surface_gap(entry, c.position, c.normal)
            expect(
                gap <= 2 * closed.tolerance and misfit <= NORMAL_TOL,
                f"{hand_name}: {c.label} off the {entry['shape']} by {gap:.2e} m, normal "
                f"misfit {misfit:.1e}",
            )
        if hand_name == "parallel_jaw":
            R = rot_z(float(entry.get("rpy", [0, 0, 0])[2]))
            h = (
                float(np.abs(R[0]) @ np.array(entry["size"])) / 2
                if entry["shape"] == "box"
                else float(entry["radius"])
            )
            expect(
                abs(closed.q[0] - (JAW_OPEN - h)) <= 2 * closed.tolerance,
                f"parallel_jaw stops at q = {closed.q[0]:.6f}, expected 0.1 − h = "
                f"{JAW_OPEN - h:.6f}",
            )
        out.append((closed.q, contacts, entry))
    return out


def grasp_line(
    hand: str, q: np.ndarray, contacts: Any, entry: dict[str, Any], mu: float, name: str
) -> dict[str, Any]:
    """One grasp file (the grasp-file schema) as a mapping."""
    return {
        "name": name,
        "hand": hand,
        "q": [float(x) for x in q],
        "friction": mu,
        "object": entry,
        "contacts": [
            {"link": c.link, "position": c.position.tolist(), "normal": c.normal.tolist()}
            for c in contacts
        ],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default = Path(tempfile.gettempdir()) / "grasps.jsonl"
    parser.add_argument("out", nargs="?", type=Path, default=default, help="JSONL file")
    parser.add_argument("--count", type=int, default=1000, help="lines to write")
    parser.add_argument("--frictions", type=int, default=5, help="μ values per closing")
    parser.add_argument("--seed", type=int, default=20261218)
    parser.add_argument("--hands", default=",".join(HANDS), help="comma-separated hands")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    hands = [h for h in args.hands.split(",") if h]
    n_closings = -(-args.count // args.frictions)
    per_hand = [n_closings // len(hands) + (i < n_closings % len(hands)) for i in range(len(hands))]
    stats: dict[str, int] = {}
    lines = []
    for hand, n in zip(hands, per_hand):
        for k, (q, contacts, entry) in enumerate(closings(hand, n, rng, stats)):
            low, high = np.log(FRICTION_RANGE[0]), np.log(FRICTION_RANGE[1])
            for mu in np.exp(rng.uniform(low, high, args.frictions)):
                lines.append(grasp_line(hand, q, contacts, entry, float(mu), f"{hand}-{k}"))
        print(f"{hand}: {n} closings, {n * args.frictions} lines")
    lines = [lines[i] for i in rng.permutation(len(lines))[: args.count]]  # hands mixed
    for i, line in enumerate(lines):
        try:
            parse_spec(line)
        except ph.SpecError as exc:
            expect(False, f"line {i + 1} is not a grasp file: {exc}")
    text = "".join(json.dumps(line) + "\n" for line in lines)
    args.out.write_text(text)
    print(f"wrote {len(lines)} grasps to {args.out} ({stats.get('redrawn', 0)} objects redrawn)")
    if failures:
        print(f"{len(failures)} checks failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
