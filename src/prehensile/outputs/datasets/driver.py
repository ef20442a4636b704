"""Analysing a grasp dataset into a results folder: :func:`analyse_dataset`.

One process, or a Dask cluster: with ``client`` (a ``distributed.Client``) the partitions go
to its workers, a bounded number in flight, and each partition's results file (encoded by the
worker) comes back to this process, which writes it (:class:`~.writer.ResultsFolder`): the
workers need no access to the results folder, and a partition is written once, whichever
worker computed it and however many times Dask ran it after losing a worker. Without a client
nothing of Dask is imported.

Both ways give the same rows: a row depends on its grasp alone (no warm start from a
neighbour), and the partitions are the same.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import InvalidInputError
from ...numerics.validation import summary
from .labeller import GraspLabeller, LabelledPartition, LabelOptions
from .sources import GraspDataset
from .writer import FORMATS, MANIFEST, ResultsFolder, manifest_for

#: Grasps per partition unless given. A partition should cost much more than Dask's
#: per-task overhead, and be small enough to balance the workers and lose little when one
#: dies. ``benchmarks/bench_datasets.py`` measures the overhead at about 18 ms of a worker's
#: time (a fit of runs at 2 to 128 grasps per partition, 2 shared cores) against 3-7 ms a
#: grasp: at 200 grasps it is 1-3 % of a partition's time.
DEFAULT_PARTITION_SIZE = 200
#: Partitions in flight per worker thread: enough to keep a worker busy while its last
#: result travels back, few enough to bound the memory the driver and workers hold.
IN_FLIGHT_PER_THREAD = 2


@dataclass(frozen=True)
class DatasetProgress:
    """How far a run is, passed to the ``progress`` callback after each partition.

    Attributes:
        done: Grasps analysed by this run so far.
        total: Grasps of the dataset.
        resumed: Grasps of partitions found finished (skipped).
        errors: Rows with an error among those analysed.
        seconds: Wall time since the run started working.
    """

    done: int
    total: int
    resumed: int
    errors: int
    seconds: float

    @property
    def grasps_per_second(self) -> float:
        """Grasps analysed per second of wall time (0 before the first partition)."""
        return self.done / self.seconds if self.seconds > 0 else 0.0


@dataclass(frozen=True)
class DatasetRun:
    """What a run of :func:`analyse_dataset` did.

    Attributes:
        folder: The results folder.
        grasps: Grasps of the dataset.
        partitions: Partitions of the dataset.
        partition_size: Grasps per partition.
        written: Partitions written by this run.
        resumed: Partitions found finished and skipped.
        analysed: Grasps analysed by this run.
        errors: Rows with an error written by this run.
        seconds: Wall time of the run's work (after the folder was opened).
        workers: Dask workers (threads) the run used; 1 for the single-process run.
        removed: Temporary files of a killed run removed from the folder.
    """

    folder: Path
    grasps: int
    partitions: int
    partition_size: int
    written: int
    resumed: int
    analysed: int
    errors: int
    seconds: float
    workers: int
    removed: tuple[str, ...] = field(default=())

    @property
    def grasps_per_second(self) -> float:
        """Grasps analysed per second by this run."""
        return self.analysed / self.seconds if self.seconds > 0 else 0.0


def analyse_dataset(
    dataset: GraspDataset,
    out: str | os.PathLike[str],
    *,
    client: Any = None,
    partition_size: int | None = None,
    file_format: str = "parquet",
    options: LabelOptions | None = None,
    progress: Callable[[DatasetProgress], None] | None = None,
) -> DatasetRun:
    """Analyse every grasp of a dataset into a results folder, resuming a killed run.

    Args:
        dataset: The grasps (:func:`~prehensile.outputs.datasets.read_dataset`).
        out: The results folder: new, empty, or a folder of an earlier run of the same
            dataset and settings, which is resumed (its finished partitions are kept).
        client: A ``distributed.Client`` to run the partitions on its workers; None runs
            them in this process.
        partition_size: Grasps per partition; by default the resumed folder's, else
            :data:`DEFAULT_PARTITION_SIZE`.
        file_format: ``"parquet"`` (needs pyarrow) or ``"jsonl"``.
        options: What each analysis computes (:class:`LabelOptions`).
        progress: Called after each partition is written, with a :class:`DatasetProgress`.

    Returns:
        A :class:`DatasetRun`; the rows are read back with
        :func:`~prehensile.outputs.datasets.read_results`.

    Raises:
        InvalidInputError: for a partition size that is not a positive integer, an unknown
            format, or an argument of the wrong type (out, options, progress).
        OutputError: for a folder that cannot be written, or holds another run's results.
    """
    if not isinstance(dataset, GraspDataset):
        raise InvalidInputError(f"dataset must be a GraspDataset, got {type(dataset).__name__}")
    if not isinstance(out, str | os.PathLike):
        raise InvalidInputError(f"out must be a folder path, got {summary(out)}")
    if not isinstance(file_format, str) or file_format not in FORMATS:
        raise InvalidInputError(
            f"file_format must be one of {list(FORMATS)}, got {summary(file_format)}"
        )
    if options is not None and not isinstance(options, LabelOptions):
        raise InvalidInputError(f"options must be LabelOptions, got {summary(options)}")
    if progress is not None and not callable(progress):
        raise InvalidInputError(f"progress must be a callable or None, got {summary(progress)}")
    options = LabelOptions() if options is None else options
    size = _partition_size(partition_size, Path(out))
    count = dataset.partition_count(size)
    manifest = manifest_for(dataset.describe(), size, count, file_format, options.to_dict())
    folder = ResultsFolder(out, manifest)
    try:
        done = folder.finished()
        resumed = sum(min(size, dataset.count - k * size) for k in done if k < count)
        tally = _Tally(dataset.count, resumed, time.perf_counter(), progress)
        parts = dataset.partitions(size, skip=done)

        def write(result: LabelledPartition) -> None:
            folder.write(result.index, result.data)
            tally.add(result)

        if client is None or len(done) >= count:  # nothing left for a cluster to do
            workers = 1 if client is None else sum(client.nthreads().values())
            labeller = GraspLabeller(options)
            for part in parts:
                write(labeller.encoded(part, file_format))
        else:
            from .cluster import run_partitions  # Dask is imported here only

            workers = run_partitions(
                client, parts, options, file_format, write, IN_FLIGHT_PER_THREAD
            )
    finally:
        folder.close()
    return DatasetRun(
        folder=folder.path,
        grasps=dataset.count,
        partitions=count,
        partition_size=size,
        written=tally.partitions,
        resumed=len(done),
        analysed=tally.done,
        errors=tally.errors,
        seconds=time.perf_counter() - tally.start,
        workers=workers,
        removed=tuple(folder.removed),
    )


class _Tally:
    """Counts of a run, reported to the progress callback."""

    def __init__(
        self,
        total: int,
        resumed: int,
        start: float,
        progress: Callable[[DatasetProgress], None] | None,
    ) -> None:
        self.total, self.resumed, self.start, self.progress = total, resumed, start, progress
        self.done = self.errors = self.partitions = 0

    def add(self, result: LabelledPartition) -> None:
        self.done += result.grasps
        self.errors += result.errors
        self.partitions += 1
        if self.progress is not None:
            seconds = time.perf_counter() - self.start
            self.progress(
                DatasetProgress(self.done, self.total, self.resumed, self.errors, seconds)
            )


def _partition_size(given: int | None, out: Path) -> int:
    """The partition size given, else the resumed folder's, else the default."""
    if given is not None:
        if isinstance(given, bool) or not isinstance(given, int) or given < 1:
            raise InvalidInputError(f"partition_size must be a positive integer, got {given!r}")
        return given
    try:
        size = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["partition_size"]
    except (OSError, ValueError, KeyError, TypeError):
        return DEFAULT_PARTITION_SIZE
    return size if isinstance(size, int) and size >= 1 else DEFAULT_PARTITION_SIZE
