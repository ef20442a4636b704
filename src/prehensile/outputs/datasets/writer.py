"""A results folder: one file per partition, each written whole or not at all, and resumable.

The folder holds

- ``_manifest.json``: what the results are of (the dataset's hash and size, the partition size,
  the format, the analysis options, the columns, prehensile's version), written first;
- ``part-000000.parquet`` (or ``.jsonl``) ...: partition k's rows, grasps k·size to
  (k + 1)·size − 1, in id order.

Each partition is written to a temporary file beside its final name (``.part-*.tmp``),
flushed to disk and renamed: a partition file that exists is complete, whatever was killed
when. A run into a folder that holds a manifest resumes it: the partitions whose files exist
are skipped, and temporary files left by a killed run are removed; a manifest of anything
else (another dataset, partition size, format or options) is refused, as is a folder that
holds other files. One run writes to a folder at a time (a lock on the manifest).

Files starting with ``_`` or ``.`` are ignored by pyarrow's datasets, so the folder reads as one
table: ``pyarrow.parquet.read_table(folder)``, or :func:`read_results` for the rows.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import tempfile
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any

from ...errors import OutputError, SpecError
from .rows import COLUMN_NAMES, COLUMNS

#: The manifest's file name.
MANIFEST = "_manifest.json"
#: Result formats and their file suffixes.
FORMATS = {"parquet": ".parquet", "jsonl": ".jsonl"}
#: What a manifest is (its ``format`` entry), and its layout's version.
MANIFEST_KIND = "prehensile-dataset-results"
MANIFEST_VERSION = 1
_PART = re.compile(r"part-(\d{6})\.(parquet|jsonl)")
_TEMPORARY = re.compile(r"\.(part-\d{6}\.(parquet|jsonl)|_manifest\.json)\..*\.tmp")


def part_name(index: int, file_format: str) -> str:
    """The file name of partition ``index``."""
    return f"part-{index:06d}{FORMATS[file_format]}"


def manifest_for(
    dataset: dict[str, Any], partition_size: int, partitions: int, file_format: str, options: Any
) -> dict[str, Any]:
    """The manifest of a run: what must match for a later run to resume it."""
    return {
        "format": MANIFEST_KIND,
        "version": MANIFEST_VERSION,
        "prehensile": version("prehensile"),
        "dataset": dataset,
        "partition_size": partition_size,
        "partitions": partitions,
        "file_format": file_format,
        "options": options,
        "columns": list(COLUMN_NAMES),
    }


class ResultsFolder:
    """A results folder opened for a run (checked, locked; see the module docstring).

    Attributes:
        path: The folder.
        manifest: What it holds results of.
        file_format: ``"parquet"`` or ``"jsonl"``.
        removed: Temporary files of an earlier, killed run that were removed on opening.
    """

    def __init__(self, path: str | os.PathLike[str], manifest: dict[str, Any]) -> None:
        self.path = Path(path)
        self.manifest = manifest
        self.file_format = str(manifest["file_format"])
        if self.file_format not in FORMATS:
            raise OutputError(f"--format: {self.file_format!r} is not one of {list(FORMATS)}")
        if self.file_format == "parquet":
            _arrow_schema()  # pyarrow is there before any work is done
        self._umask = _umask()
        self._prepare()
        self._lock = _lock(self.path / MANIFEST)
        self.removed = self._clean()

    def finished(self) -> set[int]:
        """The partitions whose files exist (complete, since each is renamed when whole)."""
        suffix = FORMATS[self.file_format]
        return {
            int(m.group(1))
            for p in self.path.iterdir()
            if (m := _PART.fullmatch(p.name)) and p.suffix == suffix
        }

    def write(self, index: int, data: bytes) -> Path:
        r"""Write partition ``index``'s file (its rows :func:`encode`\ d) atomically.

        Returns:
            The file written.

        Raises:
            OutputError: naming the file if it cannot be written (a full disk, ...).
        """
        return self._atomic(part_name(index, self.file_format), data)

    def close(self) -> None:
        """Release the folder's lock."""
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def _prepare(self) -> None:
        """Create the folder, or check that it is one of this run's (its manifest)."""
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"--out: {p} is not a folder; results go to a folder")
        if not p.exists():
            if not p.parent.is_dir():
                raise OutputError(f"--out: folder {p.parent} does not exist")
            try:
                p.mkdir()
            except OSError as exc:
                raise OutputError(f"--out: cannot create {p} ({exc.strerror})") from None
        manifest = p / MANIFEST
        if manifest.is_file():
            try:
                old = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise OutputError(f"--out: {manifest} cannot be read ({exc})") from None
            _compare(p, old, self.manifest)
            return
        others = [q.name for q in p.iterdir() if not _TEMPORARY.fullmatch(q.name)]
        if others:
            raise OutputError(
                f"--out: {p} holds {others[0]!r} and no {MANIFEST}: give a new or empty folder"
            )
        text = json.dumps(self.manifest, indent=2, allow_nan=False) + "\n"
        self._atomic(MANIFEST, text.encode())

    def _clean(self) -> list[str]:
        removed = []
        for q in self.path.iterdir():
            if _TEMPORARY.fullmatch(q.name):
                q.unlink(missing_ok=True)
                removed.append(q.name)
        return removed

    def _atomic(self, name: str, data: bytes) -> Path:
        target = self.path / name
        try:
            fd, tmp = tempfile.mkstemp(dir=self.path, prefix=f".{name}.", suffix=".tmp")
        except OSError as exc:
            raise OutputError(f"--out: cannot write {target} ({exc.strerror})") from None
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o666 & ~self._umask)
            os.replace(tmp, target)
            _sync_folder(self.path)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            raise OutputError(f"--out: cannot write {target} ({exc.strerror})") from None
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return target


