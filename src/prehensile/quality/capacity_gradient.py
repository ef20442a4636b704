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

J and K are held fixed (the object-centric case: the hand's Jacobian and stiffness as they
are; K of the default model depends on J alone); G and E follow the contacts. Normals'
gradients are tangent to the unit sphere: the derivative along n ← (n + ε t)/‖n + ε t‖ is
the gradient's dot product with t.

Where s* is not differentiable, the result says why instead of giving a number: the status
is not ``"bounded"`` or s* = 0, the optimum is degenerate (a tie of active constraints, a
dual or primal optimum that is not unique, not strictly complementary), the grasp has
equalities (a point contact with μ = 0 or a zero effort limit, not handled), or — for the
contacts and the load only — rank G < d (a small move takes the load out of R(G): capacity
0), the dimension of F_hc may change (R(J) ∩ R(Gᵀ) ≠ {0} on a defective hand), or E was
given without a stiffness. The gradients that remain valid (effort limits, friction) are
still given then.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.jsonable import jsonable
from ..numerics.linalg import RANK_RTOL, TINY, normalised_wrenches, rank, svd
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
    settings: GripSettings | None = None,
) -> CapacityGradient:
    """ds*/dθ of the load capacity (module docstring), for every direction of the load.

    The capacity is computed by :func:`~prehensile.load_capacity` (all directions in one
    call), then each direction's optimum is made exact and its derivatives taken from its
    multipliers; several grasps take one call each.

    Args:
        grasp: The grasp (J and K held fixed; a grasp without K uses K = I).
        load: A :class:`Load` or wrenches, as :func:`~prehensile.load_capacity` takes them.
        effort_limits: τmax per actuated DoF, as :func:`~prehensile.load_capacity`.
        settings: Tolerances and f_min (:class:`GripSettings`).

    Returns:
        The worst direction's :class:`CapacityGradient`, every direction's in
        ``directions``.

    Raises:
        InvalidInputError: naming the argument, as :func:`~prehensile.load_capacity`.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    s = DEFAULT_GRIP_SETTINGS if settings is None else settings
    result = load_capacity(grasp, load, effort_limits, settings=s)
    problem = GripProblem(grasp, effort_limits_of(grasp, effort_limits), "force", s)
    model = _Model(grasp, problem)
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


class _Model:
    """What the contacts' gradient needs from the grasp model, decided once per grasp."""

    def __init__(self, grasp: Grasp, problem: GripProblem) -> None:
        self.grasp = grasp
        self.problem = problem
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
            u, kappa, beta, _ = parts
            out["positions"], g_normals = _through_G(grasp, u, p, beta, kappa)
            out["normals"] = _tangent(grasp, g_normals + cone_normals)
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


def _tangent(grasp: Grasp, g: FloatArray) -> FloatArray:
    """Each row of g projected on the tangent plane of its contact's normal."""
    out = g.copy()
    for i, c in enumerate(grasp.contacts):
        out[i] -= float(out[i] @ c.normal) * c.normal
    return out
