"""Exact force closure for any hand, defective ones included (the paper's Section 3).

A grasp is *prehensile* (Definition 6) when some controllable internal force p = E y puts
every contact force strictly inside its friction cone, and *force closure* when it is
prehensile and G has full row rank (Proposition 7, Corollary 1). E spans only the internal
forces the hand can command (Eq. 10), so a kinematically defective hand is judged on what it
can actually squeeze.

:func:`force_closure` decides prehensility with Algorithm 2: Newton steps on the strictly
convex V(0, y) of Eqs. (13)–(19), friction and minimum-normal-force constraints behind the
barrier 1/(2σ²) and its quadratic continuation (Lemma 3), as the damped difference equation
of the ODE (22) with a backtracking line search. At each iterate it checks both ways:

* every friction constraint holds: **prehensile**; the certificate is y itself;
* the dual vector of the current iterate, λ_i = V'_f (n̄_i − α_i û_i) + V'_m n̄_i (minus
  the i-th term of ∂V/∂y, Eq. 17), projected onto N(Eᵀ), proves t* ≤ margin_tol (below):
  **not prehensile**. Each unprojected λ_i lies in the dual cone of contact i; at V's
  minimiser Eᵀλ = −∂V/∂y = 0, so Σ λ_iᵀp_i = 0 for every internal force p = E y and no such
  p has every p_i strictly inside its cone (Farkas). The certificate is usually complete
  long before the minimiser (after 0–2 steps on random grasps), so the iteration stops
  there. Grasps not decided at the start also get the single-contact test: a contact
  whose loadable forces range(E_i) miss its open cone proves t* ≤ 0 on its own;
* the stall of Theorem 1 (no minimiser, V → 3m/κ², y → ∞ along a ray): both bounds close
  on 0 and a grasp whose t* is proven within ±margin_tol of 0 is **marginal**, its internal
  forces reaching the boundary of some cones but not their interior. Newton's step in the
  stall is ≈ y/3, so a nearly radial step first tries ζ = :data:`EXPANSION`.

A proven t* ≤ margin_tol with no primal point within margin_tol of the boundary is
reported "not_prehensile" (true within the tolerance, whether t* is 0 or slightly below);
"undecided" is reported, never a guess, if neither certificate can be completed.

Every verdict carries its certificate, which :meth:`ForceClosureResult.check` verifies from
E, G and the contacts alone. Both certificates are also *quantitative*: with the normalised
margin t* = max{t : ‖f_t,i‖ ≤ μ_i f_n,i − t ∀i, Σ f_n,i = 1, p = E y} (a second-order cone
program; prehensile iff t* > 0), an interior y proves t* ≥ t_lower > 0 and a dual λ proves
t* ≤ t_upper (see :func:`dual_bound`), reported as ``margin_bounds``.

The scale of f_min and κ
    Only the ratio κ/f_min matters: V(s·y; s f_min, s κ) = V(y; f_min, κ)/s², and E has
    orthonormal columns so ‖p‖ = ‖y‖. Neither changes the verdict (Lemma 2 and Theorem 1 hold
    for every κ > 0, f_min > 0). They change the numerics: the Hessian mixes curvatures 3/σ⁴
    of comfortable constraints with 3/κ⁴ of those in the continuation, a condition number
    near (σ/κ)⁴. The paper's κ/f_min = 1e-4 (Example 6) gives 1e16–1e20 at the forces Newton
    visits, where Cholesky fails and steps go astray; the defaults f_min = 1, κ = 0.1 keep it
    near 1e8. The Newton system is solved by Householder QR of a square-root factor of the
    Hessian (least squares: the square root of that condition number, where the normal
    equations would square it).

Where the time goes
    The iteration runs compiled (:mod:`prehensile._newton`, numba): a grasp of a few
    contacts is a few hundred floating-point operations, so in Python the interpreter's and
    numpy's per-call overhead would cost ~100 µs; compiled it costs microseconds, and the
    batch entry point runs the same kernel grasp after grasp at the same cost per grasp.
    What is left of a single call is gathering the grasp's arrays
    (:meth:`ForceClosureProblem.from_grasp`) and building the result. The kernel compiles
    on first use (tens of seconds, once: numba caches it next to the module).
    :func:`prehensile.quality_index` uses the paper's values, where κ does change the index
    (and continues in κ for the numerics).

A linearised alternative, ``method="pyramid"``, replaces each cone by an inscribed k-edge
pyramid and solves one LP with ProxSuite, as GraspIt! and Dex-Net do; it can only err on the
side of "not prehensile". For planar grasps of non-defective hands,
:func:`planar_force_closure` is the reduction of Fig. 7 to form closure of the friction-
sector edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..barrier import ConeArrays
from ...numerics.proxqp import SolverSettings, solve_lp
from ...model.contact import CONTACT_MODELS, Contact, normal_frame
from ...errors import InvalidInputError, SolverError
from ..form_closure import FormClosureResult, form_closure, partial_form_closure
from ...model.grasp import Grasp
from ...model.grasp_matrix import constraint_matrix
from ...model.internal_forces import RANK_RTOL

FloatArray = NDArray[np.float64]
Status = Literal["prehensile", "not_prehensile", "marginal", "undecided"]
Method = Literal["exact", "pyramid", "planar_form_closure"]

#: Default minimum normal force f_min of Eq. (13) for the qualitative test (any unit: only
#: κ/f_min matters, see the module docstring).
DEFAULT_F_MIN = 1.0
#: Default κ of Eq. (15) for the qualitative test: 0.1 f_min keeps the Hessian's condition
#: number near 1e8 (module docstring).
DEFAULT_KAPPA = 0.1
#: A contact force counts as strictly inside its cone when μ f_n − ‖f_t‖ exceeds this
#: fraction of the total normal force Σ f_n (rounding in p = E y is ~1e-16 of that).
CERTIFICATE_TOL = 1e-12
#: "not prehensile" needs a dual bound t* ≤ MARGIN_TOL; a grasp with both bounds within
#: ±MARGIN_TOL of 0 is "marginal" (t* is the normalised margin, module docstring).
MARGIN_TOL = 1e-9
#: Newton has converged when the decrement ∇Vᵀ H⁻¹ ∇V is below this fraction of V.
DECREMENT_RTOL = 1e-12
#: Iteration cap of Algorithm 2 (the marginal stall grows y by ~4/3 a step).
MAX_ITERATIONS = 100
#: ζ of Eq. (22): the first trial step of the line search (1 = a full Newton step).
STEP = 1.0
#: Armijo sufficient-decrease fraction of the line search.
ARMIJO = 1e-4
#: Step shrink factor of the backtracking line search.
BACKTRACK = 0.5
#: Backtracking steps before the line search gives up (numerical precision reached).
MAX_BACKTRACKS = 40
#: Rounding slack of the Armijo test, relative to V: near the minimiser the decrease of a
#: Newton step falls below the rounding of V (~1e-16 V per term) while the gradient is still
#: ~1e-8 of its terms; accepting those steps lets Newton finish its quadratic phase.
VALUE_RTOL = 1e-13
#: Normal forces beyond FORCE_LIMIT · f_min end the iteration (the marginal stall, where y
#: diverges; beyond this p = E y loses the digits that decide the friction constraints).
FORCE_LIMIT = 1e9
#: ε of the smoothed norm √(‖u‖² + ε²), as a fraction of f_min (guards the kink at u = 0).
NORM_SMOOTHING = 1e-9
#: Levenberg term appended to the Newton system, relative to the Hessian factor's norm.
REGULARISATION = 1e-9
#: Expanded first trial step of the line search when the Newton direction is nearly radial
#: (cosine with y above RADIAL_COS) and outward: in the stall of Theorem 1, and on the way
#: of a prehensile grasp to its interior, V is nearly homogeneous of degree −2 along y, so
#: the Newton step is ≈ y/3 and ζ = 1 only grows y by 4/3 per step; ζ = EXPANSION grows it
#: by 1 + EXPANSION/3 (the Armijo test still guards every step).
EXPANSION = 6.0
RADIAL_COS = 0.99
#: When no trial step passes the Armijo test and the decrement is below FLAT_RTOL · V, V is
#: flat to rounding (the stall): the plain Newton step is taken anyway, since it still
#: re-balances the iterate towards a provable certificate (the iteration cap bounds this).
FLAT_RTOL = 1e-9
#: Grasps not decided at the start point get, after this many Newton steps, the
#: single-contact test: a contact whose loadable forces range(M_i) miss the interior of its
#: cone (‖P_i n̄_i‖ ≤ α_i) alone proves t* ≤ 0 with λ_i = n̄_i − P_i n̄_i. It is common:
#: three point contacts can only squeeze in their own plane, and a cone that plane misses
#: puts the grasp in the stall of Theorem 1. Static per grasp, so computed at most once.
SINGLE_CONTACT_AFTER = 0
#: ε of the regularised projector onto range(M_i) (``_newton._single_contact``), relative to
#: ‖M‖_F²: eigenvalues of M_i M_iᵀ far below it count as zero (singular values below ~1e-6
#: of the largest). The candidate certificate is then checked with its true residual ‖Eᵀλ‖,
#: so this only decides which candidates are tried.
SUBSPACE_RTOL = 1e-12
#: The default start y0 ∝ Eᵀ(stacked cone axes) is scaled so that its largest normal force
#: is INITIAL_FORCE · f_min.
INITIAL_FORCE = 3.0
#: Relative tolerance of :meth:`ForceClosureResult.check` for G p = 0 and p ∈ span(E).
CHECK_RTOL = 1e-9
#: A contact is named as blocking when its share of the dual certificate's normal
#: components exceeds this fraction.
BLOCKING_SHARE = 1e-6
#: Default number of edges of the friction pyramids of ``method="pyramid"``.
DEFAULT_EDGES = 8

_CODES: tuple[Status, ...] = ("undecided", "prehensile", "not_prehensile", "marginal")
_STATUS_NAMES = np.array(_CODES)
# ProxQP retry for the pyramid LP: Ruiz equilibration and a longer run
_LP_RETRY = SolverSettings(preconditioner=True, max_iter=100_000)


# ====================================================================== problem data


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
        lay = _layout(models, dim)
        if not lay.plain:
            return cls.from_grasps([grasp])
        n, k = lay.rows.shape
        E = grasp.E
        h = E.shape[1]
        Ep = np.array(E).reshape(1, n, k, h)  # a writeable copy: the kernel's input
        axis = np.array([c.normal for c in contacts], dtype=float)[None]
        mu = [float(c.friction) for c in contacts]
        # the constants of ConeArrays.build for D_i = I, no frictionless contact
        alpha = [1.0 / math.hypot(1.0, m) for m in mu]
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
            G: (B, d, m) grasp matrices, used for rank G = d and by ``check()``.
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
        sizes = [
            1 if m == "frictionless" else (4 if m == "soft_finger" else dim) for m in model_list
        ]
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
            full = np.array([np.linalg.matrix_rank(g, tol=_rank_tol(g)) == d for g in G_arr])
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
        lay = _layout(models, dim)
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
        alpha = np.where(lay.frictionless, 0.0, 1.0 / np.hypot(1.0, friction))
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

    def contact_data(self, b: int) -> _ContactData:
        """The plain per-contact data of grasp b, for certificate checks."""
        c = self.cones
        axes = tuple(c.axis[b, i, : s.stop - s.start].copy() for i, s in enumerate(self.slices))
        weights = tuple(
            c.weights[b, i, : s.stop - s.start].copy() for i, s in enumerate(self.slices)
        )
        return _ContactData(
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
class _Layout:
    """Index structure of a contact layout (models and dimension), shared by its grasps."""

    rows: NDArray[np.intp]  # (n, k): row of E of component j of contact i (m: padding)
    slices: tuple[slice, ...]
    frictionless: NDArray[np.bool_]
    frictionless_idx: NDArray[np.intp]
    frictional: NDArray[np.intp]
    soft: NDArray[np.intp]
    force_mask: NDArray[np.bool_] | None
    plain: bool  # only point contacts with friction: E's rows are the blocks, D_i = I
    ones: FloatArray  # (1, n, k) read-only weights of a plain layout


@lru_cache(maxsize=256)
def _layout(models: tuple[str, ...], dim: int) -> _Layout:
    """The :class:`_Layout` of a contact layout (a pure function of it, hence memoised)."""
    sizes = [1 if mdl == "frictionless" else (4 if mdl == "soft_finger" else dim) for mdl in models]
    n, k, m = len(sizes), max(sizes), sum(sizes)
    rows = np.full((n, k), m)
    slices = []
    start = 0
    for i, size in enumerate(sizes):
        rows[i, :size] = np.arange(start, start + size)
        slices.append(slice(start, start + size))
        start += size
    frictionless = np.array([mdl == "frictionless" for mdl in models])
    soft = np.flatnonzero([mdl == "soft_finger" for mdl in models])
    force_mask = None
    if soft.size:
        force_mask = np.zeros((n, k), dtype=bool)
        for i, size in enumerate(sizes):
            force_mask[i, : min(size, 3)] = True
        force_mask.setflags(write=False)
    ones = np.ones((1, n, k))
    for arr in (rows, frictionless, soft, ones):
        arr.setflags(write=False)
    return _Layout(
        rows,
        tuple(slices),
        frictionless,
        np.flatnonzero(frictionless),
        np.flatnonzero(~frictionless),
        soft,
        force_mask,
        all(mdl == "point_with_friction" for mdl in models),
        ones,
    )


@dataclass(frozen=True, eq=False)
class _ContactData:
    """What a certificate check needs, in p-space, independent of the solver's arrays."""

    E: FloatArray
    G: FloatArray | None
    slices: tuple[slice, ...]
    axes: tuple[FloatArray, ...]
    weights: tuple[FloatArray, ...]
    friction: FloatArray
    models: tuple[str, ...]
    labels: tuple[str, ...]


