"""Force closure of planar grasps as form closure of the friction-sector edges (Fig. 7)."""

from __future__ import annotations

import numpy as np

from ...errors import InvalidInputError
from ...model.grasp import Grasp
from ...model.grasp_matrix import constraint_matrix
from ...numerics.linalg import RANK_RTOL, normalised_wrenches, svd
from ..form_closure import FormClosureResult, form_closure, partial_form_closure
from .certificates import dual_bound, friction_margins, primal_bound
from .problem import ForceClosureProblem
from .results import ForceClosureResult, Status, grasp_result
from .settings import DEFAULT_SETTINGS


def planar_force_closure(grasp: Grasp) -> ForceClosureResult:
    """Force closure of a planar grasp with a non-defective hand as form closure (Fig. 7).

    Each frictional contact becomes two frictionless constraints along the edges of its
    friction sector, n_i ± μ_i t_i (a frictionless contact keeps its normal); the grasp is
    prehensile iff the edge constraint matrix A has a positive null vector x (the internal
    force p_i = Σ_j x_ij ê_ij is then strictly inside sector i) and force closure iff A is also
    of full row rank: the form closure of A (Proposition 2), decided by
    :func:`prehensile.form_closure` (by :func:`prehensile.partial_form_closure` on R(A) when
    A is rank-deficient). A free motion u (Aᵀu ≥ 0) gives the dual certificate λ_i = G_iᵀu:
    it has nonnegative work on both edges, so lies in the dual cone, and Eᵀλ = (GE)ᵀu = 0.

    Raises:
        InvalidInputError: if the grasp is not planar or the hand is defective (the
            reduction assumes every internal force is controllable).
    """
    if not grasp.is_planar:
        raise InvalidInputError("the Fig. 7 reduction applies to planar grasps only (d = 3)")
    if grasp.is_defective:
        raise InvalidInputError(
            f"the Fig. 7 reduction needs a non-defective hand (h = h0); this one has h = "
            f"{grasp.h} < h0 = {grasp.h0}: use force_closure"
        )
    problem = ForceClosureProblem.from_grasp(grasp)
    data = problem.contact_data(0)
    points, dirs, owner = [], [], []
    zero_mu = False
    for i, c in enumerate(grasp.contacts):
        if c.model == "frictionless":
            points.append(c.position)
            dirs.append(c.normal)
            owner.append(i)
            continue
        if c.friction <= 0:
            zero_mu = True
        t = np.array([-c.normal[1], c.normal[0]])
        for sign in (1.0, -1.0):
            e = c.normal + sign * c.friction * t
            points.append(c.position)
            dirs.append(e / np.linalg.norm(e))
            owner.append(i)
    A = constraint_matrix(np.array(points), np.array(dirs), grasp.object_origin)
    # the rank and R(A) on A normalised (origin- and unit-free); R(A) back to the user's
    # motions by Wᵀ (any complement of N(Aᵀ) gives the same verdict)
    An, W = normalised_wrenches(A)
    Ua, sa, _ = svd(An)
    rank = int(np.count_nonzero(sa > RANK_RTOL * max(float(sa[0]), np.finfo(float).tiny)))
    fc: FormClosureResult
    if rank in (0, 3):
        fc = form_closure(A)
    else:
        fc = partial_form_closure(A, W.T @ Ua[:, :rank])
    full = grasp.rank_G == 3
    m = grasp.m
    tol = DEFAULT_SETTINGS
    if fc.is_form_closure and not zero_mu:
        x = fc.certificate
        p = np.zeros(m)
        for j, (i, e) in enumerate(zip(owner, dirs, strict=True)):
            sl = grasp.slices[i]
            p[sl] += x[j] * (e if grasp.contacts[i].model != "frictionless" else np.ones(1))
        y = grasp.E.T @ p
        p = grasp.E @ y
        lower = primal_bound(data, p)
        status: Status = "prehensile" if lower > tol.certificate_tol else "undecided"
        dual = None
        upper = np.inf
    else:
        u = fc.certificate if not fc.is_form_closure else np.zeros(3)
        lam = grasp.G.T @ u
        upper = dual_bound(data, lam)
        y = np.zeros(grasp.h)
        p = np.zeros(m)
        lower = -np.inf
        status = "not_prehensile" if upper <= tol.margin_tol else "undecided"
        dual = tuple(lam[sl].copy() for sl in grasp.slices)
    forces = tuple(p[sl].copy() for sl in grasp.slices)
    sigma = friction_margins(data, forces)
    prehensile = status == "prehensile"
    reason = None
    if not prehensile:
        reason = f"the friction-sector edges are not form closure (Fig. 7): {fc.reason}"
    elif not full:
        reason = "prehensile but G has rank < 3: not force closure (Corollary 1)"
    return grasp_result(
        status,
        full,
        y,
        forces,
        sigma,
        dual,
        (lower, upper),
        reason,
        data,
        method="planar_form_closure",
    )
