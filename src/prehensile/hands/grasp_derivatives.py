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

import weakref
from functools import lru_cache
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..numerics.validation import summary

FloatArray = NDArray[np.float64]


def grasp_motion(grasp: Grasp) -> GraspMotion:
    """The derivatives d c_i/dz, d n_i/dz and dJ/dz of a grasp made by ``Hand.grasp``.

    Contacts fixed in their links' frames, the object fixed (module docstring); one
    parameter per actuated DoF of the hand, named after it. Pinocchio's kinematic Hessians
    are computed once, read once per joint that carries a contact, and combined for every
    contact in one compiled call (:mod:`prehensile.numerics.grasp_motion_kernel`).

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
    S, identity, links = _hand_arrays(hand)
    pin.computeJointJacobians(model, data, hand.q_full(grasp.q))
    pin.computeJointKinematicHessians(model, data)
    contacts = grasp.contacts
    dim = contacts[0].dim
    n = len(contacts)
    joints: dict[int, int] = {}  # Pinocchio joint -> its row in the stacks below
    which = np.empty(n, dtype=np.int64)
    points = np.zeros((n, 3))
    normals = np.zeros((n, 3))
    for i, c in enumerate(contacts):
        which[i] = joints.setdefault(_joint_of(hand, links, c.link), len(joints))
        points[i, :dim] = c.position
        normals[i, :dim] = c.normal
    twists = np.empty((len(joints), 6, model.nv))
    hessians = np.empty((len(joints), 6 * model.nv * model.nv))
    for joint, row in joints.items():
        twists[row] = pin.getJointJacobian(model, data, joint, pin.WORLD)
        # the binding hands the Eigen tensor's column-major storage over as a C-ordered
        # array of the same shape: its C-order ravel is that storage, which the kernel reads
        hessians[row] = np.asarray(
            pin.getJointKinematicHessian(model, data, joint, pin.WORLD), dtype=float
        ).ravel()
    d_points, d_normals, d_J = _kernel().contact_motion(
        twists, hessians, which, points, normals, _kinds(tuple(c.model for c in contacts)),
        S, identity, dim, grasp.m,
    )  # fmt: skip
    names = tuple(getattr(hand, "joint_names", ())) or tuple(f"z{i}" for i in range(S.shape[1]))
    return GraspMotion(d_points, d_normals, d_J, names)


# ====================================================================== internals

#: Per hand: its coupling S (a writeable float copy: one array type for the kernel), whether
#: S is the identity, and the Pinocchio joint carrying each link met so far.
_HANDS: weakref.WeakKeyDictionary[Any, tuple[FloatArray, bool, dict[str | None, int]]] = (
    weakref.WeakKeyDictionary()
)


def _hand_arrays(hand: Any) -> tuple[FloatArray, bool, dict[str | None, int]]:
    """(S, S is the identity, link -> Pinocchio joint) of a hand, computed once per hand."""
    cached = _HANDS.get(hand)
    if cached is None:
        S = np.array(hand.coupling, dtype=float, order="C")
        nz = S.shape[1]
        identity = S.shape[0] == nz and bool(np.array_equal(S, np.eye(nz)))
        cached = _HANDS[hand] = (S, identity, {})
    return cached


def _joint_of(hand: Any, links: dict[str | None, int], link: str | None) -> int:
    """The Pinocchio joint whose body carries ``link`` (remembered in ``links``)."""
    joint = links.get(link)
    if joint is None:
        joint = links[link] = int(hand.model.frames[hand.frame_id(link)].parentJoint)
    return joint


@lru_cache(maxsize=1)
def _kernel() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ..numerics import grasp_motion_kernel

    return grasp_motion_kernel


@lru_cache(maxsize=256)
def _kinds(models: tuple[str, ...]) -> NDArray[np.int64]:
    """The kernel's code of each contact model (read-only, shared per layout)."""
    from ..numerics import index_adjoint_kernel as k

    codes = {"frictionless": k.FRICTIONLESS, "soft_finger": k.SOFT}
    out = np.array([codes.get(mdl, k.POINT) for mdl in models], dtype=np.int64)
    out.setflags(write=False)
    return out
