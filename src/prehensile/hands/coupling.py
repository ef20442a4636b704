"""The linear coupling of a hand, q_full = S z + offset, and the joint limits it implies.

URDF ``<mimic>`` tags make S (:func:`mimic_coupling`): Pinocchio builds the model with every
mimic joint as an ordinary joint, and the coupling (chains of mimics resolved) ties it to its
leader. This loads hands whose mimic leader comes later in the kinematic tree, which
Pinocchio's own mimic support refuses. Joints that share a transmission's actuator arrive
here as mimics too (:mod:`prehensile.hands.transmission`). A user may give any S (a synergy
matrix) instead, checked by :func:`check_coupling`, or a coupling by joint names
(:func:`mimic_coupling`'s ``named``). S has one row per joint, in the model's joint order,
acting in the joints' tangent space.

The *leader* of a DoF is the joint it drives alone with rate 1 (the mimic leader, or the
joint a named DoF drives with rate 1): it names the DoF (:func:`column_names`), gives its
effort limit (:func:`effort_limits`), and its range is the reference that the other joints'
limits are checked against (:func:`follower_limits`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, NameNotFoundError
from .urdf import CheckedUrdf

#: Joint values may pass their limits by this much (rad or m) and still count as inside.
LIMIT_TOL = 1e-9
#: How the limits of the joints that follow a leader are used (see :func:`follower_limits`).
MimicLimits = Literal["auto", "strict", "leader"]
MIMIC_LIMITS: tuple[str, ...] = ("auto", "strict", "leader")


def mimic_coupling(
    urdf: CheckedUrdf,
    names: Sequence[str],
    named: Mapping[str, Mapping[str, float]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[str]]:
    """S, offset and DoF names from the URDF's mimics (chains resolved) and named DoF.

    Args:
        urdf: The checked URDF (its joints' mimics, transmissions folded in).
        names: The model's joints, in order (the rows of S).
        named: A coupling by joint names, DoF name -> {joint: rate}: each joint it names is
            q_joint = sum of rate · z_dof over the DoF that name it (offset 0), its own mimic
            ignored. Every other joint keeps what the URDF says: it follows its mimic leader
            (named or not), or is a DoF of its own named after it.

    Returns:
        S, the offset, and the DoF names; the DoF in the order of their joints (a named DoF
        at the first joint it names).

    Raises:
        NameNotFoundError: for a joint name that is not a joint of the model.
        InvalidInputError: for a rate that is not a finite number, a DoF that names no joint
            or only zero rates, or a DoF named like a joint that is a DoF of its own.
    """
    user = _named_rows(named or {}, names)
    dofs = list(named or {})
    own = [n for n in names if n not in user and urdf.joints[n].mimic is None]
    clash = sorted(set(dofs) & set(own))
    if clash:
        raise InvalidInputError(
            f'coupling: the DoF "{clash[0]}" has the name of a joint that is a DoF of its own; '
            "name it otherwise or put the joint in it"
        )
    col = {n: i for i, n in enumerate(dofs + own)}
    S = np.zeros((len(names), len(col)))
    offset = np.zeros(len(names))
    for row, name in enumerate(names):
        mult, off = 1.0, 0.0
        while name not in user and (mimic := urdf.joints[name].mimic) is not None:
            # q_name = k q_leader + c, so the chain composes as mult (k q + c) + off.
            leader, k, c = mimic
            off += mult * c
            mult *= k
            name = leader
        if name in user:
            for dof, rate in user[name].items():
                S[row, col[dof]] += mult * rate
        else:
            S[row, col[name]] = mult
        offset[row] = off
    # A DoF of its own sits where its joint is; a named DoF where the first joint it names is.
    row_of = {n: i for i, n in enumerate(names)}
    first = {n: row_of[n] for n in own}
    for joint, rates in user.items():
        for dof in rates:
            first[dof] = min(first.get(dof, len(names)), row_of[joint])
    labels = sorted(col, key=lambda n: (first[n], col[n]))
    return S[:, [col[n] for n in labels]], offset, labels


def _named_rows(
    named: Mapping[str, Mapping[str, float]], names: Sequence[str]
) -> dict[str, dict[str, float]]:
    """The rows of a coupling by joint names (joint -> {dof: rate}), checked."""
    rows: dict[str, dict[str, float]] = {}
    if not isinstance(named, Mapping):
        raise InvalidInputError(
            f"coupling by names must be a mapping {{dof: {{joint: rate}}}}, got {named!r}"
        )
    for dof, rates in named.items():
        if not isinstance(dof, str) or not dof:
            raise InvalidInputError(f"coupling: a DoF name must be a non-empty string, got {dof!r}")
        if not isinstance(rates, Mapping) or not rates:
            raise InvalidInputError(
                f'coupling["{dof}"] must map joint names to rates, got {rates!r}'
            )
        for joint, rate in rates.items():
            if joint not in names:
                raise NameNotFoundError("joint", str(joint), list(names), f'coupling["{dof}"]')
            if isinstance(rate, bool) or not isinstance(rate, (int, float, np.number)):
                raise InvalidInputError(f'coupling["{dof}"]["{joint}"] must be a number')
            if not math.isfinite(float(rate)):
                raise InvalidInputError(f'coupling["{dof}"]["{joint}"] = {rate} is not finite')
            rows.setdefault(joint, {})[dof] = float(rate)
        if not any(float(r) != 0 for r in rates.values()):
            raise InvalidInputError(f'coupling["{dof}"] has only zero rates: it drives nothing')
    return rows


def leader_rows(
    S: NDArray[np.float64], names: Sequence[str] = (), dofs: Sequence[str] = ()
) -> list[int | None]:
    """Per DoF (column of S), its leader: the joint (row) it drives alone with rate 1.

    Args:
        S: The coupling.
        names: The joints (rows), if ``dofs`` is given.
        dofs: The DoF names: a DoF named after a joint it drives alone with rate 1 has that
            joint as leader (a mimic leader, whose followers may have rate 1 too); any other
            the first such joint, or None if there is none (a synergy).
    """
    alone = np.count_nonzero(S, axis=1) == 1
    row_of = {n: i for i, n in enumerate(names)}
    out: list[int | None] = []
    for col in range(S.shape[1]):
        rows = np.flatnonzero((S[:, col] == 1.0) & alone)
        own = row_of.get(dofs[col]) if dofs else None
        out.append(own if own in rows else int(rows[0]) if rows.size else None)
    return out


def follower_limits(
    S: NDArray[np.float64],
    offset: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    leaders: Sequence[int | None],
    policy: str = "auto",
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[int]]:
    """The joint limits in force once the followers' limits are checked against the leader's.

    A *follower* of a DoF is a joint it drives alone other than its leader (a mimic joint, a
    joint sharing a transmission). Policies:

    - ``"auto"``: a follower's limits are kept unless, through its rate and offset, they
      empty the DoF's range or collapse it to one point (width within :data:`LIMIT_TOL`)
      while the leader's own range is wider: such limits contradict the leader's (a URDF's
      sign error, as PR2's ``r_gripper_r_parallel_root_joint``: multiplier -1, limits
      [0, 0.548], against its leader's [0, 0.548]) and are ignored. Followers are taken in
      joint order, each against the range left by the leader and the followers kept so far.
    - ``"strict"``: every joint's limits apply as written (an empty range is then an error
      of :func:`derived_limits`).
    - ``"leader"``: only the leaders' limits apply; every follower's are ignored.

    Joints mixing several DoF, and DoF without a leader (a synergy), keep their limits.

    Args:
        S: The coupling.
        offset: Its offset.
        lower: Every joint's lower limit, as the URDF gives it.
        upper: Every joint's upper limit.
        leaders: Each DoF's leader row (:func:`leader_rows`).
        policy: ``"auto"``, ``"strict"`` or ``"leader"``.

    Returns:
        The lower and upper limits in force (ignored ones are -inf and inf) and the rows
        whose limits were ignored under ``"auto"`` (the caller warns about them).

    Raises:
        InvalidInputError: for a policy other than ``"auto"``, ``"strict"``, ``"leader"``.
    """
    if policy not in MIMIC_LIMITS:
        raise InvalidInputError(f"mimic_limits must be one of {list(MIMIC_LIMITS)}, got {policy!r}")
    lo, hi = np.array(lower, dtype=float), np.array(upper, dtype=float)
    ignored: list[int] = []
    if policy == "strict":
        return lo, hi, ignored
    nonzero = S != 0
    alone = nonzero.sum(axis=1) == 1
    for col, leader in enumerate(leaders):
        if leader is None:
            continue
        a, b = lo[leader] - offset[leader], hi[leader] - offset[leader]
        for row in np.flatnonzero(alone & nonzero[:, col]):
            if row == leader:
                continue
            if policy == "leader":
                lo[row], hi[row] = -np.inf, np.inf
                continue
            k = S[row, col]
            c, d = sorted(((lo[row] - offset[row]) / k, (hi[row] - offset[row]) / k))
            new_a, new_b = max(a, c), min(b, d)
            if new_b - new_a <= LIMIT_TOL < b - a:
                lo[row], hi[row] = -np.inf, np.inf
                ignored.append(int(row))
            else:
                a, b = new_a, new_b
    return lo, hi, ignored


def effort_limits(
    leaders: Sequence[int | None], efforts: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per DoF, the effort limit of its leader joint (N or N·m); inf without a leader.

    Args:
        leaders: Each DoF's leader row (:func:`leader_rows`).
        efforts: Every joint's ``<limit effort>``; 0 or inf (none given) counts as no limit.
    """
    out = np.full(len(leaders), np.inf)
    for col, row in enumerate(leaders):
        if row is not None and 0 < efforts[row] < np.inf:
            out[col] = efforts[row]
    return out


def derived_limits(
    S: NDArray[np.float64],
    offset: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    names: Sequence[str],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Box limits on z implied by the joints that depend on exactly one actuated DoF.

    Returns the box and the rows (joints) that mix several DoF, whose limits are checked
    on q_full instead.
    """
    k = S.shape[1]
    lo, hi = np.full(k, -np.inf), np.full(k, np.inf)
    nonzero = S != 0
    for row in np.flatnonzero(nonzero.sum(axis=1) == 1):
        col = int(np.flatnonzero(nonzero[row])[0])
        a, b = (lower[row] - offset[row]) / S[row, col], (upper[row] - offset[row]) / S[row, col]
        lo[col] = max(lo[col], min(a, b)) + 0.0  # + 0.0: no -0 in limits and messages
        hi[col] = min(hi[col], max(a, b)) + 0.0
    for col in range(k):
        if lo[col] > hi[col] + LIMIT_TOL:
            raise InvalidInputError(
                f'the coupling leaves no admissible value of "{names[col]}": the joints it '
                f"drives need {lo[col]:.6g} <= q <= {hi[col]:.6g}"
            )
    mixed = np.flatnonzero(nonzero.sum(axis=1) > 1)
    return lo, hi, mixed


def check_coupling(S: ArrayLike, rows: int) -> NDArray[np.float64]:
    """A user coupling S as a finite ``rows`` x k float matrix (a vector is one column).

    Raises:
        InvalidInputError: for a matrix of the wrong shape or with non-finite entries.
    """
    try:
        arr = np.array(S, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("coupling is not a matrix of numbers") from None
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != rows or arr.shape[1] == 0:
        raise InvalidInputError(
            f"coupling must be {rows} x k (one row per joint of the model), got {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise InvalidInputError("coupling has non-finite entries")
    return arr


def check_vector(value: ArrayLike, what: str, size: int) -> NDArray[np.float64]:
    """``value`` as ``size`` finite floats (``what`` names it in the message).

    Raises:
        InvalidInputError: for another size or non-finite entries.
    """
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} is not a vector of numbers: {value!r}") from None
    if arr.size != size or not np.isfinite(arr).all():
        raise InvalidInputError(f"{what} must be {size} finite numbers, got {arr.tolist()}")
    return arr


def column_names(S: NDArray[np.float64], names: Sequence[str]) -> list[str]:
    """A joint's name for a column that drives it alone with rate 1, else ``synergy_i``."""
    return [
        names[row] if row is not None else f"synergy_{col}"
        for col, row in enumerate(leader_rows(S))
    ]
