"""The entry points of exact force closure: Algorithm 2 by the compiled Newton kernel.

:func:`force_closure` and :func:`force_closure_batch` gather the problem's arrays, resolve
the :class:`~prehensile.closure.force.NewtonSettings` into the kernel's parameter vector
(once per distinct set of arguments) and run :func:`prehensile.numerics.newton_kernel.run`
on a batch (a single grasp is a batch of one), then build the results from its packed
outputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...model.grasp import Grasp
from ...model.grasp_batch import GraspBatch
from ...numerics.validation import (
    MAX_COUNT,
    MAX_FORCE,
    as_floats,
    as_force_limit,
    is_real_number,
    require_bounded,
    require_range,
    summary,
)
from .problem import ForceClosureProblem, per_contact, warm_start
from .pyramid import DEFAULT_EDGES, pyramid_force_closure
from .results import (
    STATUS_CODES,
    BatchForceClosureResult,
    ForceClosureResult,
    Method,
    exact_result,
)
from .settings import NewtonSettings, resolve_settings

FloatArray = NDArray[np.float64]
_STATUS_NAMES = np.array(STATUS_CODES)


class _Prepared(NamedTuple):
    """Resolved settings and the kernel's parameter vectors for each kind of start."""

    settings: NewtonSettings
    default_start: FloatArray
    given_start: FloatArray


def force_closure(
    grasp: Grasp | ForceClosureProblem,
    *,
    method: Method = "exact",
    edges: int = DEFAULT_EDGES,
    y0: ArrayLike | ForceClosureResult | Any | None = None,
    f_min: float | ArrayLike | None = None,
    kappa: float | None = None,
    max_iterations: int | None = None,
    step: float | None = None,
    decrement_rtol: float | None = None,
    margin_tol: float | None = None,
    settings: NewtonSettings | None = None,
) -> ForceClosureResult:
    """Prehensility (Definition 6) and force closure (Corollary 1) of a grasp: Algorithm 2.

    Args:
        grasp: The :class:`~prehensile.Grasp`, or a one-grasp :class:`ForceClosureProblem`.
        method: ``"exact"`` (Algorithm 2 on the true cones) or ``"pyramid"`` (inscribed
            k-edge pyramids and one ProxSuite LP, the linearisation most tools use).
        edges: Pyramid edges k for ``method="pyramid"`` (planar contacts always use the two
            exact sector edges).
        y0: Warm start: internal-force coordinates (h,), or a previous result (its contact
            forces are projected onto this grasp's E, so the bases need not match). The
            default start is Eᵀ of the stacked cone axes, which maximises Σ f_n on the unit
            sphere, scaled to normal forces of about ``initial_force`` · f_min.
        f_min: Minimum normal force of Eq. (13), scalar or per contact (default
            ``settings.f_min``).
        kappa: κ of Eq. (15), the width of the quadratic continuation.
        max_iterations: Cap on Newton steps.
        step: ζ, the first trial step of each line search (Eq. 22 discretised).
        decrement_rtol: Convergence threshold on the Newton decrement relative to V.
        margin_tol: Bounds on t* within ±margin_tol make a grasp marginal.
        settings: The :class:`NewtonSettings` (the documented defaults if None); the
            arguments above that are given override its fields.

    Returns:
        The :class:`ForceClosureResult`; its ``check()`` verifies the certificate.

    Raises:
        InvalidInputError: on something that is not a Grasp or a one-grasp problem, bad
            parameters (not numbers, out of their ranges: ``f_min`` and ``kappa`` within
            [MIN_FORCE, MAX_FORCE], ``max_iterations`` from 1 to MAX_COUNT), or a y0 of the
            wrong size, not finite or with an entry above MAX_FORCE. A y0 longer than
            ``warm_start_limit`` · min f_min is scaled down to that length.
    """
    problem = one_grasp_problem(grasp, "force_closure")
    if problem.batch_size != 1:
        raise InvalidInputError(
            f"force_closure takes one grasp; this problem holds {problem.batch_size}: "
            "use force_closure_batch"
        )
    if method == "pyramid":
        if not (is_real_number(edges) and float(edges).is_integer()):
            raise InvalidInputError(f"edges must be an integer, got {summary(edges)}")
        return pyramid_force_closure(problem, int(require_range(edges, "edges", 0, MAX_COUNT)))
    if method != "exact":
        raise InvalidInputError(f'method must be "exact" or "pyramid", got "{method}"')
    y_start = None if y0 is None else warm_start(problem, _checked_start(y0))
    run = _prepared(settings, kappa, max_iterations, step, decrement_rtol, margin_tol)
    if f_min is not None:
        f_min = as_force_limit(f_min, "f_min")
    return _solve_one(problem, y_start, f_min, run)


