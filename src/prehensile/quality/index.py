"""The force-closure quality index of Section 4: 1/V̄ at the minimiser of V̄.

V̄ is the barrier function V of Eqs. (13)–(16) with a third constraint per contact, the
maximum force ‖p_i‖ ≤ f_max,i written in the form of Eq. (14) with α = 1, β = 0,
γ = −f_max. It is strictly convex (Lemma 3) and now radially unbounded, so the damped Newton
iteration of Eq. (24) converges to its unique minimiser ȳ; 1/V̄(ȳ) measures how far the best
bounded internal force stays from every friction, minimum-force and maximum-force limit.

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
    at κ_work = max(κ, KAPPA_START · min f_min), where Newton is well conditioned; if every
    σ(ȳ) < −κ_work, that ȳ is the minimiser at κ too (a local minimiser of a convex function
    that coincides with V̄_κ around it). Otherwise κ_work is divided by KAPPA_FACTOR, warm-
    started, until it reaches κ.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..closure import barrier as _barrier
from ..errors import InvalidInputError
from ..closure.force.force_closure import (
    ARMIJO,
    BACKTRACK,
    MAX_BACKTRACKS,
    NORM_SMOOTHING,
    REGULARISATION,
    VALUE_RTOL,
    ForceClosureProblem,
    _per_contact,
    _warm_start,
)
from ..model.grasp import Grasp

FloatArray = NDArray[np.float64]
ConstraintKind = Literal["friction", "min_force", "max_force"]

#: Defaults of Example 6: minimum and maximum contact force and the barrier width κ.
DEFAULT_F_MIN = 0.1
DEFAULT_F_MAX = 100.0
DEFAULT_KAPPA = 1e-5
#: Newton stops when the decrement ∇V̄ᵀH⁻¹∇V̄ is below this fraction of V̄ (quadratic
#: convergence makes the last step land at rounding level).
DECREMENT_RTOL = 1e-14
#: Iteration cap per κ stage.
MAX_ITERATIONS = 200
#: The κ continuation starts at KAPPA_START · min f_min (see the module docstring).
KAPPA_START = 0.1
#: κ_work is divided by this factor per continuation stage.
KAPPA_FACTOR = 100.0
#: ζ of Eq. (24): the first trial step of each line search.
STEP = 1.0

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
        converged: True when Newton reached the minimiser to :data:`DECREMENT_RTOL`.
        kappa: The κ the index is computed for.
        f_min: Per-contact minimum normal forces.
        f_max: Per-contact maximum contact forces.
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

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (numbers, lists, strings)."""
        return {
            "value": float(self.value),
            "y": self.y.tolist(),
            "contact_forces": [f.tolist() for f in self.contact_forces],
            "V": float(self.V),
            "dominant": {
                "contact": self.dominant.contact,
                "label": self.dominant.label,
                "kind": self.dominant.kind,
                "sigma": float(self.dominant.sigma),
                "share": float(self.dominant.share),
            },
            "iterations": int(self.iterations),
            "converged": bool(self.converged),
            "kappa": float(self.kappa),
            "f_min": self.f_min.tolist(),
            "f_max": self.f_max.tolist(),
        }


def quality_index(
    grasp: Grasp | ForceClosureProblem,
    f_min: float | ArrayLike = DEFAULT_F_MIN,
    f_max: float | ArrayLike = DEFAULT_F_MAX,
    kappa: float = DEFAULT_KAPPA,
    y0: ArrayLike | Any | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    step: float = STEP,
    decrement_rtol: float = DECREMENT_RTOL,
) -> QualityResult:
    """The quality index 1/V̄(ȳ) of Section 4 (Eq. 24), by damped Newton on V̄.

    Args:
        grasp: The grasp, or a one-grasp :class:`~prehensile.ForceClosureProblem`.
        f_min: Minimum normal force of Eq. (13), scalar or per contact (N).
        f_max: Maximum contact force ‖p_i‖ ≤ f_max, scalar or per contact (N); for a soft
            finger it bounds the force, not the torsional moment.
        kappa: κ of Eq. (15).
        y0: Warm start: ȳ of a neighbouring grasp (h,), or a previous
            :class:`QualityResult` / :class:`~prehensile.ForceClosureResult` (its contact
            forces are projected onto this grasp's E, so the bases need not match).
        max_iterations: Newton steps allowed per κ stage.
        step: ζ, the first trial step of each line search.
        decrement_rtol: Convergence threshold on the Newton decrement relative to V̄.

    Returns:
        The :class:`QualityResult`.

    Raises:
        InvalidInputError: on non-positive or inconsistent f_min / f_max, a bad κ or y0.
    """
    problem = (
        grasp if isinstance(grasp, ForceClosureProblem) else ForceClosureProblem.from_grasp(grasp)
    )
    if problem.batch_size != 1:
        raise InvalidInputError("quality_index takes one grasp; use sweep for a sequence")
    n = problem.n_contacts
    fmin = _per_contact(f_min, 1, n, "f_min")
    fmax = _per_contact(f_max, 1, n, "f_max")
    bad = np.flatnonzero(fmax[0] <= fmin[0])
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{problem.labels[i]}: f_max = {fmax[0, i]} must exceed f_min = {fmin[0, i]}"
        )
    for name, value in (("kappa", kappa), ("step", step), ("decrement_rtol", decrement_rtol)):
        if not (np.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} = {value} must be finite and > 0")
    if int(max_iterations) != max_iterations or max_iterations < 1:
        raise InvalidInputError(f"max_iterations = {max_iterations} must be an integer >= 1")
    c = problem.cones
    h = problem.h
    if h == 0:
        return _result(problem, np.zeros(0), fmin, fmax, kappa, 0, True)
    warm = None if y0 is None else _warm_start(problem, y0)
    y = _start(c, fmin, fmax) if warm is None else warm[None, :]
    eps2 = (NORM_SMOOTHING * fmin) ** 2
    kappa_work = max(kappa, KAPPA_START * float(fmin.min()))
    total = 0
    converged = False
    while True:
        y, its, converged = _minimise(
            c, y, fmin, fmax, kappa_work, eps2, max_iterations, step, decrement_rtol
        )
        total += its
        if kappa_work <= kappa:
            break
        pt = _barrier.evaluate(c, y, fmin, kappa_work, eps2, fmax)
        if converged and float(pt.sigma.max()) < -kappa_work:
            break  # every constraint inside Ω^κ_work: ȳ is also the minimiser at κ
        kappa_work = max(kappa, kappa_work / KAPPA_FACTOR)
    return _result(problem, y[0], fmin, fmax, kappa, total, converged)


