"""The certificates of a capacity, checked from the grasp's matrices alone.

The derivations are those of :mod:`prehensile.quality.grip_certificates` (its "Capacity"
paragraph): with p = s p_w1 + E y, a dual (λ, ν⁺, ν⁻) with Eᵀv = 0 and vᵀp_w1 < 0 proves
s ≤ s_hi = (τmaxᵀ(ν⁺ + ν⁻) − f_min Σλᵀn̄) / (−vᵀp_w1), and a direction d = p_w1 + E dy in
every cone with J_jᵀd = 0 on the limited joints proves every multiple held.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..results import CertificateCheck
from .grip_certificates import (
    CHECK_RTOL,
    GripData,
    combined,
    cone_margins,
    dual_margins,
    dual_margins_many,
    dual_size,
    limit_terms,
    span_residual,
)

FloatArray = NDArray[np.float64]


def capacity_bound(
    data: GripData, p_w1: FloatArray, dual: tuple[FloatArray, FloatArray, FloatArray]
) -> tuple[float, float, bool]:
    """(s_hi, residual, admissible) of a capacity certificate (module docstring).

    s_hi = (τmaxᵀ(ν⁺ + ν⁻) − f_min Σλᵀn̄) / (−vᵀp_w1), +inf unless vᵀp_w1 < 0; residual
    ‖Eᵀv‖ / :func:`dual_size`.
    """
    limits, ok = limit_terms(data, dual[1], dual[2])
    ok = ok and bool(dual_margins(data, dual[0]).min(initial=0.0) >= 0)
    v = combined(data, *dual)
    a = float(v @ p_w1)
    normal = sum(float(data.axes[i] @ dual[0][s]) for i, s in enumerate(data.slices))
    top = (limits if ok else 0.0) - data.f_min * normal
    s_hi = top / -a if a < 0 else np.inf
    size = dual_size(data, *dual)
    residual = float(np.linalg.norm(data.E.T @ v)) / size if size > 0 else np.inf
    return s_hi, residual, ok


def check_recession(data: GripData, p_w1: FloatArray, d: FloatArray) -> CertificateCheck:
    """An unbounded capacity's recession direction d, checked.

    d − p_w1 ∈ range(E), d in every cone (closed), J_jᵀd = 0 on every joint with a finite
    limit. ``values``: ``span_residual``, ``cone_margin`` (least margin at shift 0, relative
    to ‖d‖) and ``torque_residual`` (the largest ``|J_jᵀd|`` / (‖J_j‖‖d‖) over the limited
    joints).
    """
    size = max(float(np.linalg.norm(d)), 1e-300)
    span = span_residual(
        data.E, d - p_w1, max(float(np.linalg.norm(d)), float(np.linalg.norm(p_w1)))
    )
    cone = float(cone_margins(data, d, 0.0).min(initial=np.inf)) / size
    torque = 0.0
    if data.J is not None:
        finite = np.isfinite(data.effort_limits)
        if finite.any():
            Jf = data.J[:, finite]
            norms = np.maximum(np.linalg.norm(Jf, axis=0), 1e-300)
            torque = float(np.max(np.abs(Jf.T @ d) / norms)) / size
    values = {"span_residual": span, "cone_margin": cone, "torque_residual": torque}
    ok = span <= CHECK_RTOL and cone >= 0 and torque <= CHECK_RTOL
    msg = (
        "a direction of forces inside every cone at no torque on the limited joints: any "
        "scale of the load is held"
        if ok
        else f"recession direction fails: span {span:.1e}, cone {cone:.3g}, torque {torque:.1e}"
    )
    return CertificateCheck(bool(ok), "recession", msg, values)


def capacity_bounds_many(
    data: GripData, P1: FloatArray, dual: tuple[FloatArray, FloatArray, FloatArray]
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """:func:`capacity_bound` of N directions at once (rows of P1 and of the dual's arrays)."""
    lam, nu_plus, nu_minus = dual
    ok = dual_margins_many(data, lam).min(axis=1, initial=0.0) >= 0
    v = lam
    size = np.linalg.norm(lam, axis=1)
    limits = np.zeros(lam.shape[0])
    if data.J is not None and nu_plus.shape[1]:
        nu = nu_plus - nu_minus
        v = lam - nu @ data.J.T
        size = size + float(np.linalg.norm(data.J)) * np.linalg.norm(nu, axis=1)
        free = ~np.isfinite(data.effort_limits)
        ok &= (nu_plus.min(axis=1) >= 0) & (nu_minus.min(axis=1) >= 0)
        ok &= ~np.any((nu_plus[:, free] != 0) | (nu_minus[:, free] != 0), axis=1)
        bounded = ~free
        limits = (nu_plus + nu_minus)[:, bounded] @ data.effort_limits[bounded]
    a = np.einsum("ij,ij->i", v, P1)
    normal = lam @ np.concatenate(data.axes)
    top = np.where(ok, limits, 0.0) - data.f_min * normal
    with np.errstate(divide="ignore", invalid="ignore"):
        s_hi = np.where(a < 0, top / -a, np.inf)
        residual = np.where(size > 0, np.linalg.norm(v @ data.E, axis=1) / size, np.inf)
    return s_hi, residual, ok
