"""The barrier function V of Eqs. (13)–(19) and the pieces of its Newton minimisation.

The vectorised form used by the quantitative index (Section 4, :mod:`prehensile.quality`);
the qualitative test (Algorithm 2) runs the same formulas compiled, grasp by grasp
(:mod:`prehensile._newton`), on the :class:`ConeArrays` built here. Everything here works on a
batch of grasps of the same shape: B grasps, n contacts, k force components per contact (padded with
zero rows to the largest contact), h controllable internal forces.

Each contact force is written in *cone coordinates* u_i = D_i p_i = D_i E_i y, with D_i the
diagonal of :attr:`prehensile.Contact.norm_weights` (identity but for a soft finger's
torsional moment). Since D_i n̄_i = n̄_i, every constraint of the paper takes the form of
Eq. (14) in u_i:

    σ_{i,j} = α_{i,j} ‖S_j u_i‖ + β_{i,j} n̄_iᵀ u_i + γ_{i,j} < 0,

friction (α_i, −1, 0) (Eq. 11), minimum normal force (0, −1, f_min) (Eq. 13) and, for the
index of Section 4, maximum force (1, 0, −f_max) with S_j the force components.

Constraint values are laid out as (B, J·n): the n friction constraints, then the n minimum-
force constraints, then (Section 4) the n maximum-force constraints.

The norm ‖u‖ has a kink at u = 0 where its Hessian (Eq. 19) divides by ‖u‖: it is replaced
by ‖u‖_ε = √(‖u‖² + ε²). That is convex, never smaller than ‖u‖ (so a point that satisfies
the smoothed friction constraint satisfies the true one), and keeps the Hessian finite.

Cost notes (3 contacts, measured): the per-call overhead of numpy dominates, so
:func:`evaluate` uses one matmul for u and the normal forces together, and
:func:`barrier_value` is a value-only barrier for line searches.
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
    Ω^κ (e = 0) it is 1/(2σ²) exactly, outside it is the quadratic of Lemma 3 (which *is*
    that expansion, see :func:`barrier_coefficients`), with no branches and no division by
    a σ near 0. With w = e/z ≤ 0: V = (1/2 − w + 3w²/2)/z², V' = (3w − 1)/z³, V'' = 3/z⁴.
    """
    z = np.minimum(sigma, -kappa)
    inv = 1.0 / z
    w = (sigma - z) * inv
    i2 = inv * inv
    value = i2 * (0.5 + w * (1.5 * w - 1.0))
    slope = i2 * inv * (3.0 * w - 1.0)
    return value, slope, 3.0 * i2 * i2


def barrier_value(sigma: FloatArray, kappa: float) -> FloatArray:
    """V(σ) of Eq. (15) only (the line search needs no derivatives)."""
    z = np.minimum(sigma, -kappa)
    inv = 1.0 / z
    w = (sigma - z) * inv
    value: FloatArray = inv * inv * (0.5 + w * (1.5 * w - 1.0))
    return value


