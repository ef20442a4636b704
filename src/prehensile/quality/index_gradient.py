"""The gradient of the quality index 1/V̄ (Section 4) w.r.t. the contacts, or any motion.

Notation: p ∈ R^m the contact forces, Φ(p; θ) = Σ_ij V(σ_ij(p)) the index's barrier as a
function of p (:mod:`prehensile.quality.index`), F = F_hc the controllable internal forces of
Eq. (10) with orthogonal projector P, E an orthonormal basis of F, and

    V̄*(θ) = min_y Φ(E y; θ),   the index 1/V̄*,   p* = E ȳ,   g = ∇_p Φ(p*).

θ is what moves: the contact points c_i and normals n_i, or any parameters through a
:class:`~prehensile.GraspMotion` (a hand's joints: :func:`prehensile.grasp_motion`).

Envelope theorem
    At the minimiser ∇_y V̄ = Eᵀg = 0, so for any smooth basis E(θ) of F(θ)

        dV̄*/dθ = ∂_θ Φ(p*; θ) + gᵀ dE ȳ.

    gᵀ dE ȳ does not depend on the basis: g ⊥ F gives gᵀ = gᵀ(I − P), and
    dP = dE Eᵀ + E dEᵀ gives (I − P) dE Eᵀ = (I − P) dP, so gᵀ dE ȳ = gᵀ(I − P) dE Eᵀ p* =
    gᵀ dP p*. Replacing E by E Q (Q orthogonal) maps ȳ to Qᵀȳ and leaves p*, g and dP,
    hence the gradient, unchanged: only the subspace's derivative dP enters.

The subspace F_hc
    With N an orthonormal basis of N(G), C = K⁻¹ and B = NᵀCN (symmetric positive
    definite), x ∈ F iff x ∈ N(G) and Cx ∈ R(J) + R(Gᵀ), i.e. F = R(A) with

        A = M J,   M = N B⁻¹ Nᵀ = K − KGᵀ(GKGᵀ)⁺GK,

    a matrix that does not depend on the choice of N. For a constant rank h,
    dP = (I − P) dA A⁺ + (A⁺)ᵀ dAᵀ (I − P); since (I − P)p* = 0 and (I − P)g = g,

        gᵀ dP p* = gᵀ dA λ*,   λ* = A⁺ p*,   dA = dM J + M dJ.

    Taking the smooth basis dN = −G⁺ dG N of N(G) (NᵀdN = 0: N stays orthonormal) and
    dB = dNᵀCN + NᵀdC N + NᵀC dN gives, for a = J λ* (so that M a = A λ* = p*),

        gᵀ dM a = −w_gᵀ dG p* − w_aᵀ dG (M g) − (M g)ᵀ dC p*,
        Gᵀ w_g = g − C M g,   Gᵀ w_a = a − C p*,

    both right-hand sides lie in R(Gᵀ) (Nᵀ of each is zero), so w_g and w_a are exact
    solutions. Hence the adjoint form, one set of vectors for every direction:

        gᵀ dP p* = −w_gᵀ dG p* − w_aᵀ dG M g − (M g)ᵀ dC p* + (M g)ᵀ dJ λ*.

    For a non-defective grasp (F = N(G)) M g = N B⁻¹ Nᵀ g = 0 and this is −w_gᵀ dG p*
    with Gᵀ w_g = g. A grasp without J (:meth:`~prehensile.Grasp.from_matrices` with E, or
    with neither J nor E) has F = R(P_N E₀), its E carried by the projector onto the moving
    N(G): the same −w_gᵀ dG p*, w_g the least-squares solution of Gᵀ w = g.

What moves, what is held fixed
    :attr:`QualityGradient.positions` and :attr:`QualityGradient.normals` are the object-
    centric derivatives: the contacts move on the object, the friction coefficients, f_min,
    f_max, κ, the object origin and the hand Jacobian J (the matrix) are held fixed; G
    (Eq. 7) moves with the contacts, and K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ moves with the normals
    through Ks when the stiffness model is anisotropic (a stiffness matrix is constant).
    The normals' gradient is the tangential part (I − n nᵀ)∇: the derivative along the
    tangent plane of the unit sphere, which is also the derivative w.r.t. an unnormalised
    normal (a :class:`~prehensile.Contact` normalises its normal). With a
    :class:`~prehensile.GraspMotion`, :attr:`QualityGradient.parameters` is the derivative
    along its k parameters, J moving as the motion says (and K with it, through J Kq⁻¹ Jᵀ,
    for a stiffness model).

Non-prehensile grasps (h = 0, or some σ ≥ 0 at ȳ, the index ≤ κ²/3) have no useful
gradient: the result says so (``differentiable=False`` and the reason) instead of a number.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..closure.force.problem import ForceClosureProblem
from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..model.motion_adjoint import check_motion, checked_compliance
from ..model.stiffness import Stiffness
from ..numerics.jsonable import jsonable
from ..numerics.validation import summary
from ..results import CertificateCheck
from .index import QualityResult, quality_index
from .index_adjoint import index_adjoint
from .index_settings import QualitySettings

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class QualityGradient:
    """The quality index 1/V̄ of one grasp and its derivatives.

    Attributes:
        value: 1/V̄(ȳ), the index (that of :func:`~prehensile.quality_index`).
        differentiable: False for a grasp with no useful gradient (``reason`` says why);
            the derivatives are then None.
        reason: Why the index is not differentiable here ("" when it is).
        positions: (n, dim) d(1/V̄)/d c_i, the contact points moving on the object (J, the
            friction and the limits fixed: module docstring).
        normals: (n, dim) the tangential part of d(1/V̄)/d n_i, (I − n nᵀ)∇.
        jacobian: (m, q) d(1/V̄)/dJ (contacts fixed; K moves with J for a stiffness
            model), or None for a grasp without J.
        parameters: (k,) d(1/V̄)/dθ along the motion's parameters, or None without one.
        parameter_names: The motion's parameter names (empty without one).
        quality: The :class:`~prehensile.QualityResult` at ȳ.
    """

    value: float
    differentiable: bool
    reason: str
    positions: FloatArray | None
    normals: FloatArray | None
    jacobian: FloatArray | None
    parameters: FloatArray | None
    parameter_names: tuple[str, ...] = ()
    quality: QualityResult | None = field(default=None, repr=False)

    @property
    def status(self) -> Literal["differentiable", "not_differentiable"]:
        """``"differentiable"`` when the derivatives are given, else ``"not_differentiable"``."""
        return "differentiable" if self.differentiable else "not_differentiable"

    def check(self) -> CertificateCheck:
        """The index's own check: the gradient rests on ȳ being the minimiser (envelope)."""
        if self.quality is None:
            return CertificateCheck(False, "none", "no quality result to check")
        return self.quality.check()

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (numbers, lists, strings; non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "value": self.value,
                "differentiable": self.differentiable,
                "reason": self.reason,
                "positions": self.positions,
                "normals": self.normals,
                "jacobian": self.jacobian,
                "parameters": self.parameters,
                "parameter_names": list(self.parameter_names),
            }
        )
        return out


