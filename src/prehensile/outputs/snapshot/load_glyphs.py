"""The load in a snapshot: its arrow, the contact forces under it, the joints' torque fractions.

Drawn from a :class:`~prehensile.outputs.load_analysis.LoadReport` (``report.load`` of
:func:`~prehensile.analyse` given a load), under ``/meshcat/load``:

* ``load/weight``: the load's force f, an arrow from the centre of mass for a mass; for a
  wrench (f, m) about the object origin o, from the point of its line of action nearest o,
  o + f × m / ‖f‖²; the moment about that line (a wrench's pitch, or a pure moment), a
  double-headed axis at that point;
* ``load/forces/<i>``: the optimal grip's contact forces under the load (when it is held),
  arrows from the contact points, in their own colour: they are not the force-closure
  certificate's;

the load's force and the grip's forces on one scale (the largest of them
:data:`~prehensile.outputs.snapshot.drawing.FORCE_LENGTH` grasp radii long), so that the
arrows balance as the forces do. The legend's lines (:func:`load_legend`) say whether the load
is held, its capacity, and each joint's ``|τ|`` as a fraction of its effort limit, as a bar.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ...model.contact import Contact
from .drawing import COLOURS, FORCE_LENGTH, force_vector
from .recorder import MeshcatScene
from .views import point3

#: The moment of a wrench load is drawn when it exceeds this fraction of ‖f‖ times the
#: grasp's radius (below it, the line of action alone says it all).
MOMENT_RTOL = 1e-9
#: Length of a moment's axis, in grasp radii.
MOMENT_LENGTH = 0.6
#: Shaft radius of the load's arrow and of the grip's force arrows, in grasp radii.
LOAD_SHAFT = 0.03
GRIP_SHAFT = 0.02


def draw_load(
    s: MeshcatScene, contacts: Sequence[Contact], origin: Any, report: Any, radius: float
) -> None:
    """Draw the load's arrow (and moment) and the grip's contact forces under it.

    Args:
        s: The scene.
        contacts: The grasp's contacts.
        origin: The grasp's object origin (the wrenches' reference point).
        report: The :class:`~prehensile.outputs.load_analysis.LoadReport`.
        radius: The grasp's radius (m).

    Raises:
        InvalidInputError: for a load report whose grip has other contacts than the grasp.
    """
    d = int(report.wrench.size)
    k = 3 if d == 6 else 2
    force = point3(report.wrench[:k])
    moment = np.asarray(report.wrench[k:], dtype=float)
    moment3 = moment if k == 3 else np.array([0.0, 0.0, float(moment[0])])
    o = point3(origin)
    nf = float(np.linalg.norm(force))
    load = report.load
    if load.mass is not None:
        at = o if load.center_of_mass is None else point3(load.center_of_mass)
        couple = np.zeros(3)
    else:
        at = o + (np.cross(force, moment3) / nf**2 if nf > 0 else 0.0)
        couple = (moment3 @ force) * force / nf**2 if nf > 0 else moment3
    forces = report.grip.contact_forces  # () when the load is not held
    if forces and len(forces) != len(contacts):
        raise InvalidInputError(
            f"the load's grip has {len(forces)} contact forces but the grasp {len(contacts)} "
            "contacts: a load report of another grasp"
        )
    vectors = [force_vector(c, p) for c, p in zip(contacts, forces, strict=False)]
    largest = max([nf, *(float(np.linalg.norm(f)) for f in vectors)])
    if largest > 0:
        scale = FORCE_LENGTH * radius / largest  # m per N
        s.arrow("load/weight", at, scale * force, COLOURS["load"], LOAD_SHAFT * radius)
        for i, (c, f) in enumerate(zip(contacts, vectors, strict=False)):
            s.arrow(f"load/forces/{i}", point3(c.position), scale * f, COLOURS["grip"],
                    GRIP_SHAFT * radius)  # fmt: skip
    nm = float(np.linalg.norm(couple))
    if nm > MOMENT_RTOL * max(nf * radius, nm):
        axis = MOMENT_LENGTH * radius * couple / nm
        s.arrow("load/moment", at - 0.5 * axis, axis, COLOURS["load"], 0.5 * LOAD_SHAFT * radius,
                heads=2)  # fmt: skip


def load_legend(report: Any, hex_colour: Any) -> list[str]:
    """The legend's lines on the load (HTML ``<div>`` and ``<details>`` elements).

    Args:
        report: The :class:`~prehensile.outputs.load_analysis.LoadReport`.
        hex_colour: Turns a colour of :data:`COLOURS` into CSS (``#rrggbb``).
    """
    e = html.escape
    grip, cap = report.grip, report.capacity
    load = report.load
    what = f"{load.mass:.4g} kg" if load.mass is not None else "the wrench"
    arrow = f'<span style="color:{hex_colour(COLOURS["load"])}">&#10148;</span>'
    verdict = "held" if report.held else f"not held ({e(str(grip.status))})"
    lines = [f'<div id="prehensile-load">{arrow} load {e(what)}: <b>{verdict}</b>']
    if cap.status == "bounded":
        lines.append(
            f" · capacity {cap.capacity:.4g} × ({float(cap.force_capacity[0]):.4g} N, "
            f"{float(cap.moment_capacity[0]):.4g} N·m)"
        )
    else:
        lines.append(f" · capacity: {e(str(cap.status))}")
    orient = report.orientations
    if orient is not None:
        j = orient.worst_direction
        value = f"{orient.capacity:.4g} ×" if orient.status == "bounded" else str(orient.status)
        lines.append(f" · worst of {len(orient.statuses)} orientations: {e(value)} (g [{j}])")
    lines.append("</div>")
    if not report.held and grip.reason:
        lines.append(f'<div style="color:#444">{e(str(grip.reason))}</div>')
    if report.held:
        lines.append(
            f'<div><span style="color:{hex_colour(COLOURS["grip"])}">&#10148;</span> contact '
            "forces of the least-torque grip under the load (on the load's scale)</div>"
        )
        lines.append(_torques(report, hex_colour))
    if report.missing_effort_limits:
        names = ", ".join(report.missing_effort_limits)
        lines.append(f"<div>no effort limit (unbounded): {e(names)}</div>")
    return lines


def _torques(report: Any, hex_colour: Any) -> str:
    """The joints' torques under the grip and their fractions of the limits, as bars."""
    e = html.escape
    grip = report.grip
    rows = []
    for name, tau, limit, frac in zip(
        report.dof_names, grip.joint_torques, report.effort_limits, grip.torque_fractions,
        strict=True,
    ):  # fmt: skip
        bounded = bool(np.isfinite(limit))
        share = min(float(frac), 1.0) if bounded else 0.0
        colour = hex_colour(COLOURS["violated" if share >= 0.999 else "grip"])
        bar = (
            f'<div style="width:60px;height:7px;background:#ddd"><div style="width:'
            f'{100 * share:.1f}%;height:7px;background:{colour}"></div></div>'
        )
        text = f"{100 * float(frac):.1f}%" if bounded else "no limit"
        rows.append(
            f"<tr><td>{e(str(name))}</td><td>τ {float(tau):+.3g}</td>"
            f"<td>{e(text)}</td><td>{bar}</td></tr>"
        )
    top = report.largest_torque
    summary = "" if top is None else f": largest {100 * top[2]:.3g}% ({e(top[0])})"
    return (
        f'<details id="prehensile-torques" open><summary>joint torques |τ|/τmax{summary}'
        '</summary><table style="border-collapse:collapse" cellpadding="1">'
        + "".join(rows)
        + "</table></details>"
    )