# ====================================================================== results


@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of :meth:`ForceClosureResult.check`, computed without the solver.

    Attributes:
        valid: True when the certificate proves the verdict.
        kind: ``"interior_force"`` (prehensile), ``"dual"`` (not prehensile),
            ``"both"`` (marginal: bounds on both sides) or ``"none"`` (undecided).
        equilibrium_residual: ‖G p‖ / (‖G‖ ‖p‖) (0 when G is not known).
        span_residual: ‖p − E Eᵀp‖ / ‖p‖.
        margin_lower: Lower bound on the normalised margin t* proven by p (−inf if none).
        margin_upper: Upper bound on t* proven by the dual vector (inf if none).
        message: What was checked, or what failed.
    """

    valid: bool
    kind: str
    equilibrium_residual: float
    span_residual: float
    margin_lower: float
    margin_upper: float
    message: str

    def __bool__(self) -> bool:
        return bool(self.valid)


@dataclass(frozen=True, eq=False)
class ForceClosureResult:
    """Verdict of :func:`force_closure`, with its certificate.

    Attributes:
        status: ``"prehensile"``, ``"not_prehensile"``, ``"marginal"`` (t* = 0 to within
            :data:`MARGIN_TOL`: internal forces reach the cones' boundary, not their
            interior) or ``"undecided"`` (the iteration failed; no verdict is claimed).
        is_prehensile: Definition 6: some controllable internal force is strictly inside
            every friction cone (True only with status ``"prehensile"``).
        is_force_closure: Corollary 1: prehensile and rank G = d.
        full_rank: rank G = d, every wrench can be balanced by some contact forces.
        y: The internal-force coordinates reached: the certificate when prehensile, the
            minimiser of V (or the last iterate) otherwise. Use it as ``y0`` to warm-start.
        contact_forces: p_i = E_i y, one array per contact (world frame; a soft finger's
            fourth entry is its torsional moment).
        friction_margins: σ_f,i = α_i‖D_i p_i‖ − n̄_iᵀp_i of Eq. (11) per contact: negative
            inside the cone, positive outside.
        dual: The non-prehensility certificate λ_i (p-space, one per contact, Eᵀλ ≈ 0,
            λ_i in the dual cone), or None when prehensile.
        margin_bounds: (t_lower, t_upper) with t_lower ≤ t* ≤ t_upper, proven by y and by
            the dual vector (−inf / inf where there is no certificate).
        iterations: Newton steps taken (0 when the start was already prehensile).
        V: V(0, y) at the returned y.
        reason: Why the grasp is not prehensile / not force closure, or None.
        blocking_contacts: Labels of the contacts the dual certificate involves: no internal
            force brings all of them inside their cones at once.
        method: ``"exact"`` or ``"pyramid"``.
    """

    status: Status
    is_prehensile: bool
    is_force_closure: bool
    full_rank: bool
    y: FloatArray
    contact_forces: tuple[FloatArray, ...]
    friction_margins: FloatArray
    dual: tuple[FloatArray, ...] | None
    margin_bounds: tuple[float, float]
    iterations: int
    V: float
    reason: str | None
    blocking_contacts: tuple[str, ...] = ()
    method: Method = "exact"
    _data: _ContactData | tuple[ForceClosureProblem, int] | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (numbers, lists, strings; non-finite numbers become None)."""
        return {
            "status": self.status,
            "is_prehensile": bool(self.is_prehensile),
            "is_force_closure": bool(self.is_force_closure),
            "full_rank": bool(self.full_rank),
            "y": self.y.tolist(),
            "contact_forces": [f.tolist() for f in self.contact_forces],
            "friction_margins": [_finite(v) for v in self.friction_margins],
            "dual": None if self.dual is None else [d.tolist() for d in self.dual],
            "margin_bounds": [_finite(v) for v in self.margin_bounds],
            "iterations": int(self.iterations),
            "V": _finite(self.V),
            "reason": self.reason,
            "blocking_contacts": list(self.blocking_contacts),
            "method": self.method,
        }

    @property
    def p(self) -> FloatArray:
        """The stacked contact forces p = E y (m,)."""
        return np.concatenate(self.contact_forces) if self.contact_forces else np.zeros(0)

    def check(self, rtol: float = CHECK_RTOL) -> CertificateCheck:
        """Verify the certificate from E, G and the contacts alone, without the solver.

        Prehensile: p = E y is recomputed; G p = 0 and p ∈ span(E) to ``rtol``; every p_i
        strictly inside its cone, μ_i f_n,i − ‖f_t,i‖ > CERTIFICATE_TOL · Σ f_n (weighted
        tangential part for soft fingers, f_n > that for frictionless contacts).
        Not prehensile: the dual λ gives t* ≤ t_upper ≤ MARGIN_TOL by :func:`dual_bound`.
        Marginal: both bounds within ±MARGIN_TOL.

        Args:
            rtol: Relative tolerance for G p = 0 and p ∈ span(E).

        Returns:
            A :class:`CertificateCheck` (truthy when valid).
        """
        data = self._data
        if isinstance(data, tuple):  # built on demand: (problem, index in its batch)
            data = data[0].contact_data(data[1])
        if data is None:
            return CertificateCheck(False, "none", 0.0, 0.0, -np.inf, np.inf, "no data")
        p = data.E @ self.y[: data.E.shape[1]] if data.E.shape[1] else np.zeros(data.E.shape[0])
        eq_res = 0.0
        if data.G is not None and np.linalg.norm(p) > 0:
            eq_res = float(
                np.linalg.norm(data.G @ p) / (np.linalg.norm(data.G, 2) * np.linalg.norm(p))
            )
        span_res = 0.0
        if np.linalg.norm(p) > 0:
            span_res = float(np.linalg.norm(p - data.E @ (data.E.T @ p)) / np.linalg.norm(p))
        lower = primal_bound(data, p)
        upper = np.inf if self.dual is None else dual_bound(data, np.concatenate(self.dual))
        consistent = bool(
            np.allclose(p, self.p, rtol=1e-9, atol=1e-12 * (1 + np.abs(p).max(initial=0)))
        )
        base_ok = eq_res <= rtol and span_res <= rtol and consistent
        if self.status == "prehensile":
            ok = bool(base_ok and lower > CERTIFICATE_TOL)
            msg = (
                f"p = E y is an internal force (‖Gp‖ rel {eq_res:.1e}) strictly inside every "
                f"cone: t* ≥ {lower:.3g}"
                if ok
                else f"interior certificate fails: rel ‖Gp‖ {eq_res:.1e}, span {span_res:.1e}, "
                f"t_lower {lower:.3g}, consistent {consistent}"
            )
            return CertificateCheck(ok, "interior_force", eq_res, span_res, lower, upper, msg)
        if self.status == "not_prehensile":
            ok = bool(upper <= MARGIN_TOL)
            msg = f"dual certificate proves t* ≤ {upper:.3g}" + ("" if ok else " (too large)")
            return CertificateCheck(ok, "dual", eq_res, span_res, lower, upper, msg)
        if self.status == "marginal":
            ok = bool(upper <= MARGIN_TOL and lower >= -MARGIN_TOL and base_ok)
            msg = f"{lower:.3g} ≤ t* ≤ {upper:.3g}"
            return CertificateCheck(ok, "both", eq_res, span_res, lower, upper, msg)
        return CertificateCheck(
            False, "none", eq_res, span_res, lower, upper, "undecided: no certificate"
        )


