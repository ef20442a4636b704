"""The certificates of a grip, of a load that cannot be held, and of a capacity, checked.

Everything here is recomputed from the grasp's matrices (G, E, J, K), the contacts' cones,
the effort limits τmax and the load, never from a solver's internals: the particular forces
p_w a certificate is stated with are checked too (:func:`particular_residual`), since a p_w
that were any other solution of G p_w + w = 0 would make forces the hand cannot produce
look controllable.

The grip's constraints (p = p_w + E y, Eq. 9)
    p_i − f_min n̄_i ∈ K_i for every contact, K_i = {p : μ_i n̄ᵀp ≥ ‖D (p − n̄ n̄ᵀp)‖}
    (D the weights of :attr:`~prehensile.Contact.norm_weights`; frictionless: p ≥ 0; a
    point contact with μ = 0: the ray of the normal), and τmax ∓ Jᵀp ≥ 0 (rows of finite
    limits; a zero limit forces J_jᵀp = 0).

Dual cone
    K_i* = {λ : n̄ᵀλ ≥ μ_i ‖D⁻¹(λ − n̄ n̄ᵀλ)‖}: for p ∈ K_i, λᵀp ≥ λ_n p_n − ‖D⁻¹λ_t‖‖D p_t‖
    ≥ (λ_n − μ‖D⁻¹λ_t‖) p_n ≥ 0 (frictionless: λ ≥ 0; μ = 0: n̄ᵀλ ≥ 0, λ_t free).

Farkas alternative (a load that cannot be held)
    Take λ_i ∈ K_i*, ν± ≥ 0 (zero on joints without a limit, any sign where the limit is 0)
    and v = λ − J(ν⁺ − ν⁻). Every grip has ::

        0 ≤ Σ λ_iᵀ(p_i − f_min n̄_i) + ν⁺ᵀ(τmax − Jᵀp) + ν⁻ᵀ(τmax + Jᵀp)
          = vᵀp − f_min Σ λ_iᵀn̄_i + τmaxᵀ(ν⁺ + ν⁻)
          = vᵀp_w + (Eᵀv)ᵀy − f_min Σ λ_iᵀn̄_i + τmaxᵀ(ν⁺ + ν⁻).

    So Eᵀv = 0 and vᵀp_w + τmaxᵀ(ν⁺ + ν⁻) − f_min Σ λ_iᵀn̄_i < 0 prove that no grip exists.
    With a residual r = Eᵀv ≠ 0 (rounding), the same inequality proves that no grip has
    ‖y‖ < ``|value|`` / ‖r‖, reported as ``force_bound``.

Weak duality (the optimal grip)
    For the effort f(y) = ½ (p_w + E y)ᵀ M (p_w + E y), M = J Jᵀ + ρ‖J‖_F² I (torque) or I
    (force), H = EᵀME and g = EᵀM p_w: the Lagrangian f(y) − vᵀ(p_w + E y) + f_min Σλᵀn̄ −
    τmaxᵀ(ν⁺ + ν⁻) is smallest at H y = Eᵀv − g, so every grip's effort is at least ::

        q(λ, ν) = ½ p_wᵀM p_w − ½ (Eᵀv − g)ᵀH⁻¹(Eᵀv − g) − vᵀp_w + f_min Σλᵀn̄ − τmaxᵀ(ν⁺ + ν⁻),

    for any λ_i ∈ K_i*, ν± ≥ 0: f(y) − q is an upper bound on the grip's distance to optimal.

Capacity
    With p = s p_w1 + E y (p_w1 the particular forces of the unit load w), the same sum gives
    0 ≤ s vᵀp_w1 + (Eᵀv)ᵀy − f_min Σλᵀn̄ + τmaxᵀ(ν⁺ + ν⁻), so Eᵀv = 0 and vᵀp_w1 < 0 prove
    s ≤ s_hi = (τmaxᵀ(ν⁺ + ν⁻) − f_min Σλᵀn̄) / (−vᵀp_w1). Unbounded capacity is proven by a
    grip at s = 0 and a direction d = p_w1 + E dy in every K_i with J_jᵀd = 0 on every
    limited joint: (s, y + s dy) is a grip for every s ≥ 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..numerics.linalg import RANK_RTOL, norm2, normalised_wrenches
from ..results import CertificateCheck

FloatArray = NDArray[np.float64]

#: Relative tolerance of G p + w = 0 and of p − p_w ∈ range(E) for a grip.
CHECK_RTOL = 1e-9
#: A Farkas or capacity certificate's residual ‖Eᵀv‖ must be below this times the dual's
#: size ‖λ‖ + ‖J‖_F ‖ν⁺ − ν⁻‖ (its
#: consequence then holds for every grip with ‖y‖ up to ``force_bound``, reported).
DUAL_RTOL = 1e-9
#: A Farkas value must be below −DUAL_RTOL times the sum of the magnitudes of its terms.
#: The optimality gap recomputed by a check may exceed the reported one by this fraction of
#: the effort (rounding).
GAP_SLACK = 1e-10


@dataclass(frozen=True, eq=False)
class GripData:
    """The plain data a grip certificate is checked against (no solver arrays).

    Attributes:
        G: d x m grasp matrix.
        K: m x m stiffness of the particular forces p_w = −K Gᵀ δ (the grasp's, or I).
        E: m x h controllable internal forces.
        J: m x q Jacobian, or None (no joints).
        effort_limits: (q,) τmax (inf: none).
        slices: Force components of each contact.
        axes: n̄_i of each contact, in its components.
        weights: The diagonal of D_i (ones but a soft finger's torsion).
        friction: μ_i.
        models: Contact models.
        labels: Contact names, for messages.
        f_min: The least normal force.
        effort: ``"torque"`` or ``"force"``.
        force_weight: ρ‖J‖_F² of the torque effort (0 for the force effort).
    """

    G: FloatArray
    K: FloatArray
    E: FloatArray
    J: FloatArray | None
    effort_limits: FloatArray
    slices: tuple[slice, ...]
    axes: tuple[FloatArray, ...]
    weights: tuple[FloatArray, ...]
    friction: FloatArray
    models: tuple[str, ...]
    labels: tuple[str, ...]
    f_min: float
    effort: str
    force_weight: float

    def metric(self) -> FloatArray:
        """M of the effort ½ pᵀM p."""
        m = self.E.shape[0]
        if self.effort == "force" or self.J is None:
            return np.eye(m)
        return self.J @ self.J.T + self.force_weight * np.eye(m)


def _split(lam: FloatArray, axis: FloatArray, weights: FloatArray) -> tuple[float, float]:
    """(n̄ᵀx, ‖W (x − n̄ n̄ᵀx)‖) of a contact's components x, W a diagonal weight."""
    n = float(axis @ lam)
    t = weights * (lam - n * axis)
    return n, float(np.linalg.norm(t))


def cone_margins(data: GripData, p: FloatArray, shift: float) -> FloatArray:
    """μ_i (n̄ᵀp_i − shift) − ‖D p_t‖ per contact: ≥ 0 iff p_i − shift n̄_i ∈ K_i.

    Frictionless: n̄ᵀp_i − shift. A point contact with μ = 0 (a ray): n̄ᵀp_i − shift when
    its tangential part is zero to CHECK_RTOL of ‖p_i‖, else minus that part.
    """
    out = np.empty(len(data.slices))
    for i, s in enumerate(data.slices):
        pn, pt = _split(p[s], data.axes[i], data.weights[i])
        mu = float(data.friction[i])
        if data.models[i] == "frictionless":
            out[i] = pn - shift
        elif mu == 0.0:
            size = max(float(np.linalg.norm(p[s])), 1e-300)
            out[i] = pn - shift if pt <= CHECK_RTOL * size else -pt
        else:
            out[i] = mu * (pn - shift) - pt
    return out


def dual_margins(data: GripData, lam: FloatArray) -> FloatArray:
    """n̄ᵀλ_i − μ_i ‖D⁻¹λ_t‖ per contact: ≥ 0 iff λ_i ∈ K_i* (frictionless: λ_i; μ = 0: n̄ᵀλ_i)."""
    out = np.empty(len(data.slices))
    for i, s in enumerate(data.slices):
        ln, lt = _split(lam[s], data.axes[i], 1.0 / data.weights[i])
        mu = float(data.friction[i])
        out[i] = ln if data.models[i] == "frictionless" or mu == 0.0 else ln - mu * lt
    return out


def equilibrium_residual(G: FloatArray, p: FloatArray, w: FloatArray) -> float:
    """‖G p + w‖ / (‖G‖‖p‖ + ‖w‖), in the user's frame and on G normalised: the larger."""
    scale = norm2(G) * float(np.linalg.norm(p)) + float(np.linalg.norm(w))
    if not scale > 0:
        return 0.0
    user = float(np.linalg.norm(G @ p + w)) / scale
    Gn, W = normalised_wrenches(G)
    c = max(float(np.abs(G).max()), 1e-300)
    wn = W @ w / c
    scale_n = norm2(Gn) * float(np.linalg.norm(p)) + float(np.linalg.norm(wn))
    normalised = float(np.linalg.norm(Gn @ p + wn)) / scale_n if scale_n > 0 else 0.0
    return max(user, normalised)


def particular_residual(data: GripData, w: FloatArray, p_w: FloatArray) -> float:
    """How far p_w is from the stiffness's particular forces of the load w (0: they are).

    p_w = −K Gᵀ δ for the displacement δ with G p_w + w = 0
    (:mod:`prehensile.quality.grasp_stiffness`), i.e. x = K⁻¹ p_w ∈ R(Gᵀ): the larger of
    p_w's equilibrium residual (:func:`equilibrium_residual`) and ‖x − Π x‖ / s, Π the
    orthogonal projector onto R(Gᵀ) (from the SVD of G normalised, singular values below
    RANK_RTOL of the largest dropped) and s = ‖ ``|K⁻¹|`` (``|p_w|`` + ``|K| |x|``) ‖ the
    size the rounding of p_w and of the solve for x is bounded by (entrywise absolute
    values: a stiffness of 1e12 N/m beside 1 N/m is no reason to fail).
    """
    top = max(float(np.abs(p_w).max(initial=0.0)), float(np.abs(w).max(initial=0.0)))
    if top > 0:  # homogeneous in (w, p_w): scaled so that no norm under- or overflows
        p_w, w = p_w / top, w / top
    eq = equilibrium_residual(data.G, p_w, w)
    if not np.any(p_w):
        return eq
    K_inv = np.linalg.inv(data.K)
    x = K_inv @ p_w
    scale = float(np.linalg.norm(np.abs(K_inv) @ (np.abs(p_w) + np.abs(data.K) @ np.abs(x))))
    Gn, _ = normalised_wrenches(data.G)
    _, sv, Vt = np.linalg.svd(Gn, full_matrices=False)
    V = Vt[sv > RANK_RTOL * sv[0]].T if sv.size and sv[0] > 0 else np.zeros((x.size, 0))
    outside = float(np.linalg.norm(x - V @ (V.T @ x)))
    return max(eq, outside / scale if scale > 0 else np.inf)


def span_residual(E: FloatArray, x: FloatArray, scale: float = 0.0) -> float:
    """‖x − E Eᵀx‖ / max(‖x‖, scale) (0 for x = 0): how far x is from range(E).

    ``scale`` is the size of the forces x is a difference of (x = p − p_w is computed with
    their rounding, which a small x would magnify).
    """
    size = max(float(np.linalg.norm(x)), scale)
    if size == 0:
        return 0.0
    return float(np.linalg.norm(x - E @ (E.T @ x))) / size


def torque_slack(data: GripData, p: FloatArray) -> float:
    """The least τmax_j − ``|J_jᵀp|`` over the limited joints (inf when there are none).

    A zero limit is an equality, J_jᵀp = 0, which floating point meets to rounding only: its
    slack counts as 0 when ``|J_jᵀp|`` ≤ CHECK_RTOL ‖J_j‖ ‖p‖.
    """
    if data.J is None:
        return np.inf
    tau = data.J.T @ p
    limits = data.effort_limits
    finite = np.isfinite(limits)
    if not finite.any():
        return np.inf
    slack = limits[finite] - np.abs(tau[finite])
    zero = limits[finite] == 0
    if zero.any():
        size = np.linalg.norm(data.J[:, finite][:, zero], axis=0) * float(np.linalg.norm(p))
        rounding = np.abs(tau[finite][zero]) <= CHECK_RTOL * size
        slack[zero] = np.where(rounding, 0.0, slack[zero])
    return float(np.min(slack))


def effort_value(data: GripData, p: FloatArray) -> float:
    """½ pᵀM p (module docstring)."""
    return 0.5 * float(p @ data.metric() @ p)


def combined(
    data: GripData, lam: FloatArray, nu_plus: FloatArray, nu_minus: FloatArray
) -> FloatArray:
    """The combination v = λ − J(ν⁺ − ν⁻)."""
    if data.J is None:
        return lam.copy()
    return lam - data.J @ (nu_plus - nu_minus)


def dual_size(data: GripData, lam: FloatArray, nu_plus: FloatArray, nu_minus: FloatArray) -> float:
    """‖λ‖ + ‖J‖_F ‖ν⁺ − ν⁻‖: the scale a dual's residual ‖Eᵀv‖ is measured against."""
    size = float(np.linalg.norm(lam))
    if data.J is not None and nu_plus.size:
        size += float(np.linalg.norm(data.J)) * float(np.linalg.norm(nu_plus - nu_minus))
    return size


def limit_terms(data: GripData, nu_plus: FloatArray, nu_minus: FloatArray) -> tuple[float, bool]:
    """(τmaxᵀ(ν⁺ + ν⁻), valid): valid when ν± ≥ 0 and zero on the joints without a limit."""
    if nu_plus.size == 0:
        return 0.0, True
    if nu_plus.min(initial=0.0) < 0 or nu_minus.min(initial=0.0) < 0:
        return np.nan, False
    free = ~np.isfinite(data.effort_limits)
    if np.any(nu_plus[free] != 0) or np.any(nu_minus[free] != 0):
        return np.nan, False
    bounded = ~free
    return float(data.effort_limits[bounded] @ (nu_plus + nu_minus)[bounded]), True


def dual_function(
    data: GripData, p_w: FloatArray, lam: FloatArray, nu_plus: FloatArray, nu_minus: FloatArray
) -> float:
    """q(λ, ν) of the module docstring (−inf when λ ∉ K* or ν is not admissible)."""
    limits, ok = limit_terms(data, nu_plus, nu_minus)
    if not ok or dual_margins(data, lam).min(initial=0.0) < 0:
        return -np.inf
    M = data.metric()
    E = data.E
    v = combined(data, lam, nu_plus, nu_minus)
    normal = sum(float(data.axes[i] @ lam[s]) for i, s in enumerate(data.slices))
    q = 0.5 * float(p_w @ M @ p_w) - float(v @ p_w) + data.f_min * normal - limits
    if E.shape[1]:
        H = E.T @ M @ E
        r = E.T @ v - E.T @ (M @ p_w)
        q -= 0.5 * float(r @ np.linalg.solve(H, r))
    return q


def farkas(
    data: GripData, p_w: FloatArray, lam: FloatArray, nu_plus: FloatArray, nu_minus: FloatArray
) -> tuple[float, float, float, bool]:
    """(value, residual, magnitude, admissible) of a Farkas certificate (module docstring).

    value = vᵀp_w + τmaxᵀ(ν⁺ + ν⁻) − f_min Σλᵀn̄, residual = ‖Eᵀv‖ / :func:`dual_size`
    (v may vanish: the torques alone can refute a grip), magnitude the sum of
    the terms' absolute values; admissible when λ ∈ K* and ν is admissible.
    """
    limits, ok = limit_terms(data, nu_plus, nu_minus)
    ok = ok and bool(dual_margins(data, lam).min(initial=0.0) >= 0)
    v = combined(data, lam, nu_plus, nu_minus)
    normal = sum(float(data.axes[i] @ lam[s]) for i, s in enumerate(data.slices))
    value = float(v @ p_w) + (limits if ok else 0.0) - data.f_min * normal
    size = dual_size(data, lam, nu_plus, nu_minus)
    residual = float(np.linalg.norm(data.E.T @ v)) / size if size > 0 else np.inf
    magnitude = abs(float(v @ p_w)) + abs(limits if ok else 0.0) + abs(data.f_min * normal)
    return value, residual, magnitude, ok


def check_grip(
    data: GripData,
    w: FloatArray,
    p_w: FloatArray,
    p: FloatArray,
    dual: tuple[FloatArray, FloatArray, FloatArray] | None,
    gap: float,
) -> CertificateCheck:
    """A held load: equilibrium, controllable, strictly inside, torques, and optimality.

    ``values``: ``equilibrium_residual``, ``particular_residual`` (of ``p_w``,
    :func:`particular_residual`), ``span_residual``, ``cone_margin`` (the least
    margin of :func:`cone_margins` at f_min), ``torque_slack``, ``effort``,
    ``dual_value`` (q(λ, ν), −inf without a dual) and ``gap`` (effort − dual value).
    """
    eq = equilibrium_residual(data.G, p, w)
    particular = particular_residual(data, w, p_w)
    span = span_residual(data.E, p - p_w, max(float(np.linalg.norm(p)), float(np.linalg.norm(p_w))))
    cone = float(cone_margins(data, p, data.f_min).min(initial=np.inf))
    slack = torque_slack(data, p)
    f = effort_value(data, p)
    q = -np.inf if dual is None else dual_function(data, p_w, *dual)
    values = {
        "equilibrium_residual": eq,
        "particular_residual": particular,
        "span_residual": span,
        "cone_margin": cone,
        "torque_slack": slack,
        "effort": f,
        "dual_value": q,
        "gap": f - q,
    }
    feasible = (
        eq <= CHECK_RTOL
        and particular <= CHECK_RTOL
        and span <= CHECK_RTOL
        and cone >= 0
        and slack >= 0
    )
    optimal = f - q <= max(gap, 0.0) + GAP_SLACK * abs(f)
    if not feasible:
        msg = (
            f"not a grip: ‖Gp + w‖ rel {eq:.1e}, particular forces {particular:.1e}, span "
            f"{span:.1e}, least cone margin {cone:.3g}, torque slack {slack:.3g}"
        )
        return CertificateCheck(False, "grip", msg, values)
    if dual is not None and not optimal:
        msg = f"the dual bound {q:.6g} is {f - q:.3g} below the effort {f:.6g} (gap {gap:.3g})"
        return CertificateCheck(False, "grip", msg, values)
    msg = f"p holds the load strictly inside every cone (‖Gp + w‖ rel {eq:.1e})"
    if dual is not None:
        msg += f"; effort {f:.6g} within {f - q:.2g} of optimal"
    return CertificateCheck(True, "grip", msg, values)


def check_farkas(
    data: GripData,
    p_w: FloatArray,
    dual: tuple[FloatArray, FloatArray, FloatArray],
    w: FloatArray | None = None,
) -> CertificateCheck:
    """A load that cannot be held: λ ∈ K*, ν admissible, Eᵀv ≈ 0 and a negative value.

    With the load ``w``, p_w is checked to be its particular forces
    (:func:`particular_residual` ≤ CHECK_RTOL); without it, p_w is taken as given (the
    zero load's p_w = 0, or the solver's own use).

    ``values``: ``value``, ``residual`` (‖Eᵀv‖ / :func:`dual_size`), ``dual_margin`` (least of
    :func:`dual_margins`), ``force_bound`` (no grip with ‖y‖ below it; inf when the
    residual is 0) and, with w, ``particular_residual``.
    """
    value, residual, magnitude, ok = farkas(data, p_w, *dual)
    v = combined(data, *dual)
    r = float(np.linalg.norm(data.E.T @ v))
    bound = abs(value) / r if r > 0 else np.inf
    values = {
        "value": value,
        "residual": residual,
        "dual_margin": float(dual_margins(data, dual[0]).min(initial=np.inf)),
        "force_bound": bound,
    }
    valid = ok and residual <= DUAL_RTOL and value < -DUAL_RTOL * magnitude
    if w is not None:
        values["particular_residual"] = particular_residual(data, w, p_w)
        valid = valid and values["particular_residual"] <= CHECK_RTOL
    msg = (
        f"no grip holds the load: the Farkas value {value:.3g} < 0 (residual {residual:.1e})"
        if valid
        else f"Farkas certificate fails: value {value:.3g}, residual {residual:.1e}, "
        f"admissible {ok}, particular forces {values.get('particular_residual', 0.0):.1e}"
    )
    return CertificateCheck(bool(valid), "farkas", msg, values)


def check_outside_range(G: FloatArray, w: FloatArray, u: FloatArray) -> CertificateCheck:
    """A load outside R(G): Gᵀu = 0 (relative to ‖G‖‖u‖) and uᵀw > 0 (relative to ‖u‖‖w‖).

    ``values``: ``residual`` (‖Gᵀu‖ / (‖G‖‖u‖)), ``work`` (uᵀw / (‖u‖‖w‖)) and
    ``force_bound`` (no p with ‖p‖ below uᵀw / ‖Gᵀu‖ balances w).
    """
    nu, nw = float(np.linalg.norm(u)), float(np.linalg.norm(w))
    scale = norm2(G) * nu
    residual = float(np.linalg.norm(G.T @ u)) / scale if scale > 0 else np.inf
    work = float(u @ w) / (nu * nw) if nu * nw > 0 else 0.0
    gtu = float(np.linalg.norm(G.T @ u))
    bound = float(u @ w) / gtu if gtu > 0 else np.inf
    values = {"residual": residual, "work": work, "force_bound": bound}
    valid = residual <= DUAL_RTOL and work > DUAL_RTOL
    msg = (
        f"the load works along a motion the contacts cannot resist (Gᵀu rel {residual:.1e})"
        if valid
        else f"range certificate fails: residual {residual:.1e}, work {work:.3g}"
    )
    return CertificateCheck(bool(valid), "outside_range", msg, values)


def dual_margins_many(data: GripData, lam: FloatArray) -> FloatArray:
    """:func:`dual_margins` of N duals at once (rows of λ, N x m): N x n."""
    out = np.empty((lam.shape[0], len(data.slices)))
    for i, s in enumerate(data.slices):
        axis = data.axes[i]
        block = lam[:, s]
        ln = block @ axis
        t = (block - ln[:, None] * axis) / data.weights[i]
        mu = float(data.friction[i])
        if data.models[i] == "frictionless" or mu == 0.0:
            out[:, i] = ln
        else:
            out[:, i] = ln - mu * np.sqrt(np.einsum("ij,ij->i", t, t))
    return out
