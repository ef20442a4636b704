"""``prehensile batch`` into a results folder: a dataset on this process or a Dask cluster.

``prehensile batch DATA.jsonl --out DIR`` and ``prehensile batch FILE --configs Q --out DIR``
(``Q`` a ``.csv``, ``.npy`` or ``.parquet`` table) analyse every grasp into ``DIR``, one file
per partition; ``--workers N`` runs them on a local Dask cluster of N processes (loopback
only), ``--scheduler tcp://HOST:PORT`` on a running one. A rerun with the same ``--out``
resumes. On a terminal, a line on standard error shows the grasps done and the grasps per
second; the summary goes to standard output.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Any, TextIO

from ...errors import InvalidInputError, OutputError
from .driver import DatasetProgress, DatasetRun, analyse_dataset
from .labeller import LabelOptions
from .sources import read_dataset


def wants_folder(args: argparse.Namespace) -> bool:
    """Whether a ``batch`` command line asks for a dataset run into a results folder.

    It does when ``--out`` has no suffix or is a folder not named as a table (``.csv``,
    ``.jsonl``: such a name asks for one table, and a folder so named is refused as an
    output), the input is a ``.jsonl`` dataset, the table is Parquet, or Dask is asked for
    (``--workers``, ``--scheduler``).
    """
    return (
        args.out.suffix == ""
        or (args.out.is_dir() and args.out.suffix.lower() not in (".csv", ".jsonl"))
        or args.file.suffix.lower() == ".jsonl"
        or args.workers is not None
        or args.scheduler is not None
        or (args.configs is not None and args.configs.suffix.lower() == ".parquet")
    )


def run_batch_folder(args: argparse.Namespace) -> int:
    """Run ``prehensile batch`` into a results folder; returns the exit code (0).

    Raises:
        PrehensileError: for bad input (dataset, table, template, folder, options).
    """
    out: Path = args.out
    if out.suffix and not out.is_dir():
        raise OutputError(
            f"--out: {out} must end in .csv or .jsonl (one table of a grasp file's "
            "configurations), or name a folder without a suffix (a dataset's results, one file "
            "per partition)"
        )
    if args.workers is not None and args.scheduler is not None:
        raise InvalidInputError("give --workers N or --scheduler ADDRESS, not both")
    dataset = read_dataset(args.file, args.configs)
    options = LabelOptions(quality=not args.no_quality, metrics=not args.no_metrics)
    show = ProgressLine(sys.stderr) if sys.stderr.isatty() else None
    with _client(args.workers, args.scheduler) as client:
        run = analyse_dataset(
            dataset,
            out,
            client=client,
            partition_size=args.partition_size,
            file_format=args.format,
            options=options,
            progress=show,
        )
    if show is not None:
        show.end()
    sys.stdout.write(summary(run))
    return 0


def summary(run: DatasetRun) -> str:
    """The lines printed when a run ends."""
    workers = "1 process" if run.workers == 1 else f"{run.workers} Dask workers"
    lines = [
        f"{run.analysed} grasps analysed in {run.seconds:.1f} s "
        f"({run.grasps_per_second:.1f} grasps/s on {workers}), {run.errors} with an error",
        f"{run.partitions} partitions of {run.partition_size}: {run.written} written, "
        f"{run.resumed} already finished; wrote {run.folder}",
    ]
    return "\n".join(lines) + "\n"


class ProgressLine:
    """The progress callback of the command: one line on a terminal, rewritten each time."""

    def __init__(self, out: TextIO) -> None:
        self.out = out

    def __call__(self, p: DatasetProgress) -> None:
        """Rewrite the line: grasps done (resumed ones included), grasps/s, errors."""
        done = p.done + p.resumed
        self.out.write(
            f"\r{done}/{p.total} grasps ({100 * done / p.total:.0f} %), "
            f"{p.grasps_per_second:.1f} grasps/s, {p.errors} errors"
        )
        self.out.flush()

    def end(self) -> None:
        """End the line (the summary follows on standard output)."""
        self.out.write("\n")
        self.out.flush()


def _client(workers: int | None, scheduler: str | None) -> Any:
    """A context giving the Dask client of the options, or None for this process."""
    if workers is None and scheduler is None:
        return nullcontext(None)
    try:
        from .cluster import dask_client
    except ImportError:
        option = "--workers" if workers is not None else "--scheduler"
        raise InvalidInputError(
            f"{option} needs Dask: pip install 'prehensile[dask]' (dask, distributed, pyarrow)"
        ) from None
    return _Connection(dask_client(workers, scheduler), scheduler)


class _Connection:
    """The client context, a scheduler that cannot be reached said in one line."""

    def __init__(self, context: Any, scheduler: str | None) -> None:
        self.context, self.scheduler = context, scheduler

    def __enter__(self) -> Any:
        try:
            return self.context.__enter__()
        except (OSError, TimeoutError, ValueError) as exc:
            if self.scheduler is None:
                raise
            raise InvalidInputError(
                f"--scheduler: cannot reach a Dask scheduler at {self.scheduler} ({exc})"
            ) from None

    def __exit__(self, *exc: Any) -> Any:
        return self.context.__exit__(*exc)