@dataclass(frozen=True, eq=False)
class QualityGradientBatch:
    """Gradients of a batch of grasps with one contact layout, stacked.

    Entries of a grasp that is not differentiable are zero; read them where
    ``differentiable`` is True (each grasp's ``reason`` is in ``items``).

    Attributes:
        values: (B,) the indices 1/V̄.
        differentiable: (B,) True where the derivatives are given.
        positions: (B, n, dim) d(1/V̄)/d c_i.
        normals: (B, n, dim) tangential d(1/V̄)/d n_i.
        parameters: (B, k) along each grasp's motion, or None without motions.
        items: The per-grasp :class:`QualityGradient` results.
    """

    values: FloatArray
    differentiable: NDArray[np.bool_]
    positions: FloatArray
    normals: FloatArray
    parameters: FloatArray | None
    items: tuple[QualityGradient, ...] = field(repr=False)

    def __len__(self) -> int:
        return len(self.items)


def quality_gradient(
    grasp: Grasp,
    f_min: float | ArrayLike | None = None,
    f_max: float | ArrayLike | None = None,
    kappa: float | None = None,
    *,
    motion: GraspMotion | None = None,
    stiffness: ArrayLike | Stiffness | None = None,
    y0: ArrayLike | Any | None = None,
    settings: QualitySettings | None = None,
) -> QualityGradient:
    """The index 1/V̄ of Section 4 and its gradient (envelope theorem, adjoint form).

    One minimisation of V̄ (:func:`~prehensile.quality_index`) and one call of the compiled
    adjoint (:mod:`prehensile.quality.index_adjoint`: a few small solves), whatever the
    number of coordinates: the derivation is the module docstring's.

    Args:
        grasp: The grasp.
        f_min: See :func:`~prehensile.quality_index`.
        f_max: See :func:`~prehensile.quality_index`.
        kappa: See :func:`~prehensile.quality_index`.
        motion: Derivatives of the contacts and of J along parameters θ (e.g.
            :func:`prehensile.grasp_motion` for the hand's joints): gives ``parameters``.
        stiffness: The stiffness the grasp was built with (as ``Hand.grasp`` takes it): a
            :class:`~prehensile.Stiffness` (the default isotropic one if None), whose K
            moves with J and the normals, or an m x m matrix, held constant. It must give
            the grasp's K; it matters (and is checked) only for a defective grasp (h < h0).
        y0: Warm start, as for :func:`~prehensile.quality_index`.
        settings: The :class:`~prehensile.QualitySettings`.

    Returns:
        The :class:`QualityGradient`.

    Raises:
        InvalidInputError: for something that is not a Grasp, a motion that does not
            match the grasp (shapes), a stiffness that does not give the grasp's K, and
            whatever :func:`~prehensile.quality_index` refuses.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"quality_gradient takes a Grasp, got {summary(grasp)}")
    if motion is not None:
        check_motion(grasp, motion)
    # F = N(G) (h = h0) whatever J and K are: only a defective grasp's K matters
    C, model = checked_compliance(grasp, stiffness) if grasp.h < grasp.h0 else (None, None)
    problem = ForceClosureProblem.from_grasp(grasp)
    result = quality_index(problem, f_min, f_max, kappa, y0, settings=settings)
    return _gradient(grasp, problem, result, C, model, motion)


def quality_gradient_batch(
    grasps: Iterable[Grasp],
    f_min: float | ArrayLike | None = None,
    f_max: float | ArrayLike | None = None,
    kappa: float | None = None,
    *,
    motions: Sequence[GraspMotion] | None = None,
    stiffness: ArrayLike | Stiffness | None = None,
    warm_start: bool = True,
    settings: QualitySettings | None = None,
) -> QualityGradientBatch:
    """:func:`quality_gradient` of each grasp of a batch, stacked.

    Each grasp's ȳ comes from the compiled Newton iteration, warm-started from the
    previous grasp's contact forces (as :func:`~prehensile.sweep` does) when
    ``warm_start``; the adjoint of each is one call of the compiled kernel.

    Args:
        grasps: Grasps of one contact layout (the same models, the same dimension).
        f_min: See :func:`~prehensile.quality_index`.
        f_max: See :func:`~prehensile.quality_index`.
        kappa: See :func:`~prehensile.quality_index`.
        motions: One :class:`~prehensile.GraspMotion` per grasp (the same number of
            parameters), or None.
        stiffness: See :func:`quality_gradient` (one for every grasp).
        warm_start: Start each minimisation from the previous grasp's forces.
        settings: The :class:`~prehensile.QualitySettings`.

    Raises:
        InvalidInputError: for an empty batch, grasps of different layouts, a number of
            motions that is not the number of grasps, and whatever
            :func:`quality_gradient` refuses.
    """
    gs = list(grasps)
    if not gs:
        raise InvalidInputError("quality_gradient_batch needs at least one grasp; got none")
    if motions is not None and len(motions) != len(gs):
        raise InvalidInputError(f"motions has {len(motions)} entries for {len(gs)} grasps")
    first = gs[0]
    shape = _layout_key(first)
    items: list[QualityGradient] = []
    previous: QualityResult | None = None
    for b, g in enumerate(gs):
        if not isinstance(g, Grasp) or _layout_key(g) != shape:
            raise InvalidInputError(
                f"grasps[{b}] is not a Grasp of grasp 0's contact layout {list(shape[1])} "
                f"({shape[0]}-D): {summary(g)}"
            )
        start = previous if warm_start and previous is not None else None
        if start is not None and start.value <= start.kappa**2:
            start = None  # a non-prehensile ȳ is no better a start than the default
        motion = None if motions is None else motions[b]
        item = quality_gradient(
            g, f_min, f_max, kappa, motion=motion, stiffness=stiffness, y0=start,
            settings=settings,
        )  # fmt: skip
        items.append(item)
        previous = item.quality
    n, dim = len(first.contacts), first.contacts[0].dim
    zeros = np.zeros((n, dim))
    ok = np.array([it.differentiable for it in items])
    positions = np.stack([it.positions if it.positions is not None else zeros for it in items])
    normals = np.stack([it.normals if it.normals is not None else zeros for it in items])
    parameters = None
    if motions is not None:
        sizes = {m.size for m in motions}
        if len(sizes) != 1:
            raise InvalidInputError("the motions of a batch must have one number of parameters")
        k = sizes.pop()
        parameters = np.stack(
            [it.parameters if it.parameters is not None else np.zeros(k) for it in items]
        )
    values = np.array([it.value for it in items])
    return QualityGradientBatch(values, ok, positions, normals, parameters, tuple(items))


# ====================================================================== internals


def _layout_key(g: Any) -> tuple[int, tuple[str, ...]]:
    """(dimension, models) of a grasp's contacts: what a batch must share."""
    return g.contacts[0].dim, tuple(c.model for c in g.contacts)


