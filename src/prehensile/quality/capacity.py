"""The load capacity: the largest multiple of a load the grasp holds, certified on both sides.

For a load w (one per direction: a Load of N wrenches, e.g. gravity in N orientations), the
capacity is

    s* = sup { s ≥ 0 : every s' w with 0 ≤ s' ≤ s is held },

held meaning that some grip p = s' p_w1 + E y (p_w1 the particular forces of w,
:mod:`prehensile.quality.grasp_stiffness`) presses at least f_min strictly inside every
exact cone within every effort limit (:mod:`prehensile.quality.grip_certificates`). The
grips of all (s, y) form a convex set, so the s held form an interval: s* is its upper end
when it contains 0, and 0 when even the zero load is not held (the hand cannot squeeze
f_min within its limits). In newtons and newton-metres: s* ‖f‖ and s* ‖m‖ of w = (f, m).

How it is decided, per direction:

1. zero load (once for all directions): a squeeze along the normals, else the compiled phase
   one; no grip at s = 0 gives
   capacity 0 with its Farkas certificate;
2. w outside R(G): capacity 0 (only s = 0 is held), the motion u with Gᵀu = 0, uᵀw > 0;
3. unboundedness (:mod:`prehensile.quality.recession`): a direction d = p_w1 + E dy in every
   cone with J_jᵀd = 0 on every limited joint makes (s, y₀ + s dy) a grip for all s ≥ 0;
   its absence is proven by a certificate that bounds s above (s ≤ s_hi, the bound of
   :mod:`~prehensile.quality.capacity_certificates`);
4. the maximisation of s by the compiled primal-dual method
   (:mod:`prehensile.numerics.capacity_kernel`, all directions in one call), from
   the zero-load grip; its dual, made exact (Eᵀv = 0), bounds s* from above, and the grip at
   its s_lo from below: s_lo ≤ s* ≤ s_hi with s_hi − s_lo ≤ ``capacity_rtol`` · s_hi.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from .capacity_certificates import capacity_bounds_many
from .capacity_result import CAPACITY_ATOL, STATUS_ORDER, CapacityResult
from .grasp_stiffness import RANGE_RTOL
from .grip import farkas_dual, infeasible_verdict
from .grip_certificates import DUAL_RTOL
from .grip_problem import STRICT_MARGIN, GripProblem, effort_limits_of
from .grip_settings import DEFAULT_GRIP_SETTINGS, GripSettings
from .kernels import kernel_params, kernels
from .loads import Load, wrenches_of
from .recession import Recession, store_dual

FloatArray = NDArray[np.float64]


def load_capacity(
    grasp: Grasp,
    load: Load | ArrayLike,
    effort_limits: ArrayLike | None = None,
    *,
    settings: GripSettings | None = None,
) -> CapacityResult:
    """The largest multiple s* of the load (each of its directions) that the grasp holds.

    Args:
        grasp: The grasp (a grasp without K uses K = I).
        load: A :class:`Load` (a mass with N gravity directions gives N directions), or
            wrenches (d, or N x d) about ``grasp.object_origin``.
        effort_limits: τmax per actuated DoF, as :func:`~prehensile.optimal_grip` takes them.
        settings: Tolerances and f_min (:class:`GripSettings`).

    Returns:
        The :class:`CapacityResult`: the worst direction, and every direction's bounds.

    Raises:
        InvalidInputError: naming the argument, as :func:`~prehensile.optimal_grip`.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    s = DEFAULT_GRIP_SETTINGS if settings is None else settings
    if not isinstance(s, GripSettings):
        raise InvalidInputError(f"settings must be GripSettings, got {type(s).__name__}")
    W = wrenches_of(load, grasp)
    limits = effort_limits_of(grasp, effort_limits)
    problem = GripProblem(grasp, limits, "force", s)
    return _capacity(problem, W, s)


