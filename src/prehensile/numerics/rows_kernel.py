"""The rows of the grip problem, built in compiled passes (numba).

What :mod:`prehensile.quality.grip_problem` and :mod:`prehensile.quality.grasp_stiffness`
gather for every grasp and load, written element by element: each is a few hundred
floating-point operations on matrices of a few dozen entries, where numpy's per-call
overhead would cost more than the work.

* :func:`contact_rows` — the contacts' cone coordinates u_i = C_i p_i;
* :func:`grip_rows` — those with f_min and the joints' effort-limit rows, A = R E, the
  effort's M and H, the squeeze direction;
* :func:`particular_operator` — the operators of p_w = P w and δ = D w (full rank G);
* :func:`load_data` — one load's p_w, b and the effort's gradient and constant, and
  :func:`load_start` with them the squeeze start of
  :func:`~prehensile.numerics.cone_kernel.ray_start`;
* :func:`split_dual` — a dual of the rows as p-space (λ, ν⁺, ν⁻).

Cones and rows as in :mod:`prehensile.numerics.cone_kernel`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .cone_kernel import START_FRACTION, cholesky_factor, ray_start

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]


@njit(cache=True, error_model="numpy")
def contact_rows(data: F, m: int) -> tuple[F, Ints, F, F]:
    """The cone coordinates of n contacts: (R_c, block starts, equality rows, stacked axes).

    Row i of ``data`` (n x 8) describes contact i: its model's code (0 frictionless, 1 point
    contact with friction, 2 soft finger), its dimension (3, or 2 in the plane), μ, μ_t, the
    normal (3 entries, the third 0 in the plane) and the index of its first force component
    in p. Contact i gives the block C_i of rows of R_c, divided by the
    largest of 1 and its ``|entries|``: (1) frictionless; (μ nᵀ; t₁ᵀ; t₂ᵀ) in space, (μ nᵀ; tᵀ)
    in the plane; (μ n̄ᵀ; t₁ᵀ; t₂ᵀ; (μ/μ_t) e_mᵀ) for a soft finger; a point contact with
    μ = 0 gives the row n̄ᵀ and its tangent rows go to the equalities. The frame is that of
    :func:`prehensile.model.contact.normal_frame` (t₁ = a × n / ‖a × n‖, a = e_x, or e_y when
    ``|n_x| ≥ 0.9``, t₂ = n × t₁); in the plane t = (−n_y, n_x). The axes n̄ are each contact's
    normal in its components ([1] frictionless, (n, 0) soft).
    """
    n = data.shape[0]
    codes = np.empty(n, dtype=np.int64)
    dims = np.empty(n, dtype=np.int64)
    offsets = np.empty(n, dtype=np.int64)
    mu = data[:, 2]
    mu_t = data[:, 3]
    normals = data[:, 4:7]
    for i in range(n):
        codes[i] = int(data[i, 0])
        dims[i] = int(data[i, 1])
        offsets[i] = int(data[i, 7])
    nc = 0
    ne = 0
    for i in range(n):
        if codes[i] == 0:
            nc += 1
        elif codes[i] == 2:
            nc += 4
        elif mu[i] == 0.0:
            nc += 1
            ne += dims[i] - 1
        else:
            nc += dims[i]
    R = np.zeros((nc, m))
    T = np.zeros((ne, m))
    axes = np.zeros(m)
    starts = np.empty(n, dtype=np.int64)
    block = np.zeros((4, 4))
    row = 0
    eq = 0
    for i in range(n):
        o = offsets[i]
        starts[i] = row
        if codes[i] == 0:
            axes[o] = 1.0
            R[row, o] = 1.0
            row += 1
            continue
        k = dims[i]
        x, y = normals[i, 0], normals[i, 1]
        z = normals[i, 2] if k == 3 else 0.0
        for c in range(k):
            axes[o + c] = normals[i, c]
        block[:, :] = 0.0
        if k == 3:
            if abs(x) < 0.9:
                a, b, c3 = 0.0, -z, y
            else:
                a, b, c3 = z, 0.0, -x
            norm = math.sqrt(a * a + b * b + c3 * c3)
            a, b, c3 = a / norm, b / norm, c3 / norm
            block[1, 0], block[1, 1], block[1, 2] = a, b, c3
            block[2, 0], block[2, 1], block[2, 2] = y * c3 - z * b, z * a - x * c3, x * b - y * a
        else:
            block[1, 0], block[1, 1] = -y, x
        if codes[i] == 1 and mu[i] == 0.0:
            for c in range(k):
                R[row, o + c] = normals[i, c]
            for t in range(1, k):
                for c in range(k):
                    T[eq, o + c] = block[t, c]
                eq += 1
            row += 1
            continue
        for c in range(k):
            block[0, c] = mu[i] * normals[i, c]
        size = k
        if codes[i] == 2:
            block[3, 3] = mu[i] / mu_t[i]
            size = 4
        top = 1.0
        for r in range(size):
            for c in range(size):
                top = max(top, abs(block[r, c]))
        for r in range(size):
            for c in range(size):
                R[row + r, o + c] = block[r, c] / top
        row += size
    return R, starts, T, axes


@njit(cache=True, error_model="numpy")
def grip_rows(
    Rc: F, starts_c: Ints, axes: F, f_min: float, J: F, limits: F, E: F, torque: bool, rho: float
) -> tuple[F, F, Ints, Ints, F, F, F, Ints, F, float, F, F]:
    """The rows, objective and start direction of the grip problem, in one pass.

    The rows u = R p + r₀ ≥_K 0: the cone rows Rc with r₀ = −f_min Rc n̄ (u_i =
    C_i (p_i − f_min n̄_i)), then, for every joint j with a finite positive limit, the rows
    (τmax_j ∓ J_jᵀp)/‖J_j‖ (first all the − rows, then all the + rows). A = R E; M = J Jᵀ +
    ρ ‖J‖_F² I (``torque``) or I; H = EᵀM E; the squeeze Eᵀn̄.

    Returns (R, r₀, starts, sizes, A, M, H, limited joints, ‖J_j‖ per joint (1 for a zero
    column), ρ ‖J‖_F², Eᵀn̄, 1/τmax per joint (0 where unbounded or where the limit is 0: that
    joint's torque is 0 to rounding)).
    """
    nc, m = Rc.shape
    h = E.shape[1]
    q = J.shape[1]
    L = 0
    for j in range(q):
        if limits[j] > 0.0 and limits[j] < math.inf:
            L += 1
    limited = np.empty(L, dtype=np.int64)
    k = 0
    for j in range(q):
        if limits[j] > 0.0 and limits[j] < math.inf:
            limited[k] = j
            k += 1
    R = np.empty((nc + 2 * L, m))
    r0 = np.empty(nc + 2 * L)
    scale = np.empty(q)
    for r in range(nc):
        acc = 0.0
        for c in range(m):
            R[r, c] = Rc[r, c]
            acc += Rc[r, c] * axes[c]
        r0[r] = -f_min * acc
    frob = 0.0
    for j in range(q):
        acc = 0.0
        for c in range(m):
            acc += J[c, j] * J[c, j]
        frob += acc
        scale[j] = math.sqrt(acc) if acc > 0.0 else 1.0
    for k in range(L):
        j = limited[k]
        for c in range(m):
            v = J[c, j] / scale[j]
            R[nc + k, c] = -v
            R[nc + L + k, c] = v
        r0[nc + k] = limits[j] / scale[j]
        r0[nc + L + k] = limits[j] / scale[j]
    nb = starts_c.size
    starts = np.empty(nb + 2 * L, dtype=np.int64)
    sizes = np.empty(nb + 2 * L, dtype=np.int64)
    for b in range(nb):
        starts[b] = starts_c[b]
        sizes[b] = (starts_c[b + 1] if b + 1 < nb else nc) - starts_c[b]
    for k in range(2 * L):
        starts[nb + k] = nc + k
        sizes[nb + k] = 1
    A = _sparse_product(R, E)
    M = np.zeros((m, m))
    weight = 0.0
    if torque:
        weight = rho * frob
        for a in range(m):
            for b in range(a + 1):
                acc = 0.0
                for j in range(q):
                    acc += J[a, j] * J[b, j]
                M[a, b] = acc
                M[b, a] = acc
            M[a, a] += weight
    else:
        for a in range(m):
            M[a, a] = 1.0
    H = _congruence(M, E)[1]
    squeeze = np.zeros(h)
    for e in range(h):
        acc = 0.0
        for a in range(m):
            acc += E[a, e] * axes[a]
        squeeze[e] = acc
    inverse = np.zeros(q)
    for j in range(q):
        if limits[j] < math.inf:
            inverse[j] = 1.0 / limits[j] if limits[j] > 0.0 else 0.0
    return R, r0, starts, sizes, A, M, H, limited, scale, weight, squeeze, inverse


@njit(cache=True, error_model="numpy")
def _sparse_product(P: F, X: F) -> F:
    """P X by loops, the zero entries of P skipped (P p x m, X m x k)."""
    p, m = P.shape
    k = X.shape[1]
    PX = np.zeros((p, k))
    for a in range(p):
        for c in range(m):
            v = P[a, c]
            if v != 0.0:
                for e in range(k):
                    PX[a, e] += v * X[c, e]
    return PX


@njit(cache=True, error_model="numpy")
def _congruence(M: F, X: F) -> tuple[F, F]:
    """(M X, Xᵀ M X) for M (m x m, zero entries skipped) and X (m x k), by loops."""
    m, k = X.shape
    MX = _sparse_product(M, X)
    S = np.empty((k, k))
    for e in range(k):
        for f in range(e + 1):
            acc = 0.0
            for a in range(m):
                acc += X[a, e] * MX[a, f]
            S[e, f] = acc
            S[f, e] = acc
    return MX, S


@njit(cache=True, error_model="numpy")
def particular_operator(Gn: F, W: F, c: float, K: F, P: F, D: F) -> bool:
    """P = −K Gnᵀ K_on⁻¹ W / c and D = Wᵀ K_on⁻¹ W / c², K_on = Gn K Gnᵀ (full row rank).

    The operators of the particular forces p_w = P w and of the displacement δ = D w of
    :mod:`prehensile.quality.grasp_stiffness` (Gn = W G / c, G normalised). False when K_on
    has no Cholesky factor (then P and D are not set).
    """
    d, m = Gn.shape
    KG, Kon = _congruence(K, Gn.T)
    if not cholesky_factor(Kon):
        return False
    IW = np.empty((d, d))
    col = np.empty(d)
    for j in range(d):
        for i in range(d):  # L y = W[:, j]
            acc = W[i, j]
            for k in range(i):
                acc -= Kon[i, k] * col[k]
            col[i] = acc / Kon[i, i]
        for i in range(d - 1, -1, -1):  # Lᵀ x = y
            acc = col[i]
            for k in range(i + 1, d):
                acc -= Kon[k, i] * col[k]
            col[i] = acc / Kon[i, i]
        for i in range(d):
            IW[i, j] = col[i]
    for a in range(m):
        for j in range(d):
            acc = 0.0
            for e in range(d):
                acc += KG[a, e] * IW[e, j]
            P[a, j] = -acc / c
    for i in range(d):
        for j in range(d):
            acc = 0.0
            for e in range(d):
                acc += W[e, i] * IW[e, j]
            D[i, j] = acc / (c * c)
    return True


@njit(cache=True, error_model="numpy")
def load_data(P: F, G: F, w: F, R: F, r0: F, E: F, M: F) -> tuple[F, F, F, float]:
    """(p_w, b, g, c) of one load w.

    p_w = P w refined once against G p_w + w = 0, the rows' b = R p_w + r₀, and the
    effort's gradient g = EᵀM p_w and constant c = ½ p_wᵀM p_w.
    """
    m, d = P.shape
    p = np.zeros(m)
    res = w.copy()
    for _ in range(2):  # p += P (−(G p + w)): the solve, then one step of refinement
        for a in range(m):
            acc = 0.0
            for j in range(d):
                acc += P[a, j] * res[j]
            p[a] += acc
        for j in range(d):
            acc = w[j]
            for a in range(m):
                acc += G[j, a] * p[a]
            res[j] = acc
    Rn = R.shape[0]
    b = np.empty(Rn)
    for r in range(Rn):
        acc = r0[r]
        for a in range(m):
            acc += R[r, a] * p[a]
        b[r] = acc
    Mp = np.zeros(m)
    for a in range(m):
        acc = 0.0
        for k in range(m):
            acc += M[a, k] * p[k]
        Mp[a] = acc
    h = E.shape[1]
    g = np.zeros(h)
    for e in range(h):
        acc = 0.0
        for a in range(m):
            acc += E[a, e] * Mp[a]
        g[e] = acc
    c = 0.0
    for a in range(m):
        c += 0.5 * p[a] * Mp[a]
    return p, b, g, c


@njit(cache=True, error_model="numpy")
def load_start(
    P: F, G: F, w: F, R: F, r0: F, E: F, M: F, A: F, squeeze: F, starts: Ints, sizes: Ints
) -> tuple[F, F, F, float, float, float]:  # fmt: skip
    """One load's data and start: (p_w, b, g, c, α, margin).

    :func:`load_data`, then ``ray_start(A, b, squeeze, START_FRACTION)``.
    """
    p, b, g, c = load_data(P, G, w, R, r0, E, M)
    alpha, best = ray_start(A, b, squeeze, starts, sizes, START_FRACTION)
    return p, b, g, c, alpha, best


@njit(cache=True, error_model="numpy")
def split_dual(
    lam_u: F, R: F, nc: int, limited: Ints, scale: F, q: int
) -> tuple[F, F, F]:  # fmt: skip
    """The p-space (λ, ν⁺, ν⁻) of a dual λ_u of the rows u = R p + r₀ ≥_K 0.

    λ = R_cᵀ λ_c over the nc cone rows; the k-th limited joint j has its rows (τmax_j ∓
    J_jᵀp)/‖J_j‖ at nc + k and nc + L + k, so ν⁺_j and ν⁻_j are their multipliers divided
    by ‖J_j‖ (zero on every other joint).
    """
    m = R.shape[1]
    lam = np.zeros(m)
    for r in range(nc):
        v = lam_u[r]
        if v != 0.0:
            for a in range(m):
                lam[a] += R[r, a] * v
    nu_plus = np.zeros(q)
    nu_minus = np.zeros(q)
    L = limited.size
    for k in range(L):
        j = limited[k]
        nu_plus[j] = lam_u[nc + k] / scale[j]
        nu_minus[j] = lam_u[nc + L + k] / scale[j]
    return lam, nu_plus, nu_minus
