"""Grasp datasets as input: a JSONL file of grasp files, or a template and a configurations table.

Two kinds, both read by :func:`read_dataset`:

- **grasp files, one per line** (``.jsonl``): each non-blank line is one grasp file's mapping in
  JSON (the schema of :mod:`prehensile.outputs.grasp_file`), its hand by name or by a path
  relative to the JSONL file. A line is read as the grasp file ``FILE:LINE``, which is how its
  errors are named. Blank lines are skipped and get no id.
- **a template and a table** (``FILE.yaml`` and ``--configs Q.csv|.npy|.parquet``): one grasp
  file and one configuration per table row; the contacts ride with their links (a contact
  given at the template's ``q`` keeps its position and normal in its link's frame at every
  row, :func:`~prehensile.carry_contacts`). The template is checked whole before anything
  runs: it defines every row.

A dataset is cut into partitions of consecutive grasps, each a small picklable object (the
lines' bytes, or the rows' configurations and the template), so that a worker needs no access
to the dataset's files (only to hand files given by path). Grasps are numbered from 0 in file
order: the results' ``id``. The dataset's SHA-256 (of both files for a template) identifies it
when a run resumes.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Container, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from ...errors import InvalidInputError, SpecError
from ...numerics.validation import summary
from ..document_loader import MAX_FILE_BYTES
from ..grasp_builder import build_grasp
from ..grasp_file import GraspSpec, load_spec
from .tables import TABLE_SUFFIXES, read_table

#: Longest line of a JSONL dataset: the largest grasp file (:data:`MAX_FILE_BYTES`).
MAX_LINE_BYTES = MAX_FILE_BYTES
#: Bytes read at a time while hashing.
READ_BLOCK = 1 << 20


@dataclass(frozen=True)
class SpecLines:
    """A partition of a JSONL dataset: consecutive non-blank lines, each one grasp file.

    Attributes:
        index: The partition's number.
        first: The id of its first grasp.
        source: The dataset file (absolute): relative hand paths resolve against its folder.
        lines: (line number from 1, the line's bytes) per grasp; empty bytes for a line too
            long to read.
    """

    index: int
    first: int
    source: str
    lines: tuple[tuple[int, bytes], ...]

    def __len__(self) -> int:
        return len(self.lines)


@dataclass(frozen=True)
class Template:
    """The grasp file of a template dataset, checked.

    Attributes:
        key: The SHA-256 of the file: a worker builds the template's hand and carried
            contacts once per key.
        spec: The grasp file, validated.
    """

    key: str
    spec: GraspSpec


@dataclass(frozen=True)
class ConfigRows:
    """A partition of a template dataset: consecutive rows of its table.

    Attributes:
        index: The partition's number.
        first: The id of its first grasp.
        template: The template every row is a configuration of.
        table: The table file, for messages.
        values: rows x DoF configurations (hand's joint order).
        lines: Each row's place in the table (``place``: a CSV line, or a row from 0).
        problems: Each row's reading problem, or None.
        place: ``"line"`` or ``"row"``.
    """

    index: int
    first: int
    template: Template
    table: str
    values: np.ndarray
    lines: tuple[int, ...]
    problems: tuple[str | None, ...]
    place: str

    def __len__(self) -> int:
        return int(self.values.shape[0])


#: One partition of either kind.
Partition = SpecLines | ConfigRows


class GraspDataset:
    """A dataset of grasps: how many, which files, and its partitions.

    Attributes:
        kind: ``"jsonl"`` or ``"template"``.
        path: The JSONL file, or the template's grasp file.
        configs: The table of a template dataset, else None.
        count: Number of grasps.
        sha256: The content's hash (of both files for a template dataset).
    """

    kind: str
    path: Path
    configs: Path | None
    count: int
    sha256: str

    def partitions(self, size: int, skip: Container[int] = ()) -> Iterator[Partition]:
        """The partitions of ``size`` consecutive grasps (the last may be shorter), in order.

        Args:
            size: Grasps per partition.
            skip: Partition numbers not to make (finished ones); they are still counted.
        """
        raise NotImplementedError

    def partition_count(self, size: int) -> int:
        """How many partitions of ``size`` grasps the dataset has."""
        return -(-self.count // size)

    def describe(self) -> dict[str, Any]:
        """What identifies the dataset in a results folder's manifest."""
        return {
            "kind": self.kind,
            "path": str(self.path),
            "configs": None if self.configs is None else str(self.configs),
            "grasps": self.count,
            "sha256": self.sha256,
        }

    def inputs(self) -> list[tuple[str, Path]]:
        """The dataset's files as (what, path) pairs, that no output may overwrite."""
        out = [("the dataset", self.path)]
        if self.configs is not None:
            out.append(("the configurations", self.configs))
        return out


class JsonlDataset(GraspDataset):
    """A JSONL file of grasp files, one per non-blank line (read once on creation to count)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.kind = "jsonl"
        self.path = Path(os.path.abspath(path))
        self.configs = None
        if not self.path.is_file():
            raise SpecError(f"{path}: no such dataset file")
        digest = hashlib.sha256()
        count = 0
        try:
            with self.path.open("rb") as f:
                for _, line in _lines(f, digest):
                    count += line is not None
        except OSError as exc:
            raise SpecError(f"{path}: cannot read ({exc.strerror or exc})") from None
        if count == 0:
            raise SpecError(f"{path}: no grasps (every line is blank)")
        self.count = count
        self.sha256 = digest.hexdigest()

    def partitions(self, size: int, skip: Container[int] = ()) -> Iterator[SpecLines]:
        """The partitions of ``size`` consecutive grasps, in order (see the base class)."""
        chunk: list[tuple[int, bytes]] = []
        index = first = 0
        with self.path.open("rb") as f:
            for number, line in _lines(f, None):
                if line is None:
                    continue
                chunk.append((number, line))
                if len(chunk) == size:
                    if index not in skip:
                        yield SpecLines(index, first, str(self.path), tuple(chunk))
                    index, first, chunk = index + 1, first + size, []
        if chunk and index not in skip:
            yield SpecLines(index, first, str(self.path), tuple(chunk))


class TemplateDataset(GraspDataset):
    """One grasp file and a table of configurations (the template is checked on creation)."""

    def __init__(self, template: str | os.PathLike[str], configs: str | os.PathLike[str]) -> None:
        self.kind = "template"
        self.path = Path(os.path.abspath(template))
        self.configs = Path(os.path.abspath(configs))
        if self.configs.suffix.lower() not in TABLE_SUFFIXES:
            raise SpecError(
                f"{configs}: a configurations table is a {', '.join(TABLE_SUFFIXES)} file"
            )
        spec = load_spec(self.path)
        hand = build_grasp(spec).hand  # the template builds, or nothing runs
        self.table = read_table(self.configs, list(hand.joint_names))
        digest = hashlib.sha256()
        key = _file_hash(self.path)
        digest.update(key.encode())
        digest.update(_file_hash(self.configs).encode())
        self.template = Template(key, spec)
        self.count = len(self.table)
        self.sha256 = digest.hexdigest()

    def partitions(self, size: int, skip: Container[int] = ()) -> Iterator[ConfigRows]:
        """The partitions of ``size`` consecutive rows, in order (see the base class)."""
        t = self.table
        for index, start in enumerate(range(0, self.count, size)):
            if index in skip:
                continue
            stop = min(start + size, self.count)
            yield ConfigRows(
                index,
                start,
                self.template,
                str(self.configs),
                np.array(t.values[start:stop]),
                t.lines[start:stop],
                t.problems[start:stop],
                t.place,
            )


def read_dataset(
    path: str | os.PathLike[str], configs: str | os.PathLike[str] | None = None
) -> GraspDataset:
    """Open a grasp dataset: a ``.jsonl`` of grasp files, or a grasp file and a table.

    Args:
        path: A ``.jsonl`` file of grasp files (one per line), or a grasp file (``.yaml``,
            ``.yml``, ``.json``) when ``configs`` is given.
        configs: A table of configurations (``.csv``, ``.npy``, ``.parquet``) for the grasp
            file ``path``.

    Returns:
        The dataset (counted, hashed; a template is checked by building its grasp).

    Raises:
        SpecError: for a missing or unreadable file, a template that does not build, a table
            that cannot be read at all (a bad row is not an error here: it is reported in its
            results row).
        InvalidInputError: for a path that is not a str or os.PathLike.
    """
    for name, value in (("path", path), ("configs", configs)):
        if not (isinstance(value, str | os.PathLike) or (name == "configs" and value is None)):
            raise InvalidInputError(f"{name} must be a file path, got {summary(value)}")
    p = Path(path)
    if configs is None:
        if p.suffix.lower() != ".jsonl":
            raise SpecError(
                f"{path}: a dataset is a .jsonl file of grasp files, or a grasp file with a "
                "table of configurations (--configs)"
            )
        return JsonlDataset(p)
    if p.suffix.lower() == ".jsonl":
        raise SpecError(f"{path}: a .jsonl dataset holds its configurations; drop --configs")
    return TemplateDataset(p, configs)


def _lines(f: BinaryIO, digest: Any) -> Iterator[tuple[int, bytes | None]]:
    """(line number, the line's bytes without its end) per line; None for a blank line.

    A line longer than :data:`MAX_LINE_BYTES` is not kept: it gives empty bytes (read as a
    grasp that failed). ``digest`` (hashlib), if given, is fed every byte read.
    """
    number = 0
    while True:
        raw = f.readline(MAX_LINE_BYTES + 1)
        if not raw:
            return
        number += 1
        if digest is not None:
            digest.update(raw)
        if len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
            while raw and not raw.endswith(b"\n"):  # the rest of the line, in pieces
                raw = f.readline(READ_BLOCK)
                if digest is not None:
                    digest.update(raw)
            yield number, b""
            continue
        line = raw.rstrip(b"\r\n")
        yield number, (line if line.strip() else None)


def _file_hash(path: Path) -> str:
    digest = hashlib.sha256()
    try:
        with path.open("rb") as f:
            while block := f.read(READ_BLOCK):
                digest.update(block)
    except OSError as exc:
        raise SpecError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return digest.hexdigest()
