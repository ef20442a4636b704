"""Grasp datasets on a Dask LocalCluster started here (two worker processes, loopback only).

The oracle is the single-process path on the same dataset (itself checked against the
library and the paper in tests/test_datasets.py): the cluster must give the same rows, row
by row and bit for bit, with each grasp exactly once, even when a worker process is killed
while it analyses a partition. The dataset is examples/make_grasp_dataset.py's: four hands
closing on objects of random size and pose, each closing at several friction coefficients.
"""

import json
import os
import signal
import sys
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="the Dask tests need the dask extra")
pytest.importorskip("pyarrow", reason="the Dask tests need the dask extra")

from prehensile.outputs.cli import main
from prehensile.outputs.datasets import (
    LabelOptions,
    analyse_dataset,
    cluster,
    read_dataset,
    read_results,
)
from prehensile.outputs.datasets.cluster import LOOPBACK, PLUGIN_NAME, dask_client

ROOT = Path(__file__).parents[1]
#: Grasps of the large dataset, and friction coefficients per closing.
GRASPS, FRICTIONS = 2000, 10
#: The classic metrics (a convex hull in wrench space) and the free-motion cone with its check
#: are most of a grasp's cost here; the large runs skip them, a small one keeps them.
FAST = LabelOptions(metrics=False, free_motion=False)
#: The columns FAST leaves null, and the certificate's, which check the parts computed.
NOT_IN_FAST = {"min_singular_value", "isotropy", "epsilon_l1", "free_dim", "free_rays",
               "accessible", "strongly_accessible", "certificate",
               "certificate_message"}  # fmt: skip


@pytest.fixture(scope="module")
def dataset_file(tmp_path_factory) -> Path:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import make_grasp_dataset
    finally:
        sys.path.remove(str(ROOT / "examples"))
    path = tmp_path_factory.mktemp("data") / "grasps.jsonl"
    args = [str(path), "--count", str(GRASPS), "--frictions", str(FRICTIONS)]
    assert make_grasp_dataset.main(args) == 0
    return path


@pytest.fixture(scope="module")
def reference(dataset_file, tmp_path_factory) -> list[dict]:
    out = tmp_path_factory.mktemp("one-process") / "out"
    analyse_dataset(read_dataset(dataset_file), out, partition_size=100, options=FAST)
    return read_results(out)


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2) as c:
        yield c


def kept(rows: list[dict]) -> list[dict]:
    """The rows without the columns FAST leaves null."""
    return [{c: v for c, v in r.items() if c not in NOT_IN_FAST} for r in rows]


def worker_pids(client) -> dict[str, int]:
    return client.run(os.getpid)


def test_two_workers_give_the_rows_of_one_process(client, dataset_file, reference, tmp_path):
    # the cluster is local: its scheduler and workers listen on the loopback interface only
    assert client.scheduler.address.startswith(f"tcp://{LOOPBACK}:")
    assert all(a.startswith(f"tcp://{LOOPBACK}:") for a in worker_pids(client))
    hands = {json.loads(line)["hand"] for line in dataset_file.read_text().splitlines()}
    assert len(hands) == 4 and len(reference) == GRASPS
    assert len({r["status"] for r in reference}) >= 2  # verdicts of both kinds
    run = analyse_dataset(
        read_dataset(dataset_file), tmp_path / "out", client=client, partition_size=100,
        options=FAST,
    )  # fmt: skip
    assert (run.workers, run.written, run.analysed, run.errors) == (2, 20, GRASPS, 0)
    assert read_results(tmp_path / "out") == reference
    # each worker loaded each hand once (its labeller keeps them), not once per grasp
    loads = client.run(
        lambda dask_worker: [x.hands_loaded for x in dask_worker.plugins[PLUGIN_NAME].labellers]
    )
    assert all(sum(n) <= len(hands) for n in loads.values()), loads
    assert sum(sum(n) for n in loads.values()) >= len(hands)


def test_killing_a_worker_mid_run_loses_and_duplicates_nothing(
    client, dataset_file, reference, tmp_path
):
    small = tmp_path / "first.jsonl"
    lines = dataset_file.read_text().splitlines(keepends=True)[:400]
    small.write_text("".join(lines))
    before = worker_pids(client)
    killed: list[int] = []

    def kill_a_busy_worker(progress):
        if killed:
            return
        busy = [a for a, keys in client.processing().items() if keys]
        assert busy, "no partition in flight to lose"
        pid = before[busy[0]]
        os.kill(pid, signal.SIGKILL)  # the worker process dies with its partition
        killed.append(pid)

    run = analyse_dataset(
        read_dataset(small), tmp_path / "out", client=client, partition_size=40,
        options=FAST, progress=kill_a_busy_worker,
    )  # fmt: skip
    assert killed and killed[0] not in worker_pids(client).values()
    rows = read_results(tmp_path / "out")
    assert [r["id"] for r in rows] == list(range(400))  # every grasp exactly once
    assert rows == reference[:400]
    assert (run.written, run.analysed) == (10, 400)
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it, for the next tests


def test_a_cluster_run_resumes_a_folder_and_keeps_every_option(
    client, dataset_file, reference, tmp_path
):
    small = tmp_path / "first.jsonl"
    small.write_text("".join(dataset_file.read_text().splitlines(keepends=True)[:120]))
    out = tmp_path / "out"

    class Stop(Exception):
        pass

    def stop(progress):
        raise Stop

    with pytest.raises(Stop):  # the driver dies after its first partition
        analyse_dataset(read_dataset(small), out, client=client, partition_size=40, progress=stop)
    run = analyse_dataset(read_dataset(small), out, client=client)
    assert (run.resumed, run.written) == (1, 2)
    rows = read_results(out)
    one = tmp_path / "one"
    analyse_dataset(read_dataset(small), one, partition_size=40)  # metrics on: all columns
    assert rows == read_results(one)
    assert all(r["epsilon_l1"] is not None and r["free_rays"] is not None for r in rows)
    assert kept(rows) == kept(reference[:120])


def test_batch_command_on_a_running_scheduler(
    client, dataset_file, reference, tmp_path, capsys, monkeypatch
):
    small = tmp_path / "first.jsonl"
    small.write_text("".join(dataset_file.read_text().splitlines(keepends=True)[:60]))
    out = tmp_path / "results"
    args = ["batch", str(small), "--out", str(out), "--scheduler", client.scheduler.address,
            "--no-metrics", "--format", "jsonl", "--partition-size", "20"]  # fmt: skip
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "60 grasps analysed" in text and "on 2 Dask workers" in text
    assert kept(read_results(out)) == kept(reference[:60])  # the CLI computes the cone
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)  # nothing listens on port 9
    bad = ["batch", str(small), "--out", str(tmp_path / "x"), "--scheduler", "tcp://127.0.0.1:9"]
    assert main(bad) == 2
    assert "cannot reach a Dask scheduler" in capsys.readouterr().err
