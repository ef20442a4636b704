"""The gradient of the load capacity, from its optimal dual variables (conic sensitivity).

The capacity s* of a load w (:mod:`prehensile.quality.capacity`) is the optimum of

    maximise s  subject to  p = s p_w1 + E y,   p_i − f_min n̄_i ∈ K_i(n_i, μ_i),
                            τmax ∓ Jᵀp ≥ 0,

p_w1 the particular forces of w. Where the optimum is unique and strictly complementary
(:mod:`prehensile.quality.capacity_gradient_kkt` makes it exact and decides that), s* is
differentiable and its derivative is that of the Lagrangian at the primal-dual optimum:
ds*/dθ = ∂L/∂θ (the envelope theorem of conic programs), with the multipliers normalised
by stationarity in s (−vᵀp_w1 = 1, v = λ − J(ν⁺ − ν⁻) the contact-space multiplier):

* effort limits: ds*/dτmax_j = ν⁺_j + ν⁻_j (0 on a joint without a limit);
* the load: p_w1 = P w (the particular operator) enters as s P w, so ds*/dw = s* Pᵀv;
  for a mass, ds*/dc = F × g_m (F = m g, g_m the moment part of ds*/dw; in the plane
  g_m (F_y, −F_x));
* friction: the cone of a point contact or soft finger is f_n ≥ ‖(f_t/μ, m_n/μ_t)‖ (in
  the coordinates u = (n̄ᵀ; T/μ; e_m/μ_t)(p − f_min n̄)), so ds*/dμ_i = −λ_tᵀf_t / μ_i and
  ds*/dμ_t,i = −λ_m m_n / μ_t,i (λ_t, f_t the tangential parts of λ_i and p_i);
* normals, through the cone: with δn ⊥ n, d[λ_uᵀu] = δnᵀ(λ_n f_t − f_n λ_t) (f_min drops
  out: the shift moves along the axis the cone turns about);
* contacts through G: the contact forces p lie in the affine set
  {p : G p + s w = 0, C p ∈ R(J) + R(Gᵀ)} (C = K⁻¹; it is s p_w1 + F_hc, Eq. 10, since
  C p_w1 ∈ R(Gᵀ) and F_hc = N(G) ∩ K(R(J) + R(Gᵀ))). Stationarity in p splits −v =
  Gᵀu + C κ with κ ∈ N(G) ∩ N(Jᵀ) (the passive directions; κ = 0 for a hand that is not
  defective), and writing p = K(Jα + Gᵀβ) gives ∂L/∂G = u pᵀ − β κᵀ. So a contact force f
  at r adds f × u_m − κ_f × β_m to ds*/dr (u_m, β_m the moment parts) and a frictionless
  contact's or a soft finger's normal enters G too.

For the contacts' gradients J is held fixed (the object-centric case: the hand's Jacobian
as it is), and so is K unless a stiffness model makes it depend on the normals; G and E
follow the contacts. Normals' gradients are tangent to the unit sphere: the derivative
along n ← (n + ε t)/‖n + ε t‖ is the gradient's dot product with t.

Along a motion (a :class:`~prehensile.GraspMotion`: dc/dθ, dn/dθ, dJ/dθ, e.g. the hand's
joints with the contacts riding their links, :func:`prehensile.grasp_motion`), J moves too,
and with it the torque rows, the controllable internal forces and, for a stiffness model,
K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ (:mod:`prehensile.model.stiffness`). The same Lagrangian gives

    ∂L/∂J = −p νᵀ − κ αᵀ + ∇_J(κᵀ C p),   ν = ν⁺ − ν⁻,

the first from the torque rows ν⁺ᵀ(τmax − Jᵀp) + ν⁻ᵀ(τmax + Jᵀp), the second from the
constraint C p ⊥ N(G) ∩ N(Jᵀ) (written Bᵀ C p = 0 with B a basis of the passive forces; B
moves with [G; Jᵀ] as dB = −[G; Jᵀ]⁺ [dG; dJᵀ] B, which with C p = Gᵀβ + Jα gives the
−β κᵀ of ∂L/∂G and this −κ αᵀ), the third from C moving with J (κᵀ J = 0 leaves
κ (Kq⁻¹ Jᵀp)ᵀ; :mod:`prehensile.model.motion_adjoint`); a model's Ks⁻¹(n) adds
∇_n(κᵀ Ks⁻¹ p) to the normals. Then ds*/dθ = Σ_i (∇_r_i·dc_i + ∇_n_i·dn_i) + ⟨∂L/∂J, dJ⟩.
On a defective hand whose J is rank-deficient, dim(R(J) + R(Gᵀ)) stays constant along the
motion only when Bᵀ dJ N(J) = 0 (else a passive force becomes controllable: the capacity
may jump), checked to :data:`MOTION_RTOL` (``"controllable_dimension"`` otherwise).

Where s* is not differentiable, the result says why instead of giving a number: the status
is not ``"bounded"`` or s* = 0, the optimum is degenerate (a tie of active constraints, a
dual or primal optimum that is not unique, not strictly complementary), the grasp has
equalities (a point contact with μ = 0 or a zero effort limit, not handled), or — for the
contacts, the load, J and a motion only — rank G < d (a small move takes the load out of
R(G): capacity 0), the dimension of F_hc may change (R(J) ∩ R(Gᵀ) ≠ {0} on a defective
hand, or the motion makes a passive force controllable), or E was given without a
stiffness. The gradients that remain valid (effort limits, friction) are still given then.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..model.motion_adjoint import (
    check_motion,
    checked_compliance,
    contact_compliance_adjoint,
    joint_compliance_adjoint,
)
from ..model.stiffness import Stiffness
from ..numerics.jsonable import jsonable
from ..numerics.linalg import RANK_RTOL, TINY, normalised_wrenches, rank, svd, svd_nullspace
from .capacity import load_capacity
from .capacity_gradient_kkt import Optimum, lstsq, polish
from .capacity_result import CapacityResult
from .grip_problem import GripProblem, effort_limits_of
from .grip_settings import DEFAULT_GRIP_SETTINGS, GripSettings
from .loads import Load

FloatArray = NDArray[np.float64]

#: The exact optimum must lie within the capacity's certified bounds [s_lo, s_hi], widened
#: by this fraction of s_hi (rounding).
BOUNDS_RTOL = 1e-9
#: The splits −v = Gᵀu + Cκ and C p = Gᵀβ + Jα must hold to this fraction of ‖v‖ and ‖Cp‖.
SPLIT_RTOL = 1e-8
#: Directions whose capacities are within this fraction of the worst one tie with it: the
#: worst capacity (a minimum over directions) is then not differentiable.
TIE_RTOL = 1e-8
#: A motion keeps dim(R(J) + R(Gᵀ)) when ``|Bᵀ dJ_l N(J)|`` is below this fraction of
#: ``|dJ_l|`` (B, N(J) orthonormal): zero but for rounding (a column of J that no contact
#: moves, and that the motion leaves zero).
MOTION_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class CapacityGradient:
    """The derivatives of a load capacity s*, or why it has none.

    Every gradient is of s* (a multiple of the load) and has the shape of its parameter;
    None where s* is not differentiable in it.

    Attributes:
        differentiable: True when s* is differentiable in every parameter below.
        reason: The first condition that failed ("" when differentiable):
            ``"unbounded"``, ``"zero_capacity"``, ``"undecided"``, ``"equalities"``,
            ``"not_converged"``, ``"infeasible"``, ``"not_strictly_complementary"``,
            ``"dual_not_unique"``, ``"primal_not_unique"``, ``"outside_bounds"``,
            ``"tied_directions"`` (the worst capacity only), or, with the effort-limit and
            friction gradients still given, ``"rank_G"``, ``"controllable_dimension"``,
            ``"no_stiffness"`` (module docstring).
        capacity: s*, exact on the optimum's active set (the certified s_lo when there is
            no optimum to make exact).
        direction: The load direction this is for (the worst one at the top level).
        effort_limits: ds*/dτmax (q,).
        wrench: ds*/dw (d,), w the direction's wrench about ``grasp.object_origin``.
        center_of_mass: ds*/dc (3, or 2) for a mass load, else None.
        positions: ds*/dr_i, n x 3 (n x 2 in the plane).
        normals: ds*/dn_i tangent to the unit sphere, n x 3 (n x 2).
        friction: ds*/dμ_i (n,), 0 for frictionless contacts.
        torsional_friction: ds*/dμ_t,i (n,), 0 but for soft fingers.
        jacobian: ds*/dJ (m x q), contacts fixed (module docstring): K moves with J on a
            defective grasp when a motion or a stiffness model is given (the default model
            with a motion alone), and is held otherwise; None for a grasp without J.
        parameters: ds*/dθ (k,) along the motion's parameters, or None without one.
        parameter_names: The motion's parameter names (empty without one).
        conditions: What was measured: ``kkt_residual``, ``complementarity``,
            ``dual_sigma``, ``primal_sigma`` (see
            :mod:`~prehensile.quality.capacity_gradient_kkt`), ``tie_gap`` at the top.
        directions: Every direction's gradient (at the top level; empty inside).
    """

    differentiable: bool
    reason: str
    capacity: float
    direction: int
    effort_limits: FloatArray | None = None
    wrench: FloatArray | None = None
    center_of_mass: FloatArray | None = None
    positions: FloatArray | None = None
    normals: FloatArray | None = None
    friction: FloatArray | None = None
    torsional_friction: FloatArray | None = None
    jacobian: FloatArray | None = None
    parameters: FloatArray | None = None
    parameter_names: tuple[str, ...] = ()
    conditions: dict[str, float] = field(default_factory=dict)
    directions: tuple[CapacityGradient, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (non-finite numbers become None)."""
        out: dict[str, Any] = jsonable(
            {
                "differentiable": self.differentiable,
                "reason": self.reason,
                "capacity": self.capacity,
                "direction": self.direction,
                "effort_limits": self.effort_limits,
                "wrench": self.wrench,
                "center_of_mass": self.center_of_mass,
                "positions": self.positions,
                "normals": self.normals,
                "friction": self.friction,
                "torsional_friction": self.torsional_friction,
                "jacobian": self.jacobian,
                "parameters": self.parameters,
                "parameter_names": list(self.parameter_names),
                "conditions": self.conditions,
                "directions": [d.to_dict() for d in self.directions],
            }
        )
        return out


