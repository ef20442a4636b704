"""The pieces of the quality index's gradient: ∇_p V̄, the F_hc adjoint, G's bilinear form.

:mod:`prehensile.quality.index_gradient` derives the gradient of 1/V̄ (its module docstring
has the derivation); this module computes what it is assembled from, for one grasp at its
minimiser ȳ:

* :func:`force_gradient`: g = ∇_p Φ(p*) of V̄ as a function of the contact forces p
  (p* = E ȳ), and ∂Φ/∂n_i, the explicit dependence on the normals at fixed p;
* :func:`subspace_adjoint`: the vectors w_g, w_a, M g and λ* with which the derivative of
  the subspace F_hc (Eq. 10) contracts to gᵀ dP p*;
* :func:`grasp_matrix_adjoint`: the gradient of wᵀ G v with respect to every contact point
  and normal (Eq. 7), for fixed w and v.

Arrays follow :class:`prehensile.closure.barrier.ConeArrays` for one grasp (per contact the
k cone coordinates u_i = D_i p_i, zero-padded).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..closure.force.layout import layout
from ..closure.force.problem import ForceClosureProblem
from ..model.contact import Contact, skew
from ..numerics.linalg import RANK_RTOL, TINY

FloatArray = NDArray[np.float64]


class ForceGradient(NamedTuple):
    """∇_p Φ at p* and Φ's explicit normal derivative (see :func:`force_gradient`)."""

    g: FloatArray  # (m,) ∇_p Φ(p*)
    normals: FloatArray  # (n, dim) ∂Φ/∂n_i at fixed p (0 for frictionless contacts)
    p: FloatArray  # (m,) p* = E ȳ


def barrier_slope(sigma: FloatArray, kappa: float) -> FloatArray:
    """V'(σ) of Eq. (15): −1/σ³ for σ < −κ, Lemma 3's 2aσ + b beyond (as the kernel's)."""
    z = np.minimum(sigma, -kappa)
    inv = 1.0 / z
    w = (sigma - z) * inv
    out: FloatArray = inv * inv * inv * (3.0 * w - 1.0)
    return out


def force_gradient(
    problem: ForceClosureProblem,
    y: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    kappa: float,
    norm_smoothing: float,
) -> ForceGradient:
    """The gradient g = ∇_p Φ(p*) and ∂Φ/∂n_i at fixed p, Φ(p) = Σ_ij V(σ_ij) of V̄.

    With u_i = D_i p_i, s_i = ‖u_i‖_ε and sF_i = ‖F u_i‖_ε (the force part):
    σ_f = α_i s_i − n̄_iᵀu_i (Eq. 11), σ_m = f_min − n̄_iᵀu_i (Eq. 13),
    σ_M = sF_i − f_max, so ∇_u Φ = V'_f (α u/s − n̄) − V'_m n̄ + V'_M F u/sF and
    ∇_p = D ∇_u. The normals enter Φ only through n̄_iᵀu_i = n_iᵀf_i (f_i the force), so
    ∂Φ/∂n_i = −(V'_f + V'_m) f_i; a frictionless contact's axis is its own coordinate and
    does not move.

    Args:
        problem: The one-grasp problem the index was computed on.
        y: ȳ.
        f_min: (n,) minimum normal forces.
        f_max: (n,) maximum forces.
        kappa: κ of Eq. (15).
        norm_smoothing: ε / f_min of the smoothed norms.
    """
    c = problem.cones
    M, axis, weights, alpha = c.M[0], c.axis[0], c.weights[0], c.alpha[0]
    n, k, _ = M.shape
    fmask = np.ones((n, k)) if c.force_mask is None else c.force_mask.astype(float)
    u = M @ y  # (n, k)
    eps2 = (norm_smoothing * f_min) ** 2
    s = np.sqrt((u * u).sum(axis=1) + eps2)
    uF = u * fmask
    sF = np.sqrt((uF * uF).sum(axis=1) + eps2)
    un = (axis * u).sum(axis=1)
    slope = barrier_slope(np.stack([alpha * s - un, f_min - un, sF - f_max]), kappa)
    gu = (
        slope[0][:, None] * (alpha[:, None] * u / s[:, None] - axis)
        - slope[1][:, None] * axis
        + slope[2][:, None] * uF / sF[:, None]
    )
    lay = layout(problem.models, problem.dim)
    m = problem.E.shape[1]
    g = np.zeros(m + 1)
    g[lay.rows] = weights * gu  # padding lands on the extra entry m
    dim = problem.dim
    dn = -(slope[0] + slope[1])[:, None] * u[:, :dim]
    dn[lay.frictionless] = 0.0
    return ForceGradient(g[:m], dn, problem.E[0] @ y)


