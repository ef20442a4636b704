"""The motion of a closing: DoF advanced until a geometry they move touches (:func:`march`).

Every active DoF moves at its own rate; motion is advanced conservatively (the next step is
the current clearance over a bound on the speed of the moving geometry) and the first contact
is located by bisection on the signed distance, so that the hand stops with every touching
geometry at a distance in [0, ``tolerance``]. A DoF stops when a geometry it moves touches
(so coupled joints, one DoF, stop together) or when it reaches a joint limit.
:func:`~prehensile.close_hand` drives it, once, or once per slide of the object.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .collision import HandCollision
from .contact_report import StopReason
from .hand_model import HandModel

__all__ = ["BISECTION_RTOL", "March", "advance", "dof_moves", "limit_time", "march"]

#: Bisection stops refining when the bracket is this small relative to the travel.
BISECTION_RTOL = 1e-14


@dataclass
class March:
    """The state of a closing: which DoF still move, why the others stopped, the budget.

    Attributes:
        scene: The scene (bound to the object).
        hand: The hand.
        rate: The closing direction (a rate per actuated DoF).
        chosen: Indices of the geometries that count.
        moves: geometries x DoF: which actuated DoF move each geometry.
        tolerance: The contact tolerance (m).
        budget: Distance evaluations left.
        active: Which DoF still move.
        reasons: Why each stopped DoF stopped, by index.
    """

    scene: HandCollision
    hand: HandModel
    rate: NDArray[np.float64]
    chosen: list[int]
    moves: NDArray[np.bool_]
    tolerance: float
    budget: int
    active: NDArray[np.bool_] = field(init=False)
    reasons: dict[int, StopReason] = field(init=False)

    def __post_init__(self) -> None:
        self.reasons = {k: "not moved" for k in range(self.hand.nq) if self.rate[k] == 0}
        self.active = self.rate != 0

    def distances(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance of every geometry at z (inf for those not chosen); one evaluation."""
        self.budget -= 1
        self.scene.place(self.hand.q_full(z))
        out = np.full(len(self.scene.names), np.inf)
        for i in self.chosen:
            out[i] = self.scene.distance(i)[0]
        return out

    def stop_touching(self, touching: NDArray[np.bool_]) -> None:
        """Stop the active DoF that move a touching geometry (reason ``"contact"``)."""
        if not touching.any():
            return
        for k in np.flatnonzero(self.moves[touching].any(axis=0) & self.active):
            self.active[k] = False
            self.reasons[int(k)] = "contact"


def dof_moves(hand: HandModel, scene: HandCollision) -> NDArray[np.bool_]:
    """Which actuated DoF move each geometry (geometries x DoF): those on its path to the root."""
    S = hand.coupling
    moves = np.zeros((len(scene.names), hand.nq), dtype=bool)
    for i, j in enumerate(scene.joints):
        rows = [int(s) - 1 for s in scene.model.supports[j] if int(s) > 0]
        if rows:
            moves[i] = (S[rows] != 0).any(axis=0)
    return moves


