"""Input validation shared by every layer: numbers in, float arrays of the right shape out.

Each function converts its input to float (a copy: the caller's array is never aliased),
checks shape and finiteness, and raises ``error`` (an :class:`~prehensile.InvalidInputError`
by default; contacts pass :class:`~prehensile.ContactError`) with a message that names the
input (``what``) and says what was expected.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError


def as_floats(
    value: ArrayLike,
    what: str,
    kind: str = "an array",
    *,
    hint: str = "",
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``value`` as a new float array, or ``error("{what} is not {kind} of numbers")``.

    Args:
        value: Anything numpy converts to a float array.
        what: Name of the input in the message.
        kind: What it should be, with its article (``"a matrix"``, ``"a vector"``).
        hint: How to fix it, appended to the message in parentheses when given.
        error: The exception class raised.
    """
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        message = f"{what} is not {kind} of numbers"
        raise error(f"{message} ({hint})" if hint else message) from exc


def require_finite(
    arr: NDArray[np.float64], what: str, *, error: type[Exception] = InvalidInputError
) -> NDArray[np.float64]:
    """``arr`` itself, or ``error("{what} has non-finite entries")`` if any entry is inf or NaN."""
    if not np.isfinite(arr).all():
        raise error(f"{what} has non-finite entries")
    return arr


def as_scalar(value: object, what: str, *, error: type[Exception] = InvalidInputError) -> float:
    """``value`` as a finite float.

    Raises:
        error: ``"{what} is not a number: {value!r}"`` or ``"{what} = {x} is not finite"``.
    """
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise error(f"{what} is not a number: {value!r}") from exc
    if not np.isfinite(x):
        raise error(f"{what} = {x} is not finite")
    return x


def as_coordinates(
    value: ArrayLike, what: str, *, error: type[Exception] = InvalidInputError
) -> NDArray[np.float64]:
    """``value`` as a finite point or direction with 3 coordinates, or 2 for a planar grasp.

    Any shape with 3 (or 2) entries is flattened.

    Raises:
        error: if ``value`` is not numbers, has another size, or is not finite.
    """
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise error(f"{what} is not a vector of numbers: {value!r}") from exc
    if arr.size not in (2, 3):
        raise error(f"{what} has {arr.size} coordinates; expected 3 (or 2 for planar)")
    if not np.all(np.isfinite(arr)):
        raise error(f"{what} {arr.tolist()} is not finite")
    return arr


def as_points(
    value: ArrayLike, what: str, *, error: type[Exception] = InvalidInputError
) -> NDArray[np.float64]:
    """``value`` as n finite points (or directions), n x 3, or n x 2 for a planar grasp.

    An empty 1-D input is read as zero 3-D points.

    Raises:
        error: if ``value`` is not numbers, has another shape, or a row is not finite (the
            message names the first such row).
    """
    arr = as_floats(value, what, error=error)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise error(f"{what} must be n x 3 (or n x 2 for planar), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise error(f"{what}[{row}] = {arr[row].tolist()} is not finite")
    return arr


def as_point(
    value: ArrayLike | None,
    k: int,
    what: str = "object_origin",
    *,
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``value`` as a finite k-vector (a reference point); the origin, zeros(k), when None.

    Raises:
        error: ``"{what} must be {k} finite numbers, got [...]"``.
    """
    if value is None:
        return np.zeros(k)
    o = np.array(value, dtype=float).reshape(-1)
    if o.size != k or not np.isfinite(o).all():
        raise error(f"{what} must be {k} finite numbers, got {o.tolist()}")
    return o


def as_matrix(
    value: ArrayLike,
    what: str,
    shape: tuple[int, int | None],
    *,
    context: str = "these contacts",
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``value`` as a finite matrix with ``shape[0]`` rows and ``shape[1]`` columns.

    ``shape[1]`` None accepts any number of columns, and then a 1-D ``value`` is one column.

    Args:
        value: Anything numpy converts to a float array.
        what: Name of the matrix in the message.
        shape: (rows, columns or None).
        context: What fixes the shape, in the message ("G must be 6 x 9 for these contacts").
        error: The exception class raised.
    """
    arr = as_floats(value, what, "a matrix", error=error)
    if arr.ndim == 1 and shape[1] is None:
        arr = arr[:, None]
    rows, cols = shape
    if arr.ndim != 2 or arr.shape[0] != rows or (cols is not None and arr.shape[1] != cols):
        want = f"{rows} x {cols if cols is not None else 'any'}"
        raise error(f"{what} must be {want} for {context}, got shape {arr.shape}")
    return require_finite(arr, what, error=error)
