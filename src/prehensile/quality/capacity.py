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

1. zero load (once for all directions): the compiled phase one; no grip at s = 0 gives
   capacity 0 with its Farkas certificate;
2. w outside R(G): capacity 0 (only s = 0 is held), the motion u with Gᵀu = 0, uᵀw > 0;
3. unboundedness: a direction d = p_w1 + E dy in every cone with J_jᵀd = 0 on every limited
   joint makes (s, y₀ + s dy) a grip for all s ≥ 0. Its equalities are solved first: when
   they are inconsistent, their residual is a capacity certificate by itself; else the phase
   one on the cone rows finds d (capacity unbounded, proven by the grip at s = 0 and d) or a
   Farkas certificate, which bounds s above (s ≤ s_hi, the bound of the module
   :mod:`~prehensile.quality.grip_certificates`);
4. the maximisation of s by the compiled barrier method (all directions in one call), from
   the zero-load grip; its dual, made exact (Eᵀv = 0), bounds s* from above, and the grip at
   its s_lo from below: s_lo ≤ s* ≤ s_hi with s_hi − s_lo ≤ ``capacity_rtol`` · s_hi.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..numerics.linalg import RANK_RTOL, svd
from ..results import CertificateCheck
from .grasp_stiffness import RANGE_RTOL
from .grip import farkas_dual, farkas_rows, infeasible_verdict
from .grip_certificates import (
    DUAL_RTOL,
    capacity_bound,
    check_farkas,
    check_grip,
    check_outside_range,
    check_recession,
)
from .grip_problem import EQUALITY_RTOL, GripProblem, effort_limits_of
from .grip_settings import DEFAULT_GRIP_SETTINGS, GripSettings
from .kernels import kernel_params, kernels
from .loads import Load

FloatArray = NDArray[np.float64]
CapacityStatus = Literal[
    "bounded", "unbounded", "zero_load_not_held", "outside_range", "marginal", "undecided"
]
#: Besides ``capacity_rtol`` · s_hi, the bounds may differ by this much in s (a multiple of
#: the load): a capacity of 0 is closed to 1e-12 of the load.
CAPACITY_ATOL = 1e-12
_ORDER = ("undecided", "marginal", "zero_load_not_held", "outside_range", "bounded", "unbounded")


