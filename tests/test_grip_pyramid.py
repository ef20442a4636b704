"""The grip on inscribed pyramids (ProxQP) against Clarabel on the same pyramids.

The pyramids are rebuilt here from their documented geometry (prehensile.quality.
grip_pyramid): with the contact frame t₁ = a × n / ‖a × n‖ (a = e_x, or e_y when |n_x| ≥
0.9), t₂ = n × t₁ and ψ_j = 2π(j + ½)/k, a point contact's facets are
cos(π/k) μ (f_n − f_min) − (cos ψ_j t₁ + sin ψ_j t₂)ᵀf ≥ 0, a soft finger's
μ (f_n − f_min) − (cos ψ_j t₁ + sin ψ_j t₂)ᵀf / cos(π/k) ∓ (μ/μ_t) m_n ≥ 0, a planar
contact's the exact sector μ (f_n − f_min) ∓ tᵀf ≥ 0, a frictionless one's f ≥ f_min.
Clarabel solves the same QP (the torque effort, the joints' limits); the efforts agree to
1e-6, a pyramid grip is a grip on the exact cones (its check), and never needs less effort
than the exact optimum.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp
from grip_oracle import ORACLE_TOL, metric, particular
from socp_oracle import random_grasp

import prehensile as ph

EDGES = ph.GripSettings().pyramid_edges
F_MIN = ph.GripSettings().min_normal_force


def tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(a, n)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def facet_rows(grasp: ph.Grasp) -> tuple[np.ndarray, np.ndarray]:
    """(F, h) with the pyramids as F p ≥ h."""
    rows, rhs = [], []
    m = grasp.m
    psi = 2 * np.pi * (np.arange(EDGES) + 0.5) / EDGES
    c = math.cos(math.pi / EDGES)
    for contact, s in zip(grasp.contacts, grasp.slices, strict=True):
        n, mu = np.asarray(contact.normal), contact.friction
        if contact.model == "frictionless":
            r = np.zeros(m)
            r[s] = 1.0
            rows.append(r)
            rhs.append(F_MIN)
            continue
        if contact.dim == 2:
            t = np.array([-n[1], n[0]])
            for sign in (1, -1):
                r = np.zeros(m)
                r[s.start : s.start + 2] = mu * n - sign * t
                rows.append(r)
                rhs.append(mu * F_MIN)
            continue
        t1, t2 = tangents(n)
        for j in range(EDGES):
            d = np.cos(psi[j]) * t1 + np.sin(psi[j]) * t2
            if contact.model == "point_with_friction":
                r = np.zeros(m)
                r[s.start : s.start + 3] = c * mu * n - d
                rows.append(r)
                rhs.append(c * mu * F_MIN)
            else:
                for sign in (1, -1):
                    r = np.zeros(m)
                    r[s.start : s.start + 3] = mu * n - d / c
                    r[s.start + 3] = -sign * mu / contact.torsional_friction
                    rows.append(r)
                    rhs.append(mu * F_MIN)
    return np.array(rows), np.array(rhs)


def clarabel_pyramid(grasp, w, limits):
    """The least torque effort on the pyramids: (status, value)."""
    p_w = particular(grasp, w)
    E = grasp.E
    M = metric(grasp, "torque", ph.GripSettings().torque_force_weight)
    F, h = facet_rows(grasp)
    A = [-F @ E]  # s = (F p_w − h) − (−F E) y ≥ 0
    b = [F @ p_w - h]
    finite = np.isfinite(limits)
    if finite.any():
        Jf = grasp.J[:, finite].T
        A += [Jf @ E, -Jf @ E]
        b += [limits[finite] - Jf @ p_w, limits[finite] + Jf @ p_w]
    A, b = np.vstack(A), np.concatenate(b)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = ORACLE_TOL
    H = E.T @ M @ E
    sol = clarabel.DefaultSolver(
        sp.csc_matrix(np.triu(H)), E.T @ M @ p_w, sp.csc_matrix(A), b,
        [clarabel.NonnegativeConeT(b.size)], settings,
    ).solve()  # fmt: skip
    value = (
        float(sol.obj_val) + 0.5 * float(p_w @ M @ p_w) if str(sol.status) == "Solved" else math.nan
    )
    return str(sol.status), value


def test_the_pyramid_qp_agrees_with_clarabel_on_the_same_pyramids():
    rng = np.random.default_rng(11)
    held = infeasible = 0
    for _ in range(200):
        g = random_grasp(rng)
        if g.J is None:
            continue
        x, *_ = np.linalg.lstsq(g.G, -(w := 0.2 * rng.normal(size=g.d)), rcond=None)
        if np.linalg.norm(g.G @ x + w) > 1e-8 * np.linalg.norm(w):
            continue  # outside R(G): no grip at all
        limits = rng.uniform(2.0, 10.0, size=g.J.shape[1])
        r = ph.optimal_grip(g, w, limits, method="pyramid")
        status, value = clarabel_pyramid(g, w, limits)
        if r.held:
            assert r.check(), r.check().message  # a grip on the exact cones
            assert status == "Solved"
            assert r.effort == pytest.approx(value, rel=1e-6)
            exact = ph.optimal_grip(g, w, limits)
            assert exact.held and exact.effort <= r.effort * (1 + 1e-7)
            held += 1
        else:
            assert r.status == "undecided" and status in (
                "PrimalInfeasible",
                "AlmostPrimalInfeasible",
            )
            infeasible += 1
    assert held >= 20 and infeasible >= 20, (held, infeasible)
