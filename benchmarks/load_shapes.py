"""The optimal grip and the capacity for every call shape, not only Allegro's point contacts.

Each shape is timed against Clarabel solving the same SOCP (``tests/grip_oracle``), in one
interleaved loop, and its answers compared (held or not; efforts and capacities to
``LOADS_RTOL``): soft fingers and user stiffness on the Allegro grasp, a planar hand under
planar gravity, and the mimic-coupled Panda hand's two soft pads on a box. (Frictionless
fingertips hold no gravity load: it lies outside R(G), which prehensile certifies by a motion
and the oracle's SOCP, written for w in R(G), cannot tell; the oracle wrappers below decide
R(G) by least squares so that such a load is compared as not held.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import common
import numpy as np
from common import Row, check_verdicts, interleaved, need, speedup_target
from targets import LOADS_RTOL, _agree, _settings, allegro_setup

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec

GRASPS = common.ROOT / "examples" / "grasps"


def _allegro(model: str, stiffness: ph.Stiffness | None = None) -> ph.Grasp:
    hand, q, contacts = allegro_setup()
    torsion = 0.005 if model == "soft_finger" else 0.0
    contacts = [replace(c, model=model, torsional_friction=torsion) for c in contacts]
    return hand.grasp(q, contacts, stiffness=stiffness)


def _from_file(name: str) -> ph.Grasp:
    return build_grasp(load_spec(GRASPS / name))


#: The shapes, each a function building its grasp.
SHAPES: dict[str, Callable[[], ph.Grasp]] = {
    "Allegro, soft fingers": lambda: _allegro("soft_finger"),
    "Allegro, user stiffness": lambda: _allegro(
        "point_with_friction", ph.Stiffness(normal=3.0, tangential=1.0, joint=0.5)
    ),
    "planar three-finger hand": lambda: _from_file("planar_three_finger_disc.yaml"),
    "Panda hand (coupled), 2 soft pads": lambda: _from_file("panda_box.yaml"),
}


def _loads(g: ph.Grasp, count: int) -> np.ndarray:
    """``count`` gravity directions on a 0.2 kg object, centre of mass 1 cm off the origin."""
    offset = np.zeros(2 if g.is_planar else 3)
    offset[-1] = 0.01
    load = ph.Load(
        mass=0.2,
        center_of_mass=np.asarray(g.object_origin) + offset,
        gravity=ph.gravity_directions(count, planar=g.is_planar),
    )
    return load.wrenches(g)


#: A load w is in R(G) when ‖G G⁺ w − w‖ is below this times ‖w‖ (numpy's least squares).
RANGE_RTOL = 1e-9


def _in_range(g: ph.Grasp, w: np.ndarray) -> bool:
    """Whether the contacts can balance w at all (the oracle's SOCP assumes they can)."""
    x = np.linalg.lstsq(g.G, w, rcond=None)[0]
    return bool(np.linalg.norm(g.G @ x - w) <= RANGE_RTOL * np.linalg.norm(w))


def _clarabel_grip(g: ph.Grasp, w: np.ndarray, limits: np.ndarray) -> float:
    """Clarabel's least effort holding w; nan (not held) when w is outside R(G)."""
    from grip_oracle import grip

    return grip(g, w, limits).value if _in_range(g, w) else np.nan


def _clarabel_capacity(g: ph.Grasp, w: np.ndarray, limits: np.ndarray) -> float:
    """Clarabel's largest s holding s·w; 0 when w is outside R(G) (only s = 0 is balanced)."""
    from grip_oracle import capacity

    return capacity(g, w, limits).value if _in_range(g, w) else 0.0


def load_shape_rows(quick: bool = False) -> list[Row]:
    """Optimal grip (per load) and capacity (per call of all directions) for each shape.

    Also the capacity over 100 gravity directions of each shape, against its 20 ms target.
    """
    need("clarabel")
    count = 4 if quick else 20
    rows: list[Row] = []
    for name, make in SHAPES.items():
        g = make()
        limits = np.asarray(g.hand.effort_limits, dtype=float)
        W = _loads(g, count)
        timings, results = interleaved(
            {
                "ours": lambda g=g, W=W, lim=limits: [ph.optimal_grip(g, w, lim) for w in W],
                "clarabel": lambda g=g, W=W, lim=limits: [_clarabel_grip(g, w, lim) for w in W],
            },
            **_settings(quick),
        )
        if not all(r.check() for r in results["ours"]):
            raise common.VerdictMismatch(f"optimal grip, {name}: a certificate failed its check")
        compared = _agree(f"optimal grip, {name}", results["ours"], results["clarabel"], "Clarabel")
        held = sum(r.held for r in results["ours"])
        rows.append(
            speedup_target(
                Row("optimal grip", name, timings["ours"].median / count, "Clarabel direct",
                    timings["clarabel"].median / count, inputs=count, compared=compared,
                    note=f"{held}/{count} loads held")
            , 5)
        )  # fmt: skip
        load = ph.Load(wrench=W)
        t2, r2 = interleaved(
            {
                "ours": lambda g=g, load=load, lim=limits: ph.load_capacity(g, load, lim),
                "clarabel": lambda g=g, W=W, lim=limits: [_clarabel_capacity(g, w, lim) for w in W],
            },
            **(_settings(quick) | {"rounds": 3 if quick else 11}),
        )
        r, ref = r2["ours"], np.array(r2["clarabel"])
        if not r.check():
            raise common.VerdictMismatch(f"capacity, {name}: {r.check().message}")
        finite = np.isfinite(ref)
        bounded = [s != "unbounded" for s in r.statuses]
        compared = check_verdicts(f"capacity, {name}", bounded, list(finite), other="Clarabel")
        if not np.allclose(r.capacities[finite], ref[finite], rtol=LOADS_RTOL, atol=0):
            raise common.VerdictMismatch(f"capacity, {name}: differs from Clarabel")
        rows.append(
            speedup_target(
                Row("capacity", f"{name}, {count} gravity directions", t2["ours"].median,
                    "Clarabel, one SOCP per direction", t2["clarabel"].median, inputs=count,
                    compared=compared)
            , 5)
        )  # fmt: skip
        W100 = _loads(g, 100)
        load100 = ph.Load(wrench=W100)
        t3, r3 = interleaved(
            {"ours": lambda g=g, load=load100, lim=limits: ph.load_capacity(g, load, lim)},
            **(_settings(quick) | {"rounds": 3 if quick else 11}),
        )
        seconds, check = t3["ours"].median, r3["ours"].check()
        rows.append(  # a failed check is reported (open: a residual above the check's bound)
            Row("capacity", f"{name}, 100 gravity directions", seconds, inputs=100,
                target="< 20 ms", met=bool(seconds < 0.020 and check), relation="absolute",
                note="bounds certified on both sides" if check else check.message)
        )  # fmt: skip
    return rows
