"""Shared dense linear algebra: SVD, rank, range, null space, the sign convention, SPD solves.

One family for every layer (Eq. 10's subspaces, the form-closure LP, the free-motion cone),
so that a rank means the same thing everywhere: the number of singular values above
``rtol`` times σ_max (or times a larger reference ``scale`` where one is given), with
:data:`RANK_RTOL` the default ``rtol``.

Ranks of wrench matrices (G, the constraint matrix GN) are decided on
:func:`normalised_wrenches`, so that they do not depend on the choice of origin or of the
length unit: moments about the grasp's own central point (the contacts' centroid for point
contacts with friction), force and moment rows each scaled to unit size. That is a left
multiplication by an invertible W, which leaves N(G) (hence E of Eq. 10 and the form-closure
margin) unchanged; motions map back by Wᵀ.

These calls sit in planners' inner loops on matrices of a few dozen entries, where numpy's
wrappers cost more than the work: LAPACK is called directly (``gesdd``, ``posv``), a nonzero
``info`` (no convergence, not positive definite) falls back to numpy, identities are made
once per size and shared read-only, and a wide matrix of full row rank has its null space
from the compiled kernel's Householder QR under a Cholesky certificate
(:data:`FULL_RANK_SCREEN`) instead of an SVD.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from .validation import MAX_COORDINATE

#: Singular values below ``RANK_RTOL`` times the largest one count as zero.
RANK_RTOL = 1e-9
#: Full row rank (of G, of NᵀJ) is taken without an SVD when σ_min² ≥ this times the squared
#: scale (a Cholesky certificate of the compiled kernel,
#: :func:`prehensile.numerics.internal_kernel.full_row_rank`); closer calls go to the SVD.
#: It changes no decision.
FULL_RANK_SCREEN = 1e-8
#: :func:`normalised_wrenches` scales the moments about the grasp's central point to unit size,
#: but by no more than 1/MOMENT_FLOOR times the moments about the given origin: below that
#: they are round-off of the cancellation (origins more than ~10⁴ grasp sizes away). It also
#: bounds the condition of the map W back to the user's frame.
MOMENT_FLOOR = 1e-4
#: The least characteristic length of :func:`normalised_wrenches`, in the length unit (a
#: micrometre in SI): a grasp shorter than this is taken as one point. Moments that are
#: round-off of size ε·|c| (contact lines through the origin, at distance |c| ≲ 10⁴ units)
#: then stay below the rank threshold.
LENGTH_FLOOR = 1e-6
#: Relative ridge of the least-squares central point of :func:`normalised_wrenches` (finite
#: when every force is parallel; it moves the point by a negligible fraction otherwise).
CENTRE_RIDGE = 1e-12
#: The smallest positive normal float: the floor of every rank threshold's reference, so
#: that a zero matrix has rank 0.
TINY = float(np.finfo(float).tiny)

_dgesdd = lapack.dgesdd
_dposv = lapack.dposv
# identities kept by size (a C-level cache)
_SIZES_KEPT = 64
# column indices by count, for canonical_signs
_ARANGES: dict[int, NDArray[np.intp]] = {}


@functools.lru_cache(maxsize=1)
def internal_kernel_module() -> Any:
    """The compiled kernel :mod:`prehensile.numerics.internal_kernel`, imported on first use.

    numba's import is not free: code that never needs the kernel does not pay for it.
    """
    from . import internal_kernel

    return internal_kernel


@functools.lru_cache(maxsize=1)
def grasp_kernel_module() -> Any:
    """The compiled kernel :mod:`prehensile.numerics.grasp_kernel`, imported on first use."""
    from . import grasp_kernel

    return grasp_kernel


@functools.lru_cache(maxsize=16)
def kernel_tolerances(rtol: float = RANK_RTOL) -> NDArray[np.float64]:
    """The tolerances :mod:`prehensile.numerics.grasp_kernel` takes, in its order.

    ``rtol`` (:data:`RANK_RTOL` by default), :data:`FULL_RANK_SCREEN`, :data:`TINY`,
    :data:`CENTRE_RIDGE`, :data:`MOMENT_FLOOR`, :data:`LENGTH_FLOOR` and
    :data:`~prehensile.numerics.validation.MAX_COORDINATE`; one shared array per ``rtol``
    (writeable, as the kernel takes it: never write to it).
    """
    return np.array(
        [rtol, FULL_RANK_SCREEN, TINY, CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, MAX_COORDINATE]
    )


@functools.lru_cache(maxsize=_SIZES_KEPT)
def identity(n: int) -> NDArray[np.float64]:
    """The n x n identity, column-major (LAPACK takes it without a copy), shared, read-only."""
    eye = np.asfortranarray(np.eye(n))
    eye.setflags(write=False)
    return eye


def normalised_wrenches(
    M: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """M (d x n) in a frame free of the origin and of the length unit: (Mn, W), Mn = W M / c.

    For a wrench matrix (d = 6 rows force; moment, or 3 in the plane) the moments are taken
    about the point p that minimises their Frobenius norm — the contacts' centroid for point
    contacts with friction, in general the least-squares point of the contact force lines —
    and the force rows and moment rows are each divided by their Frobenius norm (the ratio
    of the two is the grasp's characteristic length, at least :data:`LENGTH_FLOOR`; the
    moment rows by no more than 1/:data:`MOMENT_FLOOR` times the moments about the given
    origin). c = max |M|, so any
    finite M is safe from overflow. Other row counts are only divided by c (W = I).

    W (d x d) is invertible: N(Mn) = N(M), and a motion u' of the normalised frame
    (Mnᵀu' ≥ 0, = 0) is the motion u = Wᵀu' of the user's frame (Aᵀu has the sign of
    Mnᵀu'); u' = W⁻ᵀu back. Computed by the compiled kernel
    (:func:`prehensile.numerics.internal_kernel.normalise_wrenches`).
    """
    d, n = M.shape
    Mn = np.empty((d, n))
    W = np.empty((d, d))
    internal_kernel_module().normalise_wrenches(
        np.ascontiguousarray(M, dtype=np.float64), CENTRE_RIDGE, MOMENT_FLOOR, LENGTH_FLOOR, Mn, W
    )
    return Mn, W


def wrench_rank(M: NDArray[np.float64], rtol: float = RANK_RTOL) -> int:
    """:func:`rank` of a wrench matrix decided on :func:`normalised_wrenches` (origin-free)."""
    return rank(normalised_wrenches(M)[0], rtol) if M.size else 0


def norm_fro(M: NDArray[np.float64]) -> float:
    """Frobenius norm: a cheap scale (within √rank of the spectral norm) for rank decisions."""
    if not M.size:
        return 0.0
    return math.sqrt(float(np.vdot(M, M)))  # vdot flattens: one call


def norm2(M: NDArray[np.float64]) -> float:
    """Spectral norm σ_max(M) (0 for an empty matrix)."""
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def svd(
    M: NDArray[np.float64], full: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """U, s, Vᵀ of M by LAPACK's gesdd (numpy.linalg.svd's algorithm, without its wrapper).

    Args:
        M: The matrix.
        full: Square U and Vᵀ (True) or the thin ones.

    Raises:
        numpy.linalg.LinAlgError: if gesdd and numpy's own SVD both fail to converge.
    """
    u, s, vt, info = _dgesdd(M, compute_uv=1, full_matrices=int(full))
    if info:
        u, s, vt = np.linalg.svd(M, full_matrices=full)  # raises LinAlgError
    return u, s, vt


def svd_u(M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Thin U and the singular values of M (see :func:`svd`)."""
    u, s, _ = svd(M, False)
    return u, s


