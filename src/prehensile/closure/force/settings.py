"""The settings of Algorithm 2, each named once with its documented default.

:class:`NewtonSettings` is the one place a tolerance of the exact force-closure test is
named; the compiled kernel's parameter vector is derived from it by name
(:meth:`NewtonSettings.kernel_params`, in the order the kernel declares in
:data:`prehensile.numerics.newton_kernel.PARAMETERS`). The keyword arguments of
:func:`~prehensile.force_closure` (``kappa``, ``margin_tol``, ...) override single fields.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import InvalidInputError
from ...numerics.validation import (
    MAX_COUNT,
    MAX_FORCE,
    MIN_FORCE,
    is_real_number,
    require_number_fields,
)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NewtonSettings:
    """Tolerances and limits of Algorithm 2 (damped Newton on V(0, y), Eqs. 13–22).

    Only the ratio κ/f_min changes the numerics, never the verdict (Lemma 2 and Theorem 1
    hold for every κ > 0, f_min > 0); see :mod:`prehensile.closure.force`.

    Attributes:
        f_min: Default minimum normal force of Eq. (13) (any unit: only κ/f_min matters).
        kappa: κ of Eq. (15): 0.1 f_min keeps the Hessian's condition number near 1e8.
        max_iterations: Iteration cap of Algorithm 2 (the marginal stall grows y by ~4/3 a
            step).
        step: ζ of Eq. (22): the first trial step of the line search (1: a full Newton step).
        decrement_rtol: Newton has converged when the decrement ∇Vᵀ H⁻¹ ∇V is below this
            fraction of V.
        margin_tol: "not prehensile" needs a dual bound t* ≤ margin_tol; a grasp with both
            bounds on the normalised margin t* within ±margin_tol of 0 is "marginal".
        certificate_tol: A contact force counts as strictly inside its cone when
            μ f_n − ‖f_t‖ exceeds this fraction of Σ f_n (rounding in p = E y is ~1e-16 of
            that).
        armijo: Armijo sufficient-decrease fraction of the line search.
        backtrack: Step shrink factor of the backtracking line search.
        max_backtracks: Backtracking steps before the line search gives up (numerical
            precision reached).
        value_rtol: Rounding slack of the Armijo test, relative to V: near the minimiser the
            decrease of a Newton step falls below the rounding of V (~1e-16 V per term)
            while the gradient is still ~1e-8 of its terms; accepting those steps lets
            Newton finish its quadratic phase.
        force_limit: Normal forces beyond force_limit · f_min end the iteration (the
            marginal stall, where y diverges and p = E y loses the digits that decide the
            friction constraints).
        regularisation: Levenberg term appended to the Newton system, relative to the
            Hessian factor's norm.
        expansion: Expanded first trial step when the Newton direction is nearly radial
            (cosine with y above ``radial_cos``) and outward: in the stall of Theorem 1,
            and on the way of a prehensile grasp to its interior, V is nearly homogeneous of
            degree −2 along y, so the Newton step is ≈ y/3 and ζ = 1 only grows y by 4/3
            per step; ζ = expansion grows it by 1 + expansion/3 (Armijo still guards it).
        radial_cos: Cosine above which a Newton direction counts as radial.
        flat_rtol: When no trial step passes the Armijo test and the decrement is below
            flat_rtol · V, V is flat to rounding (the stall): the plain Newton step is taken
            anyway, since it still re-balances the iterate towards a provable certificate.
        subspace_rtol: ε of the regularised projector onto range(M_i) of the single-contact
            test, relative to ‖M‖_F² (singular values below ~1e-6 of the largest count as
            zero); the candidate is then checked with its true residual ‖Eᵀλ‖, so this only
            decides which candidates are tried.
        single_contact_after: Newton steps after which an undecided grasp gets the
            single-contact test: a contact whose loadable forces range(M_i) miss the
            interior of its cone (‖P_i n̄_i‖ ≤ α_i) alone proves t* ≤ 0 with
            λ_i = n̄_i − P_i n̄_i (static per grasp, so computed at most once).
        norm_smoothing: ε of the smoothed norm √(‖u‖² + ε²), as a fraction of f_min (guards
            the kink at u = 0).
        initial_force: The default start y0 ∝ Eᵀ(stacked cone axes) is scaled so that its
            largest normal force is initial_force · f_min.
        warm_start_limit: A given warm start y0 longer than warm_start_limit · min f_min is
            scaled down to that length: only its direction matters to the verdict, and from
            beyond force_limit · f_min the iteration would end at once, undecided.

    Every field is a number (``int``, ``float`` or a numpy scalar; the counts integers
    from 1 (``max_iterations``) or 0 up to ``MAX_COUNT``); ``f_min`` and ``kappa`` lie in
    [``MIN_FORCE``, ``MAX_FORCE``] and the other values are at most ``REPRESENTABLE``
    (:mod:`prehensile.numerics.validation`).
    """

    f_min: float = 1.0
    kappa: float = 0.1
    max_iterations: int = 100
    step: float = 1.0
    decrement_rtol: float = 1e-12
    margin_tol: float = 1e-9
    certificate_tol: float = 1e-12
    armijo: float = 1e-4
    backtrack: float = 0.5
    max_backtracks: int = 40
    value_rtol: float = 1e-13
    force_limit: float = 1e9
    regularisation: float = 1e-9
    expansion: float = 6.0
    radial_cos: float = 0.99
    flat_rtol: float = 1e-9
    subspace_rtol: float = 1e-12
    single_contact_after: int = 0
    norm_smoothing: float = 1e-9
    initial_force: float = 3.0
    warm_start_limit: float = 1e6

    def __post_init__(self) -> None:
        """Reject settings Algorithm 2 cannot run with (typed, self-explaining errors)."""
        for f in fields(self):
            if not is_real_number(getattr(self, f.name)):
                require_number_fields(self)  # raises, naming the field
        positive = ("f_min", "kappa", "step", "decrement_rtol")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} = {value} must be finite and > 0")
        if not (math.isfinite(self.margin_tol) and self.margin_tol >= 0):
            raise InvalidInputError(f"margin_tol = {self.margin_tol} must be finite and >= 0")
        for name, least in (
            ("max_iterations", 1),
            ("max_backtracks", 0),
            ("single_contact_after", 0),
        ):
            value = getattr(self, name)
            if not math.isfinite(value) or int(value) != value or value < least:
                raise InvalidInputError(f"{name} = {value} must be an integer >= {least}")
        counts = {name: (0, MAX_COUNT) for name in ("max_backtracks", "single_contact_after")}
        limits = (MIN_FORCE, MAX_FORCE)
        ranges = {"f_min": limits, "kappa": limits, "max_iterations": (1, MAX_COUNT), **counts}
        require_number_fields(self, ranges)

    def kernel_params(self, order: Sequence[str], default_start: bool) -> FloatArray:
        """The compiled kernel's read-only parameter vector, entries in the kernel's ``order``.

        Args:
            order: The kernel's parameter names (``newton_kernel.PARAMETERS``): every one is
                a field of this class but ``default_start``.
            default_start: Start from the kernel's default y0 (True) or from the given y.

        Raises:
            KeyError: if the kernel names a parameter this class does not define.
        """
        values = asdict(self)
        values["default_start"] = 1.0 if default_start else 0.0
        params = np.array([float(values[name]) for name in order])
        params.setflags(write=False)
        return params


#: The documented defaults.
DEFAULT_SETTINGS = NewtonSettings()


def resolve_settings(
    settings: NewtonSettings | None,
    kappa: float | None = None,
    max_iterations: int | None = None,
    step: float | None = None,
    decrement_rtol: float | None = None,
    margin_tol: float | None = None,
) -> NewtonSettings:
    """``settings`` (the defaults if None) with the keyword arguments that were given.

    Raises:
        InvalidInputError: if the result is not a valid :class:`NewtonSettings`.
    """
    base = DEFAULT_SETTINGS if settings is None else settings
    if not isinstance(base, NewtonSettings):
        raise InvalidInputError(f"settings must be a NewtonSettings, got {type(base).__name__}")
    given: dict[str, Any] = {
        name: value
        for name, value in (
            ("kappa", kappa),
            ("max_iterations", max_iterations),
            ("step", step),
            ("decrement_rtol", decrement_rtol),
            ("margin_tol", margin_tol),
        )
        if value is not None
    }
    return replace(base, **given) if given else base
