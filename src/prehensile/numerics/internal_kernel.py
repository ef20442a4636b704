"""Grasp stiffness K = C⁻¹ and the internal forces of Eq. (10), compiled with numba.

The fast path of :mod:`prehensile.model.internal_forces` and of the stiffness inverse:
for the usual grasp (G of full row rank, joints that reach every internal force) K, N(G)
and E = N(G) cost a few hundred floating-point operations, far less than the per-call
overhead of the numpy and LAPACK calls they would otherwise take. Each shortcut is taken
only under a certificate; when one does not hold the kernel says so and the caller takes the
SVD path of :mod:`prehensile.model.internal_forces`, so every rank decision stays the SVD's.

* K: a Cholesky factor C = L Lᵀ, then K = L⁻ᵀ L⁻¹ (exactly symmetric).
* Full row rank of A (k x n), singular values above ``threshold``: A Aᵀ − μ I has a Cholesky
  factor, μ = max(``screen`` · scale², 4 threshold²) (the semantics and error argument of
  :data:`prehensile.numerics.linalg.FULL_RANK_SCREEN`).
* N(G): the last m − d columns of Q in a Householder QR Gᵀ = Q R, Q = H_1 ⋯ H_d.
* E: N with each column signed so that its largest-magnitude entry is positive.

Entry points: :func:`run` (G normalised, then K, N, E from G, J and C: one call for the
certified part of Eq. 10, writing into arrays the caller allocates and checking their
shapes first; :mod:`prehensile.numerics.grasp_kernel` completes it where a certificate does
not hold); :func:`nullspace` and :func:`full_row_rank` on their own; :func:`grasp_matrix`
(G of any contact models, about any origin); :func:`normalise_wrenches`, the origin- and
unit-free frame in which every rank of a wrench matrix is decided
(:func:`prehensile.numerics.linalg.normalised_wrenches`); :func:`within`, a bounds check of
a configuration in one pass.

Tolerances arrive as arguments so that their names and defaults stay in
:mod:`prehensile.numerics.linalg`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation

announce_compilation()

F = NDArray[np.float64]


@njit(cache=True)
def _shifted_cholesky(M: F, mu: float) -> bool:
    """True iff M − μ I (symmetric, upper triangle read) = RᵀR has a Cholesky factor R.

    R overwrites M's upper triangle. Right-looking, row by row: each step updates the trailing
    rows with a contiguous row of R (independent updates, no long chains of dependent sums).
    A non-positive (or NaN) pivot stops with False.
    """
    n = M.shape[0]
    for j in range(n):
        s = M[j, j] - mu  # the shift, applied once to each pivot when it is reached
        if not s > 0.0:
            return False
        pivot = math.sqrt(s)
        M[j, j] = pivot
        inv = 1.0 / pivot
        for c in range(j + 1, n):
            M[j, c] *= inv
        for i in range(j + 1, n):
            f = M[j, i]
            for c in range(i, n):
                M[i, c] -= f * M[j, c]
    return True


@njit(cache=True)
def _spd_inverse(C: F, K: F) -> bool:
    """K = C⁻¹ for a symmetric positive-definite C by its Cholesky factor; False if none."""
    m = C.shape[0]
    R = C.copy()
    if not _shifted_cholesky(R, 0.0):
        return False
    # W = R⁻ᵀ (lower triangular): Rᵀ W = I by forward substitution, row by row.
    W = np.zeros((m, m))
    for i in range(m):
        W[i, i] = 1.0
        for k in range(i):
            f = R[k, i]
            for c in range(k + 1):
                W[i, c] -= f * W[k, c]
        inv = 1.0 / R[i, i]
        for c in range(i + 1):
            W[i, c] *= inv
    # K = R⁻¹R⁻ᵀ = WᵀW, a sum of outer products of W's rows (upper triangle, then mirrored).
    K[:, :] = 0.0
    for k in range(m):
        for i in range(k + 1):
            f = W[k, i]
            for j in range(i, k + 1):
                K[i, j] += f * W[k, j]
    for i in range(m):
        for j in range(i):
            K[i, j] = K[j, i]
    return True


@njit(cache=True)
def _norm_f(A: F) -> float:
    """Frobenius norm (one running sum per column)."""
    rows, cols = A.shape
    acc = np.zeros(cols)
    for i in range(rows):
        for j in range(cols):
            acc[j] += A[i, j] * A[i, j]
    return math.sqrt(acc.sum())


@njit(cache=True)
def _certified(AT: F, threshold: float, scale: float, screen: float) -> bool:
    """:func:`full_row_rank` of A given as its transpose AT (n x k, C-contiguous)."""
    n, k = AT.shape
    if k > n:
        return False
    if k == 0:
        return True  # no singular values
    mu = max(screen * scale * scale, 4.0 * threshold * threshold)
    # A Aᵀ = ATᵀ AT as a sum of outer products of AT's rows (upper triangle).
    M = np.zeros((k, k))
    for c in range(n):
        for i in range(k):
            f = AT[c, i]
            for j in range(i, k):
                M[i, j] += f * AT[c, j]
    return _shifted_cholesky(M, mu)


@njit(cache=True)
def full_row_rank(A: F, threshold: float, scale: float, screen: float) -> bool:
    """True only if every singular value of A (k x n) is above threshold; proven by Cholesky.

    The certificate of :func:`nullspace` and :func:`run`: if A Aᵀ − μ I, with
    μ = max(screen · scale², 4 threshold²), has a Cholesky factor then σ_min(A) > threshold
    (rounding errors of a few k·ε·scale² are far below μ). False means "not proven".

    Args:
        A: k x n matrix.
        threshold: Singular values must exceed this.
        scale: An upper bound on ‖A‖_F.
        screen: The relative shift (FULL_RANK_SCREEN).
    """
    return _certified(np.ascontiguousarray(A.T), threshold, scale, screen)


@njit(cache=True)
def _householder_complement(A: F) -> F:
    """Orthonormal basis of N(G) from A = Gᵀ (m x d, d < m, full column rank; overwritten).

    Gᵀ = Q R with Q = H_1 ⋯ H_d, H_k = I − β_k v_k v_kᵀ (v_k stored in A[k:, k]): the last
    m − d columns of Q, Q [0; I]. Reflectors are applied row by row (contiguous updates).
    """
    m, d = A.shape
    beta = np.zeros(d)
    s = np.zeros(d)
    for k in range(d):
        norm2 = 0.0
        for i in range(k, m):
            norm2 += A[i, k] * A[i, k]
        x0 = A[k, k]
        alpha = -math.sqrt(norm2) if x0 >= 0 else math.sqrt(norm2)  # away from cancellation
        A[k, k] = x0 - alpha
        vv = norm2 - x0 * x0 + A[k, k] * A[k, k]  # ‖v‖² with v = x − α e_1
        b = 2.0 / vv if vv > 0.0 else 0.0
        beta[k] = b
        for j in range(k + 1, d):
            s[j] = 0.0
        for i in range(k, m):
            v = A[i, k]
            for j in range(k + 1, d):
                s[j] += v * A[i, j]
        for i in range(k, m):
            f = b * A[i, k]
            for j in range(k + 1, d):
                A[i, j] -= f * s[j]
    h = m - d
    N = np.zeros((m, h))
    for j in range(h):
        N[d + j, j] = 1.0
    t = np.zeros(h)
    for k in range(d - 1, -1, -1):
        t[:] = 0.0
        for i in range(k, m):
            v = A[i, k]
            for j in range(h):
                t[j] += v * N[i, j]
        for i in range(k, m):
            f = beta[k] * A[i, k]
            for j in range(h):
                N[i, j] -= f * t[j]
    return N


@njit(cache=True)
def nullspace(G: F, rtol: float, screen: float, scale: float, tiny: float) -> tuple[F, bool]:
    """N(G) (m x (m − d)) and True when G (d x m, d < m) is certified of full row rank.

    The certificate is against the SVD's threshold rtol · σ_max ≤ rtol · max(‖G‖_F, scale),
    so a proof against it is one against the SVD's. Not certified: an m x 0 array and False.

    Args:
        G: d x m matrix.
        rtol: Relative singular-value threshold (RANK_RTOL).
        screen: The certificate's relative shift (FULL_RANK_SCREEN).
        scale: A reference size the threshold is relative to, if larger than ‖G‖_F (or 0).
        tiny: The smallest positive float (a floor for the scale).
    """
    d, m = G.shape
    if d >= m:
        return np.zeros((m, 0)), False
    bound = max(_norm_f(G), scale, tiny)
    A = np.ascontiguousarray(G.T)
    if not _certified(A, rtol * bound, bound, screen):
        return np.zeros((m, 0)), False
    return _householder_complement(A), True


@njit(cache=True)
def run(
    G: F,
    J: F,
    C: F,
    rtol: float,
    screen: float,
    tiny: float,
    ridge: float,
    floor: float,
    length: float,
    K: F,
    N: F,
) -> int:
    """K = C⁻¹, N(G) and E of Eq. (10) into the given arrays, with flags saying which hold.

    G is normalised first (:func:`normalise_wrenches` with ``ridge``, ``floor`` and
    ``length``, into scratch), and N(G) is certified and computed on G normalised: the same
    null space, a rank free of origin and unit. One call does it all.

    Args:
        G: d x m grasp matrix, finite.
        J: m x q hand Jacobian (q may be 0).
        C: m x m compliance K⁻¹, or a 0 x 0 array when K is not wanted.
        rtol: Relative singular-value threshold (RANK_RTOL).
        screen: The certificates' relative shift (FULL_RANK_SCREEN).
        tiny: The smallest positive float (a floor for scales).
        ridge: :func:`normalise_wrenches`'s relative ridge (CENTRE_RIDGE).
        floor: :func:`normalise_wrenches`'s moment floor (MOMENT_FLOOR).
        length: :func:`normalise_wrenches`'s least length (LENGTH_FLOOR).
        K: Output, C's shape: K = C⁻¹ when C has a Cholesky factor.
        N: Output, m x (m − d): when G is certified of full row rank, an orthonormal basis
            of N(G); when NᵀJ is certified too, its columns signed so that N is E.

    Returns:
        The flags k_ok + 2 g_ok + 4 e_ok: C had a Cholesky factor; G (normalised) is
        certified of full row rank; NᵀJ also is, against rtol · ‖J‖_F (F_hc = N(G), E = N).
        With q = 0, e_ok only when N(G) = 0.
    """
    d, m = G.shape
    if J.shape[0] != m or (C.shape[0] and C.shape != (m, m)) or K.shape != C.shape:
        raise ValueError("run: J must have m rows, C and K be m x m or 0 x 0 (m: G's columns)")
    if N.shape != (m, max(m - d, 0)):
        raise ValueError("run: N must be m x (m - d)")
    k_ok = C.shape[0] > 0 and _spd_inverse(C, K)
    Gn = np.empty((d, m))
    _normalise(G, ridge, floor, length, Gn, np.empty((d, d)))
    basis, g_ok = nullspace(Gn, rtol, screen, 0.0, tiny)
    if not g_ok:
        return int(k_ok)
    N[:, :] = basis
    h0 = N.shape[1]
    q = J.shape[1]
    # Internal-force directions the joints reach, NᵀJ, ranked against J's own size.
    # Held transposed, JᵀN (q x h0), a sum over the rows of J and N.
    AT = np.zeros((q, h0))
    for k in range(m):
        for j in range(q):
            f = J[k, j]
            for i in range(h0):
                AT[j, i] += f * N[k, i]
    scale = max(_norm_f(J), tiny)
    if not _certified(AT, rtol * scale, scale, screen):
        return int(k_ok) + 2
    # Every internal force is controllable: F_hc = N(G), whatever K is (Eq. 10); E = N.
    for j in range(h0):
        best = 0
        for i in range(m):
            if abs(N[i, j]) > abs(N[best, j]):
                best = i
        if N[best, j] < 0.0:
            for i in range(m):
                N[i, j] = -N[i, j]
    return int(k_ok) + 6


@njit(cache=True)
def within(z: F, lo: F, hi: F) -> bool:
    """True iff lo[i] ≤ z[i] ≤ hi[i] for every i (NaN is outside); shapes must agree."""
    n = z.shape[0]
    if lo.shape[0] != n or hi.shape[0] != n:
        raise ValueError("within: z, lo and hi must have one length")
    for i in range(n):
        if not (lo[i] <= z[i] <= hi[i]):
            return False
    return True


@njit(cache=True)
def _point_block(G: F, row: int, x: float, y: float, z: float) -> None:
    """G's column block [I; S(c)] of a point contact at c = (x, y, z), at column ``row``."""
    for r in range(3):
        G[r, row + r] = 1.0
    # S(c) = [[0, −z, y], [z, 0, −x], [−y, x, 0]]
    G[3, row + 1] = -z
    G[3, row + 2] = y
    G[4, row] = z
    G[4, row + 2] = -x
    G[5, row] = -y
    G[5, row + 1] = x


