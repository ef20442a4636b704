"""The row of a grasp dataset's results: one grasp, its verdicts, or the error that stopped it.

Every row has every column (:data:`COLUMNS`, in this order); a value that does not apply is
null (``None``): the analysis columns of a grasp that failed, the free-motion columns when the
cone is skipped, the load columns (``held`` to ``worst_capacity``) when the grasp has no load.
A non-finite number is null too, so that a row is the same in Parquet and in JSON (which has
no NaN or infinity); ``capacity_status`` says when a capacity is unbounded.

A row is a function of its grasp alone: nothing in it depends on the partition, the worker or
the time it ran, so the single-process run and a cluster's give the same rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..analysis import GraspReport

#: The columns of a results row: name, Arrow type (``int64``, ``int32``, ``double``, ``bool``,
#: ``string``, ``list<double>``) and what the column holds.
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("id", "int64", "the grasp's place in the dataset, from 0 (a JSONL line, a table row)"),
    ("name", "string", "the grasp's name field (a table row: the template's)"),
    ("hand", "string", "the hand's name, null when it did not load"),
    ("q", "list<double>", "the actuated configuration (rad or m), in the hand's order"),
    ("error", "string", "null for an analysed grasp; else where and why it failed"),
    ("error_type", "string", "the class of the error (SpecError, ConfigurationError, ...)"),
    ("contacts", "int32", "number of contacts"),
    ("d", "int32", "wrench dimension: 6, or 3 for a planar grasp"),
    ("m", "int32", "number of contact force components"),
    ("rank_G", "int32", "rank of the grasp matrix G"),
    ("rank_J", "int32", "rank of the contact Jacobian J (null without one)"),
    ("h0", "int32", "dim N(G): the internal forces (Eq. 10)"),
    ("h", "int32", "the internal forces the hand controls (Eq. 10)"),
    ("defective", "bool", "h < h0: the hand cannot apply every squeeze"),
    ("form_closure", "bool", "form closure of the frictionless contacts (Section 2)"),
    ("form_margin", "double", "the form-closure margin (0 when not form closure)"),
    ("free_dim", "int32", "dimension of the free subspace of the free-motion cone"),
    ("free_rays", "int32", "extreme rays of the free-motion cone (Algorithm 1)"),
    ("accessible", "bool", "some free motion exists (Definition 3, A.D.)"),
    ("strongly_accessible", "bool", "the free motions have interior points (S.A.D.)"),
    ("force_closure", "bool", "force closure (Corollary 1)"),
    ("prehensile", "bool", "prehensile (Definition 6, Algorithm 2)"),
    ("status", "string", "the force-closure status: prehensile, not_prehensile, ..."),
    ("newton_iterations", "int32", "Newton steps of Algorithm 2"),
    ("quality", "double", "the quality index 1/V̄ of Section 4"),
    ("quality_converged", "bool", "the index's Newton iteration reached its minimiser"),
    ("min_singular_value", "double", "σ_min(G), kinematics-blind"),
    ("isotropy", "double", "σ_min(G)/σ_max(G), kinematics-blind"),
    ("epsilon_l1", "double", "Ferrari-Canny ε with the L1 bound, kinematics-blind"),
    ("held", "bool", "the optimal grip holds the grasp's load (null without a load)"),
    ("capacity", "double", "the largest multiple of the load held (certified lower bound)"),
    ("capacity_upper", "double", "certified upper bound of that multiple"),
    ("capacity_status", "string", "bounded, unbounded, zero_load_not_held, ..."),
    ("force_capacity", "double", "the capacity in newtons: the largest force of the load held"),
    ("moment_capacity", "double", "the capacity in newton-metres"),
    ("worst_capacity", "double", "the lowest capacity over the gravity directions asked for"),
    ("certificate", "bool", "every certificate of the report checks from the matrices alone"),
    ("certificate_message", "string", "what the certificate check found"),
)
#: The column names, in order.
COLUMN_NAMES: tuple[str, ...] = tuple(name for name, _, _ in COLUMNS)


def empty_row(grasp_id: int, name: str | None = None) -> dict[str, Any]:
    """A row with every column null but ``id`` and ``name``."""
    row: dict[str, Any] = dict.fromkeys(COLUMN_NAMES)
    row["id"] = int(grasp_id)
    row["name"] = name
    return row


def report_row(grasp_id: int, name: str | None, report: GraspReport) -> dict[str, Any]:
    """The row of an analysed grasp.

    Args:
        grasp_id: The grasp's place in the dataset.
        name: Its name, or None.
        report: What :func:`~prehensile.analyse` found.
    """
    g = report.grasp
    row = empty_row(grasp_id, name)
    row["hand"] = None if g.hand is None else str(g.hand.name)
    row["q"] = None if g.q is None else floats(g.q)
    row.update(
        {
            "contacts": len(g.contacts),
            "d": int(g.d),
            "m": int(g.m),
            "rank_G": int(g.rank_G),
            "rank_J": None if g.rank_J is None else int(g.rank_J),
            "h0": int(g.h0),
            "h": int(g.h),
            "defective": bool(g.is_defective),
        }
    )
    form = report.form_closure
    row["form_closure"] = bool(form.is_form_closure)
    row["form_margin"] = finite(form.margin)
    cone = report.free_motion
    if cone is not None:
        row["free_dim"] = int(cone.lineality.shape[1])
        row["free_rays"] = int(cone.rays.shape[1])
        row["accessible"] = bool(cone.is_accessible)
        row["strongly_accessible"] = bool(cone.is_strongly_accessible)
    fc = report.force_closure
    row["force_closure"] = bool(fc.is_force_closure)
    row["prehensile"] = bool(fc.is_prehensile)
    row["status"] = str(fc.status)
    row["newton_iterations"] = int(fc.iterations)
    if report.quality is not None:
        row["quality"] = finite(report.quality.value)
        row["quality_converged"] = bool(report.quality.converged)
    if report.metrics is not None:
        row["min_singular_value"] = finite(report.metrics.min_singular_value)
        row["isotropy"] = finite(report.metrics.isotropy)
        row["epsilon_l1"] = finite(report.metrics.epsilon_l1)
    load = getattr(report, "load", None)  # reported when the grasp is given a load
    if load is not None:
        capacity = load.capacity
        worst = int(capacity.worst_direction)
        row["held"] = bool(load.held)
        row["capacity"] = finite(capacity.capacity)
        row["capacity_upper"] = finite(capacity.upper_bound)
        row["capacity_status"] = str(capacity.status)
        row["force_capacity"] = finite(capacity.force_capacity[worst])
        row["moment_capacity"] = finite(capacity.moment_capacity[worst])
        if load.orientations is not None:
            row["worst_capacity"] = finite(load.orientations.capacity)
    check = report.check()
    row["certificate"] = bool(check.valid)
    row["certificate_message"] = str(check.message)
    return row


def error_row(
    grasp_id: int,
    name: str | None,
    error: BaseException,
    where: str = "",
    hand: str | None = None,
    q: Sequence[float] | np.ndarray | None = None,
) -> dict[str, Any]:
    """The row of a grasp that could not be analysed: the error in one line.

    Args:
        grasp_id: The grasp's place in the dataset.
        name: Its name, or None.
        error: What stopped it.
        where: Prefix of the message (the dataset file and line), or empty.
        hand: The hand's name, if known.
        q: The configuration, if known.
    """
    row = empty_row(grasp_id, name)
    text = " ".join(str(error).split()) or type(error).__name__
    row["error"] = f"{where}{text}"
    row["error_type"] = type(error).__name__
    row["hand"] = hand
    row["q"] = None if q is None else floats(q)
    return row


def finite(value: Any) -> float | None:
    """``value`` as a float, or None when it is not a finite number."""
    x = float(value)
    return x if math.isfinite(x) else None


def floats(values: Sequence[float] | np.ndarray) -> list[float | None]:
    """A vector as a list of floats, its non-finite entries None."""
    return [finite(v) for v in np.asarray(values, dtype=float).ravel()]