def _capacity(problem: GripProblem, W_given: FloatArray, s: GripSettings) -> CapacityResult:
    """Steps 1–4 on each direction's unit load w/‖w‖; :func:`_result` divides by ‖w‖.

    s* of w is s* of w/‖w‖ divided by ‖w‖, and the stages' tolerances (the recession
    system's, the bounds' closing) are for a unit load: a load of 1e-12 N or of 1e12 N has
    the capacity of its direction, not a verdict of its size.
    """
    top = np.abs(W_given).max(axis=1, initial=0.0)
    top = np.where(top > 0, top, 1.0)
    unit = top * np.linalg.norm(W_given / top[:, None], axis=1)  # no underflow at 1e-200
    unit = np.where(unit > 0, unit, 1.0)
    W = W_given / unit[:, None]
    N, _ = W.shape
    m = problem.E.shape[0]
    q = problem.limits.size
    params = kernel_params(s)
    part = problem.particular
    frac, motions = part.outside(W)
    P1 = part.forces(W)
    statuses = np.full(N, "undecided", dtype=object)
    s_lo = np.zeros(N)
    s_hi = np.full(N, np.inf)
    grips = np.full((N, m), np.nan)
    duals = (np.full((N, m), np.nan), np.full((N, q), np.nan), np.full((N, q), np.nan))
    recession = np.full((N, m), np.nan)
    motion_out = np.full(W.shape, np.nan)
    out = (statuses, s_lo, s_hi, grips, duals, recession, motion_out)
    b0 = problem.r0
    z0, steps, zero_dual, code = _zero_load(problem, params)
    if z0 is None:
        verdict = {"not_held": "zero_load_not_held"}.get(
            infeasible_verdict(problem, np.zeros(m), zero_dual, code), "undecided"
        )
        if verdict == "undecided" and code == 3 and zero_dual is not None:
            verdict = "marginal"
        statuses[:] = verdict
        if zero_dual is not None:
            for arr, v in zip(duals, zero_dual, strict=True):
                arr[:] = v
        return _result(problem, W, P1, out, None, steps, s, unit)
    zero_rows = problem.rows_for(np.zeros(W.shape[1]), np.zeros(m), 0.0, W[0])
    zero_grip = problem.forces(zero_rows, z0)[1]
    outside = frac > RANGE_RTOL
    statuses[outside] = "outside_range"
    motion_out[outside] = motions[outside]
    zero = ~outside & ~np.any(P1 != 0, axis=1)
    statuses[zero], s_lo[zero], s_hi[zero], recession[zero] = "unbounded", np.inf, np.inf, 0.0
    live = np.flatnonzero(~outside & ~zero)
    columns = np.zeros((N, b0.size))
    y_unit = np.zeros((N, problem.E.shape[1]))
    if problem.Q.shape[0]:  # the grip's equalities, direction by direction
        keep = []
        for k in live:
            rows = problem.rows_for(W[k], P1[k], 0.0, W[k])
            if not rows.consistent:  # only s = 0 meets the equalities: s* = 0
                nothing = (np.zeros(m), np.zeros(q), np.zeros(q))
                store_dual(duals, int(k), problem.repair(problem.add_equalities(nothing, rows.eta)))
                statuses[k], s_hi[k], grips[k] = "bounded", 0.0, zero_grip
                continue
            columns[k], y_unit[k] = rows.b - b0, rows.y_p
            keep.append(k)
        live = np.array(keep, dtype=np.intp)
    else:
        columns[live] = P1[live] @ problem.R.T
    if live.size:
        verdicts, bounds, rec_d, rec_dual, k_steps = Recession(problem).decide_many(
            P1[live], params
        )
        steps += k_steps
        for i, k in enumerate(live):
            if verdicts[i] == "unbounded":
                statuses[k], s_lo[k], s_hi[k], recession[k] = "unbounded", np.inf, np.inf, rec_d[i]
            elif verdicts[i] == "bounded":
                s_hi[k] = bounds[i]
                store_dual(duals, int(k), tuple(d[i] for d in rec_dual))
            else:
                statuses[k] = verdicts[i]
        todo = live[np.array([v == "bounded" for v in verdicts], dtype=bool)]
        if todo.size:
            steps += _maximise(problem, P1, columns, y_unit, todo, z0, out, s)
    return _result(problem, W, P1, out, zero_grip, steps, s, unit)


def _zero_load(problem: GripProblem, params: FloatArray) -> tuple[FloatArray | None, int, Any, int]:
    """Step 1: a strictly feasible z at s = 0 (a squeeze, else the phase one), or its dual.

    Returns (z0 or None, Newton steps, the Farkas dual when there is no grip, the phase
    one's code).
    """
    K = kernels()
    A, b0 = problem.A, problem.r0
    alpha, best = K.cone.ray_start(A, b0, problem.squeeze, problem.starts, problem.sizes, 1.0)
    if best > 0:
        return alpha * problem.squeeze, 0, None, 1
    z0 = np.empty(A.shape[1])
    lam0 = np.empty(b0.size + 1)
    code, _, _, steps = K.barrier.phase_one(
        A, b0, problem.starts, problem.sizes, alpha * problem.squeeze, params, z0, lam0
    )
    if code == 1:
        return z0, steps, None, 1
    return None, steps, (farkas_dual(problem, lam0, b0) if code in (2, 3) else None), code


