"""Independent oracles for the optimal grip and the load capacity: Clarabel on the exact SOCP.

Written from the grasp's matrices (G, E, J, K) and the contacts' data (normals, μ, μ_t,
models) only, sharing no code with prehensile.quality: the particular forces come from
numpy's pseudo-inverse, the cones from each contact's own tangent frame.

    grip:      minimise ½ pᵀM p over y,  p = p_w + E y,
               ‖(f_t,i, (μ/μ_t) m_n,i)‖ ≤ μ_i (f_n,i − f_min)   (f_n,i ≥ f_min frictionless),
               |J_jᵀp| ≤ τmax_j  (finite limits),
    capacity:  maximise s over (s, y),  p = s p_w1 + E y,  same constraints,

with M = J Jᵀ + ρ‖J‖_F² I (torque effort) or I (force effort), p_w = −K Gᵀ(G K Gᵀ)⁺ w.
Also pyramid oracles: the same QP on the inscribed pyramids of the documented geometry,
by Clarabel and by HiGHS (scipy's ``milp`` cannot take a quadratic objective: HiGHS
solves the LP of the pyramid capacity; Clarabel solves the QP).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

import prehensile as ph


@dataclass(frozen=True)
class Oracle:
    """Clarabel's answer: status, objective (effort, or capacity s*), and y."""

    status: str
    value: float
    y: np.ndarray | None


def particular(grasp: ph.Grasp, w: np.ndarray) -> np.ndarray:
    """p_w = −K Gᵀ (G K Gᵀ)⁺ w by numpy's pseudo-inverse (K = I without one)."""
    K = np.eye(grasp.m) if grasp.K is None else grasp.K
    G = grasp.G
    Ko = G @ K @ G.T
    return -K @ G.T @ np.linalg.pinv(Ko, rcond=1e-12, hermitian=True) @ w


def _frame(n: np.ndarray) -> np.ndarray:
    """Two unit tangents orthogonal to n (rows), by Gram-Schmidt from the coordinate axes."""
    if n.size == 2:
        return np.array([[-n[1], n[0]]])
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    t1 = axis - (axis @ n) * n
    t1 /= np.linalg.norm(t1)
    return np.vstack([t1, np.cross(n, t1)])


def cone_blocks(grasp: ph.Grasp, f_min: float):
    """Per contact: (rows (k x m) of the cone's coordinates as functions of p, offset, cone).

    A point contact: (μ(n·f − f_min), t₁·f, t₂·f) ∈ SOC; a soft finger adds (μ/μ_t) m_n;
    frictionless: f − f_min ≥ 0.
    """
    out = []
    start = 0
    m = grasp.m
    for c in grasp.contacts:
        k = c.n_components
        if c.model == "frictionless":
            rows = np.zeros((1, m))
            rows[0, start] = 1.0
            out.append((rows, np.array([-f_min]), clarabel.NonnegativeConeT(1)))
            start += k
            continue
        n = np.asarray(c.normal)
        T = _frame(n)
        extra = 1 if c.model == "soft_finger" else 0
        rows = np.zeros((1 + T.shape[0] + extra, m))
        rows[0, start : start + c.dim] = c.friction * n
        rows[1 : 1 + T.shape[0], start : start + c.dim] = T
        if extra:
            rows[-1, start + 3] = c.friction / c.torsional_friction
        offset = np.zeros(rows.shape[0])
        offset[0] = -c.friction * f_min
        out.append((rows, offset, clarabel.SecondOrderConeT(rows.shape[0])))
        start += k
    return out


def metric(grasp: ph.Grasp, effort: str, weight: float) -> np.ndarray:
    """M of the effort (module docstring)."""
    if effort == "force":
        return np.eye(grasp.m)
    J = grasp.J
    return J @ J.T + weight * float(np.vdot(J, J)) * np.eye(grasp.m)