@dataclass(frozen=True, eq=False)
class BatchForceClosureResult:
    """Verdicts of :func:`force_closure_batch` for B grasps, as arrays.

    Index it (``result[b]``) for the full :class:`ForceClosureResult` of grasp b.

    Attributes:
        status: (B,) status strings (see :class:`ForceClosureResult`).
        is_prehensile: (B,) bool.
        is_force_closure: (B,) bool.
        y: (B, h) internal-force coordinates (certificates where prehensile).
        contact_forces: (B, m) stacked p = E y.
        friction_margins: (B, n) σ_f per contact.
        dual: (B, m) stacked dual certificates (NaN rows where prehensile).
        margin_lower: (B,) lower bounds on t*.
        margin_upper: (B,) upper bounds on t*.
        iterations: (B,) Newton steps.
        V: (B,) V(0, y).
    """

    status: NDArray[np.str_]
    is_prehensile: NDArray[np.bool_]
    is_force_closure: NDArray[np.bool_]
    y: FloatArray
    contact_forces: FloatArray
    friction_margins: FloatArray
    dual: FloatArray
    margin_lower: FloatArray
    margin_upper: FloatArray
    iterations: NDArray[np.int_]
    V: FloatArray
    problem: ForceClosureProblem = field(repr=False)

    def __len__(self) -> int:
        return int(self.status.size)

    def __getitem__(self, b: int) -> ForceClosureResult:
        """The full result of grasp b."""
        B = len(self)
        if not -B <= b < B:
            raise IndexError(f"grasp {b} out of range for a batch of {B}")
        b = b % B
        return _single_result(self, b)


# ====================================================================== entry points


