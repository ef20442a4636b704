"""The barrier function V of Eqs. (13)–(19) and the pieces of its Newton minimisation.

Shared by the qualitative test (Algorithm 2, :mod:`prehensile.force_closure`) and the
quantitative index (Section 4, :mod:`prehensile.quality`). Everything here works on a batch of
grasps of the same shape: B grasps, n contacts, k force components per contact (padded with
zero rows to the largest contact), h controllable internal forces.

Each contact force is written in *cone coordinates* u_i = D_i p_i = D_i E_i y, with D_i the
diagonal of :attr:`prehensile.Contact.norm_weights` (identity but for a soft finger's
torsional moment). Since D_i n̄_i = n̄_i, every constraint of the paper takes the form of
Eq. (14) in u_i:

    σ_{i,j} = α_{i,j} ‖S_j u_i‖ + β_{i,j} n̄_iᵀ u_i + γ_{i,j} < 0,

friction (α_i, −1, 0) (Eq. 11), minimum normal force (0, −1, f_min) (Eq. 13) and, for the
index of Section 4, maximum force (1, 0, −f_max) with S_j the force components.

The norm ‖u‖ has a kink at u = 0 where its Hessian (Eq. 19) divides by ‖u‖: it is replaced
by ‖u‖_ε = √(‖u‖² + ε²). That is convex, never smaller than ‖u‖ (so a point that satisfies
the smoothed friction constraint satisfies the true one), and keeps the Hessian finite.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def barrier_coefficients(kappa: float) -> tuple[float, float, float]:
    """The coefficients a, b, c of Lemma 3 for the continuation outside Ω^κ.

    V(σ) = 1/(2σ²) for σ < −κ and aσ² + bσ + c for σ ≥ −κ is twice continuously
    differentiable at σ = −κ exactly when the quadratic is the second-order Taylor polynomial
    of 1/(2σ²) there: value 1/(2κ²), slope 1/κ³, curvature 3/κ⁴. Solving 2a = 3/κ⁴,
    −2aκ + b = 1/κ³ and aκ² − bκ + c = 1/(2κ²) gives a = 3/(2κ⁴), b = 4/κ³, c = 3/κ².
    """
    return 1.5 / kappa**4, 4.0 / kappa**3, 3.0 / kappa**2


def barrier(sigma: FloatArray, kappa: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """V(σ), V'(σ) and V''(σ) of Eq. (15), elementwise.

    Written as the Taylor expansion about z = min(σ, −κ) with excess e = σ − z ≥ 0: inside
    Ω^κ (e = 0) it is 1/(2σ²) exactly, outside it is the quadratic of Lemma 3, with no
    branches and no division by a σ near 0.
    """
    z = np.minimum(sigma, -kappa)
    e = sigma - z
    inv = 1.0 / z
    i2 = inv * inv
    i3 = i2 * inv
    i4 = i2 * i2
    value = 0.5 * i2 - i3 * e + 1.5 * i4 * e * e
    slope = 3.0 * i4 * e - i3
    curvature = 3.0 * i4
    return value, slope, curvature


@dataclass(frozen=True, eq=False)
class ConeArrays:
    """Per-contact cone data and force maps of B grasps with the same contact layout.

    Attributes:
        E: (B, n, k, h) p-space blocks E_i (rows of E), zero-padded to k rows.
        M: (B, n, k, h) cone-coordinate blocks M_i = D_i E_i.
        N: (B, n, h) normal-force rows n̄_iᵀ M_i (u_n,i = N_i y).
        axis: (B, n, k) cone axes n̄_i, zero-padded.
        weights: (B, n, k) diagonals of D_i, padded with ones.
        alpha: (B, n) the α_i of Eq. (11) (0 for frictionless contacts).
        mu: (B, n) Coulomb coefficients μ_i (unused for frictionless contacts).
        frictionless: (n,) True for frictionless contacts (one force component).
        force_mask: (n, k) True for force components (False for torsion and padding), or
            None when no contact is a soft finger.
        norm_factor: (B, n) bound on ‖p_i‖ / n̄ᵀp_i over the cone: 1/(α_i min D_i), 1 for
            frictionless contacts (used by the dual bound).
    """

    E: FloatArray
    M: FloatArray
    N: FloatArray
    axis: FloatArray
    weights: FloatArray
    alpha: FloatArray
    mu: FloatArray
    frictionless: NDArray[np.bool_]
    force_mask: NDArray[np.bool_] | None
    norm_factor: FloatArray

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(B, n, k, h)."""
        B, n, k, h = self.M.shape
        return B, n, k, h

    def take(self, index: NDArray[np.intp]) -> ConeArrays:
        """The sub-batch of the grasps in ``index``."""
        return ConeArrays(
            self.E[index],
            self.M[index],
            self.N[index],
            self.axis[index],
            self.weights[index],
            self.alpha[index],
            self.mu[index],
            self.frictionless,
            self.force_mask,
            self.norm_factor[index],
        )


