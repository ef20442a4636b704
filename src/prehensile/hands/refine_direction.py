"""The refiner's ascent direction: the objective's gradient along contacts that stay on the surface.

The variables are x = (q, ξ): the actuated DoF and the object's free pose coordinates
(:mod:`prehensile.hands.refine_pose`). At each contact the hand touches the object with a
ball of radius ρ fixed on its link (ρ = 0 for a corner or an edge of the hand's geometry,
a sphere's or a capsule's radius), centred at s = c + ρ N, with c the contact point on the
object, N = −n the object's outward normal and W its curvature at c (the shape operator,
dN = W dc along the surface: (I − N Nᵀ)/R on a sphere, 0 on a face). To first order
(Montana's contact kinematics, for a ball on a surface; a capsule is taken as the ball of
its radius and a flat pad as a corner, first-order approximations there that only the
direction uses: the line search measures every trial on re-closed contacts):

* the centre moves relative to the object by ṡ_rel = J_s q̇ − V_o(s) ξ̇ (J_s = J_v − [s]× J_ω
  the velocity of the link's point s from its WORLD-frame Jacobian; V_o(x) ξ̇ the object's
  velocity at x);
* the gap grows at Nᵀ ṡ_rel, so a contact stays on the surface when Nᵀ ṡ_rel = 0 (a row
  of the constraint matrix A);
* the contact point slides on the object by ċ_rel = (I + ρW)⁻¹ P ṡ_rel (P = I − N Nᵀ):
  ċ = V_o(c) ξ̇ + ċ_rel, and the normal turns with the object and the curvature,
  ṅ = [N]× ω ξ̇ − W ċ_rel.

The grasp's J depends on x too. Riding its link, a contact's rows change with q as
:func:`~prehensile.grasp_motion` gives them (Pinocchio's kinematic Hessians, the contacts
and normals fixed in their links); the rolling and sliding above differ from riding the
link by δc = ċ − J_c q̇ and δn = ṅ − ω_L × n, which change the rows by ∂J_c/∂c δc =
−[δc]× J_ω (a frictionless contact's row nᵀJ_c and a soft finger's torsion row nᵀJ_ω turn
with δn too: :func:`jacobian_motion`). The motion (ċ, ṅ, J̇) along each coordinate of x is
a :class:`~prehensile.GraspMotion`, and :func:`~prehensile.quality_gradient` gives ∇_x f
along it (envelope theorem, adjoint form). The ascent direction is ∇_x f projected onto the
null space of A (contacts kept to first order) and of the active inequalities
(:func:`ascent_direction`); the refiner's re-closing then restores the contacts exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..model.contact import Contact, skew
from .collision import HandCollision
from .contact_report import DetectedContact
from .hand import Hand
from .objects import Capsule, Cylinder, GraspObject, Sphere
from .refine_pose import PoseMap

__all__ = [
    "LIMIT_ACTIVE",
    "TangentModel",
    "ascent_direction",
    "ball_radius",
    "curvature",
    "gap_rows",
    "jacobian_motion",
    "link_twist",
    "tangent_model",
]

FloatArray = NDArray[np.float64]

#: A DoF within this distance (rad or m) of a limit, the direction pushing out, is held there.
LIMIT_ACTIVE = 1e-9

#: Singular values of A below this times the largest are dropped (redundant contact rows:
#: the vertices of one patch, or contacts that one DoF keeps together).
RANK_RTOL = 1e-9

#: A contact point this close (m) to a cylinder's or capsule's end plane is on its cap.
CAP_TOL = 1e-9

_WORLD = pin.ReferenceFrame.WORLD


@dataclass(frozen=True)
class TangentModel:
    """The first-order motion of the contacts in x = (q, ξ), the module docstring's rows.

    Attributes:
        A: n x (nq + k): each contact's gap rate.
        C: n x 3 x (nq + k): each contact point's world velocity, on the surface.
        D: n x 3 x (nq + k): each normal's rate.
        Jc: n x 3 x nq: the velocity of each contact's link at the contact point.
        Jw: n x 3 x nq: the angular velocity of each contact's link.
    """

    A: FloatArray
    C: FloatArray
    D: FloatArray
    Jc: FloatArray
    Jw: FloatArray


def curvature(obj: GraspObject, c: FloatArray, N: FloatArray) -> FloatArray:
    """The object's shape operator at surface point c (world, 3 x 3): dN = W dc.

    Spheres and the round parts of cylinders and capsules are curved; faces (boxes, hulls,
    meshes, cylinder caps) are flat, W = 0.
    """
    P = np.eye(3) - np.outer(N, N)
    if isinstance(obj, Sphere):
        return P / obj.radius
    if isinstance(obj, Cylinder | Capsule):
        local = obj.to_local(c)
        half = 0.5 * obj.length
        axis = obj.rotation[:, 2]
        if isinstance(obj, Cylinder):
            if abs(abs(float(local[2])) - half) <= CAP_TOL:
                return np.zeros((3, 3))
            return (P - np.outer(axis, axis)) / obj.radius
        if abs(float(local[2])) >= half:
            return P / obj.radius  # a cap: a half sphere
        return (P - np.outer(axis, axis)) / obj.radius
    return np.zeros((3, 3))


def ball_radius(scene: HandCollision, geometry: str) -> float:
    """ρ of a hand geometry: a sphere's or a capsule's radius, 0 for anything with corners."""
    shape = scene.geometries[scene.names.index(geometry)]
    if isinstance(shape, coal.Sphere | coal.Capsule):
        return float(shape.radius)
    return 0.0


def link_twist(hand: Hand, link: str) -> FloatArray:
    """The link's WORLD-frame Jacobian w.r.t. the actuated DoF (6 x nq), linear part first.

    After ``pin.computeJointJacobians``: the twist at the world origin, so that the velocity
    of the link's point x is J_v − [x]× J_ω.
    """
    joint = hand.model.frames[hand.frame_id(link)].parentJoint
    J = np.asarray(pin.getJointJacobian(hand.model, hand.data, joint, _WORLD)).reshape(6, -1)
    return J @ hand.coupling


def tangent_model(
    hand: Hand,
    q: FloatArray,
    pose: PoseMap,
    xi: FloatArray,
    obj: GraspObject,
    detected: Sequence[DetectedContact],
    scene: HandCollision,
) -> TangentModel:
    """The contacts' first-order motion at (q, ξ) (the module docstring)."""
    nq, k = hand.nq, pose.size
    n = len(detected)
    A = np.zeros((n, nq + k))
    C, D = np.zeros((n, 3, nq + k)), np.zeros((n, 3, nq + k))
    Jcs, Jws = np.zeros((n, 3, nq)), np.zeros((n, 3, nq))
    pin.computeJointJacobians(hand.model, hand.data, hand.q_full(q))
    Vl, Vw = pose.velocities(xi)
    p = obj.position
    cache: dict[str, FloatArray] = {}
    for i, d in enumerate(detected):
        if d.link not in cache:
            cache[d.link] = link_twist(hand, d.link)
        J6 = cache[d.link]
        Jv, Jw = J6[:3], J6[3:]
        c = np.asarray(d.point, dtype=float)
        N = -np.asarray(d.normal, dtype=float)
        rho = ball_radius(scene, d.geometry)
        s = c + rho * N
        J_s = Jv - skew(s) @ Jw  # the velocity of the link's point s
        V_s = Vl - skew(s - p) @ Vw  # the object's velocity at s per dξ
        V_c = Vl - skew(c - p) @ Vw
        B = np.hstack([J_s, -V_s])  # ṡ_rel
        A[i] = N @ B
        W = curvature(obj, c, N)
        P = np.eye(3) - np.outer(N, N)
        slide = np.linalg.solve(np.eye(3) + rho * W, P @ B)  # ċ_rel
        C[i] = slide
        C[i][:, nq:] += V_c
        D[i] = -W @ slide
        D[i][:, nq:] += skew(N) @ Vw
        Jcs[i], Jws[i] = Jv - skew(c) @ Jw, Jw
    return TangentModel(A, C, D, Jcs, Jws)


