"""Input validation shared by every layer: numbers in, float arrays of the right shape out.

Each function converts its input to float (a copy: the caller's array is never aliased),
checks type, shape, finiteness and magnitude, and raises ``error`` (an
:class:`~prehensile.InvalidInputError` by default; contacts pass
:class:`~prehensile.ContactError`) with a message that names the input (``what``) and says
what was expected.

What counts as a number: Python ``int`` and ``float``, numpy integer and floating scalars
(``np.float64(0.5)``, ``np.int32(2)``), any other :class:`numbers.Real`, 0-d arrays of those,
and arrays (or nested lists) whose dtype is integer or floating. Refused: strings and bytes
(``"0.5"`` is not a number here, even though ``float("0.5")`` is), ``bool`` (``True`` is not a
friction coefficient), complex numbers (the imaginary part would be dropped), ``None``,
object, datetime and structured arrays, and integers too large for a float.

Representable magnitudes: every bound below derives from :data:`REPRESENTABLE`. The library
multiplies and divides a few accepted numbers at a time (G from positions, the compliance
J Kq⁻¹ Jᵀ, the barrier 1/σ², κ⁻⁴ of the continuation); with every factor within
[1/REPRESENTABLE, REPRESENTABLE], products and quotients of up to ten of them stay inside
the float range (1e30¹⁰ = 1e300 < 1.8e308), so no accepted input overflows to inf or NaN.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError

#: The magnitude every bound derives from (module docstring): 1e30.
REPRESENTABLE = 1e30
#: Largest accepted |coordinate| of a contact position or an object origin (m).
MAX_COORDINATE = REPRESENTABLE
#: Largest accepted |entry| of a given matrix: G, J, E, a stiffness matrix K.
MAX_MATRIX_ENTRY = REPRESENTABLE
#: Largest accepted Coulomb coefficient μ (α = 1/√(1+μ²) is then 1e-30, still a cone).
MAX_FRICTION = REPRESENTABLE
#: Smallest positive μ and μ_t accepted (0 is accepted: no friction); 1/μ enters the bounds.
MIN_FRICTION = 1.0 / REPRESENTABLE
#: Accepted range of a stiffness (N/m, N·m/rad): their reciprocals are compliances.
MIN_STIFFNESS, MAX_STIFFNESS = 1.0 / REPRESENTABLE, REPRESENTABLE
#: Accepted range of a force limit or barrier width (f_min, f_max, κ) and largest |entry| of
#: a warm start y0 (N).
MIN_FORCE, MAX_FORCE = 1.0 / REPRESENTABLE, REPRESENTABLE
#: Largest accepted iteration cap (Newton steps, backtracks): a bound on the run time.
MAX_COUNT = 1_000_000
#: Longest ``repr`` of a refused value quoted in a message (longer ones are cut).
SUMMARY_CHARS = 60

_REAL_KINDS = "iuf"
_INT_LIMIT = 2**1024  # the first integer float() refuses


def summary(value: object) -> str:
    """A bounded ``repr`` of ``value`` for messages: at most :data:`SUMMARY_CHARS` characters.

    Arrays and long sequences are described by type and shape or length rather than printed
    whole, so a message never grows with the input.
    """
    if isinstance(value, np.ndarray) and value.size > 8:
        return f"array of shape {value.shape}, dtype {value.dtype}"
    if isinstance(value, (list, tuple)) and len(value) > 8:
        return f"{type(value).__name__} of {len(value)} items"
    try:
        text = repr(value)
    except Exception:  # a hostile __repr__: name the type only
        return f"<{type(value).__name__}>"
    return text if len(text) <= SUMMARY_CHARS else text[: SUMMARY_CHARS - 3] + "..."


def is_real_number(value: object) -> bool:
    """True for a real number as the module docstring defines it (not bool, str, complex).

    An integer (or other real) too large for a float is not one: it has no float value.
    """
    t = type(value)
    if t is float:
        return True
    if t is int:
        return -_INT_LIMIT < value < _INT_LIMIT  # type: ignore[operator]
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in _REAL_KINDS
    if not isinstance(value, numbers.Real):
        return False
    try:
        float(value)
    except (OverflowError, TypeError, ValueError):
        return False
    return True


def require_bounded(
    arr: NDArray[np.float64],
    what: str,
    limit: float,
    *,
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``arr`` itself, finite with every |entry| ≤ ``limit``.

    One reduction on the valid path (NaN fails the comparison as inf does).

    Raises:
        error: ``"{what} has non-finite entries"`` or ``"{what} has an entry of magnitude
            {x} above {limit}, the largest accepted"``.
    """
    if arr.size and not float(np.abs(arr).max()) <= limit:
        if not np.isfinite(arr).all():
            raise error(f"{what} has non-finite entries")
        top = float(np.abs(arr).max())
        raise error(
            f"{what} has an entry of magnitude {top:.3g} above {limit:.3g}, the largest accepted"
        )
    return arr


