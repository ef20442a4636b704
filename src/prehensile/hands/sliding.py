"""Closing coupled jaws on an object that can move: :func:`slide_step` (a real squeeze).

A DoF that drives several fingers (a parallel jaw's one motor, a gripper's coupled linkage)
stops when the first of its jaws touches; unless the object sits exactly midway, the others
stop short. Held by a compliant wrist, or free on a table, the object is pushed instead:
it slides along the first jaw's normal until the others meet it. :func:`slide_step` gives
the next slide of the object, in the linearisation of the gaps in the object's motion (a
translation u moves the gap of a geometry with normal n into the object by ``u·n``):
shifting by δ along the pusher's normal n_A equalises its gap g_A with that of a jaw B
still apart (gap g_B, normal n_B) when

    g_A + δ = g_B + δ n_A·n_B,   δ = (g_B − g_A) / (1 − n_A·n_B),

for jaws that face each other (n_A·n_B < 0), clamped so that no geometry's gap goes below
zero; the closing then resumes and brings both jaws on. :func:`~prehensile.close_hand`
alternates the two (``slide_object=True``) until every jaw of every coupled DoF touches.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .hand_model import HandModel
from .marching import March

__all__ = ["MAX_SLIDES", "OPPOSED", "coupled_jaws", "finger_links", "slide_step"]

#: Bound on the slides of the object in one closing.
MAX_SLIDES = 20

#: Jaws face each other when the cosine of their normals is below this.
OPPOSED = -1e-6


def finger_links(hand: HandModel) -> dict[str, tuple[tuple[str, ...], NDArray[np.int64]]]:
    """Each fingertip's finger: the links its joints move, and the actuated DoF moving it.

    A fingertip that no joint moves (a fixed jaw) is a finger of its link alone.
    """
    model = hand.model
    out = {}
    for tip in hand.fingertips:
        tip_joint = model.frames[hand.frame_id(tip)].parentJoint
        chain = {int(s) for s in model.supports[tip_joint] if int(s) > 0}
        links = tuple(
            link
            for link in hand.links
            if link == tip or model.frames[hand.frame_id(link)].parentJoint in chain
        )
        dofs = np.flatnonzero((hand.coupling[[j - 1 for j in sorted(chain)]] != 0).any(axis=0))
        out[tip] = (links, dofs)
    return out


def coupled_jaws(state: March) -> dict[int, list[list[int]]]:
    """For each DoF that drives two fingers or more: each finger's chosen geometries."""
    links = state.scene.links
    by_dof: dict[int, list[list[int]]] = {}
    for finger, dofs in finger_links(state.hand).values():
        geometries = [i for i in state.chosen if links[i] in finger]
        if not geometries:
            continue
        for k in dofs:
            by_dof.setdefault(int(k), []).append(geometries)
    return {k: jaws for k, jaws in by_dof.items() if len(jaws) > 1}


def slide_step(
    state: March, z: NDArray[np.float64], jaws: dict[int, list[list[int]]]
) -> NDArray[np.float64] | None:
    """The next slide of the object (a world translation, m), or None when none is due.

    A slide is due for a DoF stopped by contact with a jaw touching (gap ≤ tolerance) and
    a jaw apart that faces it; the slide is along the touching jaw's normal, by the δ of
    the module docstring for the nearest such jaw, clamped so that no chosen geometry's
    linearised gap goes below zero. Uses one distance evaluation of the budget.
    """
    scene, tol = state.scene, state.tolerance
    due = [k for k, js in jaws.items() if state.reasons.get(k) == "contact"]
    if not due or state.budget <= 0:
        return None
    state.budget -= 1
    scene.place(state.hand.q_full(z))
    gaps = {i: scene.distance(i) for i in state.chosen}
    best: tuple[float, NDArray[np.float64]] | None = None
    for k in due:
        nearest = [min(js, key=lambda i: gaps[i][0]) for js in jaws[k]]
        touching = [i for i in nearest if gaps[i][0] <= tol]
        apart = [i for i in nearest if gaps[i][0] > tol]
        if not touching or not apart:
            continue
        a = min(touching, key=lambda i: gaps[i][0])
        g_a, n_a = gaps[a][0], gaps[a][3]
        for b in apart:
            c = float(n_a @ gaps[b][3])
            if c < OPPOSED:
                delta = (gaps[b][0] - g_a) / (1.0 - c)
                if best is None or delta < best[0]:
                    best = (delta, n_a)
    if best is None:
        return None
    delta, n_a = best
    for i in state.chosen:
        c = float(n_a @ gaps[i][3])
        if c < 0 and np.isfinite(gaps[i][0]):
            delta = min(delta, max(gaps[i][0], 0.0) / -c)
    return delta * n_a if delta > 0 else None