def force_closure_batch(
    grasps: Sequence[Grasp] | GraspBatch | ForceClosureProblem,
    *,
    y0: ArrayLike | None = None,
    f_min: float | ArrayLike | None = None,
    kappa: float | None = None,
    max_iterations: int | None = None,
    step: float | None = None,
    decrement_rtol: float | None = None,
    margin_tol: float | None = None,
    settings: NewtonSettings | None = None,
) -> BatchForceClosureResult:
    """Algorithm 2 for many grasps of one contact layout at once.

    The arrays of all grasps are gathered once and the compiled kernel decides one grasp
    after the other; verdicts and certificates are those of :func:`force_closure` (the same
    code). Planning code scoring many candidates should call this, or build a
    :class:`ForceClosureProblem` with :meth:`~ForceClosureProblem.from_arrays`.

    Args:
        grasps: Grasps with the same contact layout, a :class:`~prehensile.GraspBatch`
            (:meth:`prehensile.Hand.grasp_batch`: one hand at many configurations), or a
            :class:`ForceClosureProblem` (:meth:`ForceClosureProblem.from_arrays` for plain
            arrays).
        y0: (B, h) warm starts (for example a previous result's ``y``), or None.
        f_min: Minimum normal force, scalar, per contact (n,) or per grasp (B, n).
        kappa: κ of Eq. (15).
        max_iterations: Cap on Newton steps.
        step: ζ, the first trial step of each line search.
        decrement_rtol: Convergence threshold on the Newton decrement relative to V.
        margin_tol: Bounds on t* within ±margin_tol make a grasp marginal.
        settings: The :class:`NewtonSettings` (defaults if None), overridden by the above.

    Returns:
        The :class:`BatchForceClosureResult`.

    Raises:
        InvalidInputError: as :func:`force_closure`, and for grasps that are not a sequence
            of :class:`~prehensile.Grasp` with one contact layout.
    """
    if isinstance(grasps, ForceClosureProblem):
        problem = grasps
    elif isinstance(grasps, GraspBatch):
        problem = ForceClosureProblem.from_grasp_batch(grasps)
    else:
        if isinstance(grasps, (str, bytes, Grasp)) or grasps is None:
            raise InvalidInputError(
                f"grasps must be a sequence of Grasp or a ForceClosureProblem, got "
                f"{summary(grasps)}"
            )
        try:
            items = list(grasps)
        except TypeError:
            raise InvalidInputError(
                f"grasps must be a sequence of Grasp or a ForceClosureProblem, got "
                f"{summary(grasps)}"
            ) from None
        for b, g in enumerate(items):
            if not isinstance(g, Grasp):
                raise InvalidInputError(f"grasps[{b}] is not a Grasp: {summary(g)}")
        problem = ForceClosureProblem.from_grasps(items)
    y_start = None
    if y0 is not None:
        y_start = as_floats(y0, "y0")
        if y_start.shape != (problem.batch_size, problem.h) or not np.all(np.isfinite(y_start)):
            raise InvalidInputError(
                f"y0 must be a finite {(problem.batch_size, problem.h)} array, got shape "
                f"{y_start.shape}"
            )
        require_bounded(y_start, "y0", MAX_FORCE)
    run = _prepared(settings, kappa, max_iterations, step, decrement_rtol, margin_tol)
    if f_min is not None:
        f_min = as_force_limit(f_min, "f_min")
    return _run(problem, y_start, f_min, run)


def one_grasp_problem(grasp: object, caller: str) -> ForceClosureProblem:
    """The problem of a Grasp (or the problem given), or a typed error naming ``caller``.

    Raises:
        InvalidInputError: if ``grasp`` is neither a Grasp nor a ForceClosureProblem.
    """
    if isinstance(grasp, ForceClosureProblem):
        return grasp
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(
            f"{caller} takes a Grasp or a ForceClosureProblem, got {summary(grasp)}"
        )
    return ForceClosureProblem.from_grasp(grasp)


def _checked_start(y0: Any) -> Any:
    """y0 itself if it is a previous result, else checked: finite numbers up to MAX_FORCE."""
    if hasattr(y0, "contact_forces"):
        return y0
    return require_bounded(as_floats(y0, "y0"), "y0", MAX_FORCE)


