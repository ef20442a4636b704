"""Tables of configurations for a grasp dataset: CSV, NPY or Parquet, a bad row kept as such.

Unlike the tables of ``prehensile batch FILE --configs Q --out R.csv`` (:mod:`..configs`), where
one bad value refuses the whole table, a dataset's table reads every row it can: a row with a
value that is not a number, or with too few or too many values, becomes a row with a problem
(reported in that grasp's results row); a NaN or an infinity is read as such and refused when
the grasp is built. Only what makes the whole table unreadable raises a
:class:`~prehensile.errors.SpecError`: a missing file, a format that is not a table of real
numbers, a header without the hand's joints, a width other than the hand's DoF.

- ``.csv`` (UTF-8; lines starting with ``#`` skipped): an optional header naming the joints
  (any order, other columns ignored), then one configuration a row;
- ``.npy`` (no pickles): a real 2-D array, one configuration a row (1-D: one configuration);
- ``.parquet`` (pyarrow): one column per joint, named after it (other columns ignored); a
  null is read as NaN.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import SpecError
from ..configs import csv_rows, first_line, is_number, short_text

#: Array dtype kinds a configuration table may have: signed and unsigned integers, floats.
REAL_KINDS = "iuf"
#: The table formats, by file suffix.
TABLE_SUFFIXES = (".csv", ".npy", ".parquet")


@dataclass(frozen=True)
class ConfigTable:
    """The configurations of a table, one row per grasp.

    Attributes:
        path: The file.
        values: rows x DoF floats in the hand's joint order (NaN where a row has a problem).
        lines: Each row's place in the file, for messages: its line (CSV) or row number.
        problems: Each row's problem (not a number, wrong width), or None.
        place: What ``lines`` count: ``"line"`` (CSV, from 1) or ``"row"`` (from 0).
    """

    path: Path
    values: np.ndarray
    lines: tuple[int, ...]
    problems: tuple[str | None, ...]
    place: str = "row"

    def __len__(self) -> int:
        return int(self.values.shape[0])


def read_table(path: str | os.PathLike[str], names: list[str]) -> ConfigTable:
    """Read a table of configurations for a hand with actuated DoF ``names``.

    Raises:
        SpecError: naming the file, for a table that cannot be read at all.
    """
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such configurations file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return _read_csv(path, names)
    if suffix == ".npy":
        values = _read_npy(path, names)
    elif suffix == ".parquet":
        values = _read_parquet(path, names)
    else:
        raise SpecError(f"{path}: a configurations table is a {', '.join(TABLE_SUFFIXES)} file")
    n = values.shape[0]
    if n == 0:
        raise SpecError(f"{path}: no configurations")
    return ConfigTable(path, values, tuple(range(n)), (None,) * n)


def _read_npy(path: Path, names: list[str]) -> np.ndarray:
    try:
        data = np.load(path, allow_pickle=False, mmap_mode="r")
    except (ValueError, OSError, EOFError) as exc:
        raise SpecError(f"{path}: not a .npy array ({first_line(exc)})") from None
    dtype = data.dtype
    if dtype.names is not None or dtype.kind not in REAL_KINDS:
        raise SpecError(
            f"{path}: dtype {dtype}: a configuration table holds real numbers (integers or floats)"
        )
    array = np.array(np.atleast_2d(data), dtype=float)
    if array.ndim != 2 or array.shape[1] != len(names):
        raise SpecError(
            f"{path}: each configuration needs {len(names)} values {names}, got an array of "
            f"shape {data.shape}"
        )
    return array


def _read_parquet(path: Path, names: list[str]) -> np.ndarray:
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise SpecError(
            f"{path}: reading Parquet needs pyarrow: pip install 'prehensile[dask]'"
        ) from None
    try:
        schema = pq.read_schema(path)
    except Exception as exc:  # pyarrow raises its own ArrowInvalid, OSError, ...
        raise SpecError(f"{path}: not a Parquet file ({first_line(exc)})") from None
    missing = [n for n in names if n not in schema.names]
    if missing:
        raise SpecError(f"{path}: no column for joints {missing} (columns: {schema.names})")
    table = pq.read_table(path, columns=names)
    columns = []
    for name in names:
        column = table.column(name)
        try:
            columns.append(np.asarray(column.to_numpy(zero_copy_only=False), dtype=float))
        except (TypeError, ValueError):
            raise SpecError(
                f"{path}: column {name} holds {column.type}, not real numbers"
            ) from None
    return np.column_stack(columns) if columns else np.zeros((table.num_rows, 0))


def _read_csv(path: Path, names: list[str]) -> ConfigTable:
    rows = csv_rows(path)
    header = [h.strip() for h in rows[0][1]]
    columns, order = names, list(range(len(names)))
    if not is_number(header[0]):
        missing = [n for n in names if n not in header]
        if missing:
            raise SpecError(f"{path}: header lacks joints {missing}")
        twice = [n for n in names if header.count(n) > 1]
        if twice:
            raise SpecError(f"{path}: header names joint {twice[0]} twice")
        columns, order = header, [header.index(n) for n in names]
        rows = rows[1:]
    if not rows:
        raise SpecError(f"{path}: no configurations")
    values = np.full((len(rows), len(names)), np.nan)
    problems: list[str | None] = []
    for k, (_, r) in enumerate(rows):
        problem = None
        if len(r) != len(columns):
            problem = f"{len(r)} values, expected {len(columns)} ({', '.join(columns)})"
        else:
            for i, j in enumerate(order):
                text = r[j].strip()
                try:
                    values[k, i] = float(text)
                except ValueError:
                    problem = f"column {columns[j]}: {short_text(text)} is not a number"
                    break
        problems.append(problem)
    return ConfigTable(path, values, tuple(line for line, _ in rows), tuple(problems), place="line")
