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

Besides ProxQP, :func:`solve_standard_lp` is a small dense simplex (Dantzig's self-dual
parametric method) for standard-form LPs with few rows and a good guess of the optimal
basis: on the form-closure LP with 6 rows and 20 columns it needs about two pivots on
average and less than half of ProxQP's time. It rechecks nothing; its callers verify the basis
they get (a weak-duality bound, a certificate) and fall back to ProxQP when it fails.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from proxsuite import proxqp
from scipy.linalg import lapack

from ..errors import InvalidInputError

#: ProxQP's absolute stopping tolerance (primal, dual and duality-gap residuals).
DEFAULT_EPS = 1e-9
#: ProxQP's outer-iteration cap.
DEFAULT_MAX_ITER = 10_000
#: A solution is accepted when every recomputed residual is below
#: ``RESIDUAL_FACTOR * eps * (1 + data scale)``; the slack covers ProxQP measuring its
#: residuals on its own (scaled) iterate.
RESIDUAL_FACTOR = 100.0
#: Magnitude ProxQP treats as an infinite bound.
PROXQP_INFINITY = 1e20


class LPStatus(enum.Enum):
    """Outcome of a solve, ProxQP's status mapped one to one, plus ``INACCURATE``."""

    SOLVED = "solved"
    """Converged, and the recomputed residuals and duality gap are within tolerance."""
    MAX_ITER_REACHED = "max_iter_reached"
    """ProxQP ran out of iterations (also what happens on many infeasible problems)."""
    PRIMAL_INFEASIBLE = "primal_infeasible"
    """ProxQP's infeasibility certificate fired (unreliable: pose feasible problems)."""
    DUAL_INFEASIBLE = "dual_infeasible"
    """The problem looks unbounded."""
    SOLVED_CLOSEST_PRIMAL_FEASIBLE = "solved_closest_primal_feasible"
    """Only with ``primal_infeasibility_solving``: x is the closest feasible point, not a
    solution."""
    NOT_RUN = "not_run"
    """The solver was not run."""
    INACCURATE = "inaccurate"
    """ProxQP reported success but the residuals recomputed here exceed the tolerance."""


_STATUS: dict[object, LPStatus] = {
    proxqp.PROXQP_SOLVED: LPStatus.SOLVED,
    proxqp.PROXQP_MAX_ITER_REACHED: LPStatus.MAX_ITER_REACHED,
    proxqp.PROXQP_PRIMAL_INFEASIBLE: LPStatus.PRIMAL_INFEASIBLE,
    proxqp.PROXQP_DUAL_INFEASIBLE: LPStatus.DUAL_INFEASIBLE,
    proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: LPStatus.SOLVED_CLOSEST_PRIMAL_FEASIBLE,
    proxqp.PROXQP_NOT_RUN: LPStatus.NOT_RUN,
}


_NAMES = {key: str(key).rsplit(".", 1)[-1] for key in _STATUS}