class SubspaceAdjoint(NamedTuple):
    """The vectors of gᵀ dP p* = −w_gᵀ dG p* − w_aᵀ dG Mg − (Mg)ᵀ dC p* + (Mg)ᵀ dJ λ*."""

    w_g: FloatArray  # (d,) Gᵀ w_g = g − C M g
    w_a: FloatArray  # (d,) Gᵀ w_a = J λ* − C p*
    Mg: FloatArray  # (m,) M g, M = N (NᵀCN)⁻¹ Nᵀ
    lam: FloatArray  # (q,) λ* = (MJ)⁺ p*


def subspace_adjoint(
    G: FloatArray,
    nullspace: FloatArray,
    J: FloatArray | None,
    C: FloatArray | None,
    h: int,
    g: FloatArray,
    p: FloatArray,
) -> SubspaceAdjoint:
    """The adjoint vectors of the derivative of F_hc = R(M J) along any motion (module doc).

    Args:
        G: d x m grasp matrix.
        nullspace: m x h0 orthonormal basis N of N(G).
        J: m x q hand Jacobian, or None (F_hc = N(G), or a given E carried with N(G)).
        C: m x m compliance K⁻¹ (used with J).
        h: dim F_hc (the rank of M J); h = dim N(G) means F = N(G), which only G moves.
        g: ∇_p Φ(p*), orthogonal to F_hc.
        p: p* ∈ F_hc.
    """
    d, m = G.shape
    # (Gᵀ)⁺ from one SVD of G, for both right-hand sides (rank decided as everywhere)
    U, sG, Vt = np.linalg.svd(G, full_matrices=False)
    r = int(np.count_nonzero(sG > RANK_RTOL * max(float(sG[0]), TINY)))
    U, sG, Vt = U[:, :r], sG[:r], Vt[:r]
    if J is None or C is None or h == nullspace.shape[1]:
        # F = N(G) (or a given E carried with it): M g = 0, only G moves the subspace
        w_g = U @ ((Vt @ g) / sG)
        return SubspaceAdjoint(w_g, np.zeros(d), np.zeros(m), np.zeros(0))
    N = nullspace
    B = N.T @ (C @ N)
    # M J and M g: one solve with the SPD B for both right-hand sides
    X = np.linalg.solve(B, N.T @ np.column_stack([J, g]))
    A = N @ X[:, :-1]
    Mg = N @ X[:, -1]
    UA, sA, VAt = np.linalg.svd(A, full_matrices=False)
    lam = VAt[:h].T @ ((UA[:, :h].T @ p) / sA[:h])
    rhs = np.column_stack([g - C @ Mg, J @ lam - C @ p])
    W = U @ ((Vt @ rhs) / sG[:, None])
    return SubspaceAdjoint(W[:, 0], W[:, 1], Mg, lam)


def grasp_matrix_adjoint(
    contacts: tuple[Contact, ...],
    origin: FloatArray,
    pairs: tuple[tuple[FloatArray, FloatArray], ...],
) -> tuple[FloatArray, FloatArray]:
    """∇ of Σ wᵀ G v over the (w, v) pairs w.r.t. each contact point and normal (Eq. 7).

    Per contact, with f its force (v_i, or λ n for a frictionless contact's λ) and
    w = (w_f; w_m): wᵀG_i v_i = w_fᵀf + w_mᵀ((c − o) × f) (+ w_mᵀn τ for a soft finger's
    torsion τ), so ∇_c = f × w_m, ∇_n = λ (w_f + w_m × (c − o)) for a frictionless contact,
    τ w_m for a soft finger, 0 for a point contact with friction. In the plane the moment is
    (c − o) × f = r_x f_y − r_y f_x.

    Returns:
        (n, dim) gradients w.r.t. the points, and w.r.t. the normals (not projected).
    """
    models = tuple(c.model for c in contacts)
    dim = contacts[0].dim
    lay = layout(models, dim)
    r = np.array([c.position for c in contacts]) - origin
    nrm = np.array([c.normal for c in contacts])
    free = lay.frictionless
    grad_r = np.zeros_like(r)
    grad_n = np.zeros_like(r)
    for w, v in pairs:
        vp = np.append(v, 0.0)[lay.rows]  # (n, k), zero-padded
        f = vp[:, :dim].copy()
        lam = vp[:, 0]
        f[free] = lam[free, None] * nrm[free]
        if dim == 3:
            wf, Sw = w[:3], skew(w[3:])
            grad_r += f @ Sw  # rows f_i × w_m = f_iᵀ S(w_m)
            grad_n[free] += lam[free, None] * (wf - r[free] @ Sw)  # w_m × r = −r × w_m
            if lay.soft.size:
                grad_n[lay.soft] += vp[lay.soft, 3][:, None] * w[3:]
        else:
            wf2, wz = w[:2], float(w[2])
            grad_r += wz * np.column_stack([f[:, 1], -f[:, 0]])
            lever = np.column_stack([-r[free, 1], r[free, 0]])
            grad_n[free] += lam[free, None] * (wf2 + wz * lever)
    return grad_r, grad_n


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """The cross product a × b along the last axis (broadcast), without np.cross's overhead."""
    out: FloatArray = np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )
    return out
