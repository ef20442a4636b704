"""The certificates of force closure and their check, from E, G and the contacts alone.

With the normalised margin t* = max{t : ‖f_t,i‖ ≤ μ_i f_n,i − t ∀i, Σ f_n,i = 1, p = E y} (a
second-order cone program; prehensile iff t* > 0), an internal force p strictly inside every
cone proves t* ≥ t_lower > 0 (:func:`primal_bound`) and a dual vector λ with Eᵀλ ≈ 0 and
each λ_i in the dual cone proves t* ≤ t_upper (:func:`dual_bound`, Farkas).
:func:`check_certificate` re-derives both without the solver.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ...model.contact import cone_cosine
from ...numerics.linalg import norm2, normalised_wrenches
from ...results import UNDECIDED, CertificateCheck
from .problem import ContactData
from .settings import DEFAULT_SETTINGS

FloatArray = NDArray[np.float64]

#: Relative tolerance of :func:`check_certificate` for G p = 0 and p ∈ span(E).
CHECK_RTOL = 1e-9


def primal_bound(data: ContactData, p: FloatArray) -> float:
    """Lower bound on t* proven by the internal force p: min_i margin_i / Σ f_n.

    margin_i = μ_i f_n,i − ‖f_t,i‖ (tangential part weighted by D_i, so a soft finger's
    ‖(f_t, (μ/μ_t) m_n)‖), and f_n,i itself for a frictionless contact. Scaling p by
    1/Σ f_n gives a feasible point of the margin SOCP with t = min margin_i.
    """
    margins = []
    total = 0.0
    for s, axis, w, mu, model in zip(
        data.slices, data.axes, data.weights, data.friction, data.models, strict=True
    ):
        u = w * p[s]
        un = float(axis @ u)
        total += un
        if model == "frictionless":
            margins.append(un)
        else:
            margins.append(mu * un - float(np.linalg.norm(u - un * axis)))
    if total <= 0 or not margins:
        return -np.inf
    return float(min(margins) / total)


def dual_bound(data: ContactData, lam: FloatArray) -> float:
    """Upper bound on t* proven by a dual vector λ (p-space, stacked like p).

    Write λ_i in cone coordinates (λ_i / D_i) as λ_n n̄ + λ_t, δ_i = λ_n − μ_i‖λ_t‖ (for a
    frictionless contact δ_i = λ_n and "μ_i" = 1 below, its constraint being f_n ≥ t). Any
    internal force p = E y with ‖f_t,i‖ ≤ μ_i f_n,i − t and Σ f_n = 1 has

        λ_iᵀp_i ≥ λ_n f_n,i − ‖λ_t‖(μ_i f_n,i − t) = δ_i f_n,i + ‖λ_t,i‖ t,
        Σ λ_iᵀp_i = (Eᵀλ)ᵀy ≤ ‖Eᵀλ‖ ‖p‖.

    *General bound* (t ≥ 0, so f_n,i ≥ t/μ_i, ‖p‖ ≤ Σ‖p_i‖ ≤ max_i 1/(α_i min D_i) =: F):

        t* ≤ (‖Eᵀλ‖ F + Σ δ_i⁻) / Σ_i (δ_i⁺/μ_i + ‖λ_t,i‖).

    *Strict bound* (every δ_i ≥ 0, t ∈ [−1, 0]: f_n,i ≥ t/μ_i, so Σδ_i f_n,i ≥
    δ_min + t Σ(δ_i − δ_min)/μ_i, and ‖p‖ ≤ Y := max_i (1 + μ_i)/min D_i · (1 + 2Σ 1/μ_i)
    + n / min_i min D_i):

        t* ≤ −(δ_min − ‖Eᵀλ‖ Y) / (Σ (δ_i − δ_min)/μ_i + Σ ‖λ_t,i‖),

    negative when δ_min > ‖Eᵀλ‖ Y: λ in the interior of every dual cone proves a grasp
    strictly not prehensile, never possible when t* = 0 (a marginal grasp). (If t* < −1
    the conclusion t* < 0 holds anyway.) The smaller bound is returned. A point contact
    with μ = 0 has an empty cone interior: t* ≤ 0 outright.
    """
    r = float(np.linalg.norm(data.E.T @ lam)) if data.E.shape[1] else 0.0
    num_neg = denom = factor = 0.0
    deltas, mus, lts, inv_d = [], [], [], []
    for s, axis, w, mu, model in zip(
        data.slices, data.axes, data.weights, data.friction, data.models, strict=True
    ):
        lu = lam[s] / w
        ln = float(axis @ lu)
        if model == "frictionless":
            delta, lt, mu_eff, alpha = ln, 0.0, 1.0, 1.0
        else:
            if mu <= 0:
                return 0.0
            lt = float(np.linalg.norm(lu - ln * axis))
            delta, mu_eff, alpha = ln - mu * lt, float(mu), float(cone_cosine(mu))
        dmin = min(1.0, float(w.min()))
        denom += max(delta, 0.0) / mu_eff + lt
        num_neg += max(-delta, 0.0)
        factor = max(factor, 1.0 / (alpha * dmin))
        deltas.append(delta)
        mus.append(mu_eff)
        lts.append(lt)
        inv_d.append(1.0 / dmin)
    general = (r * factor + num_neg) / denom if denom > 0 else np.inf
    d_arr, mu_arr, inv_arr = np.array(deltas), np.array(mus), np.array(inv_d)
    if d_arr.size == 0 or d_arr.min() < 0:
        return general
    Y = float(
        np.max((1 + mu_arr) * inv_arr) * (1 + 2 * np.sum(1 / mu_arr)) + d_arr.size * inv_arr.max()
    )
    lead = float(d_arr.min()) - r * Y
    spread = float(np.sum((d_arr - d_arr.min()) / mu_arr) + np.sum(lts))
    if lead <= 0:
        return general
    strict = -lead / spread if spread > 0 else -np.inf
    return min(general, strict)


def friction_margins(data: ContactData, forces: tuple[FloatArray, ...]) -> FloatArray:
    """σ_f,i of Eq. (11) for each contact force (weighted norm for soft fingers)."""
    out = np.empty(len(forces))
    for i, f in enumerate(forces):
        un = float(data.axes[i] @ f)
        if data.models[i] == "frictionless":
            out[i] = -un
        else:
            alpha = float(cone_cosine(data.friction[i]))
            out[i] = alpha * float(np.linalg.norm(data.weights[i] * f)) - un
    return out


def check_certificate(
    status: str,
    y: FloatArray,
    p_reported: FloatArray,
    dual: tuple[FloatArray, ...] | None,
    data: ContactData | None,
    rtol: float = CHECK_RTOL,
) -> CertificateCheck:
    """Verify a force-closure verdict from E, G and the contacts alone, without the solver.

    Prehensile: p = E y is recomputed; G p = 0 and p ∈ span(E) to ``rtol``; every p_i
    strictly inside its cone, μ_i f_n,i − ‖f_t,i‖ > certificate_tol · Σ f_n (weighted
    tangential part for soft fingers, f_n > that for frictionless contacts).
    Not prehensile: the dual λ gives t* ≤ t_upper ≤ margin_tol by :func:`dual_bound`.
    Marginal: both bounds within ±margin_tol. The tolerances are the defaults of
    :class:`~prehensile.closure.force.NewtonSettings`.

    Args:
        status: The verdict to verify.
        y: The internal-force coordinates of the certificate.
        p_reported: The stacked contact forces the result reports (must equal E y).
        dual: The dual certificate λ_i per contact, or None.
        data: The grasp's contact data, or None when unknown (nothing can be checked).
        rtol: Relative tolerance for G p = 0 and p ∈ span(E).

    Returns:
        A :class:`~prehensile.results.CertificateCheck` whose ``values`` are
        ``equilibrium_residual`` (:func:`equilibrium_residual`, 0 when G is unknown),
        ``span_residual`` (‖p − E Eᵀp‖ / ‖p‖), ``margin_lower`` (the lower bound on t*
        proven by p, −inf if none) and ``margin_upper`` (the upper bound proven by λ, inf if
        none).
    """
    if data is None:
        return CertificateCheck(False, "none", "no data", _values(0.0, 0.0, -np.inf, np.inf))
    p = data.E @ y[: data.E.shape[1]] if data.E.shape[1] else np.zeros(data.E.shape[0])
    eq_res = 0.0
    if data.G is not None and np.linalg.norm(p) > 0:
        eq_res = equilibrium_residual(data.G, p)
    span_res = 0.0
    if np.linalg.norm(p) > 0:
        span_res = float(np.linalg.norm(p - data.E @ (data.E.T @ p)) / np.linalg.norm(p))
    lower = primal_bound(data, p)
    upper = np.inf if dual is None else dual_bound(data, np.concatenate(dual))
    values = _values(eq_res, span_res, lower, upper)
    consistent = bool(
        np.allclose(p, p_reported, rtol=1e-9, atol=1e-12 * (1 + np.abs(p).max(initial=0)))
    )
    base_ok = eq_res <= rtol and span_res <= rtol and consistent
    certificate_tol = DEFAULT_SETTINGS.certificate_tol
    margin_tol = DEFAULT_SETTINGS.margin_tol
    if status == "prehensile":
        ok = bool(base_ok and lower > certificate_tol)
        msg = (
            f"p = E y is an internal force (‖Gp‖ rel {eq_res:.1e}) strictly inside every "
            f"cone: t* ≥ {lower:.3g}"
            if ok
            else f"interior certificate fails: rel ‖Gp‖ {eq_res:.1e}, span {span_res:.1e}, "
            f"t_lower {lower:.3g}, consistent {consistent}"
        )
        return CertificateCheck(ok, "interior_force", msg, values)
    if status == "not_prehensile":
        ok = bool(upper <= margin_tol)
        msg = f"dual certificate proves t* ≤ {upper:.3g}" + ("" if ok else " (too large)")
        return CertificateCheck(ok, "dual", msg, values)
    if status == "marginal":
        ok = bool(upper <= margin_tol and lower >= -margin_tol and base_ok)
        return CertificateCheck(ok, "both", f"{lower:.3g} ≤ t* ≤ {upper:.3g}", values)
    return CertificateCheck(False, "none", f"{UNDECIDED}: no certificate", values)


def equilibrium_residual(G: FloatArray, p: FloatArray) -> float:
    """‖G p‖ / (‖G‖ ‖p‖) in the user's frame and on G normalised, the larger of the two.

    On Gn = T G / c (:func:`~prehensile.numerics.linalg.normalised_wrenches`: moments about
    the grasp's central point, force and moment rows of unit size) the residual does not
    depend on the origin or the length unit; the user's frame alone weighs the moment
    imbalance about the central point by 1/(distance to the origin), so it loosens at far
    origins. Taking the larger keeps the test at least as strict as either, in every frame.
    """
    pn = float(np.linalg.norm(p))
    scale = norm2(G) * pn
    if not scale > 0:
        return 0.0
    user = float(np.linalg.norm(G @ p)) / scale
    Gn = normalised_wrenches(G)[0]
    scale_n = norm2(Gn) * pn
    normalised = float(np.linalg.norm(Gn @ p)) / scale_n if scale_n > 0 else 0.0
    return max(user, normalised)


def _values(eq_res: float, span_res: float, lower: float, upper: float) -> dict[str, float]:
    return {
        "equilibrium_residual": eq_res,
        "span_residual": span_res,
        "margin_lower": float(lower),
        "margin_upper": float(upper),
    }
