"""What the gradients along a :class:`~prehensile.GraspMotion` share: the motion, the stiffness.

A gradient of something computed from a grasp (the quality index, the load capacity) along
a motion θ of the contacts and of the hand Jacobian J needs the same few pieces:

* :func:`check_motion`: the motion has the grasp's shape (n contacts of its dimension, J's
  shape);
* :func:`checked_compliance`: the compliance C = K⁻¹ of the stiffness the grasp was built
  with, and the :class:`~prehensile.Stiffness` model when K depends on J (and on the
  normals) through it, checked against the grasp's own K;
* the adjoints of that dependence. With the model's C = Ks⁻¹(n) + J Kq⁻¹ Jᵀ
  (:mod:`prehensile.model.stiffness`) and any fixed vectors a, b,

      ∇_J (aᵀ C b) = a (Kq⁻¹ Jᵀ b)ᵀ + b (Kq⁻¹ Jᵀ a)ᵀ            (:func:`joint_compliance_adjoint`),
      ∇_n (aᵀ Ks⁻¹ b) = c ((nᵀ b_f) a_f + (nᵀ a_f) b_f),   c = 1/k_n − 1/k_t,

  contact by contact (a_f, b_f the force parts; the force block of Ks⁻¹ is
  I/k_t + c n nᵀ, a frictionless contact's one component is along n whatever n is, a soft
  finger's torsion block does not depend on n: :func:`contact_compliance_adjoint`). A
  stiffness given as a matrix is constant: no adjoint.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.validation import as_matrix, summary
from .contact import Contact
from .grasp import Grasp
from .grasp_motion import GraspMotion
from .stiffness import DEFAULT_STIFFNESS, Stiffness

FloatArray = NDArray[np.float64]

#: The grasp's K must be the inverse of the stiffness's compliance C (the one a gradient
#: differentiates) to this tolerance on max ``|K C − I|``.
STIFFNESS_MATCH_TOL = 1e-6


def check_motion(grasp: Grasp, motion: object) -> GraspMotion:
    """The motion, checked to have this grasp's shape (n contacts of its dimension, J's shape).

    Raises:
        InvalidInputError: for something that is not a :class:`~prehensile.GraspMotion`, or
            one whose contacts or Jacobian do not match the grasp's.
    """
    if not isinstance(motion, GraspMotion):
        raise InvalidInputError(f"motion must be a GraspMotion, got {summary(motion)}")
    n, dim = len(grasp.contacts), grasp.contacts[0].dim
    if motion.positions.shape[1:] != (n, dim):
        raise InvalidInputError(
            f"motion.positions has shape {motion.positions.shape} for a grasp of {n} "
            f"{dim}-D contacts (expected (k, {n}, {dim}))"
        )
    if motion.jacobian is not None:
        if grasp.J is None:
            raise InvalidInputError("motion.jacobian is given but the grasp has no J")
        if motion.jacobian.shape[1:] != grasp.J.shape:
            raise InvalidInputError(
                f"motion.jacobian has shape {motion.jacobian.shape}, the grasp's J {grasp.J.shape}"
            )
    return motion


def checked_compliance(
    grasp: Grasp, stiffness: ArrayLike | Stiffness | None
) -> tuple[FloatArray | None, Stiffness | None]:
    """C = K⁻¹ as the stiffness gives it, and the model (None for a fixed matrix).

    Args:
        grasp: The grasp (only one with J has a K that depends on anything).
        stiffness: The stiffness the grasp was built with, as ``Hand.grasp`` takes it: a
            :class:`~prehensile.Stiffness` (the default isotropic one if None), or an m x m
            matrix, held constant.

    Returns:
        (C, model): (None, None) for a grasp without J.

    Raises:
        InvalidInputError: for a matrix that is not m x m, or a stiffness that does not give
            the grasp's K (max ``|K C − I|`` above :data:`STIFFNESS_MATCH_TOL`).
    """
    J = grasp.J
    if J is None:
        return None, None
    model: Stiffness | None
    if stiffness is None or isinstance(stiffness, Stiffness):
        model = DEFAULT_STIFFNESS if stiffness is None else stiffness
        C = model.compliance(grasp.contacts, J)
    else:
        model = None
        K = as_matrix(stiffness, "stiffness", (grasp.m, grasp.m), context="the grasp's m")
        C = np.asarray(np.linalg.inv(K), dtype=float)
    if grasp.K is not None:
        residual = grasp.K @ C
        residual.flat[:: grasp.m + 1] -= 1.0  # K C − I
        mismatch = float(np.abs(residual).max())
        if not mismatch <= STIFFNESS_MATCH_TOL:
            raise InvalidInputError(
                f"stiffness: the grasp's K is not this stiffness's (max |K C − I| = "
                f"{mismatch:.2g}); pass the stiffness the grasp was built with"
            )
    return C, model


def joint_compliance_adjoint(
    model: Stiffness, J: FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """∇_J of aᵀ (J Kq⁻¹ Jᵀ) b: a (Kq⁻¹ Jᵀ b)ᵀ + b (Kq⁻¹ Jᵀ a)ᵀ (m x q; rigid joints give 0)."""
    kq = np.broadcast_to(np.asarray(model.joint, dtype=float).reshape(-1), (J.shape[1],))
    inv = 1.0 / kq  # rigid joints (inf): no joint compliance
    out: FloatArray = np.outer(a, inv * (J.T @ b)) + np.outer(b, inv * (J.T @ a))
    return out


def contact_compliance_adjoint(
    contacts: Sequence[Contact],
    slices: Sequence[slice],
    model: Stiffness,
    a: FloatArray,
    b: FloatArray,
) -> FloatArray:
    """∇_n of aᵀ Ks⁻¹(n) b, contact by contact (n x dim, not projected; module docstring)."""
    dim = contacts[0].dim
    out = np.zeros((len(contacts), dim))
    coef = 1.0 / model.normal - 1.0 / model.tangential
    if coef == 0.0:
        return out
    for i, (c, sl) in enumerate(zip(contacts, slices, strict=True)):
        if c.model == "frictionless":
            continue  # its one component is along n: 1/k_n whatever n is
        af, bf = a[sl][:dim], b[sl][:dim]
        out[i] = coef * ((c.normal @ bf) * af + (c.normal @ af) * bf)
    return out
