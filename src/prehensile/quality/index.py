"""The force-closure quality index of Section 4: 1/V̄ at the minimiser of V̄.

V̄ is the barrier function V of Eqs. (13)–(16) with a third constraint per contact, the
maximum force ‖p_i‖ ≤ f_max,i written in the form of Eq. (14) with α = 1, β = 0,
γ = −f_max (for a soft finger ‖p_i‖ is the norm of its force, not of its torsional moment).
It is strictly convex (Lemma 3) and now radially unbounded, so the damped Newton iteration
of Eq. (24) converges to its unique minimiser ȳ; 1/V̄(ȳ) measures how far the best bounded
internal force stays from every friction, minimum-force and maximum-force limit.

* A force-closure grasp has a ȳ with every σ < 0 and an index of the order of the squared
  distance to the nearest limit (e.g. Example 6: largest at θ = 60°).
* A grasp that is not prehensile has some σ ≥ 0 at ȳ, so V̄(ȳ) ≥ c = 3/κ² and the index is
  at most κ²/3 (3.3e-11 for the paper's κ = 1e-5): "tiny".

The index is about internal forces (w = 0): a prehensile grasp whose G is rank-deficient gets
a proper index although it is not force closure (Corollary 1); check
:func:`prehensile.force_closure` for that.

κ continuation
    With the paper's κ = 1e-5, Newton's Hessian mixes curvatures up to 3/κ⁴ = 3e20 with
    O(1) ones. V̄ at κ and at a larger κ' agree wherever every σ < −κ', so ȳ is first found
    at κ_work = max(κ, kappa_start · min f_min), where Newton is well conditioned; if every
    σ(ȳ) < −κ_work, that ȳ is the minimiser at κ too (a local minimiser of a convex function
    that coincides with V̄_κ around it). Otherwise κ_work is divided by kappa_factor, warm-
    started, until it reaches κ (both fields of :class:`QualitySettings`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..closure.barrier import ConeArrays, barrier_value
from ..closure.force.exact import one_grasp_problem
from ..closure.force.problem import ContactData, ForceClosureProblem, per_contact, warm_start
from ..errors import InvalidInputError
from ..model.contact import cone_cosine
from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..numerics.validation import (
    MAX_FORCE,
    as_floats,
    as_force_limit,
    require_bounded,
    summary,
)
from ..results import CertificateCheck
from .index_settings import DEFAULT_QUALITY, QualitySettings

FloatArray = NDArray[np.float64]
ConstraintKind = Literal["friction", "min_force", "max_force"]

#: :meth:`QualityResult.check`: 1/V̄ recomputed from the contacts must match ``value`` to
#: this relative tolerance, and ‖∇V̄‖ must be below CHECK_GRADIENT_RTOL times the sum of the
#: magnitudes of its terms |V'_ij| ‖∇σ_ij‖ (they cancel at the minimiser).
CHECK_VALUE_RTOL = 1e-9
CHECK_GRADIENT_RTOL = 1e-6


_KINDS: tuple[ConstraintKind, ...] = ("friction", "min_force", "max_force")


@dataclass(frozen=True)
class DominantConstraint:
    """The constraint contributing most to V̄(ȳ): the one closest to its limit.

    Attributes:
        contact: Index of the contact.
        label: Its name.
        kind: ``"friction"`` (Eq. 11), ``"min_force"`` (Eq. 13) or ``"max_force"``.
        sigma: Its value σ at ȳ (negative inside; the barrier is 1/(2σ²)).
        share: Its fraction of V̄(ȳ).
    """

    contact: int
    label: str
    kind: ConstraintKind
    sigma: float
    share: float


@dataclass(frozen=True, eq=False)
class QualityResult:
    """The Section 4 index of one grasp.

    Attributes:
        value: 1/V̄(ȳ), the quality index (≤ κ²/3 when the grasp is not prehensile).
        y: The minimiser ȳ; pass it (or this result) as ``y0`` to warm-start a neighbour.
        contact_forces: p_i = E_i ȳ, one array per contact.
        V: V̄(ȳ).
        dominant: The constraint closest to its limit.
        sigma: (n, 3) constraint values at ȳ: friction, minimum force, maximum force.
        iterations: Newton steps over all κ stages.
        converged: True when Newton reached the minimiser to ``decrement_rtol``.
        kappa: The κ the index is computed for.
        f_min: Per-contact minimum normal forces.
        f_max: Per-contact maximum contact forces.
        settings: The settings the index was computed with.
    """

    value: float
    y: FloatArray
    contact_forces: tuple[FloatArray, ...]
    V: float
    dominant: DominantConstraint
    sigma: FloatArray
    iterations: int
    converged: bool
    kappa: float
    f_min: FloatArray = field(repr=False)
    f_max: FloatArray = field(repr=False)
    settings: QualitySettings = field(default=DEFAULT_QUALITY, repr=False)
    _data: ContactData | None = field(default=None, repr=False)
    # the problem the contact data come from, for check(): gathered only if it is called
    _problem: ForceClosureProblem | None = field(default=None, repr=False)

    @property
    def status(self) -> Literal["converged", "not_converged"]:
        """``"converged"`` when Newton reached the minimiser ȳ, else ``"not_converged"``."""
        return "converged" if self.converged else "not_converged"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (numbers, lists, strings; non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "value": self.value,
                "y": self.y,
                "contact_forces": self.contact_forces,
                "V": self.V,
                "dominant": self.dominant,
                "iterations": self.iterations,
                "converged": self.converged,
                "kappa": self.kappa,
                "f_min": self.f_min,
                "f_max": self.f_max,
            }
        )
        return out

    def check(self) -> CertificateCheck:
        """Re-derive V̄(ȳ) from the contacts and ȳ, independently of the minimiser.

        p_i = E_i ȳ, then Eqs. (11), (13) and the maximum-force constraint and the barrier
        of Eq. (15) with Lemma 3's continuation, written out here: ``value`` must equal
        1/V̄(ȳ) (``value_error``, to :data:`CHECK_VALUE_RTOL`) and ∇V̄(ȳ) must vanish
        relative to its terms (``gradient_ratio`` ≤ :data:`CHECK_GRADIENT_RTOL`). Then
        either every constraint is strictly satisfied (σ < 0, kind ``"interior_minimiser"``)
        or some σ ≥ 0 and the index is at most κ²/3 (``"exterior_minimiser"``: not
        prehensile).

        Returns:
            A :class:`~prehensile.results.CertificateCheck` whose ``values`` are
            ``V``, ``value_error``, ``gradient_ratio`` and ``sigma_max``.
        """
        data = self._data
        if data is None and self._problem is not None:
            data = self._problem.contact_data(0)
        if data is None:
            return CertificateCheck(False, "none", "no contact data to check against")
        V, grad, terms, sigma_max = _independent_vbar(self, data)
        value_error = abs(self.value * V - 1.0)
        ratio = float(np.linalg.norm(grad)) / terms if terms > 0 else 0.0
        values = {
            "V": V,
            "value_error": value_error,
            "gradient_ratio": ratio,
            "sigma_max": sigma_max,
        }
        stationary = value_error <= CHECK_VALUE_RTOL and ratio <= CHECK_GRADIENT_RTOL
        if sigma_max < 0:
            kind, tail = "interior_minimiser", "every constraint strictly satisfied"
            ok = stationary
        else:
            kind, tail = "exterior_minimiser", f"σ_max = {sigma_max:.3g} ≥ 0: index ≤ κ²/3"
            ok = stationary and self.value <= self.kappa**2 / 3 * (1 + CHECK_VALUE_RTOL)
        ok = bool(ok and self.converged)
        msg = (
            f"{self.status}: 1/V̄(ȳ) recomputed {1.0 / V:.6g} (rel. error {value_error:.1e}), "
            f"‖∇V̄‖ {ratio:.1e} of its terms; {tail}"
        )
        return CertificateCheck(ok, kind, msg, values)


def quality_index(
    grasp: Grasp | ForceClosureProblem,
    f_min: float | ArrayLike | None = None,
    f_max: float | ArrayLike | None = None,
    kappa: float | None = None,
    y0: ArrayLike | Any | None = None,
    *,
    max_iterations: int | None = None,
    step: float | None = None,
    decrement_rtol: float | None = None,
    settings: QualitySettings | None = None,
) -> QualityResult:
    """The quality index 1/V̄(ȳ) of Section 4 (Eq. 24), by damped Newton on V̄.

    Args:
        grasp: The grasp, or a one-grasp :class:`~prehensile.ForceClosureProblem`.
        f_min: Minimum normal force of Eq. (13), scalar or per contact (N); default
            ``settings.f_min``.
        f_max: Maximum contact force ‖p_i‖ ≤ f_max, scalar or per contact (N); for a soft
            finger it bounds the force, not the torsional moment; default ``settings.f_max``.
        kappa: κ of Eq. (15); default ``settings.kappa``.
        y0: Warm start: ȳ of a neighbouring grasp (h,), or a previous
            :class:`QualityResult` / :class:`~prehensile.ForceClosureResult` (its contact
            forces are projected onto this grasp's E, so the bases need not match).
        max_iterations: Newton steps allowed per κ stage.
        step: ζ, the first trial step of each line search.
        decrement_rtol: Convergence threshold on the Newton decrement relative to V̄.
        settings: The :class:`QualitySettings` (Example 6's if None); the arguments above
            that are given override its fields.

    Returns:
        The :class:`QualityResult`.

    Raises:
        InvalidInputError: on something that is not a Grasp or a one-grasp problem,
            non-positive or inconsistent f_min / f_max or out of [MIN_FORCE, MAX_FORCE], a
            bad κ or settings, or a y0 not finite, of the wrong size or above MAX_FORCE.
    """
    problem = one_grasp_problem(grasp, "quality_index")
    if problem.batch_size != 1:
        raise InvalidInputError("quality_index takes one grasp; use sweep for a sequence")
    if not (settings is None or isinstance(settings, QualitySettings)):
        raise InvalidInputError(f"settings must be a QualitySettings, got {summary(settings)}")
    base = DEFAULT_QUALITY if settings is None else settings
    named: dict[str, Any] = {"kappa": kappa, "max_iterations": max_iterations, "step": step}
    named["decrement_rtol"] = decrement_rtol
    # a value equal to the base's leaves the settings as they are (and checked)
    given = {
        k: v
        for k, v in named.items()
        if v is not None and not (isinstance(v, (int, float)) and v == getattr(base, k))
    }
    s = replace(base, **given) if given else base
    n = problem.n_contacts
    fmin = per_contact(s.f_min if f_min is None else as_force_limit(f_min, "f_min"), 1, n, "f_min")
    fmax = per_contact(s.f_max if f_max is None else as_force_limit(f_max, "f_max"), 1, n, "f_max")
    bad = np.flatnonzero(fmax[0] <= fmin[0])
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{problem.labels[i]}: f_max = {fmax[0, i]} must exceed f_min = {fmin[0, i]}"
        )
    if problem.h == 0:
        return _result(problem, np.zeros(0), fmin, fmax, s, 0, True, None)
    if y0 is not None and not hasattr(y0, "contact_forces"):
        y0 = require_bounded(as_floats(y0, "y0"), "y0", MAX_FORCE)
    warm = None if y0 is None else warm_start(problem, y0)
    c = problem.cones
    y = _start(c, fmin, fmax) if warm is None else np.array(warm, dtype=float)
    eps2 = (s.norm_smoothing * fmin[0]) ** 2
    fmask, soft = _force_parts(c, problem.models)
    its, converged, V, sigma = _kernel().minimise(
        np.ascontiguousarray(c.MN[0]),
        np.ascontiguousarray(c.alpha[0]),
        fmask,
        soft,
        fmin[0],
        fmax[0],
        eps2,
        y,
        _params(s),
    )
    return _result(problem, y, fmin, fmax, s, int(its), bool(converged), (float(V), sigma))


def sweep(
    grasps: Iterable[Grasp | ForceClosureProblem],
    f_min: float | ArrayLike | None = None,
    f_max: float | ArrayLike | None = None,
    kappa: float | None = None,
    *,
    y0: ArrayLike | Any | None = None,
    callback: Callable[[int, QualityResult], None] | None = None,
    **options: Any,
) -> list[QualityResult]:
    """The quality index along a sequence of grasps, each warm-started from the previous ȳ.

    This is the procedure of the paper's Fig. 9: the equilibrium reached for one
    configuration is the initial condition of the next, so each converges in a few steps.
    The previous contact forces are projected onto the next grasp's E, so the grasps may
    have different bases (even different h).

    Args:
        grasps: The grasps, in sweep order.
        f_min: See :func:`quality_index`.
        f_max: See :func:`quality_index`.
        kappa: See :func:`quality_index`.
        y0: Warm start of the first grasp.
        callback: Called as ``callback(i, result)`` after each grasp (progress reporting
            belongs to the caller; nothing here prints).
        **options: Passed to :func:`quality_index` (``settings`` among them).

    Returns:
        One :class:`QualityResult` per grasp.
    """
    out: list[QualityResult] = []
    previous: Any = y0
    for i, g in enumerate(grasps):
        start = previous
        if isinstance(previous, QualityResult) and previous.value <= previous.kappa**2:
            start = None  # a non-prehensile ȳ is no better a start than the default
        result = quality_index(g, f_min, f_max, kappa, y0=start, **options)
        out.append(result)
        previous = result
        if callback is not None:
            callback(i, result)
    return out


# ====================================================================== internals


@lru_cache(maxsize=1)
def _kernel() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ..numerics import index_kernel

    return index_kernel


@lru_cache(maxsize=16)
def _params(s: QualitySettings) -> FloatArray:
    """The kernel's parameter vector of the settings (memoised: defaults cost a look-up)."""
    return s.kernel_params(_kernel().PARAMETERS)


def _force_parts(c: ConeArrays, models: tuple[str, ...]) -> tuple[FloatArray, NDArray[np.bool_]]:
    """(n, k) 1 for force components (0 for torsion and padding), and the soft fingers."""
    n, k = c.M.shape[1:3]
    fmask = np.ones((n, k)) if c.force_mask is None else c.force_mask.astype(float)
    return fmask, np.array([m == "soft_finger" for m in models])


def _start(c: ConeArrays, fmin: FloatArray, fmax: FloatArray) -> FloatArray:
    """y0 ∝ Eᵀ(stacked cone axes), normal forces scaled to √(f_min f_max)."""
    N = c.N[0]
    y = N.sum(axis=0)
    if not math.sqrt(float(y @ y)) > 1e-12 * math.sqrt(float(np.vdot(N, N))):
        y = np.linalg.pinv(N) @ np.ones(N.shape[0])
    top = float(np.abs(N @ y).max())
    target = math.sqrt(float((fmin * fmax).min()))
    return np.asarray(y * (target / top if top > 0 else 1.0), dtype=float)


def _result(
    problem: ForceClosureProblem,
    y: FloatArray,
    fmin: FloatArray,
    fmax: FloatArray,
    s: QualitySettings,
    iterations: int,
    converged: bool,
    minimum: tuple[float, FloatArray] | None,
) -> QualityResult:
    """The result at ȳ; ``minimum`` is the kernel's (V̄(ȳ), its 3n σ), None when h = 0."""
    n = problem.n_contacts
    kappa = s.kappa
    if minimum is not None:
        V, flat = minimum
        sigma = flat.reshape(3, n).T
    else:
        # no internal force: p = 0, friction σ = 0, minimum-force σ = f_min, maximum σ < 0
        sigma = np.column_stack([np.zeros(n), fmin[0], -fmax[0]])
        V = float(barrier_value(sigma.T.ravel(), kappa).sum())
    terms = barrier_value(sigma, kappa)
    i, j = divmod(int(np.argmax(terms)), 3)
    dominant = DominantConstraint(
        contact=int(i),
        label=problem.labels[int(i)],
        kind=_KINDS[int(j)],
        sigma=float(sigma[i, j]),
        share=float(terms[i, j] / V) if V > 0 else 1.0,
    )
    p = problem.E[0] @ y if problem.h else np.zeros(problem.E.shape[1])
    return QualityResult(
        value=1.0 / V,
        y=np.asarray(y, dtype=float),
        contact_forces=tuple(p[sl].copy() for sl in problem.slices),
        V=V,
        dominant=dominant,
        sigma=sigma,
        iterations=iterations,
        converged=converged,
        kappa=kappa,
        f_min=fmin[0].copy(),
        f_max=fmax[0].copy(),
        settings=s,
        _problem=problem,
    )


def _independent_vbar(
    r: QualityResult, data: ContactData
) -> tuple[float, FloatArray, float, float]:
    """V̄(ȳ), ∇V̄(ȳ), Σ |V'_ij| ‖∇σ_ij‖ and max σ_ij, from the contacts and ȳ alone.

    Cone coordinates u_i = D_i p_i, p_i = E_i ȳ; σ_f = α_i‖u_i‖_ε − n̄_iᵀu_i (Eq. 11, α = 0
    for a frictionless contact), σ_m = f_min − n̄_iᵀu_i (Eq. 13), σ_M = ‖F u_i‖_ε − f_max
    (F keeps the force components: a soft finger's torsion is not bounded by f_max), and
    V(σ) = 1/(2σ²) for σ < −κ, aσ² + bσ + c beyond (Eq. 15, Lemma 3).
    """
    kappa = r.kappa
    a, b = 1.5 / kappa**4, 4.0 / kappa**3
    y = r.y
    V = 0.0
    grad = np.zeros(y.size)
    terms = 0.0
    sigma_max = -np.inf
    for i, sl in enumerate(data.slices):
        E_i = data.E[sl] * data.weights[i][:, None]  # u_i = D_i E_i y
        u = E_i @ y if y.size else np.zeros(E_i.shape[0])
        axis = data.axes[i]
        eps = r.settings.norm_smoothing * r.f_min[i]
        s = np.sqrt(u @ u + eps**2)
        force = np.arange(u.size) < 3  # a soft finger's fourth entry is its torsion
        sF = np.sqrt((u * force) @ (u * force) + eps**2)
        alpha = 0.0 if data.models[i] == "frictionless" else float(cone_cosine(data.friction[i]))
        constraints = (
            (alpha * s - axis @ u, E_i.T @ (alpha * u / s - axis)),
            (r.f_min[i] - axis @ u, -(E_i.T @ axis)),
            (sF - r.f_max[i], E_i.T @ (u * force / sF)),
        )
        for sigma, dsigma in constraints:
            sigma = float(sigma)
            sigma_max = max(sigma_max, sigma)
            if sigma < -kappa:
                V += 0.5 / sigma**2
                slope = -1.0 / sigma**3
            else:
                V += a * sigma**2 + b * sigma + 3.0 / kappa**2
                slope = 2 * a * sigma + b
            grad += slope * dsigma
            terms += abs(slope) * float(np.linalg.norm(dsigma))
    return V, grad, terms, sigma_max
