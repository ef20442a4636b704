"""The grasp of a contact set, compiled: J, G, K and E (Eqs. 7–10) in one call, or B calls.

One route for every call shape of :meth:`prehensile.Hand.grasp`: any contact model (a point
contact with friction takes the three point-velocity rows of J, a frictionless one their
normal component, a soft finger adds the angular velocity about the normal), any reference
point of the moments (a translation of the points in G), a coupled hand (J = J_full S) and
a planar one (points in the z = 0 plane), any stiffness model (C = Ks⁻¹ + J Kq⁻¹ Jᵀ, or a
given C). The grasp of a few contacts is a few thousand floating-point operations: in one
compiled call they cost less than the numpy calls around them would.

Eq. (10) is :func:`prehensile.numerics.internal_kernel.run` (K = C⁻¹, N(G) and E = N(G)
under Cholesky certificates) and, where a certificate does not hold, the decision of the
SVD, compiled here too (one-sided Jacobi, :func:`prehensile.numerics.dense_kernel.right_svd`:
on these few rows it costs a fraction of a LAPACK call, and its singular values are as
accurate as ``gesdd``'s): rank G from the singular values of G normalised against the
largest (:data:`~prehensile.numerics.linalg.RANK_RTOL`), N(G) from its right singular
vectors, h from those of NᵀJ against ‖J‖_F, and

    F_hc = N (NᵀCN)⁻¹ R(NᵀJ)   (Eq. 10, :func:`prehensile.controllable_internal_forces`),

so every rank is the one the SVD decides. E's columns are signed so that their largest entry
is positive (:func:`prehensile.numerics.linalg.canonical_signs`).

Entry points: :func:`hand_grasp` (one grasp from Pinocchio's joint twists),
:func:`hand_grasp_batch` (B grasps from B twists and placements), :func:`contact_rows` (J
alone) and :func:`internal_forces` (K, N(G), E from a given G and J). Tolerances arrive in
one array (:data:`TOL_RTOL` ... :data:`TOL_COORDINATE` index it) so that their names and
defaults stay in :mod:`prehensile.numerics.linalg` and :mod:`prehensile.numerics.validation`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .dense_kernel import right_svd
from .internal_kernel import FRICTIONLESS, SOFT_FINGER, grasp_matrix, normalise_wrenches, run

F = NDArray[np.float64]
I64 = NDArray[np.int64]

#: Indices of the tolerance array: the relative rank threshold (RANK_RTOL), the
#: certificates' shift (FULL_RANK_SCREEN), the smallest positive float (TINY), the wrench
#: normalisation's ridge, moment floor and least length (CENTRE_RIDGE, MOMENT_FLOOR,
#: LENGTH_FLOOR), and the largest accepted coordinate of a reference point (MAX_COORDINATE).
TOL_RTOL, TOL_SCREEN, TOL_TINY, TOL_RIDGE, TOL_FLOOR, TOL_LENGTH, TOL_COORDINATE = range(7)
#: The flags :func:`hand_grasp` returns for a reference point that is not finite or too
#: large, and for a configuration outside its bounds (or not finite).
BAD_ORIGIN, BAD_CONFIGURATION = 1, 2


@njit(cache=True)
def _components(codes: I64, k: int) -> int:
    """The number of force components m of contacts with these model codes, k-D points."""
    m = 0
    for code in codes:
        m += 1 if code == FRICTIONLESS else 4 if code == SOFT_FINGER else k
    return m


@njit(cache=True)
def _rows(Jw: F, pn: F, codes: I64, mask: F, S: F, J: F) -> None:
    """J (m x nq) of the contacts ``pn`` from the joint twists Jw; see :func:`contact_rows`."""
    n = pn.shape[0]
    k = pn.shape[1] // 2
    nv = Jw.shape[1]
    m = J.shape[0]
    full = J if S.shape[0] == 0 else np.empty((m, nv))
    row = 0
    for i in range(n):
        x, y = pn[i, 0], pn[i, 1]
        z = pn[i, 2] if k == 3 else 0.0
        a, b = pn[i, k], pn[i, k + 1]
        c = pn[i, 5] if k == 3 else 0.0
        code = codes[i]
        for col in range(nv):
            w = mask[i, col]
            wx, wy, wz = Jw[3, col], Jw[4, col], Jw[5, col]
            # the velocity of the link's point at (x, y, z): Jv + ω × c = Jv − S(c) Jω
            vx = (Jw[0, col] + z * wy - y * wz) * w
            vy = (Jw[1, col] - z * wx + x * wz) * w
            vz = (Jw[2, col] + y * wx - x * wy) * w
            if code == FRICTIONLESS:
                full[row, col] = a * vx + b * vy + c * vz
            else:
                full[row, col] = vx
                full[row + 1, col] = vy
                if k == 3:
                    full[row + 2, col] = vz
                if code == SOFT_FINGER:
                    full[row + 3, col] = (a * wx + b * wy + c * wz) * w
        row += 1 if code == FRICTIONLESS else 4 if code == SOFT_FINGER else k
    if S.shape[0]:
        q = S.shape[1]
        for r in range(m):
            for j in range(q):
                J[r, j] = 0.0
            for col in range(nv):
                f = full[r, col]
                if f != 0.0:
                    for j in range(q):
                        J[r, j] += f * S[col, j]


@njit(cache=True)
def contact_rows(Jw: F, pn: F, codes: I64, mask: F, S: F) -> F:
    """The contact Jacobian J (m x nq) of n contacts from Pinocchio's joint twists.

    For a contact on link L at world point c, J_c = Jv − S(c) Jω with [Jv; Jω] L's
    WORLD-frame Jacobian (every joint's twist at the world origin, Pinocchio's ``data.J``,
    restricted to the joints that move L): the velocity of L's point at c. A point contact
    with friction takes its three rows (two in the plane, where c lies in z = 0), a
    frictionless one nᵀJ_c, a soft finger adds nᵀJω.

    Args:
        Jw: 6 x nv WORLD-frame joint twists.
        pn: n x 2k: each contact's point, then its unit normal (k = 3, or 2 in the z = 0
            plane; :attr:`prehensile.Contact.point_normal`).
        codes: n contact model codes (:data:`~prehensile.numerics.internal_kernel.POINT`, ...).
        mask: n x nv, 1.0 where a joint moves the contact's link.
        S: nv x nq coupling (J = J_full S), or a 0 x 0 array for J_full itself.
    """
    n, k2 = pn.shape
    nv = Jw.shape[1]
    if Jw.shape[0] != 6 or k2 not in (4, 6) or codes.shape[0] != n or mask.shape != (n, nv):
        raise ValueError("contact_rows: Jw must be 6 x nv, pn n x 6 (or 4), codes n, mask n x nv")
    if S.shape[0] and S.shape[0] != nv:
        raise ValueError("contact_rows: S must be nv x nq (or 0 x 0)")
    J = np.empty((_components(codes, k2 // 2), S.shape[1] if S.shape[0] else nv))
    _rows(Jw, pn, codes, mask, S, J)
    return J


@njit(cache=True)
def _compliance(J: F, pn: F, codes: I64, springs: F, C: F) -> None:
    """C = Ks⁻¹ + J Kq⁻¹ Jᵀ of a stiffness model (see :func:`internal_forces`'s ``springs``)."""
    m, q = J.shape
    inv_n, inv_t, inv_r = springs[0], springs[1], springs[2]
    C[:, :] = 0.0
    if inv_n == inv_t == inv_r:
        for r in range(m):  # isotropic contacts: Ks⁻¹ = I / k whatever the normals
            C[r, r] = inv_n
    else:
        n = pn.shape[0]
        k = pn.shape[1] // 2
        row = 0
        for i in range(n):
            if codes[i] == FRICTIONLESS:
                C[row, row] = inv_n
                row += 1
                continue
            # n nᵀ/k_n + (I − n nᵀ)/k_t
            for r in range(k):
                for s in range(k):
                    C[row + r, row + s] = pn[i, k + r] * pn[i, k + s] * (inv_n - inv_t)
                C[row + r, row + r] += inv_t
            if codes[i] == SOFT_FINGER:
                C[row + 3, row + 3] = inv_r
                row += 4
            else:
                row += k
    # J Kq⁻¹ Jᵀ by dot products of J's rows (contiguous), the lower triangle then mirrored
    per_joint = springs.shape[0] > 4
    a = springs[3]
    for r in range(m):
        for s in range(r + 1):
            acc = 0.0
            if per_joint:
                for j in range(q):
                    acc += J[r, j] * springs[3 + j] * J[s, j]
            else:
                for j in range(q):
                    acc += J[r, j] * J[s, j]
                acc *= a
            C[r, s] += acc
    for r in range(m):
        for s in range(r):
            C[s, r] = C[r, s]


@njit(cache=True)
def _signed(E: F) -> F:
    """E with each column signed so that its largest-magnitude entry (the first) is positive."""
    m, h = E.shape
    out = np.empty((m, h))
    for j in range(h):
        best = 0
        for i in range(m):
            if abs(E[i, j]) > abs(E[best, j]):
                best = i
        sign = math.copysign(1.0, E[best, j])
        for i in range(m):
            out[i, j] = sign * E[i, j]
    return out


@njit(cache=True)
def _count_above(s: F, threshold: float) -> int:
    """How many of the singular values s exceed the threshold."""
    count = 0
    for v in s:
        if v > threshold:
            count += 1
    return count


@njit(cache=True)
def _norm_f(A: F) -> float:
    acc = 0.0
    for v in A.ravel():
        acc += v * v
    return math.sqrt(acc)


@njit(cache=True)
def _eq10(G: F, J: F, C: F, K: F, has_J: bool, tol: F) -> tuple[F, F, int, bool]:
    """N(G), E (Eq. 10), rank G and whether E is N; K = C⁻¹ into K (:func:`internal_forces`)."""
    d, m = G.shape
    rtol, tiny = tol[TOL_RTOL], tol[TOL_TINY]
    N = np.empty((m, max(m - d, 0)))
    Jr = J if has_J else np.empty((m, 0))
    flags = run(
        G, Jr, C, rtol, tol[TOL_SCREEN], tiny, tol[TOL_RIDGE], tol[TOL_FLOOR], tol[TOL_LENGTH],
        K, N,
    )  # fmt: skip
    if C.shape[0] and not flags & 1:
        K[:, :] = np.linalg.inv(C)  # C has no Cholesky factor: not positive definite
    if flags & 2:
        rank_G = d
    else:
        # rank G and N(G) by the SVD of G normalised (origin- and unit-free)
        Gn = np.empty((d, m))
        normalise_wrenches(G, tol[TOL_RIDGE], tol[TOL_FLOOR], tol[TOL_LENGTH], Gn, np.empty((d, d)))
        V = np.empty((m, m))
        s = np.empty(m)
        right_svd(Gn, V, s)
        rank_G = _count_above(s, rtol * max(s[0], tiny))
        N = np.ascontiguousarray(V[:, rank_G:])
    if not has_J:
        return N, N, rank_G, True  # a non-defective hand: every internal force is controllable
    if flags & 4:
        return N, N, rank_G, True  # certified: E = N(G), signed by the kernel
    h0, q = N.shape[1], J.shape[1]
    if h0 == 0 or q == 0:
        return N, np.zeros((m, 0)), rank_G, False
    # Internal-force directions the joints reach: the SVD of NᵀJ, ranked against ‖J‖_F
    # (its left singular vectors: the right ones of JᵀN).
    U = np.empty((h0, h0))
    s = np.empty(h0)
    right_svd(np.ascontiguousarray(J.T) @ N, U, s)
    h = _count_above(s[: min(h0, q)], rtol * max(_norm_f(J), tiny))
    if h == h0:
        return N, _signed(N), rank_G, False  # F_hc = N(G), whatever K is
    if h == 0:
        return N, np.zeros((m, 0)), rank_G, False
    # F_hc = N (NᵀCN)⁻¹ R(NᵀJ) (Eq. 10), then an orthonormal basis of it
    CN = N if C.shape[0] == 0 else C @ N
    NtCN = np.ascontiguousarray(N.T) @ CN
    X = np.linalg.solve(NtCN, np.ascontiguousarray(U[:, :h]))
    Q, _ = np.linalg.qr(X)
    return N, _signed(N @ np.ascontiguousarray(Q)), rank_G, False


@njit(cache=True)
def _flat(A: F, out: F, start: int) -> None:
    """A's entries, row by row, into the 1-D ``out`` from ``start`` on."""
    rows, cols = A.shape
    for i in range(rows):
        for j in range(cols):
            out[start + i * cols + j] = A[i, j]


@njit(cache=True)
def _internal_forces(
    G: F, J: F, pn: F, codes: I64, springs: F, C_given: F, has_J: bool, tol: F, K: F, NE: F
) -> tuple[int, int, int, bool]:
    """:func:`internal_forces` on outputs of checked shapes."""
    m = G.shape[1]
    if C_given.shape[0]:
        C = C_given
    else:
        # the model's C; without J only its contact part Ks⁻¹
        C = np.empty((m, m))
        _compliance(J if has_J else np.empty((m, 0)), pn, codes, springs, C)
    N, E, rank_G, same = _eq10(G, J, C, K, has_J, tol)
    h0 = N.shape[1]
    _flat(N, NE, 0)
    if not same:
        _flat(E, NE, m * h0)
    return rank_G, h0, E.shape[1], same


@njit(cache=True)
def internal_forces(
    G: F, J: F, pn: F, codes: I64, springs: F, C_given: F, has_J: bool, tol: F, K: F, NE: F
) -> tuple[int, int, int, bool]:
    """K, N(G), E of Eq. (10) and rank G from a checked G and J, in one call.

    Into arrays the caller allocates (their shapes are checked): a call costs the arithmetic
    and no array the caller has to receive.

    Args:
        G: d x m grasp matrix, finite.
        J: m x q hand Jacobian, finite (read only if ``has_J``).
        pn: n x 2k contact points and normals (:func:`contact_rows`), read only by an
            anisotropic stiffness model, as are ``codes``.
        codes: n contact model codes.
        springs: The stiffness model, compliances: (1/k_normal, 1/k_tangential,
            1/k_torsional, 1/k_joint ...) with one joint value for all or one per column of
            J (0 for a rigid joint). Ignored when ``C_given`` is not empty.
        C_given: m x m compliance K⁻¹ of a given stiffness, or 0 x 0 (then the model's).
        has_J: False for a hand without a Jacobian: E = N(G), K = Ks (no joint springs).
        tol: The tolerances (:data:`TOL_RTOL`, ...).
        K: m x m output, K = C⁻¹.
        NE: 2 m² output: N(G) (m x h0, orthonormal) row by row, then E (m x h, orthonormal,
            signed) unless E is N(G).

    Returns:
        rank G, h0, h, and whether E is N(G) (then not written after it).
    """
    m = G.shape[1]
    if has_J and J.shape[0] != m:
        raise ValueError("internal_forces: J must have m rows (m: G's columns)")
    if C_given.shape[0] and C_given.shape != (m, m):
        raise ValueError("internal_forces: C must be m x m")
    if K.shape != (m, m) or NE.shape[0] != 2 * m * m:
        raise ValueError("internal_forces: K must be m x m, NE have 2 m² entries")
    return _internal_forces(G, J, pn, codes, springs, C_given, has_J, tol, K, NE)


@njit(cache=True)
def hand_grasp(
    Jw: F,
    pn: F,
    codes: I64,
    mask: F,
    S: F,
    origin: F,
    springs: F,
    C_given: F,
    tol: F,
    z: F,
    lo: F,
    hi: F,
    J: F,
    G: F,
    K: F,
    NE: F,
) -> tuple[int, int, int, bool, int]:
    """J, G (Eq. 7, moments about ``origin``), K, N(G), E (Eq. 10) of a hand's contact set.

    Into arrays the caller allocates (their shapes are checked): a call costs the
    arithmetic and no allocation the caller sees.

    Args:
        Jw: 6 x nv WORLD-frame joint twists (:func:`contact_rows`).
        pn: n x 2k contact points and normals.
        codes: n contact model codes.
        mask: n x nv support masks.
        S: nv x nq coupling, or 0 x 0.
        origin: The reference point of the moments (k coordinates); checked here: a point
            that is not finite or has a coordinate above tol[:data:`TOL_COORDINATE`] returns
            the flag :data:`BAD_ORIGIN` (and nothing is written).
        springs: The stiffness model (:func:`internal_forces`).
        C_given: A given compliance, or 0 x 0 (:func:`internal_forces`).
        tol: The tolerances.
        z: The configuration the twists are taken at, checked here: lo ≤ z ≤ hi (NaN is
            outside), else the flag :data:`BAD_CONFIGURATION` (and nothing is written).
        lo: Lower bounds of z.
        hi: Upper bounds of z.
        J: m x nq output.
        G: d x m output.
        K: m x m output.
        NE: 2 m² output: N(G) (m x h0) row by row, then E (m x h) unless E is N(G).

    Returns:
        rank G, h0, h, whether E is N(G) (then not written after it) and the flags (0,
        :data:`BAD_ORIGIN` or :data:`BAD_CONFIGURATION`).
    """
    n, k2 = pn.shape
    k = k2 // 2
    m = _components(codes, k)
    d = 6 if k == 3 else 3
    if origin.shape[0] != k or lo.shape != z.shape or hi.shape != z.shape:
        raise ValueError("hand_grasp: origin must have the points' width, lo and hi z's")
    if J.shape[0] != m or G.shape != (d, m) or K.shape != (m, m) or NE.shape[0] != 2 * m * m:
        raise ValueError("hand_grasp: J must be m x nq, G d x m, K m x m, NE 2 m² entries")
    flags = 0
    for v in origin:
        if not abs(v) <= tol[TOL_COORDINATE]:
            flags |= BAD_ORIGIN
    for i in range(z.shape[0]):
        if not lo[i] <= z[i] <= hi[i]:
            flags |= BAD_CONFIGURATION
    if flags:
        return 0, 0, 0, False, flags
    if (S.shape[0] and S.shape[0] != Jw.shape[1]) or J.shape[1] != (
        S.shape[1] if S.shape[0] else Jw.shape[1]
    ):
        raise ValueError("hand_grasp: S must be nv x nq (or 0 x 0), J m x nq")
    if Jw.shape[0] != 6 or codes.shape[0] != n or mask.shape != (n, Jw.shape[1]):
        raise ValueError("hand_grasp: Jw must be 6 x nv, codes n, mask n x nv")
    if C_given.shape[0] and C_given.shape != (m, m):
        raise ValueError("hand_grasp: C must be m x m")
    _rows(Jw, pn, codes, mask, S, J)
    G[:, :] = grasp_matrix(pn[:, :k], pn[:, k:], codes, origin)
    rank_G, h0, h, same = _internal_forces(G, J, pn, codes, springs, C_given, True, tol, K, NE)
    return rank_G, h0, h, same, 0


@njit(cache=True)
def carried_points(T: F, joints: I64, local: F, pn: F) -> None:
    """World points and normals of contacts fixed in their joints' frames.

    Args:
        T: (nj, 4, 4) world placements of the carrying joints.
        joints: n indices into T (−1: a contact that is not carried, left as it is).
        local: n x 6 points and normals in the joints' frames.
        pn: n x 6 output (points, normals), read for the contacts that are not carried.
    """
    for i in range(joints.shape[0]):
        j = joints[i]
        if j < 0:
            continue
        for r in range(3):
            p = T[j, r, 3]
            v = 0.0
            for c in range(3):
                p += T[j, r, c] * local[i, c]
                v += T[j, r, c] * local[i, 3 + c]
            pn[i, r] = p
            pn[i, 3 + r] = v


@njit(cache=True)
def hand_grasp_batch(
    Jw: F,
    T: F,
    joints: I64,
    local: F,
    pn: F,
    codes: I64,
    mask: F,
    S: F,
    origin: F,
    springs: F,
    C_given: F,
    tol: F,
    J: F,
    G: F,
    K: F,
    N: F,
    E: F,
    counts: I64,
) -> None:
    """:func:`hand_grasp` for B configurations, contacts carried with their links.

    Args:
        Jw: (B, 6, nv) joint twists, one configuration a row.
        T: (B, nj, 4, 4) placements of the carrying joints (:func:`carried_points`).
        joints: n indices into T's second axis, −1 for a contact that is not carried.
        local: n x 6 points and normals of the contacts in their joints' frames.
        pn: (B, n, 2k) output: the contacts' points and normals at each row (read for the
            contacts that are not carried: give them there).
        codes: n contact model codes.
        mask: n x nv support masks.
        S: nv x nq coupling, or 0 x 0.
        origin: The reference point of the moments, checked by the caller.
        springs: The stiffness model (:func:`internal_forces`).
        C_given: A compliance for every row, or 0 x 0 (:func:`internal_forces`).
        tol: The tolerances.
        J: (B, m, nq) output.
        G: (B, d, m) output.
        K: (B, m, m) output.
        N: (B, m, m) output: row b's N(G) in its first h0 columns, zeros after.
        E: (B, m, m) output: row b's E in its first h columns, zeros after.
        counts: (B, 3) output: rank G, h0, h of each row.
    """
    B = Jw.shape[0]
    k = pn.shape[2] // 2
    m = J.shape[1]
    if J.shape[0] != B or pn.shape[0] != B or G.shape[0] != B or K.shape != (B, m, m):
        raise ValueError("hand_grasp_batch: Jw, pn, J, G and K must have B rows, K m x m")
    if N.shape != (B, m, m) or E.shape != (B, m, m) or counts.shape != (B, 3):
        raise ValueError("hand_grasp_batch: N and E must be (B, m, m), counts (B, 3)")
    if joints.shape[0] and (T.shape[0] != B or joints.shape[0] != pn.shape[1]):
        raise ValueError("hand_grasp_batch: T must have B rows, joints one entry a contact")
    if C_given.shape[0] and C_given.shape != (m, m):
        raise ValueError("hand_grasp_batch: C must be m x m")
    C = np.empty((m, m))
    for b in range(B):
        if joints.shape[0]:
            carried_points(T[b], joints, local, pn[b])
        _rows(Jw[b], pn[b], codes, mask, S, J[b])
        G[b] = grasp_matrix(pn[b, :, :k], pn[b, :, k:], codes, origin)
        if C_given.shape[0]:
            C[:, :] = C_given
        else:
            _compliance(J[b], pn[b], codes, springs, C)
        Nb, Eb, rank_G, _ = _eq10(G[b], J[b], C, K[b], True, tol)
        h0, h = Nb.shape[1], Eb.shape[1]
        N[b, :, :h0] = Nb
        N[b, :, h0:] = 0.0
        E[b, :, :h] = Eb
        E[b, :, h:] = 0.0
        counts[b, 0] = rank_G
        counts[b, 1] = h0
        counts[b, 2] = h