def require_range(
    x: float,
    what: str,
    low: float,
    high: float,
    *,
    error: type[Exception] = InvalidInputError,
    zero: bool = False,
    infinite: bool = False,
) -> float:
    """``x`` itself when ``low ≤ x ≤ high`` (also 0 if ``zero``, +inf if ``infinite``).

    Raises:
        error: ``"{what} = {x} is outside [low, high], the representable range"``.
    """
    if low <= x <= high or (zero and x == 0) or (infinite and x == math.inf):
        return x
    raise error(f"{what} = {x:.3g} is outside [{low:g}, {high:g}], the accepted range")


def as_floats(
    value: ArrayLike,
    what: str,
    kind: str = "an array",
    *,
    hint: str = "",
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``value`` as a new float array, or ``error("{what} is not {kind} of numbers")``.

    Only real numbers are converted (module docstring): a string, complex, bool, object or
    datetime array or list is refused, not cast (``np.array(["1"], dtype=float)`` would
    parse the string, and a complex array would lose its imaginary part).

    Args:
        value: Numbers, nested lists of numbers, or an integer or floating array.
        what: Name of the input in the message.
        kind: What it should be, with its article (``"a matrix"``, ``"a vector"``).
        hint: How to fix it, appended to the message in parentheses when given.
        error: The exception class raised.
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind in _REAL_KINDS:
            return np.array(value, dtype=float)
        problem: str = f"dtype {value.dtype}"
        cause: Exception | None = None
    else:
        try:
            if isinstance(value, (str, bytes)):
                raise TypeError("a string")
            raw = np.asarray(value)
            if raw.dtype.kind in _REAL_KINDS:
                return np.array(raw, dtype=float)
            problem, cause = summary(value), None
        except (TypeError, ValueError, OverflowError) as exc:
            problem, cause = summary(value), exc
    message = f"{what} is not {kind} of numbers"
    if hint:
        message = f"{message} ({hint})"
    raise error(f"{message}: {problem}") from cause


def require_finite(
    arr: NDArray[np.float64], what: str, *, error: type[Exception] = InvalidInputError
) -> NDArray[np.float64]:
    """``arr`` itself, or ``error("{what} has non-finite entries")`` if any entry is inf or NaN."""
    if not np.isfinite(arr).all():
        raise error(f"{what} has non-finite entries")
    return arr


def as_scalar(
    value: object,
    what: str,
    *,
    error: type[Exception] = InvalidInputError,
    limit: float = math.inf,
) -> float:
    """``value`` as a finite float with ``|x| ≤ limit``; a real number type is required.

    Raises:
        error: ``"{what} is not a number: {value!r}"`` (a string, bool, complex, None, ...),
            ``"{what} = {x} is not finite"`` or ``"{what} = {x} is above {limit}"``.
    """
    if not is_real_number(value):
        raise error(f"{what} is not a number: {summary(value)}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(f"{what} is not a number: {summary(value)}") from exc
    if not math.isfinite(x):
        raise error(f"{what} = {x} is not finite")
    if abs(x) > limit:
        raise error(f"{what} = {x:.3g} is above {limit:.3g}, the largest accepted")
    return x


def as_coordinates(
    value: ArrayLike,
    what: str,
    *,
    error: type[Exception] = InvalidInputError,
    limit: float = MAX_COORDINATE,
) -> NDArray[np.float64]:
    """``value`` as a finite point or direction with 3 coordinates, or 2 for a planar grasp.

    Any shape with 3 (or 2) entries is flattened. Every |coordinate| must be at most
    ``limit`` (:data:`MAX_COORDINATE`; a direction passes the largest float, see
    :func:`unit_vector`).

    Raises:
        error: if ``value`` is not numbers, has another size, is not finite or too large.
    """
    arr = as_floats(value, what, "a vector", error=error).reshape(-1)
    if arr.size not in (2, 3):
        raise error(f"{what} has {arr.size} coordinates; expected 3 (or 2 for planar)")
    if not float(np.abs(arr).max()) <= limit:
        if not np.all(np.isfinite(arr)):
            raise error(f"{what} {arr.tolist()} is not finite")
        raise error(
            f"{what} {arr.tolist()} has a coordinate above {limit:.3g}, the largest accepted"
        )
    return arr


def unit_vector(
    v: NDArray[np.float64],
    what: str,
    min_norm: float,
    *,
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``v / ‖v‖`` for a finite vector, computed without overflow or underflow.

    ``math.hypot`` scales internally, so ``[1e200, 0, 0]`` has norm 1e200 (not inf, as
    ``sqrt(v·v)`` would give); a norm beyond the float range (``[1.7e308, 1.7e308]``) is
    taken after dividing by the largest |entry|.

    Raises:
        error: ``"{what} {v} is zero; give a unit vector"`` when ‖v‖ < ``min_norm``.
    """
    norm = math.hypot(*v.tolist())
    if math.isinf(norm):  # beyond the float range: scale by the largest entry first
        scaled = v / float(np.abs(v).max())
        u: NDArray[np.float64] | None = scaled / math.hypot(*scaled.tolist())
    else:
        u = v / norm if norm >= min_norm else None
    if u is None:
        raise error(f"{what} {v.tolist()} is zero; give a unit vector")
    return u


def as_points(
    value: ArrayLike,
    what: str,
    *,
    error: type[Exception] = InvalidInputError,
    limit: float = MAX_COORDINATE,
) -> NDArray[np.float64]:
    """``value`` as n finite points (or directions), n x 3, or n x 2 for a planar grasp.

    An empty 1-D input is read as zero 3-D points. Every |coordinate| must be at most
    ``limit`` (:data:`MAX_COORDINATE` by default).

    Raises:
        error: if ``value`` is not numbers, has another shape, or a row is not finite or too
            large (the message names the first such row).
    """
    arr = as_floats(value, what, error=error)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise error(f"{what} must be n x 3 (or n x 2 for planar), got {arr.shape}")
    if arr.size and not float(np.abs(arr).max()) <= limit:
        if not np.all(np.isfinite(arr)):
            row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
            raise error(f"{what}[{row}] = {arr[row].tolist()} is not finite")
        row = int(np.flatnonzero(np.abs(arr).max(axis=1) > limit)[0])
        raise error(
            f"{what}[{row}] = {arr[row].tolist()} has a coordinate above {limit:.3g}, "
            "the largest accepted"
        )
    return arr


def as_point(
    value: ArrayLike | None,
    k: int,
    what: str = "object_origin",
    *,
    error: type[Exception] = InvalidInputError,
) -> NDArray[np.float64]:
    """``value`` as a finite k-vector (a reference point); the origin, zeros(k), when None.

    Every |coordinate| must be at most :data:`MAX_COORDINATE`.

    Raises:
        error: ``"{what} must be {k} finite numbers, got [...]"``.
    """
    if value is None:
        return np.zeros(k)
    o = as_floats(value, what, "a point", error=error).reshape(-1)
    if o.size != k or not float(np.abs(o).max(initial=0.0)) <= MAX_COORDINATE:
        if o.size == k and np.isfinite(o).all():
            raise error(
                f"{what} {o.tolist()} has a coordinate above {MAX_COORDINATE:.3g}, "
                "the largest accepted"
            )
        raise error(f"{what} must be {k} finite numbers, got {summary(o.tolist())}")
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
    Every |entry| must be at most :data:`MAX_MATRIX_ENTRY`.

    Args:
        value: Numbers, nested lists of numbers, or an integer or floating array.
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
    return require_bounded(arr, what, MAX_MATRIX_ENTRY, error=error)


def as_force_limit(value: object, what: str) -> float | NDArray[np.float64]:
    """A force limit or per-contact limits (f_min, f_max): numbers in [MIN_FORCE, MAX_FORCE].

    A scalar stays a float, anything else becomes a float array (its shape is the caller's
    to check).

    Raises:
        InvalidInputError: ``"{what} is not a number: ..."``, ``"{what} must be finite and > 0,
            got ..."`` or ``"{what} = x is outside [1e-30, 1e+30], the accepted range"``.
    """
    if is_real_number(value):
        x = float(value)  # type: ignore[arg-type]
        if not (math.isfinite(x) and x > 0):
            raise InvalidInputError(f"{what} must be finite and > 0, got {x}")
        return require_range(x, what, MIN_FORCE, MAX_FORCE)
    arr = as_floats(value, what)  # type: ignore[arg-type]
    if arr.size:
        if not (np.isfinite(arr).all() and arr.min() > 0):
            raise InvalidInputError(f"{what} must be finite and > 0, got {summary(arr.tolist())}")
        require_range(float(arr.min()), what, MIN_FORCE, MAX_FORCE)
        require_range(float(arr.max()), what, MIN_FORCE, MAX_FORCE)
    return arr


def require_number_fields(
    settings: Any, ranges: Mapping[str, tuple[float, float]] | None = None
) -> None:
    """Check a settings dataclass: every field a finite number, |x| ≤ :data:`REPRESENTABLE`.

    Args:
        settings: A dataclass instance whose fields are all numbers.
        ranges: Tighter ``(low, high)`` per field name, checked for positive values (a value
            ≤ 0 is left to the caller's own, older message).

    Raises:
        InvalidInputError: ``"{name} is not a number: ..."``, ``"{name} = x must be finite
            and at most 1e+30"`` or ``"{name} = x is outside [low, high], ..."``.
    """
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if not is_real_number(value):
            raise InvalidInputError(f"{f.name} is not a number: {summary(value)}")
        if not (math.isfinite(value) and abs(value) <= REPRESENTABLE):
            raise InvalidInputError(
                f"{f.name} = {value} must be finite and at most {REPRESENTABLE:.0e}"
            )
    for name, (low, high) in (ranges or {}).items():
        value = getattr(settings, name)
        if value > 0:
            require_range(value, name, low, high)
