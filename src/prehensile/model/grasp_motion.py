"""How a grasp moves with parameters θ: directional derivatives of its contacts and of J.

A :class:`GraspMotion` holds, for k parameters θ_1 … θ_k, the derivatives of every contact
point, every contact normal and of the hand Jacobian J with respect to each θ_l. It is the
plain-matrix interface between whatever moves a grasp (a hand's joints,
:func:`prehensile.grasp_motion`; an object's pose; a planner's own parametrisation) and the
derivatives of what is computed from the grasp (:func:`prehensile.quality_gradient`), so
that the quality layer never needs to know about a hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.validation import MAX_MATRIX_ENTRY, as_floats, require_bounded

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GraspMotion:
    """Derivatives of a grasp's contacts and Jacobian along k parameters (world frame).

    Build one with :meth:`from_arrays` (checked), or take it from
    :func:`prehensile.grasp_motion` (the joints of the hand that made the grasp).

    Attributes:
        positions: (k, n, dim) d c_i/dθ_l, the velocity of contact point i along θ_l.
        normals: (k, n, dim) d n_i/dθ_l (orthogonal to n_i: normals stay unit).
        jacobian: (k, m, q) dJ/dθ_l, or None when J does not move (or the grasp has none).
        names: A name for each parameter (e.g. the hand's DoF), for messages and reports.
    """

    positions: FloatArray
    normals: FloatArray
    jacobian: FloatArray | None
    names: tuple[str, ...]

    @classmethod
    def from_arrays(
        cls,
        positions: ArrayLike,
        normals: ArrayLike,
        jacobian: ArrayLike | None = None,
        names: tuple[str, ...] | None = None,
    ) -> GraspMotion:
        """A checked motion: finite arrays of matching shapes.

        Args:
            positions: (k, n, dim) derivatives of the contact points.
            normals: (k, n, dim) derivatives of the unit normals.
            jacobian: (k, m, q) derivatives of J, or None.
            names: k parameter names (``θ0``, ``θ1``, ... if None).

        Raises:
            InvalidInputError: naming the field, for arrays that are not finite real
                numbers of rank 3, or whose shapes do not match.
        """
        dr = _stack(positions, "positions")
        dn = _stack(normals, "normals")
        if dn.shape != dr.shape:
            raise InvalidInputError(
                f"GraspMotion.normals has shape {dn.shape} but positions {dr.shape}"
            )
        dJ = None if jacobian is None else _stack(jacobian, "jacobian")
        if dJ is not None and dJ.shape[0] != dr.shape[0]:
            raise InvalidInputError(
                f"GraspMotion.jacobian has {dJ.shape[0]} parameters but positions {dr.shape[0]}"
            )
        k = dr.shape[0]
        labels = tuple(f"θ{i}" for i in range(k)) if names is None else tuple(names)
        if len(labels) != k:
            raise InvalidInputError(f"GraspMotion.names has {len(labels)} names for {k} parameters")
        return cls(dr, dn, dJ, labels)

    @property
    def size(self) -> int:
        """The number of parameters k."""
        return int(self.positions.shape[0])


def _stack(value: ArrayLike, name: str) -> FloatArray:
    """A finite float array of rank 3, named in the error."""
    arr = as_floats(value, f"GraspMotion.{name}", "an array")
    if arr.ndim != 3:
        raise InvalidInputError(f"GraspMotion.{name} must have 3 dimensions, got {arr.shape}")
    return require_bounded(arr, f"GraspMotion.{name}", MAX_MATRIX_ENTRY)