@dataclass(frozen=True, eq=False)
class CapacityResult:
    """The capacity of a grasp for one load or a set of load directions, certified.

    Attributes:
        status: The worst direction's: ``"bounded"`` (s_lo ≤ s* ≤ s_hi, both certified),
            ``"unbounded"`` (every multiple is held: a grip at 0 and a recession direction),
            ``"zero_load_not_held"`` (capacity 0: no grip even without load, a Farkas
            certificate), ``"outside_range"`` (capacity 0: w ∉ R(G)), ``"marginal"`` or
            ``"undecided"`` (no certificate).
        capacity: The worst direction's s* (its certified lower bound s_lo; inf if
            unbounded, 0 if nothing but the zero load is held).
        upper_bound: The worst direction's certified upper bound s_hi.
        worst_direction: Index of the worst direction.
        wrenches: The load's wrenches, N x d (the loads s multiplies).
        capacities: s_lo per direction (N,).
        upper_bounds: s_hi per direction (N,).
        statuses: The status of each direction.
        force_capacity: s_lo ‖f‖ per direction (N: the largest force of the load's line
            held).
        moment_capacity: s_lo ‖m‖ per direction (N·m).
        grips: The forces at s_lo per direction (N x m; NaN rows where there is none).
        duals: (λ, ν⁺, ν⁻) of each direction's upper bound, arrays N x m, N x q, N x q (NaN
            rows where there is none); for a zero-load failure, the Farkas certificate.
        recession: The recession direction d per unbounded direction (N x m, NaN otherwise).
        motions: u per direction outside R(G) (N x d, NaN otherwise).
        zero_grip: A grip at s = 0 (m,), or None when the zero load is not held.
        iterations: Newton steps of the compiled stages.
        capacity_rtol: The tolerance the bounds were closed to (the settings').
    """

    status: CapacityStatus
    capacity: float
    upper_bound: float
    worst_direction: int
    wrenches: FloatArray
    capacities: FloatArray
    upper_bounds: FloatArray
    statuses: tuple[str, ...]
    force_capacity: FloatArray
    moment_capacity: FloatArray
    grips: FloatArray
    duals: tuple[FloatArray, FloatArray, FloatArray]
    recession: FloatArray
    motions: FloatArray
    zero_grip: FloatArray | None
    iterations: int
    capacity_rtol: float = DEFAULT_GRIP_SETTINGS.capacity_rtol
    _problem: GripProblem | None = field(default=None, repr=False)
    _loads: FloatArray | None = field(default=None, repr=False)

    @property
    def worst_wrench(self) -> FloatArray:
        """The wrench of the worst direction."""
        return self.wrenches[self.worst_direction]

    def check(self) -> CertificateCheck:
        """Verify every direction's certificates from the grasp's matrices alone.

        Per status: ``"bounded"``: the grip at s_lo w (equilibrium, cones, torques), the
        upper bound recomputed from its dual (λ ∈ K*, ν admissible, ‖Eᵀv‖ ≤ DUAL_RTOL ‖v‖)
        and s_hi − s_lo ≤ ``capacity_rtol`` · s_hi; ``"unbounded"``: the grip at 0 and the
        recession direction; ``"zero_load_not_held"``: the Farkas certificate at p_w = 0;
        ``"outside_range"``: the motion u. ``values``: ``directions``, ``failed``, and the
        largest relative gap (s_hi − s_lo)/s_hi of the bounded directions.
        """
        problem, P1 = self._problem, self._loads
        if problem is None or P1 is None:
            return CertificateCheck(False, "none", "no grasp data", {})
        data = problem.data
        rtol = self.capacity_rtol
        failed: list[tuple[int, str]] = []
        worst_gap = 0.0
        zero = np.zeros(data.E.shape[0])
        for k, status in enumerate(self.statuses):
            dual = tuple(d[k] for d in self.duals)
            if status == "bounded":
                s_lo = float(self.capacities[k])
                grip = check_grip(
                    data, s_lo * self.wrenches[k], s_lo * P1[k], self.grips[k], None, 0.0
                )
                s_hi, residual, ok = capacity_bound(data, P1[k], dual)
                gap = (s_hi - s_lo) / s_hi if s_hi > 0 else 0.0
                worst_gap = max(worst_gap, gap)
                if not grip.valid:
                    failed.append((k, grip.message))
                elif not (ok and residual <= DUAL_RTOL and s_hi >= s_lo * (1 - 1e-12)):
                    failed.append((k, f"upper bound: residual {residual:.1e}, admissible {ok}"))
                elif not (s_hi - s_lo <= rtol * s_hi + CAPACITY_ATOL):
                    failed.append((k, f"s_hi − s_lo = {s_hi - s_lo:.3g} > {rtol} s_hi"))
            elif status == "unbounded":
                assert self.zero_grip is not None
                base = check_grip(data, 0 * self.wrenches[k], zero, self.zero_grip, None, 0.0)
                rec = check_recession(data, P1[k], self.recession[k])
                for c in (base, rec):
                    if not c.valid:
                        failed.append((k, c.message))
            elif status == "zero_load_not_held":
                c = check_farkas(data, zero, dual)
                if not c.valid:
                    failed.append((k, c.message))
            elif status == "outside_range":
                c = check_outside_range(data.G, self.wrenches[k], self.motions[k])
                if not c.valid:
                    failed.append((k, c.message))
            else:
                failed.append((k, f"{status}: no certificate"))
        values = {
            "directions": float(len(self.statuses)),
            "failed": float(len(failed)),
            "capacity_gap": worst_gap,
        }
        if failed:
            k, msg = failed[0]
            return CertificateCheck(
                False, "capacity", f"{len(failed)} directions fail; direction {k}: {msg}", values
            )
        return CertificateCheck(
            True, "capacity", f"all {len(self.statuses)} directions certified", values
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "capacity": self.capacity,
                "upper_bound": self.upper_bound,
                "worst_direction": self.worst_direction,
                "worst_wrench": self.worst_wrench,
                "wrenches": self.wrenches,
                "capacities": self.capacities,
                "upper_bounds": self.upper_bounds,
                "statuses": list(self.statuses),
                "force_capacity": self.force_capacity,
                "moment_capacity": self.moment_capacity,
                "iterations": self.iterations,
            }
        )
        return out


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
    load = load if isinstance(load, Load) else Load(wrench=load)
    W = load.wrenches(grasp)
    limits = effort_limits_of(grasp, effort_limits)
    problem = GripProblem(grasp, limits, "force", s)
    return _capacity(problem, W, s)