@dataclass(frozen=True)
class SolverSettings:
    """ProxQP settings used by :func:`solve_qp` and :class:`DenseSolver`.

    Attributes:
        eps: Absolute tolerance handed to ProxQP (``eps_abs`` and the duality-gap
            tolerance); ``eps_rel`` is 0.
        max_iter: Outer-iteration cap.
        check_duality_gap: Let ProxQP stop only once the duality gap is small too. Needed
            on LPs (see the module docstring); turn off only for strictly convex QPs.
        residual_factor: Acceptance slack of the residual recheck, see
            :data:`RESIDUAL_FACTOR`.
        preconditioner: Run ProxQP's Ruiz equilibration (slower on small, well-scaled
            problems; worth it on badly scaled ones).
        primal_dual_backend: Use the primal-dual LDLᵀ dense backend (fast on LPs with many
            inequalities); False lets ProxQP choose.
        regularization: ρ_H ≥ 0 added to H's diagonal (turns an LP into a strictly convex QP
            whose solution is the least-norm optimum when ρ_H → 0; 0 keeps the LP exact).
        infeasibility_tol: ProxQP's ``eps_primal_inf`` and ``eps_dual_inf``. The default 0
            switches its infeasibility tests off: at ProxQP's own default (1e-4) they
            declared about one in ten random feasible, bounded LPs PRIMAL_INFEASIBLE (and
            still 1 % at 1e-12). Infeasible problems then run to ``max_iter``.
        initial_mu_in: ProxQP's starting inequality penalty ``default_mu_in`` (None keeps
            ProxQP's 0.1). Smaller starts need fewer outer (μ-update) iterations on
            well-scaled LPs: 1e-3 saves about 40 % of them on the form-closure LPs.
        bcl_beta: ProxQP's ``beta_bcl`` in (0, 1), the exponent of its tolerance schedule
            between μ updates (None keeps ProxQP's 0.9); 0.5 saves about 6 % of the
            iterations on the form-closure LPs.
    """

    eps: float = DEFAULT_EPS
    max_iter: int = DEFAULT_MAX_ITER
    check_duality_gap: bool = True
    residual_factor: float = RESIDUAL_FACTOR
    preconditioner: bool = False
    primal_dual_backend: bool = True
    regularization: float = 0.0
    infeasibility_tol: float = 0.0
    initial_mu_in: float | None = None
    bcl_beta: float | None = None

    def __post_init__(self) -> None:
        if self.bcl_beta is not None and not (0 < self.bcl_beta < 1):
            raise InvalidInputError(f"SolverSettings.bcl_beta = {self.bcl_beta} must be in (0, 1)")
        if self.initial_mu_in is not None and not (
            np.isfinite(self.initial_mu_in) and self.initial_mu_in > 0
        ):
            raise InvalidInputError(
                f"SolverSettings.initial_mu_in = {self.initial_mu_in} must be finite and > 0"
            )
        if not (np.isfinite(self.eps) and self.eps > 0):
            raise InvalidInputError(f"SolverSettings.eps = {self.eps} must be finite and > 0")
        if self.max_iter < 1:
            raise InvalidInputError(f"SolverSettings.max_iter = {self.max_iter} must be >= 1")
        if not (np.isfinite(self.infeasibility_tol) and self.infeasibility_tol >= 0):
            raise InvalidInputError(
                f"SolverSettings.infeasibility_tol = {self.infeasibility_tol} must be >= 0"
            )
        if not (np.isfinite(self.regularization) and self.regularization >= 0):
            raise InvalidInputError(
                f"SolverSettings.regularization = {self.regularization} must be finite, >= 0"
            )


_DEFAULT_SETTINGS = SolverSettings()


@dataclass(frozen=True)
class LPResult:
    """Solution of an LP or QP with residuals recomputed independently of ProxQP.

    Attributes:
        x: Primal solution (length n). Meaningful only when ``success``.
        status: :class:`LPStatus`; only ``SOLVED`` means x can be used.
        objective: ½ xᵀHx + gᵀx at x.
        primal_residual: Largest violation of A_eq x = b_eq, l ≤ Cx ≤ u, lb ≤ x ≤ ub.
        dual_residual: ‖Hx + g + A_eqᵀy + Cᵀz + z_bounds‖∞, plus any multiplier of the
            wrong sign (on an infinite bound).
        duality_gap: Σ |z_i| × (slack of the bound z_i acts on), the complementarity gap.
        iterations: ProxQP's outer iterations.
        y: Equality multipliers (length of b_eq).
        z: Multipliers of the rows of C (ProxQP signs: > 0 upper active, < 0 lower active).
        z_bounds: Multipliers of the variable bounds lb ≤ x ≤ ub (0 where unbounded).
        solver_status: ProxQP's own status name, for messages.
    """

    x: NDArray[np.float64]
    status: LPStatus
    objective: float
    primal_residual: float
    dual_residual: float
    duality_gap: float
    iterations: int
    y: NDArray[np.float64] = field(repr=False)
    z: NDArray[np.float64] = field(repr=False)
    z_bounds: NDArray[np.float64] = field(repr=False)
    solver_status: str = ""

    @property
    def success(self) -> bool:
        """True when the status is ``SOLVED`` (converged and rechecked)."""
        return self.status is LPStatus.SOLVED