def jacobian_motion(
    model: TangentModel, contacts: Sequence[Contact], dc: FloatArray, dn: FloatArray
) -> FloatArray:
    """(k, m, nq): how J's rows change, q fixed, as contact i moves by dc[l, i], turns by dn[l, i].

    A contact point moving by δc on its link changes its rows by ∂J_c/∂c δc = −[δc]× J_ω;
    the rows that project on the normal (frictionless nᵀJ_c, a soft finger's torsion
    nᵀJ_ω) turn with it, by δnᵀJ_c and δnᵀJ_ω. Rows in J's order: contact by contact, 3 for
    a point with friction, 1 for a frictionless contact, 4 for a soft finger.
    """
    k = dc.shape[0]
    blocks = []
    for i, contact in enumerate(contacts):
        Jw, Jc = model.Jw[i], model.Jc[i]
        n = np.asarray(contact.normal, dtype=float)
        dJc = np.stack([-skew(dc[j, i]) @ Jw for j in range(k)])  # (k, 3, nq)
        if contact.model == "frictionless":
            rows = dn[:, i] @ Jc + np.einsum("a,laq->lq", n, dJc)
            blocks.append(rows[:, None, :])
        elif contact.model == "soft_finger":
            torsion = dn[:, i] @ Jw
            blocks.append(np.concatenate([dJc, torsion[:, None, :]], axis=1))
        else:
            blocks.append(dJc)
    return np.concatenate(blocks, axis=1)