def force_closure(
    grasp: Grasp | ForceClosureProblem,
    *,
    method: Method = "exact",
    edges: int = DEFAULT_EDGES,
    y0: ArrayLike | ForceClosureResult | Any | None = None,
    f_min: float | ArrayLike = DEFAULT_F_MIN,
    kappa: float = DEFAULT_KAPPA,
    max_iterations: int = MAX_ITERATIONS,
    step: float = STEP,
    decrement_rtol: float = DECREMENT_RTOL,
    margin_tol: float = MARGIN_TOL,
) -> ForceClosureResult:
    """Prehensility (Definition 6) and force closure (Corollary 1) of a grasp: Algorithm 2.

    Args:
        grasp: The :class:`~prehensile.Grasp`, or a one-grasp :class:`ForceClosureProblem`.
        method: ``"exact"`` (Algorithm 2 on the true cones) or ``"pyramid"`` (inscribed
            k-edge pyramids and one ProxSuite LP, the linearisation most tools use).
        edges: Pyramid edges k for ``method="pyramid"`` (planar contacts always use the two
            exact sector edges).
        y0: Warm start: internal-force coordinates (h,), or a previous result (its contact
            forces are projected onto this grasp's E, so the bases need not match). The
            default start is Eᵀ of the stacked cone axes, which maximises Σ f_n on the unit
            sphere, scaled to normal forces of about :data:`INITIAL_FORCE` · f_min.
        f_min: Minimum normal force of Eq. (13), scalar or per contact.
        kappa: κ of Eq. (15), the width of the quadratic continuation.
        max_iterations: Cap on Newton steps.
        step: ζ, the first trial step of each line search (Eq. 22 discretised).
        decrement_rtol: Convergence threshold on the Newton decrement relative to V.
        margin_tol: Bounds on t* within ±margin_tol make a grasp marginal.

    Returns:
        The :class:`ForceClosureResult`; its ``check()`` verifies the certificate.

    Raises:
        InvalidInputError: on a batch problem, bad parameters or a y0 of the wrong size.
    """
    problem = (
        grasp if isinstance(grasp, ForceClosureProblem) else ForceClosureProblem.from_grasp(grasp)
    )
    if problem.batch_size != 1:
        raise InvalidInputError(
            f"force_closure takes one grasp; this problem holds {problem.batch_size}: "
            "use force_closure_batch"
        )
    if method == "pyramid":
        return _pyramid(problem, edges)
    if method != "exact":
        raise InvalidInputError(f'method must be "exact" or "pyramid", got "{method}"')
    y_start = None if y0 is None else _warm_start(problem, y0)
    if problem.h == 0:
        batch = _run(problem, None, f_min, kappa, max_iterations, step, decrement_rtol, margin_tol)
        return batch[0]
    return _solve_one(
        problem, y_start, f_min, kappa, max_iterations, step, decrement_rtol, margin_tol
    )


def force_closure_batch(
    grasps: Sequence[Grasp] | ForceClosureProblem,
    *,
    y0: ArrayLike | None = None,
    f_min: float | ArrayLike = DEFAULT_F_MIN,
    kappa: float = DEFAULT_KAPPA,
    max_iterations: int = MAX_ITERATIONS,
    step: float = STEP,
    decrement_rtol: float = DECREMENT_RTOL,
    margin_tol: float = MARGIN_TOL,
) -> BatchForceClosureResult:
    """Algorithm 2 for many grasps of one contact layout at once.

    The arrays of all grasps are gathered once and the compiled kernel decides one grasp
    after the other; verdicts and certificates are those of :func:`force_closure` (the same
    code). Planning code scoring many candidates should call this, or build a
    :class:`ForceClosureProblem` with :meth:`~ForceClosureProblem.from_arrays`.

    Args:
        grasps: Grasps with the same contact layout, or a :class:`ForceClosureProblem`
            (:meth:`ForceClosureProblem.from_arrays` for plain arrays).
        y0: (B, h) warm starts (for example a previous result's ``y``), or None.
        f_min: Minimum normal force, scalar, per contact (n,) or per grasp (B, n).
        kappa: κ of Eq. (15).
        max_iterations: Cap on Newton steps.
        step: ζ, the first trial step of each line search.
        decrement_rtol: Convergence threshold on the Newton decrement relative to V.
        margin_tol: Bounds on t* within ±margin_tol make a grasp marginal.

    Returns:
        The :class:`BatchForceClosureResult`.
    """
    problem = (
        grasps
        if isinstance(grasps, ForceClosureProblem)
        else ForceClosureProblem.from_grasps(grasps)
    )
    y_start = None
    if y0 is not None:
        y_start = np.array(y0, dtype=float)
        if y_start.shape != (problem.batch_size, problem.h) or not np.all(np.isfinite(y_start)):
            raise InvalidInputError(
                f"y0 must be a finite {(problem.batch_size, problem.h)} array, got shape "
                f"{y_start.shape}"
            )
    return _run(problem, y_start, f_min, kappa, max_iterations, step, decrement_rtol, margin_tol)


# ====================================================================== certificate bounds


def primal_bound(data: _ContactData, p: FloatArray) -> float:
    """Lower bound on t* proven by the internal force p: min_i margin_i / Σ f_n.

    margin_i = μ_i f_n,i − ‖f_t,i‖ (tangential part weighted by D_i, so a soft finger's
    ‖(f_t, (μ/μ_t) m_n)‖), and f_n,i itself for a frictionless contact. Scaling p by
    1/Σ f_n gives a feasible point of the margin SOCP with t = min margin_i.
    """
    margins = []
    total = 0.0
    for s, axis, w, mu, model in zip(
        data.slices, data.axes, data.weights, data.friction, data.models, strict=True
    ):
        u = w * p[s]
        un = float(axis @ u)
        total += un
        if model == "frictionless":
            margins.append(un)
        else:
            margins.append(mu * un - float(np.linalg.norm(u - un * axis)))
    if total <= 0 or not margins:
        return -np.inf
    return float(min(margins) / total)


def dual_bound(data: _ContactData, lam: FloatArray) -> float:
    """Upper bound on t* proven by a dual vector λ (p-space, stacked like p).

    Write λ_i in cone coordinates (λ_i / D_i) as λ_n n̄ + λ_t, δ_i = λ_n − μ_i‖λ_t‖ (for a
    frictionless contact δ_i = λ_n and "μ_i" = 1 below, its constraint being f_n ≥ t). Any
    internal force p = E y with ‖f_t,i‖ ≤ μ_i f_n,i − t and Σ f_n = 1 has

        λ_iᵀp_i ≥ λ_n f_n,i − ‖λ_t‖(μ_i f_n,i − t) = δ_i f_n,i + ‖λ_t,i‖ t,
        Σ λ_iᵀp_i = (Eᵀλ)ᵀy ≤ ‖Eᵀλ‖ ‖p‖.

    *General bound* (t ≥ 0, so f_n,i ≥ t/μ_i, ‖p‖ ≤ Σ‖p_i‖ ≤ max_i 1/(α_i min D_i) =: F):

        t* ≤ (‖Eᵀλ‖ F + Σ δ_i⁻) / Σ_i (δ_i⁺/μ_i + ‖λ_t,i‖).

    *Strict bound* (every δ_i ≥ 0, t ∈ [−1, 0]: f_n,i ≥ t/μ_i, so Σδ_i f_n,i ≥
    δ_min + t Σ(δ_i − δ_min)/μ_i, and ‖p‖ ≤ Y := max_i (1 + μ_i)/min D_i · (1 + 2Σ 1/μ_i)
    + n / min_i min D_i):

        t* ≤ −(δ_min − ‖Eᵀλ‖ Y) / (Σ (δ_i − δ_min)/μ_i + Σ ‖λ_t,i‖),

    negative when δ_min > ‖Eᵀλ‖ Y: λ in the interior of every dual cone proves a grasp
    strictly not prehensile, never possible when t* = 0 (a marginal grasp). (If t* < −1
    the conclusion t* < 0 holds anyway.) The smaller bound is returned. A point contact
    with μ = 0 has an empty cone interior: t* ≤ 0 outright.
    """
    r = float(np.linalg.norm(data.E.T @ lam)) if data.E.shape[1] else 0.0
    num_neg = denom = factor = 0.0
    deltas, mus, lts, inv_d = [], [], [], []
    for s, axis, w, mu, model in zip(
        data.slices, data.axes, data.weights, data.friction, data.models, strict=True
    ):
        lu = lam[s] / w
        ln = float(axis @ lu)
        if model == "frictionless":
            delta, lt, mu_eff, alpha = ln, 0.0, 1.0, 1.0
        else:
            if mu <= 0:
                return 0.0
            lt = float(np.linalg.norm(lu - ln * axis))
            delta, mu_eff, alpha = ln - mu * lt, float(mu), 1.0 / float(np.hypot(1.0, mu))
        dmin = min(1.0, float(w.min()))
        denom += max(delta, 0.0) / mu_eff + lt
        num_neg += max(-delta, 0.0)
        factor = max(factor, 1.0 / (alpha * dmin))
        deltas.append(delta)
        mus.append(mu_eff)
        lts.append(lt)
        inv_d.append(1.0 / dmin)
    general = (r * factor + num_neg) / denom if denom > 0 else np.inf
    d_arr, mu_arr, inv_arr = np.array(deltas), np.array(mus), np.array(inv_d)
    if d_arr.size == 0 or d_arr.min() < 0:
        return general
    Y = float(
        np.max((1 + mu_arr) * inv_arr) * (1 + 2 * np.sum(1 / mu_arr)) + d_arr.size * inv_arr.max()
    )
    lead = float(d_arr.min()) - r * Y
    spread = float(np.sum((d_arr - d_arr.min()) / mu_arr) + np.sum(lts))
    if lead <= 0:
        return general
    strict = -lead / spread if spread > 0 else -np.inf
    return min(general, strict)