def encode(rows: Sequence[dict[str, Any]], file_format: str) -> bytes:
    """Rows as the bytes of one partition file, Parquet or JSON lines.

    Parquet has the schema of :data:`~.rows.COLUMNS`, their descriptions in its metadata. A
    worker encodes its partition, so that the driver only writes bytes.
    """
    if file_format == "jsonl":
        return "".join(json.dumps(r, allow_nan=False) + "\n" for r in rows).encode()
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(list(rows), schema=_arrow_schema())
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return bytes(sink.getvalue().to_pybytes())


def read_results(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a results folder's finished partitions, in id order.

    Raises:
        SpecError: if ``path`` is not a results folder (no manifest).
    """
    folder = Path(path)
    manifest = folder / MANIFEST
    if not manifest.is_file():
        raise SpecError(f"{folder}: not a results folder (no {MANIFEST})")
    file_format = json.loads(manifest.read_text(encoding="utf-8"))["file_format"]
    rows: list[dict[str, Any]] = []
    for p in sorted(folder.iterdir()):
        if not (_PART.fullmatch(p.name) and p.suffix == FORMATS[file_format]):
            continue
        if file_format == "parquet":
            import pyarrow.parquet as pq

            rows.extend(pq.read_table(p).to_pylist())
        else:
            with p.open(encoding="utf-8") as f:
                rows.extend(json.loads(line) for line in f if line.strip())
    rows.sort(key=lambda r: int(r["id"]))
    return rows


def _arrow_schema() -> Any:
    try:
        import pyarrow as pa
    except ImportError:
        raise OutputError(
            "--format parquet needs pyarrow: pip install 'prehensile[dask]', or write "
            "--format jsonl"
        ) from None
    types = {
        "int64": pa.int64(),
        "int32": pa.int32(),
        "double": pa.float64(),
        "bool": pa.bool_(),
        "string": pa.string(),
        "list<double>": pa.list_(pa.float64()),
    }
    return pa.schema([pa.field(n, types[t], metadata={"description": d}) for n, t, d in COLUMNS])


def _compare(folder: Path, old: Any, new: dict[str, Any]) -> None:
    """Refuse a manifest of another run, naming the first entry that differs."""
    if not isinstance(old, dict) or old.get("format") != MANIFEST_KIND:
        raise OutputError(f"--out: {folder / MANIFEST} is not a prehensile results manifest")
    for key in ("prehensile", "partition_size", "file_format", "options", "columns"):
        if old.get(key) != new[key]:
            raise _other_run(folder, key, old.get(key), new[key])
    for key in ("sha256", "grasps", "kind"):
        was, now = (old.get("dataset") or {}).get(key), new["dataset"][key]
        if was != now:
            raise _other_run(folder, f"dataset {key}", was, now)


def _other_run(folder: Path, what: str, was: Any, now: Any) -> OutputError:
    return OutputError(
        f"--out: {folder} holds results of another run ({what}: {was} there, {now} now); "
        "give another folder, or the same options to resume it"
    )


def _lock(path: Path) -> int | None:
    """An exclusive lock on the manifest for the run, or OutputError if another run holds it."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError as exc:
        raise OutputError(f"--out: cannot open {path} ({exc.strerror})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise OutputError(
                f"--out: another run is writing to {path.parent}; wait for it to end"
            ) from None
        return None  # a file system without locks: one run at a time is the user's to keep
    return fd


def _sync_folder(folder: Path) -> None:
    """Flush the folder's entries (the rename) to disk, where the system allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
