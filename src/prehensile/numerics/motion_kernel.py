"""The free-motion cone {u : Aᵀu ≥ 0} by the double description method, compiled with numba.

:func:`cone` takes A normalised (d x n), decides its rank r once (:func:`frame`: the
orthogonal complement W⊥ = R(An) of the lineality N(Anᵀ), and the constraints in its
coordinates), finds the extreme rays of the pointed part there (:func:`rays`) and decides
their rank (:func:`~prehensile.numerics.dense_kernel.unit_rows_rank`: whether the cone has
interior points); ``check()`` repeats the same calls. The rays are built by the double
description method (Motzkin et al., 1953; Fukuda and Prodon, *Double description method
revisited*, 1996, the method of cddlib): starting from the r rays of the simplicial cone of
r independent constraints, the constraints are added one at a time; each splits the current
rays into those it keeps (aᵀw ≥ 0), those it makes active (aᵀw = 0) and those it cuts off,
and every pair of a kept and a cut-off ray that are *adjacent* gives a new ray on the
constraint's hyperplane, (aᵀp) q − (aᵀq) p. Adjacency is decided combinatorially and
exactly: two extreme rays are adjacent iff no third ray is active at every constraint both
are active at (the algebraic test needs their common active set to have rank r − 2, which
the count of its constraints screens first).

Every decision that the rounding of floating point could flip is taken with the tolerances
of :func:`prehensile.free_motion_cone`: a constraint is active at a unit ray w when
``|bᵢᵀw| ≤ tol‖bᵢ‖``, ranks count singular values above :func:`frame`'s ``threshold``
(rank_rtol · σ_max(An), the threshold of the rank of An itself). At the end each ray is
checked and made exact to rounding: the constraints active at it must have rank r − 1 (an
extreme ray), and the ray is replaced by the null vector of those constraints, from their
singular value decomposition; two rays that are one (their active sets together still of
rank r − 1) are merged. Singular values come from one-sided Jacobi rotations
(:func:`~prehensile.numerics.dense_kernel.jacobi_svd`), accurate for the small singular
values the rank decisions read.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .dense_kernel import inverse, null_vector, product, right_svd, unit_rows_rank

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: Bits of an active-set word (int64, the sign bit never used).
BITS = 62


@njit(cache=True)
def _count(word: int) -> int:
    """The number of set bits."""
    c = 0
    while word:
        word &= word - 1
        c += 1
    return c


@njit(cache=True)
def _null_vector(
    B: F, mask: Ints, r: int, threshold: float, w: F, D: F, vs: F, col: F, q: F
) -> bool:
    """If the constraints in ``mask`` have rank r − 1, their null vector into w (sign of w).

    r − 1 constraints, the generic case, are decided by the Householder QR of
    :func:`~prehensile.numerics.dense_kernel.null_vector` where its bound on σ_min is
    conclusive (above the threshold); otherwise (more constraints, or a rank near the
    threshold) by the singular values of X (the columns of B in the mask, as rows): the
    last right singular vector spans {v : B_Zᵀ v = 0} when exactly r − 1 singular values
    exceed ``threshold``. D (r x (r − 1)), vs (r x r), col and q (r) are workspace.
    """
    n = B.shape[1]
    size = 0
    for i in range(n):
        if (mask[i // BITS] >> (i % BITS)) & 1:
            size += 1
    if size < r - 1:
        return False
    if size == r - 1:
        # r − 1 constraints: their normal, if their rank is r − 1 for sure
        col_index = 0
        for i in range(n):
            if (mask[i // BITS] >> (i % BITS)) & 1:
                for a in range(r):
                    D[a, col_index] = B[a, i]
                col_index += 1
        if null_vector(D, q, vs, col, True) > threshold:
            _align(q, w)
            return True
    V = np.empty((r, r))
    if _face_svd(B, mask, size, threshold, V) != r - 1:
        return False
    q[:] = V[:, r - 1]
    _align(q, w)
    return True


@njit(cache=True)
def _face_svd(B: F, mask: Ints, size: int, threshold: float, V: F) -> int:
    """The rank of the ``size`` constraints in ``mask`` against threshold.

    V ← their right singular vectors (of X = B_Zᵀ, by :func:`right_svd`).
    """
    r, n = B.shape
    X = np.empty((size, r))
    row = 0
    for i in range(n):
        if (mask[i // BITS] >> (i % BITS)) & 1:
            for a in range(r):
                X[row, a] = B[a, i]
            row += 1
    sv = np.empty(r)
    right_svd(X, V, sv)
    rank = 0
    for a in range(r):
        if sv[a] > threshold:
            rank += 1
    return rank


@njit(cache=True)
def _align(q: F, w: F) -> None:
    """W ← ±q, the sign that keeps w's side."""
    dot = 0.0
    for a in range(q.shape[0]):
        dot += q[a] * w[a]
    sign = 1.0 if dot >= 0 else -1.0
    for a in range(q.shape[0]):
        w[a] = sign * q[a]