def capacity_gradient(
    grasp: Grasp,
    load: Load | ArrayLike,
    effort_limits: ArrayLike | None = None,
    *,
    motion: GraspMotion | None = None,
    stiffness: ArrayLike | Stiffness | None = None,
    settings: GripSettings | None = None,
) -> CapacityGradient:
    """ds*/dθ of the load capacity (module docstring), for every direction of the load.

    The capacity is computed by :func:`~prehensile.load_capacity` (all directions in one
    call), then each direction's optimum is made exact and its derivatives taken from its
    multipliers; several grasps take one call each.

    Args:
        grasp: The grasp (a grasp without K uses K = I).
        load: A :class:`Load` or wrenches, as :func:`~prehensile.load_capacity` takes them.
        effort_limits: τmax per actuated DoF, as :func:`~prehensile.load_capacity`.
        motion: Derivatives of the contacts and of J along parameters θ (e.g.
            :func:`prehensile.grasp_motion` for the hand's joints): gives ``parameters``.
        stiffness: The stiffness the grasp was built with (as ``Hand.grasp`` takes it): a
            :class:`~prehensile.Stiffness` (the default isotropic one if None), whose K
            moves with J and the normals, or an m x m matrix, held constant. It matters
            (and is checked against the grasp's K) only for a defective grasp (h < h0),
            with a motion or a stiffness given; without either, K is held.
        settings: Tolerances and f_min (:class:`GripSettings`).

    Returns:
        The worst direction's :class:`CapacityGradient`, every direction's in
        ``directions``.

    Raises:
        InvalidInputError: naming the argument, as :func:`~prehensile.load_capacity`; a
            motion that does not match the grasp (shapes), a stiffness that does not give
            the grasp's K.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    if motion is not None:
        check_motion(grasp, motion)
    s = DEFAULT_GRIP_SETTINGS if settings is None else settings
    result = load_capacity(grasp, load, effort_limits, settings=s)
    problem = GripProblem(grasp, effort_limits_of(grasp, effort_limits), "force", s)
    model = _Model(grasp, problem, _stiffness_model(grasp, stiffness, motion), motion)
    forces = None
    if isinstance(load, Load) and load.mass is not None:
        forces = result.wrenches[:, : result.wrenches.shape[1] // 2]
    each = tuple(
        _direction(problem, model, result, k, None if forces is None else forces[k])
        for k in range(result.wrenches.shape[0])
    )
    worst = result.worst_direction
    top = each[worst]
    ties = [
        k for k, g in enumerate(each)
        if k != worst and result.statuses[k] == "bounded"
        and abs(g.capacity - top.capacity) <= TIE_RTOL * max(abs(top.capacity), TINY)
    ]  # fmt: skip
    others = [g.capacity for k, g in enumerate(each) if k != worst]
    gap = (min(others) - top.capacity) / max(abs(top.capacity), TINY) if others else np.inf
    conditions = {**top.conditions, "tie_gap": float(gap)}
    if ties and top.differentiable:
        top = CapacityGradient(False, "tied_directions", top.capacity, worst)
    return replace(top, conditions=conditions, directions=each)


def _stiffness_model(
    grasp: Grasp, stiffness: ArrayLike | Stiffness | None, motion: GraspMotion | None
) -> Stiffness | None:
    """The stiffness model whose K moves with J and n, where it matters; None: K held."""
    if grasp.J is None or grasp.K is None or grasp.h == grasp.h0:
        return None  # F_hc = N(G) (or no stiffness at all): K plays no part
    if motion is None and stiffness is None:
        return None  # J fixed, and the default model's K does not depend on the normals
    return checked_compliance(grasp, stiffness)[1]


class _Model:
    """What the contacts' gradient needs from the grasp model, decided once per grasp."""

    def __init__(
        self,
        grasp: Grasp,
        problem: GripProblem,
        stiffness: Stiffness | None = None,
        motion: GraspMotion | None = None,
    ) -> None:
        self.grasp = grasp
        self.problem = problem
        self.stiffness = stiffness
        self.motion = motion
        G, J = grasp.G, grasp.J
        self.reason: str | None = None
        self.B = np.zeros((grasp.m, 0))
        self.C: FloatArray | None = None
        if grasp.rank_G < grasp.d:
            self.reason = "rank_G"
            return
        if grasp.h == grasp.h0:
            return  # F_hc = N(G): κ = 0, the stiffness plays no part
        if grasp.K is None or J is None:
            self.reason = "no_stiffness"
            return
        self.C = np.asarray(np.linalg.inv(grasp.K), dtype=np.float64)
        Gn = normalised_wrenches(G)[0]
        Jn = J / max(float(np.linalg.norm(J)), TINY)
        # dim(R(J) + R(Gᵀ)) is locally constant in G only when the sum is direct
        if rank(np.hstack([Gn.T, Jn])) != grasp.d + rank(Jn):
            self.reason = "controllable_dimension"
            return
        _, sv, Vt = svd(np.vstack([Gn, Jn.T]), True)
        r = int(np.count_nonzero(sv > RANK_RTOL * max(sv[0], TINY)))
        self.B = np.ascontiguousarray(Vt[r:].T)  # N(G) ∩ N(Jᵀ): the passive forces
        if self.B.shape[1] != grasp.h0 - grasp.h:
            self.reason = "controllable_dimension"
        elif motion is not None and motion.jacobian is not None and self.B.shape[1]:
            if _motion_grows_controllable(self.B, J, motion.jacobian):
                self.reason = "controllable_dimension"

    def splits(
        self, v: FloatArray, p: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None:
        """(u, κ, β) of −v = Gᵀu + Cκ and C p = Gᵀβ + Jα, or None if they do not hold."""
        G = self.grasp.G
        d = G.shape[0]
        if self.C is None:
            u = lstsq(G.T, -v)
            kappa = np.zeros_like(v)
            beta = np.zeros(d)
            res = float(np.linalg.norm(G.T @ u + v))
            ok = res <= SPLIT_RTOL * max(float(np.linalg.norm(v)), TINY)
            return (u, kappa, beta, np.zeros(0)) if ok else None
        J = self.grasp.J
        assert J is not None
        CB = self.C @ self.B
        uk = lstsq(np.hstack([G.T, CB]), -v)
        u, kappa = uk[:d], self.B @ uk[d:]
        Cp = self.C @ p
        ba = lstsq(np.hstack([G.T, J]), Cp)
        beta = ba[:d]
        r1 = float(np.linalg.norm(G.T @ u + self.C @ kappa + v))
        r2 = float(np.linalg.norm(G.T @ beta + J @ ba[d:] - Cp))
        ok = r1 <= SPLIT_RTOL * max(float(np.linalg.norm(v)), TINY) and r2 <= SPLIT_RTOL * max(
            float(np.linalg.norm(Cp)), TINY
        )
        return (u, kappa, beta, ba[d:]) if ok else None


def _direction(
    problem: GripProblem, model: _Model, result: CapacityResult, k: int, force: Any
) -> CapacityGradient:
    """One direction's gradient (module docstring)."""
    status = result.statuses[k]
    s_lo, s_hi = float(result.capacities[k]), float(result.upper_bounds[k])
    if status == "unbounded":
        return CapacityGradient(False, "unbounded", s_lo, k)
    if status in ("outside_range", "zero_load_not_held") or (status == "bounded" and s_hi == 0):
        return CapacityGradient(False, "zero_capacity", s_lo, k)
    if status != "bounded":
        return CapacityGradient(False, "undecided", s_lo, k)
    if problem.equalities:
        return CapacityGradient(False, "equalities", s_lo, k)
    E = problem.E
    p1 = problem.particular.forces(result.wrenches[k : k + 1])[0]
    y0 = E.T @ (result.grips[k] - s_lo * p1)
    M = np.column_stack([problem.R @ p1, problem.A])
    opt = polish(M, problem.r0, problem.starts, problem.sizes, np.r_[s_lo, y0])
    if opt.failed is not None:
        return CapacityGradient(False, opt.failed, s_lo, k, conditions=opt.values)
    s = opt.s
    if not s_lo - BOUNDS_RTOL * s_hi <= s <= s_hi * (1 + BOUNDS_RTOL):
        return CapacityGradient(False, "outside_bounds", s_lo, k, conditions=opt.values)
    return _gradients(problem, model, result, k, force, opt, p1)


def _gradients(
    problem: GripProblem, model: _Model, result: CapacityResult, k: int, force: Any,
    opt: Optimum, p1: FloatArray,
) -> CapacityGradient:  # fmt: skip
    """The derivatives at the exact optimum ``opt`` (module docstring)."""
    grasp = problem.grasp
    s = opt.s
    p = s * p1 + problem.E @ opt.x[1:]
    lam, nu_plus, nu_minus = problem.split(opt.lam)
    v = problem.combined((lam, nu_plus, nu_minus))
    n = len(grasp.contacts)
    d_friction = np.zeros(n)
    d_torsion = np.zeros(n)
    cone_normals = np.zeros((n, grasp.contacts[0].dim if n else 3))
    for i, (c, sl) in enumerate(zip(grasp.contacts, grasp.slices, strict=True)):
        if c.model == "frictionless":
            continue
        nrm = c.normal
        f, lf = p[sl][: c.dim], lam[sl][: c.dim]
        fn, ln = float(nrm @ f), float(nrm @ lf)
        ft, lt = f - fn * nrm, lf - ln * nrm
        d_friction[i] = -float(lt @ ft) / c.friction
        cone_normals[i] = ln * ft - fn * lt
        if c.model == "soft_finger":
            d_torsion[i] = -float(lam[sl][3] * p[sl][3]) / c.torsional_friction
    reason = model.reason
    out: dict[str, Any] = {}
    if reason != "rank_G":
        d_wrench = s * (problem.particular.P.T @ v)
        out["wrench"] = d_wrench
        if force is not None:
            gm = d_wrench[force.size :]
            out["center_of_mass"] = (
                np.cross(force, gm) if force.size == 3 else gm[0] * np.array([force[1], -force[0]])
            )
    if reason is None:
        parts = model.splits(v, p)
        if parts is None:
            reason = "not_converged"
        else:
            u, kappa, beta, alpha = parts
            out["positions"], g_normals = _through_G(grasp, u, p, beta, kappa)
            stiff = model.stiffness
            if stiff is not None:
                g_normals += contact_compliance_adjoint(
                    grasp.contacts, grasp.slices, stiff, kappa, p
                )
            out["normals"] = _tangent(grasp, g_normals + cone_normals)
            if grasp.J is not None:
                out["jacobian"] = _through_J(grasp.J, stiff, p, nu_plus - nu_minus, kappa, alpha)
            if model.motion is not None:
                out["parameters"] = _along(model.motion, out)
                out["parameter_names"] = model.motion.names
    return CapacityGradient(
        reason is None, reason or "", s, k, effort_limits=nu_plus + nu_minus,
        friction=d_friction, torsional_friction=d_torsion, conditions=opt.values, **out,
    )  # fmt: skip


def _through_G(
    grasp: Grasp, u: FloatArray, p: FloatArray, beta: FloatArray, kappa: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """d/dr and d/dn (not yet projected) of uᵀG p − βᵀG κ, contact by contact."""
    n = len(grasp.contacts)
    k = grasp.contacts[0].dim
    d_pos, d_nrm = np.zeros((n, k)), np.zeros((n, k))
    origin = np.asarray(grasp.object_origin, dtype=float)
    for mult, forces in ((u, p), (-beta, kappa)):
        uf, um = mult[:k], mult[k:]
        for i, (c, sl) in enumerate(zip(grasp.contacts, grasp.slices, strict=True)):
            x = forces[sl]
            r = c.position - origin
            f = x[0] * c.normal if c.model == "frictionless" else x[:k]
            if k == 3:
                d_pos[i] += np.cross(f, um)
            else:
                d_pos[i] += um[0] * np.array([f[1], -f[0]])
            if c.model == "frictionless":
                arm = np.cross(um, r) if k == 3 else um[0] * np.array([-r[1], r[0]])
                d_nrm[i] += x[0] * (uf + arm)
            elif c.model == "soft_finger":
                d_nrm[i] += x[3] * um
    return d_pos, d_nrm


def _through_J(
    J: FloatArray, stiffness: Stiffness | None, p: FloatArray, nu: FloatArray,
    kappa: FloatArray, alpha: FloatArray,
) -> FloatArray:  # fmt: skip
    """∂L/∂J = −p νᵀ − κ αᵀ + ∇_J(κᵀ C p) (module docstring); κ = 0 on a hand not defective."""
    out: FloatArray = -np.outer(p, nu)
    if alpha.size:
        out -= np.outer(kappa, alpha)
    if stiffness is not None:
        out += joint_compliance_adjoint(stiffness, J, kappa, p)
    return out


def _along(motion: GraspMotion, grads: dict[str, Any]) -> FloatArray:
    """ds*/dθ_l = Σ_i (∇_r_i·dc_i + ∇_n_i·dn_i) + ⟨∂L/∂J, dJ_l⟩ for each parameter l."""
    ds = np.einsum("nd,knd->k", grads["positions"], motion.positions)
    ds += np.einsum("nd,knd->k", grads["normals"], motion.normals)
    if motion.jacobian is not None and grads.get("jacobian") is not None:
        ds += np.einsum("mq,kmq->k", grads["jacobian"], motion.jacobian)
    out: FloatArray = ds
    return out


def _motion_grows_controllable(B: FloatArray, J: FloatArray, dJ: FloatArray) -> bool:
    """Whether the motion makes a passive force controllable: Bᵀ dJ_l N(J) ≠ 0 for some l."""
    null = svd_nullspace(J)[0]  # N(J), q x (q − rank J)
    if not null.shape[1]:
        return False  # J has full column rank: R(J) + R(Gᵀ) keeps its dimension
    for dJ_l in dJ:
        size = float(np.linalg.norm(dJ_l))
        if float(np.linalg.norm(B.T @ dJ_l @ null)) > MOTION_RTOL * max(size, TINY):
            return True
    return False


def _tangent(grasp: Grasp, g: FloatArray) -> FloatArray:
    """Each row of g projected on the tangent plane of its contact's normal."""
    out = g.copy()
    for i, c in enumerate(grasp.contacts):
        out[i] -= float(out[i] @ c.normal) * c.normal
    return out
