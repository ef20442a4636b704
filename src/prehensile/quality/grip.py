"""The optimal grip: the least effort that holds a load, on the exact cones, certified.

Among the forces the hand can produce under the load w, p = p_w + E y (Eq. 9,
:mod:`prehensile.quality.grasp_stiffness`), find the y with every contact pressing at least
f_min strictly inside its exact friction cone and every ``|τ_j| = |J_jᵀp|`` ≤ τmax_j, that
minimises the effort

    ½‖Jᵀp‖² + ½ ρ‖J‖_F²‖p‖²   (``effort="torque"``, the default with a Jacobian), or
    ½‖p‖²                     (``effort="force"``),

ρ = :attr:`GripSettings.torque_force_weight` (strict convexity). The stages:

1. a strictly feasible start: the squeeze along every normal, scaled along its ray
   (:func:`~prehensile.numerics.cone_kernel.ray_start`, no solve), or else the compiled
   phase one (:func:`~prehensile.numerics.barrier_kernel.phase_one`), which decides
   feasibility on the exact cones and returns a Farkas certificate when there is no grip;
   with ``GripSettings.warm_start = "pyramid"``, the optimum of the QP on inscribed pyramids
   (:mod:`prehensile.quality.grip_pyramid`, solved by ProxQP through
   :mod:`prehensile.numerics.proxqp`, always feasible by its priced slack, kept a margin
   inside the exact constraints) is tried first;
2. the exact optimum by the compiled primal-dual interior-point method
   (:func:`~prehensile.numerics.pd_kernel.minimise`), stopped when its duality gap is below
   ``gap_rtol`` of the effort.

Measured on the benchmark's Allegro grasp (20 loads; 6 internal forces, 4 cones, 32 torque
rows): from the squeeze, 9.4 primal-dual iterations and about 0.46 ms a grip; from the
pyramid QP's optimum, 9.1 iterations but 2.1 ms, ProxQP's 20 or so iterations of that
7 x 65 QP costing more than the whole exact solve: the squeeze is the default. The pyramid
QP alone is ``method="pyramid"``: what most tools solve, a grip but not the optimum.

Every answer carries a certificate that :meth:`GripResult.check` verifies from the grasp's
matrices alone (:mod:`prehensile.quality.grip_certificates` derives them): a held load's
forces (equilibrium, controllability, cones, torques) and a dual point bounding the effort
from below; a load that cannot be held, a Farkas certificate; a load outside R(G), a motion
the contacts cannot resist. ProxQP's own infeasibility verdicts are never used.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from .grasp_stiffness import RANGE_RTOL
from .grip_certificates import DUAL_RTOL, check_farkas, farkas
from .grip_problem import (
    STRICT_MARGIN,
    GripProblem,
    LoadRows,
    checked_effort,
    effort_limits_of,
)
from .grip_pyramid import pyramid_rows, solve_pyramid_qp
from .grip_result import Dual, GripMethod, GripResult, GripStatus
from .grip_settings import DEFAULT_GRIP_SETTINGS, GripSettings
from .kernels import kernel_params, kernels
from .loads import Load, wrenches_of

FloatArray = NDArray[np.float64]

#: The QP stage's point counts as a pyramid grip when its slack ξ is below this (relative
#: to the rows' unit norm and the forces' scale).
SLACK_TOL = 1e-12
#: The margin of ``method="pyramid"``'s grip inside its pyramids (relative), so that the
#: returned forces are strictly inside the exact cones despite rounding.
PYRAMID_RESULT_MARGIN = 1e-9


def optimal_grip(
    grasp: Grasp,
    load: Load | ArrayLike,
    effort_limits: ArrayLike | None = None,
    effort: str | None = None,
    *,
    method: GripMethod = "exact",
    settings: GripSettings | None = None,
) -> GripResult:
    """The least-effort grip that holds ``load``, or the certificate that none does.

    Args:
        grasp: The grasp (its G, E, J, K; a grasp without K uses K = I).
        load: A :class:`Load` of one wrench (one gravity direction), or the wrench itself
            (d entries about ``grasp.object_origin``).
        effort_limits: τmax per actuated DoF, or one value for all (inf: unbounded; 0: the
            joint exerts no torque, J_jᵀp = 0). None: the hand's ``effort_limits`` if it has
            them, else unbounded.
        effort: ``"torque"`` (½‖Jᵀp‖², the default with a Jacobian) or ``"force"``
            (½‖p‖², the default without one).
        method: ``"exact"`` (the exact cones) or ``"pyramid"`` (the QP on inscribed
            pyramids alone, as most tools linearise; a grip found there is a grip).
        settings: Tolerances and f_min (:class:`GripSettings`).

    Returns:
        The :class:`GripResult`.

    Raises:
        InvalidInputError: naming the argument: a grasp that is not a Grasp, a load of the
            wrong size or with NaN, several wrenches, bad effort limits or effort.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    if method not in ("exact", "pyramid"):
        raise InvalidInputError(f'method = {method!r} must be "exact" or "pyramid"')
    s = DEFAULT_GRIP_SETTINGS if settings is None else settings
    if not isinstance(s, GripSettings):
        raise InvalidInputError(f"settings must be GripSettings, got {type(s).__name__}")
    W = wrenches_of(load, grasp)
    if W.shape[0] != 1:
        raise InvalidInputError(
            f"optimal_grip takes one wrench; this load has {W.shape[0]} (one per gravity "
            "direction): use load_capacity, or one Load per direction"
        )
    limits = effort_limits_of(grasp, effort_limits)
    problem = GripProblem(grasp, limits, checked_effort(grasp, effort), s)
    return solve_grip(problem, W[0], method, s)


