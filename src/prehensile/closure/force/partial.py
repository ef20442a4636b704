"""Partial force closure with respect to a wrench subspace: Proposition 7."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...model.contact import Contact
from ...model.grasp import Grasp
from ...numerics.jsonable import jsonable
from ...numerics.linalg import RANK_RTOL, normalised_wrenches
from ...results import CertificateCheck
from .certificates import CHECK_RTOL
from .exact import force_closure
from .results import ForceClosureResult, Status

FloatArray = NDArray[np.float64]

#: A direction of W counts as outside R(G) when its component orthogonal to R(G) exceeds
#: this (relative to max(1, the largest such component)).
RANGE_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class PartialForceClosureResult:
    """Verdict of :func:`partial_force_closure` (Definition 5).

    Its ``status`` is that of the prehensility verdict it rests on (Proposition 7); a
    prehensile grasp is still not partially force closure when part of W lies outside R(G).

    Attributes:
        is_partial_force_closure: Every wrench w in span W can be resisted with all contact
            forces strictly inside their cones.
        prehensility: The :func:`force_closure` result the verdict rests on.
        W: Orthonormal basis (d x r) of the wrench subspace.
        unresisted: Orthonormal basis of the part of span W outside R(G): wrenches no
            contact forces can balance (empty when W ⊂ R(G)).
        reason: Why not, or None.
    """

    is_partial_force_closure: bool
    prehensility: ForceClosureResult
    W: FloatArray
    unresisted: FloatArray
    reason: str | None
    _G: FloatArray = field(repr=False)
    _grasp: Grasp = field(repr=False)

    @property
    def status(self) -> Status:
        """The prehensility status (see :class:`ForceClosureResult`)."""
        return self.prehensility.status

    def check(self) -> CertificateCheck:
        """Verify the verdict from G, E and the contacts alone, without the solver.

        Partially force closure: W ⊂ R(G) (``range_residual`` = max ‖(I − P) w‖ over the
        columns of W, ≤ RANGE_TOL, P the projector on R(G) = T⁻¹ R(Gn) with its rank decided
        on G normalised, Gn = T G / c, as the verdict is) and the prehensility certificate
        holds. Not, because of R(G): some column of W has a component outside R(G) above
        RANGE_TOL and the ``unresisted`` directions satisfy Gᵀu ≈ 0 (no contact force does
        work against them, ``unresisted_residual``). Not, because not prehensile: the prehensility's
        dual certificate (Proposition 7).

        Returns:
            A :class:`~prehensile.results.CertificateCheck` with the prehensility's values
            and ``range_residual``, ``unresisted_residual``.
        """
        inner = self.prehensility.check()
        G = self._G
        scale = max(float(np.linalg.norm(G, 2)), np.finfo(float).tiny)
        rg = _range_of_G(G)  # R(G) = T⁻¹ R(Gn), its rank decided on Gn
        outside = self.W - rg @ (rg.T @ self.W)
        range_res = float(np.linalg.norm(outside, axis=0).max(initial=0.0))
        unres = float(np.linalg.norm(G.T @ self.unresisted, axis=0).max(initial=0.0)) / scale
        values = {**inner.values, "range_residual": range_res, "unresisted_residual": unres}
        if self.is_partial_force_closure:
            ok = bool(inner.valid and self.prehensility.is_prehensile and range_res <= RANGE_TOL)
            msg = f"W ⊂ R(G) (residual {range_res:.1e}) and {inner.message}"
            return CertificateCheck(ok, inner.kind, msg, values)
        if self.unresisted.shape[1]:
            ok = bool(range_res > RANGE_TOL and unres <= CHECK_RTOL)
            msg = (
                f"{self.unresisted.shape[1]} direction(s) of W lie outside R(G) (component "
                f"{range_res:.3g}, ‖Gᵀu‖ rel {unres:.1e})"
            )
            return CertificateCheck(ok, "unresisted_wrench", msg, values)
        ok = bool(inner.valid and not self.prehensility.is_prehensile)
        return CertificateCheck(ok, inner.kind, f"not prehensile: {inner.message}", values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (the prehensility verdict nested; non-finite numbers None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "is_partial_force_closure": bool(self.is_partial_force_closure),
                "prehensility": self.prehensility.to_dict(),
                "W": self.W,
                "unresisted": self.unresisted,
                "reason": self.reason,
            }
        )
        return out

    def contact_forces(self, w: ArrayLike) -> tuple[FloatArray, ...]:
        """Contact forces resisting w ∈ span W strictly inside the cones (proof of Prop. 7).

        p = G⁺w + k E ȳ (G⁺w the least-norm solution of G p = w, taken as that of
        Gn p = T w / c on G normalised) with ȳ the prehensility certificate,
        δ_i = −σ_f,i(0, ȳ) > 0 and
        k = 1 + 2 max_i (α_i‖D_i P_i w‖ − n̄_iᵀP_i w)⁺/δ_i, where P_i w are the rows of G⁺w:
        then σ_f,i(w, kȳ) ≤ (α_i‖D_iP_iw‖ − n̄_iᵀP_iw) − kδ_i < 0 for every contact.

        Raises:
            InvalidInputError: if the grasp is not partially force closure for W, or w is
                not a d-vector in span W.
        """
        if not self.is_partial_force_closure:
            raise InvalidInputError(f"not partially force closure: {self.reason}")
        w_arr = np.array(w, dtype=float).reshape(-1)
        d = self._G.shape[0]
        if w_arr.size != d or not np.all(np.isfinite(w_arr)):
            raise InvalidInputError(f"w must be {d} finite numbers, got {w_arr.tolist()}")
        off = w_arr - self.W @ (self.W.T @ w_arr)
        if np.linalg.norm(off) > CHECK_RTOL * max(1.0, float(np.linalg.norm(w_arr))):
            raise InvalidInputError("w is not in the span of W")
        g = self._grasp
        # G p = w iff Gn p = T w / c (Gn = T G / c, c = max |G|): the least-norm p there
        Gn, T = normalised_wrenches(self._G)
        top = float(np.abs(self._G).max())
        particular = (
            np.linalg.pinv(Gn, rcond=RANK_RTOL) @ (T @ w_arr) / top if top > 0 else 0.0 * w_arr
        )
        ybar = self.prehensility.y
        pin = g.E @ ybar
        k_needed = 0.0
        for c, sl in zip(g.contacts, g.slices, strict=True):
            a = _sigma(c, particular[sl])
            delta = -_sigma(c, pin[sl])
            k_needed = max(k_needed, max(a, 0.0) / delta)
        p = particular + (1.0 + 2.0 * k_needed) * pin
        return tuple(p[sl].copy() for sl in g.slices)


def partial_force_closure(
    grasp: Grasp, W: ArrayLike | None = None, **options: Any
) -> PartialForceClosureResult:
    """Partial force closure with respect to the wrenches in span W (Definition 5).

    By Proposition 7 a grasp is partially force closure for W = R(G) iff it is prehensile;
    for a subspace W ⊂ R(G) the same holds (prehensile ⇒ every w ∈ W is resisted, by the
    proof of Proposition 7; conversely, resisting w and −w with forces p⁺, p⁻ inside the
    cones makes (p⁺ + p⁻)/2 = E(y⁺ + y⁻)/2 an internal force inside them). Wrenches outside
    R(G) cannot be balanced by any contact forces.

    Args:
        grasp: The grasp.
        W: d x r matrix whose columns span the wrenches (or one d-vector); R(G) if None.
        **options: Passed to :func:`force_closure`.

    Returns:
        The :class:`PartialForceClosureResult`; its ``contact_forces(w)`` builds the
        resisting forces of any w ∈ span W.

    Raises:
        InvalidInputError: if W is malformed.
    """
    G = grasp.G
    d = G.shape[0]
    # R(G) = W⁻¹ R(Gn) from G normalised (its rank is grasp.rank_G, decided there too)
    rg = _range_of_G(G, grasp.rank_G)
    if W is None:
        basis = rg.copy()
    else:
        W_arr = np.array(W, dtype=float)
        if W_arr.ndim == 1:
            W_arr = W_arr[:, None]
        if W_arr.ndim != 2 or W_arr.shape[0] != d or not np.all(np.isfinite(W_arr)):
            raise InvalidInputError(
                f"W must be a finite {d} x r matrix (one wrench per column), got {W_arr.shape}"
            )
        if W_arr.size == 0 or not np.any(W_arr):
            basis = np.zeros((d, 0))
        else:
            Uw, sw, _ = np.linalg.svd(W_arr, full_matrices=False)
            basis = Uw[:, sw > RANK_RTOL * sw[0]]
    rest = basis - rg @ (rg.T @ basis)
    if rest.size and np.any(rest):
        Ur, sr, _ = np.linalg.svd(rest, full_matrices=False)
        unresisted = Ur[:, sr > RANGE_TOL * max(1.0, float(sr[0]))]
    else:
        unresisted = np.zeros((d, 0))
    result = force_closure(grasp, **options)
    ok = result.is_prehensile and unresisted.shape[1] == 0
    reason = None
    if unresisted.shape[1]:
        reason = (
            f"{unresisted.shape[1]} direction(s) of W lie outside R(G): no contact forces "
            "balance them (see .unresisted)"
        )
    elif not result.is_prehensile:
        reason = f"Proposition 7: partial force closure needs prehensility; {result.reason}"
    return PartialForceClosureResult(ok, result, basis, unresisted, reason, G, grasp)


def _range_of_G(G: FloatArray, rank: int | None = None) -> FloatArray:
    """Orthonormal basis of R(G) = T⁻¹ R(Gn) (Gn = T G / c), its rank decided on Gn if None."""
    Gn, T = normalised_wrenches(G)
    U, s, _ = np.linalg.svd(Gn)
    if rank is None:
        rank = int(np.sum(s > RANK_RTOL * max(float(s[0]), np.finfo(float).tiny))) if s.size else 0
    return np.asarray(np.linalg.qr(np.linalg.solve(T, U[:, :rank]))[0], dtype=np.float64)


def _sigma(c: Contact, p: FloatArray) -> float:
    """σ_f of Eq. (11) for one contact force (weighted norm for soft fingers)."""
    if c.model == "frictionless":
        return -float(p[0])
    return c.alpha * float(np.linalg.norm(c.norm_weights * p)) - float(c.cone_axis @ p)