# ====================================================================== one grasp


def _solve_one(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike,
    kappa: float,
    max_iterations: int,
    step: float,
    decrement_rtol: float,
    margin_tol: float,
) -> ForceClosureResult:
    """Algorithm 2 for one grasp (the compiled kernel on a batch of one)."""
    y, ints, floats, dual, forces = _kernel_run(
        problem, None if y0 is None else y0[None], f_min, kappa, max_iterations, step,
        decrement_rtol, margin_tol,
    )  # fmt: skip
    code, its = ints[0].tolist()
    lower, upper, V = floats[0].tolist()
    lam = None if np.isnan(dual[0, 0, 0]) else dual[0]
    return _one_result(problem, y[0], forces[0, :, -1], V, code, its, lower, upper, lam)


def _kernel_run(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike,
    kappa: float,
    max_iterations: int,
    step: float,
    decrement_rtol: float,
    margin_tol: float,
) -> tuple[NDArray[Any], ...]:
    """Algorithm 2 on every grasp of ``problem`` by the compiled kernel (:mod:`._newton`).

    Returns y (B, h) and the kernel's packed outputs (:func:`prehensile._newton.run`): codes
    and iterations, bounds on t* and V, dual vectors, and the forces at y.
    """
    B, n, _, h = problem.cones.shape
    fmin = _per_contact(f_min, B, n, "f_min")
    params = _kernel_params(kappa, max_iterations, step, decrement_rtol, margin_tol, y0 is None)
    y = np.zeros((B, h)) if y0 is None else np.array(y0, dtype=float, order="C")
    return (y, *_newton_module().run(*problem.kernel_arrays, fmin, y, params))


@lru_cache(maxsize=1)
def _newton_module() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ...numerics import newton_kernel as _newton

    return _newton


@lru_cache(maxsize=16)
def _kernel_params(
    kappa: float,
    max_iterations: int,
    step: float,
    decrement_rtol: float,
    margin_tol: float,
    default_start: bool,
) -> FloatArray:
    """The kernel's ``params`` (see :mod:`._newton`): the arguments and this module's constants."""
    _check_params(kappa, max_iterations, step, decrement_rtol, margin_tol)
    values = {
        "KAPPA": kappa, "MAX_ITERATIONS": max_iterations, "STEP": step,
        "DECREMENT_RTOL": decrement_rtol, "MARGIN_TOL": margin_tol,
        "CERTIFICATE_TOL": CERTIFICATE_TOL, "ARMIJO": ARMIJO, "BACKTRACK": BACKTRACK,
        "MAX_BACKTRACKS": MAX_BACKTRACKS, "VALUE_RTOL": VALUE_RTOL, "FORCE_LIMIT": FORCE_LIMIT,
        "REGULARISATION": REGULARISATION, "EXPANSION": EXPANSION, "RADIAL_COS": RADIAL_COS,
        "FLAT_RTOL": FLAT_RTOL, "SUBSPACE_RTOL": SUBSPACE_RTOL,
        "SINGLE_CONTACT_AFTER": SINGLE_CONTACT_AFTER, "NORM_SMOOTHING": NORM_SMOOTHING,
        "INITIAL_FORCE": INITIAL_FORCE, "DEFAULT_START": 1.0 if default_start else 0.0,
    }  # fmt: skip
    nb = _newton_module()
    params = np.empty(nb.N_PARAMS)
    for name, value in values.items():
        params[getattr(nb, "P_" + name)] = value
    params.setflags(write=False)
    return params


def _one_result(
    problem: ForceClosureProblem,
    y: FloatArray,
    sigma_f: FloatArray,
    V: float,
    code: int,
    iterations: int,
    lower: float,
    upper: float,
    lam: FloatArray | None,
) -> ForceClosureResult:
    """The :class:`ForceClosureResult` of grasp 0 of ``problem`` from the kernel's outputs."""
    c = problem.cones
    status = _CODES[code]
    prehensile = code == 1
    full = bool(problem.full_rank[0])
    p = problem.E[0] @ y
    forces = tuple(p[s] for s in problem.slices)
    dual = None
    blocking: tuple[str, ...] = ()
    if not prehensile and lam is not None:
        lam_p = lam * c.weights[0]
        if lam.size == p.size:  # every contact has k components: rows of a fresh array
            dual = tuple(lam_p)
        else:
            dual = tuple(lam_p[i, : s.stop - s.start] for i, s in enumerate(problem.slices))
        share = [max(v, 0.0) for v in (lam * c.axis[0]).sum(axis=1).tolist()]
        total = sum(share)
        if total > 0:
            blocking = tuple(
                label
                for label, v in zip(problem.labels, share, strict=True)
                if v > BLOCKING_SHARE * total
            )
    reason = _reason_text(status, full, problem, sigma_f, blocking, lower, upper)
    return ForceClosureResult(
        status=status,
        is_prehensile=prehensile,
        is_force_closure=prehensile and full,
        full_rank=full,
        y=y,
        contact_forces=forces,
        friction_margins=sigma_f,
        dual=dual,
        margin_bounds=(lower, np.inf if prehensile else upper),
        iterations=iterations,
        V=V,
        reason=reason,
        blocking_contacts=blocking,
        method="exact",
        _data=(problem, 0),
    )


# ====================================================================== the iteration


@dataclass
class _State:
    """Per-grasp outcome arrays of a batch run."""

    code: NDArray[np.int_]
    y: FloatArray
    V: FloatArray
    iterations: NDArray[np.int_]
    lower: FloatArray
    upper: FloatArray
    dual: FloatArray  # (B, n, k) cone-coordinate dual vectors (NaN until set)


