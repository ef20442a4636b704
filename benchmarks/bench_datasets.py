"""Grasp datasets on Dask: grasps per second on 1 and 2 workers, and the per-task overhead.

The dataset is ``examples/make_grasp_dataset.py``'s (four hands closing on random objects,
each closing at several μ). Measured here:

* the per-grasp cost c in one process (a labeller, no Dask), with every column and without
  the classic metrics (``--no-metrics``), whose wrench-space hull dominates;
* the per-task overhead o of a Dask run: runs at several partition sizes P on the same
  workers; the wall time per grasp is c_w + o_w / P (c_w, o_w per-grasp and per-task costs
  divided by the workers' parallelism), so o_w is the slope of a least-squares line in 1/P;
  besides, a no-op task's round trip on the same cluster (Dask's own share of o);
* a partition's Parquet encoding (on its worker) and the driver's cost d to write its bytes
  atomically (the driver writes every partition, so it bounds the throughput at P / d
  grasps per second);
* grasps per second on LocalClusters of 1 and 2 worker processes at the default P, every
  run's rows checked equal to the one-process rows (else the script exits 1).

It then projects the throughput of 100 workers from these measured costs, stated as a
projection: 100 / (c + o / P) grasps per second while under the driver's bound P / d and the
scheduler's (P over a no-op task's wall time with many in flight).

Run: ``python benchmarks/bench_datasets.py [--grasps N] [--rounds R]`` (about four minutes on
two cores). Every figure is the median of R rounds that alternate between the cases.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from prehensile.outputs.datasets import (
    DEFAULT_PARTITION_SIZE,
    GraspLabeller,
    LabelOptions,
    analyse_dataset,
    read_dataset,
    read_results,
)
from prehensile.outputs.datasets.cluster import dask_client
from prehensile.outputs.datasets.labeller import warm_up
from prehensile.outputs.datasets.writer import ResultsFolder, encode, manifest_for

ROOT = Path(__file__).resolve().parents[1]
NO_METRICS = LabelOptions(metrics=False)
#: The options timed: every column, and without the classic metrics (``--no-metrics``).
FAST = "without the classic metrics"
OPTIONS = {"with every column": LabelOptions(), FAST: NO_METRICS}
#: Partition sizes of the overhead fit.
SIZES = (2, 8, 32, 128)
#: Workers the projection is made for.
PROJECTED_WORKERS = 100


def make_dataset(folder: Path, count: int) -> Path:
    sys.path.insert(0, str(ROOT / "examples"))
    import make_grasp_dataset

    path = folder / "grasps.jsonl"
    with open(folder / "generator.log", "w") as log:
        stdout, sys.stdout = sys.stdout, log
        try:
            status = make_grasp_dataset.main([str(path), "--count", str(count)])
        finally:
            sys.stdout = stdout
    if status != 0:
        raise SystemExit("the dataset generator's checks failed")
    return path


def per_grasp(path: Path, rounds: int) -> dict[str, float]:
    """Seconds per grasp of a labeller in this process, by options: medians of ``rounds``.

    The rounds alternate between the options, so that a change of load on the machine hits
    both alike; hands are loaded and kernels warm before the first.
    """
    dataset = read_dataset(path)
    labellers = {name: GraspLabeller(options) for name, options in OPTIONS.items()}
    for labeller in labellers.values():
        labeller.label(next(iter(dataset.partitions(50))))  # every hand: the lines are mixed
    times: dict[str, list[float]] = {name: [] for name in OPTIONS}
    for _ in range(rounds):
        for name, labeller in labellers.items():
            t0 = time.perf_counter()
            for part in dataset.partitions(DEFAULT_PARTITION_SIZE):
                labeller.label(part)
            times[name].append((time.perf_counter() - t0) / dataset.count)
    return {name: statistics.median(t) for name, t in times.items()}


def partition_costs(path: Path, folder: Path, size: int) -> tuple[float, float]:
    """Seconds to encode a partition as Parquet (its worker) and to write it (the driver).

    Medians of 20, on a partition of ``size`` rows.
    """
    dataset = read_dataset(path)
    rows = GraspLabeller(NO_METRICS).label(next(iter(dataset.partitions(size))))
    manifest = manifest_for(dataset.describe(), size, 1, "parquet", NO_METRICS.to_dict())
    out = ResultsFolder(folder / "driver", manifest)
    encoding, writing = [], []
    for k in range(20):
        t0 = time.perf_counter()
        data = encode(rows, "parquet")
        t1 = time.perf_counter()
        out.write(k, data)
        encoding.append(t1 - t0)
        writing.append(time.perf_counter() - t1)
    out.close()
    return statistics.median(encoding), statistics.median(writing)


def noop(x: int) -> int:
    return x


def dask_round_trip(client, tasks: int = 200) -> float:
    """Wall seconds per no-op task with many in flight (the scheduler's rate bounds tasks/s)."""
    from distributed import wait

    t0 = time.perf_counter()
    futures = [client.submit(noop, i, pure=False) for i in range(tasks)]
    wait(futures)
    return (time.perf_counter() - t0) / tasks


def timed_run(path: Path, folder: Path, client, size: int, options: LabelOptions):
    out = Path(tempfile.mkdtemp(dir=folder))
    run = analyse_dataset(
        read_dataset(path), out / "r", client=client, partition_size=size, options=options
    )
    return run, read_results(out / "r")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grasps", type=int, default=800, help="grasps of each timed run")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (medians are reported)")
    args = parser.parse_args(argv)
    n, rounds = args.grasps, args.rounds
    P = DEFAULT_PARTITION_SIZE
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = make_dataset(folder, n)
        warm = warm_up()
        c = per_grasp(path, rounds)
        e, d = partition_costs(path, folder, P)
        print(f"dataset: {n} grasps of 4 hands (examples/make_grasp_dataset.py); medians of "
              f"{rounds} interleaved rounds; {os.cpu_count()} cores, load average "
              f"{os.getloadavg()[0]:.1f} at the start")  # fmt: skip
        print("one process: " + ", ".join(
            f"{c[k] * 1e3:.2f} ms per grasp {k} ({1 / c[k]:.0f} grasps/s)" for k in OPTIONS
        ) + f"; kernels loaded in {warm:.2f} s")  # fmt: skip
        print(f"a partition of {P} rows: encoded as Parquet in {e * 1e3:.2f} ms (by its "
              f"worker), written in {d * 1e3:.2f} ms (by the driver)")  # fmt: skip
        reference = {k: timed_run(path, folder, None, P, o)[1] for k, o in OPTIONS.items()}
        rates: dict[int, dict[str, float]] = {}
        starts: dict[int, float] = {}
        per: dict[int, list[float]] = {size: [] for size in SIZES}
        trip = math.nan
        for workers in (1, 2):
            t0 = time.perf_counter()
            with dask_client(workers=workers) as client:
                starts[workers] = time.perf_counter() - t0
                client.run(warm_up)  # every kernel loaded in every worker before timing
                got: dict[str, list[float]] = {k: [] for k in OPTIONS}
                for _ in range(rounds):
                    for k, options in OPTIONS.items():
                        run, rows = timed_run(path, folder, client, P, options)
                        if rows != reference[k]:
                            failures.append(f"{workers} workers, {k}: rows differ")
                        got[k].append(run.grasps_per_second)
                    if workers == 2:
                        for size in SIZES:
                            run, rows = timed_run(path, folder, client, size, OPTIONS[FAST])
                            if rows != reference[FAST]:
                                failures.append(f"2 workers, P = {size}: rows differ")
                            per[size].append(run.seconds / run.analysed)
                rates[workers] = {k: statistics.median(v) for k, v in got.items()}
                if workers == 2:
                    trip = statistics.median(dask_round_trip(client) for _ in range(rounds))
        for workers, r in rates.items():
            print(f"{workers} worker{'s' * (workers > 1)}: " + ", ".join(
                f"{r[k]:.0f} grasps/s {k}" for k in OPTIONS
            ) + f"; the cluster started in {starts[workers]:.1f} s")  # fmt: skip
        t = [statistics.median(per[size]) for size in SIZES]
        slope, _ = np.polyfit(1 / np.array(SIZES, float), t, 1)
        o = slope * 2  # the fit is of wall time on 2 workers: one worker's share of a task
        print("2 workers, " + FAST + ", wall time per grasp by partition size: " + ", ".join(
            f"P = {size}: {x * 1e3:.2f} ms" for size, x in zip(SIZES, t)))  # fmt: skip
        print(f"per-task overhead o = {o * 1e3:.1f} ms of a worker's time (the fit in 1/P); a "
              f"no-op task: {trip * 1e3:.1f} ms of wall time with 2 workers, so the scheduler "
              f"runs at most {1 / trip:.0f} tasks/s here")  # fmt: skip
        for k in OPTIONS:
            print(f"at P = {P}, {k}: the overhead is {100 * o / (P * c[k] + o):.1f} % of a "
                  "partition's time")  # fmt: skip
        w = PROJECTED_WORKERS
        print(f"projection to {w} workers (from the measured c, o, d and scheduler rate; not "
              f"measured): {w} / (c + o / P) grasps/s, under the driver's bound P / d = "
              f"{P / d:.0f} and the scheduler's P / t_noop = {P / trip:.0f} grasps/s")  # fmt: skip
        for k in OPTIONS:
            rate = min(w / (c[k] + o / P), P / d, P / trip)
            print(f"  {k}: {w} / ({c[k] * 1e3:.2f} ms + {o * 1e3:.1f} ms / {P}) -> {rate:.0f} "
                  f"grasps/s, {1e6 / rate / 60:.1f} min per million grasps")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    for f in failures:
        print(f"MISMATCH: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