#: Contact model codes of :func:`grasp_matrix` (a point contact with friction, frictionless,
#: soft finger).
POINT, FRICTIONLESS, SOFT_FINGER = 0, 1, 2


@njit(cache=True)
def grasp_matrix(r: F, nrm: F, codes: NDArray[np.int64], o: F) -> F:
    """G of Eq. (7) of n contacts of any model, moments about o: d x m, new.

    Column blocks, with c = r_i − o: a point contact with friction [I; S(c)]; a
    frictionless one (n; c × n); a soft finger [I 0; S(c) n]. In the plane (k = 2, d = 3:
    fx, fy, mz) [I; (−c_y, c_x)] and (n; c_x n_y − c_y n_x).

    Args:
        r: n x k contact points (k = 3, or 2 in the plane).
        nrm: n x k unit normals.
        codes: n model codes (:data:`POINT`, :data:`FRICTIONLESS`, :data:`SOFT_FINGER`;
            soft fingers only in 3-D).
        o: The reference point (k coordinates).
    """
    n, k = r.shape
    if (k != 3 and k != 2) or nrm.shape != (n, k) or codes.shape[0] != n or o.shape[0] != k:
        raise ValueError("grasp_matrix: r and nrm must be n x 3 (or n x 2), codes n, o k")
    m = 0
    for i in range(n):
        code = codes[i]
        if code == FRICTIONLESS:
            m += 1
        elif code == SOFT_FINGER and k == 3:
            m += 4
        elif code == POINT:
            m += k
        else:
            raise ValueError("grasp_matrix: unknown contact model code (or a planar soft finger)")
    G = np.zeros((6 if k == 3 else 3, m))
    col = 0
    for i in range(n):
        x = r[i, 0] - o[0]
        y = r[i, 1] - o[1]
        a = nrm[i, 0]
        b = nrm[i, 1]
        if k == 3:
            z = r[i, 2] - o[2]
            c = nrm[i, 2]
            if codes[i] == FRICTIONLESS:
                G[0, col] = a
                G[1, col] = b
                G[2, col] = c
                G[3, col] = y * c - z * b
                G[4, col] = z * a - x * c
                G[5, col] = x * b - y * a
                col += 1
            else:
                _point_block(G, col, x, y, z)
                if codes[i] == SOFT_FINGER:
                    G[3, col + 3] = a
                    G[4, col + 3] = b
                    G[5, col + 3] = c
                    col += 4
                else:
                    col += 3
        elif codes[i] == FRICTIONLESS:
            G[0, col] = a
            G[1, col] = b
            G[2, col] = x * b - y * a
            col += 1
        else:
            G[0, col] = 1.0
            G[1, col + 1] = 1.0
            G[2, col] = -y
            G[2, col + 1] = x
            col += 2
    return G


