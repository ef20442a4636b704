"""Grasp stiffness K and the controllable internal forces of Eq. (10).

Internal forces are contact forces in N(G): they squeeze the object without moving it. Of
those, only the ones in F_hc = N(G) ∩ (R(KJ) + R(KGᵀ)) (Eq. 10) can be commanded through the
joints; the rest of N(G) is passive (preload or wedging only). A hand is *kinematically
defective* when h = dim F_hc < h0 = dim N(G).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack as _lapack

from .contact import Contact
from ..errors import InvalidInputError

#: Singular values below ``RANK_RTOL`` times the largest one count as zero.
RANK_RTOL = 1e-9

# LAPACK called directly: numpy.linalg's wrappers cost more than the work on these small
# matrices. A nonzero ``info`` (no convergence, not positive definite) falls back to numpy.
_dgesdd = _lapack.dgesdd
_dposv = _lapack.dposv
_TINY = float(np.finfo(float).tiny)
#: Full row rank (of G, of NᵀJ) is taken without an SVD when σ_min² ≥ this times the squared
#: scale (a Cholesky certificate of the compiled kernel, ``_internal_kernel.full_row_rank``);
#: closer calls go to the SVD. It changes no decision.
FULL_RANK_SCREEN = 1e-8
# Identity matrices by size are made once and kept, read-only, by a C-level cache: LAPACK
# takes column-major ones without a layout copy.
_SIZES_KEPT = 64
_ARANGES: dict[int, NDArray[np.intp]] = {}  # column indices by count, for _canonical_signs
_EMPTY = np.zeros((0, 0))  # "no compliance": the kernel skips K


@dataclass(frozen=True)
class Stiffness:
    """Isotropic-per-contact virtual-spring model, composed as Cutkosky and Kao do.

    K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ with Ks block-diagonal per contact (``normal`` along n,
    ``tangential`` across it, ``torsional`` for a soft finger's moment) and Kq = ``joint`` I
    (a scalar, or one value per actuated DoF). ``joint=inf`` means rigid joints (K = Ks).
    Only ratios matter for E; the default is isotropic, which gives E = J in Example 6.

    Attributes:
        normal: Contact stiffness along the normal (N/m).
        tangential: Contact stiffness across the normal (N/m).
        torsional: Soft-finger torsional stiffness (N·m/rad).
        joint: Joint stiffness, scalar or per actuated DoF (N·m/rad or N/m).
    """

    normal: float = 1.0
    tangential: float = 1.0
    torsional: float = 1.0
    joint: float | tuple[float, ...] = 1.0

    def __post_init__(self) -> None:
        for name in ("normal", "tangential", "torsional"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"Stiffness.{name} = {value} must be finite and > 0")
        joint = np.atleast_1d(np.asarray(self.joint, dtype=float))
        if not np.all(joint > 0) or np.any(np.isnan(joint)):
            raise InvalidInputError(f"Stiffness.joint = {self.joint} must be > 0 (inf: rigid)")

    def contact_compliance(self, contacts: Sequence[Contact]) -> NDArray[np.float64]:
        """Ks⁻¹, the m x m block-diagonal contact compliance."""
        blocks = []
        for c in contacts:
            if c.model == "frictionless":
                blocks.append(np.array([[1.0 / self.normal]]))
                continue
            n = c.normal
            nn = np.outer(n, n)
            block = nn / self.normal + (np.eye(c.dim) - nn) / self.tangential
            if c.model == "soft_finger":
                block = np.block(
                    [[block, np.zeros((3, 1))], [np.zeros((1, 3)), np.eye(1) / self.torsional]]
                )
            blocks.append(block)
        return _block_diag(blocks)

    def matrix(
        self, contacts: Sequence[Contact], J: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """The grasp stiffness K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ (m x m, symmetric positive definite)."""
        return _spd_inverse(self.compliance(contacts, J))

    def isotropic_coefficients(self) -> tuple[float, float] | None:
        """(a, b) with C = a J Jᵀ + b I when the model is isotropic, else None.

        Isotropic: one contact stiffness for every direction (normal = tangential =
        torsional) and one scalar joint stiffness (a = 1/joint, b = 1/normal).
        """
        if not isinstance(self.joint, (int, float)):
            return None
        if not self.normal == self.tangential == self.torsional:
            return None
        return 1.0 / self.joint, 1.0 / self.normal

    def compliance(
        self, contacts: Sequence[Contact], J: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """The grasp compliance K⁻¹ = Ks⁻¹ + J Kq⁻¹ Jᵀ (contact and joint springs in series)."""
        joints = J is not None and J.shape[1] > 0
        if self.normal == self.tangential == self.torsional:
            m = sum(c.n_components for c in contacts)
            C = np.eye(m) / self.normal  # isotropic: Ks⁻¹ is a multiple of I
        else:
            C = self.contact_compliance(contacts)
        if J is not None and joints:
            kq = np.broadcast_to(np.asarray(self.joint, dtype=float), (J.shape[1],))
            C = C + (J / kq) @ J.T
        return C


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
        return None if self._J is None else _rank(self._J, self._rtol)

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
    """
    # C-contiguous float arrays: the compiled kernel's one specialisation.
    G = np.ascontiguousarray(G, dtype=float)
    m = G.shape[1]
    if J is None:
        return _internal_forces(G, None, None, rank_rtol)
    J = np.ascontiguousarray(J, dtype=float)
    if J.ndim != 2 or J.shape[0] != m:
        raise InvalidInputError(f"J must have {m} rows (the columns of G), got shape {J.shape}")
    if compliance is not None:
        C = np.ascontiguousarray(compliance, dtype=float)
    elif K is not None:
        C = np.linalg.inv(np.asarray(K, dtype=float))
    else:
        C = np.eye(m)
    if C.shape != (m, m):
        raise InvalidInputError(f"K must be {m} x {m}, got {C.shape}")
    return _internal_forces(G, J, C, rank_rtol)


def _internal_forces(
    G: NDArray[np.float64],
    J: NDArray[np.float64] | None,
    C: NDArray[np.float64] | None,
    rank_rtol: float = RANK_RTOL,
) -> InternalForces:
    """:func:`controllable_internal_forces` on inputs already checked (no validation).

    Args:
        G: d x m float grasp matrix.
        J: m x q float hand Jacobian, or None (non-defective hand).
        C: m x m compliance K⁻¹ (used only when the hand is defective); identity if None.
        rank_rtol: Relative singular-value threshold for ranks and bases.

    Returns:
        The same :class:`InternalForces` as :func:`controllable_internal_forces`.
    """
    if J is None:
        nullspace, rank_G = _nullspace(G, rank_rtol)
        return InternalForces(nullspace, nullspace, rank_G, None, rank_rtol)
    return _solve(G, J, C, rank_rtol, False)[1]


def _stiffness_internal_forces(
    G: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64] | None,
    rank_rtol: float = RANK_RTOL,
    isotropic: tuple[float, float] | None = None,
) -> tuple[NDArray[np.float64], InternalForces]:
    """K = C⁻¹ and :func:`_internal_forces` of (G, J, C), from one call of the kernel.

    Args:
        G: d x m float grasp matrix.
        J: m x q float hand Jacobian.
        C: m x m symmetric positive-definite compliance, or None with ``isotropic``.
        rank_rtol: Relative singular-value threshold for ranks and bases.
        isotropic: (a, b) of an isotropic model's C = a J Jᵀ + b I
            (:meth:`Stiffness.isotropic_coefficients`), formed by the kernel itself.
    """
    K, internal = _solve(G, J, C, rank_rtol, True, isotropic)
    assert K is not None
    return K, internal


