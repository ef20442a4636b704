"""The controllable internal forces of Eq. (10), and N(G) with its passive rest.

Internal forces are contact forces in N(G): they squeeze the object without moving it. Of
those, only the ones in F_hc = N(G) ∩ (R(KJ) + R(KGᵀ)) (Eq. 10) can be commanded through the
joints; the rest of N(G) is passive (preload or wedging only). A hand is *kinematically
defective* when h = dim F_hc < h0 = dim N(G). The stiffness K is
:mod:`prehensile.model.stiffness`'s; the compiled kernel
(:mod:`prehensile.numerics.grasp_kernel`) forms K, N(G) and E in one call, under
certificates for the usual grasp and by the SVD where they do not hold.

Every rank and null space of G is decided on G normalised
(:func:`~prehensile.numerics.linalg.normalised_wrenches`: moments about the grasp's central
point, force and moment rows scaled to unit size), a left multiplication by an invertible
matrix: N(G), F_hc and E are those of G itself, and rank G, h0 and h do not depend on the
choice of origin or of the length unit.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.linalg import (
    RANK_RTOL,
    grasp_kernel_module,
    kernel_tolerances,
    range_basis,
    rank,
)
from ..numerics.validation import MAX_MATRIX_ENTRY, as_floats, as_matrix, require_bounded
from .stiffness import identity_compliance, stiffness_and_compliance

__all__ = [
    "InternalForces",
    "checked_internal_forces",
    "controllable_internal_forces",
    "passive_internal_forces",
    "stiffness_and_internal_forces",
]


class InternalForces:
    """Subspaces of the internal forces N(G) (Eq. 10).

    The passive basis and the rank of J are computed on first use: planning loops that only
    need E do not pay for them.

    Attributes:
        E: m x h orthonormal basis of the controllable internal forces F_hc.
        nullspace: m x h0 orthonormal basis of N(G).
        rank_G: Rank of G.
    """

    def __init__(
        self,
        E: NDArray[np.float64],
        nullspace: NDArray[np.float64],
        rank_G: int,
        J: NDArray[np.float64] | None = None,
        rank_rtol: float = RANK_RTOL,
    ) -> None:
        self.E = E
        self.nullspace = nullspace
        self.rank_G = rank_G
        self._J = J
        self._rtol = rank_rtol

    @cached_property
    def passive(self) -> NDArray[np.float64]:
        """Orthonormal m x (h0 - h) basis of the rest of N(G): internal forces not controllable."""
        return passive_internal_forces(self.nullspace, self.E, self._rtol)

    @cached_property
    def rank_J(self) -> int | None:
        """Rank of J (None when no J was given)."""
        return None if self._J is None else rank(self._J, self._rtol)

    @property
    def h0(self) -> int:
        """Dimension of N(G), all internal forces."""
        return int(self.nullspace.shape[1])

    @property
    def h(self) -> int:
        """Dimension of F_hc, the controllable internal forces."""
        return int(self.E.shape[1])

    def __repr__(self) -> str:
        return f"InternalForces(h0={self.h0}, h={self.h}, rank_G={self.rank_G})"


def controllable_internal_forces(
    G: ArrayLike,
    J: ArrayLike | None = None,
    K: ArrayLike | None = None,
    rank_rtol: float = RANK_RTOL,
    *,
    compliance: ArrayLike | None = None,
) -> InternalForces:
    """Basis E of F_hc = N(G) ∩ (R(KJ) + R(KGᵀ)) (Eq. 10), and N(G) with its passive rest.

    With N an orthonormal basis of N(G) and C = K⁻¹ the grasp compliance, x = N c is in F_hc
    iff C x ∈ R(J) + R(Gᵀ) = R(J) + R(N)^⊥, i.e. iff (NᵀCN) c ∈ R(NᵀJ). NᵀCN is symmetric
    positive definite, so

        F_hc = N (NᵀCN)⁻¹ R(NᵀJ),   h = rank(NᵀJ).

    This holds whether or not G has full row rank (it agrees with the K-weighted right-inverse
    form R((I − K Gᵀ(GKGᵀ)⁻¹G) K J) when it does), and needs neither K nor G's right inverse:
    only two small SVDs and an h0 x h0 solve. K changes which forces are controllable, never
    how many.

    Args:
        G: d x m grasp matrix.
        J: m x q hand Jacobian; None means a non-defective hand (F_hc = N(G)).
        K: m x m symmetric positive-definite grasp stiffness; identity if None.
        rank_rtol: Relative singular-value threshold for ranks and bases.
        compliance: C = K⁻¹, if already known (then K is ignored).

    Returns:
        The bases, ranks and dimensions, with E's columns signed so that their largest
        entry is positive (a reproducible choice).

    Raises:
        InvalidInputError: naming the argument, for a G that is not a matrix of real numbers
            (at least one row and one column), entries that are not finite or above
            ``MAX_MATRIX_ENTRY``, shapes that do not match, or a K that is not symmetric
            positive definite.
    """
    G_arr = as_floats(G, "G", "a matrix")
    if G_arr.ndim != 2 or not G_arr.size:
        raise InvalidInputError(f"G must be a d x m matrix (d, m ≥ 1), got shape {G_arr.shape}")
    require_bounded(G_arr, "G", MAX_MATRIX_ENTRY)
    m = G_arr.shape[1]
    if J is None:
        return checked_internal_forces(G_arr, None, None, rank_rtol)
    J_arr = as_matrix(J, "J", (m, None), context="the columns of G")
    if compliance is not None:
        C = as_matrix(compliance, "compliance", (m, m), context="the columns of G")
    elif K is not None:
        C = stiffness_and_compliance(as_matrix(K, "K", (m, m), context="G"), (), J_arr, m)[1]
    else:
        C = None
    return checked_internal_forces(G_arr, J_arr, C, rank_rtol)


def checked_internal_forces(
    G: NDArray[np.float64],
    J: NDArray[np.float64] | None,
    C: NDArray[np.float64] | None,
    rank_rtol: float = RANK_RTOL,
) -> InternalForces:
    """:func:`controllable_internal_forces` on inputs already checked (no validation).

    One compiled call (:func:`prehensile.numerics.grasp_kernel.internal_forces`: G
    normalised, N(G) and E under certificates, the SVD where they do not hold).

    Args:
        G: d x m float grasp matrix, finite.
        J: m x q float hand Jacobian, or None (non-defective hand).
        C: m x m compliance K⁻¹ (used only when the hand is defective); identity if None.
        rank_rtol: Relative singular-value threshold for ranks and bases.

    Returns:
        The same :class:`InternalForces` as :func:`controllable_internal_forces`.
    """
    if C is None:
        springs, C_given = identity_compliance()
    else:
        springs, C_given = _NO_SPRINGS, np.ascontiguousarray(C, dtype=np.float64)
    return stiffness_and_internal_forces(G, J, springs, C_given, NO_NORMALS, NO_CODES, rank_rtol)[1]


def stiffness_and_internal_forces(
    G: NDArray[np.float64],
    J: NDArray[np.float64] | None,
    springs: NDArray[np.float64],
    C: NDArray[np.float64],
    normals: NDArray[np.float64],
    codes: NDArray[np.int64],
    rank_rtol: float = RANK_RTOL,
) -> tuple[NDArray[np.float64], InternalForces]:
    """K = C⁻¹ and the internal forces of (G, J, C), from one call of the compiled kernel.

    The kernel normalises G, certifies rank G = d and rank NᵀJ = h0 (the usual grasp:
    E = N(G)), inverts C, and decides by the SVD whatever it does not certify, so the ranks
    are always the SVD's on G normalised.

    Args:
        G: d x m float grasp matrix, finite.
        J: m x q float hand Jacobian, finite, or None (a non-defective hand: E = N(G)).
        springs: A stiffness model's :attr:`~prehensile.Stiffness.springs` (or
            :func:`~prehensile.model.stiffness.identity_compliance`'s), used when C is empty.
        C: m x m compliance, or a 0 x 0 array for the model's.
        normals: n x 2k contact points and normals
            (:func:`~prehensile.model.grasp_matrix.contact_arrays`), read by an anisotropic
            model only.
        codes: n contact model codes (:data:`~prehensile.model.grasp_matrix.MODEL_CODES`), likewise.
        rank_rtol: Relative singular-value threshold for ranks and bases.

    Returns:
        K (m x m) and the :class:`InternalForces`.
    """
    m = G.shape[1]
    K = np.empty((m, m))
    NE = np.empty(2 * m * m)
    tol = _TOLERANCES if rank_rtol == RANK_RTOL else kernel_tolerances(rank_rtol)
    rank_G, h0, h, same = grasp_kernel_module().internal_forces(
        G, _no_joints(m) if J is None else J, normals, codes, springs, C, J is not None, tol,
        K, NE,
    )  # fmt: skip
    N = NE[: m * h0].reshape(m, h0)
    E = N if same else NE[m * h0 : m * (h0 + h)].reshape(m, h)
    return K, InternalForces(E, N, rank_G, J, rank_rtol)


def _no_joints(m: int) -> NDArray[np.float64]:
    return np.empty((m, 0))


#: The kernel's tolerances at the default rank threshold.
_TOLERANCES = kernel_tolerances()
#: Placeholders for the kernel's arguments a given C or an isotropic model does not read.
_NO_SPRINGS = np.ones(4)
NO_NORMALS = np.zeros((0, 6))
NO_CODES = np.zeros(0, dtype=np.int64)


def passive_internal_forces(
    nullspace: NDArray[np.float64], E: NDArray[np.float64], rank_rtol: float = RANK_RTOL
) -> NDArray[np.float64]:
    """Orthonormal basis of the part of N(G) orthogonal to the controllable forces E."""
    m = nullspace.shape[0]
    if nullspace.shape[1] == 0:
        return np.zeros((m, 0))
    rest = nullspace - E @ (E.T @ nullspace)
    return range_basis(rest, rank_rtol, scale=1.0)
