"""Whether a load's capacity is unbounded: the recession system, direction by direction.

Step 3 of :mod:`prehensile.quality.capacity`: a direction d = p_w1 + E dy in every cone
(closed, no f_min) with J_jᵀd = 0 on every joint with a finite limit (and the tangential
rows of the point contacts with μ = 0) makes (s, y₀ + s dy) a grip for every s ≥ 0. The
equalities are solved first: inconsistent, their residual η is a capacity certificate by
itself (λ = the tangential part Q̃ᵀη, ν from the joints' part, vᵀp_w1 = −‖η‖² < 0); else
the compiled phase one on the cone rows finds d, or a Farkas certificate of the recession
system, which bounds s from above
(:func:`~prehensile.quality.capacity_certificates.capacity_bound`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..numerics.linalg import RANK_RTOL, svd
from .capacity_certificates import capacity_bound
from .grip import farkas_rows, farkas_rows_many
from .grip_certificates import DUAL_RTOL
from .grip_problem import EQUALITY_RTOL, GripProblem
from .grip_result import Dual
from .kernels import kernels

FloatArray = NDArray[np.float64]


class Recession:
    """The recession system of a grip problem (module docstring)."""

    def __init__(self, problem: GripProblem) -> None:
        J = problem.grasp.J
        self.problem = problem
        lim = np.flatnonzero(np.isfinite(problem.limits))
        rows = [problem.Qt[: problem.Qt.shape[0] - problem.zero_limit.size]]
        self.joints = lim
        if J is not None and lim.size:
            rows.append((J[:, lim] / problem.row_scale[lim]).T)
        self.Qt = np.vstack(rows)
        self.n_tangent = rows[0].shape[0]
        E = problem.E
        Q = self.Qt @ E
        if Q.shape[0] and E.shape[1]:
            U, sv, Vt = svd(Q, True)
            r = int(np.count_nonzero(sv > RANK_RTOL * max(sv[0], 1e-300)))
            self.Z = np.ascontiguousarray(Vt[r:].T)
            self.pinv = (Vt[:r].T / sv[:r]) @ U[:, :r].T
        else:
            self.Z = np.eye(E.shape[1])
            self.pinv = np.zeros((E.shape[1], Q.shape[0]))
        self.Q = Q
        nc = problem.n_cone_rows
        self.Rc = problem.R[:nc]
        self.starts = problem.starts[problem.starts < nc]
        self.sizes = problem.sizes[: self.starts.size]
        self.A = np.ascontiguousarray(self.Rc @ E @ self.Z)

    def multipliers(self, eta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The p-space (λ, ν⁺, ν⁻) of multipliers η of the recession equalities."""
        p = self.problem
        m, q = p.E.shape[0], p.limits.size
        nt = self.n_tangent
        lam = self.Qt[:nt].T @ eta[:nt] if nt else np.zeros(m)
        nu = np.zeros(q)
        if self.joints.size:
            nu[self.joints] = -eta[nt:] / p.row_scale[self.joints]
        return lam, np.maximum(nu, 0.0), np.maximum(-nu, 0.0)

    def decide_many(
        self, P1: FloatArray, params: FloatArray
    ) -> tuple[list[str], FloatArray, FloatArray, Dual, int]:
        """:meth:`decide` for N unit loads (rows of P1): the equalities' part at once.

        Returns (verdicts, s_hi, recession directions, duals (λ, ν⁺, ν⁻) as N-row arrays,
        Newton steps).
        """
        p = self.problem
        N, m = P1.shape
        q = p.limits.size
        verdicts = ["undecided"] * N
        bounds = np.full(N, np.inf)
        rec = np.full((N, m), np.nan)
        dual = (np.full((N, m), np.nan), np.full((N, q), np.nan), np.full((N, q), np.nan))
        steps = 0
        solve = np.arange(N)
        if self.Qt.shape[0]:
            d = -(P1 @ self.Qt.T)
            eta = d - (d @ self.pinv.T) @ self.Q.T
            size = float(np.linalg.norm(self.Qt)) * np.linalg.norm(P1, axis=1)
            size = size + np.linalg.norm(d, axis=1)
            loose = np.linalg.norm(eta, axis=1) > EQUALITY_RTOL * np.maximum(size, 1e-300)
            if loose.any():
                nt = self.n_tangent
                lam = eta[:, :nt] @ self.Qt[:nt] if nt else np.zeros((N, m))
                nu = np.zeros((N, q))
                if self.joints.size:
                    nu[:, self.joints] = -eta[:, nt:] / p.row_scale[self.joints]
                found, hi, residual, ok = p.certify_many(
                    P1, (lam, np.maximum(nu, 0.0), np.maximum(-nu, 0.0))
                )
                good = loose & ok & (residual <= DUAL_RTOL) & np.isfinite(hi)
                for k in np.flatnonzero(good):
                    verdicts[k] = "bounded"
                    bounds[k] = hi[k]
                    store_dual(dual, int(k), tuple(x[k] for x in found))
            solve = np.flatnonzero(~loose)
        if solve.size:
            steps += self._phase_ones(P1, solve, params, verdicts, bounds, rec, dual)
        return verdicts, bounds, rec, dual, steps

    def _phase_ones(
        self, P1: FloatArray, solve: NDArray[np.intp], params: FloatArray, verdicts: list[str],
        bounds: FloatArray, rec: FloatArray, dual: Dual,
    ) -> int:  # fmt: skip
        """:meth:`decide`'s phase one for the directions ``solve`` (consistent equalities).

        One compiled call for all of them, then their certificates at once; fills the
        verdicts, bounds, recession directions and duals in place. Returns the Newton steps.
        """
        p = self.problem
        E = p.E
        P = P1[solve]
        Y = -(P @ self.Qt.T) @ self.pinv.T  # zeros without equalities
        B = np.ascontiguousarray((P + Y @ E.T) @ self.Rc.T)
        n, R = self.A.shape[1], B.shape[1]
        codes = np.zeros(solve.size, dtype=np.int64)
        Zs = np.zeros((solve.size, n))
        L1 = np.zeros((solve.size, R + 1))
        steps = kernels().barrier.phase_one_many(
            self.A, B, self.starts, self.sizes, params, codes, Zs, L1
        )
        for i, k in enumerate(solve):
            if codes[i] == 1:
                verdicts[k], bounds[k] = "unbounded", np.inf
                rec[k] = P[i] + E @ (Y[i] + self.Z @ Zs[i])
            elif codes[i] != 2:
                verdicts[k] = "marginal" if codes[i] == 3 else "undecided"
        far = np.flatnonzero(codes == 2)
        if far.size:
            lam = farkas_rows_many(self.A, B[far], self.starts, L1[far]) @ self.Rc
            eta_fit = -(lam @ E) @ self.pinv
            nt = self.n_tangent
            if nt:
                lam = lam + eta_fit[:, :nt] @ self.Qt[:nt]
            nu = np.zeros((far.size, p.limits.size))
            if self.joints.size:
                nu[:, self.joints] = -eta_fit[:, nt:] / p.row_scale[self.joints]
            found, hi, residual, ok = p.certify_many(
                P[far], (lam, np.maximum(nu, 0.0), np.maximum(-nu, 0.0))
            )
            good = ok & (residual <= DUAL_RTOL) & np.isfinite(hi)
            for i, k in enumerate(solve[far]):
                if good[i]:
                    verdicts[k], bounds[k] = "bounded", hi[i]
                    store_dual(dual, int(k), tuple(x[i] for x in found))
                else:
                    verdicts[k] = "undecided"
        return int(steps)

    def decide(self, p1: FloatArray, params: FloatArray) -> tuple[str, float, Any, Any, int]:
        """(verdict, s_hi, recession direction, dual, Newton steps) for the unit load p1."""
        p = self.problem
        data = p.data
        d = -(self.Qt @ p1)
        y = self.pinv @ d
        eta = d - self.Q @ y
        size = float(np.linalg.norm(self.Qt)) * float(np.linalg.norm(p1)) + float(np.linalg.norm(d))
        if self.Qt.shape[0] and float(np.linalg.norm(eta)) > EQUALITY_RTOL * max(size, 1e-300):
            dual = p.repair(self.multipliers(eta))
            bound, residual, ok = capacity_bound(data, p1, dual)
            if ok and residual <= DUAL_RTOL and np.isfinite(bound):
                return "bounded", bound, None, dual, 0
            return "undecided", np.inf, None, None, 0
        K = kernels()
        b = self.Rc @ (p1 + p.E @ y)
        z = np.empty(self.A.shape[1])
        lam1 = np.empty(b.size + 1)
        code, _, _, steps = K.barrier.phase_one(self.A, b, self.starts, self.sizes,
                                                np.zeros(z.size), params, z, lam1)  # fmt: skip
        if code == 1:
            return "unbounded", np.inf, p1 + p.E @ (y + self.Z @ z), None, steps
        if code != 2:
            return ("marginal" if code == 3 else "undecided"), np.inf, None, None, steps
        lam = self.Rc.T @ farkas_rows(self.A, b, self.starts, lam1)
        eta_fit = self.pinv.T @ -(p.E.T @ lam)
        dual = self.multipliers(eta_fit)
        lam = lam + dual[0]
        lam = lam - p.E @ (p.E.T @ p.combined((lam, dual[1], dual[2])))
        dual = p.repair((lam, dual[1], dual[2]))
        bound, residual, ok = capacity_bound(data, p1, dual)
        if ok and residual <= DUAL_RTOL and np.isfinite(bound):
            return "bounded", bound, None, dual, steps
        return "undecided", np.inf, None, None, steps


def store_dual(arrays: Dual, k: int, dual: Any) -> None:
    """Row k of the N-row arrays (λ, ν⁺, ν⁻) set to the dual ``dual``."""
    for arr, v in zip(arrays, dual, strict=True):
        arr[k] = v