@njit(cache=True)
def normalise_wrenches(M: F, ridge: float, floor: float, length: float, Mn: F, W: F) -> None:
    """Mn = W M / c: the wrench matrix M (d x n, d = 6 or 3) in a frame free of origin and unit.

    (Any other d: Mn = M / c and W = I.)

    c = max |M|. Moments are taken about the point p that minimises their Frobenius norm
    (a 3 x 3, or 2 x 2, least-squares problem: the contacts' centroid for point contacts with
    friction), then the force rows are divided by their Frobenius norm a and the moment rows
    by theirs, b = max(‖M_p‖, ``floor`` · ‖M_o‖, ``length`` · a) (M_o the moments about the
    given origin): cancellation beyond that factor is round-off, and a grasp shorter than
    ``length`` (a single point) has moments of its own size, not round-off blown up.
    W = [I/a 0; C/b I/b] with C M_f the change of moments (C = −S(p), or (p_y, −p_x) in the
    plane) is invertible, so N(Mn) = N(M).
    ``ridge`` · a² on the normal matrix's diagonal keeps p finite when every force is
    parallel (one refinement step against the matrix without it removes its bias). A zero M
    gives Mn = 0 and W = I.

    Args:
        M: d x n matrix, rows (force; moment), finite.
        ridge: Relative regularisation of the least-squares point.
        floor: The least size of the moments about p, relative to those about the origin.
        length: The least characteristic length b / a.
        Mn: d x n output.
        W: d x d output.
    """
    d, n = M.shape
    if Mn.shape != (d, n) or W.shape != (d, d):
        raise ValueError("normalise_wrenches: Mn must be shaped like M (d x n), W d x d")
    _normalise(M, ridge, floor, length, Mn, W)