@dataclass(slots=True)
class _Problem:
    """A validated problem in ProxQP's form, bounds folded into C."""

    n: int
    H: NDArray[np.float64] | None
    g: NDArray[np.float64]
    A: NDArray[np.float64] | None
    b: NDArray[np.float64] | None
    C: NDArray[np.float64] | None
    lo: NDArray[np.float64]  # bounds of C x, ±inf allowed (empty when C is None)
    up: NDArray[np.float64]
    n_user_in: int
    bounded: NDArray[np.intp]
    scale: float
    # derived once for the residual recheck: the upper and lower bounds stacked as
    # (u; −l) with infinities replaced by 0, 1.0 where finite, 1.0 where infinite; and the
    # bounds clipped to ProxQP's infinity
    bounds2: NDArray[np.float64] = field(repr=False)  # (up0; −lo0)
    finite2: NDArray[np.float64] = field(repr=False)
    infinite2: NDArray[np.float64] = field(repr=False)
    lo_q: NDArray[np.float64] = field(repr=False)
    up_q: NDArray[np.float64] = field(repr=False)

    @property
    def n_eq(self) -> int:
        return 0 if self.A is None else int(self.A.shape[0])

    @property
    def n_in(self) -> int:
        return 0 if self.C is None else int(self.C.shape[0])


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
    problem = _problem(H, g, A_eq, b_eq, C, l, u, lb, ub, s.regularization, validate)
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
        problem = _problem(H, g, A_eq, b_eq, C, l, u, lb, ub, s.regularization)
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
        problem = _problem(None, self._c, None, None, self.C, lo, up, None, None, 0.0)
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
        # the recheck of _residuals, for rows only: primal violation of either side,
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
        # written so that a NaN anywhere fails too
        if status is LPStatus.SOLVED and not (
            primal <= tol and dual <= tol and gap <= tol and math.isfinite(objective)
        ):
            status = LPStatus.INACCURATE
        return LPResult(
            x=x,
            status=status,
            objective=objective,
            primal_residual=primal,
            dual_residual=dual,
            duality_gap=gap,
            iterations=raw.iterations,
            y=_EMPTY,
            z=z,
            z_bounds=_EMPTY,
            solver_status=raw.solver_status,
        )


_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


# ------------------------------------------------------------------------------ internals


def _problem(
    H: ArrayLike | None,
    g: ArrayLike,
    A_eq: ArrayLike | None,
    b_eq: ArrayLike | None,
    C: ArrayLike | None,
    l: ArrayLike | None,  # noqa: E741
    u: ArrayLike | None,
    lb: ArrayLike | None,
    ub: ArrayLike | None,
    regularization: float,
    validate: bool = True,
) -> _Problem:
    g_arr = _array(g, "g (cost)", 1, None, validate)
    n = int(g_arr.size)
    if n == 0:
        raise InvalidInputError("an LP/QP needs at least one variable")
    H_arr = None if H is None else _array(H, "H", 2, (n, n), validate)
    if regularization > 0:
        H_arr = (np.zeros((n, n)) if H_arr is None else H_arr) + regularization * np.eye(n)
    A_arr = b_arr = None
    if A_eq is not None:
        A_arr = _array(A_eq, "A_eq", 2, (None, n), validate)
        k = A_arr.shape[0]
        b_arr = np.zeros(k) if b_eq is None else _array(b_eq, "b_eq", 1, (k,), validate)
        if k == 0:
            A_arr = b_arr = None
    elif b_eq is not None:
        raise InvalidInputError("b_eq given without A_eq")
    blocks: list[NDArray[np.float64]] = []
    lows: list[NDArray[np.float64]] = []
    ups: list[NDArray[np.float64]] = []
    n_user = 0
    if C is not None:
        C_arr = _array(C, "C", 2, (None, n), validate)
        n_user = C_arr.shape[0]
        blocks.append(C_arr)
        lows.append(_bound(l, n_user, -np.inf, "l", validate))
        ups.append(_bound(u, n_user, np.inf, "u", validate))
    elif l is not None or u is not None:
        raise InvalidInputError("l or u given without C")
    if lb is None and ub is None:
        bounded = np.zeros(0, dtype=np.intp)
    else:
        lo = _bound(lb, n, -np.inf, "lb", validate)
        hi = _bound(ub, n, np.inf, "ub", validate)
        bounded = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
    if bounded.size:
        blocks.append(np.eye(n)[bounded])
        lows.append(lo[bounded])
        ups.append(hi[bounded])
    C_all = None
    l_all = u_all = np.zeros(0)
    if blocks:
        C_all = np.vstack(blocks) if len(blocks) > 1 else blocks[0]
        l_all = np.concatenate(lows) if len(lows) > 1 else lows[0]
        u_all = np.concatenate(ups) if len(ups) > 1 else ups[0]
        crossed = np.flatnonzero(l_all > u_all) if validate else np.zeros(0, dtype=np.intp)
        if crossed.size:
            i = int(crossed[0])
            raise InvalidInputError(
                f"bounds cross at inequality row {i}: lower {l_all[i]} > upper {u_all[i]}"
            )
    lo_ok = np.isfinite(l_all)
    up_ok = np.isfinite(u_all)
    lo0 = np.where(lo_ok, l_all, 0.0)
    up0 = np.where(up_ok, u_all, 0.0)
    bounds2 = np.concatenate((up0, -lo0))
    scale = max(
        float(np.abs(M).max()) if M is not None and M.size else 0.0
        for M in (g_arr, H_arr, A_arr, b_arr, C_all, bounds2)
    )
    finite2 = np.concatenate((up_ok, lo_ok)).astype(float)
    return _Problem(
        n,
        H_arr,
        g_arr,
        A_arr,
        b_arr,
        C_all,
        l_all,
        u_all,
        n_user,
        bounded,
        scale,
        bounds2,
        finite2,
        1.0 - finite2,
        np.maximum(l_all, -PROXQP_INFINITY),
        np.minimum(u_all, PROXQP_INFINITY),
    )


