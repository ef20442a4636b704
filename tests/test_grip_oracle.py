"""The optimal grip and the load capacity against Clarabel on the same exact-cone SOCPs.

600 random grasps (tests/socp_oracle.random_grasp: 2–6 contacts of every model, 30 % planar,
hands from 1 DoF to full rank, low-rank Jacobians, none at all), each with a random load and
random effort limits (some unbounded, some zero). Clarabel solves the problems of
tests/grip_oracle.py, written from the contacts and matrices alone. Compared:

* the verdict (held or not), where Clarabel's phase-one margin is decisive (|t*| > 1e-6);
* the optimal effort, to 1e-6 relative;
* the capacity s* (finite, unbounded, or 0 when even the zero load is not held), to 1e-6;
* a load outside R(G) against numpy's least-squares residual;

and every answer's certificate passes its check.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from grip_oracle import capacity, grip, margin
from socp_oracle import random_grasp

import prehensile as ph
from prehensile.quality.capacity import load_capacity
from prehensile.quality.grip import optimal_grip

#: Agreement of efforts and capacities with Clarabel (its own accuracy is ~1e-8).
RTOL = 1e-6
#: Clarabel's phase-one margin below this is too close to the boundary to compare verdicts.
DECISIVE = 1e-6
#: Random cases (grasp, load, limits).
CASES = 600


def squeezing_grasp(rng: np.random.Generator) -> ph.Grasp:
    """A random grasp likely to squeeze: 3–6 contacts on the unit sphere, normals near the
    inward ones, μ in [0.4, 1.2], point contacts and soft fingers, a random hand of rank
    between h0 and m (or a low-rank one, defective)."""
    n = int(rng.integers(3, 7))
    contacts = []
    for i in range(n):
        pos = rng.normal(size=3)
        pos /= np.linalg.norm(pos)
        model = "soft_finger" if rng.random() < 0.3 else "point_with_friction"
        contacts.append(
            ph.Contact(pos, -pos + 0.15 * rng.normal(size=3), friction=float(rng.uniform(0.4, 1.2)),
                       model=model, torsional_friction=float(rng.uniform(0.02, 0.2)), name=f"c{i}")
        )  # fmt: skip
    m = sum(c.n_components for c in contacts)
    dof = int(rng.integers(max(1, m - 6), m + 1)) if rng.random() < 0.7 else int(rng.integers(1, 4))
    return ph.Grasp.from_matrices(contacts, J=rng.normal(size=(m, dof)))


def random_case(rng: np.random.Generator):
    """A random grasp (sometimes with a low-rank J), load and effort limits.

    Half the grasps come from :func:`squeezing_grasp`, so that many can squeeze the object
    and the capacities are finite and positive.
    """
    g = squeezing_grasp(rng) if rng.random() < 0.5 else random_grasp(rng)
    if g.J is not None and rng.random() < 0.3 and g.J.shape[1] > 1:
        m, q = g.J.shape
        r = int(rng.integers(1, q))
        J = rng.normal(size=(m, r)) @ rng.normal(size=(r, q))
        g = ph.Grasp.from_matrices(g.contacts, J=J)
    w = rng.normal(size=g.d) * float(rng.uniform(0.05, 2.0))
    limits = None
    if g.J is not None and rng.random() < 0.75:
        q = g.J.shape[1]
        limits = rng.uniform(1.0, 10.0, size=q)
        if rng.random() < 0.4:
            limits[rng.random(q) < 0.25] = np.inf
        if rng.random() < 0.05:
            limits[int(rng.integers(q))] = 0.0
    return g, w, limits


def in_range(g: ph.Grasp, w: np.ndarray) -> bool:
    """w ∈ R(G) by numpy's least squares (relative residual below 1e-8)."""
    x, *_ = np.linalg.lstsq(g.G, -w, rcond=None)
    return bool(np.linalg.norm(g.G @ x + w) <= 1e-8 * np.linalg.norm(w))


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(16)
    return [random_case(rng) for _ in range(CASES)]


def test_grip_agrees_with_clarabel(cases):
    compared = held = 0
    for i, (g, w, limits) in enumerate(cases):
        r = optimal_grip(g, w, limits)
        assert r.check(), (i, r.status, r.check().message)
        if not in_range(g, w):
            assert r.status == "outside_range", (i, r.status)
            continue
        assert r.status != "outside_range", i
        effort = "torque" if g.J is not None else "force"
        o = grip(g, w, limits, effort)
        t = margin(g, w, limits)
        if not math.isfinite(t) and t != -math.inf:
            continue
        if abs(t) <= DECISIVE:
            continue
        compared += 1
        assert r.held == (t > 0), (i, r.status, t, o.status)
        if r.held:
            held += 1
            assert o.status == "Solved", (i, o.status)
            assert r.effort == pytest.approx(o.value, rel=RTOL), i
    assert compared >= 0.8 * len(cases) * 0.6 and held >= 100, (compared, held)


def test_capacity_agrees_with_clarabel(cases):
    compared = finite = 0
    for i, (g, w, limits) in enumerate(cases):
        if not in_range(g, w):
            continue
        r = load_capacity(g, w, limits)
        assert r.check(), (i, r.status, r.check().message)
        zero = margin(g, 0 * w, limits)
        if abs(zero) <= DECISIVE or math.isnan(zero):
            continue
        if zero < 0:
            assert r.status == "zero_load_not_held" and r.capacity == 0, (i, r.status)
            compared += 1
            continue
        o = capacity(g, w, limits)
        if o.status == "DualInfeasible":
            assert r.status == "unbounded", (i, r.status, r.capacity)
        elif o.status == "Solved":
            assert r.status == "bounded", (i, r.status, o.value)
            # the oracle's s* is its interval's upper end; 0 is in the interval here
            assert r.capacity == pytest.approx(o.value, rel=RTOL, abs=1e-9), (i, o.value)
            finite += 1
        else:
            continue
        compared += 1
    assert compared >= 0.5 * len(cases) and finite >= 100, (compared, finite)