# not frozen: a frozen dataclass's __init__ sets each field through object.__setattr__
# (~0.4 µs each), and one is built per force_closure call; treat instances as read-only
@dataclass(eq=False)
class ConeArrays:
    """Per-contact cone data and force maps of B grasps with the same contact layout.

    Attributes:
        E: (B, n, k, h) p-space blocks E_i (rows of E), zero-padded to k rows.
        M: (B, n, k, h) cone-coordinate blocks M_i = D_i E_i.
        N: (B, n, h) normal-force rows n̄_iᵀ M_i (u_n,i = N_i y).
        MN: (B, n (k + 1), h): M_i with N_i appended to each block, so one matmul gives u
            and the normal forces.
        axis: (B, n, k) cone axes n̄_i, zero-padded.
        weights: (B, n, k) diagonals of D_i, padded with ones.
        alpha: (B, n) the α_i of Eq. (11) (0 for frictionless contacts).
        mu: (B, n) Coulomb coefficients μ_i (unused for frictionless contacts).
        frictionless: (n,) True for frictionless contacts (one force component).
        force_mask: (n, k) True for force components (False for torsion and padding), or
            None when no contact is a soft finger.
        norm_factor: (B, n) bound on ‖p_i‖ / n̄ᵀp_i over the cone: 1/(α_i min D_i), 1 for
            frictionless contacts (used by the dual bound).
        mu_eff: (B, n) μ_i, 1 for frictionless contacts (their constraint f_n ≥ t), 1 where
            μ_i = 0 (see ``zero_mu``).
        zero_mu: (B,) True when a contact with friction has μ = 0 (empty cone interior).
        factor: (B,) max_i norm_factor, the ‖p‖ bound of the general dual bound.
        Y: (B,) the ‖p‖ bound of the strict dual bound (``force_closure.dual_bound``).
    """

    E: FloatArray
    M: FloatArray
    N: FloatArray
    MN: FloatArray
    axis: FloatArray
    weights: FloatArray
    alpha: FloatArray
    mu: FloatArray
    frictionless: NDArray[np.bool_]
    force_mask: NDArray[np.bool_] | None
    norm_factor: FloatArray
    mu_eff: FloatArray
    zero_mu: NDArray[np.bool_]
    factor: FloatArray
    Y: FloatArray

    @classmethod
    def build(
        cls,
        E: FloatArray,
        M: FloatArray,
        axis: FloatArray,
        weights: FloatArray,
        alpha: FloatArray,
        mu: FloatArray,
        frictionless: NDArray[np.bool_],
        force_mask: NDArray[np.bool_] | None,
        norm_factor: FloatArray,
    ) -> ConeArrays:
        """Assemble the arrays, deriving N, MN and the bound constants."""
        B, n, k, h = M.shape
        N = np.matmul(axis[:, :, None, :], M)[:, :, 0, :]
        MN = np.concatenate([M, N[:, :, None, :]], axis=2).reshape(B, n * (k + 1), h)
        mu_eff = np.where(frictionless, 1.0, mu)
        zero_mu = np.any(mu_eff <= 0, axis=1)
        mu_eff = np.where(mu_eff > 0, mu_eff, 1.0)
        inv_d = norm_factor * np.where(frictionless, 1.0, alpha)  # 1 / min D_i
        Y = ((1 + mu_eff) * inv_d).max(axis=1) * (1 + 2 * (1 / mu_eff).sum(axis=1))
        Y = Y + n * inv_d.max(axis=1)
        return cls(
            E,
            M,
            N,
            MN,
            axis,
            weights,
            alpha,
            mu,
            frictionless,
            force_mask,
            norm_factor,
            mu_eff,
            zero_mu,
            norm_factor.max(axis=1),
            Y,
        )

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
            self.MN[index],
            self.axis[index],
            self.weights[index],
            self.alpha[index],
            self.mu[index],
            self.frictionless,
            self.force_mask,
            self.norm_factor[index],
            self.mu_eff[index],
            self.zero_mu[index],
            self.factor[index],
            self.Y[index],
        )


class Point(NamedTuple):
    """V and the constraint values at a batch of points y (no derivatives)."""

    y: FloatArray  # (B, h)
    u: FloatArray  # (B, n, k) cone coordinates
    un: FloatArray  # (B, n) normal forces n̄ᵀu
    s: FloatArray  # (B, n) smoothed ‖u‖_ε
    sF: FloatArray | None  # (B, n) smoothed norm of the force part (max constraint only)
    sigma: FloatArray  # (B, J n) constraint values: friction, minimum (, maximum) force
    V: FloatArray  # (B,)


def evaluate(
    c: ConeArrays,
    y: FloatArray,
    f_min: FloatArray,
    kappa: float,
    eps2: FloatArray,
    f_max: FloatArray | None = None,
) -> Point:
    """V(0, y) of Eq. (16) (V̄ of Section 4 when ``f_max`` is given) at y (B, h).

    Args:
        c: The cone arrays.
        y: (B, h) internal-force coordinates.
        f_min: (B, n) minimum normal forces of Eq. (13).
        kappa: κ of Eq. (15).
        eps2: (B, n) squared smoothing ε² of the norm.
        f_max: (B, n) maximum contact forces of Section 4, or None.
    """
    B, n, k, _ = c.M.shape
    uu = np.matmul(c.MN, y[:, :, None]).reshape(B, n, k + 1)
    u = uu[:, :, :k]
    un = uu[:, :, k]
    s = np.sqrt((u * u).sum(axis=2) + eps2)
    parts = [c.alpha * s - un, f_min - un]  # Eq. (11), Eq. (13)
    sF = None
    if f_max is not None:
        if c.force_mask is None:
            sF = s
        else:
            uF = u * c.force_mask
            sF = np.sqrt((uF * uF).sum(axis=2) + eps2)
        parts.append(sF - f_max)  # Section 4: ‖p_i‖ ≤ f_max
    sigma = np.concatenate(parts, axis=1)
    V = barrier_value(sigma, kappa).sum(axis=1)
    return Point(y, u, un, s, sF, sigma, V)