def _run(
    problem: ForceClosureProblem,
    y0: FloatArray | None,
    f_min: float | ArrayLike,
    kappa: float,
    max_iterations: int,
    step: float,
    decrement_rtol: float,
    margin_tol: float,
) -> BatchForceClosureResult:
    """Algorithm 2 on a batch: damped Newton on V(0, y) for each grasp until it is decided."""
    c = problem.cones
    B, n, k, h = c.shape
    if h == 0:
        # No internal force at all: p = 0 is never strictly inside a cone; λ_i = n̄_i.
        _per_contact(f_min, B, n, "f_min")
        _check_params(kappa, max_iterations, step, decrement_rtol, margin_tol)
        state = _State(
            code=np.full(B, 2),
            y=np.zeros((B, 0)),
            V=np.zeros(B),
            iterations=np.zeros(B, dtype=int),
            lower=np.full(B, -np.inf),
            upper=np.zeros(B),
            dual=c.axis.copy(),
        )
        return _finish(problem, state, np.zeros((B, n, k + 2)))  # p = 0: u = 0, σ_f = 0
    y, ints, floats, dual, forces = _kernel_run(
        problem, y0, f_min, kappa, max_iterations, step, decrement_rtol, margin_tol
    )
    state = _State(ints[:, 0], y, floats[:, 2], ints[:, 1], floats[:, 0], floats[:, 1], dual)
    return _finish(problem, state, forces)


def _finish(
    problem: ForceClosureProblem, state: _State, forces: FloatArray
) -> BatchForceClosureResult:
    """The batch result; ``forces`` (B, n, k + 2) is the kernel's u_i, u_n,i, σ_f,i at y."""
    c = problem.cones
    B, _, k, _ = c.shape
    y = state.y
    p = np.einsum("bmh,bh->bm", problem.E, y)
    sigma_f = forces[:, :, k + 1]
    status = _STATUS_NAMES[state.code]
    prehensile = state.code == 1
    # dual certificates to p-space (λ_p = D λ_u), stacked like p
    dual = np.full((B, problem.E.shape[1]), np.nan)
    lam_p = state.dual * c.weights
    for i, s in enumerate(problem.slices):
        dual[:, s] = lam_p[:, i, : s.stop - s.start]
    dual[prehensile] = np.nan
    upper = np.where(prehensile, np.inf, state.upper)
    lower = state.lower
    return BatchForceClosureResult(
        status=status,
        is_prehensile=prehensile,
        is_force_closure=prehensile & problem.full_rank,
        y=y,
        contact_forces=p,
        friction_margins=sigma_f,
        dual=dual,
        margin_lower=lower,
        margin_upper=upper,
        iterations=state.iterations,
        V=state.V,
        problem=problem,
    )


def _single_result(batch: BatchForceClosureResult, b: int) -> ForceClosureResult:
    problem = batch.problem
    status = cast(Status, str(batch.status[b]))
    prehensile = bool(batch.is_prehensile[b])
    full = bool(problem.full_rank[b])
    p = batch.contact_forces[b]
    forces = tuple(p[s].copy() for s in problem.slices)
    dual = None
    blocking: tuple[str, ...] = ()
    if not prehensile and np.all(np.isfinite(batch.dual[b])):
        lam = batch.dual[b]
        dual = tuple(lam[s].copy() for s in problem.slices)
        blocking = _blocking(problem, b, lam)
    reason = _reason(status, full, problem, batch.friction_margins[b], blocking, batch, b)
    return ForceClosureResult(
        status=status,
        is_prehensile=prehensile,
        is_force_closure=prehensile and full,
        full_rank=full,
        y=batch.y[b].copy(),
        contact_forces=forces,
        friction_margins=batch.friction_margins[b].copy(),
        dual=dual,
        margin_bounds=(float(batch.margin_lower[b]), float(batch.margin_upper[b])),
        iterations=int(batch.iterations[b]),
        V=float(batch.V[b]),
        reason=reason,
        blocking_contacts=blocking,
        method="exact",
        _data=(problem, b),
    )


def _blocking(problem: ForceClosureProblem, b: int, lam: FloatArray) -> tuple[str, ...]:
    c = problem.cones
    share = []
    for i, s in enumerate(problem.slices):
        lu = lam[s] / c.weights[b, i, : s.stop - s.start]
        share.append(max(float(c.axis[b, i, : s.stop - s.start] @ lu), 0.0))
    total = sum(share)
    if total <= 0:
        return ()
    return tuple(problem.labels[i] for i, v in enumerate(share) if v > BLOCKING_SHARE * total)


def _reason(
    status: str,
    full: bool,
    problem: ForceClosureProblem,
    sigma_f: FloatArray,
    blocking: tuple[str, ...],
    batch: BatchForceClosureResult,
    b: int,
) -> str | None:
    lower, upper = float(batch.margin_lower[b]), float(batch.margin_upper[b])
    return _reason_text(status, full, problem, sigma_f, blocking, lower, upper)


def _reason_text(
    status: str,
    full: bool,
    problem: ForceClosureProblem,
    sigma_f: FloatArray,
    blocking: tuple[str, ...],
    lower: float,
    upper: float,
) -> str | None:
    rank_note = (
        ""
        if full
        else f" G has rank < {problem.d}: some wrenches cannot be balanced by any contact forces."
    )
    if status == "prehensile":
        if full:
            return None
        return "prehensile but not force closure (Corollary 1):" + rank_note
    if status == "undecided":
        return (
            "undecided: Algorithm 2 stopped without a certificate either way "
            f"(t* in [{lower:.3g}, {upper:.3g}])." + rank_note
        )
    if blocking:
        names = ", ".join(blocking)
    else:
        names = ", ".join(problem.labels[i] for i in np.flatnonzero(sigma_f > 0))
    if status == "marginal":
        return (
            f"marginal: internal forces reach the boundary of the friction cones of {names} "
            "but not their interior (the stall V → 3m/κ² of Theorem 1)." + rank_note
        )
    return (
        f"not prehensile: no controllable internal force puts {names} strictly inside their "
        f"friction cones together (dual certificate: t* ≤ {upper:.2g})." + rank_note
    )


# ====================================================================== Proposition 7


@dataclass(frozen=True, eq=False)
class PartialForceClosureResult:
    """Verdict of :func:`partial_force_closure` (Definition 5).

    Attributes:
        is_partial_force_closure: Every wrench w in span W can be resisted with all contact
            forces strictly inside their cones.
        prehensility: The :func:`force_closure` result the verdict rests on.
        W: Orthonormal basis (d x r) of the wrench subspace.
        unresisted: Orthonormal basis of the part of span W outside R(G): wrenches no
            contact forces can balance (empty when W ⊂ R(G)).
        reason: Why not, or None.
    """

    is_partial_force_closure: bool
    prehensility: ForceClosureResult
    W: FloatArray
    unresisted: FloatArray
    reason: str | None
    _G: FloatArray = field(repr=False)
    _grasp: Grasp = field(repr=False)

    def contact_forces(self, w: ArrayLike) -> tuple[FloatArray, ...]:
        """Contact forces resisting w ∈ span W strictly inside the cones (proof of Prop. 7).

        p = G⁺w + k E ȳ with ȳ the prehensility certificate, δ_i = −σ_f,i(0, ȳ) > 0 and
        k = 1 + 2 max_i (α_i‖D_i P_i w‖ − n̄_iᵀP_i w)⁺/δ_i, where P_i w are the rows of G⁺w:
        then σ_f,i(w, kȳ) ≤ (α_i‖D_iP_iw‖ − n̄_iᵀP_iw) − kδ_i < 0 for every contact.

        Raises:
            InvalidInputError: if the grasp is not partially force closure for W, or w is
                not a d-vector in span W.
        """
        if not self.is_partial_force_closure:
            raise InvalidInputError(f"not partially force closure: {self.reason}")
        w_arr = np.array(w, dtype=float).reshape(-1)
        d = self._G.shape[0]
        if w_arr.size != d or not np.all(np.isfinite(w_arr)):
            raise InvalidInputError(f"w must be {d} finite numbers, got {w_arr.tolist()}")
        off = w_arr - self.W @ (self.W.T @ w_arr)
        if np.linalg.norm(off) > CHECK_RTOL * max(1.0, float(np.linalg.norm(w_arr))):
            raise InvalidInputError("w is not in the span of W")
        g = self._grasp
        particular = np.linalg.pinv(self._G, rcond=RANK_RTOL) @ w_arr
        ybar = self.prehensility.y
        pin = g.E @ ybar
        k_needed = 0.0
        for c, sl in zip(g.contacts, g.slices, strict=True):
            a = _sigma(c, particular[sl])
            delta = -_sigma(c, pin[sl])
            k_needed = max(k_needed, max(a, 0.0) / delta)
        p = particular + (1.0 + 2.0 * k_needed) * pin
        return tuple(p[sl].copy() for sl in g.slices)