def solve_grip(
    problem: GripProblem, w: FloatArray, method: GripMethod, s: GripSettings
) -> GripResult:
    """:func:`optimal_grip` on a gathered problem and one wrench w."""
    part = problem.particular
    frac, motion = part.outside(w[None])
    delta = part.displacement(w[None])[0]
    if frac[0] > RANGE_RTOL:
        return _result(problem, "outside_range", w, None, delta, method, motion=motion[0])
    K = kernels()
    A = problem.A
    start = problem.no_y if A.shape[1] == problem.no_y.size else np.zeros(A.shape[1])
    feasible = False
    if problem.Q.shape[0]:
        p_w = part.forces(w[None])[0]
        rows = problem.rows_for(w, p_w, float(frac[0]), motion[0])
        if not rows.consistent:
            zero = np.zeros(problem.E.shape[0]), *(np.zeros(problem.limits.size),) * 2
            dual = problem.repair(problem.add_equalities(zero, rows.eta))
            return _result(problem, "not_held", w, rows, delta, method, dual=dual)
        g, c = problem.objective(rows)
        alpha, best = K.cone.ray_start(
            A, rows.b, problem.squeeze, problem.starts, problem.sizes, K.cone.START_FRACTION
        )
    else:  # p_w, b, the effort's g and c, and the squeeze start in one compiled pass
        p_w, b0, g, c, alpha, best = K.rows.load_start(
            part.P, problem.grasp.G, w, problem.R, problem.r0, problem.E, problem.M, A,
            problem.squeeze, problem.starts, problem.sizes,
        )  # fmt: skip
        rows = LoadRows(w, p_w, 0.0, motion[0], b0, problem.no_y, problem.no_eta, True)
    b = rows.b
    params = kernel_params(s)
    if s.warm_start == "pyramid" or method == "pyramid":
        margin = PYRAMID_RESULT_MARGIN if method == "pyramid" else s.pyramid_margin
        Pi, eps = pyramid_rows(problem.starts, problem.sizes, problem.r0, s.pyramid_edges, margin)
        z, xi, solved = solve_pyramid_qp(problem.H, g, A, b, Pi, eps, s.penalty)
        if solved and np.all(np.isfinite(z)):
            start = z
            feasible = (
                xi <= SLACK_TOL and K.cone.margin(A @ z + b, problem.starts, problem.sizes) > 0
            )
        if method == "pyramid":
            if not feasible:
                reason = (
                    f"no grip inside the inscribed {s.pyramid_edges}-edge pyramids; the exact "
                    "cones may still hold one: use method='exact'"
                )
                return _result(problem, "undecided", w, rows, delta, method, reason=reason)
            y, p = problem.forces(rows, z)
            return _result(problem, "held", w, rows, delta, method, y=y, p=p)
    steps = 0
    if not feasible:  # the squeeze along the normals, scaled to its best margin
        start = alpha * problem.squeeze
        feasible = best > 0
    if not feasible:
        z_out = np.empty(A.shape[1])
        lam1 = np.empty(b.size + 1)
        code, _, _, k = K.barrier.phase_one(
            A, b, problem.starts, problem.sizes, start, params, z_out, lam1
        )
        steps += k
        if code != 1:
            certificate = farkas_dual(problem, lam1, b) if code in (2, 3) else None
            status = infeasible_verdict(problem, p_w, certificate, code)
            return _result(
                problem, status, w, rows, delta, method, dual=certificate, iterations=steps
            )
        start = z_out
    z = start.copy()
    lam_u = np.empty(b.size)
    _, k, _, gap, _ = K.pd.minimise(
        problem.H, g, c, A, b, problem.starts, problem.sizes, z, params, lam_u, STRICT_MARGIN
    )
    steps += k
    y, p = problem.forces(rows, z)
    dual = K.rows.split_dual(
        lam_u, problem.R, problem.n_cone_rows, problem.limited, problem.row_scale,
        problem.limits.size,
    )  # fmt: skip
    if problem.Q.shape[0]:  # the equalities' multipliers complete the dual
        grad = problem.E.T @ (problem.M @ p)
        eta = problem.equality_multipliers(grad - problem.E.T @ problem.combined(dual))
        dual = problem.add_equalities(dual, eta)
        gap = np.nan  # recomputed from the p-space dual
    return _result(
        problem, "held", w, rows, delta, method, y=y, p=p, dual=dual, iterations=steps, gap=gap
    )


