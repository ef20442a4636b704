"""Grasp stiffness: contact and joint springs in series, composed as Cutkosky and Kao do.

K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹, the stiffness whose range decides which internal forces the joints
control (Eq. 10, :mod:`prehensile.model.internal_forces`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.linalg import block_diag, spd_inverse
from ..numerics.validation import (
    MAX_STIFFNESS,
    MIN_STIFFNESS,
    as_floats,
    as_matrix,
    is_real_number,
    require_range,
    summary,
)
from .contact import Contact


@dataclass(frozen=True)
class Stiffness:
    """Isotropic-per-contact virtual-spring model, composed as Cutkosky and Kao do.

    K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ with Ks block-diagonal per contact (``normal`` along n,
    ``tangential`` across it, ``torsional`` for a soft finger's moment) and Kq = ``joint`` I
    (a scalar, or one value per actuated DoF). ``joint=inf`` means rigid joints (K = Ks).
    Only ratios matter for E; the default is isotropic, which gives E = J in Example 6.
    Every value is a number (``int``, ``float``, a numpy scalar; ``joint`` also a sequence or
    array of them) between ``MIN_STIFFNESS`` and ``MAX_STIFFNESS`` (1e-30 and 1e30; the
    compliances are their reciprocals), ``joint`` also ``inf``.

    Attributes:
        normal: Contact stiffness along the normal (N/m).
        tangential: Contact stiffness across the normal (N/m).
        torsional: Soft-finger torsional stiffness (N·m/rad).
        joint: Joint stiffness, scalar or per actuated DoF (N·m/rad or N/m).
    """

    normal: float = 1.0
    tangential: float = 1.0
    torsional: float = 1.0
    joint: float | tuple[float, ...] = 1.0

    def __post_init__(self) -> None:
        for name in ("normal", "tangential", "torsional"):
            value = getattr(self, name)
            if not is_real_number(value):
                raise InvalidInputError(f"Stiffness.{name} is not a number: {summary(value)}")
            if not (math.isfinite(value) and value > 0):
                raise InvalidInputError(f"Stiffness.{name} = {value} must be finite and > 0")
            require_range(float(value), f"Stiffness.{name}", MIN_STIFFNESS, MAX_STIFFNESS)
        joint = self.joint
        if is_real_number(joint):
            values = [float(joint)]  # type: ignore[arg-type]
        else:
            values = as_floats(joint, "Stiffness.joint", "a number or a sequence").ravel().tolist()
        if not all(v > 0 for v in values):
            raise InvalidInputError(f"Stiffness.joint = {self.joint} must be > 0 (inf: rigid)")
        for v in values:
            require_range(v, "Stiffness.joint", MIN_STIFFNESS, MAX_STIFFNESS, infinite=True)

    def contact_compliance(self, contacts: Sequence[Contact]) -> NDArray[np.float64]:
        """Ks⁻¹, the m x m block-diagonal contact compliance."""
        blocks = []
        for c in contacts:
            if c.model == "frictionless":
                blocks.append(np.array([[1.0 / self.normal]]))
                continue
            n = c.normal
            nn = np.outer(n, n)
            block = nn / self.normal + (np.eye(c.dim) - nn) / self.tangential
            if c.model == "soft_finger":
                block = np.block(
                    [[block, np.zeros((3, 1))], [np.zeros((1, 3)), np.eye(1) / self.torsional]]
                )
            blocks.append(block)
        return block_diag(blocks)

    def matrix(
        self, contacts: Sequence[Contact], J: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """The grasp stiffness K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ (m x m, symmetric positive definite)."""
        return spd_inverse(self.compliance(contacts, J))

    @cached_property
    def isotropic(self) -> bool:
        """One contact stiffness for every direction: Ks⁻¹ = I / k reads no normal."""
        return bool(self.normal == self.tangential == self.torsional)

    @cached_property
    def springs(self) -> NDArray[np.float64]:
        """The model as the compiled kernel takes it: compliances, joints last.

        (1/normal, 1/tangential, 1/torsional, 1/joint ...): one joint value, or one per
        actuated DoF; 0 for a rigid joint (``joint=inf``). Computed once per model.
        """
        joint = np.asarray(self.joint, dtype=float).reshape(-1)
        values = [1.0 / self.normal, 1.0 / self.tangential, 1.0 / self.torsional]
        return np.concatenate([np.array(values), 1.0 / joint])

    def compliance(
        self, contacts: Sequence[Contact], J: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """The grasp compliance K⁻¹ = Ks⁻¹ + J Kq⁻¹ Jᵀ (contact and joint springs in series)."""
        joints = J is not None and J.shape[1] > 0
        if self.normal == self.tangential == self.torsional:
            m = sum(c.n_components for c in contacts)
            C = np.eye(m) / self.normal  # isotropic: Ks⁻¹ is a multiple of I
        else:
            C = self.contact_compliance(contacts)
        if J is not None and joints:
            joint = np.asarray(self.joint, dtype=float)
            if joint.size not in (1, J.shape[1]):
                raise InvalidInputError(
                    f"Stiffness.joint has {joint.size} values for a hand with {J.shape[1]} "
                    "actuated DoF: give one value, or one per DoF"
                )
            kq = np.broadcast_to(joint.reshape(-1), (J.shape[1],))
            C = C + (J / kq) @ J.T
        return C


#: The stiffness used when none is given: isotropic contacts and joints.
DEFAULT_STIFFNESS = Stiffness()


#: The springs of "no joint springs, identity contacts": C = I (:func:`compliance_model`).
_IDENTITY_SPRINGS = np.array([1.0, 1.0, 1.0, 0.0])
_NO_MATRIX = np.zeros((0, 0))
_DEFAULT_SPRINGS = DEFAULT_STIFFNESS.springs


def compliance_model(
    K: ArrayLike | Stiffness | None, contacts: Sequence[Contact], q: int, m: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """A stiffness as the compiled grasp kernel takes it: (springs, C, K).

    A :class:`Stiffness` model (the default if None) gives its :attr:`Stiffness.springs`
    (the kernel forms C = Ks⁻¹ + J Kq⁻¹ Jᵀ and K = C⁻¹), an empty C and K None; a matrix K
    is checked (:func:`stiffness_and_compliance`) and gives C = K⁻¹ and K itself.

    Args:
        K: m x m stiffness matrix, a :class:`Stiffness`, or None.
        contacts: The contacts (for the messages of a matrix K).
        q: Number of actuated DoF (columns of J; a model's per-joint springs must match).
        m: Number of force components.

    Raises:
        InvalidInputError: for a model with per-joint springs of the wrong count, or a
            matrix K that is not m x m, finite, symmetric and positive definite.
    """
    if K is None:
        return _DEFAULT_SPRINGS, _NO_MATRIX, None
    model = K
    if isinstance(model, Stiffness):
        springs = model.springs
        if springs.size != 4 and springs.size != 3 + q and q:
            raise InvalidInputError(
                f"Stiffness.joint has {springs.size - 3} values for a hand with {q} "
                "actuated DoF: give one value, or one per DoF"
            )
        return springs, _NO_MATRIX, None
    K_arr, C = stiffness_and_compliance(model, contacts, None, m)
    assert K_arr is not None
    return _IDENTITY_SPRINGS, np.ascontiguousarray(C), K_arr


def singular_compliance(exc: Exception) -> InvalidInputError:
    """The error for a compliance K⁻¹ that is singular in floating point (no K exists)."""
    return InvalidInputError(
        "the grasp compliance K⁻¹ = Ks⁻¹ + J Kq⁻¹ Jᵀ is singular in floating point "
        f"({exc}): J Kq⁻¹ Jᵀ outweighs the contact compliance by more than 1/eps; "
        "rescale J (lengths) or the stiffnesses"
    )


def identity_compliance() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(springs, C) of the compliance C = I: no joint springs, unit contact compliance."""
    return _IDENTITY_SPRINGS, _NO_MATRIX


def stiffness_and_compliance(
    K: ArrayLike | Stiffness | None,
    contacts: Sequence[Contact],
    J: NDArray[np.float64] | None,
    m: int,
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64]]:
    """K and the compliance C = K⁻¹ of a stiffness model or matrix.

    A :class:`Stiffness` model (the default if None) gives C only (K None: the caller
    inverts it, with E, in one kernel call); a given K is checked and inverted.

    Args:
        K: m x m stiffness matrix, a :class:`Stiffness`, or None.
        contacts: The contacts (a model's Ks blocks follow them).
        J: m x q hand Jacobian, or None (no joint springs).
        m: Number of force components.

    Raises:
        InvalidInputError: if a matrix K is not m x m, finite, symmetric and positive
            definite.
    """
    if K is None:
        K = DEFAULT_STIFFNESS
    if isinstance(K, Stiffness):
        return None, K.compliance(contacts, J)
    K_arr = as_matrix(K, "K", (m, m))
    if not np.allclose(K_arr, K_arr.T, rtol=1e-9, atol=1e-12):
        raise InvalidInputError("K must be symmetric")
    if np.linalg.eigvalsh(K_arr).min() <= 0:
        raise InvalidInputError("K must be positive definite")
    C = np.asarray(np.linalg.inv(K_arr), dtype=np.float64)
    if not float(np.abs(C).max()) <= 1.0 / MIN_STIFFNESS:
        raise InvalidInputError(
            f"K is too nearly singular: its inverse, the compliance, has entries above "
            f"{1.0 / MIN_STIFFNESS:.0e} (the reciprocal of MIN_STIFFNESS)"
        )
    return K_arr, C
