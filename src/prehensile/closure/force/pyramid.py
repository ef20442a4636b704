"""Force closure with inscribed friction pyramids: the linearisation most tools use.

``force_closure(grasp, method="pyramid")`` replaces each cone by an inscribed k-edge pyramid
and solves one LP with ProxSuite, as GraspIt! and Dex-Net do. An inscribed pyramid lies inside
the cone, so it can only err on the side of "not prehensile".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ...errors import InvalidInputError, SolverError
from ...model.contact import normal_frame
from ...numerics.proxqp import SolverSettings, solve_lp
from .certificates import friction_margins, primal_bound
from .problem import ForceClosureProblem
from .results import ForceClosureResult, Status, grasp_result
from .settings import DEFAULT_SETTINGS

FloatArray = NDArray[np.float64]

#: Default number of edges of the friction pyramids of ``method="pyramid"``.
DEFAULT_EDGES = 8
# ProxQP retry for the pyramid LP: Ruiz equilibration and a longer run
_LP_RETRY = SolverSettings(preconditioner=True, max_iter=100_000)


def pyramid_edges(
    axis: FloatArray, model: str, friction: float, weight: float, edges: int, dim: int
) -> FloatArray:
    """Edges (rows) of the inscribed friction pyramid of one contact, n̄ᵀe = 1 each.

    Point contacts in space: n + μ(cos φ_j t1 + sin φ_j t2), φ_j = 2πj/k, with (t1, t2, n)
    the frame of :func:`prehensile.contact.normal_frame` (as GraspIt! and
    :func:`prehensile.metrics.pyramid_wrenches` build them). Planar contacts: the two exact
    sector edges n ± μ t. Soft fingers: the k force edges and the two torsion edges
    n ± (μ_t) e_m, vertices of a polytope inscribed in the elliptic cone. Frictionless: n̄.
    """
    if model == "frictionless":
        return np.ones((1, 1))
    n = axis[:dim]
    if dim == 2:
        t = np.array([-n[1], n[0]])
        return np.array([n + friction * t, n - friction * t])
    frame = normal_frame(n)
    phi = 2.0 * np.pi * np.arange(edges) / edges
    force = n[None, :] + friction * (
        np.cos(phi)[:, None] * frame[:, 0] + np.sin(phi)[:, None] * frame[:, 1]
    )
    if model != "soft_finger":
        return np.asarray(force, dtype=float)
    out = np.zeros((edges + 2, 4))
    out[:edges, :3] = force
    out[edges:, :3] = n
    # weight = μ/μ_t, so the torsion vertex of the ellipse is m_n = ±μ_t = ±μ/weight
    out[edges, 3] = friction / weight
    out[edges + 1, 3] = -friction / weight
    return out


def pyramid_force_closure(problem: ForceClosureProblem, edges: int) -> ForceClosureResult:
    """Prehensility with inscribed k-edge pyramids: one LP solved with ProxQP.

    Variables (y, λ, t): maximise t subject to E_i y = Σ_j λ_ij e_ij (every contact force a
    combination of its pyramid's edges), Σ λ = 1 (Σ f_n = 1, since n̄ᵀe = 1), λ_ij ≥ t. It is
    feasible whenever some internal force has Σ f_n ≠ 0 (checked first) and bounded, since
    t ≤ min λ ≤ 1/L. The pyramid is prehensile iff t* > 0. An inscribed pyramid is inside
    the cone, so a "prehensile" y is a valid certificate for the true cones; "not
    prehensile" holds for the pyramids only and carries no certificate for the cones.
    """
    if int(edges) != edges or edges < (2 if problem.dim == 2 else 3):
        raise InvalidInputError(f"a friction pyramid needs at least 3 edges, got {edges}")
    data = problem.contact_data(0)
    E = problem.E[0]
    m, h = E.shape
    blocks = []
    for i in range(len(problem.slices)):
        mu = float(data.friction[i])
        w = float(data.weights[i][-1])
        blocks.append(
            pyramid_edges(data.axes[i], problem.models[i], mu, w, int(edges), problem.dim)
        )
    L = sum(b.shape[0] for b in blocks)
    nvar = h + L + 1
    A_eq = np.zeros((m + 1, nvar))
    A_eq[:m, :h] = E
    col = h
    for sl, b in zip(problem.slices, blocks, strict=True):
        A_eq[sl, col : col + b.shape[0]] = -b.T
        col += b.shape[0]
    A_eq[m, h : h + L] = 1.0
    b_eq = np.zeros(m + 1)
    b_eq[m] = 1.0
    C = np.zeros((L, nvar))
    C[:, h : h + L] = np.eye(L)
    C[:, -1] = -1.0
    ub = np.full(nvar, np.inf)
    ub[-1] = 1.0
    cost = np.zeros(nvar)
    cost[-1] = -1.0
    zero_mu = any(
        mdl != "frictionless" and data.friction[i] <= 0 for i, mdl in enumerate(problem.models)
    )
    feasible = h > 0 and np.linalg.norm(problem.cones.N[0].sum(axis=0)) > 0
    t_star = -np.inf
    y = np.zeros(h)
    if feasible and not zero_mu:
        lp = solve_lp(cost, A_eq, b_eq, C, np.zeros(L), None, None, ub)
        if not lp.success:
            lp = solve_lp(cost, A_eq, b_eq, C, np.zeros(L), None, None, ub, settings=_LP_RETRY)
        if not lp.success:
            raise SolverError(f"the pyramid LP did not solve ({lp.status.value})")
        t_star = float(lp.x[-1])
        y = lp.x[:h]
    p = E @ y
    lower = primal_bound(data, p) if t_star > 0 else -np.inf
    tol = DEFAULT_SETTINGS.certificate_tol
    prehensile = t_star > tol and lower > tol
    status: Status = "prehensile" if prehensile else "not_prehensile"
    forces = tuple(p[sl].copy() for sl in problem.slices)
    sigma = friction_margins(data, forces)
    full = bool(problem.full_rank[0])
    reason = None
    if not prehensile:
        reason = (
            f"no internal force inside the inscribed {int(edges)}-edge pyramids (pyramid LP "
            f"t* = {t_star:.3g}); the exact cones may still admit one: use method='exact'"
        )
    elif not full:
        reason = "prehensile but G is rank-deficient: not force closure (Corollary 1)"
    return grasp_result(
        status, full, y, forces, sigma, None, (lower, np.inf), reason, data, method="pyramid"
    )
