"""Grasp datasets at scale: millions of grasps analysed into a table, on one core or a cluster.

::

    dataset = read_dataset("grasps.jsonl")                  # or read_dataset("t.yaml", "q.csv")
    run = analyse_dataset(dataset, "results/")               # this process
    run = analyse_dataset(dataset, "results/", client=dask_client)   # a Dask cluster
    rows = read_results("results/")                          # one dict per grasp, by id

Modules: ``sources`` (the datasets: JSONL of grasp files, a template and a table) with
``tables`` (CSV, NPY, Parquet tables of configurations), ``rows`` (the results row's columns),
``labeller`` (a partition to rows: hands loaded once, bad grasps reported in their rows),
``writer`` (the results folder: a file per partition written atomically, resumable),
``driver`` (:func:`analyse_dataset`), ``cluster`` (the Dask worker plugin and task; the only
module importing dask, and only imported with a client) and ``command`` (the command line's
``batch`` into a folder, with its progress line).
"""

from .driver import DEFAULT_PARTITION_SIZE, DatasetProgress, DatasetRun, analyse_dataset
from .labeller import GraspLabeller, LabelOptions
from .rows import COLUMN_NAMES, COLUMNS
from .sources import GraspDataset, read_dataset
from .writer import read_results

__all__ = [
    "COLUMNS",
    "COLUMN_NAMES",
    "DEFAULT_PARTITION_SIZE",
    "DatasetProgress",
    "DatasetRun",
    "GraspDataset",
    "GraspLabeller",
    "LabelOptions",
    "analyse_dataset",
    "read_dataset",
    "read_results",
]