def farkas_dual(problem: GripProblem, lam1: FloatArray, b: FloatArray) -> Dual:
    """The Farkas certificate from the phase one's dual (λ₁, ρ) (R + 1 entries, in K).

    At the phase one's optimum Aᵀ(λ₁ − θ e) = 0 and bᵀλ₁ + ρ = θ(eᵀb + 1), θ the multiplier
    of its normalisation (:func:`prehensile.numerics.barrier_kernel.phase_one`), so that
    λ' = λ₁ − θ e has Aᵀλ' = 0 and bᵀλ' = θ − ρ ≤ θ ≈ t* < 0: λ' is in K (θ < 0, e inside K)
    and is a Farkas vector of the rows. θ is fitted to both equations by least squares, the
    dual mapped to p-space, the rest of Eᵀv removed (:meth:`GripProblem.project`) and any
    rounding outside K* repaired (:meth:`GripProblem.repair`).
    """
    return problem.repair(
        problem.project(problem.split(farkas_rows(problem.A, b, problem.starts, lam1)))
    )


def infeasible_verdict(
    problem: GripProblem, p_w: FloatArray, dual: Dual | None, code: int
) -> GripStatus:
    """The verdict of a phase one that found no strictly feasible point, from its certificate.

    ``"not_held"`` when the Farkas certificate proves it (a homogenised margin near 0 can
    still hide a strictly negative one: a load that only a vanishing grip could approach),
    ``"marginal"`` when the certificate's value is 0 within DUAL_RTOL and the phase one saw
    a margin of 0 (code 3), else ``"undecided"``.
    """
    if dual is None:
        return "undecided"
    if check_farkas(problem.data, p_w, dual).valid:
        return "not_held"
    value, residual, magnitude, ok = farkas(problem.data, p_w, *dual)
    if code == 3 and ok and residual <= DUAL_RTOL and value <= DUAL_RTOL * magnitude:
        return "marginal"
    return "undecided"


def farkas_rows(
    A: FloatArray, b: FloatArray, starts: NDArray[np.int64], lam1: FloatArray
) -> FloatArray:
    """λ₁ − θ e of :func:`farkas_dual`, in the rows' coordinates."""
    R = b.size
    lam, rho = lam1[:R], float(lam1[R])
    e = np.zeros(R)
    e[starts] = 1.0
    col = np.append(A.T @ e, float(e @ b) + 1.0)
    rhs = np.append(A.T @ lam, float(b @ lam) + rho)
    theta = float(col @ rhs) / float(col @ col) if float(col @ col) > 0 else 0.0
    return lam - theta * e


def farkas_rows_many(
    A: FloatArray, B: FloatArray, starts: NDArray[np.int64], L1: FloatArray
) -> FloatArray:
    """:func:`farkas_rows` of N phase ones at once (rows b of B, rows (λ₁, ρ) of L1)."""
    R = B.shape[1]
    lam, rho = L1[:, :R], L1[:, R]
    e = np.zeros(R)
    e[starts] = 1.0
    Ae = A.T @ e
    last = B @ e + 1.0
    dot = float(Ae @ Ae) + last * last
    num = (lam @ A) @ Ae + last * (np.einsum("ij,ij->i", B, lam) + rho)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.where(dot > 0, num / np.where(dot > 0, dot, 1.0), 0.0)
    return lam - theta[:, None] * e


