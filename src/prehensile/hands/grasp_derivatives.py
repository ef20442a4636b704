"""How a hand's grasp moves with its joints: d c/dz, d n/dz and dJ/dz from Pinocchio.

The hand-centric model: the contacts are fixed in their links' frames (each point and normal
rides with its link, as :func:`prehensile.carry_contacts` carries them) and the object is
fixed; the hand's actuated DoF z move, with q_full = S z + offset (the coupling, so that every
derivative is taken with respect to z, couplings included). For a contact on link L at the
world point c with normal n, and [v_a; ω_a] the WORLD-frame twist of L's joint a (Pinocchio's
joint Jacobian, taken at the world origin):

* the point moves with L: d c/dq_a = v_a + ω_a × c, i.e. the rows J_c = Jv − S(c) Jω of the
  contact Jacobian (:mod:`prehensile.hands.jacobian`);
* the normal turns with L: d n/dq_a = ω_a × n;
* the Jacobian's columns change as the joints move and as the point moves with L:
  d(J_c)_a/dq_b = dv_a/dq_b + dω_a/dq_b × c + ω_a × (J_c)_b, where d[v_a; ω_a]/dq_b is
  Pinocchio's kinematic Hessian (``computeJointKinematicHessians``,
  ``getJointKinematicHessian`` in WORLD); a frictionless contact's row nᵀJ_c and a soft
  finger's torsion row nᵀJω take the turning normal too.

Each is then mapped to z: d/dz = (d/dq) S, and dJ/dz_l = Σ_b (dJ_c/dq_b S_bl) S. Planar
contacts (in the z = 0 plane) take the x and y rows of the same 3-D quantities: exact for a
hand that moves in that plane. The result is a :class:`~prehensile.GraspMotion`, which
:func:`prehensile.quality_gradient` turns into d(1/V̄)/dz.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..model.contact import skew
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..numerics.validation import summary

FloatArray = NDArray[np.float64]
#: (a × b)_i = a_{i+1} b_{i+2} − a_{i+2} b_{i+1}: the cyclic successors of 0, 1, 2.
_NEXT, _LAST = np.array([1, 2, 0]), np.array([2, 0, 1])


def grasp_motion(grasp: Grasp) -> GraspMotion:
    """The derivatives d c_i/dz, d n_i/dz and dJ/dz of a grasp made by ``Hand.grasp``.

    Contacts fixed in their links' frames, the object fixed (module docstring); one
    parameter per actuated DoF of the hand, named after it.

    Args:
        grasp: A grasp from ``hand.grasp(q, contacts)`` (its ``hand`` and ``q`` set).

    Returns:
        The :class:`~prehensile.GraspMotion` (k = the hand's DoF); pass it to
        :func:`prehensile.quality_gradient` as ``motion``.

    Raises:
        InvalidInputError: for something that is not a Grasp, or a grasp without a hand,
            a configuration or a Jacobian.
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"grasp_motion takes a Grasp, got {summary(grasp)}")
    hand = grasp.hand
    if hand is None or grasp.q is None or grasp.J is None:
        raise InvalidInputError(
            "grasp_motion needs a grasp made by Hand.grasp (its hand, q and J set)"
        )
    model = hand.model
    data = hand.data
    S = np.asarray(hand.coupling, dtype=float)
    nz = S.shape[1]
    identity = S.shape[0] == nz and bool(np.array_equal(S, np.eye(nz)))
    pin.computeJointJacobians(model, data, hand.q_full(grasp.q))
    pin.computeJointKinematicHessians(model, data)
    contacts = grasp.contacts
    dim = contacts[0].dim
    n, m = len(contacts), grasp.m
    d_points = np.empty((nz, n, dim))
    d_normals = np.empty((nz, n, dim))
    d_J = np.empty((nz, m, nz))
    for i, (c, sl) in enumerate(zip(contacts, grasp.slices, strict=True)):
        joint = model.frames[hand.frame_id(c.link)].parentJoint
        twist = np.asarray(pin.getJointJacobian(model, data, joint, pin.WORLD))
        H = _hessian(pin.getJointKinematicHessian(model, data, joint, pin.WORLD), model.nv)
        point = np.zeros(3)
        point[:dim] = c.position
        normal = np.zeros(3)
        normal[:dim] = c.normal
        Jv, Jw = twist[:3], twist[3:]
        Jc = Jv - skew(point) @ Jw  # d c/dq (3 x nv)
        Dn = -skew(normal) @ Jw  # d n/dq = ω × n
        # dJc[:, a, b] = d(Jc)_a/dq_b = Hv + Hω × c + ω_a × (Jc)_b
        nv = Jw.shape[1]
        dJc = H[:3] - (skew(point) @ H[3:].reshape(3, nv * nv)).reshape(3, nv, nv)
        # ω_a × (Jc)_b, row by row of the cross product
        dJc += Jw[_NEXT][:, :, None] * Jc[_LAST][:, None, :]
        dJc -= Jw[_LAST][:, :, None] * Jc[_NEXT][:, None, :]
        if identity:
            rows, JcS, Dn_z = dJc, Jc, Dn
        else:
            # rows of J along z: (3, nz [columns], nz [parameters])
            rows = np.einsum("iak,aj->ijk", dJc @ S, S)
            JcS, Dn_z = Jc @ S, Dn @ S
        d_points[:, i] = JcS[:dim].T
        d_normals[:, i] = Dn_z[:dim].T
        if c.model == "frictionless":
            block = (Dn_z[:dim].T @ JcS[:dim])[:, None, :] + np.einsum(
                "i,ijk->kj", normal[:dim], rows[:dim]
            )[:, None, :]
            d_J[:, sl] = block
            continue
        d_J[:, sl.start : sl.start + dim] = rows[:dim].transpose(2, 0, 1)
        if c.model == "soft_finger":
            dJw_z = H[3:] if identity else np.einsum("iak,aj->ijk", H[3:] @ S, S)
            torsion = Dn_z.T @ (Jw @ S) + np.einsum("i,ijk->kj", normal, dJw_z)
            d_J[:, sl.start + 3] = torsion
    names = tuple(getattr(hand, "joint_names", ())) or tuple(f"z{i}" for i in range(nz))
    return GraspMotion(d_points, d_normals, d_J, names)


def _hessian(H: object, nv: int) -> FloatArray:
    """Pinocchio's (6, nv, nv) kinematic Hessian as an array with H[:, a, b] = d col_a/dq_b.

    The Python binding hands the Eigen tensor's column-major storage over as a C-ordered
    array of the same shape: the entries are read back in Fortran order.
    """
    arr = np.asarray(H, dtype=float)
    out: FloatArray = arr.ravel(order="C").reshape((6, nv, nv), order="F")
    return out