def _solve(
    G: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64] | None,
    rank_rtol: float,
    with_K: bool,
    isotropic: tuple[float, float] | None = None,
) -> tuple[NDArray[np.float64] | None, InternalForces]:
    """K (if with_K) and the internal forces: the compiled kernel, the SVD where it abstains.

    The kernel certifies rank G = d and rank NᵀJ = h0 (the usual grasp: E = N(G)) and
    inverts C; whatever it does not certify is decided here by the SVD, so the ranks are
    always the SVD's. With ``isotropic`` = (a, b) the kernel forms C = a J Jᵀ + b I.
    """
    d, m = G.shape
    N = np.empty((m, max(m - d, 0)))
    if isotropic is not None:
        C, K = np.empty((m, m)), np.empty((m, m))
        flags = _kernel_module().run_isotropic(
            G, J, isotropic[0], isotropic[1], rank_rtol, FULL_RANK_SCREEN, _TINY, C, K, N
        )
    else:
        C_in = C if with_K and C is not None else _EMPTY
        K = np.empty(C_in.shape)
        flags = _kernel_module().run(G, J, C_in, rank_rtol, FULL_RANK_SCREEN, _TINY, K, N)
    return _from_kernel(G, J, C, K if with_K else None, N, flags, rank_rtol)


def _from_kernel(
    G: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64] | None,
    K: NDArray[np.float64] | None,
    N: NDArray[np.float64],
    flags: int,
    rank_rtol: float,
) -> tuple[NDArray[np.float64] | None, InternalForces]:
    """K and the internal forces from the kernel's outputs and flags (k_ok + 2 g_ok + 4 e_ok).

    What the kernel certified is used as it is; the rest is decided here: K by a general
    inverse when C had no Cholesky factor, N(G) by the SVD when G was not certified, E by the
    SVD of NᵀJ and the Eq. (10) solve when NᵀJ was not. K None (not wanted) stays None.
    """
    m = G.shape[1]
    if K is not None and not flags & 1:
        assert C is not None
        K = np.asarray(np.linalg.inv(C), dtype=np.float64)  # not positive definite
    if flags & 4:
        # E = N(G), signed: one array for both bases, as for a hand without J.
        return K, InternalForces(N, N, G.shape[0], J, rank_rtol)
    if flags & 2:
        rank_G = G.shape[0]
    else:
        N, rank_G = _svd_nullspace(G, rank_rtol)
    E = np.zeros((m, 0))
    if N.shape[1] and J.shape[1]:
        # Internal-force directions the joints reach, ranked against J's own size.
        U, s = _svd_u(N.T.dot(J))
        h = int(np.count_nonzero(s > rank_rtol * max(_norm_f(J), _TINY)))
        if h == N.shape[1]:
            E = N  # every internal force is controllable: F_hc = N(G), whatever K is
        elif h:
            # F_hc = N (NᵀCN)⁻¹ R(NᵀJ) (Eq. 10), then an orthonormal basis of it.
            NtCN = N.T @ (N if C is None else C @ N)
            X = _spd_solve(NtCN, U[:, :h])
            Q, _ = np.linalg.qr(X)
            E = N @ Q
    return K, InternalForces(_canonical_signs(E), N, rank_G, J, rank_rtol)