def gap_rows(
    hand: Hand,
    pose: PoseMap,
    xi: FloatArray,
    obj: GraspObject,
    near: Sequence[tuple[str, FloatArray, FloatArray]],
) -> FloatArray:
    """The gap rates (rows over x = (q, ξ)) of hand geometries near the object but apart.

    ``near`` holds (link, witness point on the hand, unit normal from the object to the
    hand); the gap between two convex bodies grows at the normal component of their
    relative velocity at the witness point, Nᵀ(J_x q̇ − V_o(x) ξ̇). After
    :func:`tangent_model` (which leaves the joint Jacobians computed at q).
    """
    rows = np.zeros((len(near), hand.nq + pose.size))
    Vl, Vw = pose.velocities(xi)
    for i, (link, x, N) in enumerate(near):
        J6 = link_twist(hand, link)
        J_x = J6[:3] - skew(x) @ J6[3:]
        V_x = Vl - skew(x - obj.position) @ Vw
        rows[i] = N @ np.hstack([J_x, -V_x])
    return rows


def ascent_direction(
    g: FloatArray,
    A: FloatArray,
    q: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    apart: FloatArray | None = None,
) -> FloatArray:
    """The gradient g = ∇_x f at x = (q, ξ) projected onto the contacts' tangent space.

    The direction lies in the null space of A (every gap kept to first order) and of the
    active inequalities: a DoF at a limit that the direction would push past is held, and
    so is the gap of a geometry near the object (a row of ``apart``, :func:`gap_rows`)
    that the direction would close; the projection is repeated until nothing else would.
    """
    nq = q.size
    B = np.zeros((0, g.size)) if apart is None else apart
    held = np.zeros(nq, dtype=bool)
    kept = np.zeros(B.shape[0], dtype=bool)
    d = _null_projection(A, g)
    for _ in range(nq + B.shape[0]):
        out = ((q <= lower + LIMIT_ACTIVE) & (d[:nq] < 0)) | (
            (q >= upper - LIMIT_ACTIVE) & (d[:nq] > 0)
        )
        closing = B @ d < 0
        if not (out & ~held).any() and not (closing & ~kept).any():
            break
        held |= out
        kept |= closing
        rows = [A, np.eye(g.size)[np.flatnonzero(held)], B[kept]]
        d = _null_projection(np.vstack(rows), g)
    return d


def _null_projection(A: FloatArray, g: FloatArray) -> FloatArray:
    """The projection of g onto the null space of A (redundant rows dropped by rank)."""
    if not A.size:
        return g.copy()
    _, sv, Vt = np.linalg.svd(A, full_matrices=False)
    keep = sv > RANK_RTOL * (sv[0] if sv.size else 0.0)
    R = Vt[keep]
    return g - R.T @ (R @ g)
