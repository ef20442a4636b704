"""The gradient of the quality index against one evaluation of the index itself.

``ph.quality_gradient`` (one minimisation of V̄, then the adjoint: a few small solves,
whatever the number of coordinates) against ``ph.quality_index`` on the same grasp, both in
one process, interleaved: the target is a gradient costing at most 3 index evaluations.
Two gradients per grasp: w.r.t. the contacts (object-centric), and w.r.t. the hand's
actuated DoF through ``ph.grasp_motion`` (Pinocchio's kinematic Hessians included in the
time). The answers are checked, untimed: the same index value, and the q-gradient against
central differences of the index of the grasp rebuilt at q ± h δ (contacts carried with
their links) to 1e-6 relative, or the benchmark fails.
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
    return rows
