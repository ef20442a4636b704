"""Configuration tables of ``prehensile batch``: one joint configuration a row, checked.

Two formats:

- ``.csv`` (UTF-8, a byte-order mark allowed; lines starting with ``#`` skipped): an optional
  header naming the joints (any order, other columns ignored), then one row of numbers per
  configuration; without a header each row holds the actuated DoF in the hand's order.
- ``.npy`` (no pickles): a real array of integers or floats, one configuration a row (a 1-D
  array is one configuration).

Every value must be a finite real number. Each problem raises a
:class:`~prehensile.errors.SpecError` of one line naming the file and the row and column (CSV:
also the line) or the dtype. Rows are counted from 0, as the ``row`` column of the results.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from ..errors import SpecError

#: Widest CSV field read, in characters (a number needs far fewer).
MAX_FIELD = 1000
#: Array dtype kinds a configuration table may have: signed and unsigned integers, floats.
REAL_KINDS = "iuf"


def read_configs(path: str | os.PathLike[str], names: list[str]) -> list[np.ndarray]:
    """The configurations of a table, each a float vector in the order of ``names``.

    Args:
        path: A ``.csv`` or ``.npy`` file.
        names: The hand's actuated DoF, in order.

    Returns:
        One vector of ``len(names)`` finite floats per row; at least one.

    Raises:
        SpecError: one line naming the file and the row, column or dtype at fault.
    """
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such configurations file")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        data = _read_npy(path)
    elif suffix == ".csv":
        data = _read_csv(path, names)
    else:
        raise SpecError(f"{path}: --configs must be a .csv or .npy file")
    shape = data.shape
    data = np.atleast_2d(data)
    if data.ndim != 2 or (data.size and data.shape[1] != len(names)):
        raise SpecError(
            f"{path}: each configuration needs {len(names)} values {names}, got an array of "
            f"shape {shape}"
        )
    if data.shape[0] == 0 or data.size == 0:
        raise SpecError(f"{path}: no configurations")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        k, j = (int(i) for i in bad[0])
        raise SpecError(f"{path}: row {k}, column {names[j]}: {data[k, j]} is not a finite number")
    return list(data)


def _read_npy(path: Path) -> np.ndarray:
    """A .npy array of real numbers as floats: the header checked before any data is read."""
    fmt = np.lib.format
    try:
        with path.open("rb") as f:
            version = fmt.read_magic(f)
            header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape, _, dtype = header(f)
            available = os.fstat(f.fileno()).st_size - f.tell()
    except (ValueError, OSError, EOFError, SyntaxError) as exc:
        raise SpecError(f"{path}: not a .npy array ({first_line(exc)})") from None
    if dtype.names is not None or dtype.subdtype is not None or dtype.kind not in REAL_KINDS:
        raise SpecError(
            f"{path}: dtype {_dtype_name(dtype)}: a configuration table holds real numbers "
            "(integers or floats)"
        )
    if math.prod(shape) * dtype.itemsize > available:
        raise SpecError(f"{path}: the array of shape {shape} is truncated")
    if len(shape) > 2:
        raise SpecError(f"{path}: an array of shape {shape}; expected one configuration a row")
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise SpecError(f"{path}: not a .npy array ({first_line(exc)})") from None
    return np.asarray(data, dtype=float)


def _dtype_name(dtype: np.dtype) -> str:
    kinds = {"b": "bool", "c": "complex", "M": "datetime", "m": "timedelta", "O": "object"}
    if dtype.names is not None:
        return f"{dtype} (structured)"
    if dtype.kind in "US":
        return f"{dtype} (strings)"
    return f"{dtype} ({kinds.get(dtype.kind, 'not real numbers')})"


def csv_rows(path: Path) -> list[tuple[int, list[str]]]:
    """A configuration CSV's non-empty, non-comment rows with their line numbers.

    Raises:
        SpecError: naming the file, if it is not UTF-8, not CSV, unreadable or has no rows.
    """
    previous = csv.field_size_limit(MAX_FIELD)
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            rows = [(reader.line_num, r) for r in reader if r and not r[0].startswith("#")]
    except UnicodeDecodeError as exc:
        raise SpecError(
            f"{path}: not UTF-8 text (byte {exc.start}: {exc.object[exc.start : exc.start + 1]!r})"
        ) from None
    except csv.Error as exc:
        raise SpecError(f"{path}: not a CSV table ({first_line(exc)})") from None
    except OSError as exc:
        raise SpecError(f"{path}: cannot read ({exc.strerror or exc})") from None
    finally:
        csv.field_size_limit(previous)
    if not rows:
        raise SpecError(f"{path}: no configurations")
    return rows


def _read_csv(path: Path, names: list[str]) -> np.ndarray:
    rows = csv_rows(path)
    header = [h.strip() for h in rows[0][1]]
    columns = names
    order: list[int] = list(range(len(names)))
    if not is_number(header[0]):
        missing = [n for n in names if n not in header]
        if missing:
            raise SpecError(f"{path}: header lacks joints {missing}")
        twice = [n for n in names if header.count(n) > 1]
        if twice:
            raise SpecError(f"{path}: header names joint {twice[0]} twice")
        columns = header
        order = [header.index(n) for n in names]
        rows = rows[1:]
    out = []
    for k, (line, r) in enumerate(rows):
        if len(r) != len(columns):
            raise SpecError(
                f"{path}: row {k} (line {line}) has {len(r)} values, expected {len(columns)} "
                f"({', '.join(columns)})"
            )
        values = []
        for j in order:
            text = r[j].strip()
            try:
                values.append(float(text))
            except ValueError:
                raise SpecError(
                    f"{path}: row {k} (line {line}), column {columns[j]}: {short_text(text)} is "
                    "not a number"
                ) from None
        out.append(values)
    return np.array(out, dtype=float) if out else np.zeros((0, len(names)))


def is_number(text: str) -> bool:
    """Whether ``float`` reads ``text`` (a CSV header cell that is a number starts the data)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def short_text(text: str, limit: int = 40) -> str:
    """``text`` quoted, cut to ``limit`` characters, for a one-line message."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


def first_line(exc: BaseException, limit: int = 120) -> str:
    """The first line of an exception's message, cut to ``limit`` characters."""
    lines = str(exc).strip().splitlines()
    line = lines[0] if lines else type(exc).__name__
    return line if len(line) <= limit else line[:limit] + "..."