@functools.lru_cache(maxsize=1)
def _kernel_module() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ..numerics import internal_kernel as _internal_kernel

    return _internal_kernel


def passive_internal_forces(
    nullspace: NDArray[np.float64], E: NDArray[np.float64], rank_rtol: float = RANK_RTOL
) -> NDArray[np.float64]:
    """Orthonormal basis of the part of N(G) orthogonal to the controllable forces E."""
    m = nullspace.shape[0]
    if nullspace.shape[1] == 0:
        return np.zeros((m, 0))
    rest = nullspace - E @ (E.T @ nullspace)
    return _range(rest, rank_rtol, scale=1.0)


@functools.lru_cache(maxsize=_SIZES_KEPT)
def _eye(n: int) -> NDArray[np.float64]:
    """The n x n identity, column-major, shared (read-only)."""
    eye = np.asfortranarray(np.eye(n))
    eye.setflags(write=False)
    return eye


def _norm_f(M: NDArray[np.float64]) -> float:
    """Frobenius norm: a cheap scale (within √rank of the spectral norm) for rank decisions."""
    if not M.size:
        return 0.0
    return math.sqrt(float(np.vdot(M, M)))  # vdot flattens: one call


def _svd(
    M: NDArray[np.float64], full: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """U, s, Vᵀ of M by LAPACK's gesdd (numpy.linalg.svd's algorithm, without its wrapper)."""
    u, s, vt, info = _dgesdd(M, compute_uv=1, full_matrices=int(full))
    if info:
        u, s, vt = np.linalg.svd(M, full_matrices=full)  # raises LinAlgError
    return u, s, vt


def _svd_u(M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Thin U and the singular values of M."""
    u, s, _ = _svd(M, False)
    return u, s


def _spd_solve(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """A⁻¹ B for a symmetric positive-definite A (Cholesky; LU if that fails)."""
    _, x, info = _dposv(A, B)
    if info:
        return np.asarray(np.linalg.solve(A, B), dtype=np.float64)
    return np.asarray(x, dtype=np.float64)


def _spd_inverse(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of a symmetric positive-definite matrix: A X = I solved by Cholesky.

    Falls back to a general inverse (numpy.linalg.inv) if the factorisation fails.
    """
    _, x, info = _dposv(A, _eye(A.shape[0]))
    if info:
        return np.asarray(np.linalg.inv(A), dtype=np.float64)
    # LAPACK's x is column-major; A⁻¹ is symmetric, so its transpose is the same matrix,
    # row-major, without a copy.
    return x.T


def _rank(M: NDArray[np.float64], rtol: float) -> int:
    if M.size == 0:
        return 0
    _, s, _ = _svd(M, False)
    return int(np.sum(s > rtol * max(s[0], _TINY)))


def _range(M: NDArray[np.float64], rtol: float, scale: float | None = None) -> NDArray[np.float64]:
    """Orthonormal basis of R(M); singular values below rtol·scale (default σ_max) drop."""
    if M.size == 0:
        return np.zeros((M.shape[0], 0))
    U, s = _svd_u(M)
    ref = s[0] if scale is None else max(scale, s[0] if s.size else 0.0)
    keep = s > rtol * max(ref, _TINY)
    return np.ascontiguousarray(U[:, keep])


def _nullspace(
    M: NDArray[np.float64], rtol: float, scale: float | None = None
) -> tuple[NDArray[np.float64], int]:
    """Orthonormal basis of N(M) and the rank of M.

    The rank is that of the SVD (singular values above rtol times σ_max, or times ``scale``
    if larger). A wide M of full row rank, the usual grasp matrix, is proven so by the
    kernel's Cholesky certificate and its null space read off a Householder QR of Mᵀ, at a
    fraction of a full SVD's cost; any other M takes the SVD.
    """
    d, n = M.shape
    if M.size == 0:
        return np.eye(n), 0
    if d < n:
        # ‖M‖_F ≥ σ_max bounds the SVD's threshold: a proof against it is one against the SVD's.
        basis, ok = _kernel_module().nullspace(M, rtol, FULL_RANK_SCREEN, scale or 0.0, _TINY)
        if ok:
            return basis, d
    return _svd_nullspace(M, rtol, scale)


def _svd_nullspace(
    M: NDArray[np.float64], rtol: float, scale: float | None = None
) -> tuple[NDArray[np.float64], int]:
    """:func:`_nullspace` by the SVD (singular values above rtol · max(σ_max, scale))."""
    _, s, Vt = _svd(M, True)
    ref = s[0] if scale is None else max(scale, s[0])
    rank = int(np.count_nonzero(s > rtol * max(ref, _TINY)))
    return np.ascontiguousarray(Vt[rank:].T), rank


def _canonical_signs(E: NDArray[np.float64]) -> NDArray[np.float64]:
    """E with each column signed so that its largest-magnitude entry is positive."""
    h = E.shape[1]
    if h == 0:
        return E
    cols = _ARANGES.get(h)
    if cols is None:
        cols = _ARANGES.setdefault(h, np.arange(h))
    largest = E[np.abs(E).argmax(axis=0), cols]
    # copysign: a column's largest entry is nonzero, its sign is all that matters; row-major
    # whatever E's layout (a QR basis comes column-major), as the batch kernels expect.
    return np.multiply(E, np.copysign(1.0, largest, out=largest), order="C")


def _block_diag(blocks: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    size = sum(b.shape[0] for b in blocks)
    out = np.zeros((size, size))
    i = 0
    for b in blocks:
        k = b.shape[0]
        out[i : i + k, i : i + k] = b
        i += k
    return out
