"""Many grasps of one contact layout, as stacked arrays: :class:`GraspBatch`.

What :meth:`prehensile.Hand.grasp_batch` returns for B configurations of a hand (the
contacts carried with their links): the G, J, K and E of every row, stacked, ready for
:func:`prehensile.force_closure_batch` without a :class:`~prehensile.Grasp` per row.
:meth:`GraspBatch.grasp` gives row b as a Grasp when one is wanted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..numerics.linalg import RANK_RTOL
from .contact import Contact
from .grasp import Grasp
from .internal_forces import InternalForces

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GraspBatch:
    """B grasps of one contact layout (the same links and models), one per row.

    Attributes:
        contacts: The contacts as given (their models, friction and names hold for every
            row; their points and normals are those of :attr:`points_normals`).
        points_normals: (B, n, 2k) each row's contact points then normals (world frame).
        G: (B, d, m) grasp matrices (Eq. 7), moments about ``object_origin``.
        J: (B, m, nq) contact Jacobians w.r.t. the actuated DoF.
        K: (B, m, m) grasp stiffnesses.
        E: (B, m, max h) orthonormal bases of the controllable internal forces (Eq. 10),
            row b's in its first ``h[b]`` columns, zero columns after.
        nullspace: (B, m, max h0) orthonormal bases of N(G), likewise (``h0[b]`` columns).
        rank_G: (B,) rank of each G (decided on G normalised).
        h0: (B,) dimension of each N(G).
        h: (B,) dimension of each F_hc.
        object_origin: The point wrenches are taken about (world frame).
        Q: (B, nq) the configurations, one per row.
        hand: The hand, if any.
    """

    contacts: tuple[Contact, ...]
    points_normals: FloatArray
    G: FloatArray
    J: FloatArray
    K: FloatArray
    E: FloatArray
    nullspace: FloatArray
    rank_G: NDArray[np.int64]
    h0: NDArray[np.int64]
    h: NDArray[np.int64]
    object_origin: FloatArray
    Q: FloatArray
    hand: Any = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.G.shape[0])

    @property
    def d(self) -> int:
        """Dimension of the object's configuration space: 6, or 3 for planar grasps."""
        return int(self.G.shape[1])

    @property
    def dim(self) -> int:
        """Dimension of the contact points: 3, or 2 for planar grasps."""
        return int(self.points_normals.shape[2] // 2)

    @property
    def full_rank(self) -> NDArray[np.bool_]:
        """(B,) True where rank G = d."""
        out: NDArray[np.bool_] = self.rank_G == self.d
        return out

    def contacts_at(self, b: int) -> tuple[Contact, ...]:
        """The contacts of row b: the given ones at that row's points and normals."""
        k = self.dim
        return tuple(
            Contact(
                pn[:k],
                pn[k:],
                friction=c.friction,
                model=c.model,
                link=c.link,
                torsional_friction=c.torsional_friction,
                name=c.name,
                patch=c.patch,
            )
            for c, pn in zip(self.contacts, self.points_normals[b], strict=True)
        )

    def grasp(self, b: int) -> Grasp:
        """Row b as a :class:`~prehensile.Grasp` (copies of its arrays, its contacts made)."""
        h, h0 = int(self.h[b]), int(self.h0[b])
        J = self.J[b].copy()
        N = np.array(self.nullspace[b, :, :h0])
        internal = InternalForces(np.array(self.E[b, :, :h]), N, int(self.rank_G[b]), J, RANK_RTOL)
        q = self.Q[b].copy()
        q.setflags(write=False)
        return Grasp.from_parts(
            self.contacts_at(b),
            self.G[b].copy(),
            J,
            self.K[b].copy(),
            internal,
            self.object_origin.copy(),
            self.hand,
            q,
        )
