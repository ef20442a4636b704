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
projection: 100 / (c + o / P) grasps per second while under the driver's bound P / d.

Run: ``python benchmarks/bench_datasets.py [--grasps N]`` (about three minutes on two cores).
"""

from __future__ import annotations

import argparse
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
FULL = LabelOptions()
NO_METRICS = LabelOptions(metrics=False)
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


def per_grasp(path: Path, options: LabelOptions) -> float:
    """Seconds per grasp of a labeller in this process (hands loaded, kernels warm)."""
    dataset = read_dataset(path)
    labeller = GraspLabeller(options)
    labeller.label(next(iter(dataset.partitions(50))))  # every hand loaded: lines are mixed
    t0 = time.perf_counter()
    for part in dataset.partitions(DEFAULT_PARTITION_SIZE):
        labeller.label(part)
    return (time.perf_counter() - t0) / dataset.count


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
    """Wall seconds per no-op task with many in flight, over the worker threads."""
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
    args = parser.parse_args(argv)
    n = args.grasps
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = make_dataset(folder, n)
        warm = warm_up()
        c_full = per_grasp(path, FULL)
        c_fast = per_grasp(path, NO_METRICS)
        e, d = partition_costs(path, folder, DEFAULT_PARTITION_SIZE)
        print(f"dataset: {n} grasps of 4 hands (examples/make_grasp_dataset.py)")
        print(f"one process: {c_full * 1e3:.2f} ms per grasp ({1 / c_full:.0f} grasps/s), "
              f"{c_fast * 1e3:.2f} ms without the classic metrics ({1 / c_fast:.0f} grasps/s); "
              f"kernels loaded in {warm:.2f} s")  # fmt: skip
        print(f"a partition of {DEFAULT_PARTITION_SIZE} rows: encoded as Parquet in "
              f"{e * 1e3:.2f} ms (by its worker), written in {d * 1e3:.2f} ms "
              "(by the driver)")  # fmt: skip
        _, reference = timed_run(path, folder, None, DEFAULT_PARTITION_SIZE, NO_METRICS)
        _, reference_full = timed_run(path, folder, None, DEFAULT_PARTITION_SIZE, FULL)
        results: dict[int, dict[str, float]] = {}
        fit = None
        for workers in (1, 2):
            t0 = time.perf_counter()
            with dask_client(workers=workers) as client:
                start = time.perf_counter() - t0
                client.run(warm_up)
                rates = {}
                for name, options, ref in (("full", FULL, reference_full),
                                           ("no metrics", NO_METRICS, reference)):  # fmt: skip
                    run, rows = timed_run(path, folder, client, DEFAULT_PARTITION_SIZE, options)
                    if rows != ref:
                        failures.append(f"{workers} workers, {name}: rows differ")
                    rates[name] = run.grasps_per_second
                results[workers] = {"start": start, **rates}
                if workers == 2:
                    per = []
                    for size in SIZES:
                        run, rows = timed_run(path, folder, client, size, NO_METRICS)
                        if rows != reference:
                            failures.append(f"2 workers, P = {size}: rows differ")
                        per.append(run.seconds / run.analysed)
                    slope, intercept = np.polyfit(1 / np.array(SIZES, float), per, 1)
                    fit = (slope, intercept, per, dask_round_trip(client))
        for workers, r in results.items():
            print(f"{workers} worker{'s' * (workers > 1)}: {r['full']:.0f} grasps/s "
                  f"(every column), {r['no metrics']:.0f} grasps/s (no metrics); "
                  f"cluster started in {r['start']:.1f} s")  # fmt: skip
        assert fit is not None
        slope, intercept, per, trip = fit
        threads = 2
        o = slope * threads  # per-task overhead, one worker's share
        print("2 workers, no metrics, seconds per grasp by partition size P: "
              + ", ".join(f"P = {s}: {t * 1e3:.2f} ms" for s, t in zip(SIZES, per)))  # fmt: skip
        print(
            f"per-task overhead o = {o * 1e3:.1f} ms (fit of the above in 1/P, times 2 "
            f"workers); a no-op Dask task: {trip * threads * 1e3:.1f} ms of a worker's time"
        )
        for P in (DEFAULT_PARTITION_SIZE,):
            share = o / (P * c_fast + o)
            print(
                f"at P = {P}: the overhead is {100 * share:.1f} % of a partition's time "
                f"without metrics ({100 * o / (P * c_full + o):.1f} % with every column)"
            )
        print(
            f"projection to {PROJECTED_WORKERS} workers (from the measured c, o, d; not measured):"
        )
        P = DEFAULT_PARTITION_SIZE
        bound = P / d
        for name, c in (("every column", c_full), ("no metrics", c_fast)):
            rate = PROJECTED_WORKERS / (c + o / P)
            print(f"  {name}: {PROJECTED_WORKERS} / ({c * 1e3:.2f} ms + {o * 1e3:.1f} ms / "
                  f"{P}) = {rate:.0f} grasps/s, {1e6 / rate / 3600:.2f} h per million grasps "
                  f"(driver bound P / d = {bound:.0f} grasps/s)")  # fmt: skip
    for f in failures:
        print(f"MISMATCH: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