def march(state: March, z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Advance the active DoF from z until each stops; the configuration where they did."""
    hand = state.hand
    while state.active.any():
        velocity_z = np.where(state.active, state.rate, 0.0)
        t_limit, limited = limit_time(hand, z, velocity_z)
        moving = [i for i in state.chosen if (state.moves[i] & state.active).any()]
        if not moving:
            # Nothing an active DoF moves can touch: run to the limits.
            z = advance(hand, z, t_limit, velocity_z)
            for k in limited:
                state.reasons[k] = "limit"
                state.active[k] = False
            continue
        t_hit, near = _first_contact(state, z, velocity_z, moving, t_limit)
        if t_hit is None:  # budget exhausted
            for dof in np.flatnonzero(state.active):
                state.reasons[int(dof)] = "iterations"
            state.active[:] = False
            break
        z = advance(hand, z, t_hit, velocity_z)
        touching = np.zeros(len(state.scene.names), dtype=bool)
        touching[[i for i, hit in zip(moving, near, strict=True) if hit]] = True
        if touching.any():
            state.stop_touching(touching)
        else:
            for k in limited:
                state.reasons[k] = "limit"
                state.active[k] = False
    return z


def advance(
    hand: HandModel, z: NDArray[np.float64], t: float, velocity_z: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Advance z by t v, within the limits it started within (the limit time's round-off).

    A DoF already outside its range (``check_limits=False``) is not pulled back into it.
    """
    return np.clip(z + t * velocity_z, np.minimum(hand.lower, z), np.maximum(hand.upper, z))


def _first_contact(
    state: March,
    z: NDArray[np.float64],
    velocity_z: NDArray[np.float64],
    moving: list[int],
    t_limit: float,
) -> tuple[float | None, list[bool]]:
    """The first t in [0, t_limit] where a moving geometry comes within tol, or t_limit.

    Returns (t, which moving geometries touch at t), or (None, []) when the budget of
    distance evaluations runs out.
    """
    scene, hand, tol = state.scene, state.hand, state.tolerance
    velocity_full = hand.coupling @ velocity_z

    def evaluate(t: float, jacobians: bool) -> list[float] | None:
        if state.budget <= 0:
            return None
        state.budget -= 1
        scene.place(hand.q_full(z + t * velocity_z), jacobians)
        return [scene.distance(i)[0] for i in moving]

    t_lo = 0.0
    d_lo = evaluate(0.0, True)
    if d_lo is None:
        return None, []
    while True:
        f_lo = min(d_lo)
        if f_lo <= tol:
            return t_lo, [d <= tol for d in d_lo]
        if t_lo >= t_limit:
            return t_limit, [False] * len(d_lo)
        # Conservative advancement: no point of geometry i moves faster than speeds[i], so
        # none can close its gap d_i before d_i / speeds[i] (to first order in t).
        speeds = scene.speeds(velocity_full, moving)
        with np.errstate(divide="ignore"):
            times = np.where(speeds > 0, (np.array(d_lo) - 0.5 * tol) / speeds, np.inf)
        step = float(times.min())
        t_hi = min(t_limit, t_lo + max(step, 0.0))
        d_hi = evaluate(t_hi, True)
        if d_hi is None:
            return None, []
        if min(d_hi) >= 0.0:
            t_lo, d_lo = t_hi, d_hi
            continue
        # Overshot: the gap closed between t_lo (> tol) and t_hi (< 0); bisect on the signed
        # distance for a t with every gap in [0, tol].
        scale = max(t_hi, 1.0)
        while True:
            t_mid = 0.5 * (t_lo + t_hi)
            d_mid = evaluate(t_mid, False)
            if d_mid is None:
                return None, []
            f_mid = min(d_mid)
            if 0.0 <= f_mid <= tol:
                return t_mid, [d <= tol for d in d_mid]
            if t_hi - t_lo <= BISECTION_RTOL * scale:
                # The gap jumps across [0, tol] (tol below what coal resolves here): stop on
                # the side without penetration, the nearest geometries touching.
                f = min(d_lo)
                return t_lo, [d <= f + tol for d in d_lo]
            if f_mid > tol:
                t_lo, d_lo = t_mid, d_mid
            else:
                t_hi = t_mid


def limit_time(
    hand: HandModel, z: NDArray[np.float64], velocity_z: NDArray[np.float64]
) -> tuple[float, list[int]]:
    """Time until the first joint limit along z + t v, and the DoF that reach it then.

    Raises:
        InvalidInputError: when the direction moves a joint without limits.
    """
    times = np.full(hand.nq, np.inf)
    for k in np.flatnonzero(velocity_z):
        v = velocity_z[k]
        bound = hand.upper[k] if v > 0 else hand.lower[k]
        if np.isfinite(bound):
            times[k] = max(0.0, (bound - z[k]) / v)
    # Joints driven by several DoF at once have limits of their own (``hand.mixed_rows``).
    mixed: list[tuple[float, list[int]]] = []
    S, off = hand.coupling, hand.offset
    for r in hand.mixed_rows:
        rate = float(S[r] @ velocity_z)
        if rate == 0:
            continue
        value = float(S[r] @ z + off[r])
        bound = hand.full_upper[r] if rate > 0 else hand.full_lower[r]
        if np.isfinite(bound):
            drivers = [int(k) for k in np.flatnonzero((S[r] != 0) & (velocity_z != 0))]
            mixed.append((max(0.0, (bound - value) / rate), drivers))
    t = min([float(times.min()), *(m[0] for m in mixed)])
    if not np.isfinite(t):
        raise InvalidInputError(
            "the closing direction moves a joint without limits; give a direction that only "
            "moves joints with finite limits"
        )
    hit = {int(k) for k in np.flatnonzero(times <= t)}
    for tm, drivers in mixed:
        if tm <= t:
            hit.update(drivers)
    return t, sorted(hit)
