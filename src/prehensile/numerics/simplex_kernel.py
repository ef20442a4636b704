"""The pivots of the dense self-dual simplex of :mod:`prehensile.numerics.simplex`, compiled.

:func:`pivots` runs the loop of :func:`prehensile.numerics.simplex.solve_standard_lp` on its
tableau, with the same ratio tests and the same arithmetic, element by element: a pivot of
the form-closure LP is a few hundred floating-point operations, far less than the numpy
calls and Python loops that would do it otherwise.

Statuses: 0 optimal, 1 pivot cap reached, 2 primal infeasible (the row returned is a Farkas
row), 3 dual infeasible.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]


@njit(cache=True)
def _critical_mu(now: F, pert: F, tol: float) -> tuple[float, int]:
    """The largest −now_i/pert_i over the pert_i > tol, clipped at 0, and its first entry."""
    mu = 0.0
    at = 0
    for i in range(pert.shape[0]):
        if pert[i] > tol:
            ratio = -now[i] / pert[i]
            if ratio > mu:
                mu = ratio
                at = i
    return mu, at


@njit(cache=True)
def pivots(W: F, S: Ints, m: int, n: int, tol: float, max_pivots: int) -> tuple[int, int, int]:
    """Pivot the tableau W (updated in place) and the basis S until μ ≤ 0, as the simplex does.

    W's rows 0..m−1 are B⁻¹[A | b | β | B⁻¹], row m the reduced costs and −c_BᵀB⁻¹b, row
    m + 1 the cost perturbation γ (see :func:`prehensile.numerics.simplex.solve_standard_lp`).
    Returns (status, row, pivots): the row is the Farkas row of status 2, else −1.
    """
    rows, cols = W.shape
    if rows != m + 2 or cols < n + 2 or S.shape[0] != m:
        raise ValueError("pivots: W must be (m + 2) x (n + 2 + m) and S m long")
    for i in range(m):
        if S[i] < 0 or S[i] >= n:
            raise ValueError("pivots: the basis must index A's columns")
    count = 0
    while True:
        mu_b, p = _critical_mu(W[:m, n], W[:m, n + 1], tol)
        mu_r, q = _critical_mu(W[m, :n], W[m + 1, :n], tol)
        if mu_b <= 0.0 and mu_r <= 0.0:
            return 0, -1, count
        if count >= max_pivots:
            return 1, -1, count
        if mu_b >= mu_r:
            # dual pivot: basic variable p leaves; the entering column by the dual ratio test
            best = -math.inf
            q = -1
            for j in range(n):
                if W[p, j] < -tol:
                    ratio = (W[m, j] + mu_b * W[m + 1, j]) / W[p, j]
                    if ratio > best:
                        best = ratio
                        q = j
            if q < 0:
                return 2, p, count  # row p: (B⁻¹A)_p ≥ 0 with (B⁻¹b)_p < 0 (Farkas)
        else:
            # primal pivot: column q enters; the leaving row by the primal ratio test
            best = math.inf
            p = -1
            for i in range(m):
                if W[i, q] > tol:
                    ratio = (W[i, n] + mu_r * W[i, n + 1]) / W[i, q]
                    if ratio < best:
                        best = ratio
                        p = i
            if p < 0:
                return 3, -1, count
        pivot = W[p] / W[p, q]
        for i in range(rows):
            f = W[i, q]
            for j in range(cols):
                W[i, j] -= f * pivot[j]
        W[p] = pivot
        S[p] = q
        count += 1
