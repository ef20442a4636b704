"""The legend laid over a snapshot's viewer: the hand, the verdicts, a key, the contacts."""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...model.contact import contact_patches
from .drawing import COLOURS, force_vector
from .load_glyphs import load_legend
from .views import ContactView, LimitViolation

_STATUS_TEXT = {
    "inside": "inside its cone",
    "marginal": "on its cone (marginal)",
    "violated": "outside its cone",
    "contact": "no force-closure result",
}


def legend_html(
    name: str,
    grasp: Any,
    report: Any,
    fc: Any,
    cone: Any,
    views: Sequence[ContactView],
    skipped: Sequence[str],
    out_of_limits: Sequence[LimitViolation] = (),
    load: Any = None,
) -> str:
    """The legend's HTML.

    The hand and q (and the joints q puts outside their limits), ranks and h, the verdicts,
    the load (held, capacity, torque fractions) when the report has one, a colour key and
    the contacts.
    """
    e = html.escape
    lines = [f'<div style="font-weight:bold;font-size:13px">{e(name)}</div>']
    hand = grasp.hand
    if hand is not None:
        q = ", ".join(f"{x:.4g}" for x in np.asarray(grasp.q, dtype=float))
        joints = e(", ".join(hand.joint_names))
        lines.append(
            f'<div title="{joints}">hand <b>{e(str(hand.name))}</b> ({hand.nq} DoF) at '
            f"q = [{e(q)}]</div>"
        )
    else:
        lines.append("<div>no hand model (grasp from matrices)</div>")
    if out_of_limits:
        joints = "; ".join(v.text() for v in out_of_limits)
        lines.append(
            f'<div id="prehensile-limits" style="color:{_hex(COLOURS["violated"])}">'
            f"outside the joint limits: {e(joints)}</div>"
        )
    lines.append(
        f"<div>{len(grasp.contacts)} contacts · rank G = {grasp.rank_G}/{grasp.d} · "
        f"h = {grasp.h} of h₀ = {grasp.h0}{' (defective)' if grasp.is_defective else ''}</div>"
    )
    verdicts = []
    if fc is not None:
        status = str(getattr(fc, "status", ""))
        yes = bool(getattr(fc, "is_force_closure", False))
        verdicts.append(
            f"force closure: <b>{'yes' if yes else 'no'}</b>"
            + (f" ({e(status)})" if status else "")
        )
    formc = getattr(report, "form_closure", None) if report is not None else None
    if formc is not None:
        verdicts.append(
            f"form closure: <b>{'yes' if getattr(formc, 'is_form_closure', False) else 'no'}</b>"
        )
    if cone is not None:
        k = np.asarray(cone.rays).shape[1]
        h = np.asarray(cone.lineality).shape[1]
        kinds = []
        if getattr(cone, "is_strongly_accessible", False):
            kinds.append("strongly accessible")
        elif getattr(cone, "is_accessible", False):
            kinds.append("accessible")
        else:
            kinds.append("no free motion")
        verdicts.append(
            f"free motions: {k} ray{'s' if k != 1 else ''}, lineality {h} ({', '.join(kinds)})"
        )
    quality = getattr(report, "quality", None) if report is not None else None
    value = getattr(quality, "value", None)
    if value is not None:
        verdicts.append(f"quality 1/V̄ = {float(value):.4g}")
    if verdicts:
        lines.append(f"<div>{' · '.join(verdicts)}</div>")
    reason = getattr(fc, "reason", None) if fc is not None else None
    if reason:
        lines.append(f'<div style="color:#444">{e(str(reason))}</div>')
    if load is not None:
        lines.extend(load_legend(load, _hex))
    rows = []
    for i, (c, v) in enumerate(zip(grasp.contacts, views, strict=True)):
        dot = f'<span style="color:{_hex(COLOURS[v.status])}">&#9679;</span>'
        mu = f"μ {c.friction:g}" + (
            f", μ_t {c.torsional_friction:g} m" if c.model == "soft_finger" else ""
        )
        sigma = "" if v.margin is None else f"σ_f {v.margin:+.3g}"
        force = "" if v.force is None else f"|f| {np.linalg.norm(force_vector(c, v.force)):.3g} N"
        rows.append(
            f"<tr><td>{dot}&nbsp;{i}</td><td>{e(c.label)}</td><td>{e(c.model)}</td>"
            f"<td>{e(mu)}</td><td>{e(force)}</td><td>{e(sigma)}</td></tr>"
        )
    key = [
        f'<span style="color:{_hex(COLOURS[s])}">&#9679;</span> {_STATUS_TEXT[s]}'
        for s in (("inside", "marginal", "violated") if fc is not None else ("contact",))
    ]
    key.append("cones: half-angle atan μ")
    patches = contact_patches(tuple(grasp.contacts))
    if patches:
        key.append(
            f'<span style="color:{_hex(COLOURS["patch"])}">&#9645;</span> contact patches '
            "(a point contact at each corner)"
        )
    if any(c.model == "soft_finger" for c in grasp.contacts):
        key.append("ring: torsion limit μ_t")
    if fc is not None:
        key.append(
            f'<span style="color:{_hex(COLOURS["force"])}">&#10148;</span> '
            "certificate contact forces"
        )
    if cone is not None:
        key.append(
            f'<span style="color:{_hex(COLOURS["motion"])}">&#10148;</span> '
            "free motions (arrow: velocity of the centre; ringed axis: rotation)"
        )
    lines.append(f'<div style="margin-top:3px;color:#333">{" · ".join(key)}</div>')
    if patches:
        names = ", ".join(f"{p.name} ({len(p)} vertices, {p.area * 1e4:.3g} cm²)" for p in patches)
        lines.append(f'<div id="prehensile-patches">{len(patches)} patches: {e(names)}</div>')
    if skipped:
        lines.append(f"<div>not drawn: {e(', '.join(skipped))}</div>")
    lines.append(
        f"<details><summary>contacts ({len(rows)})</summary>"
        '<table style="border-collapse:collapse" cellpadding="1">'
        + "".join(rows)
        + "</table></details>"
    )
    return (
        '<div id="prehensile-legend" style="position:absolute;left:6px;top:6px;'
        "max-width:min(40vw,480px);max-height:92vh;overflow:auto;padding:5px 8px;"
        "background:rgba(255,255,255,0.82);border-radius:5px;color:#111;"
        'font:11px/1.35 sans-serif;box-shadow:0 1px 3px rgba(0,0,0,0.25)">'
        + "".join(lines)
        + "</div>"
    )


def _hex(colour: int) -> str:
    return f"#{colour:06x}"
