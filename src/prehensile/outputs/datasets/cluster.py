"""The Dask side of a dataset run: the worker plugin, the task, and the clients the CLI makes.

Imported only when a run is given a client (``pip install 'prehensile[dask]'`` installs dask,
distributed and pyarrow); ``import prehensile`` never imports it.

- :class:`LabellerPlugin` is registered on every worker (and on those that join later, e.g. a
  worker restarted after it was killed). On setup it loads the compiled kernels (numba's
  cache, :func:`~.labeller.warm_up`); each worker thread then keeps one
  :class:`~.labeller.GraspLabeller`, so a hand is loaded once per worker thread, not per grasp.
- :func:`label_partition` is the task: one partition in, its results file's bytes out (the
  worker encodes them, so that the driver only writes).
- :func:`run_partitions` submits the partitions with a bounded number in flight and hands each
  partition's result to the caller as it completes. A worker that dies (killed, out of memory)
  takes its tasks with it; the scheduler runs them again elsewhere (up to
  ``distributed.scheduler.allowed-failures`` times per task), and each future completes once.
"""

from __future__ import annotations

import logging
import threading
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from distributed import Client, LocalCluster, WorkerPlugin, as_completed, get_worker

from ...errors import InvalidInputError
from .labeller import GraspLabeller, LabelledPartition, LabelOptions, warm_up
from .sources import Partition

#: The name the plugin is registered under on the workers.
PLUGIN_NAME = "prehensile-labeller"
#: The interface a LocalCluster listens on: loopback only, nothing reachable from outside.
LOOPBACK = "127.0.0.1"
#: Seconds to reach a scheduler given by address before giving up.
CONNECT_TIMEOUT = 20.0


class LabellerPlugin(WorkerPlugin):
    """Per worker: the compiled kernels loaded on setup, one labeller per thread.

    Attributes:
        options: What each analysis computes.
        warm_up_seconds: Seconds the worker took to load the kernels (set on setup).
        labellers: The labellers of the worker's threads (their ``hands_loaded`` counts).
    """

    def __init__(self, options: LabelOptions) -> None:
        self.options = options
        self.warm_up_seconds = 0.0
        self.labellers: list[GraspLabeller] = []
        self._local: threading.local | None = None
        self._lock: threading.Lock | None = None

    def setup(self, worker: Any) -> None:
        """Load the kernels and make the per-thread store (a worker calls it on start)."""
        self._local = threading.local()
        self._lock = threading.Lock()
        self.warm_up_seconds = warm_up()

    def labeller(self) -> GraspLabeller:
        """This thread's labeller, made on first use (all of them are in ``labellers``)."""
        if self._local is None or self._lock is None:
            self.setup(None)
        assert self._local is not None and self._lock is not None
        labeller = getattr(self._local, "labeller", None)
        if labeller is None:
            labeller = GraspLabeller(self.options)
            self._local.labeller = labeller
            with self._lock:
                self.labellers.append(labeller)
        return labeller


def label_partition(part: Partition, file_format: str) -> LabelledPartition:
    """The task run on a worker: the partition's results file, by the worker's labeller."""
    plugin: Any = get_worker().plugins[PLUGIN_NAME]
    result: LabelledPartition = plugin.labeller().encoded(part, file_format)
    return result


def run_partitions(
    client: Any,
    parts: Iterable[Partition],
    options: LabelOptions,
    file_format: str,
    on_result: Callable[[LabelledPartition], None],
    per_thread: int,
) -> int:
    """Run the partitions on the client's workers; ``on_result`` with each as it completes.

    At most ``per_thread`` partitions per worker thread are in flight; a partition's future
    is released once its result is handed over.

    Returns:
        The number of worker threads when the run started.

    Raises:
        InvalidInputError: if ``client`` is not a ``distributed.Client`` or has no worker.
        distributed.KilledWorker: if a partition's workers died more than the scheduler allows.
    """
    if not isinstance(client, Client):
        raise InvalidInputError(f"client must be a distributed.Client, got {type(client).__name__}")
    client.register_plugin(LabellerPlugin(options), name=PLUGIN_NAME)
    threads = sum(client.nthreads().values())
    if threads == 0:
        raise InvalidInputError(f"the Dask cluster at {client.scheduler.address} has no worker")
    token = uuid.uuid4().hex[:12]
    pending = as_completed()
    source: Iterator[Partition] = iter(parts)

    def submit() -> None:
        part = next(source, None)
        if part is not None:
            key = f"prehensile-{token}-{part.index}"
            pending.add(client.submit(label_partition, part, file_format, key=key, pure=False))

    for _ in range(per_thread * threads):
        submit()
    for future in pending:
        result = future.result()
        future.release()
        on_result(result)
        submit()
    return threads


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Client]:
    """A client of an existing scheduler (``tcp://HOST:PORT``) or of a new local cluster.

    Args:
        workers: Worker processes of a ``LocalCluster`` on the loopback interface, one thread
            each (the analysis holds the GIL: processes, not threads, run in parallel).
        scheduler: The address of a running Dask scheduler.

    Raises:
        InvalidInputError: for both or neither given, or a bad worker count.
    """
    if (workers is None) == (scheduler is None):
        raise InvalidInputError("give --workers N or --scheduler ADDRESS (one of them)")
    if scheduler is not None:
        with Client(scheduler, timeout=CONNECT_TIMEOUT) as client:
            yield client
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"--workers: expected a positive number, got {workers!r}")
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host=LOOPBACK,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client
