"""The one door to ProxSuite: small dense LPs and QPs solved with ProxQP, results checked.

Every linear or quadratic program in prehensile goes through this module; nothing else
imports ``proxsuite``. The problem form is ProxQP's own::

    minimise    ½ xᵀ H x + gᵀ x
    subject to  A_eq x = b_eq,   l ≤ C x ≤ u,   lb ≤ x ≤ ub

(an LP when H is None). Infinite bounds (``±inf``) are allowed in ``l, u, lb, ub``.

ProxQP's own verdicts are not taken on trust:

* its status is mapped explicitly to :class:`LPStatus` (``PROXQP_SOLVED`` → ``SOLVED``, ...);
* ProxQP's infeasibility detection is unreliable (it flags feasible LPs as infeasible, and
  misses infeasible ones, running to ``max_iter``), so it is switched off here and callers
  should pose problems that are feasible and bounded by construction and decide from the
  optimum;
* ProxQP stops on primal and dual residuals; on LPs that can leave complementarity unmet (a
  feasible, stationary, non-optimal point), so the duality-gap check is on by default;
* the primal residual, dual residual and duality gap are recomputed here, in numpy, from
  the returned ``x, y, z``; a ``SOLVED`` reported by ProxQP whose recomputed residuals exceed
  the tolerance becomes ``INACCURATE``.

Multiplier signs follow ProxQP: H x + g + A_eqᵀ y + Cᵀ z + z_bounds = 0, with z_i > 0 where
the upper bound u_i is active and z_i < 0 where the lower bound l_i is.

Performance notes (measured on 300 form-closure LPs of 2–16 variables and 9–22 rows, and
1 500 random bounded LPs): the dense backend with the primal-dual LDLᵀ factorisation, no
initial guess (``NO_INITIAL_GUESS``: 9 iterations on average against 16 with ProxQP's
default equality-constrained guess) and no Ruiz preconditioning (a third faster on these
well-scaled problems) is the fastest setting that converges on all of them. The automatic
backend choice (primal LDLᵀ) is about twice as slow; ProxQP's box-constraint mode is slower
than box rows in C; a small proximal term on H (ρ_H = 1e-8 … 1e-6) changes neither the
iteration count nor the time, so LPs are solved with H = 0 (``HessianType.Zero``).
Creating and initialising a ProxQP object costs a few µs only, so :func:`solve_qp` builds a
fresh one per call; :class:`DenseSolver` keeps one and warm-starts it from the previous
solution for sweeps over similar problems; :class:`RowLP` keeps one per fixed shape for
many cold solves in a row (``update`` of C only, no re-validation, the recheck on
precomputed bound masks), and its :meth:`RowLP.solve_unchecked` leaves the check to callers
that verify a certificate of their own.

The result types (:class:`~prehensile.numerics.lp.LPStatus`,
:class:`~prehensile.numerics.lp.LPResult`) are shared with the exact basis solver of
:mod:`prehensile.numerics.simplex`; the problem's validation and the residual recheck are
:mod:`prehensile.numerics.qp_problem`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from proxsuite import proxqp

from ..errors import InvalidInputError
from .lp import NO_MULTIPLIERS, LPResult, LPStatus
from .qp_problem import INFINITE_BOUND, QPProblem, as_bound, qp_problem, residuals
from .solver_settings import SolverSettings

__all__ = [
    "PROXQP_INFINITY",
    "DenseSolver",
    "LPResult",
    "LPStatus",
    "RawSolution",
    "RowLP",
    "SolverSettings",
    "solve_lp",
    "solve_qp",
]

#: Magnitude ProxQP treats as an infinite bound.
PROXQP_INFINITY = INFINITE_BOUND


_STATUS: dict[object, LPStatus] = {
    proxqp.PROXQP_SOLVED: LPStatus.SOLVED,
    proxqp.PROXQP_MAX_ITER_REACHED: LPStatus.MAX_ITER_REACHED,
    proxqp.PROXQP_PRIMAL_INFEASIBLE: LPStatus.PRIMAL_INFEASIBLE,
    proxqp.PROXQP_DUAL_INFEASIBLE: LPStatus.DUAL_INFEASIBLE,
    proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: LPStatus.SOLVED_CLOSEST_PRIMAL_FEASIBLE,
    proxqp.PROXQP_NOT_RUN: LPStatus.NOT_RUN,
}


_NAMES = {key: str(key).rsplit(".", 1)[-1] for key in _STATUS}


_DEFAULT_SETTINGS = SolverSettings()


def solve_lp(
    c: ArrayLike,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    C: ArrayLike | None = None,
    l: ArrayLike | None = None,  # noqa: E741 - ProxQP's name
    u: ArrayLike | None = None,
    lb: ArrayLike | None = None,
    ub: ArrayLike | None = None,
    *,
    settings: SolverSettings | None = None,
    x0: ArrayLike | None = None,
    z0: ArrayLike | None = None,
    validate: bool = True,
) -> LPResult:
    """Minimise cᵀx subject to A_eq x = b_eq, l ≤ C x ≤ u, lb ≤ x ≤ ub, with ProxQP.

    Pose feasible, bounded problems (see the module docstring); the result's ``status``
    says whether x can be used.

    Args:
        c: Cost vector (length n).
        A_eq: Equality matrix (k x n), or None.
        b_eq: Right-hand side (length k), or None.
        C: Inequality matrix (p x n), or None.
        l: Lower bounds of C x (length p; ``-inf`` allowed; default ``-inf``).
        u: Upper bounds of C x (length p; ``inf`` allowed; default ``inf``).
        lb: Lower bounds of x (length n; ``-inf`` allowed), or None.
        ub: Upper bounds of x (length n; ``inf`` allowed), or None.
        settings: Solver settings; :class:`SolverSettings` defaults if None.
        x0: Optional primal warm start (length n).
        z0: Optional warm start of the C-row multipliers (length p).
        validate: Check shapes, finiteness and bounds (False skips it, for internal callers
            whose data are float arrays of the right shapes by construction).

    Returns:
        The :class:`LPResult`.

    Raises:
        InvalidInputError: on inconsistent shapes, non-finite data or crossed bounds.
    """
    return solve_qp(
        None, c, A_eq, b_eq, C, l, u, lb, ub, settings=settings, x0=x0, z0=z0, validate=validate
    )


def solve_qp(
    H: ArrayLike | None,
    g: ArrayLike,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    C: ArrayLike | None = None,
    l: ArrayLike | None = None,  # noqa: E741 - ProxQP's name
    u: ArrayLike | None = None,
    lb: ArrayLike | None = None,
    ub: ArrayLike | None = None,
    *,
    settings: SolverSettings | None = None,
    x0: ArrayLike | None = None,
    z0: ArrayLike | None = None,
    validate: bool = True,
) -> LPResult:
    """Minimise ½xᵀHx + gᵀx under the constraints of :func:`solve_lp` (H symmetric PSD).

    Args:
        H: n x n symmetric positive semi-definite matrix, or None for an LP.
        g: Linear cost (length n).
        A_eq: See :func:`solve_lp`.
        b_eq: See :func:`solve_lp`.
        C: See :func:`solve_lp`.
        l: See :func:`solve_lp`.
        u: See :func:`solve_lp`.
        lb: See :func:`solve_lp`.
        ub: See :func:`solve_lp`.
        settings: Solver settings; :class:`SolverSettings` defaults if None.
        x0: Optional primal warm start (length n).
        z0: Optional warm start of the C-row multipliers (length p).
        validate: See :func:`solve_lp`.

    Returns:
        The :class:`LPResult`.

    Raises:
        InvalidInputError: on inconsistent shapes, non-finite data or crossed bounds.
    """
    s = settings or _DEFAULT_SETTINGS
    problem = qp_problem(H, g, A_eq, b_eq, C, l, u, lb, ub, s.regularization, validate)
    qp = _new_qp(problem, s)
    _init(qp, problem, s)
    return _solve(qp, problem, s, x0, z0)


class DenseSolver:
    """A reusable ProxQP object for a sequence of problems of one shape.

    Each :meth:`solve` re-initialises the data of the kept ProxQP object and, when
    ``warm_start`` is set, starts from the previous solution: a sweep over slowly changing
    problems then converges in one or two iterations instead of ten or twenty.

    Args:
        settings: Solver settings; :class:`SolverSettings` defaults if None.
        warm_start: Start each solve from the previous solution of the same shape.
    """

    def __init__(self, settings: SolverSettings | None = None, warm_start: bool = True) -> None:
        self.settings = settings or SolverSettings()
        self.warm_start = warm_start
        self._qp: object | None = None
        self._shape: tuple[int, int, int, bool] | None = None
        self._last: LPResult | None = None

    def solve(
        self,
        H: ArrayLike | None,
        g: ArrayLike,
        A_eq: ArrayLike | None = None,
        b_eq: ArrayLike | None = None,
        C: ArrayLike | None = None,
        l: ArrayLike | None = None,  # noqa: E741 - ProxQP's name
        u: ArrayLike | None = None,
        lb: ArrayLike | None = None,
        ub: ArrayLike | None = None,
    ) -> LPResult:
        """Solve one problem (arguments as :func:`solve_qp`), reusing the ProxQP object."""
        s = self.settings
        problem = qp_problem(H, g, A_eq, b_eq, C, l, u, lb, ub, s.regularization)
        shape = (problem.n, problem.n_eq, problem.n_in, problem.H is None)
        if self._qp is None or shape != self._shape:
            self._qp = _new_qp(problem, s)
            self._shape = shape
            self._last = None
        _init(self._qp, problem, s)
        last = self._last if self.warm_start else None
        x0 = None if last is None or not last.success else last.x
        z0 = None
        if x0 is not None and last is not None:
            z0 = np.concatenate([last.z, last.z_bounds[problem.bounded]])
        result = _solve(self._qp, problem, s, x0, z0, z_full=True)
        self._last = result
        return result


@dataclass(frozen=True)
class RawSolution:
    """ProxQP's answer as returned, status mapped but residuals not rechecked.

    Attributes:
        status: ProxQP's status mapped to :class:`LPStatus` (never ``INACCURATE``: that
            verdict is the recheck's).
        x: Primal solution.
        z: Multipliers of the rows of C (ProxQP signs).
        iterations: ProxQP's iterations.
        solver_status: ProxQP's own status name.
    """

    status: LPStatus
    x: NDArray[np.float64]
    z: NDArray[np.float64]
    iterations: int
    solver_status: str


class RowLP:
    """A fixed-shape LP ``min cᵀx  s.t.  l ≤ C x ≤ u`` whose ProxQP object is reused.

    For callers that solve many LPs of one shape in a row, each from scratch (no warm
    start): the arrays are allocated once, the caller overwrites :attr:`C` in place (its
    shape, ``c``, ``l`` and ``u`` stay fixed) and calls :meth:`solve`, which hands ProxQP
    only the new C (``update`` instead of a new object and ``init``) and rechecks the
    answer with the same primal residual, dual residual, multiplier-sign and duality-gap
    tests as :func:`solve_lp`, on precomputed bound masks. Results are those of
    :func:`solve_lp` on the same data (ProxQP starts each solve from zero either way);
    the result's ``y`` and ``z_bounds`` are empty (there are no equalities or bounds), ``z``
    holds the row multipliers. Not thread-safe: keep one per thread.

    Args:
        c: Cost vector (length n), fixed.
        C: Initial constraint matrix (p x n); copied into :attr:`C`.
        l: Lower bounds of C x (length p, ``-inf`` allowed), fixed.
        u: Upper bounds of C x (length p, ``inf`` allowed), fixed.
        settings: Solver settings; :class:`SolverSettings` defaults if None.

    Attributes:
        C: The constraint matrix, C-contiguous; write the next problem's rows here.
    """

    def __init__(
        self,
        c: NDArray[np.float64],
        C: NDArray[np.float64],
        l: NDArray[np.float64],  # noqa: E741 - ProxQP's name
        u: NDArray[np.float64],
        settings: SolverSettings | None = None,
    ) -> None:
        self.settings = s = settings or _DEFAULT_SETTINGS
        self.C = np.array(C, dtype=float, order="C")
        p, n = self.C.shape
        self._c = np.array(c, dtype=float)
        lo = np.array(l, dtype=float)
        up = np.array(u, dtype=float)
        if self._c.shape != (n,) or lo.shape != (p,) or up.shape != (p,) or np.any(lo > up):
            raise InvalidInputError(f"RowLP: c, l, u do not fit a {p} x {n} C, or l > u")
        problem = qp_problem(None, self._c, None, None, self.C, lo, up, None, None, 0.0)
        self._qp = _new_qp(problem, s)
        self._qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS  # type: ignore[attr-defined]
        self._initialised = False
        self._lo_q = problem.lo_q
        self._up_q = problem.up_q
        # bound masks for the recheck: finite sides as 1.0/0.0, infinite ones as 0.0/1.0
        # (ProxQP reads |bound| ≥ PROXQP_INFINITY as infinite, and so does the recheck)
        has_u = up < PROXQP_INFINITY
        has_l = lo > -PROXQP_INFINITY
        self._fin_u = has_u.astype(float)
        self._fin_l = has_l.astype(float)
        self._inf_u = 1.0 - self._fin_u
        self._inf_l = 1.0 - self._fin_l
        self._up0 = np.where(has_u, up, 0.0)
        self._lo0 = np.where(has_l, lo, 0.0)
        self._data_scale = max(
            float(np.abs(self._c).max()),
            float(np.abs(self._up0).max(initial=0.0)),
            float(np.abs(self._lo0).max(initial=0.0)),
        )
        self._tol = s.residual_factor * s.eps

    def solve_unchecked(self) -> RawSolution:
        """Run ProxQP on the current :attr:`C` and map its status, without the recheck.

        For callers that verify a certificate of their own on ``x`` and ``z`` (a checked
        null vector and a weak-duality bound, say) before using them; :meth:`solve` is the
        checked version.
        """
        qp = self._qp
        if self._initialised:
            qp.update(C=self.C, update_preconditioner=False)  # type: ignore[attr-defined]
        else:
            qp.init(  # type: ignore[attr-defined]
                None,
                self._c,
                None,
                None,
                self.C,
                self._lo_q,
                self._up_q,
                compute_preconditioner=self.settings.preconditioner,
            )
            self._initialised = True
        qp.solve()  # type: ignore[attr-defined]
        res = qp.results  # type: ignore[attr-defined]
        info = res.info
        return RawSolution(
            _STATUS.get(info.status, LPStatus.NOT_RUN),
            np.array(res.x, dtype=float),
            np.array(res.z, dtype=float),
            int(info.iter),
            _NAMES.get(info.status, str(info.status)),
        )

    def solve(self) -> LPResult:
        """Solve the LP with the current :attr:`C`; the status says whether x is usable."""
        raw = self.solve_unchecked()
        C = self.C
        x, z, status = raw.x, raw.z, raw.status
        # the recheck of residuals(), for rows only: primal violation of either side,
        # stationarity c + Cᵀz = 0, no multiplier against an infinite side, complementarity
        Cx = C @ x
        slack_u = self._up0 - Cx
        slack_l = Cx - self._lo0
        zp = np.maximum(z, 0.0)
        zm = np.maximum(-z, 0.0)
        primal = max(
            0.0, -float((slack_u * self._fin_u).min()), -float((slack_l * self._fin_l).min())
        )
        dual = max(
            float(np.abs(self._c + C.T @ z).max()),
            float((zp * self._inf_u).max()),
            float((zm * self._inf_l).max()),
        )
        gap = float((zp * self._fin_u) @ np.abs(slack_u) + (zm * self._fin_l) @ np.abs(slack_l))
        objective = float(self._c @ x)
        scale = max(self._data_scale, float(np.abs(C).max()))
        tol = self._tol * (1.0 + scale)
        status = _rechecked(status, math.isfinite(objective), primal, dual, gap, tol)
        return LPResult(
            x=x,
            status=status,
            objective=objective,
            primal_residual=primal,
            dual_residual=dual,
            duality_gap=gap,
            iterations=raw.iterations,
            y=NO_MULTIPLIERS,
            z=z,
            z_bounds=NO_MULTIPLIERS,
            solver_status=raw.solver_status,
        )


# ------------------------------------------------------------------------------ internals


def _rechecked(
    status: LPStatus, finite: bool, primal: float, dual: float, gap: float, tol: float
) -> LPStatus:
    """ProxQP's status after the recheck of :func:`solve_qp` and :meth:`RowLP.solve`.

    A ``SOLVED`` stands only on a finite answer whose recomputed primal residual, dual
    residual and duality gap are all within ``tol``; anything else ProxQP called ``SOLVED``
    becomes ``INACCURATE`` (written so that a NaN residual fails too). Other statuses are
    kept.
    """
    if status is LPStatus.SOLVED and not (finite and primal <= tol and dual <= tol and gap <= tol):
        return LPStatus.INACCURATE
    return status


def _new_qp(problem: QPProblem, s: SolverSettings) -> object:
    dense = proxqp.dense
    hessian = dense.HessianType.Zero if problem.H is None else dense.HessianType.Dense
    backend = dense.DenseBackend.PrimalDualLDLT if s.primal_dual_backend else None
    if backend is None:
        qp = dense.QP(problem.n, problem.n_eq, problem.n_in, False, hessian)
    else:
        qp = dense.QP(problem.n, problem.n_eq, problem.n_in, False, hessian, backend)
    st = qp.settings
    st.eps_abs = s.eps
    st.eps_rel = 0.0
    st.max_iter = s.max_iter
    st.check_duality_gap = s.check_duality_gap
    st.eps_duality_gap_abs = s.eps
    st.eps_duality_gap_rel = 0.0
    st.eps_primal_inf = s.infeasibility_tol
    st.eps_dual_inf = s.infeasibility_tol
    if s.infeasibility_tol == 0:
        st.frequence_infeasibility_check = s.max_iter + 1  # tests off: skip computing them
    st.verbose = False
    if s.initial_mu_in is not None:
        st.default_mu_in = s.initial_mu_in
    if s.bcl_beta is not None:
        st.beta_bcl = s.bcl_beta
    return qp


def _init(qp: object, problem: QPProblem, s: SolverSettings) -> None:
    has_C = problem.C is not None
    qp.init(  # type: ignore[attr-defined]
        problem.H,
        problem.g,
        problem.A,
        problem.b,
        problem.C,
        problem.lo_q if has_C else None,
        problem.up_q if has_C else None,
        compute_preconditioner=s.preconditioner,
    )


def _solve(
    qp: object,
    problem: QPProblem,
    s: SolverSettings,
    x0: ArrayLike | None,
    z0: ArrayLike | None,
    z_full: bool = False,
) -> LPResult:
    st = qp.settings  # type: ignore[attr-defined]
    if x0 is None:
        st.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
        qp.solve()  # type: ignore[attr-defined]
    else:
        x_start = as_bound(x0, problem.n, 0.0, "x0")
        if not np.all(np.isfinite(x_start)):
            raise InvalidInputError("x0 has non-finite entries")
        z_start = np.zeros(problem.n_in)
        if z0 is not None:
            z_given = np.array(z0, dtype=float).reshape(-1)
            want = problem.n_in if z_full else problem.n_user_in
            if z_given.size != want or not np.all(np.isfinite(z_given)):
                raise InvalidInputError(f"z0 must be {want} finite numbers")
            z_start[: z_given.size] = z_given
        st.initial_guess = proxqp.InitialGuess.WARM_START
        qp.solve(x_start, np.zeros(problem.n_eq), z_start)  # type: ignore[attr-defined]
    res = qp.results  # type: ignore[attr-defined]
    x = np.array(res.x, dtype=float)
    y = np.array(res.y, dtype=float) if problem.n_eq else np.zeros(0)
    z_all = np.array(res.z, dtype=float)[: problem.n_in] if problem.n_in else np.zeros(0)
    primal, dual, gap, objective = residuals(problem, x, y, z_all)
    finite = bool(np.isfinite(x).all() and np.isfinite(objective))
    tol = s.residual_factor * s.eps * (1.0 + problem.scale)
    status = _rechecked(
        _STATUS.get(res.info.status, LPStatus.NOT_RUN), finite, primal, dual, gap, tol
    )
    z_bounds = np.zeros(problem.n)
    z_bounds[problem.bounded] = z_all[problem.n_user_in :]
    return LPResult(
        x=x,
        status=status,
        objective=objective,
        primal_residual=primal,
        dual_residual=dual,
        duality_gap=gap,
        iterations=int(res.info.iter),
        y=y,
        z=z_all[: problem.n_user_in],
        z_bounds=z_bounds,
        solver_status=_NAMES.get(res.info.status, str(res.info.status)),
    )
