"""The arrays Algorithm 2 needs, gathered once per grasp or batch of grasps.

:class:`ForceClosureProblem` holds, for B grasps of one contact layout, E, G, the rank of G
and the contacts' normals and friction coefficients: what the compiled kernel
(:func:`prehensile.numerics.newton_kernel.run`) turns into the cone arrays of the barrier
itself, grasp by grasp, so that a test from a Grasp is one gathering and one compiled call.
The arrays (:class:`~prehensile.closure.barrier.ConeArrays`) are built on first use of
:attr:`ForceClosureProblem.cones` (the quality index reads them), by the same kernel's
builder. :class:`ContactData` is the plain per-contact data a certificate check reads,
independent of the solver's arrays. :func:`warm_start` and :func:`per_contact` check the
inputs the entry points of force closure and of the quality index share.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...model.contact import CONTACT_MODELS
from ...model.grasp import Grasp
from ...model.grasp_batch import GraspBatch
from ...numerics.linalg import wrench_rank
from ..barrier import ConeArrays
from .layout import Layout, component_count, layout

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ForceClosureProblem:
    """The data Algorithm 2 needs, for one grasp or a batch of grasps of one shape.

    Build it once with :meth:`from_grasp`, :meth:`from_grasps` or :meth:`from_arrays` and
    pass it to :func:`force_closure`, :func:`force_closure_batch` or
    :func:`prehensile.quality_index` to skip the per-call gathering of contact data. All
    grasps of a batch share the contact layout (the same model at each position); their E,
    normals and friction coefficients differ. Batches with different h are padded with zero
    columns of E.

    Attributes:
        E: (B, m, h) controllable internal forces, one grasp per row (C-contiguous).
        G: (B, d, m) grasp matrices, or None when given only ``full_rank``.
        full_rank: (B,) True when rank G = d.
        models: Contact model of each contact position.
        labels: Name of each contact position, for messages.
        slices: Force components of each contact in p.
        dim: Dimension of contact points (3, or 2 for planar grasps).
        normals: (B, n, dim) unit normals into the object.
        coefficients: (2, B, n): the Coulomb coefficients μ (:attr:`friction`) and the
            torsional coefficients μ_t (:attr:`torsion`, read for soft fingers only).
    """

    E: FloatArray
    G: FloatArray | None
    full_rank: NDArray[np.bool_]
    models: tuple[str, ...]
    labels: tuple[str, ...]
    slices: tuple[slice, ...]
    dim: int
    normals: FloatArray
    coefficients: FloatArray

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_grasp(cls, grasp: Grasp) -> ForceClosureProblem:
        """The data of one grasp (a batch of one, :meth:`from_grasps`)."""
        return cls.from_grasps((grasp,))

    @classmethod
    def from_grasps(cls, grasps: Sequence[Grasp]) -> ForceClosureProblem:
        """Stack grasps with the same contact layout into one batch.

        Raises:
            InvalidInputError: if the sequence is empty or the layouts differ.
        """
        if not grasps:
            raise InvalidInputError("force closure needs at least one grasp; got none")
        first = grasps[0]
        contacts = first.contacts
        models = tuple([c.model for c in contacts])
        dim = contacts[0].position.size
        B = len(grasps)
        n = len(models)
        if B == 1:
            every = contacts
        else:
            # one flat pass over all contacts; the per-grasp loop only to name a culprit
            every = tuple([c for g in grasps for c in g.contacts])
            if len(every) != B * n or [c.model for c in every] != list(models) * B:
                _layout_error(grasps, models, dim)
        try:
            normals = np.array([c.normal for c in every]).reshape(B, n, dim)
        except ValueError:  # planar and spatial contacts mixed
            _layout_error(grasps, models, dim)
        coefficients = np.array(
            [[c.friction for c in every], [c.torsional_friction for c in every]]
        ).reshape(2, B, n)
        lay = layout(models, dim)
        if B == 1:
            E = _kernel_ready(first.internal.E)[None]
            G = first.G[None]
            full = np.array([first.internal.rank_G == first.G.shape[0]])
        else:
            Es = [g.internal.E for g in grasps]
            h = max(e.shape[1] for e in Es)
            E = np.zeros((B, first.m, h))
            for b, e in enumerate(Es):
                E[b, :, : e.shape[1]] = e
            G = np.stack([g.G for g in grasps])
            full = np.array([g.internal.rank_G == g.G.shape[0] for g in grasps])
        labels = tuple([c.name or c.link or f"contact {i}" for i, c in enumerate(contacts)])
        return cls._new(E, G, full, models, labels, lay, dim, normals, coefficients)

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
        per_contact = np.array([[c.friction for c in cs], [c.torsional_friction for c in cs]])
        coefficients = np.ascontiguousarray(np.broadcast_to(per_contact[:, None, :], (2, B, n)))
        labels = tuple([c.name or c.link or f"contact {i}" for i, c in enumerate(cs)])
        normals = np.ascontiguousarray(batch.points_normals[:, :, k:])
        full = np.asarray(batch.full_rank, dtype=bool)
        return cls._new(
            batch.E, batch.G, full, models, labels, layout(models, k), k, normals, coefficients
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
        models_t = tuple(model_list)
        lay = layout(models_t, dim)
        return cls._new(E_arr, G_arr, full, models_t, names, lay, dim, nrm, np.stack([mu, mu_t]))

    @classmethod
    def _new(
        cls,
        E: FloatArray,
        G: FloatArray | None,
        full_rank: NDArray[np.bool_],
        models: tuple[str, ...],
        labels: tuple[str, ...],
        lay: Layout,
        dim: int,
        normals: FloatArray,
        coefficients: FloatArray,
    ) -> ForceClosureProblem:
        """The problem of these fields, as the dataclass's ``__init__`` would make it.

        Without its frozen per-field ``object.__setattr__`` (~0.3 µs a field, a tenth of a
        single test's Python time); a test checks that every field is set, equal.
        """
        self = object.__new__(cls)
        self.__dict__.update(
            E=E, G=G, full_rank=full_rank, models=models, labels=labels, slices=lay.slices,
            dim=dim, normals=normals, coefficients=coefficients, contact_layout=lay,
            kernel_arrays=(
                _kernel_ready(E), _kernel_ready(normals), _kernel_ready(coefficients),
                lay.kernel,
            ),
        )  # fmt: skip
        return self

    # ------------------------------------------------------------------ views
    def single(self, b: int) -> ForceClosureProblem:
        """The one-grasp problem of grasp b of this batch."""
        index = slice(b, b + 1 if b != -1 else None)
        return self._new(
            self.E[index],
            None if self.G is None else self.G[index],
            self.full_rank[index],
            self.models,
            self.labels,
            self.contact_layout,
            self.dim,
            self.normals[index],
            self.coefficients[:, index],
        )

    @cached_property
    def contact_layout(self) -> Layout:
        """The contact layout's index structure (:func:`~.layout.layout`, memoised)."""
        return layout(self.models, self.dim)

    @property
    def friction(self) -> FloatArray:
        """(B, n) Coulomb coefficients μ."""
        return self.coefficients[0]

    @property
    def torsion(self) -> FloatArray:
        """(B, n) torsional coefficients μ_t (read for soft fingers only)."""
        return self.coefficients[1]

    @cached_property
    def kernel_arrays(self) -> tuple[NDArray[Any], ...]:
        """What the compiled kernel takes, in its order: E, normals, μ and μ_t, the layout.

        C-contiguous and writeable (read-only arrays would compile a second kernel); the
        layout's array is always read-only.
        """
        return (
            _kernel_ready(self.E),
            _kernel_ready(self.normals),
            _kernel_ready(self.coefficients),
            self.contact_layout.kernel,
        )

    @cached_property
    def cones(self) -> ConeArrays:
        """The per-contact arrays of the barrier (:class:`~prehensile.closure.barrier.ConeArrays`).

        Built on first use by the compiled kernel's builder
        (:func:`prehensile.numerics.newton_kernel.cone_arrays`), the one that
        :func:`prehensile.force_closure` runs in scratch space.
        """
        Ep, MN, weights, axis, contact, grasp = _newton_module().cone_arrays(*self.kernel_arrays)
        B, n, k, h = Ep.shape
        blocks = MN.reshape(B, n, k + 1, h)
        lay = self.contact_layout
        return ConeArrays(
            Ep,
            blocks[:, :, :k],
            blocks[:, :, k],
            MN,
            axis,
            weights,
            contact[0],
            self.friction,
            lay.frictionless,
            lay.force_mask,
            contact[2],
            contact[1],
            grasp[2] > 0,
            grasp[0],
            grasp[1],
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
        """The plain per-contact data of grasp b, for certificate checks.

        Read from the contacts' normals and coefficients, not from the solver's arrays.
        """
        axes = []
        weights = []
        for i, model in enumerate(self.models):
            if model == "frictionless":
                axes.append(np.ones(1))
                weights.append(np.ones(1))
                continue
            normal = self.normals[b, i]
            if model == "soft_finger":
                axes.append(np.append(normal, 0.0))
                w = np.ones(4)
                w[3] = self.friction[b, i] / self.torsion[b, i]
                weights.append(w)
            else:
                axes.append(normal.copy())
                weights.append(np.ones(normal.size))
        return ContactData(
            E=self.E[b],
            G=None if self.G is None else self.G[b],
            slices=self.slices,
            axes=tuple(axes),
            weights=tuple(weights),
            friction=self.friction[b].copy(),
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


def _layout_error(grasps: Sequence[Grasp], models: tuple[str, ...], dim: int) -> Any:
    """Raise the error naming the first grasp whose contact layout differs from grasp 0's."""
    for b, g in enumerate(grasps[1:], start=1):
        if tuple(c.model for c in g.contacts) != models or g.contacts[0].dim != dim:
            raise InvalidInputError(
                f"grasp {b} has {g.contacts[0].dim}-D contacts "
                f"{[c.model for c in g.contacts]} but grasp 0 has {dim}-D contacts "
                f"{list(models)}; a batch needs one contact layout"
            )
    raise InvalidInputError("the grasps do not share one contact layout")


def _kernel_ready(a: FloatArray) -> FloatArray:
    """``a`` itself if C-contiguous, writeable float64, else such a copy (the kernel's type)."""
    if a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, dtype=np.float64, order="C")


@lru_cache(maxsize=1)
def _newton_module() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ...numerics import newton_kernel

    return newton_kernel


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