@njit(cache=True)
def _normalise(M: F, ridge: float, floor: float, length: float, Mn: F, W: F) -> None:
    """:func:`normalise_wrenches` into outputs already of the right shapes."""
    d, n = M.shape
    c = 0.0
    for i in range(d):
        for j in range(n):
            c = max(c, abs(M[i, j]))
    W[:, :] = 0.0
    if not c > 0.0 or (d != 6 and d != 3):
        for i in range(d):
            W[i, i] = 1.0
        for i in range(d):
            for j in range(n):
                Mn[i, j] = M[i, j] / c if c > 0.0 else M[i, j]
        return
    k = 3 if d == 6 else 2
    inv_c = 1.0 / c
    # scaled sums: FF = F Fᵀ, P = F Moᵀ, b0 = ‖Mo‖²
    FF = np.zeros((k, k))
    P = np.zeros((k, d - k))
    b0 = 0.0
    for j in range(n):
        for r in range(k):
            f = M[r, j] * inv_c
            for t in range(k):
                FF[r, t] += f * M[t, j] * inv_c
            for t in range(d - k):
                P[r, t] += f * M[k + t, j] * inv_c
        for t in range(d - k):
            m = M[k + t, j] * inv_c
            b0 += m * m
    a2 = 0.0
    for r in range(k):
        a2 += FF[r, r]
    C = np.zeros((d - k, k))
    if a2 > 0.0:
        w = 1.0 / a2
        if k == 3:
            # (a² I − F Fᵀ) p = Σ f_j × m_j, divided by a²
            h00 = 1.0 + ridge - FF[0, 0] * w
            h11 = 1.0 + ridge - FF[1, 1] * w
            h22 = 1.0 + ridge - FF[2, 2] * w
            h01 = -FF[0, 1] * w
            h02 = -FF[0, 2] * w
            h12 = -FF[1, 2] * w
            r0 = (P[1, 2] - P[2, 1]) * w
            r1 = (P[2, 0] - P[0, 2]) * w
            r2 = (P[0, 1] - P[1, 0]) * w
            c00 = h11 * h22 - h12 * h12
            c01 = h02 * h12 - h01 * h22
            c02 = h01 * h12 - h02 * h11
            det = h00 * c00 + h01 * c01 + h02 * c02
            if det > 0.0:
                c11 = h00 * h22 - h02 * h02
                c12 = h01 * h02 - h00 * h12
                c22 = h00 * h11 - h01 * h01
                p0 = (c00 * r0 + c01 * r1 + c02 * r2) / det
                p1 = (c01 * r0 + c11 * r1 + c12 * r2) / det
                p2 = (c02 * r0 + c12 * r1 + c22 * r2) / det
                # one refinement step against the matrix without the ridge: its bias on p
                # drops from ridge · |p| to ridge² · |p|
                e0 = r0 - (h00 - ridge) * p0 - h01 * p1 - h02 * p2
                e1 = r1 - h01 * p0 - (h11 - ridge) * p1 - h12 * p2
                e2 = r2 - h02 * p0 - h12 * p1 - (h22 - ridge) * p2
                p0 += (c00 * e0 + c01 * e1 + c02 * e2) / det
                p1 += (c01 * e0 + c11 * e1 + c12 * e2) / det
                p2 += (c02 * e0 + c12 * e1 + c22 * e2) / det
                # moments about p: m − p × f = m + C f, C = −S(p)
                C[0, 1] = p2
                C[0, 2] = -p1
                C[1, 0] = -p2
                C[1, 2] = p0
                C[2, 0] = p1
                C[2, 1] = -p0
        else:
            # min Σ (m_j − p_x f_yj + p_y f_xj)²:
            # [[Σfy², −Σfxfy], [−Σfxfy, Σfx²]] p = (Σfy m, −Σfx m)
            h00 = FF[1, 1] * w + ridge
            h11 = FF[0, 0] * w + ridge
            h01 = -FF[0, 1] * w
            r0 = P[1, 0] * w
            r1 = -P[0, 0] * w
            det = h00 * h11 - h01 * h01
            if det > 0.0:
                p0 = (h11 * r0 - h01 * r1) / det
                p1 = (h00 * r1 - h01 * r0) / det
                e0 = r0 - (h00 - ridge) * p0 - h01 * p1
                e1 = r1 - h01 * p0 - (h11 - ridge) * p1
                p0 += (h11 * e0 - h01 * e1) / det
                p1 += (h00 * e1 - h01 * e0) / det
                C[0, 0] = p1
                C[0, 1] = -p0
    # moments about p (scaled), and their size
    b2 = 0.0
    for j in range(n):
        for t in range(d - k):
            m = M[k + t, j] * inv_c
            for r in range(k):
                m += C[t, r] * M[r, j] * inv_c
            Mn[k + t, j] = m
            b2 += m * m
    a = math.sqrt(a2) if a2 > 0.0 else 1.0
    b = max(math.sqrt(b2), floor * math.sqrt(b0), length * a)
    if not b > 0.0:
        b = 1.0  # no moments at all: any scale leaves them zero
    inv_a = 1.0 / a
    inv_b = 1.0 / b
    for j in range(n):
        for r in range(k):
            Mn[r, j] = M[r, j] * inv_c * inv_a
        for t in range(d - k):
            Mn[k + t, j] *= inv_b
    for r in range(k):
        W[r, r] = inv_a
    for t in range(d - k):
        W[k + t, k + t] = inv_b
        for r in range(k):
            W[k + t, r] = C[t, r] * inv_b
