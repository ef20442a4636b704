"""The arrays Algorithm 2 needs, gathered once per grasp or batch of grasps.

:class:`ForceClosureProblem` holds the per-contact cone arrays of the barrier
(:class:`~prehensile.closure.barrier.ConeArrays`), E, G and the rank of G for B grasps of one
contact layout; :class:`ContactData` is the plain per-contact data a certificate check reads,
independent of the solver's arrays. :func:`warm_start` and :func:`per_contact` check the
inputs the entry points of force closure and of the quality index share.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...model.contact import CONTACT_MODELS, Contact, cone_cosine
from ...model.grasp import Grasp
from ...model.grasp_batch import GraspBatch
from ...numerics.linalg import wrench_rank
from ..barrier import ConeArrays
from .layout import component_count, layout

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ForceClosureProblem:
    """The arrays Algorithm 2 needs, for one grasp or a batch of grasps of one shape.

    Build it once with :meth:`from_grasp`, :meth:`from_grasps` or :meth:`from_arrays` and
    pass it to :func:`force_closure`, :func:`force_closure_batch` or
    :func:`prehensile.quality_index` to skip the per-call gathering of contact data. All
    grasps of a batch share the contact layout (the same model at each position); their E,
    normals and friction coefficients differ. Batches with different h are padded with zero
    columns of E.

    Attributes:
        cones: The per-contact arrays of the barrier (see ``prehensile._barrier``).
        E: (B, m, h) controllable internal forces, one grasp per row.
        G: (B, d, m) grasp matrices, or None when given only ``full_rank``.
        full_rank: (B,) True when rank G = d.
        models: Contact model of each contact position.
        labels: Name of each contact position, for messages.
        slices: Force components of each contact in p.
        dim: Dimension of contact points (3, or 2 for planar grasps).
    """

    cones: ConeArrays
    E: FloatArray
    G: FloatArray | None
    full_rank: NDArray[np.bool_]
    models: tuple[str, ...]
    labels: tuple[str, ...]
    slices: tuple[slice, ...]
    dim: int

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_grasp(cls, grasp: Grasp) -> ForceClosureProblem:
        """The data of one grasp (a batch of one).

        Point contacts with friction only (the common case) take a short path: E's rows
        already are the per-contact blocks, the cone axes are the normals and the bound
        constants are a few scalars, so the arrays come from a handful of numpy calls.
        """
        contacts = grasp.contacts
        models = tuple(c.model for c in contacts)
        dim = contacts[0].dim
        lay = layout(models, dim)
        if not lay.plain:
            return cls.from_grasps([grasp])
        n, k = lay.rows.shape
        E = grasp.E
        h = E.shape[1]
        Ep = np.array(E).reshape(1, n, k, h)  # a writeable copy: the kernel's input
        axis = np.array([c.normal for c in contacts], dtype=float)[None]
        mu = [float(c.friction) for c in contacts]
        # the constants of ConeArrays.build for D_i = I, no frictionless contact
        alpha = cone_cosine(mu).tolist()
        mu_eff = [m if m > 0 else 1.0 for m in mu]
        inv_sum = sum(1.0 / m for m in mu_eff)
        Y = max(1.0 + m for m in mu_eff) * (1.0 + 2.0 * inv_sum) + n
        factor = [1.0 / max(a, 1e-300) for a in alpha]
        rows = np.array([alpha, mu, factor, mu_eff])  # one array, viewed row by row
        scalars = np.array([max(factor), Y])
        N = np.matmul(axis[0][:, None, :], Ep[0])  # (n, 1, h): n̄_iᵀ M_i
        MN = np.concatenate((Ep[0], N), axis=1).reshape(1, n * (k + 1), h)
        weights = np.ones((1, n, k))
        free = np.zeros(n, dtype=bool)
        zero_mu = np.array([min(mu) <= 0])
        cones = ConeArrays(
            Ep,
            Ep,
            N.reshape(1, n, h),
            MN,
            axis,
            weights,
            rows[0:1],
            rows[1:2],
            free,
            None,
            rows[2:3],
            rows[3:4],
            zero_mu,
            scalars[0:1],
            scalars[1:2],
        )
        labels = tuple(_label(c, i) for i, c in enumerate(contacts))
        full = np.array([grasp.rank_G == grasp.d])
        problem = cls(cones, E[None], grasp.G[None], full, models, labels, lay.slices, dim)
        # fresh, contiguous arrays: what the kernel_arrays property would check and copy
        problem.__dict__["kernel_arrays"] = (
            MN, Ep, weights, axis, rows[0:1], rows[1:2], rows[3:4], free, scalars[0:1],
            scalars[1:2], zero_mu,
        )  # fmt: skip
        return problem

    @classmethod
    def from_grasps(cls, grasps: Sequence[Grasp]) -> ForceClosureProblem:
        """Stack grasps with the same contact layout into one batch.

        Raises:
            InvalidInputError: if the sequence is empty or the layouts differ.
        """
        grasps = list(grasps)
        if not grasps:
            raise InvalidInputError("force closure needs at least one grasp; got none")
        first = grasps[0]
        models = tuple(c.model for c in first.contacts)
        dim = first.contacts[0].dim
        B = len(grasps)
        n = len(models)
        # one flat pass over all contacts; the per-grasp loop only to name a culprit
        every = [c for g in grasps for c in g.contacts]
        stacked = np.concatenate([c.normal for c in every])
        if stacked.size != B * n * dim or [c.model for c in every] != list(models) * B:
            for b, g in enumerate(grasps[1:], start=1):
                if tuple(c.model for c in g.contacts) != models or g.contacts[0].dim != dim:
                    raise InvalidInputError(
                        f"grasp {b} has {g.contacts[0].dim}-D contacts "
                        f"{[c.model for c in g.contacts]} but grasp 0 has {dim}-D contacts "
                        f"{list(models)}; a batch needs one contact layout"
                    )
            raise InvalidInputError("the grasps do not share one contact layout")
        Es = [g.internal.E for g in grasps]
        hs = [e.shape[1] for e in Es]
        h = max(hs)
        if B == 1:
            E = Es[0][None]
        elif min(hs) == h:
            E = np.stack(Es)
        else:
            E = np.zeros((B, first.m, h))
            for b, e in enumerate(Es):
                E[b, :, : e.shape[1]] = e
        G = np.stack([g.G for g in grasps]) if B > 1 else first.G[None]
        normals = stacked.reshape(B, n, dim)
        friction = np.array([c.friction for c in every], dtype=float).reshape(B, n)
        if "soft_finger" in models:
            torsion = np.array([c.torsional_friction for c in every], dtype=float).reshape(B, n)
        else:
            torsion = np.zeros((B, n))  # only soft fingers have torsional friction
        d = G.shape[1]
        full = np.array([g.internal.rank_G == d for g in grasps])
        labels = tuple(_label(c, i) for i, c in enumerate(first.contacts))
        return cls._build(E, G, full, normals, friction, torsion, models, labels)

    @classmethod
    def from_grasp_batch(cls, batch: GraspBatch) -> ForceClosureProblem:
        """The problem of a :class:`~prehensile.GraspBatch` (its E, G, normals and ranks).

        Its arrays are the checked output of :meth:`prehensile.Hand.grasp_batch`: nothing
        is recomputed (rank G is the batch's own, decided on G normalised).
        """
        cs = batch.contacts
        B, n = len(batch), len(cs)
        k = batch.dim
        models = tuple(c.model for c in cs)
        friction = np.broadcast_to(np.array([c.friction for c in cs], dtype=float), (B, n))
        torsion = np.broadcast_to(np.array([c.torsional_friction for c in cs], dtype=float), (B, n))
        labels = tuple(_label(c, i) for i, c in enumerate(cs))
        normals = np.ascontiguousarray(batch.points_normals[:, :, k:])
        return cls._build(
            batch.E, batch.G, batch.full_rank, normals, friction, torsion, models, labels
        )

    @classmethod
    def from_arrays(
        cls,
        E: ArrayLike,
        normals: ArrayLike,
        friction: ArrayLike,
        models: str | Sequence[str] = "point_with_friction",
        torsional_friction: ArrayLike = 0.0,
        *,
        G: ArrayLike | None = None,
        full_rank: ArrayLike | None = None,
        labels: Sequence[str] | None = None,
    ) -> ForceClosureProblem:
        """A batch from plain arrays, for planning code that has its own E (no Grasp).

        Args:
            E: (B, m, h) or (m, h) bases of the controllable internal forces, orthonormal
                columns, components ordered contact by contact as :class:`Contact` does.
            normals: (B, n, 3) or (B, n, 2) (or without B) unit normals into the object.
            friction: μ per grasp and contact, (B, n), (n,) or a scalar.
            models: One contact model for all contacts, or one per contact.
            torsional_friction: μ_t of soft fingers, broadcast like ``friction``.
            G: (B, d, m) grasp matrices, used for rank G = d (decided on G normalised,
                whatever the origin and unit) and by ``check()``.
            full_rank: (B,) or scalar: whether rank G = d, when G is not given.
            labels: Names of the contacts, for messages.

        Raises:
            InvalidInputError: on shapes that do not match, non-finite values, unknown
                models, or neither G nor full_rank.
        """
        E_arr = _batch_array(E, "E", 3)
        nrm = _batch_array(normals, "normals", 3)
        if nrm.shape[0] != E_arr.shape[0]:
            nrm = np.broadcast_to(nrm, (E_arr.shape[0], *nrm.shape[1:])).copy()
        B, n, dim = nrm.shape
        if dim not in (2, 3):
            raise InvalidInputError(f"normals must be 3-D (or 2-D for planar), got {dim}")
        lengths = np.linalg.norm(nrm, axis=2)
        if np.any(lengths < 1e-9):
            b, i = np.argwhere(lengths < 1e-9)[0]
            raise InvalidInputError(f"normals[{b}, {i}] is zero; give unit normals")
        nrm = nrm / lengths[:, :, None]
        model_list = [models] * n if isinstance(models, str) else list(models)
        if len(model_list) != n:
            raise InvalidInputError(f"models has {len(model_list)} entries for {n} contacts")
        for i, mdl in enumerate(model_list):
            if mdl not in CONTACT_MODELS:
                raise InvalidInputError(
                    f'models[{i}] = "{mdl}" is not one of {list(CONTACT_MODELS)}'
                )
            if mdl == "soft_finger" and dim != 3:
                raise InvalidInputError(f"contact {i}: a soft finger needs 3-D normals")
        mu = _broadcast(friction, (B, n), "friction")
        mu_t = _broadcast(torsional_friction, (B, n), "torsional_friction")
        if np.any(mu < 0):
            raise InvalidInputError("friction coefficients must be >= 0")
        soft = np.array([mdl == "soft_finger" for mdl in model_list])
        if np.any(soft) and (np.any(mu[:, soft] <= 0) or np.any(mu_t[:, soft] <= 0)):
            raise InvalidInputError("soft fingers need friction > 0 and torsional_friction > 0")
        sizes = [component_count(mdl, dim) for mdl in model_list]
        m = sum(sizes)
        if E_arr.shape[1] != m:
            raise InvalidInputError(
                f"E has {E_arr.shape[1]} rows but these {n} contacts have {m} force components"
            )
        d = 6 if dim == 3 else 3
        G_arr = None
        if G is not None:
            G_arr = _batch_array(G, "G", 3)
            if G_arr.shape != (B, d, m):
                raise InvalidInputError(f"G must be {(B, d, m)}, got {G_arr.shape}")
            full = np.array([wrench_rank(g) == d for g in G_arr])
        elif full_rank is not None:
            full = np.broadcast_to(np.asarray(full_rank, dtype=bool), (B,)).copy()
        else:
            raise InvalidInputError("give G (or full_rank) so that force closure can be decided")
        names = tuple(labels) if labels is not None else tuple(f"contact {i}" for i in range(n))
        if len(names) != n:
            raise InvalidInputError(f"labels has {len(names)} entries for {n} contacts")
        return cls._build(E_arr, G_arr, full, nrm, mu, mu_t, tuple(model_list), names)

    @classmethod
    def _build(
        cls,
        E: FloatArray,
        G: FloatArray | None,
        full_rank: NDArray[np.bool_],
        normals: FloatArray,
        friction: FloatArray,
        torsion: FloatArray,
        models: tuple[str, ...],
        labels: tuple[str, ...],
    ) -> ForceClosureProblem:
        B, _, h = E.shape
        dim = normals.shape[2]
        lay = layout(models, dim)
        n, k = lay.rows.shape
        E_ext = np.concatenate([E, np.zeros((B, 1, h))], axis=1)
        Ep = E_ext[:, lay.rows]  # (B, n, k, h)
        axis = np.zeros((B, n, k))
        if lay.frictional.size:
            axis[:, lay.frictional, :dim] = normals[:, lay.frictional]
        axis[:, lay.frictionless_idx, 0] = 1.0
        weights = np.ones((B, n, k))
        if lay.soft.size:
            weights[:, lay.soft, 3] = friction[:, lay.soft] / torsion[:, lay.soft]
        alpha = np.where(lay.frictionless, 0.0, cone_cosine(friction))
        M = weights[..., None] * Ep if lay.soft.size else Ep
        dmin = np.ones((B, n))
        if lay.soft.size:
            dmin[:, lay.soft] = np.minimum(1.0, weights[:, lay.soft, 3])
        norm_factor = np.where(lay.frictionless, 1.0, 1.0 / (np.maximum(alpha, 1e-300) * dmin))
        cones = ConeArrays.build(
            Ep,
            M,
            axis,
            weights,
            alpha,
            np.array(friction, dtype=float),
            lay.frictionless,
            lay.force_mask,
            norm_factor,
        )
        slices = lay.slices
        return cls(cones, E, G, full_rank, models, labels, slices, dim)

    # ------------------------------------------------------------------ views
    def single(self, b: int) -> ForceClosureProblem:
        """The one-grasp problem of grasp b of this batch."""
        index = np.array([b])
        return ForceClosureProblem(
            self.cones.take(index),
            self.E[index],
            None if self.G is None else self.G[index],
            self.full_rank[index],
            self.models,
            self.labels,
            self.slices,
            self.dim,
        )

    @cached_property
    def kernel_arrays(self) -> tuple[NDArray[Any], ...]:
        """The cone arrays the compiled kernel takes, built once per problem.

        C-contiguous and writeable (read-only arrays would compile a second kernel).
        """
        c = self.cones
        arrays = (c.MN, c.E, c.weights, c.axis, c.alpha, c.mu, c.mu_eff, c.frictionless,
                  c.factor, c.Y, c.zero_mu)  # fmt: skip
        return tuple(
            a if a.flags.c_contiguous and a.flags.writeable else np.array(a) for a in arrays
        )

    @property
    def batch_size(self) -> int:
        """Number of grasps B."""
        return int(self.E.shape[0])

    @property
    def n_contacts(self) -> int:
        """Number of contacts n."""
        return len(self.models)

    @property
    def h(self) -> int:
        """Number of controllable internal forces (columns of E, after padding)."""
        return int(self.E.shape[2])

    @property
    def d(self) -> int:
        """Wrench-space dimension: 6, or 3 for planar grasps."""
        return 6 if self.dim == 3 else 3

    def contact_data(self, b: int) -> ContactData:
        """The plain per-contact data of grasp b, for certificate checks."""
        c = self.cones
        axes = tuple(c.axis[b, i, : s.stop - s.start].copy() for i, s in enumerate(self.slices))
        weights = tuple(
            c.weights[b, i, : s.stop - s.start].copy() for i, s in enumerate(self.slices)
        )
        return ContactData(
            E=self.E[b],
            G=None if self.G is None else self.G[b],
            slices=self.slices,
            axes=axes,
            weights=weights,
            friction=c.mu[b].copy(),
            models=self.models,
            labels=self.labels,
        )


@dataclass(frozen=True, eq=False)
class ContactData:
    """What a certificate check needs, in p-space, independent of the solver's arrays.

    Attributes:
        E: (m, h) controllable internal forces.
        G: (d, m) grasp matrix, or None when only the rank of G was given.
        slices: Force components of each contact in p.
        axes: Cone axis n̄_i of each contact (its force components; [1] if frictionless).
        weights: Diagonal of D_i of each contact (ones but a soft finger's torsion μ/μ_t).
        friction: (n,) Coulomb coefficients μ_i.
        models: Contact model of each contact.
        labels: Name of each contact, for messages.
    """

    E: FloatArray
    G: FloatArray | None
    slices: tuple[slice, ...]
    axes: tuple[FloatArray, ...]
    weights: tuple[FloatArray, ...]
    friction: FloatArray
    models: tuple[str, ...]
    labels: tuple[str, ...]


# ====================================================================== inputs


def warm_start(problem: ForceClosureProblem, y0: Any) -> FloatArray | None:
    """y0 checked, or a previous result's forces projected onto this grasp's E.

    None when that projection is zero: the caller's default start applies.

    Args:
        problem: The one-grasp problem the start is for.
        y0: Internal-force coordinates (h,), or anything with ``contact_forces`` (a
            previous result of force closure or of the quality index).

    Raises:
        InvalidInputError: on a y0 of the wrong size or with non-finite entries.
    """
    E = problem.E[0]
    forces = getattr(y0, "contact_forces", None)
    if forces is not None:
        p = np.concatenate([np.asarray(f, dtype=float).reshape(-1) for f in forces])
        if p.size != E.shape[0]:
            raise InvalidInputError(
                f"y0: the previous result has {p.size} force components, this grasp {E.shape[0]}"
            )
        y = E.T @ p
    else:
        y = np.array(y0, dtype=float).reshape(-1)
        if y.size != problem.h:
            raise InvalidInputError(f"y0 must have h = {problem.h} entries, got {y.size}")
    if not np.all(np.isfinite(y)):
        raise InvalidInputError("y0 has non-finite entries")
    if np.linalg.norm(y) == 0:
        return None
    return y


def per_contact(value: float | ArrayLike, B: int, n: int, name: str) -> FloatArray:
    """A positive limit (f_min, f_max) broadcast to one value per grasp and contact (B, n).

    Raises:
        InvalidInputError: if ``value`` is not finite and > 0 or does not broadcast.
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
        if not (math.isfinite(v) and v > 0):
            raise InvalidInputError(f"{name} must be finite and > 0, got {v}")
        return np.full((B, n), v)
    arr = np.array(value, dtype=float)
    try:
        out = np.broadcast_to(arr, (B, n)).copy()
    except ValueError as exc:
        raise InvalidInputError(
            f"{name} must be a scalar, one value per contact ({n}) or per grasp and contact "
            f"({B}, {n}); got shape {arr.shape}"
        ) from exc
    if not np.all(np.isfinite(out)) or np.any(out <= 0):
        raise InvalidInputError(f"{name} must be finite and > 0, got {arr.tolist()}")
    return out


def _label(c: Contact, i: int) -> str:
    return c.name or c.link or f"contact {i}"


def _batch_array(value: ArrayLike, name: str, ndim: int) -> FloatArray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} is not an array of numbers") from exc
    if arr.ndim == ndim - 1:
        arr = arr[None]
    if arr.ndim != ndim:
        raise InvalidInputError(f"{name} must have {ndim} dimensions, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} has non-finite entries")
    return arr


def _broadcast(value: ArrayLike, shape: tuple[int, int], name: str) -> FloatArray:
    arr = np.array(value, dtype=float)
    try:
        out = np.broadcast_to(arr, shape).copy()
    except ValueError as exc:
        raise InvalidInputError(f"{name} must broadcast to {shape}, got {arr.shape}") from exc
    if not np.all(np.isfinite(out)):
        raise InvalidInputError(f"{name} has non-finite entries")
    return out