def rank(M: NDArray[np.float64], rtol: float = RANK_RTOL) -> int:
    """Rank of M: singular values above rtol · σ_max (0 for an empty or zero matrix)."""
    if M.size == 0:
        return 0
    _, s, _ = svd(M, False)
    return int(np.sum(s > rtol * max(s[0], TINY)))


def range_basis(
    M: NDArray[np.float64], rtol: float = RANK_RTOL, scale: float | None = None
) -> NDArray[np.float64]:
    """Orthonormal basis of R(M), C-contiguous; singular values ≤ rtol·max(σ_max, scale) drop."""
    if M.size == 0:
        return np.zeros((M.shape[0], 0))
    U, s = svd_u(M)
    ref = s[0] if scale is None else max(scale, s[0] if s.size else 0.0)
    keep = s > rtol * max(ref, TINY)
    return np.ascontiguousarray(U[:, keep])


def nullspace(
    M: NDArray[np.float64], rtol: float = RANK_RTOL, scale: float | None = None
) -> tuple[NDArray[np.float64], int]:
    """Orthonormal basis of N(M) and the rank of M.

    The rank is that of the SVD (singular values above rtol times σ_max, or times ``scale``
    if larger). A wide M of full row rank, the usual grasp matrix, is proven so by the
    kernel's Cholesky certificate and its null space read off a Householder QR of Mᵀ, at a
    fraction of a full SVD's cost; any other M takes :func:`svd_nullspace`.
    """
    d, n = M.shape
    if M.size == 0:
        return np.eye(n), 0
    if d < n:
        # ‖M‖_F ≥ σ_max bounds the SVD's threshold: a proof against it is one against the SVD's.
        basis, ok = internal_kernel_module().nullspace(
            M, rtol, FULL_RANK_SCREEN, scale or 0.0, TINY
        )
        if ok:
            return basis, d
    return svd_nullspace(M, rtol, scale)