class Point(NamedTuple):
    """V and the constraint values at a batch of points y (no derivatives)."""

    y: FloatArray  # (B, h)
    u: FloatArray  # (B, n, k) cone coordinates
    un: FloatArray  # (B, n) normal forces n̄ᵀu
    s: FloatArray  # (B, n) smoothed ‖u‖_ε
    sF: FloatArray | None  # (B, n) smoothed norm of the force part (max constraint only)
    sigma: FloatArray  # (B, n, J) constraint values, J = 2 (friction, min) or 3 (+ max)
    value: FloatArray  # (B, n, J) barrier terms V_ij
    V: FloatArray  # (B,)


def evaluate(
    c: ConeArrays,
    y: FloatArray,
    f_min: FloatArray,
    kappa: float,
    eps: FloatArray,
    f_max: FloatArray | None = None,
) -> Point:
    """V(0, y) of Eq. (16) (V̄ of Section 4 when ``f_max`` is given) at y (B, h)."""
    B, n, k, h = c.M.shape
    u = np.matmul(c.M.reshape(B, n * k, h), y[:, :, None]).reshape(B, n, k)
    un = np.einsum("bnh,bh->bn", c.N, y)
    s = np.sqrt(np.einsum("bnk,bnk->bn", u, u) + eps * eps)
    parts = [c.alpha * s - un, f_min - un]  # Eq. (11), Eq. (13)
    sF = None
    if f_max is not None:
        if c.force_mask is None:
            sF = s
        else:
            uF = u * c.force_mask
            sF = np.sqrt(np.einsum("bnk,bnk->bn", uF, uF) + eps * eps)
        parts.append(sF - f_max)  # Section 4: ‖p_i‖ ≤ f_max
    sigma = np.stack(parts, axis=-1)
    value, _, _ = barrier(sigma, kappa)
    return Point(y, u, un, s, sF, sigma, value, value.sum(axis=(1, 2)))


class Derivatives(NamedTuple):
    """Gradient and a square-root factor of the Hessian of V at a batch of points."""

    grad: FloatArray  # (B, h), Eq. (17)
    R: FloatArray  # (B, L, h) with RᵀR the Hessian of Eq. (19)
    r: FloatArray  # (B, L) with Rᵀr = grad
    slope: FloatArray  # (B, n, J) V'_ij, the weights of the dual certificate


