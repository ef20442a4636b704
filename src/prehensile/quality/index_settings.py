"""The settings of the Section 4 index, each named once with its documented default.

:class:`QualitySettings` is the one place a tolerance or limit of the index's damped Newton
is named; the compiled kernel's parameter vector is derived from it by name
(:meth:`QualitySettings.kernel_params`, in the order the kernel declares in
:data:`prehensile.numerics.index_kernel.PARAMETERS`). The keyword arguments of
:func:`~prehensile.quality_index` (``kappa``, ``max_iterations``, ...) override single fields.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from ..closure.force.settings import DEFAULT_SETTINGS as NEWTON
from ..errors import InvalidInputError
from ..numerics.validation import MAX_COUNT, MAX_FORCE, MIN_FORCE, require_number_fields


@dataclass(frozen=True)
class QualitySettings:
    """Limits and tolerances of the Section 4 index and of its damped Newton (Eq. 24).

    The line search is that of Algorithm 2: its fields default to those of
    :class:`~prehensile.closure.force.NewtonSettings` (documented there).

    Attributes:
        f_min: Default minimum normal force of Eq. (13) (Example 6: 0.1 N).
        f_max: Default maximum contact force ‖p_i‖ ≤ f_max (Example 6: 100 N).
        kappa: κ of Eq. (15) (Example 6: 1e-5); here κ changes the index.
        max_iterations: Newton steps allowed per κ stage.
        step: ζ of Eq. (24): the first trial step of each line search.
        decrement_rtol: Newton stops when the decrement ∇V̄ᵀH⁻¹∇V̄ is below this fraction
            of V̄ (quadratic convergence makes the last step land at rounding level).
        kappa_start: The κ continuation starts at kappa_start · min f_min (module
            docstring).
        kappa_factor: κ_work is divided by this factor per continuation stage.
        stall_rtol: When no trial step decreases V̄ any more (rounding level), the iterate
            counts as the minimiser if the decrement is below stall_rtol · V̄.
        armijo: Armijo sufficient-decrease fraction.
        backtrack: Step shrink factor of the line search.
        max_backtracks: Backtracking steps before the line search gives up.
        value_rtol: Rounding slack of the Armijo test, relative to V̄.
        norm_smoothing: ε of the smoothed norm √(‖u‖² + ε²), as a fraction of f_min.
        regularisation: Levenberg term of the Newton system, relative to ‖R‖.
    """

    f_min: float = 0.1
    f_max: float = 100.0
    kappa: float = 1e-5
    max_iterations: int = 200
    step: float = 1.0
    decrement_rtol: float = 1e-14
    kappa_start: float = 0.1
    kappa_factor: float = 100.0
    stall_rtol: float = 1e-8
    armijo: float = NEWTON.armijo
    backtrack: float = NEWTON.backtrack
    max_backtracks: int = NEWTON.max_backtracks
    value_rtol: float = NEWTON.value_rtol
    norm_smoothing: float = NEWTON.norm_smoothing
    regularisation: float = NEWTON.regularisation

    def __post_init__(self) -> None:
        """Reject settings the minimisation cannot run with.

        Every field must be a number; f_min, f_max and κ within [MIN_FORCE, MAX_FORCE], the
        counts at most MAX_COUNT, the rest finite and at most REPRESENTABLE.
        """
        limits = (MIN_FORCE, MAX_FORCE)
        counts = {"max_iterations": (1, MAX_COUNT), "max_backtracks": (0, MAX_COUNT)}
        require_number_fields(self, {"f_min": limits, "f_max": limits, "kappa": limits, **counts})
        for name in ("kappa", "step", "decrement_rtol"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} = {value} must be finite and > 0")
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise InvalidInputError(
                f"max_iterations = {self.max_iterations} must be an integer >= 1"
            )
        if not self.kappa_factor > 1:
            raise InvalidInputError(f"kappa_factor = {self.kappa_factor} must be > 1")

    def kernel_params(self, order: Sequence[str]) -> NDArray[np.float64]:
        """The compiled kernel's read-only parameter vector, entries in the kernel's ``order``.

        Args:
            order: The kernel's parameter names (``index_kernel.PARAMETERS``), each a field.

        Raises:
            KeyError: if the kernel names a parameter this class does not define.
        """
        values = asdict(self)
        params = np.array([float(values[name]) for name in order])
        params.setflags(write=False)
        return params


#: The defaults of Example 6.
DEFAULT_QUALITY = QualitySettings()
