"""The quality index's gradient at its minimiser ȳ, compiled with numba: one call per grasp.

:func:`gradient` assembles d(1/V̄) for one grasp from the pieces
:mod:`prehensile.quality.index_adjoint` describes (the derivation is the module docstring of
:mod:`prehensile.quality.index_gradient`), element by element:

* g = ∇_p Φ(p*) and the explicit normal derivative ∂Φ/∂n_i (:func:`force_gradient`);
* the adjoint vectors of F_hc's derivative, w_g, w_a, M g and λ* (:func:`subspace_adjoint`),
  the least-squares solves with Gᵀ and with A = M J from one-sided Jacobi SVDs
  (:mod:`prehensile.numerics.dense_kernel`), B = NᵀCN by Gauss–Jordan;
* G's bilinear form's gradient w.r.t. the contact points and normals, the compliance
  adjoints of a stiffness model, the tangential projection of the normals' gradient and the
  contraction with a motion's derivatives (:func:`gradient`).

A grasp of a few contacts takes a few thousand floating-point operations here, where the
same steps in numpy cost a few dozen calls of several microseconds each.

Conventions (one grasp): p ∈ R^m contact-major (1 component for a frictionless contact, 4 for
a soft finger, ``dim`` otherwise), ``kinds`` per contact :data:`POINT`, :data:`FRICTIONLESS`
or :data:`SOFT`; the cone blocks follow :class:`prehensile.closure.barrier.ConeArrays` (per
contact the k cone coordinates u_i = M_i y = D_i p_i, zero-padded). Tolerances arrive as
arguments so that their names and defaults stay in :mod:`prehensile.numerics.linalg`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .compilation import announce_compilation
from .dense_kernel import inverse, jacobi_svd, right_svd

announce_compilation()

F = NDArray[np.float64]
Ints = NDArray[np.int64]

#: ``kinds`` codes: a point contact with friction, a frictionless contact, a soft finger.
POINT, FRICTIONLESS, SOFT = 0, 1, 2


@njit(cache=True)
def components(kind: int, dim: int) -> int:
    """Force components of one contact: 1 frictionless, 4 soft finger, ``dim`` otherwise."""
    if kind == FRICTIONLESS:
        return 1
    if kind == SOFT:
        return 4
    return dim


@njit(cache=True)
def _slope(x: float, kappa: float) -> float:
    """V'(σ) of Eq. (15): −1/σ³ for σ < −κ, Lemma 3's 2aσ + b beyond (barrier.barrier)."""
    z = min(x, -kappa)
    inv = 1.0 / z
    w = (x - z) * inv
    return inv * inv * inv * (3.0 * w - 1.0)


@njit(cache=True)
def force_gradient(
    M: F, E: F, y: F, axis: F, weights: F, alpha: F, kinds: Ints, fmin: F, fmax: F, eps2: F,
    kappa: float, p: F, g: F, dn: F,
) -> None:  # fmt: skip
    """p* = E y into ``p``, g = ∇_p Φ(p*) into ``g``, ∂Φ/∂n_i at fixed p into ``dn`` (n, dim).

    σ_f = α_i s_i − n̄_iᵀu_i, σ_m = f_min − n̄_iᵀu_i, σ_M = sF_i − f_max with s_i = ‖u_i‖_ε
    and sF_i the force part's, so ∇_u Φ = V'_f (α u/s − n̄) − V'_m n̄ + V'_M F u/sF,
    ∇_p = D ∇_u, and ∂Φ/∂n_i = −(V'_f + V'_m) f_i (0 for a frictionless contact, whose axis
    is its own coordinate).
    """
    m, h = E.shape
    n, k, _ = M.shape
    dim = dn.shape[1]
    for r in range(m):
        acc = 0.0
        for c in range(h):
            acc += E[r, c] * y[c]
        p[r] = acc
    u = np.empty(k)
    start = 0
    for i in range(n):
        size = components(kinds[i], dim)
        q = 0.0
        qF = 0.0
        un = 0.0
        for j in range(k):
            acc = 0.0
            for c in range(h):
                acc += M[i, j, c] * y[c]
            u[j] = acc
            q += acc * acc
            if not (kinds[i] == SOFT and j >= 3):  # a soft finger's torsion is no force
                qF += acc * acc
            un += axis[i, j] * acc
        s = math.sqrt(q + eps2[i])
        sF = math.sqrt(qF + eps2[i])
        slope_f = _slope(alpha[i] * s - un, kappa)
        slope_m = _slope(fmin[i] - un, kappa)
        slope_M = _slope(sF - fmax[i], kappa)
        for j in range(size):
            gu = slope_f * (alpha[i] * u[j] / s - axis[i, j]) - slope_m * axis[i, j]
            if not (kinds[i] == SOFT and j >= 3):
                gu += slope_M * u[j] / sF
            g[start + j] = weights[i, j] * gu
        for j in range(dim):
            dn[i, j] = 0.0 if kinds[i] == FRICTIONLESS else -(slope_f + slope_m) * u[j]
        start += size


@njit(cache=True)
def _product(A: F, B: F, transpose: bool) -> F:
    """A B, or Aᵀ B when ``transpose`` (small matrices: plain loops, any layout)."""
    rows = A.shape[1] if transpose else A.shape[0]
    inner = A.shape[0] if transpose else A.shape[1]
    cols = B.shape[1]
    out = np.zeros((rows, cols))
    for i in range(rows):
        for t in range(inner):
            a = A[t, i] if transpose else A[i, t]
            if a != 0.0:
                for j in range(cols):
                    out[i, j] += a * B[t, j]
    return out


@njit(cache=True)
def _times(A: F, x: F, transpose: bool) -> F:
    """A x, or Aᵀ x when ``transpose``."""
    rows = A.shape[1] if transpose else A.shape[0]
    inner = A.shape[0] if transpose else A.shape[1]
    out = np.zeros(rows)
    for i in range(rows):
        acc = 0.0
        for t in range(inner):
            acc += (A[t, i] if transpose else A[i, t]) * x[t]
        out[i] = acc
    return out


@njit(cache=True)
def transpose_solve(G: F, rhs: F, rank_rtol: float, tiny: float) -> F:
    """W = (Gᵀ)⁺ rhs, the least-squares solutions of Gᵀ W = rhs (G: d x m, rhs: m x c).

    With Gᵀ = U Σ Vᵀ (one-sided Jacobi on Gᵀ's d columns, :func:`jacobi_svd`),
    (Gᵀ)⁺ = V Σ⁻¹ Uᵀ = Σ_j v_j v_jᵀ G / σ_j² over the σ_j above ``rank_rtol`` σ_max.
    """
    d = G.shape[0]
    c = rhs.shape[1]
    V = np.empty((d, d))
    sv = np.empty(d)
    jacobi_svd(G.T.copy(), V, sv)
    Gr = _product(G, rhs, False)  # (d, c)
    W = np.zeros((d, c))
    threshold = rank_rtol * max(sv[0], tiny) if d else 0.0
    for j in range(d):
        if not sv[j] > threshold:
            break
        inv2 = 1.0 / (sv[j] * sv[j])
        for col in range(c):
            acc = 0.0
            for r in range(d):
                acc += V[r, j] * Gr[r, col]
            acc *= inv2
            for r in range(d):
                W[r, col] += acc * V[r, j]
    return W


@njit(cache=True)
def subspace_adjoint(
    G: F, N: F, J: F, C: F, h: int, defective: bool, g: F, p: F, rank_rtol: float, tiny: float
) -> tuple[F, F, F, F]:
    """(w_g, w_a, M g, λ*) of gᵀ dP p* = −w_gᵀ dG p* − w_aᵀ dG Mg − (Mg)ᵀ dC p* + (Mg)ᵀ dJ λ*.

    Not ``defective`` (F = N(G), or a given E carried with it): M g = 0, w_a = 0, λ* empty
    and Gᵀ w_g = g. Otherwise, with N the basis of N(G) (m x h0) and B = NᵀCN:
    [M J, M g] = N B⁻¹ Nᵀ [J, g], λ* = (M J)⁺ p* at rank h, Gᵀ w_g = g − C M g and
    Gᵀ w_a = J λ* − C p*.
    """
    d, m = G.shape
    if not defective:
        rhs = np.empty((m, 1))
        rhs[:, 0] = g
        W = transpose_solve(G, rhs, rank_rtol, tiny)
        return W[:, 0].copy(), np.zeros(d), np.zeros(m), np.zeros(0)
    q = J.shape[1]
    B = _product(N, _product(C, N, False), True)
    Jg = np.empty((m, q + 1))
    Jg[:, :q] = J
    Jg[:, q] = g
    X = _product(inverse(B), _product(N, Jg, True), False)  # B⁻¹ Nᵀ [J, g]
    MJg = _product(N, X, False)
    A = MJg[:, :q].copy()
    Mg = MJg[:, q].copy()
    V = np.empty((q, q))
    sv = np.empty(q)
    right_svd(A, V, sv)
    Atp = _times(A, p, True)
    lam = np.zeros(q)
    for j in range(min(h, q)):
        acc = 0.0
        for r in range(q):
            acc += V[r, j] * Atp[r]
        acc /= sv[j] * sv[j]
        for r in range(q):
            lam[r] += acc * V[r, j]
    rhs = np.empty((m, 2))
    rhs[:, 0] = g - _times(C, Mg, False)
    rhs[:, 1] = _times(J, lam, False) - _times(C, p, False)
    W = transpose_solve(G, rhs, rank_rtol, tiny)
    return W[:, 0].copy(), W[:, 1].copy(), Mg, lam


@njit(cache=True)
def grasp_matrix_adjoint(
    points: F, normals: F, origin: F, kinds: Ints, w: F, v: F, grad_r: F, grad_n: F
) -> None:
    """Add ∇ of wᵀ G v w.r.t. each contact point and normal (Eq. 7) to grad_r, grad_n.

    Per contact, f its force (v_i, or λ n for a frictionless contact's λ) and w = (w_f; w_m):
    ∇_c = f × w_m, ∇_n = λ (w_f + w_m × (c − o)) for a frictionless contact, τ w_m for a soft
    finger's torsion τ, 0 for a point contact with friction. In the plane the moment is
    (c − o) × f = r_x f_y − r_y f_x, w = (w_x, w_y, w_z).
    """
    n, dim = points.shape
    f = np.empty(dim)
    r = np.empty(dim)
    start = 0
    for i in range(n):
        kind = kinds[i]
        lam = v[start]
        for a in range(dim):
            f[a] = lam * normals[i, a] if kind == FRICTIONLESS else v[start + a]
            r[a] = points[i, a] - origin[a]
        if dim == 3:
            wm0, wm1, wm2 = w[3], w[4], w[5]
            grad_r[i, 0] += f[1] * wm2 - f[2] * wm1
            grad_r[i, 1] += f[2] * wm0 - f[0] * wm2
            grad_r[i, 2] += f[0] * wm1 - f[1] * wm0
            if kind == FRICTIONLESS:
                grad_n[i, 0] += lam * (w[0] + wm1 * r[2] - wm2 * r[1])
                grad_n[i, 1] += lam * (w[1] + wm2 * r[0] - wm0 * r[2])
                grad_n[i, 2] += lam * (w[2] + wm0 * r[1] - wm1 * r[0])
            elif kind == SOFT:
                tau = v[start + 3]
                grad_n[i, 0] += tau * wm0
                grad_n[i, 1] += tau * wm1
                grad_n[i, 2] += tau * wm2
        else:
            wz = w[2]
            grad_r[i, 0] += wz * f[1]
            grad_r[i, 1] -= wz * f[0]
            if kind == FRICTIONLESS:
                grad_n[i, 0] += lam * (w[0] - wz * r[1])
                grad_n[i, 1] += lam * (w[1] + wz * r[0])
        start += components(kind, dim)


@njit(cache=True)
def gradient(
    M: F, E: F, y: F, axis: F, weights: F, alpha: F, kinds: Ints, fmin: F, fmax: F, eps2: F,
    kappa: float, V: float, G: F, N: F, J: F, C: F, h: int, defective: bool, points: F,
    normals: F, origin: F, stiffness_model: bool, contact_coef: float, joint_inv: F,
    d_points: F, d_normals: F, d_J: F, rank_rtol: float, tiny: float,
) -> tuple[F, F, F, F, bool]:  # fmt: skip
    """d(1/V̄) at ȳ of one grasp: (positions, tangential normals, J, parameters, finite).

    Args:
        M: (n, k, h) cone blocks M_i = D_i E_i (zero-padded).
        E: (m, h) the basis of F_hc that ȳ is expressed in.
        y: (h,) ȳ.
        axis: (n, k) cone axes n̄_i.
        weights: (n, k) diagonals of D_i.
        alpha: (n,) α_i of Eq. (11).
        kinds: (n,) :data:`POINT`, :data:`FRICTIONLESS` or :data:`SOFT`.
        fmin: (n,) minimum normal forces.
        fmax: (n,) maximum forces.
        eps2: (n,) squared smoothing of the norms.
        kappa: κ of Eq. (15).
        V: V̄(ȳ) (d(1/V̄) = −dV̄ / V̄²).
        G: (d, m) grasp matrix.
        N: (m, h0) orthonormal basis of N(G).
        J: (m, q) hand Jacobian (q = 0 without one).
        C: (m, m) compliance K⁻¹, read when ``defective``.
        h: dim F_hc.
        defective: F_hc moves with J and C (a grasp with J and h < h0).
        points: (n, dim) contact points.
        normals: (n, dim) unit normals.
        origin: (dim,) object origin.
        stiffness_model: C is a stiffness model's (K moves with the normals and J).
        contact_coef: 1/k_n − 1/k_t of the model's contact compliance.
        joint_inv: (q,) the model's 1/k_q (0 for a rigid joint).
        d_points: (K, n, dim) a motion's d c_i/dθ (K = 0 without a motion).
        d_normals: (K, n, dim) its d n_i/dθ.
        d_J: (K, m, q) its dJ/dθ (zero entries when J does not move).
        rank_rtol: Relative singular-value threshold of rank G.
        tiny: Floor of the threshold's reference.

    Returns:
        (n, dim) d(1/V̄)/dc_i; (n, dim) (I − n nᵀ) d(1/V̄)/dn_i; (m, q) d(1/V̄)/dJ (zero when
        not ``defective``); (K,) d(1/V̄)/dθ; and False when a solve gave a non-finite entry.
    """
    n, dim = points.shape
    m = E.shape[0]
    q = J.shape[1]
    p = np.empty(m)
    g = np.empty(m)
    grad_n = np.empty((n, dim))
    force_gradient(M, E, y, axis, weights, alpha, kinds, fmin, fmax, eps2, kappa, p, g, grad_n)
    w_g, w_a, Mg, lam = subspace_adjoint(G, N, J, C, h, defective, g, p, rank_rtol, tiny)
    grad_r = np.zeros((n, dim))
    grasp_matrix_adjoint(points, normals, origin, kinds, -w_g, p, grad_r, grad_n)
    J_bar = np.zeros((m, q))
    if defective:
        grasp_matrix_adjoint(points, normals, origin, kinds, -w_a, Mg, grad_r, grad_n)
        for r in range(m):
            for c in range(q):
                J_bar[r, c] = Mg[r] * lam[c]
        if stiffness_model:
            # −(M g)ᵀ Ks⁻¹(n) p*: the force block is I/k_t + (1/k_n − 1/k_t) n nᵀ
            start = 0
            for i in range(n):
                if kinds[i] != FRICTIONLESS and contact_coef != 0.0:
                    nf = 0.0
                    na = 0.0
                    for a in range(dim):
                        nf += normals[i, a] * p[start + a]
                        na += normals[i, a] * Mg[start + a]
                    for a in range(dim):
                        grad_n[i, a] -= contact_coef * (nf * Mg[start + a] + na * p[start + a])
                start += components(kinds[i], dim)
            # (M g)ᵀ (J Kq⁻¹ Jᵀ) p*: −[M g (Kq⁻¹Jᵀp*)ᵀ + p* (Kq⁻¹JᵀM g)ᵀ]
            Jp = _times(J, p, True)
            JMg = _times(J, Mg, True)
            for r in range(m):
                for c in range(q):
                    J_bar[r, c] -= Mg[r] * joint_inv[c] * Jp[c] + p[r] * joint_inv[c] * JMg[c]
    scale = -1.0 / (V * V)
    K = d_points.shape[0]
    parameters = np.zeros(K)
    for t in range(K):
        acc = 0.0
        for i in range(n):
            for a in range(dim):
                acc += grad_r[i, a] * d_points[t, i, a] + grad_n[i, a] * d_normals[t, i, a]
        if defective:
            for r in range(m):
                for c in range(q):
                    acc += J_bar[r, c] * d_J[t, r, c]
        parameters[t] = scale * acc
    tangential = np.empty((n, dim))
    finite = True
    for i in range(n):
        along = 0.0
        for a in range(dim):
            along += grad_n[i, a] * normals[i, a]
        for a in range(dim):
            tangential[i, a] = scale * (grad_n[i, a] - along * normals[i, a])
            grad_r[i, a] *= scale
            finite = finite and math.isfinite(grad_r[i, a]) and math.isfinite(tangential[i, a])
    for r in range(m):
        for c in range(q):
            J_bar[r, c] *= scale
            finite = finite and math.isfinite(J_bar[r, c])
    for t in range(K):
        finite = finite and math.isfinite(parameters[t])
    return grad_r, tangential, J_bar, parameters, finite