class Derivatives(NamedTuple):
    """Gradient and a square-root factor of the Hessian of V at a batch of points."""

    grad: FloatArray  # (B, h), Eq. (17)
    R: FloatArray  # (B, L, h) with RᵀR the Hessian of Eq. (19)
    r: FloatArray  # (B, L) with Rᵀr = grad
    slope: FloatArray  # (B, J n) V'_ij, the weights of the dual certificate


def derivatives(c: ConeArrays, pt: Point, kappa: float) -> Derivatives:
    """Gradient (Eqs. 17–18) and Hessian (Eq. 19) of V, the Hessian as a factor RᵀR.

    The Hessian is a sum of rank-one terms V''_ij ∇σ_ij ∇σ_ijᵀ and of curvature terms
    V'_ij ∇²σ_ij with ∇²σ = α Mᵀ(I − ûûᵀ)M/‖u‖_ε (Eq. 19). Each is a Gram matrix, so the
    rows √V''_ij ∇σ_ijᵀ and √(V'_ij α/‖u‖_ε) (I − βûûᵀ) M (the square root of I − ûûᵀ)
    stack into R with RᵀR = ∂²V/∂y². Solving the Newton system by QR of R costs the square
    root of the Hessian's condition number, which reaches (|σ|/κ)⁴ when some constraints sit
    in the steep quadratic continuation while others are far inside their barrier.
    """
    B, n, _, h = c.M.shape
    J = pt.sigma.shape[1] // n
    _, slope, curv = barrier(pt.sigma, kappa)
    root = np.sqrt(curv)
    uh = pt.u / pt.s[:, :, None]
    A = np.matmul(uh[:, :, None, :], c.M)[:, :, 0, :]  # M_iᵀ û_i, Eq. (18)
    F = c.alpha[:, :, None] * A - c.N  # ∇σ_f
    sf, sm = slope[:, :n], slope[:, n : 2 * n]
    grad = np.matmul(sf[:, None, :], F)[:, 0] - np.matmul(sm[:, None, :], c.N)[:, 0]
    rows = [root[:, :n, None] * F, -root[:, n : 2 * n, None] * c.N]
    bend = sf * c.alpha / pt.s
    curvature = []
    if J == 3:
        sM = slope[:, 2 * n :]
        if c.force_mask is None:
            # The maximum-force constraint uses the same norm: ∇σ_M = M_iᵀ û_i.
            grad = grad + np.matmul(sM[:, None, :], A)[:, 0]
            rows.append(root[:, 2 * n :, None] * A)
            bend = bend + sM / pt.s
        else:
            assert pt.sF is not None
            MF = c.M * c.force_mask[None, :, :, None]
            vh = pt.u * c.force_mask / pt.sF[:, :, None]
            AF = np.matmul(vh[:, :, None, :], MF)[:, :, 0, :]
            grad = grad + np.matmul(sM[:, None, :], AF)[:, 0]
            rows.append(root[:, 2 * n :, None] * AF)
            curvature.append(_curvature_rows(MF, vh, AF, sM / pt.sF))
    # rows with a right-hand side first, then the curvature rows (zero right-hand side)
    curvature.insert(0, _curvature_rows(c.M, uh, A, bend))
    R = np.concatenate(rows + [cr.reshape(B, -1, h) for cr in curvature], axis=1)
    r = np.zeros(R.shape[:2])
    r[:, : J * n] = slope / root
    return Derivatives(grad, R, r, slope)


def _curvature_rows(M: FloatArray, uh: FloatArray, A: FloatArray, coef: FloatArray) -> FloatArray:
    """Rows √coef (I − βûûᵀ) M_i with (I − βûûᵀ)² = I − ûûᵀ (‖û‖ < 1 by the smoothing)."""
    q = (uh * uh).sum(axis=2)
    # β = (1 − √(1 − q))/q, written as 1/(1 + √(1 − q)) to stay exact as q → 0.
    beta = 1.0 / (1.0 + np.sqrt(np.maximum(1.0 - q, 0.0)))
    root = np.sqrt(np.maximum(coef, 0.0))
    return root[:, :, None, None] * M - (root * beta)[:, :, None, None] * (
        uh[:, :, :, None] * A[:, :, None, :]
    )
