"""The answer of :func:`~prehensile.quality.grip.optimal_grip`: a grip or why there is none.

A :class:`GripResult` keeps the grasp's matrices it was solved on (a
:class:`~prehensile.quality.grip_problem.GripProblem`), so that :meth:`GripResult.check`
verifies its certificate from them alone, through
:mod:`prehensile.quality.grip_certificates`, without any solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..numerics.jsonable import jsonable
from ..results import CertificateCheck
from .grip_certificates import (
    CHECK_RTOL,
    DUAL_RTOL,
    check_farkas,
    check_grip,
    check_outside_range,
    farkas,
)
from .grip_problem import GripProblem

FloatArray = NDArray[np.float64]
Dual = tuple[FloatArray, FloatArray, FloatArray]
GripStatus = Literal["held", "not_held", "outside_range", "marginal", "undecided"]
GripMethod = Literal["exact", "pyramid"]


@dataclass(frozen=True, eq=False)
class GripResult:
    """The optimal grip of one load, or why there is none, with its certificate.

    Attributes:
        status: ``"held"`` (a grip, optimal to ``gap``), ``"not_held"`` (no grip: a Farkas
            certificate), ``"outside_range"`` (no contact forces at all balance the load:
            w ∉ R(G)), ``"marginal"`` (the best margin is 0 within ``margin_tol``) or
            ``"undecided"`` (no certificate either way; ``method="pyramid"`` when the
            pyramids hold no grip).
        held: True only with status ``"held"``.
        wrench: The load w about the object origin.
        contact_forces: p_i per contact (world frame; a soft finger's fourth entry its
            torsional moment), or () when not held.
        joint_torques: τ = Jᵀp per actuated DoF (empty without J or a grip).
        torque_fractions: ``|τ_j|`` / τmax_j (0 where unbounded, and where τmax_j = 0: that
            torque is then 0 to rounding).
        effort: The effort of the grip (module docstring), NaN without one.
        effort_kind: ``"torque"`` or ``"force"``.
        y: The internal-force coordinates of the grip (p = p_w + E y).
        particular_forces: p_w, the forces the stiffness gives the load.
        displacement: δ = K_o⁺ w, the object's small displacement (force rows: m; moment
            rows: rad) under the load.
        dual: (λ, ν⁺, ν⁻) in p-space: the optimality certificate when held (effort ≥ q),
            the Farkas certificate when not held or marginal; None otherwise.
        gap: Effort minus the dual bound q(λ, ν) (NaN without both).
        motion: The motion u (Gᵀu = 0, uᵀw > 0) when outside range, else None.
        iterations: Newton steps of the interior-point stage.
        method: ``"exact"`` or ``"pyramid"``.
        reason: Why the load is not held, or None.
        assumed_identity_stiffness: The grasp had no K (E given directly): K = I was used.
    """

    status: GripStatus
    held: bool
    wrench: FloatArray
    contact_forces: tuple[FloatArray, ...]
    joint_torques: FloatArray
    torque_fractions: FloatArray
    effort: float
    effort_kind: str
    y: FloatArray
    particular_forces: FloatArray
    displacement: FloatArray
    dual: Dual | None
    gap: float
    motion: FloatArray | None
    iterations: int
    method: GripMethod
    reason: str | None
    assumed_identity_stiffness: bool
    _problem: GripProblem | None = field(default=None, repr=False)

    @property
    def p(self) -> FloatArray:
        """The stacked contact forces (m,)."""
        return np.concatenate(self.contact_forces) if self.contact_forces else np.zeros(0)

    def check(self) -> CertificateCheck:
        """Verify the certificate from the grasp's matrices, without the solvers.

        Held: :func:`~prehensile.quality.grip_certificates.check_grip` (equilibrium to
        1e-9, controllable, strictly inside every exact cone, torques within limits, and
        the dual bound within ``gap``; a ``"pyramid"`` grip is checked as a grip only).
        Not held or marginal: :func:`~prehensile.quality.grip_certificates.check_farkas`.
        Both also check that ``particular_forces`` are the stiffness's response to the
        load (:func:`~prehensile.quality.grip_certificates.particular_residual`).
        Outside range: :func:`~prehensile.quality.grip_certificates.check_outside_range`.
        """
        if self._problem is None:
            return CertificateCheck(False, "none", "no grasp data", {})
        data = self._problem.data
        if self.status == "held":
            dual = self.dual if self.method == "exact" else None
            return check_grip(data, self.wrench, self.particular_forces, self.p, dual, self.gap)
        if self.status in ("not_held", "marginal") and self.dual is not None:
            out = check_farkas(data, self.particular_forces, self.dual, self.wrench)
            if self.status == "marginal":
                value, residual, magnitude, ok = farkas(data, self.particular_forces, *self.dual)
                valid = ok and residual <= DUAL_RTOL and value <= DUAL_RTOL * magnitude
                valid = valid and out.values["particular_residual"] <= CHECK_RTOL
                msg = (
                    f"no grip with a margin: the Farkas value {value:.3g} is at most 0 to "
                    f"{DUAL_RTOL:g} (residual {residual:.1e})"
                )
                return CertificateCheck(bool(valid), "marginal", msg, out.values)
            return out
        if self.status == "outside_range" and self.motion is not None:
            return check_outside_range(data.G, self.wrench, self.motion)
        return CertificateCheck(False, "none", f"{self.status}: no certificate", {})

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "held": self.held,
                "wrench": self.wrench,
                "contact_forces": list(self.contact_forces),
                "joint_torques": self.joint_torques,
                "torque_fractions": self.torque_fractions,
                "effort": self.effort,
                "effort_kind": self.effort_kind,
                "y": self.y,
                "particular_forces": self.particular_forces,
                "displacement": self.displacement,
                "dual": None if self.dual is None else list(self.dual),
                "gap": self.gap,
                "motion": self.motion,
                "iterations": self.iterations,
                "method": self.method,
                "reason": self.reason,
                "assumed_identity_stiffness": self.assumed_identity_stiffness,
            }
        )
        return out
