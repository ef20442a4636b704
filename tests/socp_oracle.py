"""Independent exact oracle for prehensility: the margin SOCP, solved by Clarabel.

    maximise t  subject to  ‖f_t,i‖ ≤ μ_i f_n,i − t  (soft finger: ‖(f_t, (μ/μ_t) m_n)‖),
                            f_n,i ≥ t  (frictionless),   Σ f_n,i = 1,   p = E y.

Prehensile iff t* > 0. Written from the contact data (normals, μ, μ_t, models) and E only,
sharing no code with prehensile.force_closure. Also random grasp builders for tests and the
benchmark (import as ``from socp_oracle import ...``; conftest puts tests/ on sys.path).
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

import prehensile as ph


@dataclass(frozen=True)
class Margin:
    """t* and Clarabel's status (t* = nan when no attempt solved)."""

    t: float
    status: str
    z: np.ndarray | None = None  # Clarabel's dual variables of the cone constraints


def _tangent_rows(c: ph.Contact, redundant: bool) -> np.ndarray:
    """Rows mapping a contact's force components to its (weighted) tangential part."""
    k = c.n_components
    if c.dim == 2:
        return np.array([[-c.normal[1], c.normal[0]]])
    if redundant:
        axis = np.zeros(k)
        axis[:3] = c.normal
        T = np.eye(k) - np.outer(axis, axis)
    else:
        n = c.normal
        helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.6 else np.array([0.0, 0.0, 1.0])
        t1 = np.cross(n, helper)
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        T = np.zeros((3 if c.model == "soft_finger" else 2, k))
        T[0, :3] = t1
        T[1, :3] = t2
        if c.model == "soft_finger":
            T[2, 3] = 1.0
    if c.model == "soft_finger":
        T = T * np.array([1.0, 1.0, 1.0, c.friction / c.torsional_friction])
    return T


def margin(E: np.ndarray, contacts, redundant: bool = False, reg: float | None = None) -> Margin:
    """Solve the margin SOCP once."""
    h = E.shape[1]
    if h == 0:
        return Margin(-np.inf, "no internal forces")
    normal_row = np.zeros(h + 1)
    blocks = []
    start = 0
    for c in contacts:
        k = c.n_components
        Ei = E[start : start + k]
        start += k
        if c.model == "frictionless":
            fn = Ei[0]
            normal_row[:h] += fn
            blocks.append((np.r_[fn, -1.0][None, :], clarabel.NonnegativeConeT(1)))
            continue
        fn = c.normal @ Ei[: c.dim]
        normal_row[:h] += fn
        ft = _tangent_rows(c, redundant) @ Ei
        rows = np.vstack([np.r_[c.friction * fn, -1.0], np.hstack([ft, np.zeros((len(ft), 1))])])
        blocks.append((rows, clarabel.SecondOrderConeT(rows.shape[0])))
    A = sp.csc_matrix(np.vstack([normal_row[None, :]] + [-rows for rows, _ in blocks]))
    b = np.zeros(A.shape[0])
    b[0] = 1.0
    cones = [clarabel.ZeroConeT(1)] + [cone for _, cone in blocks]
    q = np.zeros(h + 1)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    if reg is not None:
        settings.static_regularization_constant = reg
    solution = clarabel.DefaultSolver(
        sp.csc_matrix((h + 1, h + 1)), q, A, b, cones, settings
    ).solve()
    status = str(solution.status)
    if status == "Solved":
        return Margin(float(solution.x[-1]), status, np.array(solution.z))
    if status == "PrimalInfeasible":
        # Σ f_n = 1 unreachable: no internal force pushes on the object at all.
        return Margin(-np.inf, status)
    return Margin(float("nan"), status)


def oracle_margin(E: np.ndarray, contacts) -> Margin:
    """t* with retries: Clarabel's defaults, then more regularisation, then the
    redundant tangential formulation (Clarabel occasionally stalls on the first)."""
    for redundant, reg in ((False, None), (False, 1e-7), (True, 1e-7), (True, None)):
        result = margin(E, contacts, redundant, reg)
        if not np.isnan(result.t):
            return result
    return result


def grasp_margin(grasp: ph.Grasp) -> Margin:
    """t* of a Grasp (its E and contacts)."""
    return oracle_margin(grasp.E, grasp.contacts)


# ------------------------------------------------------------------ random grasps


def random_grasp(
    rng: np.random.Generator,
    n: int | None = None,
    planar: bool | None = None,
    models: str | None = None,
    spread: float | None = None,
) -> ph.Grasp:
    """A random grasp: 2–6 contacts on a sphere (circle), normals inward then tilted,
    random μ, a mix of contact models, and a random hand Jacobian from 1 DoF to full rank
    (or none: a non-defective hand)."""
    n = int(rng.integers(2, 7)) if n is None else n
    planar = bool(rng.random() < 0.3) if planar is None else planar
    spread = float(rng.uniform(0.1, 0.9)) if spread is None else spread
    k = 2 if planar else 3
    contacts = []
    for i in range(n):
        pos = rng.normal(size=k)
        pos /= np.linalg.norm(pos)
        normal = -pos + spread * rng.normal(size=k)
        mu = float(rng.uniform(0.05, 1.5))
        if models is not None:
            model = models
        else:
            r = rng.random()
            if planar:
                model = "frictionless" if r < 0.15 else "point_with_friction"
            else:
                model = (
                    "frictionless"
                    if r < 0.1
                    else ("soft_finger" if r < 0.35 else "point_with_friction")
                )
        contacts.append(
            ph.Contact(
                pos,
                normal,
                friction=mu,
                model=model,
                torsional_friction=float(rng.uniform(0.02, 0.3)),
                name=f"c{i}",
            )
        )
    m = sum(c.n_components for c in contacts)
    if rng.random() < 0.2:
        return ph.Grasp.from_matrices(contacts)
    dof = int(rng.integers(1, m + 1))
    return ph.Grasp.from_matrices(contacts, J=rng.normal(size=(m, dof)))
