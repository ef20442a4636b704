"""The controllable internal forces of Eq. (10), and N(G) with its passive rest.

Internal forces are contact forces in N(G): they squeeze the object without moving it. Of
those, only the ones in F_hc = N(G) ∩ (R(KJ) + R(KGᵀ)) (Eq. 10) can be commanded through the
joints; the rest of N(G) is passive (preload or wedging only). A hand is *kinematically
defective* when h = dim F_hc < h0 = dim N(G). The stiffness K is
:mod:`prehensile.model.stiffness`'s; the compiled kernel
(:mod:`prehensile.numerics.internal_kernel`) forms K and E for the usual grasp, and what it
does not certify is finished here by the SVD.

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
    CENTRE_RIDGE,
    FULL_RANK_SCREEN,
    LENGTH_FLOOR,
    MOMENT_FLOOR,
    RANK_RTOL,
    TINY,
    canonical_signs,
    internal_kernel_module,
    norm_fro,
    normalised_wrenches,
    range_basis,
    rank,
    spd_solve,
    svd_nullspace,
    svd_u,
)
from ..numerics.validation import MAX_MATRIX_ENTRY, as_floats, as_matrix, require_bounded
from .stiffness import stiffness_and_compliance

__all__ = [
    "InternalForces",
    "checked_internal_forces",
    "controllable_internal_forces",
    "passive_internal_forces",
    "stiffness_and_internal_forces",
]

_EMPTY = np.zeros((0, 0))  # "no compliance": the kernel skips K (nothing is written to it)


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

    One compiled call (G normalised, N(G) and E certified), the SVD where it abstains.

    Args:
        G: d x m float grasp matrix, finite.
        J: m x q float hand Jacobian, or None (non-defective hand).
        C: m x m compliance K⁻¹ (used only when the hand is defective); identity if None.
        rank_rtol: Relative singular-value threshold for ranks and bases.

    Returns:
        The same :class:`InternalForces` as :func:`controllable_internal_forces`.
    """
    d, m = G.shape
    N = np.empty((m, m - d if m > d else 0))
    flags = internal_kernel_module().run(
        G, np.empty((m, 0)) if J is None else J, _EMPTY, rank_rtol, FULL_RANK_SCREEN, TINY,
        CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, _EMPTY, N,
    )  # fmt: skip
    if J is None:
        # every internal force is controllable: E = N(G) (unsigned, the basis as it comes)
        if flags & 2:
            return InternalForces(N, N, d, None, rank_rtol)
        basis, rank_G = svd_nullspace(normalised_wrenches(G)[0], rank_rtol)
        return InternalForces(basis, basis, rank_G, None, rank_rtol)
    if flags & 4:
        return InternalForces(N, N, d, J, rank_rtol)
    return _from_kernel(G, J, C, None, N, flags, rank_rtol, None)[1]


def stiffness_and_internal_forces(
    G: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64] | None,
    rank_rtol: float = RANK_RTOL,
    isotropic: tuple[float, float] | None = None,
) -> tuple[NDArray[np.float64], InternalForces]:
    """K = C⁻¹ and :func:`checked_internal_forces` of (G, J, C), from one call of the kernel.

    The kernel normalises G, certifies rank G = d and rank NᵀJ = h0 (the usual grasp:
    E = N(G)) and inverts C; whatever it does not certify is decided by the SVD
    (:func:`_from_kernel`), so the ranks are always the SVD's on G normalised.

    Args:
        G: d x m float grasp matrix, finite.
        J: m x q float hand Jacobian, finite.
        C: m x m symmetric positive-definite compliance, or None with ``isotropic``.
        rank_rtol: Relative singular-value threshold for ranks and bases.
        isotropic: (a, b) of an isotropic model's C = a J Jᵀ + b I
            (:meth:`Stiffness.isotropic_coefficients`), formed by the kernel itself.

    Returns:
        K (m x m) and the :class:`InternalForces`.
    """
    d, m = G.shape
    K = np.empty((m, m))
    N = np.empty((m, m - d if m > d else 0))
    if isotropic is not None:
        flags = internal_kernel_module().run_isotropic(
            G, J, isotropic[0], isotropic[1], rank_rtol, FULL_RANK_SCREEN, TINY,
            CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, K, N,
        )  # fmt: skip
    else:
        assert C is not None
        flags = internal_kernel_module().run(
            G, J, C, rank_rtol, FULL_RANK_SCREEN, TINY,
            CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, K, N,
        )  # fmt: skip
    if flags == 7:  # the usual grasp: K = C⁻¹, E = N(G), all certified
        return K, InternalForces(N, N, d, J, rank_rtol)
    K_out, internal = _from_kernel(G, J, C, K, N, flags, rank_rtol, isotropic)
    assert K_out is not None
    return K_out, internal


def _from_kernel(
    G: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64] | None,
    K: NDArray[np.float64] | None,
    N: NDArray[np.float64],
    flags: int,
    rank_rtol: float,
    isotropic: tuple[float, float] | None,
) -> tuple[NDArray[np.float64] | None, InternalForces]:
    """K and the internal forces from the kernel's outputs and flags (k_ok + 2 g_ok + 4 e_ok).

    What the kernel certified is used as it is; the rest is decided here: K by a general
    inverse when C had no Cholesky factor, N(G) by the SVD of G normalised when it was not
    certified, E by the SVD of NᵀJ and the Eq. (10) solve when NᵀJ was not. K None (not
    wanted) stays None. An ``isotropic`` compliance (the kernel's scratch) is formed again
    where it is needed.
    """
    d, m = G.shape
    if isotropic is not None:
        C = np.empty((m, m))
        internal_kernel_module().isotropic_compliance(J, isotropic[0], isotropic[1], C)
    if K is not None and not flags & 1:
        assert C is not None
        K = np.asarray(np.linalg.inv(C), dtype=np.float64)  # not positive definite
    if flags & 4:
        # E = N(G), signed: one array for both bases, as for a hand without J.
        return K, InternalForces(N, N, d, J, rank_rtol)
    if flags & 2:
        rank_G = d
    else:
        N, rank_G = svd_nullspace(normalised_wrenches(G)[0], rank_rtol)
    E = np.zeros((m, 0))
    if N.shape[1] and J.shape[1]:
        # Internal-force directions the joints reach, ranked against J's own size.
        U, s = svd_u(N.T.dot(J))
        h = int(np.count_nonzero(s > rank_rtol * max(norm_fro(J), TINY)))
        if h == N.shape[1]:
            E = N  # every internal force is controllable: F_hc = N(G), whatever K is
        elif h:
            # F_hc = N (NᵀCN)⁻¹ R(NᵀJ) (Eq. 10), then an orthonormal basis of it.
            NtCN = N.T @ (N if C is None else C @ N)
            X = spd_solve(NtCN, U[:, :h])
            Q, _ = np.linalg.qr(X)
            E = N @ Q
    return K, InternalForces(canonical_signs(E), N, rank_G, J, rank_rtol)


def passive_internal_forces(
    nullspace: NDArray[np.float64], E: NDArray[np.float64], rank_rtol: float = RANK_RTOL
) -> NDArray[np.float64]:
    """Orthonormal basis of the part of N(G) orthogonal to the controllable forces E."""
    m = nullspace.shape[0]
    if nullspace.shape[1] == 0:
        return np.zeros((m, 0))
    rest = nullspace - E @ (E.T @ nullspace)
    return range_basis(rest, rank_rtol, scale=1.0)
