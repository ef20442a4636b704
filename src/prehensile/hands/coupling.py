"""The linear coupling of a hand, q_full = S z + offset, and the joint limits it implies.

URDF ``<mimic>`` tags make S (:func:`mimic_coupling`): Pinocchio builds the model with every
mimic joint as an ordinary joint, and the coupling (chains of mimics resolved) ties it to its
leader. This loads hands whose mimic leader comes later in the kinematic tree, which
Pinocchio's own mimic support refuses. A user may give any S (a synergy matrix) instead,
checked by :func:`check_coupling`. S has one row per joint, in the model's joint order,
acting in the joints' tangent space.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from .urdf import CheckedUrdf

#: Joint values may pass their limits by this much (rad or m) and still count as inside.
LIMIT_TOL = 1e-9


def mimic_coupling(
    urdf: CheckedUrdf, names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[str]]:
    """S, offset and actuated joint names from the URDF's mimic tags (chains resolved)."""
    actuated = [n for n in names if urdf.joints[n].mimic is None]
    col = {n: i for i, n in enumerate(actuated)}
    S = np.zeros((len(names), len(actuated)))
    offset = np.zeros(len(names))
    for row, name in enumerate(names):
        mult, off = 1.0, 0.0
        while (mimic := urdf.joints[name].mimic) is not None:
            # q_name = k q_leader + c, so the chain composes as mult (k q + c) + off.
            leader, k, c = mimic
            off += mult * c
            mult *= k
            name = leader
        S[row, col[name]] = mult
        offset[row] = off
    return S, offset, actuated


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
        lo[col] = max(lo[col], min(a, b))
        hi[col] = min(hi[col], max(a, b))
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
    out = []
    for col in range(S.shape[1]):
        alone = np.flatnonzero((S[:, col] == 1.0) & (np.count_nonzero(S, axis=1) == 1))
        out.append(names[int(alone[0])] if alone.size else f"synergy_{col}")
    return out