def _result(
    problem: GripProblem,
    status: GripStatus,
    w: FloatArray,
    rows: LoadRows | None,
    delta: FloatArray,
    method: GripMethod,
    *,
    y: FloatArray | None = None,
    p: FloatArray | None = None,
    dual: Dual | None = None,
    motion: FloatArray | None = None,
    iterations: int = 0,
    reason: str | None = None,
    gap: float = np.nan,
) -> GripResult:
    """Assemble a :class:`GripResult` (the reason, torques and gap from the rest)."""
    grasp = problem.grasp
    m = problem.E.shape[0]
    p_w = np.zeros(m) if rows is None else rows.p_w
    held = status == "held" and p is not None
    if held:
        assert p is not None
        tau = np.zeros(0) if grasp.J is None else grasp.J.T @ p
        frac = np.abs(tau) * problem.inverse_limits
        effort = 0.5 * float(p @ (problem.M @ p))
        forces = tuple(p[s] for s in grasp.slices)
    else:
        tau, frac, effort, forces = np.zeros(0), np.zeros(0), np.nan, ()
    if held and dual is not None and method == "exact" and not np.isfinite(gap):
        gap = effort - _dual_value(problem, p_w, dual)
    if reason is None:
        reason = _reason(status, problem, dual)
    # the frozen dataclass's __init__ sets each field through object.__setattr__ (a tenth
    # of a grip's time); the same fields, set at once (tests/test_grip.py checks them)
    result = object.__new__(GripResult)
    result.__dict__.update(
        status=status, held=held, wrench=w, contact_forces=forces, joint_torques=tau,
        torque_fractions=frac, effort=effort, effort_kind=problem.effort,
        y=np.zeros(0) if y is None else y, particular_forces=p_w, displacement=delta,
        dual=dual, gap=gap, motion=motion, iterations=iterations, method=method,
        reason=reason, assumed_identity_stiffness=problem.particular.assumed_identity,
        _problem=problem,
    )  # fmt: skip
    return result


def _dual_value(problem: GripProblem, p_w: FloatArray, dual: Dual) -> float:
    """q(λ, ν) of :func:`~prehensile.quality.grip_certificates.dual_function`.

    From the problem's own arrays; the check recomputes it from the grasp.
    """
    lam, nu_plus, nu_minus = dual
    v = problem.combined(dual)
    E = problem.E
    r = E.T @ (v - problem.M @ p_w)
    finite = np.isfinite(problem.limits)
    limits = float(problem.limits[finite] @ (nu_plus + nu_minus)[finite]) if finite.any() else 0.0
    normal = float(problem.axes @ lam)
    q = 0.5 * float(p_w @ problem.M @ p_w) - float(v @ p_w) + problem.f_min * normal - limits
    if E.shape[1]:
        q -= 0.5 * float(r @ np.linalg.solve(problem.H_y, r))
    return q


def _reason(status: str, problem: GripProblem, dual: Dual | None) -> str | None:
    """One sentence on why a load is not held (None when it is)."""
    if status == "held":
        return None
    if status == "outside_range":
        return (
            "no contact forces balance this load: it works along a motion the contacts "
            "cannot resist (w is outside R(G))"
        )
    names = ""
    if dual is not None:
        lam = dual[0]
        share = [float(np.linalg.norm(lam[s])) for s in problem.grasp.slices]
        top = max(share, default=0.0)
        names = ", ".join(
            problem.data.labels[i] for i, v in enumerate(share) if top > 0 and v > 1e-6 * top
        )
        if dual[1].size and (dual[1].max(initial=0) > 0 or dual[2].max(initial=0) > 0):
            names += (", " if names else "") + "the joint effort limits"
    if status == "not_held":
        return (
            f"no grip holds this load: {names or 'the contacts'} cannot together press at "
            "least f_min strictly inside their cones within the effort limits (Farkas "
            "certificate)"
        )
    if status == "marginal":
        return "the load is on the boundary of what the grasp can hold (margin 0)"
    return "undecided: no certificate either way"
