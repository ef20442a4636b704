"""Robot hands on Pinocchio: :class:`Hand`, its configuration, kinematics and grasps.

A :class:`Hand` is a Pinocchio model of a URDF plus a linear *coupling* from the hand's
actuated DoF z to the full joint vector,

    q_full = S z + offset,

so that the contact Jacobian is taken with respect to the actuated DoF: J = J_full S (see
:mod:`prehensile.hands.coupling` for S, :mod:`prehensile.hands.jacobian` for J). Build one
with :func:`prehensile.load_hand` (:mod:`prehensile.hands.loading`), which reads and checks
the URDF (:mod:`prehensile.hands.urdf`).

Every joint of a hand has one DoF (revolute, prismatic or continuous). S has one row per
joint, in the model's joint order, acting in the joints' tangent space: for a continuous joint
(two configuration entries in Pinocchio) the row is its angle, and q_full is
``pin.integrate(model, pin.neutral(model), S z + offset)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigurationError, InvalidInputError, NameNotFoundError
from ..model.contact import Contact, checked_contacts
from ..model.grasp import Grasp
from ..model.grasp_batch import GraspBatch
from ..model.grasp_matrix import as_origin
from ..model.internal_forces import InternalForces
from ..model.stiffness import Stiffness, compliance_model, singular_compliance
from ..numerics.linalg import RANK_RTOL, internal_kernel_module, kernel_tolerances
from ..numerics.validation import as_floats
from .carried import CarriedContacts
from .closing import CloseResult, close_hand
from .contact_detection import ContactReport, find_contacts
from .coupling import LIMIT_TOL, derived_limits
from .jacobian import ContactJacobians


class Hand:
    """A robot hand: a Pinocchio model, its coupling and its fingertip links.

    Build one with :func:`load_hand`. A Hand keeps one ``pin.Data`` for its computations,
    so one Hand must not be used from two threads at once (load one per thread).

    Attributes:
        name: The hand's name (catalogue name, or the URDF file's stem).
        urdf_path: The URDF file the hand was loaded from.
        model: The Pinocchio model (mimic joints as ordinary joints; placed at ``base``).
        joint_names: Names of the actuated DoF, in the order of ``q``.
        full_joint_names: Names of all the model's joints, in the order of S's rows.
        coupling: S, (number of joints) x nq: q_full = S q + offset, in tangent space.
        offset: The coupling's offset, one entry per joint.
        lower: Lower limits of the actuated DoF (implied by the joints they drive).
        upper: Upper limits of the actuated DoF.
        full_lower: Lower limit of every joint (a row of S); -inf for continuous joints.
        full_upper: Upper limit of every joint.
        mixed_rows: Joints (rows of S) driven by more than one DoF: their limits are not in
            ``lower``/``upper`` and are checked on q_full instead.
        fingertips: Names of the fingertip links.
        closing_direction: Direction in q that closes the hand (None if unknown).
        base: 4 x 4 placement of the hand's root link in the world frame.
        links: Names of all the hand's links.
        effort_limits: Per actuated DoF, the effort limit (N or N·m) of the joint it drives
            with rate 1 (its mimic leader, or the joint it is named after), read from the
            URDF's ``<limit effort>``; inf where that joint has none, or 0, or the DoF has
            no such joint (a synergy).
        missing_effort_limits: Names of the DoF whose effort limit is inf.
        jacobians: The :class:`~prehensile.hands.jacobian.ContactJacobians` of the model
            (J, G, K and E of contact sets, one call each; the layouts of those seen).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        urdf_path: Path,
        pinocchio_xml: str,
        coupling: NDArray[np.float64],
        offset: NDArray[np.float64],
        joint_names: Sequence[str],
        full_lower: NDArray[np.float64],
        full_upper: NDArray[np.float64],
        fingertips: Sequence[str],
        closing_direction: NDArray[np.float64] | None,
        base: NDArray[np.float64],
        effort_limits: ArrayLike | None = None,
    ) -> None:
        self.name = name
        self.urdf_path = urdf_path
        self.model = model
        self.data = model.createData()
        self._xml = pinocchio_xml
        self.full_joint_names: tuple[str, ...] = tuple(model.names[1:])
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        self.coupling = _frozen(coupling)
        self.offset = _frozen(offset)
        self.base = _frozen(base)
        self.full_lower = self._full_lower = _frozen(full_lower)
        self.full_upper = self._full_upper = _frozen(full_upper)
        lo, hi, self._mixed_rows = derived_limits(
            coupling, offset, full_lower, full_upper, self.joint_names
        )
        self.lower, self.upper = _frozen(lo), _frozen(hi)
        big = np.finfo(float).max
        self._shape = (len(self.joint_names),)
        self._mixed_rows.setflags(write=False)
        self.mixed_rows = self._mixed_rows
        self._mixed = bool(self._mixed_rows.size)
        self._finite = (np.full(self._shape, -big), np.full(self._shape, big))
        self._bounds = (
            np.where(np.isfinite(lo), lo - LIMIT_TOL, -big),
            np.where(np.isfinite(hi), hi + LIMIT_TOL, big),
        )
        self._frame_ids: dict[str, int] = {
            f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY
        }
        self.links: tuple[str, ...] = tuple(self._frame_ids)
        for tip in fingertips:
            self.frame_id(tip)
        self.fingertips: tuple[str, ...] = tuple(fingertips)
        self.closing_direction = None if closing_direction is None else _frozen(closing_direction)
        efforts = np.full(self._shape, np.inf) if effort_limits is None else effort_limits
        self.effort_limits = _frozen(efforts)
        self.missing_effort_limits: tuple[str, ...] = tuple(
            n for n, e in zip(self.joint_names, self.effort_limits, strict=True) if e == np.inf
        )
        # The fast paths: all joints with nq = nv (no continuous joint), S = I, offset = 0.
        self._linear = model.nq == model.nv
        self._identity = (
            self._linear
            and coupling.shape[0] == coupling.shape[1]
            and bool(np.array_equal(coupling, np.eye(coupling.shape[0])))
            and not offset.any()
        )
        self._q0 = pin.neutral(model)
        self._neutral = self._find_neutral()
        self.jacobians = ContactJacobians(
            model, self.data, self.coupling, self._identity, self.frame_id
        )

    # ----------------------------------------------------------------- configuration
    @property
    def nq(self) -> int:
        """Number of actuated DoF (the length of ``q``)."""
        return int(self.coupling.shape[1])

    def neutral(self) -> NDArray[np.float64]:
        """A configuration inside the limits: mid-range where both limits are finite, else 0.

        Raises:
            ConfigurationError: if the coupling admits no such point (a user coupling whose
                mixed joints exclude every candidate); pass an explicit q instead.
        """
        if self._neutral is None:
            raise ConfigurationError(
                f'hand "{self.name}": no neutral configuration satisfies the joint limits '
                "through this coupling; give q explicitly"
            )
        return self._neutral.copy()

    def _find_neutral(self) -> NDArray[np.float64] | None:
        lo, hi = self.lower, self.upper
        both = np.isfinite(lo) & np.isfinite(hi)
        mid = np.clip(0.0, lo, hi)
        mid[both] = 0.5 * (lo[both] + hi[both])
        candidates = [mid]
        if self._mixed_rows.size:
            # Aim the joints at the middle of their own ranges, then stay in the box.
            lo_f, hi_f = self._full_lower, self._full_upper
            target = np.where(np.isfinite(lo_f) & np.isfinite(hi_f), 0.5 * (lo_f + hi_f), 0.0)
            z = np.linalg.lstsq(self.coupling, target - self.offset, rcond=None)[0]
            candidates.append(np.clip(z, lo, hi))
        for z in candidates:
            if self._limit_violation(z) is None:
                return z
        return None

    def _limit_violation(self, z: NDArray[np.float64]) -> str | None:
        bad = np.flatnonzero((z < self.lower - LIMIT_TOL) | (z > self.upper + LIMIT_TOL))
        if bad.size:
            i = int(bad[0])
            return (
                f'q[{i}] ("{self.joint_names[i]}") = {z[i]:.6g} is outside its limits '
                f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]"
            )
        if self._mixed_rows.size:
            rows = self._mixed_rows
            v = self.coupling[rows] @ z + self.offset[rows]
            out = (v < self._full_lower[rows] - LIMIT_TOL) | (
                v > self._full_upper[rows] + LIMIT_TOL
            )
            if out.any():
                k = int(np.flatnonzero(out)[0])
                r = int(rows[k])
                return (
                    f'joint "{self.full_joint_names[r]}" = {v[k]:.6g} (through the coupling) is '
                    f"outside its limits [{self._full_lower[r]:.6g}, {self._full_upper[r]:.6g}]"
                )
        return None

    def check_configuration(self, q: ArrayLike, check_limits: bool = True) -> NDArray[np.float64]:
        """``q`` as a float vector, checked: length nq, finite, inside the limits.

        Args:
            q: Actuated configuration, one entry per name in ``joint_names``.
            check_limits: If False, values outside the joint limits are accepted (for
                analysing configurations a URDF's limits exclude).

        Raises:
            ConfigurationError: naming the entry, its joint, its value and its limits.
        """
        return self._checked(self._vector(q), check_limits)

    def _checked(self, z: NDArray[np.float64], check_limits: bool) -> NDArray[np.float64]:
        """:meth:`check_configuration` of a float vector of length nq (:meth:`_vector`'s)."""
        # One compiled pass for the common case: NaN and ±inf fail these bounds, as do values
        # outside the (tolerance-widened) limits; the slow path below says which.
        lo, hi = self._bounds if check_limits else self._finite
        if internal_kernel_module().within(z, lo, hi) and not (check_limits and self._mixed):
            return z
        if not np.isfinite(z).all():
            i = int(np.flatnonzero(~np.isfinite(z))[0])
            raise ConfigurationError(f'q[{i}] ("{self.joint_names[i]}") = {z[i]} is not finite')
        if check_limits:
            problem = self._limit_violation(z)
            if problem is not None:
                raise ConfigurationError(
                    f'hand "{self.name}": {problem}; pass check_limits=False to analyse it anyway'
                )
        return z

    def _vector(self, q: ArrayLike) -> NDArray[np.float64]:
        """The configuration as a new float vector of length nq (values not checked)."""
        if type(q) is np.ndarray and q.dtype.kind in "fiu":  # the planners' case, inline
            z = np.array(q, dtype=float)
        else:
            z = as_floats(q, "q", "a vector", error=ConfigurationError)  # real numbers only
        if z.shape != self._shape:
            raise ConfigurationError(
                f'q has shape {z.shape}; hand "{self.name}" has {self.nq} actuated DoF: '
                f"{', '.join(self.joint_names)}"
            )
        return z

    def q_full(self, q: ArrayLike) -> NDArray[np.float64]:
        """The Pinocchio configuration (length ``model.nq``) of actuated configuration q.

        q_full = S q + offset in tangent coordinates, integrated from ``pin.neutral`` (a
        continuous joint's angle becomes its (cos, sin) pair). Limits are not checked.
        """
        return self._q_full(self.check_configuration(q, check_limits=False))

    def _q_full(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._identity:
            return z
        v = self.coupling @ z + self.offset
        return v if self._linear else np.asarray(pin.integrate(self.model, self._q0, v))

    # ----------------------------------------------------------------- kinematics
    def frame_id(self, link: str | None) -> int:
        """Pinocchio frame index of a link.

        Raises:
            NameNotFoundError: if ``link`` is not one of the hand's links.
        """
        fid = self._frame_ids.get(link) if link is not None else None
        if fid is None:
            raise NameNotFoundError(
                "link", str(link), list(self.links), f'hand "{self.name}" ({self.urdf_path})'
            )
        return fid

    def link_placement(
        self, q: ArrayLike, link: str, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """World placement of a link's frame at configuration q, as a 4 x 4 matrix.

        Raises:
            ConfigurationError: for a bad q (limits only if ``check_limits``).
            NameNotFoundError: if ``link`` is not a link of the hand.
        """
        return self.link_placements(q, [link], check_limits)[link]

    def link_placements(
        self, q: ArrayLike, links: Iterable[str] | None = None, check_limits: bool = True
    ) -> dict[str, NDArray[np.float64]]:
        """World placements (4 x 4) of several links (default: all) at configuration q.

        Raises:
            ConfigurationError: for a bad q (limits only if ``check_limits``).
            NameNotFoundError: for a name that is not a link of the hand.
        """
        fids = {link: self.frame_id(link) for link in (self.links if links is None else links)}
        z = self.check_configuration(q, check_limits)
        pin.forwardKinematics(self.model, self.data, self._q_full(z))
        return {
            link: np.array(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)
            for link, fid in fids.items()
        }

    def contact_jacobian(
        self, q: ArrayLike, contacts: Sequence[Contact], check_limits: bool = True
    ) -> NDArray[np.float64]:
        """The hand Jacobian J (m x nq) of a contact set, w.r.t. the actuated DoF.

        Rows match the columns of G (Eq. 7): for a contact on link L at world point c,
        J_c = Jv − S(c − o_L) Jω is the velocity of the point of L at c, with [Jv; Jω] the
        frame Jacobian of L in LOCAL_WORLD_ALIGNED and o_L its origin. It is computed from
        L's WORLD-frame Jacobian, the same twist taken at the world origin, as Jv − S(c) Jω:
        one Pinocchio call per contact instead of two. A point contact with friction takes
        the three rows of J_c, a frictionless one nᵀJ_c, a soft finger adds the angular
        velocity about the normal nᵀJω. Planar (2-D) contacts lie in the world x-y plane
        (z = 0) and take the rows vx, vy (or nᵀ(vx, vy)).

        Args:
            q: Actuated configuration (``joint_names`` order).
            contacts: The contacts; each ``link`` must be one of the hand's links.
            check_limits: If False, a q outside the joint limits is accepted.

        Raises:
            ConfigurationError: for a bad q.
            NameNotFoundError: for a contact whose link is not a link of the hand.
            ContactError: for an empty or mixed (planar and 3-D) contact set, or contacts
                that are not a sequence of :class:`~prehensile.Contact`.
        """
        prepared = self.jacobians.prepare(_contact_tuple(contacts))
        z = self.check_configuration(q, check_limits)
        return self.jacobians.jacobian(prepared, self.jacobians.joint_jacobians(self._q_full(z)))

    def grasp(
        self,
        q: ArrayLike,
        contacts: Sequence[Contact],
        object_origin: ArrayLike | None = None,
        stiffness: ArrayLike | Stiffness | None = None,
        check_limits: bool = True,
        obj: Any = None,
    ) -> Grasp:
        """The grasp of these contacts by the hand at configuration q.

        One route for every call: Pinocchio's joint twists at q, then one compiled call
        (:mod:`prehensile.numerics.grasp_kernel`) for J, G, K and E whatever the contact
        models, the origin, the coupling or the stiffness.

        Args:
            q: Actuated configuration (``joint_names`` order).
            contacts: The contacts; each ``link`` must be one of the hand's links.
            object_origin: Point wrenches are taken about (world frame); the origin if None.
            stiffness: m x m K or a :class:`~prehensile.Stiffness` (isotropic if None).
            check_limits: If False, a q outside the joint limits is analysed anyway.
            obj: The grasped object's geometry, kept on the Grasp for reports.

        Returns:
            A :class:`~prehensile.Grasp` with G, J (see :meth:`contact_jacobian`), K and E
            (Eq. 10), and ``hand``, ``q``, ``obj`` set.

        Raises:
            ConfigurationError: for a bad q.
            NameNotFoundError: for a contact whose link is not a link of the hand.
            ContactError: for an empty or mixed (planar and 3-D) contact set, or contacts
                that are not a sequence of :class:`~prehensile.Contact`.
            InvalidInputError: for an ``object_origin`` that is not a finite point within
                ``MAX_COORDINATE``, or a bad ``stiffness``.
        """
        cs = _contact_tuple(contacts)
        prepared = self.jacobians.prepare(cs)
        layout = prepared[0]
        # q's bounds are checked by the kernel; q only needs its shape before Pinocchio,
        # and its values before a coupling's arithmetic (joints driven by several DoF are
        # checked on q_full)
        z = self._vector(q)
        if not self._identity:
            self._checked(z, check_limits)
        Jw = self.jacobians.joint_jacobians(self._q_full(z))
        springs, C, K_given = compliance_model(stiffness, cs, self.nq, layout.m)
        origin = _origin(object_origin, layout.dim)
        lo, hi = self._bounds if check_limits else self._finite
        try:
            J, G, K, N, E, rank_G, flags = self.jacobians.grasp(
                prepared, Jw, origin, springs, C, _TOLERANCES, (z, lo, hi)
            )
        except np.linalg.LinAlgError as exc:
            raise singular_compliance(exc) from exc
        if flags:
            self.check_configuration(z, check_limits)  # raises, naming the entry
            as_origin(object_origin, layout.dim)  # raises, naming the bad coordinate
            raise InvalidInputError(f"hand_grasp: bad input (flags {flags})")
        z.setflags(write=False)
        internal = InternalForces(E, N, rank_G, J, RANK_RTOL)
        return Grasp.from_parts(
            cs, G, J, K if K_given is None else K_given, internal, origin, self, z, obj
        )

    def grasp_batch(
        self,
        Q: ArrayLike,
        contacts: CarriedContacts | Sequence[Contact],
        object_origin: ArrayLike | None = None,
        stiffness: ArrayLike | Stiffness | None = None,
        check_limits: bool = True,
    ) -> GraspBatch:
        """The grasps of one contact set at B configurations (rows of Q), in one pass.

        Same as :func:`~prehensile.hands.batch.grasp_batch` ``(self, Q, contacts, ...)``: row b is
        :meth:`grasp` at ``Q[b]``, the contacts carried with their links; the result feeds
        :func:`~prehensile.force_closure_batch`.
        """
        from .batch import grasp_batch

        return grasp_batch(self, Q, contacts, object_origin, stiffness, check_limits)

    def check_configurations(self, Q: ArrayLike, check_limits: bool = True) -> NDArray[np.float64]:
        """Q as a new read-only (B, nq) float array, each row checked.

        Raises:
            ConfigurationError: for a Q that is not (B, nq) with B ≥ 1, or naming the first
                row :meth:`check_configuration` refuses.
        """
        Z = as_floats(Q, "Q", "an array of configurations", error=ConfigurationError)
        if Z.ndim != 2 or Z.shape[1] != self.nq or not len(Z):
            raise ConfigurationError(
                f'Q has shape {Z.shape}; hand "{self.name}" takes (B, {self.nq}), B ≥ 1: '
                "one configuration a row"
            )
        lo, hi = self._bounds if check_limits else self._finite
        ok = ((Z >= lo) & (Z <= hi)).all(axis=1)
        if check_limits and self._mixed:
            rows = self._mixed_rows
            v = Z @ self.coupling[rows].T + self.offset[rows]
            lo_f, hi_f = self._full_lower[rows] - LIMIT_TOL, self._full_upper[rows] + LIMIT_TOL
            ok &= ((v >= lo_f) & (v <= hi_f)).all(axis=1)
        for b in np.flatnonzero(~ok):
            try:
                self.check_configuration(Z[b], check_limits)
            except ConfigurationError as exc:
                raise ConfigurationError(f"Q[{b}]: {exc}") from None
        Z.setflags(write=False)
        return Z

    # ----------------------------------------------------------------- geometry
    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Pinocchio visual geometry (meshes resolved), placed like the model."""
        return pin.buildGeomFromUrdfString(self.model, self._xml, pin.GeometryType.VISUAL)

    @cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Pinocchio collision geometry (meshes resolved), placed like the model."""
        return pin.buildGeomFromUrdfString(self.model, self._xml, pin.GeometryType.COLLISION)

    def find_contacts(self, q: ArrayLike, obj: Any, **options: Any) -> ContactReport:
        """The contacts of this hand at q with an object.

        Same as :func:`prehensile.find_contacts` ``(self, q, obj, **options)``: the
        options are a :class:`~prehensile.ContactOptions` given as ``options=``, or its
        fields by keyword (tolerance, friction, model, torsional_friction, links, all_links,
        check_limits).

        Returns:
            A :class:`~prehensile.ContactReport`; its ``contacts`` feed :meth:`grasp`.
        """
        return find_contacts(self, q, obj, **options)

    def close(self, q_open: ArrayLike, obj: Any, **options: Any) -> CloseResult:
        """Close this hand from q_open until it touches an object (auto-grasp).

        Same as :func:`prehensile.close_hand` ``(self, q_open, obj, **options)``: the
        options are ``direction``, ``max_iterations`` and the contact options of
        :meth:`find_contacts` (a :class:`~prehensile.ContactOptions`, or its fields by
        keyword), so that a closing makes soft-finger contacts, starts outside the joint
        limits, or considers only some links, as contact detection does.

        Returns:
            A :class:`~prehensile.CloseResult`: q at first contact, the contacts, and which
            fingers touched.
        """
        return close_hand(self, q_open, obj, **options)

    def __repr__(self) -> str:
        return (
            f"Hand({self.name!r}, nq={self.nq}, joints={len(self.full_joint_names)}, "
            f"fingertips={list(self.fingertips)})"
        )


def _contact_tuple(contacts: object) -> tuple[Contact, ...]:
    """A list or tuple as a tuple, anything else through :func:`checked_contacts`.

    The items of a list or tuple are checked where they are read
    (:meth:`ContactJacobians.prepare`).
    """
    if type(contacts) is tuple or type(contacts) is list:
        return tuple(contacts)
    return checked_contacts(contacts)


_TOLERANCES = kernel_tolerances()  # the compiled kernel's, at the default rank threshold


def _origin(origin: ArrayLike | None, k: int) -> NDArray[np.float64]:
    """The reference point as a new float k-vector (checked by the kernel, or as_origin)."""
    if origin is None:
        return np.zeros(k)
    if type(origin) is np.ndarray and origin.dtype == np.float64 and origin.shape == (k,):
        return origin.copy()
    return as_origin(origin, k)


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out