def _maximise(
    problem: GripProblem, P1: FloatArray, columns: FloatArray, y_unit: FloatArray,
    todo: NDArray[np.intp], z0: FloatArray, out: tuple[Any, ...], s: GripSettings,
) -> int:  # fmt: skip
    """Step 4 of the module docstring for the directions ``todo``, in one compiled call."""
    statuses, s_lo, s_hi, grips, duals, _, _ = out
    K = kernels()
    params = kernel_params(s)
    A, b0 = problem.A, problem.r0
    Pk = np.ascontiguousarray(columns[todo])
    base = float((A @ z0 + b0)[problem.starts].sum())  # Σ of every block's u_0 at the start
    bounds = s_hi[todo]
    caps = np.empty((todo.size, 3))
    caps[:, 0] = 2.0 * bounds + 1e-300
    caps[:, 1] = base + s.force_cap * (base + bounds * np.abs(Pk[:, problem.starts]).sum(axis=1))
    caps[:, 2] = bounds
    n = todo.size
    out_s = np.empty(n)
    out_z = np.empty((n, A.shape[1]))
    out_lam = np.empty((n, b0.size))
    codes = np.zeros(n, dtype=np.int64)
    margins = np.empty(n)
    steps = K.capacity.maximise_scale(Pk, A, b0, problem.starts, problem.sizes, z0, caps, params,
                                STRICT_MARGIN, out_s, out_z, out_lam, codes, margins)  # fmt: skip
    y = out_s[:, None] * y_unit[todo] + out_z @ problem.Z.T
    p = out_s[:, None] * P1[todo] + y @ problem.E.T
    dual = problem.split_many(out_lam)
    if problem.Q.shape[0]:
        d0, d1, d2 = dual
        parts = [problem.repair(problem.project((d0[i], d1[i], d2[i]))) for i in range(n)]
        dual = (
            np.array([x[0] for x in parts]),
            np.array([x[1] for x in parts]),
            np.array([x[2] for x in parts]),
        )
        hi, residual, ok = capacity_bounds_many(problem.data, P1[todo], dual)
    else:
        dual, hi, residual, ok = problem.certify_many(P1[todo], dual)
    better = ok & (residual <= DUAL_RTOL) & (hi < s_hi[todo])
    for arr, d in zip(duals, dual, strict=True):
        arr[todo[better]] = d[better]
    s_hi[todo[better]] = hi[better]
    certified = np.isfinite(duals[0][todo]).all(axis=1)
    s_lo[todo] = np.where(certified, out_s, 0.0)
    grips[todo] = np.where(certified[:, None], p, np.nan)
    closed = s_hi[todo] - out_s <= s.capacity_rtol * s_hi[todo] + CAPACITY_ATOL
    statuses[todo] = np.where(certified & closed, "bounded", "undecided")
    return int(steps)


def _result(
    problem: GripProblem, W: FloatArray, P1: FloatArray, out: tuple[Any, ...],
    zero_grip: FloatArray | None, steps: int, s: GripSettings, unit: FloatArray,
) -> CapacityResult:  # fmt: skip
    """The :class:`CapacityResult` of the loads ``unit`` · W (W the unit loads solved).

    The bounds s divide by ``unit``, the loads and recession directions multiply by it
    (grips, duals and motions are the same); the worst direction is the first by status,
    then by s_lo.
    """
    statuses, s_lo, s_hi, grips, duals, recession, motions = out
    s_lo, s_hi = s_lo / unit, s_hi / unit
    W, P1, recession = (x * unit[:, None] for x in (W, P1, recession))
    rank = [(STATUS_ORDER.index(st), float(s_lo[k]), k) for k, st in enumerate(statuses)]
    worst = min(rank)[2]
    k = W.shape[1] // 2
    force = np.linalg.norm(W[:, :k], axis=1)
    moment = np.linalg.norm(W[:, k:], axis=1)
    with np.errstate(invalid="ignore"):
        force_cap = np.where(force > 0, s_lo * force, 0.0)
        moment_cap = np.where(moment > 0, s_lo * moment, 0.0)
    return CapacityResult(
        status=statuses[worst],
        capacity=float(s_lo[worst]),
        upper_bound=float(s_hi[worst]),
        worst_direction=int(worst),
        wrenches=W,
        capacities=s_lo,
        upper_bounds=s_hi,
        statuses=tuple(str(x) for x in statuses),
        force_capacity=force_cap,
        moment_capacity=moment_cap,
        grips=grips,
        duals=duals,
        recession=recession,
        motions=motions,
        zero_grip=zero_grip,
        iterations=steps,
        capacity_rtol=s.capacity_rtol,
        load_norms=unit,
        _problem=problem,
        _loads=P1,
    )
