"""The linear model of a grasp: G, J, K and the controllable internal forces E (Eqs. 7–10)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.linalg import (
    RANK_RTOL,
    TINY,
    canonical_signs,
    normalised_wrenches,
    nullspace,
    range_basis,
)
from ..numerics.validation import as_matrix, as_scalar
from .contact import Contact, checked_contacts
from .grasp_matrix import as_origin, checked_grasp_matrix, contact_arrays, contact_dimension
from .internal_forces import (
    NO_CODES,
    NO_NORMALS,
    InternalForces,
    stiffness_and_internal_forces,
)
from .stiffness import DEFAULT_STIFFNESS, Stiffness, compliance_model, singular_compliance

__all__ = ["DEFAULT_STIFFNESS", "E_IN_NULLSPACE_TOL", "Grasp"]
#: A given E is accepted when max |Gn E| (orthonormalised E, Gn = G normalised: origin- and
#: unit-free, :func:`~prehensile.numerics.linalg.normalised_wrenches`) is below this times
#: max |Gn|.
E_IN_NULLSPACE_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class Grasp:
    """A grasp: contacts on an object and, optionally, the hand that applies them.

    Build one with :meth:`prehensile.Hand.grasp` (kinematics from the URDF) or
    :meth:`Grasp.from_matrices` (your own G, J or E). All matrices are in the world frame,
    wrenches about ``object_origin``; force components are ordered contact by contact, each
    contact's components as :class:`~prehensile.Contact` describes (world-frame force, then a
    soft finger's torsional moment).

    Attributes:
        contacts: The contacts, in the order of G's column blocks.
        G: d x m grasp matrix (Eq. 7), d = 6 (or 3 for a planar grasp).
        J: m x q contact Jacobian w.r.t. the hand's actuated DoF, or None (no hand model).
        K: m x m grasp stiffness, or None when E was given directly.
        internal: The internal-force subspaces of Eq. (10).
        object_origin: The point wrenches are taken about (world frame).
        hand: The hand that made this grasp, if any (used by snapshots and reports).
        q: The hand's actuated configuration, if any.
        obj: The grasped object's geometry, if known.
    """

    contacts: tuple[Contact, ...]
    G: NDArray[np.float64]
    J: NDArray[np.float64] | None
    K: NDArray[np.float64] | None
    internal: InternalForces
    object_origin: NDArray[np.float64]
    hand: Any = field(default=None, repr=False)
    q: NDArray[np.float64] | None = None
    obj: Any = field(default=None, repr=False)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_matrices(
        cls,
        contacts: Sequence[Contact],
        G: ArrayLike | None = None,
        J: ArrayLike | None = None,
        E: ArrayLike | None = None,
        K: ArrayLike | Stiffness | None = None,
        object_origin: ArrayLike | None = None,
        rank_rtol: float = RANK_RTOL,
        *,
        hand: Any = None,
        q: NDArray[np.float64] | None = None,
        obj: Any = None,
    ) -> Grasp:
        """A grasp from plain matrices, with no hand model.

        Args:
            contacts: The contacts (their models fix G's column blocks).
            G: d x m grasp matrix; computed from the contacts if None.
            J: m x q hand Jacobian. Give J (E follows from Eq. 10), or E, or neither
                (then every internal force is taken as controllable: a non-defective hand).
            E: m x h basis of the controllable internal forces, used as given after
                orthonormalisation; it must lie in N(G).
            K: m x m stiffness matrix or a :class:`Stiffness`; isotropic if None.
            object_origin: Reference point of the wrenches; the world origin if None.
            rank_rtol: Relative singular-value threshold for ranks and bases.
            hand: The hand the matrices come from, kept for reports (see Hand.grasp).
            q: The hand's configuration, kept for reports.
            obj: The grasped object's geometry, kept for reports.

        Raises:
            ContactError: if ``contacts`` is not a sequence of :class:`~prehensile.Contact`.
            InvalidInputError: on shapes that do not match, entries that are not real
                numbers, not finite or above ``MAX_MATRIX_ENTRY``, both J and E, an E that is
                not in N(G), a ``rank_rtol`` outside [0, 1), or a compliance too ill-conditioned
                for floating point (see :meth:`from_checked`).
        """
        contacts = checked_contacts(contacts)
        if rank_rtol != RANK_RTOL:
            rank_rtol = _checked_rtol(rank_rtol)
        d = contact_dimension(contacts)
        origin = as_origin(object_origin, 3 if d == 6 else 2)
        if G is None:
            G_arr = checked_grasp_matrix(contacts, d, origin)
            m = int(G_arr.shape[1])
        else:
            m = sum(c.n_components for c in contacts)
            G_arr = as_matrix(G, "G", (d, m))
        if J is not None and E is not None:
            raise InvalidInputError("give J (E then follows from Eq. 10) or E, not both")
        J_arr = None if J is None else as_matrix(J, "J", (m, None))
        if E is not None:
            g = cls._with_E(contacts, G_arr, as_matrix(E, "E", (m, None)), origin, rank_rtol)
            return (
                g
                if hand is None and q is None and obj is None
                else replace(g, hand=hand, q=q, obj=obj)
            )
        return cls.from_checked(
            contacts, G_arr, J_arr, K, origin, rank_rtol, hand=hand, q=q, obj=obj
        )

    @classmethod
    def from_checked(
        cls,
        contacts: tuple[Contact, ...],
        G: NDArray[np.float64],
        J: NDArray[np.float64] | None,
        K: ArrayLike | Stiffness | None,
        origin: NDArray[np.float64],
        rank_rtol: float = RANK_RTOL,
        *,
        hand: Any = None,
        q: NDArray[np.float64] | None = None,
        obj: Any = None,
    ) -> Grasp:
        """The grasp of a G and a J that are already checked: K (Eq. 10's stiffness) and E.

        The one way into the model for code that builds G and J itself, such as
        :meth:`prehensile.Hand.grasp`, whatever the contact models, origin or coupling:
        :meth:`from_matrices` checks its inputs and then calls this. One compiled call
        forms the compliance C = Ks⁻¹ + J Kq⁻¹ Jᵀ of a stiffness model (or takes a given
        K's), K = C⁻¹, N(G) and E.

        Args:
            contacts: The contacts, in the order of G's column blocks.
            G: d x m float grasp matrix, finite (Eq. 7, wrenches about ``origin``).
            J: m x q float hand Jacobian, finite, or None (a non-defective hand).
            K: m x m stiffness matrix or a :class:`Stiffness`; isotropic if None (K is
                checked here: symmetric and positive definite).
            origin: The checked reference point of the wrenches.
            rank_rtol: Relative singular-value threshold for ranks and bases.
            hand: The hand the matrices come from, kept for reports.
            q: The hand's configuration, kept for reports.
            obj: The grasped object's geometry, kept for reports.

        Raises:
            InvalidInputError: if the compliance K⁻¹ = Ks⁻¹ + J Kq⁻¹ Jᵀ is singular to
                working precision (the joint compliance ‖J‖²/k_joint some 1e16 times the
                contact compliance or more): K does not exist in floating point.
        """
        try:
            return cls._from_checked(contacts, G, J, K, origin, rank_rtol, hand, q, obj)
        except np.linalg.LinAlgError as exc:
            raise singular_compliance(exc) from exc

    @classmethod
    def _from_checked(
        cls,
        contacts: tuple[Contact, ...],
        G: NDArray[np.float64],
        J: NDArray[np.float64] | None,
        K: ArrayLike | Stiffness | None,
        origin: NDArray[np.float64],
        rank_rtol: float,
        hand: Any,
        q: NDArray[np.float64] | None,
        obj: Any,
    ) -> Grasp:
        m = G.shape[1]
        springs, C, K_given = compliance_model(K, contacts, 0 if J is None else J.shape[1], m)
        if K is None or C.size or K.isotropic:  # type: ignore[union-attr]
            normals, codes = NO_NORMALS, NO_CODES  # an isotropic model reads no normals
        else:
            normals, codes = contact_arrays(contacts)
        K_out, internal = stiffness_and_internal_forces(G, J, springs, C, normals, codes, rank_rtol)
        return cls.from_parts(
            contacts, G, J, K_out if K_given is None else K_given, internal, origin, hand, q, obj
        )

    @classmethod
    def from_parts(
        cls,
        contacts: tuple[Contact, ...],
        G: NDArray[np.float64],
        J: NDArray[np.float64] | None,
        K: NDArray[np.float64] | None,
        internal: InternalForces,
        object_origin: NDArray[np.float64],
        hand: Any = None,
        q: NDArray[np.float64] | None = None,
        obj: Any = None,
    ) -> Grasp:
        """The Grasp of these fields, computed and checked by the caller (no validation).

        As the dataclass's ``__init__`` would make it, without its frozen per-field
        ``object.__setattr__`` (~0.3 µs a field); a test checks that every field is set,
        equal. For code that computes K and the internal forces itself, such as
        :meth:`prehensile.Hand.grasp` (one compiled call for J, G, K and E).
        """
        self = object.__new__(cls)
        self.__dict__.update(
            contacts=contacts, G=G, J=J, K=K, internal=internal, object_origin=object_origin,
            hand=hand, q=q, obj=obj,
        )  # fmt: skip
        return self

    @classmethod
    def _with_E(
        cls,
        contacts: tuple[Contact, ...],
        G: NDArray[np.float64],
        E: NDArray[np.float64],
        origin: NDArray[np.float64],
        rank_rtol: float,
    ) -> Grasp:
        # Ranks and N(G) on G normalised (origin- and unit-free), as everywhere.
        Gn = normalised_wrenches(G)[0]
        basis, rank_G = nullspace(Gn, rank_rtol)
        E_orth = canonical_signs(range_basis(E, rank_rtol))
        # E's orthonormal columns must lie in N(G) = N(Gn), relative to the size of Gn (the
        # same test whatever the origin and the length unit).
        residual = float(np.abs(Gn @ E_orth).max()) if E_orth.size else 0.0
        if residual > E_IN_NULLSPACE_TOL * max(float(np.abs(Gn).max()), TINY):
            raise InvalidInputError(
                "E is not a set of internal forces: max |G E| (G normalised) = "
                f"{residual:.3g} (it must be 0)"
            )
        internal = InternalForces(E_orth, basis, rank_G, None, rank_rtol)
        return cls(contacts, G, None, None, internal, origin)

    # ----------------------------------------------------------------- views
    @property
    def E(self) -> NDArray[np.float64]:
        """Orthonormal basis (m x h) of the controllable internal forces F_hc (Eq. 10)."""
        return self.internal.E

    @property
    def passive(self) -> NDArray[np.float64]:
        """Orthonormal basis (m x (h0 - h)) of the passive, non-controllable internal forces."""
        return self.internal.passive

    @property
    def h0(self) -> int:
        """Dimension of N(G): all internal forces."""
        return self.internal.h0

    @property
    def h(self) -> int:
        """Dimension of F_hc: the internal forces the hand can control."""
        return self.internal.h

    @property
    def is_defective(self) -> bool:
        """True when the hand cannot control every internal force (h < h0)."""
        return self.h < self.h0

    @property
    def rank_G(self) -> int:
        """Rank of G; d when every wrench can be resisted by some contact forces."""
        return self.internal.rank_G

    @property
    def rank_J(self) -> int | None:
        """Rank of J, or None when the grasp has no Jacobian."""
        return self.internal.rank_J

    @property
    def d(self) -> int:
        """Dimension of the object's configuration space: 6, or 3 for a planar grasp."""
        return int(self.G.shape[0])

    @property
    def m(self) -> int:
        """Number of contact force components."""
        return int(self.G.shape[1])

    @property
    def is_planar(self) -> bool:
        """True for a planar grasp (d = 3)."""
        return self.d == 3

    @cached_property
    def slices(self) -> tuple[slice, ...]:
        """The slice of force components belonging to each contact."""
        out, start = [], 0
        for c in self.contacts:
            out.append(slice(start, start + c.n_components))
            start += c.n_components
        return tuple(out)

    def contact_forces(self, p: ArrayLike) -> list[NDArray[np.float64]]:
        """Split a stacked force vector p (m,) into one array per contact."""
        p = np.asarray(p, dtype=float)
        return [p[s] for s in self.slices]

    def __repr__(self) -> str:
        hand = f"hand={getattr(self.hand, 'name', None)!r}, " if self.hand is not None else ""
        return (
            f"Grasp({hand}contacts={len(self.contacts)}, d={self.d}, m={self.m}, "
            f"rank_G={self.rank_G}, h0={self.h0}, h={self.h}, defective={self.is_defective})"
        )


def _checked_rtol(value: object) -> float:
    """A relative rank tolerance: a number in [0, 1)."""
    rtol = as_scalar(value, "rank_rtol")
    if not 0 <= rtol < 1:
        raise InvalidInputError(f"rank_rtol = {rtol} must be in [0, 1)")
    return rtol