def derivatives(c: ConeArrays, pt: Point, kappa: float) -> Derivatives:
    """Gradient (Eqs. 17–18) and Hessian (Eq. 19) of V, the Hessian as a factor RᵀR.

    The Hessian is a sum of rank-one terms V''_ij ∇σ_ij ∇σ_ijᵀ and of curvature terms
    V'_ij ∇²σ_ij with ∇²σ = α Mᵀ(I − ûûᵀ)M/‖u‖_ε (Eq. 19). Each is a Gram matrix, so the
    rows √V''_ij ∇σ_ijᵀ and √(V'_ij α/‖u‖_ε) (I − βûûᵀ) M (the square root of I − ûûᵀ)
    stack into R with RᵀR = ∂²V/∂y². Solving the Newton system by QR of R costs the square
    root of the Hessian's condition number, which reaches (|σ|/κ)⁴ when some constraints sit
    in the steep quadratic continuation while others are far inside their barrier.
    """
    B, h = c.M.shape[0], c.M.shape[3]
    _, slope, curv = barrier(pt.sigma, kappa)
    uh = pt.u / pt.s[:, :, None]
    A = np.einsum("bnkh,bnk->bnh", c.M, uh)  # M_iᵀ û_i, Eq. (18)
    F = c.alpha[:, :, None] * A - c.N  # ∇σ_f
    w = slope[:, :, 1]
    grad = np.einsum("bn,bnh->bh", slope[:, :, 0], F) - np.einsum("bn,bnh->bh", w, c.N)
    root = np.sqrt(curv)
    rows = [root[:, :, 0, None] * F, -root[:, :, 1, None] * c.N]
    rhs = [slope[:, :, 0] / root[:, :, 0], slope[:, :, 1] / root[:, :, 1]]
    bend = slope[:, :, 0] * c.alpha / pt.s
    J = pt.sigma.shape[2]
    if J == 3 and c.force_mask is None:
        # The maximum-force constraint uses the same norm: ∇σ_M = M_iᵀ û_i.
        grad = grad + np.einsum("bn,bnh->bh", slope[:, :, 2], A)
        rows.append(root[:, :, 2, None] * A)
        rhs.append(slope[:, :, 2] / root[:, :, 2])
        bend = bend + slope[:, :, 2] / pt.s
    curvature = [_curvature_rows(c.M, uh, A, bend)]
    if J == 3 and c.force_mask is not None:
        assert pt.sF is not None
        MF = c.M * c.force_mask[None, :, :, None]
        vh = pt.u * c.force_mask / pt.sF[:, :, None]
        AF = np.einsum("bnkh,bnk->bnh", MF, vh)
        grad = grad + np.einsum("bn,bnh->bh", slope[:, :, 2], AF)
        rows.append(root[:, :, 2, None] * AF)
        rhs.append(slope[:, :, 2] / root[:, :, 2])
        curvature.append(_curvature_rows(MF, vh, AF, slope[:, :, 2] / pt.sF))
    # rows with a right-hand side first, then the curvature rows (zero right-hand side)
    rows.extend(curvature)
    R = np.concatenate([r.reshape(B, -1, h) for r in rows], axis=1)
    r = np.concatenate(rhs, axis=1)
    r = np.concatenate([r, np.zeros((B, R.shape[1] - r.shape[1]))], axis=1)
    return Derivatives(grad, R, r, slope)


def _curvature_rows(M: FloatArray, uh: FloatArray, A: FloatArray, coef: FloatArray) -> FloatArray:
    """Rows √coef (I − βûûᵀ) M_i with (I − βûûᵀ)² = I − ûûᵀ (‖û‖ < 1 by the smoothing)."""
    q = np.einsum("bnk,bnk->bn", uh, uh)
    # β = (1 − √(1 − q))/q, written as 1/(1 + √(1 − q)) to stay exact as q → 0.
    beta = 1.0 / (1.0 + np.sqrt(np.maximum(1.0 - q, 0.0)))
    root = np.sqrt(np.maximum(coef, 0.0))
    return root[:, :, None, None] * (M - (beta[:, :, None] * uh)[:, :, :, None] * A[:, :, None, :])


def newton_step(
    d: Derivatives, regularisation: float
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """The Newton direction −H⁻¹∇V (Eq. 22) and the decrement ∇Vᵀ H⁻¹ ∇V, by QR of R.

    A Levenberg term ``regularisation`` · ‖R‖ I is appended to R: it keeps the triangular
    factor invertible when V is nearly flat in some direction (a hand that cannot load a
    contact) and limits steps along directions of vanishing curvature.

    Returns:
        Direction (B, h), decrement (B,), and a mask of grasps whose step is finite.
    """
    L, h = d.R.shape[1:]
    scale = np.sqrt(np.einsum("blh,blh->b", d.R, d.R)) + np.finfo(float).tiny
    reg = (regularisation * scale)[:, None, None] * np.eye(h)[None]
    Q, T = np.linalg.qr(np.concatenate([d.R, reg], axis=1))
    qr_ = np.einsum("blh,bl->bh", Q[:, :L], d.r)
    ok = np.all(np.isfinite(T), axis=(1, 2)) & np.all(np.isfinite(qr_), axis=1)
    diag = np.abs(np.diagonal(T, axis1=1, axis2=2))
    ok &= np.all(diag > 0, axis=1)
    T = np.where(ok[:, None, None], T, np.eye(h)[None])
    step = -np.linalg.solve(T, np.where(ok[:, None], qr_, 0.0)[:, :, None])[:, :, 0]
    decrement = np.einsum("bh,bh->b", qr_, qr_)
    return step, decrement, ok