def partial_force_closure(
    grasp: Grasp, W: ArrayLike | None = None, **options: Any
) -> PartialForceClosureResult:
    """Partial force closure with respect to the wrenches in span W (Definition 5).

    By Proposition 7 a grasp is partially force closure for W = R(G) iff it is prehensile;
    for a subspace W ⊂ R(G) the same holds (prehensile ⇒ every w ∈ W is resisted, by the
    proof of Proposition 7; conversely, resisting w and −w with forces p⁺, p⁻ inside the
    cones makes (p⁺ + p⁻)/2 = E(y⁺ + y⁻)/2 an internal force inside them). Wrenches outside
    R(G) cannot be balanced by any contact forces.

    Args:
        grasp: The grasp.
        W: d x r matrix whose columns span the wrenches (or one d-vector); R(G) if None.
        **options: Passed to :func:`force_closure`.

    Returns:
        The :class:`PartialForceClosureResult`; its ``contact_forces(w)`` builds the
        resisting forces of any w ∈ span W.

    Raises:
        InvalidInputError: if W is malformed.
    """
    G = grasp.G
    d = G.shape[0]
    U = np.linalg.svd(G)[0]
    rank = grasp.rank_G
    if W is None:
        basis = U[:, :rank].copy()
    else:
        W_arr = np.array(W, dtype=float)
        if W_arr.ndim == 1:
            W_arr = W_arr[:, None]
        if W_arr.ndim != 2 or W_arr.shape[0] != d or not np.all(np.isfinite(W_arr)):
            raise InvalidInputError(
                f"W must be a finite {d} x r matrix (one wrench per column), got {W_arr.shape}"
            )
        if W_arr.size == 0 or not np.any(W_arr):
            basis = np.zeros((d, 0))
        else:
            Uw, sw, _ = np.linalg.svd(W_arr, full_matrices=False)
            basis = Uw[:, sw > RANK_RTOL * sw[0]]
    rest = basis - U[:, :rank] @ (U[:, :rank].T @ basis)
    if rest.size and np.any(rest):
        Ur, sr, _ = np.linalg.svd(rest, full_matrices=False)
        unresisted = Ur[:, sr > 1e-7 * max(1.0, float(sr[0]))]
    else:
        unresisted = np.zeros((d, 0))
    result = force_closure(grasp, **options)
    ok = result.is_prehensile and unresisted.shape[1] == 0
    reason = None
    if unresisted.shape[1]:
        reason = (
            f"{unresisted.shape[1]} direction(s) of W lie outside R(G): no contact forces "
            "balance them (see .unresisted)"
        )
    elif not result.is_prehensile:
        reason = f"Proposition 7: partial force closure needs prehensility; {result.reason}"
    return PartialForceClosureResult(ok, result, basis, unresisted, reason, G, grasp)


def _friction_margins(data: _ContactData, forces: tuple[FloatArray, ...]) -> FloatArray:
    """σ_f,i of Eq. (11) for each contact force (weighted norm for soft fingers)."""
    out = np.empty(len(forces))
    for i, f in enumerate(forces):
        un = float(data.axes[i] @ f)
        if data.models[i] == "frictionless":
            out[i] = -un
        else:
            alpha = 1.0 / float(np.hypot(1.0, data.friction[i]))
            out[i] = alpha * float(np.linalg.norm(data.weights[i] * f)) - un
    return out


def _sigma(c: Contact, p: FloatArray) -> float:
    """σ_f of Eq. (11) for one contact force (weighted norm for soft fingers)."""
    if c.model == "frictionless":
        return -float(p[0])
    return c.alpha * float(np.linalg.norm(c.norm_weights * p)) - float(c.cone_axis @ p)


# ====================================================================== Fig. 7 reduction


def planar_force_closure(grasp: Grasp) -> ForceClosureResult:
    """Force closure of a planar grasp with a non-defective hand as form closure (Fig. 7).

    Each frictional contact becomes two frictionless constraints along the edges of its
    friction sector, n_i ± μ_i t_i (a frictionless contact keeps its normal); the grasp is
    prehensile iff the edge constraint matrix A has a positive null vector x (the internal
    force p_i = Σ_j x_ij ê_ij is then strictly inside sector i) and force closure iff A is also
    of full row rank: the form closure of A (Proposition 2), decided by
    :func:`prehensile.form_closure` (by :func:`prehensile.partial_form_closure` on R(A) when
    A is rank-deficient). A free motion u (Aᵀu ≥ 0) gives the dual certificate λ_i = G_iᵀu:
    it has nonnegative work on both edges, so lies in the dual cone, and Eᵀλ = (GE)ᵀu = 0.

    Raises:
        InvalidInputError: if the grasp is not planar or the hand is defective (the
            reduction assumes every internal force is controllable).
    """
    if not grasp.is_planar:
        raise InvalidInputError("the Fig. 7 reduction applies to planar grasps only (d = 3)")
    if grasp.is_defective:
        raise InvalidInputError(
            f"the Fig. 7 reduction needs a non-defective hand (h = h0); this one has h = "
            f"{grasp.h} < h0 = {grasp.h0}: use force_closure"
        )
    problem = ForceClosureProblem.from_grasp(grasp)
    data = problem.contact_data(0)
    points, dirs, owner = [], [], []
    zero_mu = False
    for i, c in enumerate(grasp.contacts):
        if c.model == "frictionless":
            points.append(c.position)
            dirs.append(c.normal)
            owner.append(i)
            continue
        if c.friction <= 0:
            zero_mu = True
        t = np.array([-c.normal[1], c.normal[0]])
        for sign in (1.0, -1.0):
            e = c.normal + sign * c.friction * t
            points.append(c.position)
            dirs.append(e / np.linalg.norm(e))
            owner.append(i)
    A = constraint_matrix(np.array(points), np.array(dirs), grasp.object_origin)
    rank = int(np.linalg.matrix_rank(A, tol=_rank_tol(A)))
    fc: FormClosureResult
    if rank == 3:
        fc = form_closure(A)
    elif rank == 0:
        fc = form_closure(A)
    else:
        Ua = np.linalg.svd(A)[0]
        fc = partial_form_closure(A, Ua[:, :rank])
    full = grasp.rank_G == 3
    m = grasp.m
    if fc.is_form_closure and not zero_mu:
        x = fc.certificate
        p = np.zeros(m)
        for j, (i, e) in enumerate(zip(owner, dirs, strict=True)):
            sl = grasp.slices[i]
            p[sl] += x[j] * (e if grasp.contacts[i].model != "frictionless" else np.ones(1))
        y = grasp.E.T @ p
        p = grasp.E @ y
        lower = primal_bound(data, p)
        status: Status = "prehensile" if lower > CERTIFICATE_TOL else "undecided"
        dual = None
        upper = np.inf
    else:
        u = fc.certificate if not fc.is_form_closure else np.zeros(3)
        lam = grasp.G.T @ u
        upper = dual_bound(data, lam)
        y = np.zeros(grasp.h)
        p = np.zeros(m)
        lower = -np.inf
        status = "not_prehensile" if upper <= MARGIN_TOL else "undecided"
        dual = tuple(lam[sl].copy() for sl in grasp.slices)
    forces = tuple(p[sl].copy() for sl in grasp.slices)
    sigma = _friction_margins(data, forces)
    prehensile = status == "prehensile"
    reason = None
    if not prehensile:
        reason = f"the friction-sector edges are not form closure (Fig. 7): {fc.reason}"
    elif not full:
        reason = "prehensile but G has rank < 3: not force closure (Corollary 1)"
    return ForceClosureResult(
        status=status,
        is_prehensile=prehensile,
        is_force_closure=prehensile and full,
        full_rank=full,
        y=y,
        contact_forces=forces,
        friction_margins=sigma,
        dual=dual,
        margin_bounds=(lower, upper),
        iterations=0,
        V=float("nan"),
        reason=reason,
        method="planar_form_closure",
        _data=data,
    )