def _array(
    value: ArrayLike,
    name: str,
    ndim: int,
    shape: tuple[int | None, ...] | None = None,
    validate: bool = True,
) -> NDArray[np.float64]:
    if not validate:
        return np.asarray(value, dtype=float)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} is not an array of numbers") from exc
    if ndim == 2 and arr.ndim == 1 and shape is not None and shape[1] == arr.size:
        arr = arr[None, :]
    if arr.ndim != ndim or (
        shape is not None
        and any(w is not None and w != s for w, s in zip(shape, arr.shape, strict=True))
    ):
        raise InvalidInputError(f"{name} has shape {arr.shape}, expected {shape or ndim}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} has non-finite entries")
    return arr


def _bound(
    value: ArrayLike | None, size: int, default: float, name: str, validate: bool = True
) -> NDArray[np.float64]:
    if value is None:
        return np.full(size, default)
    if not validate:
        return np.asarray(value, dtype=float)
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} is not a vector of numbers") from exc
    if arr.size == 1 and size != 1:
        arr = np.full(size, arr[0])
    if arr.size != size:
        raise InvalidInputError(f"{name} has {arr.size} entries, expected {size}")
    if np.isnan(arr).any():
        raise InvalidInputError(f"{name} has NaN entries")
    return arr


def _new_qp(problem: _Problem, s: SolverSettings) -> object:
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


def _init(qp: object, problem: _Problem, s: SolverSettings) -> None:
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
    problem: _Problem,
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
        x_start = _bound(x0, problem.n, 0.0, "x0")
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
    status = _STATUS.get(res.info.status, LPStatus.NOT_RUN)
    primal, dual, gap, objective = _residuals(problem, x, y, z_all)
    if not (np.isfinite(x).all() and np.isfinite(objective)):
        status = LPStatus.INACCURATE if status is LPStatus.SOLVED else status
    tol = s.residual_factor * s.eps * (1.0 + problem.scale)
    # written so that a NaN residual fails too
    if status is LPStatus.SOLVED and not (primal <= tol and dual <= tol and gap <= tol):
        status = LPStatus.INACCURATE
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