@njit(cache=True)
def _active(B: F, norms: F, w: F, tol: float, mask: Ints) -> float:
    """The constraints active at the unit w into ``mask``; returns min aᵢᵀw / ‖aᵢ‖."""
    r, n = B.shape
    mask[:] = 0
    worst = math.inf
    for i in range(n):
        acc = 0.0
        for a in range(r):
            acc += B[a, i] * w[a]
        if abs(acc) <= tol * norms[i]:
            mask[i // BITS] |= 1 << (i % BITS)
        elif norms[i] > 0:
            worst = min(worst, acc / norms[i])
    return worst


@njit(cache=True)
def _double_description(B: F, norms: F, tol: float, threshold: float) -> tuple[F, Ints, int, bool]:
    """The extreme rays (rows, unit) of {w : Bᵀw ≥ 0}, B (r x n) of full row rank r ≥ 2.

    Returns the rays, their active sets, the number of rays formed and whether the initial
    r independent constraints were found.
    """
    r, n = B.shape
    words = (n + BITS - 1) // BITS
    # r independent constraints, greedily: the column of largest residual norm each time
    basis = np.empty(r, np.int64)
    resid = B.copy()
    for a in range(r):
        best = -1
        top = threshold
        for i in range(n):
            acc = 0.0
            for b in range(r):
                acc += resid[b, i] * resid[b, i]
            if math.sqrt(acc) > top:
                top = math.sqrt(acc)
                best = i
        if best < 0:
            return np.zeros((0, r)), np.zeros((0, words), np.int64), 0, False
        basis[a] = best
        unit = resid[:, best] / top
        for i in range(n):
            acc = 0.0
            for b in range(r):
                acc += unit[b] * resid[b, i]
            for b in range(r):
                resid[b, i] -= acc * unit[b]
    # the simplicial cone {w : B_Iᵀw ≥ 0}: its rays solve B_Iᵀ W = I, one per column
    BI = np.empty((r, r))
    for a in range(r):
        for b in range(r):
            BI[a, b] = B[b, basis[a]]  # row a: constraint basis[a]
    inv = inverse(BI)  # column j: the ray active at every basis constraint but j
    cap = 64
    rays = np.empty((cap, r))
    act = np.zeros((cap, words), np.int64)
    for j in range(r):
        norm = 0.0
        for b in range(r):
            norm += inv[b, j] * inv[b, j]
        norm = math.sqrt(norm)
        for b in range(r):
            rays[j, b] = inv[b, j] / norm
        for a in range(r):
            if a != j:
                i = basis[a]
                act[j, i // BITS] |= 1 << (i % BITS)
    N = r
    formed = r
    done = np.zeros(n, np.bool_)
    for a in range(r):
        done[basis[a]] = True
    slack = np.empty(cap)
    Z = np.empty(words, np.int64)
    for c in range(n):
        if done[c]:
            continue
        if slack.shape[0] < N:
            slack = np.empty(rays.shape[0])
        limit = tol * norms[c]
        negative = 0
        for j in range(N):
            acc = 0.0
            for b in range(r):
                acc += B[b, c] * rays[j, b]
            slack[j] = acc
            if acc < -limit:
                negative += 1
            elif acc <= limit:
                act[j, c // BITS] |= 1 << (c % BITS)
        if negative == 0:
            continue
        # new rays from adjacent (kept, cut-off) pairs, appended after the current N
        new = N
        for p in range(N):
            if slack[p] <= limit:
                continue
            for q in range(N):
                if slack[q] >= -limit:
                    continue
                common = 0
                for wd in range(words):
                    Z[wd] = act[p, wd] & act[q, wd]
                    common += _count(Z[wd])
                if common < r - 2:
                    continue
                adjacent = True
                for t in range(N):
                    if t == p or t == q:
                        continue
                    inside = True
                    for wd in range(words):
                        if (act[t, wd] & Z[wd]) != Z[wd]:
                            inside = False
                            break
                    if inside:
                        adjacent = False
                        break
                if not adjacent:
                    continue
                if new == rays.shape[0]:
                    grown = np.empty((2 * new, r))
                    grown[:new] = rays[:new]
                    rays = grown
                    grown_act = np.zeros((2 * new, words), np.int64)
                    grown_act[:new] = act[:new]
                    act = grown_act
                norm = 0.0
                for b in range(r):
                    v = slack[p] * rays[q, b] - slack[q] * rays[p, b]
                    rays[new, b] = v
                    norm += v * v
                norm = math.sqrt(norm)
                for b in range(r):
                    rays[new, b] /= norm
                for wd in range(words):
                    act[new, wd] = Z[wd]
                act[new, c // BITS] |= 1 << (c % BITS)
                new += 1
                formed += 1
        # keep the rays that satisfy the constraint, then the new ones
        kept = 0
        for j in range(new):
            if j < N and slack[j] < -limit:
                continue
            if kept != j:
                rays[kept] = rays[j]
                act[kept] = act[j]
            kept += 1
        N = kept
    return rays[:N].copy(), act[:N].copy(), formed, True


@njit(cache=True)
def _before(K: F, a: int, b: int) -> bool:
    """Whether column a of K comes strictly before column b, lexicographically by rows."""
    for i in range(K.shape[0]):
        if K[i, a] != K[i, b]:
            return K[i, a] < K[i, b]
    return False


@njit(cache=True)
def user_rays(Wn: F, rays_n: F) -> F:
    """Rays of An's pointed cone (no lineality) as those of A's: u = Wnᵀu', unit, sorted.

    A ray maps to a ray with the same active constraints; the columns are sorted as
    ``linalg.sorted_unit_columns`` sorts them (lexicographically on their entries rounded
    to 9 decimals; ties keep their order), so both paths give the same order.
    """
    d = Wn.shape[0]
    k = rays_n.shape[1]
    R = Wn.T @ rays_n  # BLAS, as numpy's Wnᵀ rays: check() recomputes it there, bit for bit
    for j in range(k):
        norm = 0.0
        for a in range(d):
            norm += R[a, j] * R[a, j]
        norm = math.sqrt(norm)
        for a in range(d):
            R[a, j] /= norm
    keys = np.empty((d, k))
    for j in range(k):  # numpy.round(R, 9): the same multiply, round-half-even and divide
        for a in range(d):
            keys[a, j] = np.rint(R[a, j] * 1e9) / 1e9
    order = np.arange(k)
    for j in range(1, k):  # insertion sort: stable, like lexsort
        t = j
        while t > 0 and _before(keys, order[t], order[t - 1]):
            order[t], order[t - 1] = order[t - 1], order[t]
            t -= 1
    out = np.empty((d, k))
    for j in range(k):
        for a in range(d):
            out[a, j] = R[a, order[j]]
    return out


@njit(cache=True)
def frame(An: F, rank_rtol: float) -> tuple[F, F, int, F, F, float]:
    """The one rank decision of the cone on A normalised (d x n, not all zero).

    The left singular vectors U and singular values σ of An (the right ones of Anᵀ, by
    one-sided Jacobi rotations); the rank r counts the σ above rank_rtol · σ_1. Returns
    (U, σ, r, B = QᵀAn the constraints in coordinates of W⊥ = R(An) with Q = U[:, :r],
    ‖bᵢ‖, the threshold rank_rtol · σ_1 every other rank of the cone is decided against).
    Deterministic: the construction and ``check()`` call it on the same An and get the
    same decision, bit for bit.
    """
    d, n = An.shape
    U = np.empty((d, d))
    sv = np.empty(d)
    right_svd(np.ascontiguousarray(An.T), U, sv)  # Anᵀ's right singular vectors: An's left
    threshold = rank_rtol * sv[0]
    r = 0
    for a in range(d):
        if sv[a] > threshold:
            r += 1
    B = product(np.ascontiguousarray(U[:, :r].T), An)
    norms = np.empty(n)
    for i in range(n):
        acc = 0.0
        for a in range(r):
            acc += B[a, i] * B[a, i]
        norms[i] = math.sqrt(acc)
    return U, sv, r, B, norms, threshold


@njit(cache=True)
def face_rank(B: F, columns: NDArray[np.bool_], threshold: float) -> int:
    """The rank of the constraints B[:, columns] (r x n, W⊥ coordinates) against threshold."""
    r, n = B.shape
    mask = np.zeros((n + BITS - 1) // BITS, np.int64)
    size = 0
    for i in range(n):
        if columns[i]:
            mask[i // BITS] |= 1 << (i % BITS)
            size += 1
    return _face_svd(B, mask, size, threshold, np.empty((r, r))) if size else 0


@njit(cache=True)
def cone(An: F, tol: float, rank_rtol: float) -> tuple[int, F, int, int, bool]:
    """The free-motion cone of A normalised (d x n, not all zero), in one call.

    :func:`frame` decides the rank r of An, :func:`rays` finds the extreme rays in W⊥
    coordinates, mapped back to An's frame (unit, orthogonal to N(Anᵀ)), and
    :func:`~prehensile.numerics.dense_kernel.unit_rows_rank` decides their rank: the calls
    ``FreeMotionCone.check()`` repeats.

    Returns:
        (the rank r of An, the rays (d x k), the number of rays formed, their rank, whether
        the double description went through).
    """
    U, _, r, B, norms, threshold = frame(An, rank_rtol)
    rays_w, formed, ok = rays(B, norms, tol, threshold)
    rays_n = product(np.ascontiguousarray(U[:, :r]), np.ascontiguousarray(rays_w.T))
    k = unit_rows_rank(np.ascontiguousarray(rays_n.T), r, rank_rtol) if rays_w.shape[0] else 0
    return r, rays_n, formed, k, ok


@njit(cache=True)
def rays(B: F, norms: F, tol: float, threshold: float) -> tuple[F, int, bool]:
    """The extreme rays of {w : Bᵀw ≥ 0}, B the constraints in coordinates of W⊥ = R(An).

    The rank of An, its lineality N(Anᵀ) and B = QᵀAn (Q an orthonormal basis of W⊥) are
    decided once, by :func:`frame` (which ``FreeMotionCone.check()`` calls too); every
    rank here counts singular values above that decision's ``threshold`` =
    rank_rtol · σ_max(An).

    Args:
        B: The constraints in W⊥ coordinates (r x n, r ≥ 1 the decided rank of An).
        norms: ‖bᵢ‖.
        tol: ``|bᵢᵀw| ≤ tol‖bᵢ‖`` (w unit) counts as active.
        threshold: Singular values at or below it count as zero.

    Returns:
        (the unit extreme rays as rows (k x r), the number of rays formed, whether the
        double description went through).
    """
    r, n = B.shape
    words = (n + BITS - 1) // BITS
    if r == 1:
        # the limit case h = d − 1: in one dimension the candidates are ±1 (the constraints)
        up = True
        down = True
        for i in range(n):
            up = up and B[0, i] >= -tol * norms[i]
            down = down and B[0, i] <= tol * norms[i]
        k = 1 if (up or down) else 0
        rays = np.empty((k, 1))
        if k:
            rays[0, 0] = 1.0 if up else -1.0
        return rays, n, True
    W, act, formed, ok = _double_description(B, norms, tol, threshold)
    if not ok:
        return np.zeros((0, r)), formed, False
    # each ray checked: free, extreme (active rank r − 1), made exact by its null vector
    N = W.shape[0]
    keep = np.zeros(N, np.bool_)
    single = np.zeros(N, np.bool_)  # whether the ray's own active set has rank r − 1
    mask = np.empty(words, np.int64)
    w = np.empty(r)
    M = np.empty((r, r - 1))
    vs = np.empty((r, r))
    col = np.empty(r)
    q = np.empty(r)
    for j in range(N):
        w[:] = W[j]
        # the double description's active set (exact but for the sign decisions), then
        # the active set of the exact ray decides
        if not _null_vector(B, act[j], r, threshold, w, M, vs, col, q):
            continue
        if _active(B, norms, w, tol, mask) < -tol:
            continue
        grown = False
        for wd in range(words):
            grown = grown or mask[wd] != act[j, wd]
        single[j] = not grown or _null_vector(B, mask, r, threshold, w.copy(), M, vs, col, q)
        W[j] = w
        act[j] = mask
        keep[j] = True
    # two rays within tol of parallel are one exactly when their active sets fix one ray
    # together (rank r − 1): the rank decision alone, no test on the angle, so that two
    # distinct rays of a thin wedge (An of rank r by a margin of rounding) stay two
    union = np.empty(words, np.int64)
    for i in range(N):
        if not keep[i]:
            continue
        for j in range(i + 1, N):
            if not keep[j]:
                continue
            dot = 0.0
            for a in range(r):
                dot += W[i, a] * W[j, a]
            if dot > 1.0 - tol:
                in_i = True  # union = act[i]: its rank is known
                in_j = True
                for wd in range(words):
                    union[wd] = act[i, wd] | act[j, wd]
                    in_i = in_i and union[wd] == act[i, wd]
                    in_j = in_j and union[wd] == act[j, wd]
                if in_i or in_j:
                    same = single[i] if in_i else single[j]
                else:
                    same = _null_vector(B, union, r, threshold, w.copy(), M, vs, col, q)
                if same:
                    keep[j] = False
    k = 0
    for j in range(N):
        if keep[j]:
            k += 1
    rays_w = np.empty((k, r))
    k = 0
    for j in range(N):
        if keep[j]:
            rays_w[k] = W[j]
            k += 1
    return rays_w, formed, True