def sweep(
    grasps: Iterable[Grasp | ForceClosureProblem],
    f_min: float | ArrayLike = DEFAULT_F_MIN,
    f_max: float | ArrayLike = DEFAULT_F_MAX,
    kappa: float = DEFAULT_KAPPA,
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
        **options: Passed to :func:`quality_index`.

    Returns:
        One :class:`QualityResult` per grasp.
    """
    out: list[QualityResult] = []
    previous: Any = y0
    for i, g in enumerate(grasps):
        start = previous
        if isinstance(previous, QualityResult) and previous.value <= kappa**2:
            start = None  # a non-prehensile ȳ is no better a start than the default
        result = quality_index(g, f_min, f_max, kappa, y0=start, **options)
        out.append(result)
        previous = result
        if callback is not None:
            callback(i, result)
    return out


# ====================================================================== internals


def _start(c: _barrier.ConeArrays, fmin: FloatArray, fmax: FloatArray) -> FloatArray:
    """y0 ∝ Eᵀ(stacked cone axes), normal forces scaled to √(f_min f_max)."""
    y = c.N.sum(axis=1)
    if not np.linalg.norm(y) > 1e-12 * np.linalg.norm(c.N):
        y = np.einsum("bhn,bn->bh", np.linalg.pinv(c.N), np.ones(c.N.shape[:2]))
    un = np.einsum("bnh,bh->bn", c.N, y)
    target = float(np.sqrt(fmin * fmax).min())
    top = float(np.max(np.abs(un)))
    scale = target / top if top > 0 else 1.0
    return np.asarray(y * scale, dtype=float)


def _minimise(
    c: _barrier.ConeArrays,
    y: FloatArray,
    fmin: FloatArray,
    fmax: FloatArray,
    kappa: float,
    eps2: FloatArray,
    max_iterations: int,
    step: float,
    decrement_rtol: float,
) -> tuple[FloatArray, int, bool]:
    """Damped Newton (Eq. 24) on V̄ at one κ; returns ȳ, the steps taken, convergence."""
    pt = _barrier.evaluate(c, y, fmin, kappa, eps2, fmax)
    for it in range(max_iterations):
        der = _barrier.derivatives(c, pt, kappa)
        direction, decrement, ok = _barrier.newton_step(der, REGULARISATION)
        if not (ok[0] and np.isfinite(pt.V[0])):
            return pt.y, it, False
        if decrement[0] <= decrement_rtol * pt.V[0]:
            return pt.y, it, True
        bound = pt.V[0] + VALUE_RTOL * abs(pt.V[0])
        t = step
        for _ in range(MAX_BACKTRACKS + 1):
            trial = _barrier.evaluate(c, pt.y + t * direction, fmin, kappa, eps2, fmax)
            if trial.V[0] <= bound - ARMIJO * t * decrement[0]:
                break
            t *= BACKTRACK
        else:
            # no decrease left at rounding level: at the minimiser to machine precision
            return pt.y, it, bool(decrement[0] <= 1e-8 * pt.V[0])
        pt = trial
    return pt.y, max_iterations, False


def _result(
    problem: ForceClosureProblem,
    y: FloatArray,
    fmin: FloatArray,
    fmax: FloatArray,
    kappa: float,
    iterations: int,
    converged: bool,
) -> QualityResult:
    c = problem.cones
    n = problem.n_contacts
    eps2 = (NORM_SMOOTHING * fmin) ** 2
    if problem.h:
        pt = _barrier.evaluate(c, y[None], fmin, kappa, eps2, fmax)
        sigma = pt.sigma[0].reshape(3, n).T
        V = float(pt.V[0])
    else:
        # no internal force: p = 0, friction σ = 0, minimum-force σ = f_min, maximum σ < 0
        sigma = np.column_stack([np.zeros(n), fmin[0], -fmax[0]])
        V = float(_barrier.barrier_value(sigma.T.ravel(), kappa).sum())
    terms = _barrier.barrier_value(sigma, kappa)
    i, j = np.unravel_index(int(np.argmax(terms)), terms.shape)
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
        contact_forces=tuple(p[s].copy() for s in problem.slices),
        V=V,
        dominant=dominant,
        sigma=sigma,
        iterations=iterations,
        converged=converged,
        kappa=kappa,
        f_min=fmin[0].copy(),
        f_max=fmax[0].copy(),
    )
