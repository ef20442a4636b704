"""The object's free pose coordinates in a grasp refinement: :class:`PoseDof` and :class:`PoseMap`.

:func:`~prehensile.refine_grasp` may move the object relative to the palm along a few chosen
coordinates ξ (the usual variables of grasp synthesis). Each is a translation along, or a
rotation about, an axis of the object's *initial* frame (R₀, p₀), the rotation's axis through
the object's origin:

    R(ξ) = R₀ Exp(Σ_rot ξ_k a_k),   p(ξ) = p₀ + R₀ Σ_trans ξ_k a_k,

so Example 6's prism turning about its own axis is ``pose_dofs=["rz"]`` (ξ = θ, rad).
:meth:`PoseMap.velocities` gives the object's twist per unit dξ at ξ: the world velocity of
its origin and its world angular velocity, ω = R(ξ) J_r(φ) dφ (φ = Σ_rot ξ_k a_k, J_r the
right Jacobian of SO(3)'s exponential, ``pin.Jexp3``), so the velocity of an object point x
is v + ω × (x − p).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.validation import summary
from .objects import GraspObject

__all__ = ["AXIS_NAMES", "PoseDof", "PoseMap", "pose_dofs_of"]

FloatArray = NDArray[np.float64]

#: The pose coordinates known by name: translations along, rotations about, the object's axes.
AXIS_NAMES: dict[str, tuple[Literal["translation", "rotation"], tuple[float, float, float]]] = {
    "x": ("translation", (1.0, 0.0, 0.0)),
    "y": ("translation", (0.0, 1.0, 0.0)),
    "z": ("translation", (0.0, 0.0, 1.0)),
    "rx": ("rotation", (1.0, 0.0, 0.0)),
    "ry": ("rotation", (0.0, 1.0, 0.0)),
    "rz": ("rotation", (0.0, 0.0, 1.0)),
}

#: An axis shorter than this cannot be made a unit vector.
MIN_AXIS = 1e-9


@dataclass(frozen=True)
class PoseDof:
    """One free coordinate of the object's pose: a translation or a rotation along an axis.

    Attributes:
        kind: ``"translation"`` (m) or ``"rotation"`` (rad, about the axis through the
            object's origin).
        axis: Unit axis in the object's initial frame.
        name: Label in results (``"rz"``, ...).
    """

    kind: Literal["translation", "rotation"]
    axis: tuple[float, float, float]
    name: str

    @classmethod
    def named(cls, name: str) -> PoseDof:
        """The coordinate of a name of :data:`AXIS_NAMES` (``"x"`` ... ``"rz"``).

        Raises:
            InvalidInputError: for a name not in :data:`AXIS_NAMES`.
        """
        if not isinstance(name, str) or name not in AXIS_NAMES:
            raise InvalidInputError(
                f"pose_dofs: unknown pose coordinate {summary(name)}; the names are "
                f"{', '.join(AXIS_NAMES)} (translations along, rotations about, the object's "
                "axes), or give a PoseDof"
            )
        kind, axis = AXIS_NAMES[name]
        return cls(kind, axis, name)

    @classmethod
    def about(
        cls, kind: Literal["translation", "rotation"], axis: ArrayLike, name: str = ""
    ) -> PoseDof:
        """A translation along, or rotation about, any axis of the object's frame.

        Raises:
            InvalidInputError: for an unknown kind, or an axis that is not 3 finite numbers
                of nonzero length.
        """
        if kind not in ("translation", "rotation"):
            raise InvalidInputError(
                f'pose_dofs: kind must be "translation" or "rotation", got {summary(kind)}'
            )
        try:
            a = np.array(axis, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidInputError(f"pose_dofs: axis is not 3 numbers: {summary(axis)}") from None
        norm = float(np.linalg.norm(a)) if a.shape == (3,) and np.isfinite(a).all() else 0.0
        if norm <= MIN_AXIS:
            raise InvalidInputError(
                f"pose_dofs: axis must be 3 finite numbers of nonzero length, got {summary(axis)}"
            )
        u = a / norm
        label = name or f"{kind[0]}({u[0]:.3g}, {u[1]:.3g}, {u[2]:.3g})"
        return cls(kind, (float(u[0]), float(u[1]), float(u[2])), label)


def pose_dofs_of(pose_dofs: Sequence[str | PoseDof] | str | PoseDof | None) -> tuple[PoseDof, ...]:
    """The free pose coordinates, checked: names of :data:`AXIS_NAMES` or :class:`PoseDof`.

    Raises:
        InvalidInputError: for an unknown name, an item that is neither, or a repeat.
    """
    if pose_dofs is None:
        return ()
    items = [pose_dofs] if isinstance(pose_dofs, str | PoseDof) else pose_dofs
    if not isinstance(items, Sequence | tuple | list):
        raise InvalidInputError(
            f"pose_dofs must be a list of pose coordinates ({', '.join(AXIS_NAMES)} or "
            f"PoseDof), got {summary(pose_dofs)}"
        )
    out: list[PoseDof] = []
    for item in items:
        dof = item if isinstance(item, PoseDof) else PoseDof.named(item)
        if any(d.kind == dof.kind and np.allclose(d.axis, dof.axis) for d in out):
            raise InvalidInputError(f"pose_dofs: {dof.name} is given twice")
        out.append(dof)
    return tuple(out)


class PoseMap:
    """The object's pose as a function of the free coordinates ξ (the module docstring).

    Args:
        obj: The object at its initial pose (ξ = 0).
        dofs: The free coordinates.
    """

    def __init__(self, obj: GraspObject, dofs: tuple[PoseDof, ...]) -> None:
        self.obj = obj
        self.dofs = dofs
        self.R0 = np.array(obj.rotation, dtype=float)
        self.p0 = np.array(obj.position, dtype=float)
        self.axes = np.array([d.axis for d in dofs], dtype=float).reshape(len(dofs), 3)
        self.rotational = np.array([d.kind == "rotation" for d in dofs], dtype=bool)

    @property
    def scales(self) -> FloatArray:
        """The unit of each coordinate in steps: 1 rad, or the object's size (m).

        A rotation's unit is the radian, a translation's the object's bounding radius, so
        that a step of length 1 turns or moves the object by about its own size.
        """
        return np.where(self.rotational, 1.0, self.obj.bounding_radius)

    @property
    def size(self) -> int:
        """The number of free coordinates."""
        return len(self.dofs)

    def _parts(self, xi: FloatArray) -> tuple[FloatArray, FloatArray]:
        rot = self.rotational
        phi = (xi[rot, None] * self.axes[rot]).sum(axis=0) if rot.any() else np.zeros(3)
        t = (xi[~rot, None] * self.axes[~rot]).sum(axis=0) if (~rot).any() else np.zeros(3)
        return phi, t

    def placed(self, xi: FloatArray) -> GraspObject:
        """The object at coordinates ξ (the initial object itself when there are none)."""
        if not self.size:
            return self.obj
        phi, t = self._parts(xi)
        R = self.R0 @ np.asarray(pin.exp3(phi))
        moved: GraspObject = self.obj.moved(position=self.p0 + self.R0 @ t, rotation=R)
        return moved

    def velocities(self, xi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(3 x k, 3 x k): the world velocity of the origin and angular velocity per dξ."""
        k = self.size
        V, W = np.zeros((3, k)), np.zeros((3, k))
        if not k:
            return V, W
        phi, _ = self._parts(xi)
        R = self.R0 @ np.asarray(pin.exp3(phi))
        Jr = np.asarray(pin.Jexp3(phi))
        for j in range(k):
            if self.rotational[j]:
                W[:, j] = R @ (Jr @ self.axes[j])
            else:
                V[:, j] = self.R0 @ self.axes[j]
        return V, W
