"""The ``load`` block of the readable report of ``prehensile analyse``: :func:`load_block`.

Held or not (and why not), the capacity in N and N·m (and the worst of the gravity
directions), the joint nearest its effort limit, the DoF without one, the principal
stiffnesses and the object's displacement under the load.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model.contact import Contact
from ..quality.capacity_result import CapacityResult
from .load_analysis import LoadReport

#: Report labels are padded to this width, as the rest of the report's.
LABEL = 12
_CAPACITY_TEXT = {
    "unbounded": "unbounded: every multiple of the load is held (no effort limit stops it)",
    "zero_load_not_held": "0: the hand cannot press f_min at every contact within its limits",
    "outside_range": "0: the load works along a motion the contacts cannot resist",
    "marginal": "on the boundary (margin 0)",
    "undecided": "undecided: no certificate either way",
}


def load_block(report: LoadReport, contacts: Sequence[Contact], hand: Any = None) -> str:
    """The report's lines on the load (each ends with a newline).

    Args:
        report: The analysis's :class:`~prehensile.outputs.load_analysis.LoadReport`.
        contacts: The grasp's contacts (their labels name the grip's forces).
        hand: The grasp's hand, if any (its joint types give the torques' units).
    """
    out = io.StringIO()

    def line(label: str, text: str) -> None:
        out.write(f"{label:{LABEL}s}{text}\n")

    load, grip = report.load, report.grip
    k = report.wrench.size // 2
    wrench = f"wrench [{_numbers(report.wrench[:k])} | {_numbers(report.wrench[k:])}] N, N·m"
    if load.mass is not None:
        where = "" if load.center_of_mass is None else f" at [{_numbers(load.center_of_mass)}] m"
        g = "default gravity" if load.gravity is None else f"g [{_numbers(load.gravity[0])}] m/s²"
        line("load", f"{load.mass:.4g} kg{where}, {g}: {wrench}")
    else:
        line("load", wrench)
    certified = grip.check()
    proof = "certificate checked" if certified else f"certificate FAILED: {certified.message}"
    if report.held:
        line("", f"HELD by the least-torque grip ({proof}); its forces p = p_w + E y (N):")
        for i, (c, p) in enumerate(zip(contacts, grip.contact_forces, strict=True)):
            out.write(f"  [{i}] {c.label:28s} [{', '.join(f'{x:+.4g}' for x in p + 0.0)}]\n")
    else:
        line("", f"NOT HELD ({grip.status}; {proof})")
        if grip.reason:
            line("", grip.reason)
    line("capacity", _capacity(report.capacity, 0, "this load"))
    if report.orientations is not None and report.gravity is not None:
        cap = report.orientations
        j = cap.worst_direction
        line("", f"worst of {len(cap.statuses)} gravity directions: [{j}] g = "
             f"[{_numbers(report.gravity[j])}] m/s², {_capacity(cap, j, 'the load')}")  # fmt: skip
    top = report.largest_torque
    if top is not None:
        name, tau, fraction = top
        limit = report.effort_limits[report.dof_names.index(name)]
        unit = _torque_unit(hand, name)
        line("torques", f"largest {100 * fraction:.3g}% of its limit: {name}, τ = {tau:+.4g} "
             f"of {limit:.4g} {unit}")  # fmt: skip
    elif report.held and report.dof_names:
        line("torques", "no DoF has an effort limit: none is near one")
    if report.missing_effort_limits:
        names = _names(report.missing_effort_limits)
        line("" if top is not None or report.held else "torques",
             f"no effort limit (unbounded): {names}")  # fmt: skip
    st = report.stiffness
    line("stiffness", f"translation {_numbers(st.translational)} N/m; rotation "
         f"{_numbers(st.rotational)} N·m/rad (K_o = G K Gᵀ, principal)")  # fmt: skip
    delta = report.displacement
    line("", f"displacement under the load: {float(np.linalg.norm(delta[:k])):.3g} m, "
         f"{float(np.linalg.norm(delta[k:])):.3g} rad (with the grasp's stiffness K)")  # fmt: skip
    return out.getvalue()


def _capacity(cap: CapacityResult, j: int, what: str) -> str:
    """Direction j's capacity: s* times the load, in N and N·m."""
    status = cap.statuses[j]
    if status != "bounded":
        return _CAPACITY_TEXT.get(status, status)
    force, moment = float(cap.force_capacity[j]), float(cap.moment_capacity[j])
    return f"{float(cap.capacities[j]):.4g} × {what} ({force:.4g} N, {moment:.4g} N·m)"


def _torque_unit(hand: Any, name: str) -> str:
    """N·m for a revolute joint, N for a prismatic one (a DoF that is no joint: both)."""
    model = getattr(hand, "model", None)
    if model is not None and model.existJointName(name):
        kind = model.joints[model.getJointId(name)].shortname()
        if kind.startswith("JointModelP"):
            return "N"
        if kind.startswith("JointModelR"):
            return "N·m"
    return "N·m or N"


def _numbers(values: Sequence[float] | np.ndarray) -> str:
    """Numbers for a line (−0 printed as 0)."""
    arr = np.asarray(values, dtype=float).reshape(-1) + 0.0
    return ", ".join(f"{float(x):.4g}" for x in arr)


def _names(names: Sequence[str], most: int = 8) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")