# ====================================================================== pyramids


def pyramid_edges(
    axis: FloatArray, model: str, friction: float, weight: float, edges: int, dim: int
) -> FloatArray:
    """Edges (rows) of the inscribed friction pyramid of one contact, n̄ᵀe = 1 each.

    Point contacts in space: n + μ(cos φ_j t1 + sin φ_j t2), φ_j = 2πj/k, with (t1, t2, n)
    the frame of :func:`prehensile.contact.normal_frame` (as GraspIt! and
    :func:`prehensile.metrics.pyramid_wrenches` build them). Planar contacts: the two exact
    sector edges n ± μ t. Soft fingers: the k force edges and the two torsion edges
    n ± (μ_t) e_m, vertices of a polytope inscribed in the elliptic cone. Frictionless: n̄.
    """
    if model == "frictionless":
        return np.ones((1, 1))
    n = axis[:dim]
    if dim == 2:
        t = np.array([-n[1], n[0]])
        return np.array([n + friction * t, n - friction * t])
    frame = normal_frame(n)
    phi = 2.0 * np.pi * np.arange(edges) / edges
    force = n[None, :] + friction * (
        np.cos(phi)[:, None] * frame[:, 0] + np.sin(phi)[:, None] * frame[:, 1]
    )
    if model != "soft_finger":
        return np.asarray(force, dtype=float)
    out = np.zeros((edges + 2, 4))
    out[:edges, :3] = force
    out[edges:, :3] = n
    # weight = μ/μ_t, so the torsion vertex of the ellipse is m_n = ±μ_t = ±μ/weight
    out[edges, 3] = friction / weight
    out[edges + 1, 3] = -friction / weight
    return out


def _pyramid(problem: ForceClosureProblem, edges: int) -> ForceClosureResult:
    """Prehensility with inscribed k-edge pyramids: one LP solved with ProxQP.

    Variables (y, λ, t): maximise t subject to E_i y = Σ_j λ_ij e_ij (every contact force a
    combination of its pyramid's edges), Σ λ = 1 (Σ f_n = 1, since n̄ᵀe = 1), λ_ij ≥ t. It is
    feasible whenever some internal force has Σ f_n ≠ 0 (checked first) and bounded, since
    t ≤ min λ ≤ 1/L. The pyramid is prehensile iff t* > 0. An inscribed pyramid is inside
    the cone, so a "prehensile" y is a valid certificate for the true cones; "not
    prehensile" holds for the pyramids only and carries no certificate for the cones.
    """
    if int(edges) != edges or edges < (2 if problem.dim == 2 else 3):
        raise InvalidInputError(f"a friction pyramid needs at least 3 edges, got {edges}")
    data = problem.contact_data(0)
    E = problem.E[0]
    m, h = E.shape
    blocks = []
    for i in range(len(problem.slices)):
        mu = float(data.friction[i])
        w = float(data.weights[i][-1])
        blocks.append(
            pyramid_edges(data.axes[i], problem.models[i], mu, w, int(edges), problem.dim)
        )
    L = sum(b.shape[0] for b in blocks)
    nvar = h + L + 1
    A_eq = np.zeros((m + 1, nvar))
    A_eq[:m, :h] = E
    col = h
    for sl, b in zip(problem.slices, blocks, strict=True):
        A_eq[sl, col : col + b.shape[0]] = -b.T
        col += b.shape[0]
    A_eq[m, h : h + L] = 1.0
    b_eq = np.zeros(m + 1)
    b_eq[m] = 1.0
    C = np.zeros((L, nvar))
    C[:, h : h + L] = np.eye(L)
    C[:, -1] = -1.0
    ub = np.full(nvar, np.inf)
    ub[-1] = 1.0
    cost = np.zeros(nvar)
    cost[-1] = -1.0
    zero_mu = any(
        mdl != "frictionless" and data.friction[i] <= 0 for i, mdl in enumerate(problem.models)
    )
    feasible = h > 0 and np.linalg.norm(problem.cones.N[0].sum(axis=0)) > 0
    t_star = -np.inf
    y = np.zeros(h)
    if feasible and not zero_mu:
        lp = solve_lp(cost, A_eq, b_eq, C, np.zeros(L), None, None, ub)
        if not lp.success:
            lp = solve_lp(cost, A_eq, b_eq, C, np.zeros(L), None, None, ub, settings=_LP_RETRY)
        if not lp.success:
            raise SolverError(f"the pyramid LP did not solve ({lp.status.value})")
        t_star = float(lp.x[-1])
        y = lp.x[:h]
    p = E @ y
    lower = primal_bound(data, p) if t_star > 0 else -np.inf
    prehensile = t_star > CERTIFICATE_TOL and lower > CERTIFICATE_TOL
    status: Status = "prehensile" if prehensile else "not_prehensile"
    forces = tuple(p[sl].copy() for sl in problem.slices)
    sigma = _friction_margins(data, forces)
    full = bool(problem.full_rank[0])
    reason = None
    if not prehensile:
        reason = (
            f"no internal force inside the inscribed {int(edges)}-edge pyramids (pyramid LP "
            f"t* = {t_star:.3g}); the exact cones may still admit one: use method='exact'"
        )
    elif not full:
        reason = "prehensile but G is rank-deficient: not force closure (Corollary 1)"
    return ForceClosureResult(
        status=status,
        is_prehensile=prehensile,
        is_force_closure=prehensile and full,
        full_rank=full,
        y=y,
        contact_forces=forces,
        friction_margins=sigma,
        dual=None,
        margin_bounds=(lower, np.inf),
        iterations=0,
        V=float("nan"),
        reason=reason,
        method="pyramid",
        _data=data,
    )


# ====================================================================== helpers


def _warm_start(problem: ForceClosureProblem, y0: Any) -> FloatArray | None:
    """y0 checked, or a previous result's forces projected onto this grasp's E.

    None when that projection is zero: the caller's default start applies.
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


def _per_contact(value: float | ArrayLike, B: int, n: int, name: str) -> FloatArray:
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


def _check_params(
    kappa: float, max_iterations: int, step: float, decrement_rtol: float, margin_tol: float
) -> None:
    for name, value in (("kappa", kappa), ("step", step), ("decrement_rtol", decrement_rtol)):
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} = {value} must be finite and > 0")
    if not (math.isfinite(margin_tol) and margin_tol >= 0):
        raise InvalidInputError(f"margin_tol = {margin_tol} must be finite and >= 0")
    if int(max_iterations) != max_iterations or max_iterations < 0:
        raise InvalidInputError(f"max_iterations = {max_iterations} must be an integer >= 0")


def _finite(value: float) -> float | None:
    v = float(value)
    return v if np.isfinite(v) else None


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


def _rank_tol(G: FloatArray) -> float:
    s = np.linalg.svd(G, compute_uv=False)
    return float(RANK_RTOL * max(s[0] if s.size else 0.0, np.finfo(float).tiny))
