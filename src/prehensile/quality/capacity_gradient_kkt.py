"""The capacity's optimum made exact on its active set, and whether it is unique there.

One direction's capacity is the conic program (the rows of
:mod:`prehensile.quality.grip_problem`, x = (s, y))

    maximise s  subject to  u = M x + b ∈ K,   M = [R p_w1, R E],

K a product of second-order cones (one block per contact; a frictionless contact's and every
torque limit's block is a single row, u ≥ 0). Its Lagrangian is L = s + λᵀ(M x + b), λ ∈ K*,
and at an optimum e_s + Mᵀλ = 0 with λ_iᵀu_i = 0 block by block. The solver's answer is
within ``capacity_rtol`` of it; here it is made exact. Each block is classified from the
primal point (its margin relative to the largest ``|u|``, :data:`ACTIVE_RTOL`):

* inactive (u_i inside K_i): λ_i = 0;
* boundary (a cone block on its boundary, u_i ≠ 0): λ_i = β_i Ĵ u_i, β_i > 0,
  Ĵ = diag(1, −1, …, −1) (the only λ_i ∈ K_i* with λ_iᵀu_i = 0);
* vertex (a cone block with u_i = 0, a contact pressing f_min along its normal only): λ_i
  free;
* active row (a linear row with u_j = 0): λ_j = ν_j ≥ 0.

Newton's method then solves the square system

    e_s + Σ_B β_i M_iᵀĴu_i + Σ_V M_iᵀλ_i + Σ_L ν_j M_jᵀ = 0,
    ½ u_iᵀĴu_i = 0 (boundary),   u_i = 0 (vertex),   u_j = 0 (active rows),

whose Jacobian is the symmetric [[H, D], [Dᵀ, 0]], H = Σ_B β_i M_iᵀĴM_i and D the columns
M_iᵀĴu_i, M_Vᵀ, M_Lᵀ. A block whose multiplier comes out negative is freed, one whose
margin comes out negative is made active, and the system solved again (at most
:data:`MAX_ROUNDS` times). The result is the optimum, to rounding, when it is feasible
(every block in K_i, every multiplier in K_i*) and complementary; by the theory of conic
sensitivity (Bonnans & Shapiro, *Perturbation Analysis of Optimization Problems*, §5.3.5;
Alizadeh, Haeberly & Overton 1997 for the uniqueness conditions) the optimal value is then
differentiable with dL/dθ as its derivative when it is

* strictly complementary: u_i + λ_i ∈ int K_i for every block (:data:`STRICT_RTOL`);
* dual unique (nondegenerate): the columns of D are independent (:data:`UNIQUE_RTOL`);
* primal unique: H is nonsingular on N(Dᵀ) (:data:`UNIQUE_RTOL`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..numerics.linalg import TINY, svd

FloatArray = NDArray[np.float64]

#: A block is taken as active when its margin (u_0 − ‖ū‖, or u for a row) is below this
#: fraction of the largest ``|u|``: far above the distance the capacity's interior-point
#: iterates keep from the boundary when they stop (about capacity_rtol · 1e-3), far below a
#: slack that matters.
ACTIVE_RTOL = 1e-6
#: Strict complementarity: every inactive block's margin, every active block's ``|u_i|``
#: (relative to the largest ``|u|``) and every active block's multiplier (relative to the
#: largest multiplier) must exceed this.
STRICT_RTOL = 1e-8
#: Uniqueness: the smallest singular value of D (columns normalised) and of H on N(Dᵀ)
#: (relative to ‖H‖ and to ‖Mᵀ M‖-sized curvature) must exceed this.
UNIQUE_RTOL = 1e-8
#: Newton stops when the KKT residual is below this relative to the system's scale.
POLISH_RTOL = 1e-13
#: Newton steps per round, and rounds of the active-set correction.
MAX_NEWTON = 30
MAX_ROUNDS = 4

INACTIVE, BOUNDARY, VERTEX, ROW = 0, 1, 2, 3


@dataclass(frozen=True, eq=False)
class Optimum:
    """The capacity's optimum made exact, and the conditions measured on it.

    Attributes:
        s: The capacity (the exact optimum on the active set found).
        x: (s, y).
        u: The rows M x + b.
        lam: The multipliers λ of the rows (λ ∈ K*, e_s + Mᵀλ = 0).
        kinds: Each block's class (INACTIVE, BOUNDARY, VERTEX, ROW).
        failed: The first condition that fails (None: differentiable), one of
            ``"not_converged"``, ``"infeasible"``, ``"not_strictly_complementary"``,
            ``"dual_not_unique"``, ``"primal_not_unique"``.
        values: The measured quantities: ``kkt_residual``, ``complementarity`` (the least
            relative margin of strict complementarity), ``dual_sigma`` and
            ``primal_sigma`` (the relative singular values of the uniqueness tests).
    """

    s: float
    x: FloatArray
    u: FloatArray
    lam: FloatArray
    kinds: NDArray[np.int64]
    failed: str | None
    values: dict[str, float]


def lstsq(A: FloatArray, b: FloatArray) -> FloatArray:
    """The least-squares solution of A x = b of least norm (LAPACK's gelsd)."""
    return np.asarray(np.linalg.lstsq(A, b, rcond=None)[0], dtype=np.float64)


def block_margins(u: FloatArray, starts: NDArray[np.int64], sizes: NDArray[np.int64]) -> FloatArray:
    """u_0 − ‖ū‖ per block (u for a single row)."""
    out = np.empty(starts.size)
    for j, (a, k) in enumerate(zip(starts, sizes, strict=True)):
        out[j] = u[a] if k == 1 else u[a] - float(np.linalg.norm(u[a + 1 : a + k]))
    return out


def _reflect(v: FloatArray) -> FloatArray:
    out = -v
    out[0] = v[0]
    return out


def classify(
    u: FloatArray, starts: NDArray[np.int64], sizes: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Each block's class from the primal point (module docstring)."""
    scale = max(float(np.abs(u).max(initial=0.0)), TINY)
    margins = block_margins(u, starts, sizes)
    kinds = np.full(starts.size, INACTIVE, dtype=np.int64)
    for j, (a, k) in enumerate(zip(starts, sizes, strict=True)):
        if margins[j] > ACTIVE_RTOL * scale:
            continue
        if k == 1:
            kinds[j] = ROW
        elif float(np.linalg.norm(u[a : a + k])) <= ACTIVE_RTOL * scale:
            kinds[j] = VERTEX
        else:
            kinds[j] = BOUNDARY
    return kinds


class _System:
    """The KKT system of one active set (module docstring)."""

    def __init__(
        self, M: FloatArray, b: FloatArray, starts: NDArray[np.int64], sizes: NDArray[np.int64],
        kinds: NDArray[np.int64],
    ) -> None:  # fmt: skip
        self.M, self.b, self.starts, self.sizes, self.kinds = M, b, starts, sizes, kinds
        self.active = [j for j in range(starts.size) if kinds[j] != INACTIVE]
        # the dual unknowns: one per boundary block or active row, k per vertex block
        self.width = [int(sizes[j]) if kinds[j] == VERTEX else 1 for j in self.active]

    def rows(self, j: int) -> slice:
        a = int(self.starts[j])
        return slice(a, a + int(self.sizes[j]))

    def multipliers(self, u: FloatArray, dual: FloatArray) -> FloatArray:
        """λ of every row from the dual unknowns."""
        lam = np.zeros(u.size)
        at = 0
        for j, w in zip(self.active, self.width, strict=True):
            sl = self.rows(j)
            if self.kinds[j] == BOUNDARY:
                lam[sl] = dual[at] * _reflect(u[sl])
            else:
                lam[sl] = dual[at : at + w]
            at += w
        return lam

    def parts(self, x: FloatArray, dual: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(residual, H, D) at (x, dual)."""
        M = self.M
        u = M @ x + self.b
        n = x.size
        H = np.zeros((n, n))
        cols = []
        eqs = []
        at = 0
        for j, w in zip(self.active, self.width, strict=True):
            sl = self.rows(j)
            Mj = M[sl]
            if self.kinds[j] == BOUNDARY:
                ju = _reflect(u[sl])
                cols.append((Mj.T @ ju)[:, None])
                eqs.append(np.array([0.5 * float(u[sl] @ ju)]))
                sign = -np.ones(Mj.shape[0])
                sign[0] = 1.0
                H += dual[at] * (Mj.T * sign) @ Mj
            else:
                cols.append(Mj.T)
                eqs.append(u[sl].copy())
            at += w
        D = np.hstack(cols) if cols else np.zeros((n, 0))
        lam = self.multipliers(u, dual)
        stationarity = M.T @ lam
        stationarity[0] += 1.0
        residual = np.concatenate([stationarity, *eqs]) if eqs else stationarity
        return residual, H, D


def polish(
    M: FloatArray, b: FloatArray, starts: NDArray[np.int64], sizes: NDArray[np.int64],
    x0: FloatArray,
) -> Optimum:  # fmt: skip
    """The exact optimum near the approximate primal point x0, and its conditions."""
    u0 = M @ x0 + b
    kinds = classify(u0, starts, sizes)
    x = x0.copy()
    failed: str | None = "not_converged"
    residual_norm = np.inf
    dual = np.zeros(0)
    system = _System(M, b, starts, sizes, kinds)
    for _ in range(MAX_ROUNDS):
        system = _System(M, b, starts, sizes, kinds)
        x, dual, residual_norm, converged = _newton(system, x)
        if not converged:
            failed = "not_converged"
            break
        u = M @ x + b
        change = _corrections(system, u, dual)
        if change is None:
            failed = None
            break
        kinds = change
        failed = "infeasible"
    u = M @ x + b
    lam = system.multipliers(u, dual) if dual.size or system.active == [] else np.zeros(u.size)
    values = {"kkt_residual": float(residual_norm)}
    if failed is None:
        failed = _conditions(system, x, u, dual, values)
    return Optimum(float(x[0]), x, u, lam, system.kinds, failed, values)


def _newton(system: _System, x: FloatArray) -> tuple[FloatArray, FloatArray, float, bool]:
    """Newton on the KKT system from x, the dual unknowns by least squares first."""
    n = x.size
    _, _, D = system.parts(x, np.zeros(sum(system.width)))
    rhs = np.zeros(n)
    rhs[0] = -1.0
    dual = lstsq(D, rhs) if D.shape[1] else np.zeros(0)
    scale = 1.0 + float(np.abs(system.M).max(initial=0.0)) * (1.0 + float(np.abs(x).max()))
    norm = np.inf
    for _ in range(MAX_NEWTON):
        residual, H, D = system.parts(x, dual)
        norm = float(np.abs(residual).max()) / scale
        if norm <= POLISH_RTOL:
            return x, dual, norm, True
        k = D.shape[1]
        KKT = np.zeros((n + k, n + k))
        KKT[:n, :n] = H
        KKT[:n, n:] = D
        KKT[n:, :n] = D.T
        try:
            step = lstsq(KKT, -residual)
        except np.linalg.LinAlgError:
            return x, dual, norm, False
        x = x + step[:n]
        dual = dual + step[n:]
    residual, _, _ = system.parts(x, dual)
    norm = float(np.abs(residual).max()) / scale
    return x, dual, norm, norm <= 1e3 * POLISH_RTOL


def _corrections(system: _System, u: FloatArray, dual: FloatArray) -> NDArray[np.int64] | None:
    """The corrected classes when a multiplier or a margin has the wrong sign, else None."""
    kinds = system.kinds.copy()
    scale = max(float(np.abs(u).max(initial=0.0)), TINY)
    margins = block_margins(u, system.starts, system.sizes)
    changed = False
    at = 0
    for j, w in zip(system.active, system.width, strict=True):
        sl = system.rows(j)
        if system.kinds[j] == BOUNDARY and (dual[at] < 0 or u[sl][0] < 0):
            kinds[j], changed = INACTIVE, True
        elif system.kinds[j] == ROW and dual[at] < 0:
            kinds[j], changed = INACTIVE, True
        elif system.kinds[j] == VERTEX and block_margins(dual[at : at + w], np.zeros(1, np.int64),
                                                         np.array([w]))[0] < 0:  # fmt: skip
            kinds[j], changed = BOUNDARY, True
        at += w
    for j in range(system.starts.size):
        if system.kinds[j] == INACTIVE and margins[j] < -ACTIVE_RTOL * scale:
            kinds[j], changed = (ROW if system.sizes[j] == 1 else BOUNDARY), True
    return kinds if changed else None


def _conditions(
    system: _System, x: FloatArray, u: FloatArray, dual: FloatArray, values: dict[str, float]
) -> str | None:
    """Feasibility, strict complementarity and uniqueness at the polished point."""
    lam = system.multipliers(u, dual)
    u_scale = max(float(np.abs(u).max(initial=0.0)), TINY)
    l_scale = max(float(np.abs(lam).max(initial=0.0)), TINY)
    margins = block_margins(u, system.starts, system.sizes) / u_scale
    dual_margins = block_margins(lam, system.starts, system.sizes) / l_scale
    strict = np.inf
    for j in range(system.starts.size):
        sl = system.rows(j)
        kind = system.kinds[j]
        if kind == INACTIVE:
            strict = min(strict, float(margins[j]))
        elif kind == BOUNDARY:
            size_u = float(np.linalg.norm(u[sl])) / u_scale
            size_l = float(np.linalg.norm(lam[sl])) / l_scale
            strict = min(strict, size_u, size_l)
        else:  # vertex or active row: λ_j inside K_j*
            strict = min(strict, float(dual_margins[j]))
    values["complementarity"] = float(strict)
    if strict < 0:
        return "infeasible"
    if strict <= STRICT_RTOL:
        return "not_strictly_complementary"
    _, H, D = system.parts(x, dual)
    n = x.size
    if D.shape[1]:
        Dn = D / np.maximum(np.linalg.norm(D, axis=0), TINY)
        sv = svd(Dn, False)[1]
        dual_sigma = float(sv[-1] / max(sv[0], TINY)) if D.shape[1] <= n else 0.0
    else:
        dual_sigma = 1.0
    values["dual_sigma"] = dual_sigma
    if dual_sigma <= UNIQUE_RTOL:
        return "dual_not_unique"
    U = svd(D, True)[0] if D.shape[1] else np.eye(n)
    Z = U[:, D.shape[1] :]
    if Z.shape[1]:
        Hz = Z.T @ H @ Z
        ref = max(float(np.linalg.norm(H, 2)), float(np.abs(lam).max(initial=0.0)) *
                  float(np.linalg.norm(system.M, 2)) ** 2, TINY)  # fmt: skip
        primal_sigma = float(svd(Hz, False)[1][-1]) / ref
    else:
        primal_sigma = 1.0
    values["primal_sigma"] = primal_sigma
    if primal_sigma <= UNIQUE_RTOL:
        return "primal_not_unique"
    return None
