"""Algorithm 1 as the paper states it: the free-motion cone's rays by enumeration.

For B (r x n, full row rank r: the constraints in coordinates of W⊥ = R(A)) every subset
of r − 1 constraints is intersected (a complete QR of each subset, batched), each
intersection vector w is kept if Bᵀw ≥ 0, negated if Bᵀw ≤ 0 and dropped otherwise, and of
the survivors the extreme ones are kept: w is an extreme ray iff the constraints active at
it have rank r − 1 (duplicates share their active set and are merged). C(n, r − 1)
intersections: the reference :func:`~prehensile.free_motion_cone` is checked against
(``method="enumeration"``), and its fallback.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..numerics.linalg import svd

#: Algorithm 1 refuses to enumerate more than this many (d−h−1)-subsets of contacts.
MAX_INTERSECTIONS = 5_000_000

# subsets per vectorised batch in Algorithm 1 (bounds memory to a few tens of MB)
_CHUNK = 16_384


def enumerated_rays(
    B: NDArray[np.float64], tol: float, threshold: float, max_intersections: int
) -> tuple[NDArray[np.float64], int]:
    """The unit extreme rays (rows) of {w : Bᵀw ≥ 0} and the number of intersections formed.

    Args:
        B: The constraints in W⊥ coordinates (r x n, full row rank r ≥ 1 to ``threshold``).
        tol: ``|bᵢᵀw| ≤ tol‖bᵢ‖`` (w unit) counts as active.
        threshold: Singular values at or below it count as zero: rank_rtol · σ_max(An),
            the threshold the rank of An was decided with (the caller's, once).
        max_intersections: Largest C(n, r − 1) accepted.

    Raises:
        InvalidInputError: if the enumeration would exceed ``max_intersections``.
    """
    r, n = B.shape
    k = r - 1  # constraints per intersection: d − h − 1
    if k == 0:
        # limit case h = d − 1: the candidates are the constraints themselves
        return _minimal(B, _sign_test(B, B.T.copy(), tol), tol, threshold), n
    count = math.comb(n, k)
    if count > max_intersections:
        raise InvalidInputError(
            f"Algorithm 1 would form C({n}, {k}) = {count} intersections, more than "
            f"max_intersections = {max_intersections}; raise the limit or use fewer contacts"
        )
    candidates = np.vstack([_sign_test(B, w, tol) for w in _intersections(B, k, threshold)])
    return _minimal(B, candidates, tol, threshold), count


def _subsets(n: int, k: int) -> Iterator[NDArray[np.intp]]:
    """All k-subsets of range(n) in batches (rows of indices)."""
    combos = itertools.combinations(range(n), k)
    while True:
        chunk = np.fromiter(
            itertools.chain.from_iterable(itertools.islice(combos, _CHUNK)), dtype=np.intp
        )
        if chunk.size == 0:
            return
        yield chunk.reshape(-1, k)


def _intersections(
    B: NDArray[np.float64], k: int, threshold: float
) -> Iterator[NDArray[np.float64]]:
    """Unit vectors spanning ∩ W_i over every k-subset of constraints (k = r − 1, in R^r).

    A complete QR of each subset's k x r block (as columns) gives the orthogonal
    complement of their span in its last column: the intersection when the k constraints
    are independent, one vector of it otherwise. Subsets with a small diagonal entry of R
    (possibly dependent: σ_min ≤ min|R_ii|) are redone by SVD, which gives the rank and the
    whole intersection, all of whose basis vectors the paper keeps.
    """
    scale = float(np.linalg.norm(B, 2))
    flag = np.sqrt(threshold * scale)  # generous: QR without pivoting only bounds σ_min
    for idx in _subsets(B.shape[1], k):
        Mt = np.transpose(B[:, idx], (1, 0, 2))  # (s, r, k): the subset's constraints
        q, rr = np.linalg.qr(Mt, mode="complete")
        diag = np.abs(np.diagonal(rr, axis1=1, axis2=2)).min(axis=1)
        suspect = diag <= flag
        yield q[~suspect, :, -1]
        if np.any(suspect):
            M = np.transpose(Mt[suspect], (0, 2, 1))  # (s', k, r)
            _, sv, vt = np.linalg.svd(M, full_matrices=True)
            rank = np.sum(sv > threshold, axis=1)
            # rows rank..r−1 of Vᵀ span the intersection
            keep = np.arange(vt.shape[1])[None, :] >= rank[:, None]
            yield vt[keep]


def _sign_test(B: NDArray[np.float64], W: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Algorithm 1's test on candidate rows W: keep if Bᵀw ≥ 0, negate if ≤ 0, else drop."""
    norms = np.linalg.norm(W, axis=1)
    W = W[norms > 0] / norms[norms > 0, None]
    S = W @ B  # (N, n): aᵢᵀw for every candidate
    slack = tol * np.linalg.norm(B, axis=0)[None, :]
    keep = np.all(S >= -slack, axis=1)
    flip = np.all(S <= slack, axis=1) & ~keep
    return np.vstack([W[keep], -W[flip]])


def _minimal(
    B: NDArray[np.float64], W: NDArray[np.float64], tol: float, threshold: float
) -> NDArray[np.float64]:
    """The extreme rays among the free unit rows W (the vertices of their convex hull).

    In the pointed cone {w : Bᵀw ≥ 0} (B of full row rank r), w is extreme iff the
    constraints active at w have rank r − 1 (at least r − 1 to the threshold: an active
    set of rank r is a wedge thinner than tol, as the double description keeps it); an
    extreme ray is fixed by its active set, so one candidate per active set is enough.
    """
    r = B.shape[0]
    if W.shape[0] == 0:
        return np.zeros((0, r))
    S = W @ B
    active = np.abs(S) <= tol * np.linalg.norm(B, axis=0)[None, :]
    _, first = np.unique(np.packbits(active, axis=1), axis=0, return_index=True)
    first = np.sort(first)
    W, active = W[first], active[first]
    if r == 1:
        extreme = np.ones(W.shape[0], dtype=bool)
    else:
        M = B.T[None, :, :] * active[:, :, None]  # (N, n, r): only the active constraints
        sv = np.linalg.svd(M, compute_uv=False)
        extreme = np.sum(sv > threshold, axis=1) >= r - 1
    W, active = W[extreme], active[extreme]
    # merge numerically equal rays whose active sets differ by a borderline constraint: within
    # tol of parallel with active sets that fix one ray together (rank r − 1), the rank
    # decision alone. Distinct rays come that close in thin wedges (An of rank r by a small
    # margin) and where moment rows are scaled down (origins beyond 1/MOMENT_FLOOR sizes).
    gram = W @ W.T
    unique = np.ones(W.shape[0], dtype=bool)
    for i in range(W.shape[0]):
        if not unique[i]:
            continue
        for j in np.flatnonzero(gram[i, i + 1 :] > 1.0 - tol) + i + 1:
            union = active[i] | active[j]
            if _rank(B[:, union], threshold) < r:
                unique[j] = False
    return W[unique]


def _rank(M: NDArray[np.float64], threshold: float) -> int:
    """The number of singular values of M above ``threshold`` (an absolute one)."""
    return int(np.count_nonzero(svd(M, False)[1] > threshold)) if M.size else 0