def _capacity(problem: GripProblem, W: FloatArray, s: GripSettings) -> CapacityResult:
    N, _ = W.shape
    m = problem.E.shape[0]
    q = problem.limits.size
    K = kernels()
    params = kernel_params(s)
    part = problem.particular
    frac, motions = part.outside(W)
    P1 = part.forces(W)
    statuses = ["undecided"] * N
    s_lo = np.zeros(N)
    s_hi = np.full(N, np.inf)
    grips = np.full((N, m), np.nan)
    duals = (np.full((N, m), np.nan), np.full((N, q), np.nan), np.full((N, q), np.nan))
    recession = np.full((N, m), np.nan)
    motion_out = np.full(W.shape, np.nan)
    A = problem.A
    b0 = problem.r0
    nz = A.shape[1]
    z0 = np.empty(nz)
    lam0 = np.empty(b0.size + 1)
    code, _, _, steps = K.barrier.phase_one(
        A, b0, problem.starts, problem.sizes, np.zeros(nz), params, z0, lam0
    )
    if code != 1:
        dual = farkas_dual(problem, lam0, b0) if code in (2, 3) else None
        verdict = {"not_held": "zero_load_not_held"}.get(
            infeasible_verdict(problem, np.zeros(m), dual, code), "undecided"
        )
        verdict = (
            "marginal" if verdict == "undecided" and code == 3 and dual is not None else verdict
        )
        for k in range(N):
            statuses[k] = verdict
            if dual is not None:
                for arr, v in zip(duals, dual, strict=True):
                    arr[k] = v
        return _result(problem, W, P1, statuses, s_lo, s_hi, grips, duals, recession,
                       motion_out, None, steps, s)  # fmt: skip
    zero_grip = problem.forces(problem.rows_for(np.zeros(W.shape[1]), np.zeros(m), 0.0, W[0]), z0)[
        1
    ]
    rec = _Recession(problem)
    todo: list[int] = []
    columns = []
    for k in range(N):
        if frac[k] > RANGE_RTOL:
            statuses[k] = "outside_range"
            motion_out[k] = motions[k]
            continue
        p1 = P1[k]
        if not np.any(p1):
            statuses[k] = "unbounded"
            s_lo[k] = np.inf
            recession[k] = 0.0
            continue
        rows = problem.rows_for(W[k], p1, 0.0, W[k])
        if not rows.consistent:  # only s = 0 meets the equalities: s* = 0
            zero = np.zeros(m), np.zeros(q), np.zeros(q)
            dual = problem.add_equalities(zero, rows.eta)
            _store(duals, k, dual)
            statuses[k], s_hi[k], grips[k] = "bounded", 0.0, zero_grip
            continue
        verdict, bound, d, dual, k_steps = rec.decide(p1, params)
        steps += k_steps
        if verdict == "unbounded":
            statuses[k], s_lo[k], s_hi[k] = "unbounded", np.inf, np.inf
            recession[k] = d
            continue
        if verdict != "bounded":
            statuses[k] = verdict
            continue
        s_hi[k] = bound
        todo.append(k)
        columns.append(rows.b - b0)
    if todo:
        steps += _maximise(problem, W, P1, todo, columns, z0, s_hi, s_lo, grips, duals, statuses, s)
    return _result(problem, W, P1, statuses, s_lo, s_hi, grips, duals, recession, motion_out,
                   zero_grip, steps, s)  # fmt: skip