def svd_nullspace(
    M: NDArray[np.float64], rtol: float = RANK_RTOL, scale: float | None = None
) -> tuple[NDArray[np.float64], int]:
    """:func:`nullspace` by the SVD (singular values above rtol · max(σ_max, scale))."""
    _, s, Vt = svd(M, True)
    ref = s[0] if scale is None else max(scale, s[0])
    r = int(np.count_nonzero(s > rtol * max(ref, TINY)))
    return np.ascontiguousarray(Vt[r:].T), r


def canonical_signs(E: NDArray[np.float64]) -> NDArray[np.float64]:
    """E with each column signed so that its largest-magnitude entry is positive.

    The reproducible choice of sign for an orthonormal basis (of F_hc, of a lineality
    space). A new row-major array whatever E's layout (a QR basis comes column-major), as
    the batch kernels expect; E itself if it has no columns. Ties go to the first row. A
    column whose largest entry is a zero (an all-zero column, which no basis has) is
    multiplied by the sign bit of that zero.
    """
    h = E.shape[1]
    if h == 0:
        return E
    cols = _ARANGES.get(h)
    if cols is None:
        cols = _ARANGES.setdefault(h, np.arange(h))
    largest = E[np.abs(E).argmax(axis=0), cols]
    # copysign: a column's largest entry is nonzero, its sign is all that matters
    return np.multiply(E, np.copysign(1.0, largest, out=largest), order="C")


def sorted_unit_columns(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """R's columns normalised, in a deterministic order (lexicographic on rounded entries)."""
    R = R / np.linalg.norm(R, axis=0)
    keys = np.round(R, 9)
    order = np.lexsort(keys[::-1])
    return np.ascontiguousarray(R[:, order])


def spd_solve(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """A⁻¹ B for a symmetric positive-definite A (Cholesky; LU if that fails)."""
    _, x, info = _dposv(A, B)
    if info:
        return np.asarray(np.linalg.solve(A, B), dtype=np.float64)
    return np.asarray(x, dtype=np.float64)


def spd_inverse(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of a symmetric positive-definite matrix: A X = I solved by Cholesky.

    Falls back to a general inverse (numpy.linalg.inv) if the factorisation fails.
    """
    _, x, info = _dposv(A, identity(A.shape[0]))
    if info:
        return np.asarray(np.linalg.inv(A), dtype=np.float64)
    # LAPACK's x is column-major; A⁻¹ is symmetric, so its transpose is the same matrix,
    # row-major, without a copy.
    return x.T


def block_diag(blocks: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """The block-diagonal matrix of square blocks, in order."""
    size = sum(b.shape[0] for b in blocks)
    out = np.zeros((size, size))
    i = 0
    for b in blocks:
        k = b.shape[0]
        out[i : i + k, i : i + k] = b
        i += k
    return out
