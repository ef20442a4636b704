"""How a hand's contacts and Jacobian move with its joints, compiled with numba.

:func:`contact_motion` turns Pinocchio's joint twists and kinematic Hessians (WORLD frame, at
the world origin) into d c_i/dz, d n_i/dz and dJ/dz of a grasp whose contacts ride with their
links (the derivation is :mod:`prehensile.hands.grasp_derivatives`'s module docstring), for
every contact in one call: a few thousand floating-point operations per contact, where the
same steps in numpy cost a dozen calls each.

Conventions: ``kinds`` per contact as :mod:`prehensile.numerics.index_adjoint_kernel`'s
(:data:`~prehensile.numerics.index_adjoint_kernel.POINT`, ``FRICTIONLESS``, ``SOFT``); the
rows of J contact-major (1 for a frictionless contact, 4 for a soft finger, ``dim``
otherwise). A joint's kinematic Hessian is passed as Pinocchio stores it (Eigen's column-major
6 x nv x nv tensor, flattened): entry (i, a, b) = d(column a)_i/dq_b at i + 6 (a + nv b).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .index_adjoint_kernel import FRICTIONLESS, SOFT, components

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]


@njit(cache=True)
def _to_z(T: F, S: F, identity: bool) -> F:
    """(3, nz, nz) Σ_ab T[:, a, b] S[a, j] S[b, l] of a (3, nv, nv) T (T itself if identity)."""
    if identity:
        return T
    nv, nz = S.shape
    half = np.zeros((3, nv, nz))  # Σ_b T[:, a, b] S[b, l]
    for i in range(3):
        for a in range(nv):
            for b in range(nv):
                t = T[i, a, b]
                if t != 0.0:
                    for lz in range(nz):
                        half[i, a, lz] += t * S[b, lz]
    out = np.zeros((3, nz, nz))
    for i in range(3):
        for a in range(nv):
            for j in range(nz):
                s = S[a, j]
                if s != 0.0:
                    for lz in range(nz):
                        out[i, j, lz] += s * half[i, a, lz]
    return out


@njit(cache=True)
def _columns_to_z(X: F, S: F, identity: bool) -> F:
    """(3, nz) X S of a (3, nv) X (X itself if identity)."""
    if identity:
        return X
    nv, nz = S.shape
    out = np.zeros((3, nz))
    for i in range(3):
        for a in range(nv):
            x = X[i, a]
            if x != 0.0:
                for lz in range(nz):
                    out[i, lz] += x * S[a, lz]
    return out


@njit(cache=True)
def contact_motion(
    twists: F, hessians: F, joint: Ints, points: F, normals: F, kinds: Ints, S: F,
    identity: bool, dim: int, m: int,
) -> tuple[F, F, F]:  # fmt: skip
    """(d c/dz, d n/dz, dJ/dz): (nz, n, dim), (nz, n, dim) and (nz, m, nz).

    For a contact on the link of joint j at the world point c with normal n, [v_a; ω_a] the
    columns of the joint's WORLD twist Jacobian and H its kinematic Hessian:
    d c/dq_a = v_a + ω_a × c (the contact Jacobian J_c), d n/dq_a = ω_a × n, and
    d(J_c)_a/dq_b = Hv_ab + Hω_ab × c + ω_a × (J_c)_b; a frictionless contact's row nᵀJ_c
    and a soft finger's torsion row nᵀJω take the turning normal too. Each is mapped to z
    by the coupling S (q = S z + offset): d/dz = (d/dq) S.

    Args:
        twists: (nj, 6, nv) joint Jacobians in WORLD ([v; ω], at the world origin).
        hessians: (nj, 6 nv nv) their kinematic Hessians, as Pinocchio stores them.
        joint: (n,) which of the nj joints carries each contact.
        points: (n, 3) contact points (z = 0 for planar contacts).
        normals: (n, 3) unit normals.
        kinds: (n,) contact model codes.
        S: (nv, nz) the coupling.
        identity: S is the identity (no mapping).
        dim: 3, or 2 for planar contacts (their x and y rows).
        m: rows of J.
    """
    n = points.shape[0]
    nv, nz = S.shape
    d_points = np.empty((nz, n, dim))
    d_normals = np.empty((nz, n, dim))
    d_J = np.zeros((nz, m, nz))
    Jc = np.empty((3, nv))
    Dn = np.empty((3, nv))
    Jw = np.empty((3, nv))
    dJc = np.empty((3, nv, nv))
    dJw = np.empty((3, nv, nv))
    start = 0
    for i in range(n):
        tw = twists[joint[i]]
        H = hessians[joint[i]]
        c0, c1, c2 = points[i, 0], points[i, 1], points[i, 2]
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        for a in range(nv):
            w0, w1, w2 = tw[3, a], tw[4, a], tw[5, a]
            Jw[0, a], Jw[1, a], Jw[2, a] = w0, w1, w2
            Jc[0, a] = tw[0, a] + w1 * c2 - w2 * c1  # v + ω × c
            Jc[1, a] = tw[1, a] + w2 * c0 - w0 * c2
            Jc[2, a] = tw[2, a] + w0 * c1 - w1 * c0
            Dn[0, a] = w1 * n2 - w2 * n1  # ω × n
            Dn[1, a] = w2 * n0 - w0 * n2
            Dn[2, a] = w0 * n1 - w1 * n0
        for a in range(nv):
            w0, w1, w2 = Jw[0, a], Jw[1, a], Jw[2, a]
            for b in range(nv):
                base = 6 * (a + nv * b)
                hw0, hw1, hw2 = H[base + 3], H[base + 4], H[base + 5]
                dJw[0, a, b], dJw[1, a, b], dJw[2, a, b] = hw0, hw1, hw2
                j0, j1, j2 = Jc[0, b], Jc[1, b], Jc[2, b]
                # Hv + Hω × c + ω_a × (J_c)_b
                dJc[0, a, b] = H[base] + hw1 * c2 - hw2 * c1 + w1 * j2 - w2 * j1
                dJc[1, a, b] = H[base + 1] + hw2 * c0 - hw0 * c2 + w2 * j0 - w0 * j2
                dJc[2, a, b] = H[base + 2] + hw0 * c1 - hw1 * c0 + w0 * j1 - w1 * j0
        rows = _to_z(dJc, S, identity)  # (3, nz [columns of J], nz [parameters])
        JcS = _columns_to_z(Jc, S, identity)
        DnS = _columns_to_z(Dn, S, identity)
        for lz in range(nz):
            for r in range(dim):
                d_points[lz, i, r] = JcS[r, lz]
                d_normals[lz, i, r] = DnS[r, lz]
        kind = kinds[i]
        if kind == FRICTIONLESS:
            # the row nᵀJ_c: d(n)ᵀ J_c + nᵀ d(J_c)
            for lz in range(nz):
                for j in range(nz):
                    acc = 0.0
                    for r in range(dim):
                        acc += DnS[r, lz] * JcS[r, j] + normals[i, r] * rows[r, j, lz]
                    d_J[lz, start, j] = acc
        else:
            for lz in range(nz):
                for r in range(dim):
                    for j in range(nz):
                        d_J[lz, start + r, j] = rows[r, j, lz]
            if kind == SOFT:
                # the torsion row nᵀJω: d(n)ᵀ Jω + nᵀ d(Jω)
                rows_w = _to_z(dJw, S, identity)
                JwS = _columns_to_z(Jw, S, identity)
                for lz in range(nz):
                    for j in range(nz):
                        acc = 0.0
                        for r in range(3):
                            acc += DnS[r, lz] * JwS[r, j] + normals[i, r] * rows_w[r, j, lz]
                        d_J[lz, start + 3, j] = acc
        start += components(kind, dim)
    return d_points, d_normals, d_J