def _not_differentiable(result: QualityResult, reason: str) -> QualityGradient:
    return QualityGradient(result.value, False, reason, None, None, None, None, (), result)


def _gradient(
    grasp: Grasp,
    problem: ForceClosureProblem,
    result: QualityResult,
    C: FloatArray | None,
    model: Stiffness | None,
    motion: GraspMotion | None,
) -> QualityGradient:
    """The derivatives at ȳ (module docstring), or the reason there are none."""
    if grasp.h == 0:
        return _not_differentiable(result, "h = 0: the grasp has no controllable internal force")
    if not result.converged:
        return _not_differentiable(result, "the minimisation of V̄ did not converge")
    worst = float(result.sigma.max())
    if worst >= 0:
        return _not_differentiable(
            result, f"not prehensile: σ = {worst:.3g} ≥ 0 at ȳ (the index is at most κ²/3)"
        )
    adj = index_adjoint(grasp, problem, result, C, model, motion)
    if not adj.finite:
        return _not_differentiable(
            result, "the adjoint's solves gave a non-finite entry (a singular subspace)"
        )
    return QualityGradient(
        result.value,
        True,
        "",
        adj.positions,
        adj.normals,
        None if grasp.J is None else adj.jacobian,
        None if motion is None else adj.parameters,
        () if motion is None else motion.names,
        result,
    )
