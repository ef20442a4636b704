"""Small dense linear algebra, compiled with numba: what the geometric kernels share.

Matrices of a few rows (a wrench has 6 entries): plain loops, no LAPACK call (whose set-up
costs more than the arithmetic at these sizes) and every result's accuracy stated.

* :func:`jacobi_svd`, :func:`right_svd` — singular values and right singular vectors by
  one-sided Jacobi rotations, accurate for the small singular values rank decisions read;
* :func:`null_vector` — the unit normal of d − 1 vectors in R^d by Householder QR, with a
  certified lower bound on their smallest singular value;
* :func:`inverse`, :func:`det` — Gauss–Jordan and Gaussian elimination with partial
  pivoting;
* :func:`rank`, :func:`unit_rows_rank` — ranks by those singular values, the latter first
  by a certificate (greedy Gram–Schmidt) that needs none;
* :func:`product` — the product of two small matrices, by loops.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation

announce_compilation()

F = NDArray[np.float64]

#: Two columns count as orthogonal when |xₚᵀx_q| ≤ JACOBI_TOL · m · ‖xₚ‖‖x_q‖ (m rows): the
#: rounding of the dot product itself, below which no rotation can improve it.
JACOBI_TOL = 2.220446049250313e-16
#: Jacobi sweeps before giving up (convergence is quadratic; a handful suffice).
JACOBI_SWEEPS = 60


@njit(cache=True)
def jacobi_svd(X: F, V: F, sv: F) -> None:
    """One-sided Jacobi SVD of X (m x c): V ← its right singular vectors, sv ← σ; X is kept.

    The columns of X are rotated pairwise until orthogonal (Hestenes); their norms are the
    singular values, sorted in decreasing order with V's columns. Columns that shrink to
    rounding level (m < c, or X rank-deficient) are left as they are: their σ counts as 0
    against any rank tolerance above ~m·eps.
    """
    m, c = X.shape
    tol = JACOBI_TOL * max(m, 1)
    Y = X.T.copy()  # the columns of X as rows, contiguous (a copy: X is kept)
    total = 0.0
    for j in range(c):
        for i in range(m):
            total += Y[j, i] * Y[j, i]
    # a column this small is zero to rounding: rotating it against another changes nothing
    negligible = tol * tol * total
    V[:] = 0.0
    for j in range(c):
        V[j, j] = 1.0
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for p in range(c - 1):
            for q in range(p + 1, c):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(m):
                    alpha += Y[p, i] * Y[p, i]
                    beta += Y[q, i] * Y[q, i]
                    gamma += Y[p, i] * Y[q, i]
                if alpha <= negligible or beta <= negligible:
                    continue
                if not abs(gamma) > tol * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for i in range(m):
                    yp = Y[p, i]
                    Y[p, i] = cs * yp - sn * Y[q, i]
                    Y[q, i] = sn * yp + cs * Y[q, i]
                for i in range(c):
                    vp = V[i, p]
                    V[i, p] = cs * vp - sn * V[i, q]
                    V[i, q] = sn * vp + cs * V[i, q]
        if not rotated:
            break
    for j in range(c):
        acc = 0.0
        for i in range(m):
            acc += Y[j, i] * Y[j, i]
        sv[j] = math.sqrt(acc)
    for j in range(c):  # selection sort, decreasing, V's columns along
        best = j
        for i in range(j + 1, c):
            if sv[i] > sv[best]:
                best = i
        if best != j:
            sv[j], sv[best] = sv[best], sv[j]
            for i in range(c):
                V[i, j], V[i, best] = V[i, best], V[i, j]


@njit(cache=True)
def right_svd(X: F, V: F, sv: F) -> None:
    """:func:`jacobi_svd` of X (m x c), through its triangular factor when m > c.

    X = Q R (Householder) has the singular values and right singular vectors of R (c x c),
    so that the rotations work on c rows whatever m.
    """
    m, c = X.shape
    if m <= c:
        jacobi_svd(X, V, sv)
        return
    M = X.copy()
    for j in range(c):
        norm2 = 0.0
        for i in range(j, m):
            norm2 += M[i, j] * M[i, j]
        norm = math.sqrt(norm2)
        if norm == 0.0:
            continue
        alpha = -norm if M[j, j] >= 0 else norm
        v0 = M[j, j] - alpha
        vnorm2 = norm2 - M[j, j] * M[j, j] + v0 * v0
        if vnorm2 == 0.0:
            continue
        M[j, j] = v0  # v = M[j:, j] − α e_1, in place below the diagonal
        for col in range(j + 1, c):
            acc = 0.0
            for i in range(j, m):
                acc += M[i, j] * M[i, col]
            f = 2.0 * acc / vnorm2
            for i in range(j, m):
                M[i, col] -= f * M[i, j]
        M[j, j] = alpha
        for i in range(j + 1, m):
            M[i, j] = 0.0
    jacobi_svd(M[:c], V, sv)


@njit(cache=True)
def null_vector(D: F, n: F, V: F, col: F, bound: bool) -> float:
    """A unit n orthogonal to the r − 1 columns of D (r x (r − 1), overwritten), and a bound.

    Householder QR, D = Q R: the last column of Q is orthogonal to D's columns. With
    ``bound``, returns 1/‖R⁻¹‖_F, a lower bound on D's smallest singular value within
    √(r − 1) of it (0 when a column is dependent on the others to rounding); else 1 (0 when
    a reflector is undefined). V ((r − 1) x r) and col (r − 1) are workspace; R is left in
    D's upper triangle.
    """
    r = n.shape[0]
    k = r - 1
    for j in range(k):  # reflector j: unit vector V[j, j:]
        norm2 = 0.0
        for i in range(j, r):
            norm2 += D[i, j] * D[i, j]
        norm = math.sqrt(norm2)
        if norm == 0.0:
            return 0.0
        alpha = -norm if D[j, j] >= 0 else norm
        top = D[j, j] - alpha
        vn = math.sqrt(norm2 - D[j, j] * D[j, j] + top * top)
        if vn == 0.0:
            return 0.0
        V[j, j] = top / vn
        for i in range(j + 1, r):
            V[j, i] = D[i, j] / vn
        D[j, j] = alpha
        for c in range(j + 1, k):
            acc = 0.0
            for i in range(j, r):
                acc += V[j, i] * D[i, c]
            acc *= 2.0
            for i in range(j, r):
                D[i, c] -= acc * V[j, i]
    for a in range(r):  # n = Q e_r = H_0 ⋯ H_{k−1} e_r
        n[a] = 0.0
    n[r - 1] = 1.0
    for j in range(k - 1, -1, -1):
        acc = 0.0
        for i in range(j, r):
            acc += V[j, i] * n[i]
        acc *= 2.0
        for i in range(j, r):
            n[i] -= acc * V[j, i]
    if not bound:
        return 1.0
    inv2 = 0.0  # ‖R⁻¹‖_F², R = D[:k, :k] upper triangular, column by column
    for c in range(k):
        for i in range(k - 1, -1, -1):
            acc = 1.0 if i == c else 0.0
            for t in range(i + 1, c + 1):
                acc -= D[i, t] * col[t]
            col[i] = acc / D[i, i]
            inv2 += col[i] * col[i]
    if not math.isfinite(inv2) or inv2 == 0.0:
        return 0.0
    return 1.0 / math.sqrt(inv2)


@njit(cache=True)
def inverse(M: F) -> F:
    """M⁻¹ by Gauss–Jordan elimination with partial pivoting (M small and invertible)."""
    r = M.shape[0]
    A = M.copy()
    inv = np.zeros((r, r))
    for i in range(r):
        inv[i, i] = 1.0
    for j in range(r):
        p = j
        for i in range(j + 1, r):
            if abs(A[i, j]) > abs(A[p, j]):
                p = i
        if p != j:
            for c in range(r):
                A[j, c], A[p, c] = A[p, c], A[j, c]
                inv[j, c], inv[p, c] = inv[p, c], inv[j, c]
        pivot = A[j, j]
        for c in range(r):
            A[j, c] /= pivot
            inv[j, c] /= pivot
        for i in range(r):
            if i != j and A[i, j] != 0.0:
                f = A[i, j]
                for c in range(r):
                    A[i, c] -= f * A[j, c]
                    inv[i, c] -= f * inv[j, c]
    return inv


@njit(cache=True)
def det(M: F) -> float:
    """Det M by Gaussian elimination with partial pivoting (M small; overwritten)."""
    d = M.shape[0]
    det = 1.0
    for j in range(d):
        p = j
        for i in range(j + 1, d):
            if abs(M[i, j]) > abs(M[p, j]):
                p = i
        if M[p, j] == 0.0:
            return 0.0
        if p != j:
            det = -det
            for c in range(d):
                M[j, c], M[p, c] = M[p, c], M[j, c]
        det *= M[j, j]
        for i in range(j + 1, d):
            f = M[i, j] / M[j, j]
            for c in range(j, d):
                M[i, c] -= f * M[j, c]
    return det


@njit(cache=True)
def product(P: F, M: F) -> F:
    """P M for small matrices, by loops (no BLAS call to set up)."""
    rows, inner = P.shape
    cols = M.shape[1]
    out = np.zeros((rows, cols))
    for i in range(rows):
        for t in range(inner):
            p = P[i, t]
            for j in range(cols):
                out[i, j] += p * M[t, j]
    return out


@njit(cache=True)
def unit_rows_rank(R: F, r: int, rtol: float) -> int:
    """The rank of the unit rows of R (k x m, in a subspace of dimension r ≤ m).

    Singular values above rtol · σ_1 count (of the free-motion cone's rays: whether the
    cone has interior points, Proposition 6). Greedy (modified)
    Gram–Schmidt picks r rows of largest residual; if their r x r triangular factor T has
    1/‖T⁻¹‖_F (≤ σ_r, to the basis's loss of orthogonality, ~eps · cond ≤ 1e-7 where the
    test passes) above rtol · √k (≥ σ_1 = ‖R‖₂, unit rows) the rank is certainly r;
    otherwise the singular values (one-sided Jacobi) decide.
    """
    k, m = R.shape
    if k == 0:
        return 0
    if k < r:
        return rank(R, rtol)
    resid = R.copy()
    T = np.zeros((r, r))  # T[a, :a + 1]: row a's coefficients on the orthonormal rows
    basis = np.empty((r, m))
    for a in range(r):
        best = -1
        top = 0.0
        for j in range(k):
            acc = 0.0
            for b in range(m):
                acc += resid[j, b] * resid[j, b]
            if acc > top:
                top = acc
                best = j
        if best < 0:
            break
        norm = math.sqrt(top)
        for b in range(m):
            basis[a, b] = resid[best, b] / norm
        # the row is Σ_t T[a, t] basis[t]: its projections, and its residual's norm (not
        # its projection on basis[a], which rounding makes O(1) when the residual is)
        for t in range(a):
            acc = 0.0
            for b in range(m):
                acc += R[best, b] * basis[t, b]
            T[a, t] = acc
        T[a, a] = norm
        for j in range(k):
            acc = 0.0
            for b in range(m):
                acc += resid[j, b] * basis[a, b]
            for b in range(m):
                resid[j, b] -= acc * basis[a, b]
    inv2 = 0.0  # ‖T⁻¹‖_F² by forward substitution (T lower triangular)
    col = np.empty(r)
    for c in range(r):
        for i in range(r):
            acc = 1.0 if i == c else 0.0
            for t in range(i):
                acc -= T[i, t] * col[t]
            col[i] = acc / T[i, i] if T[i, i] != 0.0 else math.inf
            inv2 += col[i] * col[i]
    if math.isfinite(inv2) and 1.0 / math.sqrt(inv2) > rtol * math.sqrt(k):
        return r
    return rank(R, rtol)


@njit(cache=True)
def rank(R: F, rtol: float) -> int:
    """The number of singular values of R (k x m) above rtol · σ_1 (:func:`right_svd`)."""
    m = R.shape[1]
    V = np.empty((m, m))
    sv = np.empty(m)
    right_svd(R, V, sv)
    rank = 0
    for a in range(m):
        if sv[a] > rtol * sv[0]:
            rank += 1
    return rank
