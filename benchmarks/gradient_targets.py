"""The gradient of the quality index against one evaluation of the index itself.

``ph.quality_gradient`` (one minimisation of V̄, then the adjoint: one compiled call,
whatever the number of coordinates) against ``ph.quality_index`` on the same grasp, both in
one process, interleaved: the target is a gradient costing at most 3 index evaluations.
Two gradients per grasp: w.r.t. the contacts (object-centric), and w.r.t. the hand's
actuated DoF through ``ph.grasp_motion`` (Pinocchio's kinematic Hessians included in the
time). The answers are checked, untimed: the same index value, and the q-gradient against
central differences of the index of the grasp rebuilt at q ± h δ (contacts carried with
their links) to 1e-6 relative, or the benchmark fails. A last row times
``ph.quality_gradient_batch`` on Example 6's rotations against ``ph.sweep`` of their indices
(both warm-started from the previous grasp; the same index values, checked).
"""

from __future__ import annotations

from typing import Any

import common
import numpy as np
from common import Row, interleaved

import prehensile as ph

#: A gradient may cost at most this many quality-index evaluations.
TARGET_RATIO = 3.0
#: Central-difference step (rad or m) and agreement of the check (relative to ‖∇‖ ‖δ‖).
FD_STEP, FD_RTOL = 1e-6, 1e-6
#: The batch row: Example 6 at this many prism rotations θ in [30°, 90°] (quick: fewer).
BATCH, BATCH_QUICK = 20, 5


def _settings(quick: bool) -> dict[str, Any]:
    if quick:
        return {"rounds": 3, "budget": 0.05, "min_rounds": 2}
    return {"rounds": 61, "budget": 3.0}


def star_gripper_setup() -> tuple[ph.Hand, np.ndarray, list[ph.Contact]]:
    """Example 6 at θ = 60° through the star gripper's URDF (the README's grasp)."""
    hand = ph.load_hand("star_gripper")
    a = 1 / (2 * np.sqrt(3))
    tips = [(90, "finger_1_tip"), (210, "finger_2_tip"), (330, "finger_3_tip")]
    contacts = [
        ph.Contact(
            [a * np.cos(np.radians(t)), a * np.sin(np.radians(t)), 0.0],
            [-np.cos(np.radians(t)), -np.sin(np.radians(t)), 0.0],
            friction=1.0,
            link=link,
        )
        for t, link in tips
    ]
    return hand, np.array([0.8 - a]), contacts


def example6_batch(hand: ph.Hand, q: np.ndarray, count: int) -> list[ph.Grasp]:
    """Example 6 with the prism turned by θ in [30°, 90°] (the fingers at q), one layout."""
    a = 1 / (2 * np.sqrt(3))
    grasps = []
    for theta in np.linspace(30.0, 90.0, count):
        contacts = []
        for i, t in enumerate((90.0, 210.0, 330.0)):
            phi = np.radians(t + theta - 60.0)
            point = [a * np.cos(phi), a * np.sin(phi), 0.0]
            normal = [-np.cos(phi), -np.sin(phi), 0.0]
            contacts.append(ph.Contact(point, normal, friction=1.0, link=f"finger_{i + 1}_tip"))
        grasps.append(hand.grasp(q, contacts))
    return grasps


def check_q_gradient(hand: ph.Hand, q: np.ndarray, contacts: list, grad: Any, name: str) -> float:
    """|central difference − ∇·δ| / max(‖∇‖‖δ‖, 1/V̄) along a random δ; raises past FD_RTOL.

    (Example 6's closing is a scaling about the prism's axis: its d/dq vanishes, and is
    compared relative to the index itself.)
    """
    carry = ph.carry_contacts(hand, q, contacts)
    dz = np.random.default_rng(0).normal(size=hand.nq)

    def f(z: np.ndarray) -> float:
        g = hand.grasp(z, carry.at(z, check_limits=False), check_limits=False)
        return float(ph.quality_index(g).value)

    fd = (f(q + FD_STEP * dz) - f(q - FD_STEP * dz)) / (2 * FD_STEP)
    exact = float(grad.parameters @ dz)
    scale = float(np.linalg.norm(grad.parameters) * np.linalg.norm(dz))
    error = abs(fd - exact) / max(scale, abs(grad.value))
    if not error <= FD_RTOL:
        raise common.VerdictMismatch(f"gradients, {name}: central difference {fd} vs {exact}")
    return error


def gradient_rows(quick: bool = False) -> list[Row]:
    """The gradient's cost in index evaluations: Allegro (4 contacts) and the star gripper."""
    from targets import allegro_setup

    rows = []
    for name, (hand, q, contacts) in (
        ("Allegro, 4 contacts, 16 DoF", allegro_setup()),
        ("star gripper, Example 6", star_gripper_setup()),
    ):
        g = hand.grasp(q, contacts)
        timings, results = interleaved(
            {
                "index": lambda g=g: ph.quality_index(g),
                "contacts": lambda g=g: ph.quality_gradient(g),
                "q": lambda g=g: ph.quality_gradient(g, motion=ph.grasp_motion(g)),
            },
            **_settings(quick),
        )
        value = results["index"].value
        for key in ("contacts", "q"):
            if not (results[key].differentiable and results[key].value == value):
                raise common.VerdictMismatch(f"gradients, {name}: not the index's value")
        error = check_q_gradient(hand, q, contacts, results["q"], name)
        for key, what in (("contacts", "d/d(contacts)"), ("q", "d/dq, grasp_motion included")):
            row = Row(
                "gradients",
                f"{name}: {what}",
                timings[key].median,
                "one quality_index",
                timings["index"].median,
                inputs=1,
                compared=1,
                note=f"same index value; d/dq vs central differences: {error:.1e} relative",
                relation="floor",
            )
            row.target = f"<= {TARGET_RATIO:g}x floor"
            row.met = bool(row.overhead <= TARGET_RATIO)
            rows.append(row)
    rows.append(_batch_row(quick))
    return rows


def _batch_row(quick: bool) -> Row:
    """quality_gradient_batch of Example 6's rotations against the sweep of their indices.

    Both warm-start each grasp from the previous one's forces, so the index values agree
    exactly (checked).
    """
    hand, q, _ = star_gripper_setup()
    grasps = example6_batch(hand, q, BATCH_QUICK if quick else BATCH)
    timings, results = interleaved(
        {
            "sweep": lambda: ph.sweep(grasps),
            "batch": lambda: ph.quality_gradient_batch(grasps),
        },
        **_settings(quick),
    )
    values = [r.value for r in results["sweep"]]
    batch = results["batch"]
    if not (bool(batch.differentiable.all()) and batch.values.tolist() == values):
        raise common.VerdictMismatch("gradients, batch: not the sweep's index values")
    row = Row(
        "gradients",
        f"Example 6, {len(grasps)} rotations: quality_gradient_batch, d/d(contacts)",
        timings["batch"].median,
        "sweep of the indices",
        timings["sweep"].median,
        inputs=len(grasps),
        compared=len(grasps),
        note="warm-started alike; the same index values",
        relation="floor",
    )
    row.target = f"<= {TARGET_RATIO:g}x floor"
    row.met = bool(row.overhead <= TARGET_RATIO)
    return row