class _Recession:
    """Step 3 of the module docstring: the recession system of the capacity, per direction."""

    def __init__(self, problem: GripProblem) -> None:
        J = problem.grasp.J
        self.problem = problem
        lim = np.flatnonzero(np.isfinite(problem.limits))
        rows = [problem.Qt[: problem.Qt.shape[0] - problem.zero_limit.size]]
        self.joints = lim
        if J is not None and lim.size:
            rows.append((J[:, lim] / problem.row_scale[lim]).T)
        self.Qt = np.vstack(rows)
        self.n_tangent = rows[0].shape[0]
        E = problem.E
        Q = self.Qt @ E
        if Q.shape[0] and E.shape[1]:
            U, sv, Vt = svd(Q, True)
            r = int(np.count_nonzero(sv > RANK_RTOL * max(sv[0], 1e-300)))
            self.Z = np.ascontiguousarray(Vt[r:].T)
            self.pinv = (Vt[:r].T / sv[:r]) @ U[:, :r].T
        else:
            self.Z = np.eye(E.shape[1])
            self.pinv = np.zeros((E.shape[1], Q.shape[0]))
        self.Q = Q
        nc = problem.n_cone_rows
        self.Rc = problem.R[:nc]
        self.starts = problem.starts[problem.starts < nc]
        self.sizes = problem.sizes[: self.starts.size]
        self.A = np.ascontiguousarray(self.Rc @ E @ self.Z)

    def multipliers(self, eta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The p-space (λ, ν⁺, ν⁻) of multipliers η of the recession equalities."""
        p = self.problem
        m, q = p.E.shape[0], p.limits.size
        nt = self.n_tangent
        lam = self.Qt[:nt].T @ eta[:nt] if nt else np.zeros(m)
        nu = np.zeros(q)
        if self.joints.size:
            nu[self.joints] = -eta[nt:] / p.row_scale[self.joints]
        return lam, np.maximum(nu, 0.0), np.maximum(-nu, 0.0)

    def decide(self, p1: FloatArray, params: FloatArray) -> tuple[str, float, Any, Any, int]:
        """(verdict, s_hi, recession direction, dual, Newton steps) for the unit load p1."""
        p = self.problem
        data = p.data
        d = -(self.Qt @ p1)
        y = self.pinv @ d
        eta = d - self.Q @ y
        size = float(np.linalg.norm(self.Qt)) * float(np.linalg.norm(p1)) + float(np.linalg.norm(d))
        if self.Qt.shape[0] and float(np.linalg.norm(eta)) > EQUALITY_RTOL * max(size, 1e-300):
            dual = self.multipliers(eta)
            bound, residual, ok = capacity_bound(data, p1, dual)
            if ok and residual <= DUAL_RTOL and np.isfinite(bound):
                return "bounded", bound, None, dual, 0
            return "undecided", np.inf, None, None, 0
        K = kernels()
        b = self.Rc @ (p1 + p.E @ y)
        z = np.empty(self.A.shape[1])
        lam1 = np.empty(b.size + 1)
        code, _, _, steps = K.barrier.phase_one(self.A, b, self.starts, self.sizes,
                                                np.zeros(z.size), params, z, lam1)  # fmt: skip
        if code == 1:
            return "unbounded", np.inf, p1 + p.E @ (y + self.Z @ z), None, steps
        if code != 2:
            return ("marginal" if code == 3 else "undecided"), np.inf, None, None, steps
        lam = self.Rc.T @ farkas_rows(self.A, b, self.starts, lam1)
        eta_fit = self.pinv.T @ -(p.E.T @ lam)
        dual = self.multipliers(eta_fit)
        lam = lam + dual[0]
        lam = lam - p.E @ (p.E.T @ p.combined((lam, dual[1], dual[2])))
        dual = p.repair((lam, dual[1], dual[2]))
        bound, residual, ok = capacity_bound(data, p1, dual)
        if ok and residual <= DUAL_RTOL and np.isfinite(bound):
            return "bounded", bound, None, dual, steps
        return "undecided", np.inf, None, None, steps


def _maximise(
    problem: GripProblem, W: FloatArray, P1: FloatArray, todo: list[int], columns: list[FloatArray],
    z0: FloatArray, s_hi: FloatArray, s_lo: FloatArray, grips: FloatArray,
    duals: tuple[FloatArray, FloatArray, FloatArray], statuses: list[str], s: GripSettings,
) -> int:  # fmt: skip
    """Step 4 of the module docstring for the directions ``todo``, in one compiled call."""
    K = kernels()
    params = kernel_params(s)
    A, b0 = problem.A, problem.r0
    Pk = np.ascontiguousarray(np.array(columns))
    first = problem.starts
    base = float((A @ z0 + b0)[first].sum())  # Σ of every block's u_0 at the start (> 0)
    bounds = s_hi[todo]
    caps = np.empty((len(todo), 3))
    caps[:, 0] = 2.0 * bounds + 1e-300
    caps[:, 1] = base + s.force_cap * (base + bounds * np.abs(Pk[:, first]).sum(axis=1))
    caps[:, 2] = bounds
    n = len(todo)
    out_s = np.empty(n)
    out_z = np.empty((n, A.shape[1]))
    out_lam = np.empty((n, b0.size))
    codes = np.zeros(n, dtype=np.int64)
    gaps = np.empty(n)
    steps = K.barrier.maximise_scale(Pk, A, b0, problem.starts, problem.sizes, z0, caps, params,
                                     out_s, out_z, out_lam, codes, gaps)  # fmt: skip
    data = problem.data
    inner = np.concatenate([[0.0], z0])
    for i, k in enumerate(todo):
        rows = problem.rows_for(W[k], P1[k], 0.0, W[k])
        Ak = np.column_stack([Pk[i], A])
        x = problem.retreat(Ak, b0, np.concatenate([[out_s[i]], out_z[i]]), inner)
        sk = float(x[0])
        y = sk * rows.y_p + problem.Z @ x[1:]
        p = sk * P1[k] + problem.E @ y
        dual = problem.repair(problem.project(problem.split(out_lam[i])))
        hi, residual, ok = capacity_bound(data, P1[k], dual)
        if ok and residual <= DUAL_RTOL and hi < s_hi[k]:
            _store(duals, k, dual)
            s_hi[k] = hi
        elif not np.isfinite(duals[0][k]).all():
            statuses[k] = "undecided"
            continue
        s_lo[k] = sk
        grips[k] = p
        ok_gap = s_hi[k] - sk <= s.capacity_rtol * s_hi[k] + CAPACITY_ATOL
        statuses[k] = "bounded" if ok_gap else "undecided"
    return int(steps)


def _store(arrays: tuple[FloatArray, FloatArray, FloatArray], k: int, dual: Any) -> None:
    for arr, v in zip(arrays, dual, strict=True):
        arr[k] = v


def _result(
    problem: GripProblem, W: FloatArray, P1: FloatArray, statuses: list[str], s_lo: FloatArray,
    s_hi: FloatArray, grips: FloatArray, duals: tuple[FloatArray, FloatArray, FloatArray],
    recession: FloatArray, motions: FloatArray, zero_grip: FloatArray | None, steps: int,
    s: GripSettings,
) -> CapacityResult:  # fmt: skip
    """The :class:`CapacityResult`: the worst direction first by status, then by s_lo."""
    rank = [(_ORDER.index(st), float(s_lo[k]), k) for k, st in enumerate(statuses)]
    worst = min(rank)[2]
    k = W.shape[1] // 2
    force = np.linalg.norm(W[:, :k], axis=1)
    moment = np.linalg.norm(W[:, k:], axis=1)
    with np.errstate(invalid="ignore"):
        force_cap = np.where(force > 0, s_lo * force, 0.0)
        moment_cap = np.where(moment > 0, s_lo * moment, 0.0)
    return CapacityResult(
        status=statuses[worst],  # type: ignore[arg-type]
        capacity=float(s_lo[worst]),
        upper_bound=float(s_hi[worst]),
        worst_direction=int(worst),
        wrenches=W,
        capacities=s_lo,
        upper_bounds=s_hi,
        statuses=tuple(statuses),
        force_capacity=force_cap,
        moment_capacity=moment_cap,
        grips=grips,
        duals=duals,
        recession=recession,
        motions=motions,
        zero_grip=zero_grip,
        iterations=steps,
        capacity_rtol=s.capacity_rtol,
        _problem=problem,
        _loads=P1,
    )