def _residuals(
    p: _Problem, x: NDArray[np.float64], y: NDArray[np.float64], z: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """Primal residual, dual residual, complementarity gap and objective, recomputed."""
    grad = p.g.copy()
    objective = float(p.g @ x)
    if p.H is not None:
        Hx = p.H @ x
        grad += Hx
        objective += 0.5 * float(x @ Hx)
    primal = 0.0
    if p.A is not None and p.b is not None:
        primal = float(np.abs(p.A @ x - p.b).max())
        grad += p.A.T @ y
    dual_sign = 0.0
    gap = 0.0
    if p.C is not None:
        Cx = p.C @ x
        grad += p.C.T @ z
        # upper and lower sides stacked: slack ≥ 0 when feasible (0 on infinite bounds),
        # multiplier z⁺ on the upper side, z⁻ on the lower one (ProxQP's signs)
        slack = (p.bounds2 - np.concatenate((Cx, -Cx))) * p.finite2
        primal = max(primal, -float(slack.min()))
        z2 = np.maximum(np.concatenate((z, -z)), 0.0)
        gap = float(z2 @ np.abs(slack))
        # a multiplier pushing against an infinite bound is dual infeasibility
        dual_sign = float((z2 * p.infinite2).max())
    dual = max(float(np.abs(grad).max()), dual_sign)
    return primal, dual, gap, objective


# ------------------------------------------------------------------ basis (simplex) solver

#: Tableau entries of magnitude at most ``PIVOT_TOL`` are not used as pivots in
#: :func:`solve_standard_lp`. Absolute: the tableau B⁻¹[A | b] does not change when the
#: rows of A and b are scaled.
PIVOT_TOL = 1e-11
#: :func:`solve_standard_lp` refuses a starting basis whose LU factors have pivots
#: smaller than ``BASIS_RCOND`` times the largest (singular to working precision).
BASIS_RCOND = 1e-10
#: Pivot cap of :func:`solve_standard_lp` (then ``MAX_ITER_REACHED``; cycling on a
#: degenerate problem ends there too).
MAX_PIVOTS = 64


# identity blocks of the simplex tableau, by size (read only)
_EYES: dict[int, NDArray[np.float64]] = {}


@dataclass(frozen=True)
class BasisSolution:
    """Outcome of :func:`solve_standard_lp`: a basis and what it proves, not rechecked.

    Attributes:
        status: ``SOLVED`` (the basis looked optimal), ``PRIMAL_INFEASIBLE`` (see ``ray``),
            ``DUAL_INFEASIBLE`` (unbounded below), ``MAX_ITER_REACHED``, or ``NOT_RUN``
            (the starting basis was singular, see :data:`BASIS_RCOND`).
        basis: The m column indices of the final basis.
        x: For ``SOLVED``, the basic solution (length n, read from the tableau); zeros
            otherwise.
        reduced_costs: For ``SOLVED``, c − Aᵀv with v = B⁻ᵀc_B the dual solution (length
            n, read from the tableau: ≥ 0 at an optimum, 0 on the basis); zeros otherwise.
        ray: For ``PRIMAL_INFEASIBLE``, a Farkas vector y (length m, a row of B⁻¹) with
            yᵀA ≥ 0 and yᵀb < 0 as the tableau saw it; None otherwise.
        pivots: Number of pivots made.
    """

    status: LPStatus
    basis: NDArray[np.intp]
    x: NDArray[np.float64]
    reduced_costs: NDArray[np.float64]
    ray: NDArray[np.float64] | None
    pivots: int


def solve_standard_lp(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    c: NDArray[np.float64],
    basis: ArrayLike,
    *,
    max_pivots: int = MAX_PIVOTS,
    pivot_tol: float = PIVOT_TOL,
) -> BasisSolution:
    """Minimise cᵀx s.t. A x = b, x ≥ 0 by a dense simplex from a starting basis.

    For LPs with few rows (m ≤ 6, say) and a good guess of the optimal basis, where a
    handful of pivots on an (m + 2) x (n + m + 2) tableau costs less than one interior-point
    solve. The method is Dantzig's self-dual parametric simplex: b and the reduced costs
    are perturbed by μ·1 on the starting basis, which is optimal for μ large enough; each
    pivot (a primal one on a reduced cost, or a dual one on a basic value, whichever
    limits μ) lowers the smallest μ at which the basis stays optimal, until μ ≤ 0. No
    phase 1 is needed, from any non-singular starting basis.

    Nothing here is rechecked: x and the reduced costs are the tableau's (round-off
    accumulates over the pivots), for the caller to verify (x ≥ 0, A x = b, reduced costs
    ≥ 0, or a bound of its own), and a ``PRIMAL_INFEASIBLE`` answer comes with a Farkas
    ray to check.

    Args:
        A: m x n constraint matrix (float), n > m.
        b: Right-hand side (length m).
        c: Cost (length n).
        basis: m distinct column indices whose columns of A are independent.
        max_pivots: Pivot cap, see :data:`MAX_PIVOTS`.
        pivot_tol: Pivot and feasibility tolerance, see :data:`PIVOT_TOL`.

    Returns:
        The :class:`BasisSolution`.
    """
    m, n = A.shape
    S = np.array(basis, dtype=np.intp)
    # tableau rows 0..m−1: B⁻¹[A | b | B·1 | I] (the last block B⁻¹ itself, for a Farkas
    # ray); row m: reduced costs [c − c_Bᵀ B⁻¹A | −c_Bᵀ B⁻¹b | ·]; row m + 1: the cost
    # perturbation, 1 on the starting non-basic columns
    W = np.zeros((m + 2, n + 2 + m))
    W[:m, :n] = A
    W[:m, n] = b
    eye = _EYES.get(m)
    if eye is None:
        eye = _EYES[m] = np.eye(m)
        eye.flags.writeable = False
    W[:m, n + 2 :] = eye
    tol = pivot_tol
    lu, _, T, info = lapack.dgesv(A[:, S], W[:m])
    diag = np.abs(lu.diagonal())
    # singular to working precision: LU's pivots spread over more than 1/BASIS_RCOND
    if info != 0 or not float(diag.min()) > BASIS_RCOND * float(diag.max()):
        return BasisSolution(LPStatus.NOT_RUN, S, np.zeros(n), np.zeros(n), None, 0)
    W[:m] = T
    W[:m, n + 1] = 1.0
    W[m, :n] = c
    W[m] -= c[S] @ W[:m]
    W[m + 1, :n] = 1.0
    W[m + 1, S] = 0.0
    status = LPStatus.MAX_ITER_REACHED
    ray = None
    pivots = 0
    rows = range(m)
    cols = range(n)
    # the ratio tests run on Python floats: for these few rows and columns a loop is
    # cheaper than a dozen numpy calls on tiny arrays
    while True:
        b_now = W[:m, n].tolist()
        b_pert = W[:m, n + 1].tolist()
        r_now = W[m, :n].tolist()
        r_pert = W[m + 1, :n].tolist()
        # μ at which the basis stops being optimal: max of −b_i/β_i and −r_j/γ_j over the
        # β_i, γ_j > 0, clipped at 0 from below, which is all the test μ ≤ 0 needs
        mu_b = 0.0
        p = 0
        for i in rows:
            if b_pert[i] > tol:
                ratio = -b_now[i] / b_pert[i]
                if ratio > mu_b:
                    mu_b, p = ratio, i
        mu_r = 0.0
        q = 0
        for j in cols:
            if r_pert[j] > tol:
                ratio = -r_now[j] / r_pert[j]
                if ratio > mu_r:
                    mu_r, q = ratio, j
        if mu_b <= 0.0 and mu_r <= 0.0:
            status = LPStatus.SOLVED
            break
        if pivots >= max_pivots:
            break
        if mu_b >= mu_r:
            # dual pivot: basic variable p leaves; entering column by the dual ratio test
            # (the smallest (r_j + μγ_j)/(−W_pj) over W_pj < 0)
            row = W[p, :n].tolist()
            best = -math.inf
            q = -1
            for j in cols:
                if row[j] < -tol:
                    ratio = (r_now[j] + mu_b * r_pert[j]) / row[j]
                    if ratio > best:
                        best, q = ratio, j
            if q < 0:
                # row p reads (B⁻¹A)_p ≥ 0 with (B⁻¹b)_p < 0: infeasible (Farkas)
                status = LPStatus.PRIMAL_INFEASIBLE
                ray = W[p, n + 2 :].copy()  # row p of B⁻¹: yᵀA = (B⁻¹A)_p, yᵀb = (B⁻¹b)_p
                break
        else:
            # primal pivot: column q enters; leaving row by the primal ratio test
            col = W[:m, q].tolist()
            best = math.inf
            p = -1
            for i in rows:
                if col[i] > tol:
                    ratio = (b_now[i] + mu_r * b_pert[i]) / col[i]
                    if ratio < best:
                        best, p = ratio, i
            if p < 0:
                status = LPStatus.DUAL_INFEASIBLE
                break
        pivot = W[p] / W[p, q]
        W -= W[:, q, None] * pivot
        W[p] = pivot
        S[p] = q
        pivots += 1
    x = np.zeros(n)
    if status is LPStatus.SOLVED:
        x[S] = W[:m, n]
        return BasisSolution(status, S, x, W[m, :n].copy(), None, pivots)
    return BasisSolution(status, S, x, np.zeros(n), ray, pivots)
