"""The grasp's stiffness K_o = G K Gᵀ and the contact forces a load produces through it.

The virtual-spring model of Section 3: the hand holds the object through the grasp
stiffness K (m x m, contacts and joints in series, Cutkosky–Kao,
:mod:`prehensile.model.stiffness`). A small displacement δ (translation; rotation) of the
object moves the contact points by Gᵀδ and the springs push back on it with

    p = −K Gᵀ δ,

so the object settles where G p + w = 0, i.e. at K_o δ = w with K_o = G K Gᵀ (d x d, the
grasp stiffness seen by the object): the load's *particular* contact forces are

    p_w = −K Gᵀ (G K Gᵀ)⁻¹ w,

the K-weighted right inverse of G (Eq. 8 and 9 of the paper with Gᴿ = K Gᵀ(G K Gᵀ)⁻¹, up to
the sign of w, see :mod:`prehensile.quality.loads`). In the task's notation u = −δ: the
springs push back K Gᵀ u. Every other force the hand can produce under this load is
p_w + E y (Eq. 9), E its controllable internal forces. A grasp given by E alone has no
stiffness (``grasp.K`` is None); K = I is used then, and the results say so.

When rank G < d, K_o is singular: the load is held by some contact forces only if w lies in
R(G); δ is then the displacement of least norm in the normalised frame and free motions in
N(Gᵀ) are unresisted. A load outside R(G) comes with the certificate u ≠ 0, Gᵀu = 0,
uᵀw > 0 (a motion the contacts cannot resist and the load works along): no p has
G p + w = 0, since uᵀ(G p + w) = uᵀw ≠ 0. Ranks and the range are decided on G normalised
(:func:`~prehensile.numerics.linalg.normalised_wrenches`, Gn = W G / c), as every rank in
prehensile: K_o = c² W⁻¹ (Gn K Gnᵀ) W⁻ᵀ, so δ = Wᵀ K_on⁺ W w / c² and p_w = −K Gnᵀ K_on⁺ W w / c.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..numerics.linalg import norm2, normalised_wrenches
from ..results import CertificateCheck
from .kernels import kernels

FloatArray = NDArray[np.float64]

#: A load is outside R(G) when the part of W w / c outside R(Gn) exceeds this fraction of it
#: (so that G p_w + w = 0 holds to about this relative accuracy when it is inside).
RANGE_RTOL = 1e-10
#: :meth:`GraspStiffness.check`: K_o recomputed as G K Gᵀ must match to this relative
#: tolerance, and so must its eigen-decompositions.
STIFFNESS_RTOL = 1e-9


class ParticularForces:
    """p_w = −K Gᵀ (G K Gᵀ)⁺ w for any load, and the test w ∈ R(G) (module docstring).

    Built once per grasp: the operator P with p_w = P w, the displacement operator D with
    δ = D w, and the projector onto the normalised complement of R(G).

    Attributes:
        K: The stiffness used (the grasp's, or I when it has none).
        assumed_identity: True when the grasp has no K and I was used.
        rank: rank G (the grasp's, decided on G normalised).
    """

    def __init__(self, grasp: Grasp) -> None:
        G = grasp.G
        d, m = G.shape
        self.assumed_identity = grasp.K is None
        self.K: FloatArray = np.eye(m) if grasp.K is None else grasp.K
        r = int(grasp.rank_G)
        self.rank = r
        self._G = G
        self._outside: FloatArray | None = None
        Gn, W = normalised_wrenches(G)
        c = float(np.abs(G).max()) if G.size else 1.0
        c = c if c > 0 else 1.0
        self._W = W
        self._c = c
        self.P: FloatArray = np.empty((m, d))
        self.D: FloatArray = np.empty((d, d))
        if r == d and kernels().rows.particular_operator(Gn, W, c, self.K, self.P, self.D):
            return  # full rank: K_on is positive definite (Cholesky), one compiled pass
        KG = self.K @ Gn.T
        Kon = Gn @ KG
        vals, vecs = np.linalg.eigh(0.5 * (Kon + Kon.T))
        keep = np.argsort(vals)[::-1][:r]
        V = vecs[:, keep]
        inv = (V / vals[keep]) @ V.T if r else np.zeros((d, d))
        self._outside = np.eye(d) - V @ V.T  # projector onto R(Gn)^⊥
        IW = inv @ W
        self.P = (KG @ IW) / -c
        self.D = (W.T @ IW) / (c * c)

    def forces(self, w: FloatArray) -> FloatArray:
        """p_w for each row of w (N x d -> N x m), with one step of iterative refinement.

        G P = −I on R(G), so the residual r = G p + w is removed by p + P r.
        """
        p = w @ self.P.T
        residual = p @ self._G.T + w
        return p + residual @ self.P.T

    def outside(self, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """For each row of w: the relative size of its part outside R(G), and the motion u.

        Returns (N,) fractions ‖r‖/‖W w/c‖ with r the part of W w / c outside R(Gn), and the
        N x d certificates u = Wᵀ r (Gᵀu = 0 up to rounding, uᵀw = c ‖r‖² > 0).
        """
        if self._outside is None:  # rank G = d: every load is in R(G)
            return np.zeros(w.shape[0]), np.zeros_like(w)
        wn = w @ self._W.T / self._c
        r = wn @ self._outside.T
        size = np.linalg.norm(wn, axis=1)
        frac = np.where(size > 0, np.linalg.norm(r, axis=1) / np.where(size > 0, size, 1.0), 0.0)
        return frac, r @ self._W

    def displacement(self, w: FloatArray) -> FloatArray:
        """δ = K_o⁺ w for each row of w (N x d): the object's small displacement under it."""
        return w @ self.D.T


@dataclass(frozen=True, eq=False)
class GraspStiffness:
    """The grasp stiffness K_o = G K Gᵀ about ``origin`` and its principal stiffnesses.

    Reported exactly: K_o itself (d x d, force and moment rows about ``origin``), and the
    eigenvalues and unit eigenvectors of its two diagonal blocks, the translational block
    (the first 3 rows and columns, or 2 in the plane; N/m when K is in N/m) and the rotational
    block (the last 3, or 1; N·m/rad), each sorted ascending. The blocks ignore the
    coupling between translation and rotation (the off-diagonal blocks, in ``matrix``); the
    rotational block, and the coupling, depend on ``origin``. A zero eigenvalue is an
    unresisted motion (rank G < d).

    Attributes:
        status: ``"full_rank"`` (every motion resisted) or ``"rank_deficient"``.
        matrix: K_o (d x d).
        translational: Eigenvalues of the translational block, ascending.
        translational_axes: Its unit eigenvectors (columns).
        rotational: Eigenvalues of the rotational block, ascending.
        rotational_axes: Its unit eigenvectors (columns).
        rank: rank G (= rank K_o), decided on G normalised.
        assumed_identity: True when the grasp had no K (E given directly) and K = I was used.
        origin: The point the moments are taken about (the grasp's ``object_origin``).
    """

    status: str
    matrix: FloatArray
    translational: FloatArray
    translational_axes: FloatArray
    rotational: FloatArray
    rotational_axes: FloatArray
    rank: int
    assumed_identity: bool
    origin: FloatArray
    _G: FloatArray | None = None
    _K: FloatArray | None = None

    def check(self) -> CertificateCheck:
        """Recompute G K Gᵀ and both blocks' eigen-decompositions; compare to ``matrix``.

        ``values``: ``matrix_residual`` (``max |G K Gᵀ − K_o| / max |K_o|``) and
        ``eigen_residual`` (the largest ‖B v − λ v‖ / ‖B‖ over both blocks).
        """
        if self._G is None or self._K is None:
            return CertificateCheck(False, "none", "no grasp data", {})
        Ko = self._G @ self._K @ self._G.T
        scale = max(float(np.abs(Ko).max()), 1e-300)
        res = float(np.abs(Ko - self.matrix).max()) / scale
        k = 3 if Ko.shape[0] == 6 else 2
        eig = 0.0
        for block, vals, vecs in (
            (Ko[:k, :k], self.translational, self.translational_axes),
            (Ko[k:, k:], self.rotational, self.rotational_axes),
        ):
            size = max(norm2(block), 1e-300)
            eig = max(eig, float(np.abs(block @ vecs - vecs * vals).max()) / size)
        ok = res <= STIFFNESS_RTOL and eig <= STIFFNESS_RTOL
        msg = f"K_o = G K Gᵀ to {res:.1e}, principal stiffnesses to {eig:.1e}"
        return CertificateCheck(
            ok, "recomputed", msg, {"matrix_residual": res, "eigen_residual": eig}
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (the eigenvectors as lists of columns' rows)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "matrix": self.matrix,
                "translational": self.translational,
                "translational_axes": self.translational_axes,
                "rotational": self.rotational,
                "rotational_axes": self.rotational_axes,
                "rank": self.rank,
                "assumed_identity": self.assumed_identity,
                "origin": self.origin,
            }
        )
        return out


def grasp_stiffness(grasp: Grasp) -> GraspStiffness:
    """K_o = G K Gᵀ of a grasp and its principal stiffnesses (see :class:`GraspStiffness`).

    Args:
        grasp: The grasp; its K (K = I when it has none, ``assumed_identity`` then True).

    Raises:
        InvalidInputError: if ``grasp`` is not a :class:`~prehensile.Grasp`.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    G = grasp.G
    K = np.eye(grasp.m) if grasp.K is None else np.asarray(grasp.K, dtype=float)
    Ko = G @ K @ G.T
    Ko = 0.5 * (Ko + Ko.T)
    k = 3 if grasp.d == 6 else 2
    tv, tx = np.linalg.eigh(Ko[:k, :k])
    rv, rx = np.linalg.eigh(Ko[k:, k:])
    full = grasp.rank_G == grasp.d
    return GraspStiffness(
        "full_rank" if full else "rank_deficient",
        Ko,
        tv,
        tx,
        rv,
        rx,
        int(grasp.rank_G),
        grasp.K is None,
        np.array(grasp.object_origin, dtype=float),
        G,
        K,
    )