def _prepared(
    settings: NewtonSettings | None,
    kappa: float | None,
    max_iterations: int | None,
    step: float | None,
    decrement_rtol: float | None,
    margin_tol: float | None,
) -> _Prepared:
    """:func:`_prepare`, memoised; unhashable arguments go to the plain function.

    An unhashable argument (a list where a number belongs) cannot be a memo key: the
    unmemoised function runs, and the settings check names the argument.
    """
    try:
        return _prepare(settings, kappa, max_iterations, step, decrement_rtol, margin_tol)
    except TypeError:  # unhashable: not a number
        return _prepare.__wrapped__(
            settings, kappa, max_iterations, step, decrement_rtol, margin_tol
        )


def _solve_one(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike | None,
    run: _Prepared,
) -> ForceClosureResult:
    """Algorithm 2 for one grasp (the compiled kernel on a batch of one)."""
    y, ints, out = _kernel_run(problem, None if y0 is None else y0[None], f_min, run)
    n = len(problem.models)
    m = problem.E.shape[1]
    code, its = ints[0].tolist()
    row = out[0]
    lower, upper, V = row[:3].tolist()
    lam = None
    normal_parts = None
    if not math.isnan(row[3 + n]):  # the kernel's dual: views of a fresh array
        dual = row[3 + 2 * n + m :]
        lam = tuple([dual[s] for s in problem.slices])
        normal_parts = row[3 + n : 3 + 2 * n].tolist()
    return exact_result(
        problem,
        0,
        STATUS_CODES[code],
        y[0],
        row[3 + 2 * n : 3 + 2 * n + m],
        row[3 : 3 + n],
        lam,
        normal_parts,
        (lower, upper),
        its,
        V,
    )


def _kernel_run(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike | None,
    run: _Prepared,
) -> tuple[NDArray[Any], ...]:
    """Algorithm 2 on every grasp of ``problem`` by the compiled kernel.

    Returns y (B, h) and the kernel's packed outputs
    (:func:`prehensile.numerics.newton_kernel.run`): codes and iterations, and by columns
    the bounds on t* and V, the friction margins, the dual's normal parts, the contact
    forces and the dual vectors.
    """
    B = problem.E.shape[0]
    h = problem.E.shape[2]
    fmin = per_contact(
        run.settings.f_min if f_min is None else f_min, B, len(problem.models), "f_min"
    )
    if y0 is None:
        params = run.default_start
        y = np.zeros((B, h))
    else:
        params = run.given_start
        y = np.array(y0, dtype=float, order="C")
        # only a start's direction matters: one beyond force_limit · f_min would end at once
        cap = run.settings.warm_start_limit * float(fmin.min())
        squares = np.einsum("bh,bh->b", y, y)  # entries <= MAX_FORCE: no overflow
        if squares.max(initial=0.0) > cap * cap:
            long = squares > cap * cap
            y[long] *= (cap / np.sqrt(squares[long]))[:, None]
    return (y, *_newton_module().run(*problem.kernel_arrays, fmin, y, params))


@lru_cache(maxsize=1)
def _newton_module() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ...numerics import newton_kernel as _newton

    return _newton


@lru_cache(maxsize=16)
def _prepare(
    settings: NewtonSettings | None,
    kappa: float | None,
    max_iterations: int | None,
    step: float | None,
    decrement_rtol: float | None,
    margin_tol: float | None,
) -> _Prepared:
    """:func:`resolve_settings` and its two kernel vectors (default start or given y).

    Memoised on the arguments, so that a call with the defaults pays one dict look-up.
    """
    s = resolve_settings(settings, kappa, max_iterations, step, decrement_rtol, margin_tol)
    order = _newton_module().PARAMETERS
    return _Prepared(s, s.kernel_params(order, True), s.kernel_params(order, False))


# ====================================================================== the batch


def _run(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike | None,
    run: _Prepared,
) -> BatchForceClosureResult:
    """Algorithm 2 on a batch: damped Newton on V(0, y) for each grasp until it is decided."""
    y, ints, out = _kernel_run(problem, y0, f_min, run)
    n = len(problem.models)
    m = problem.E.shape[1]
    code = ints[:, 0]
    prehensile = code == 1
    return BatchForceClosureResult(
        status=_STATUS_NAMES[code],
        is_prehensile=prehensile,
        is_force_closure=prehensile & problem.full_rank,
        y=y,
        contact_forces=out[:, 3 + 2 * n : 3 + 2 * n + m],
        friction_margins=out[:, 3 : 3 + n],
        dual=out[:, 3 + 2 * n + m :],
        margin_lower=out[:, 0],
        margin_upper=out[:, 1],
        iterations=ints[:, 1],
        V=out[:, 2],
        problem=problem,
    )