def _constraints(grasp, p0, D, f_min, limits):
    """Clarabel rows s = b − A x ∈ K for p = p0 + D x (D: m x n)."""
    A_rows, b_rows, cones = [], [], []
    for rows, offset, cone in cone_blocks(grasp, f_min):
        # rows (p0 + D x) + offset ∈ K  ->  s = rows p0 + offset + rows D x ; A = −rows D
        A_rows.append(-rows @ D)
        b_rows.append(rows @ p0 + offset)
        cones.append(cone)
    if grasp.J is not None and limits is not None:
        finite = np.isfinite(limits)
        if finite.any():
            Jf = grasp.J[:, finite].T
            lim = limits[finite]
            # τmax − J p ≥ 0 and τmax + J p ≥ 0
            A_rows += [Jf @ D, -Jf @ D]
            b_rows += [lim - Jf @ p0, lim + Jf @ p0]
            cones.append(clarabel.NonnegativeConeT(2 * int(finite.sum())))
    return np.vstack(A_rows), np.concatenate(b_rows), cones


#: Clarabel's gap and feasibility tolerances, tighter than its defaults (1e-8), so that its
#: absolute error on a small capacity stays below the comparison's 1e-6 relative.
ORACLE_TOL = 1e-10


def _solve(P, q, A, b, cones) -> clarabel.DefaultSolution:
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = ORACLE_TOL
    return clarabel.DefaultSolver(sp.csc_matrix(P), q, sp.csc_matrix(A), b, cones, settings).solve()


def grip(grasp, w, limits=None, effort="torque", f_min=0.1, weight=1e-6) -> Oracle:
    """The least effort holding w (status "Solved", "PrimalInfeasible", ...)."""
    p_w = particular(grasp, w)
    E = grasp.E
    M = metric(grasp, effort, weight)
    A, b, cones = _constraints(grasp, p_w, E, f_min, limits)
    H = E.T @ M @ E
    g = E.T @ M @ p_w
    c = 0.5 * p_w @ M @ p_w
    sol = _solve(np.triu(H), g, A, b, cones)
    status = str(sol.status)
    if status in ("Solved", "AlmostSolved"):
        return Oracle(status, float(sol.obj_val) + c, np.array(sol.x))
    return Oracle(status, math.nan, None)


def capacity(grasp, w, limits=None, f_min=0.1) -> Oracle:
    """max s such that s w is held ("DualInfeasible": unbounded, value inf)."""
    p1 = particular(grasp, w)
    D = np.hstack([p1[:, None], grasp.E])
    A, b, cones = _constraints(grasp, np.zeros(grasp.m), D, f_min, limits)
    n = D.shape[1]
    q = np.zeros(n)
    q[0] = -1.0
    sol = _solve(np.zeros((n, n)), q, A, b, cones)
    status = str(sol.status)
    if status in ("Solved", "AlmostSolved"):
        return Oracle(status, float(sol.x[0]), np.array(sol.x))
    if status == "DualInfeasible":
        return Oracle(status, math.inf, None)
    return Oracle(status, math.nan, None)


def margin(grasp, w, limits=None, f_min=0.1) -> float:
    """Phase-one margin: max t with the cone rows shifted by t (and torque rows by t ‖J_j‖),
    capped at 1: > 0 when w is held strictly, < 0 when it is not (for decisive tests)."""
    p_w = particular(grasp, w)
    E = grasp.E
    A, b, cones = _constraints(grasp, p_w, E, f_min, limits)
    # rows s = b − A y − t e ∈ K, e = 1 at every cone's first row and every linear row
    e = np.zeros(b.size)
    row = 0
    for cone in cones:
        if isinstance(cone, clarabel.SecondOrderConeT):
            e[row] = 1.0
            row += cone.dim
        else:
            e[row : row + cone.dim] = 1.0
            row += cone.dim
    h = E.shape[1]
    A_t = np.hstack([A, e[:, None]])
    A_t = np.vstack([A_t, np.r_[np.zeros(h), 1.0][None]])
    b_t = np.append(b, 1.0)
    q = np.zeros(h + 1)
    q[-1] = -1.0
    sol = _solve(np.zeros((h + 1, h + 1)), q, A_t, b_t, [*cones, clarabel.NonnegativeConeT(1)])
    if str(sol.status) in ("Solved", "AlmostSolved"):
        return float(sol.x[-1])
    return -math.inf if str(sol.status) == "PrimalInfeasible" else math.nan
