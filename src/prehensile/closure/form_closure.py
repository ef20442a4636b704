"""Form closure, partial form closure and the free-motion cone (the paper's Section 2).

Everything here works on the constraint matrix A = GN (d x n): column i is the wrench
(n_i; c_i × n_i) of a unit normal force at contact i, d = 6 in space and 3 in the plane, so
the contact constraints of Eq. (4) read Aᵀu ≥ 0 for an object motion u = (v; ω), v the
velocity of the point moments are taken about (the world origin, or a grasp's
``object_origin``) and ω the angular velocity (in the plane u = (v_x, v_y, ω)). Every
function also takes a :class:`~prehensile.Grasp`, read as frictionless contacts through
:func:`~prehensile.constraint_matrix` (which normalises non-unit normals and refuses zero or
non-finite ones). A plain matrix is used as given: its columns are not normalised, which
leaves every verdict and cone unchanged (they are invariant under positive column scaling)
but changes the margin.

* :func:`form_closure` — Definition 1 via Proposition 2 (Lakshminarayana): form closure iff
  A has full row rank and A x = 0 for some x > 0. Decided by one always-feasible, bounded LP,
  solved exactly on its optimal basis (a few simplex pivots on d rows) or, where that does
  not check out, with ProxQP; the certificate is that x, or else a free motion u ≠ 0 with
  Aᵀu ≥ 0 (a feasible point of Eq. 5).
* :func:`partial_form_closure` — Definition 2 / Eq. (6) for the motions in a subspace.
* :func:`free_motion_cone` — the free subset U_f = {u : Aᵀu ≥ 0} (Proposition 5): its
  lineality space N(Aᵀ) (Proposition 3) and its convex basis CB(U_f) by Algorithm 1, with
  the accessibility classification of Definition 3 / Proposition 6.
"""

from __future__ import annotations

import itertools
import math
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from ..numerics.lp import LPResult, LPStatus
from ..numerics.proxqp import RawSolution, RowLP, SolverSettings, solve_lp
from ..numerics.simplex import solve_standard_lp
from ..errors import InvalidInputError, SolverError
from ..model.grasp import Grasp
from ..model.grasp_matrix import constraint_matrix
from ..model.internal_forces import RANK_RTOL

#: A margin (n · min x for the best x > 0, Σx = 1, with A x = 0) at or below this value
#: counts as "not form closure": the grasp is on the boundary to within round-off.
MARGIN_TOL = 1e-9
#: Relative tolerance of certificate checks: ‖A x‖ ≤ tol‖A‖‖x‖ for a null vector, and
#: Aᵀu ≥ −tol‖A‖‖u‖ for a free motion (‖·‖ the 2-norm). Ten times ``RANK_RTOL``, so that a
#: singular vector of a singular value counted as zero passes as a free motion.
CERTIFICATE_TOL = 1e-8
#: The margin LP's answer is accepted when the weak-duality bound from its multipliers
#: exceeds the margin achieved by its x by at most this (both in margin units, n·t): the
#: reported margin is then within this of the LP optimum.
MARGIN_GAP_TOL = 1e-6
#: In Algorithm 1, |a_iᵀw| ≤ CONE_TOL‖a_i‖ (w a unit vector) counts as "constraint i active".
CONE_TOL = 1e-9
#: Algorithm 1 refuses to enumerate more than this many (d−h−1)-subsets of contacts.
MAX_INTERSECTIONS = 5_000_000
#: A free motion computed from LP multipliers is cleaned by making the constraints with
#: aᵢᵀu ≤ PURIFY_RTOL · max_j aⱼᵀu exactly active (projection onto their common nullspace).
PURIFY_RTOL = 1e-6

# subsets per vectorised batch in Algorithm 1 (bounds memory to a few tens of MB)
_CHUNK = 16_384

# a small starting penalty and a faster tolerance schedule: 15 % fewer inner, 45 % fewer
# outer ProxQP iterations on these LPs (400 random contact sets, 7–30 contacts, all solved
# either way)
_LP_SETTINGS = SolverSettings(initial_mu_in=1e-3, bcl_beta=0.5)
# if ProxQP's answer fails the recheck: the defaults, tighter, then tighter and
# preconditioned
_LP_RETRIES = (
    SolverSettings(),
    SolverSettings(eps=_LP_SETTINGS.eps / 10, residual_factor=1000.0),
    SolverSettings(eps=_LP_SETTINGS.eps / 100, residual_factor=10_000.0, preconditioner=True),
)


# ====================================================================== results


@dataclass(frozen=True, eq=False)
class FormClosureResult:
    """Verdict of :func:`form_closure` or :func:`partial_form_closure`, with its certificate.

    Attributes:
        is_form_closure: True when every motion (in the subspace, for partial closure)
            violates a contact constraint.
        margin: n · min_i x_i for the best x > 0 with A x = 0 and Σx = 1 (1 when the uniform
            x = 1/n balances; in (0, 1] for a form closure). 0 when not form closure. It
            depends only on N(A), hence is invariant under rigid motions of all contacts,
            the choice of the moment origin and the length unit.
        rank: Rank of A (of UᵀA for partial closure).
        certificate: For a form closure, x > 0 with A x = 0 (UᵀA x = 0), scaled to Σx = 1
            (Proposition 2). Otherwise a unit free motion u ≠ 0 (in span U) with Aᵀu ≥ 0:
            no constraint is violated, so u escapes (Definition 1, Eq. 5).
        reason: One sentence saying why, with the proposition that decides it.
        A: The constraint matrix the verdict is about (d x n).
        subspace: Orthonormal basis (d x m) of the motions considered, or None for all of
            R^d (plain form closure).
        reuleaux_somov: When n < m + 1 contacts decide the answer alone (Propositions 1
            and 4), the note saying so; None otherwise.
        marginal: True when the LP optimum sits at the boundary to within the tolerances
            and no clean free motion could be extracted: the verdict "not form closure" is
            then numerical, and :meth:`check` may fail on the certificate.
        lp: Diagnostics of the margin LP's solve, in its variables (y, t) and multipliers
            (``solver_status`` says which solve: ``NULLSPACE_LINE``,
            ``SIMPLEX_OPTIMAL_BASIS`` or ProxQP's status); None when no LP was needed.
    """

    is_form_closure: bool
    margin: float
    rank: int
    certificate: NDArray[np.float64]
    reason: str
    A: NDArray[np.float64] = field(repr=False)
    subspace: NDArray[np.float64] | None = field(default=None, repr=False)
    reuleaux_somov: str | None = None
    marginal: bool = False
    lp: LPResult | None = field(default=None, repr=False)

    @property
    def d(self) -> int:
        """Dimension of the object's motion space (6, or 3 in the plane)."""
        return int(self.A.shape[0])

    @property
    def n(self) -> int:
        """Number of contact constraints."""
        return int(self.A.shape[1])

    @property
    def null_vector(self) -> NDArray[np.float64] | None:
        """The strictly positive x with A x = 0 of a form closure, else None."""
        return self.certificate if self.is_form_closure else None

    @property
    def free_motion(self) -> NDArray[np.float64] | None:
        """The free motion u (Aᵀu ≥ 0, u ≠ 0) disproving form closure, else None."""
        return None if self.is_form_closure else self.certificate

    def check(self, tol: float = CERTIFICATE_TOL, rank_rtol: float = RANK_RTOL) -> bool:
        """Verify the certificate from ``A`` (and ``subspace``) alone, without any solver.

        For a form closure: B = A (or UᵀA) has full row rank, x > 0, ‖B x‖ ≤ tol‖B‖‖x‖, and
        min x exceeds ‖B x‖/σ_min(B), so that the exact projection of x onto N(B) is still
        strictly positive. Otherwise: u is finite, non-zero, in span U for partial closure,
        and Aᵀu ≥ −tol‖A‖‖u‖.

        Args:
            tol: Relative tolerance, see :data:`CERTIFICATE_TOL`.
            rank_rtol: Relative singular-value threshold for the rank of B.

        Returns:
            True when the certificate proves the verdict.
        """
        if self.is_form_closure:
            B = self.A if self.subspace is None else self.subspace.T @ self.A
            return check_null_vector(B, self.certificate, tol, rank_rtol, _norm2(self.A))
        return check_free_motion(self.A, self.certificate, tol, self.subspace)


@dataclass(frozen=True, eq=False)
class FreeMotionCone:
    """The free subset U_f = {u ∈ R^d : Aᵀu ≥ 0} of object motions (Proposition 5).

    U_f = lineality ⊕ cone(rays): the largest subspace in U_f (Proposition 3) plus the
    pointed cone generated by ``rays``, which lie in the orthogonal complement of the
    lineality space. The paper's convex basis CB(U_f) is :attr:`convex_basis`.

    Attributes:
        lineality: Orthonormal basis (d x h) of N(Aᵀ), the motions that touch no constraint.
        rays: Unit extreme rays (d x k) of the pointed part, orthogonal to ``lineality``;
            minimal: none is a positive combination of the others.
        is_accessible: Definition 3, A.D.: U_f ≠ {0}, some non-zero motion is free (the
            negation of form closure).
        is_strongly_accessible: Definition 3, S.A.D.: U_f has interior points, i.e. CB(U_f)
            spans R^d (Proposition 6).
        rank: Rank of A (d − h).
        intersections: Number of constraint-hyperplane intersections Algorithm 1 formed.
        A: The constraint matrix (d x n).
    """

    lineality: NDArray[np.float64]
    rays: NDArray[np.float64]
    is_accessible: bool
    is_strongly_accessible: bool
    rank: int
    intersections: int
    A: NDArray[np.float64] = field(repr=False)

    @property
    def d(self) -> int:
        """Dimension of the motion space."""
        return int(self.A.shape[0])

    @property
    def n(self) -> int:
        """Number of contact constraints."""
        return int(self.A.shape[1])

    @property
    def h(self) -> int:
        """Dimension of the lineality space N(Aᵀ)."""
        return int(self.lineality.shape[1])

    @property
    def convex_basis(self) -> NDArray[np.float64]:
        """CB(U_f) as in Algorithm 1: [W, −W, rays], with W the lineality basis (d x (2h+k))."""
        return np.hstack([self.lineality, -self.lineality, self.rays])

    @property
    def dimension(self) -> int:
        """Dimension of span CB(U_f) (d exactly when S.A.D., Proposition 6)."""
        return self.h + (_rank(self.rays, RANK_RTOL) if self.rays.size else 0)

    def contains(self, u: ArrayLike, tol: float = CERTIFICATE_TOL) -> bool:
        """Whether the motion u is free: Aᵀu ≥ −tol‖A‖‖u‖."""
        return check_free_motion(self.A, np.asarray(u, dtype=float), tol, allow_zero=True)

    def check(self, tol: float = CERTIFICATE_TOL, rank_rtol: float = RANK_RTOL) -> bool:
        """Verify the cone from ``A`` alone: every generator free, every ray extreme.

        Checks that ``lineality`` is an orthonormal basis of N(Aᵀ) (its dimension d − rank A
        and ‖Aᵀ W‖ small), that each ray is a unit vector orthogonal to it with Aᵀr ≥ 0,
        that the active constraints of each ray have rank rank(A) − 1 (an extreme ray), that
        no two rays coincide, and that the A.D. / S.A.D. flags follow from them.

        Args:
            tol: Relative tolerance, see :data:`CERTIFICATE_TOL`.
            rank_rtol: Relative singular-value threshold for ranks.

        Returns:
            True when all of the above hold.
        """
        A, W, R = self.A, self.lineality, self.rays
        d = self.d
        scale = max(_norm2(A), np.finfo(float).tiny)
        rank = _rank(A, rank_rtol)
        if W.shape != (d, d - rank) or R.shape[0] != d:
            return False
        if W.size and (
            not np.allclose(W.T @ W, np.eye(W.shape[1]), atol=tol)
            or np.abs(A.T @ W).max(initial=0.0) > tol * scale
        ):
            return False
        if R.shape[1] == 0:
            rays_ok = True
        else:
            if not np.allclose(np.linalg.norm(R, axis=0), 1.0, atol=tol):
                return False
            if W.size and np.abs(W.T @ R).max() > tol:
                return False
            S = A.T @ R
            if S.min() < -tol * scale:
                return False
            col = np.maximum(np.linalg.norm(A, axis=0), np.finfo(float).tiny)
            active = np.abs(S) <= tol * col[:, None]
            for j in range(R.shape[1]):
                if _rank(A[:, active[:, j]], rank_rtol) != rank - 1:
                    return False
            gram = R.T @ R - np.eye(R.shape[1])
            rays_ok = bool(gram.max(initial=-1.0) < 1.0 - tol)
        accessible = W.shape[1] > 0 or R.shape[1] > 0
        strongly = W.shape[1] + (_rank(R, rank_rtol) if R.size else 0) == d
        return (
            rays_ok and accessible == self.is_accessible and strongly == self.is_strongly_accessible
        )


# ====================================================================== public functions


def form_closure(
    A_or_grasp: ArrayLike | Grasp,
    *,
    margin_tol: float = MARGIN_TOL,
    rank_rtol: float = RANK_RTOL,
    certificate_tol: float = CERTIFICATE_TOL,
) -> FormClosureResult:
    """Form-closure test of Definition 1, decided by Proposition 2 with one LP.

    The contacts are form closure iff A = GN has full row rank d and A x = 0 for some
    x > 0. With Z an orthonormal basis of N(A) (from the SVD that also gives the rank), the
    LP is::

        maximise t  over (y, t)   subject to   Z y ≥ t·1,   1ᵀZ y ≤ 1

    always feasible (y = 0, t = 0, so t* ≥ 0) and bounded (t ≤ 1ᵀZy/n ≤ 1/n), so no
    infeasibility detection is needed: the optimum t* > 0 iff a positive null vector x = Z y
    exists, and margin = n t*. The LP is first solved exactly: in closed form when N(A) is a
    line (n = d + 1), else by a dense simplex on its equivalent d-row standard form (min 1ᵀs
    s.t. A s = −A·1, s ≥ 0, t* = 1/(n + OPT)) started from the largest entries of the
    projection of 1 onto N(A). That answer is accepted only when a weak-duality bound from its
    own multipliers confirms the margin (:data:`MARGIN_GAP_TOL`) and its certificate checks
    (a null vector x > 0, or a Farkas ray that is a free motion); otherwise ProxQP solves the
    LP, accepted on the same bound, else re-solved with the full residual recheck. When
    t* = 0 the LP multipliers of Z y ≥ t·1 are Aᵀu for a free motion u (LP duality), which
    is the certificate. Fewer than d + 1 contacts (Proposition 1, Reuleaux–Somov) or a
    rank-deficient A decide the answer without an LP.

    Args:
        A_or_grasp: The d x n constraint matrix GN (d = 6, or 3 for planar contacts), or a
            :class:`~prehensile.Grasp` (its contacts read as frictionless).
        margin_tol: Margins at or below this count as not form closure (:data:`MARGIN_TOL`).
        rank_rtol: Singular values below rank_rtol·σ_max count as zero.
        certificate_tol: Tolerance of the certificate checks (:data:`CERTIFICATE_TOL`).

    Returns:
        The :class:`FormClosureResult`; its ``check()`` verifies the certificate.

    Raises:
        InvalidInputError: if A is not a finite 2-D matrix.
        SolverError: if ProxQP fails to solve the LP to the rechecked tolerance, also after
            two retries with tighter settings: the verdict is then undecided.
    """
    A = as_constraint_matrix(A_or_grasp)
    return _closure(A, None, margin_tol, rank_rtol, certificate_tol)


def partial_form_closure(
    A_or_grasp: ArrayLike | Grasp,
    U: ArrayLike,
    *,
    margin_tol: float = MARGIN_TOL,
    rank_rtol: float = RANK_RTOL,
    certificate_tol: float = CERTIFICATE_TOL,
) -> FormClosureResult:
    """Partial form closure (Definition 2) with respect to the subspace spanned by U.

    Every motion u = U v ≠ 0 must violate a constraint, i.e. no v ≠ 0 with AᵀU v ≥ 0
    (Eq. 6). With U orthonormalised this is the form closure of UᵀA in R^m (m = rank U),
    decided as in :func:`form_closure`; at least m + 1 contacts are needed (Proposition 4).

    Args:
        A_or_grasp: The d x n constraint matrix, or a :class:`~prehensile.Grasp`.
        U: d x m matrix whose columns span the motions to restrain (or one d-vector).
        margin_tol: See :func:`form_closure`.
        rank_rtol: See :func:`form_closure`; also decides the rank of U.
        certificate_tol: See :func:`form_closure`.

    Returns:
        The :class:`FormClosureResult`; ``subspace`` holds the orthonormalised U, the
        certificate is x > 0 with UᵀA x = 0, or a free motion u ∈ span U with Aᵀu ≥ 0.

    Raises:
        InvalidInputError: if A or U is malformed, or U spans only the zero motion.
        SolverError: see :func:`form_closure`.
    """
    A = as_constraint_matrix(A_or_grasp)
    d = A.shape[0]
    try:
        U_arr = np.array(U, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError("U is not a matrix of numbers") from exc
    if U_arr.ndim == 1:
        U_arr = U_arr[:, None]
    if U_arr.ndim != 2 or U_arr.shape[0] != d:
        raise InvalidInputError(f"U must be {d} x m (one motion per column), got {U_arr.shape}")
    if not np.all(np.isfinite(U_arr)):
        raise InvalidInputError("U has non-finite entries")
    basis = _range_basis(U_arr, rank_rtol)
    if basis.shape[1] == 0:
        raise InvalidInputError("U spans only the zero motion; give at least one direction")
    return _closure(A, basis, margin_tol, rank_rtol, certificate_tol)


def free_motion_cone(
    A_or_grasp: ArrayLike | Grasp,
    *,
    tol: float = CONE_TOL,
    rank_rtol: float = RANK_RTOL,
    max_intersections: int = MAX_INTERSECTIONS,
) -> FreeMotionCone:
    """The free-motion cone U_f and its convex basis CB(U_f) by the paper's Algorithm 1.

    Let h = d − rank A and W = N(Aᵀ) (the lineality, Proposition 3); W_i is the nullspace
    of the i-th constraint aᵢᵀ.

    * Full rank (h = 0): intersect the W_i d − 1 at a time; each intersection gives one
      vector w (several, a basis, when the d − 1 constraints are dependent).
    * Rank deficient (0 < h < d − 1): intersect the W_i d − h − 1 at a time; every
      intersection contains W, and its vectors outside W are taken (computed in
      coordinates of W⊥, where the constraints have full rank d − h: the full-rank case in
      d − h dimensions).
    * Limit case h = d − 1: the intersection vectors are replaced by the constraints
      themselves, w = aᵢ = Gᵀnᵢ.

    Then each w is kept if Aᵀw ≥ 0, negated if Aᵀw ≤ 0, and discarded otherwise; of the
    survivors only the extreme ones are kept — the vertices of their convex hull, here
    recognised exactly: w is an extreme ray of the pointed cone iff the constraints active
    at w have rank d − h − 1 (duplicates share their active set and are merged). CB(U_f) is
    these rays together with ±(a basis of W).

    Cost: C(n, d − h − 1) intersections, each a small QR, done in vectorised batches of
    16384, some 3–4 µs each: C(20, 5) = 15 504 for 20 contacts in space (about 50 ms),
    C(30, 5) = 142 506 for 30 (about 0.4 s), C(40, 5) = 658 008 for 40 (about 3 s); in the plane
    C(n, 2) stays small for any n. Beyond ``max_intersections`` it refuses. A double-
    description method (e.g. cdd) is much faster for many contacts; Algorithm 1 is kept
    here because it is the paper's.

    Args:
        A_or_grasp: The d x n constraint matrix, or a :class:`~prehensile.Grasp`.
        tol: |aᵢᵀw| ≤ tol‖aᵢ‖ (w unit) counts as active, see :data:`CONE_TOL`.
        rank_rtol: Singular values below rank_rtol·σ_max count as zero.
        max_intersections: Largest C(n, d − h − 1) accepted.

    Returns:
        The :class:`FreeMotionCone`.

    Raises:
        InvalidInputError: if A is malformed or the enumeration would exceed
            ``max_intersections``.
    """
    A = as_constraint_matrix(A_or_grasp)
    d, n = A.shape
    if n == 0 or not np.any(A):
        return FreeMotionCone(np.eye(d), np.zeros((d, 0)), True, True, 0, 0, A)
    Uf, s, _ = np.linalg.svd(A)
    r = int(np.sum(s > rank_rtol * s[0]))
    lineality = _canonical_signs(Uf[:, r:].copy())  # Proposition 3: N(Aᵀ)
    Q = Uf[:, :r]  # orthonormal basis of W⊥ = R(A)
    B = Q.T @ A  # the constraints in W⊥ coordinates: aᵢᵀu = bᵢᵀ(Qᵀu)
    k = r - 1  # constraints per intersection: d − h − 1
    if k == 0:
        # limit case h = d − 1: the candidates are the constraints themselves
        candidates = _sign_test(B, B.T.copy(), tol)
        count = n
    else:
        count = math.comb(n, k)
        if count > max_intersections:
            raise InvalidInputError(
                f"Algorithm 1 would form C({n}, {k}) = {count} intersections, more than "
                f"max_intersections = {max_intersections}; raise the limit or use fewer contacts"
            )
        candidates = np.vstack([_sign_test(B, w, tol) for w in _intersections(B, k, rank_rtol)])
    rays_w = _minimal(B, candidates, tol, rank_rtol)
    rays = _sorted_columns(Q @ rays_w.T) if rays_w.size else np.zeros((d, 0))
    h = d - r
    accessible = h > 0 or rays.shape[1] > 0
    strongly = h + (_rank(rays, rank_rtol) if rays.size else 0) == d
    return FreeMotionCone(lineality, rays, accessible, strongly, r, count, A)


# ====================================================================== certificates


def check_null_vector(
    B: NDArray[np.float64],
    x: NDArray[np.float64],
    tol: float = CERTIFICATE_TOL,
    rank_rtol: float = RANK_RTOL,
    scale: float | None = None,
) -> bool:
    """Whether x proves form closure of B (m x n): full row rank, x > 0, B x ≈ 0.

    The residual must be small (‖B x‖ ≤ tol‖B‖‖x‖) and smaller than min x · σ_min(B), so
    the exact null vector x − B⁺(B x) is still strictly positive.

    Args:
        B: The constraint matrix (or UᵀA for partial closure).
        x: The candidate null vector.
        tol: Relative residual tolerance.
        rank_rtol: Relative singular-value threshold of the rank test.
        scale: Reference for the rank test, σ_max(B) if None; for partial closure pass
            ‖A‖, so that a B = UᵀA that is zero to round-off does not count as full rank.

    Returns:
        True when x is a valid certificate.
    """
    if B.size == 0:
        return False
    s = np.asarray(np.linalg.svd(B, compute_uv=False), dtype=np.float64)
    return _null_vector_ok(B, x, s, tol, rank_rtol, scale)


def _null_vector_ok(
    B: NDArray[np.float64],
    x: NDArray[np.float64],
    s: NDArray[np.float64],
    tol: float,
    rank_rtol: float,
    scale: float | None,
) -> bool:
    """:func:`check_null_vector` given the singular values s of B."""
    m, n = B.shape
    x = np.asarray(x, dtype=float)
    if x.shape != (n,) or not np.isfinite(x).all() or m == 0 or n == 0:
        return False
    ref = max(s[0], scale or 0.0)
    if s.size < m or s[m - 1] <= rank_rtol * ref:
        return False
    Bx = B @ x
    residual = math.sqrt(float(Bx @ Bx))
    xmin = float(x.min())
    return (
        xmin > 0 and residual <= tol * s[0] * math.sqrt(float(x @ x)) and residual < xmin * s[m - 1]
    )


def check_free_motion(
    A: NDArray[np.float64],
    u: NDArray[np.float64],
    tol: float = CERTIFICATE_TOL,
    subspace: NDArray[np.float64] | None = None,
    allow_zero: bool = False,
) -> bool:
    """Whether u is a free motion of A: u ≠ 0 and Aᵀu ≥ −tol‖A‖‖u‖ (Eq. 4 holds).

    Args:
        A: The d x n constraint matrix.
        u: The candidate motion (length d).
        tol: Relative tolerance.
        subspace: If given (d x m, orthonormal), u must also lie in its span.
        allow_zero: Accept u = 0 (used by :meth:`FreeMotionCone.contains`).

    Returns:
        True when u satisfies every contact constraint.
    """
    d = A.shape[0]
    u = np.asarray(u, dtype=float)
    if u.shape != (d,) or not np.isfinite(u).all():
        return False
    norm = math.sqrt(float(u @ u))
    if norm == 0.0:
        return allow_zero
    if subspace is not None and np.linalg.norm(u - subspace @ (subspace.T @ u)) > tol * norm:
        return False
    if A.shape[1] == 0:
        return True
    return bool((A.T @ u).min() >= -tol * _norm2(A) * norm)


# ====================================================================== helpers


def as_constraint_matrix(A_or_grasp: ArrayLike | Grasp) -> NDArray[np.float64]:
    """The d x n constraint matrix of a :class:`~prehensile.Grasp`, or a checked copy of A.

    Raises:
        InvalidInputError: if A is not a 2-D matrix of finite numbers with at least one row.
    """
    if isinstance(A_or_grasp, Grasp):
        return constraint_matrix(A_or_grasp)
    try:
        A = np.array(A_or_grasp, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            "the constraint matrix A is not a matrix of numbers (give GN, d x n, or a Grasp)"
        ) from exc
    if A.ndim != 2 or A.shape[0] == 0:
        raise InvalidInputError(
            f"the constraint matrix A must be d x n (d = 6, or 3 in the plane), got shape {A.shape}"
        )
    if not np.isfinite(A).all():
        i, j = (int(v) for v in np.argwhere(~np.isfinite(A))[0])
        raise InvalidInputError(f"A[{i}, {j}] = {A[i, j]} is not finite (contact {j})")
    return A


def _closure(
    A: NDArray[np.float64],
    basis: NDArray[np.float64] | None,
    margin_tol: float,
    rank_rtol: float,
    certificate_tol: float,
) -> FormClosureResult:
    """Form closure of B = A (basis None) or B = UᵀA, certificates mapped back to R^d."""
    B = A if basis is None else basis.T @ A
    m, n = B.shape
    what = "form closure" if basis is None else f"partial form closure in the {m}-D subspace U"
    prop = "Proposition 1" if basis is None else "Proposition 4"
    lhs = "A" if basis is None else "UᵀA"
    note = None
    if n < m + 1:
        note = (
            f"{prop} (Reuleaux–Somov): {n} contact{'s' if n != 1 else ''} < "
            f"{'d' if basis is None else 'm'} + 1 = {m + 1}, too few to form-restrain"
        )

    def lift(v: NDArray[np.float64]) -> NDArray[np.float64]:
        u = v if basis is None else basis @ v
        return u / math.sqrt(float(u @ u))

    def not_closed(
        v: NDArray[np.float64],
        rank: int,
        reason: str,
        marginal: bool = False,
        lp: LPResult | None = None,
    ) -> FormClosureResult:
        return FormClosureResult(False, 0.0, rank, lift(v), reason, A, basis, note, marginal, lp)

    if n == 0:
        e = np.zeros(m)
        e[0] = 1.0
        return not_closed(e, 0, f"no contacts: every motion is free, not {what}")
    Uf, s, Vt = _svd(B)
    # rank relative to ‖A‖: a UᵀA that is zero to round-off has rank 0, not 1
    ref = float(s[0]) if basis is None else max(float(s[0]), _norm2(A))
    r = int((s > rank_rtol * ref).sum()) if ref > 0 else 0
    if r < m:
        # Proposition 3: N(Bᵀ) is free, both ways (and Proposition 2 needs full row rank)
        reason = (
            f"rank {r} < {m}: the {m - r}-dimensional subspace N(Aᵀ"
            f"{'' if basis is None else 'U'}) of motions is free (Proposition 3), not {what}"
        )
        if note:
            reason = f"{note}; {reason}"
        return not_closed(Uf[:, -1], r, reason)
    if n == m:
        # the proof of Proposition 1: Bᵀ is invertible, u = B⁻ᵀ·1 has Bᵀu = 1 > 0
        v0 = np.asarray(np.linalg.solve(B.T, np.ones(m)), dtype=np.float64)
        inverse = "A⁻ᵀ" if basis is None else "U (UᵀA)⁻ᵀ"
        return not_closed(v0, r, f"{note}; the motion u = {inverse}·1 violates no constraint")

    Z = Vt[r:].T  # orthonormal basis of N(B)
    found = _basis_margin(B, Z, s, margin_tol, certificate_tol, rank_rtol, ref)
    if found is not None and found[2] is not None:
        return not_closed(found[2], r, _no_null_vector(lhs, basis), lp=found[0])
    lp, x = found[:2] if found is not None else _margin_lp(Z)
    total = float(x.sum())
    margin = n * float(x.min()) / total if total > 0 else 0.0
    if margin > margin_tol:
        x = x / total
        # a positive x from the basis solve has passed this check already
        if found is not None or _null_vector_ok(B, x, s, certificate_tol, rank_rtol, ref):
            return FormClosureResult(
                True,
                margin,
                r,
                x,
                f"{what}: full row rank {m} and x > 0 with {lhs} x = 0 (Proposition 2), "
                f"margin {margin:.3g}",
                A,
                basis,
                None,
                False,
                lp,
            )
    # not closed: the multipliers λ ≥ 0 of Z y ≥ t·1 satisfy Zᵀλ = 0, so λ = Bᵀv (duality)
    lam = np.maximum(-lp.z[:n], 0.0)
    inv: NDArray[np.float64] = Uf[:, :r] @ ((Vt[:r] @ lam) / s[:r])
    v: NDArray[np.float64] | None = _escape(B, inv, certificate_tol, ref)
    if v is None:
        v = _free_motion_lp(B, Uf[:, :r], s[:r], Vt[:r], certificate_tol, ref)
    if v is None:
        v = inv if np.linalg.norm(inv) > 0 else Uf[:, -1]
        return not_closed(
            v,
            r,
            f"marginal: the margin {margin:.3g} is within margin_tol = {margin_tol:g} of 0 "
            f"and no motion escapes by more than the tolerance; not {what} to within round-off",
            marginal=True,
            lp=lp,
        )
    return not_closed(v, r, _no_null_vector(lhs, basis), lp=lp)


def _no_null_vector(lhs: str, basis: NDArray[np.float64] | None) -> str:
    what = (
        "form closure"
        if basis is None
        else f"partial form closure in the {basis.shape[1]}-D subspace U"
    )
    return (
        f"no x > 0 with {lhs} x = 0: the free motion u satisfies "
        f"Aᵀu ≥ 0 (a feasible point of Eq. {'5' if basis is None else '6'}), not {what}"
    )


def _basis_margin(
    B: NDArray[np.float64],
    Z: NDArray[np.float64],
    s: NDArray[np.float64],
    margin_tol: float,
    tol: float,
    rank_rtol: float,
    scale: float,
) -> tuple[LPResult, NDArray[np.float64], NDArray[np.float64] | None] | None:
    """The margin LP solved exactly on its optimal basis, or None (then ProxQP solves it).

    With x = t(1 + s), s ≥ 0, the margin LP max t s.t. B x = 0, x ≥ t, Σx = 1 becomes the
    standard-form LP with only m rows::

        min 1ᵀs  s.t.  B s = −B·1,  s ≥ 0,      t* = 1 / (n + OPT),  margin = n t*,

    infeasible exactly when no x > 0 has B x = 0. :func:`solve_standard_lp` pivots to its
    optimal basis from a guess (the m largest entries of the projection Z Zᵀ1 of 1 onto
    N(B), those most likely above t), a few pivots for 20 contacts. Its answer is accepted
    only on checks independent of the pivoting, else None:

    * optimal basis: s ≥ 0, so x = (1 + s)/Σ(1 + s) > 0 achieves t = min x; the reduced
      costs r = 1 − Bᵀv, clipped at 0, are multipliers λ = r/Σr ≥ 0, ρ = 1/Σr of the
      margin LP, whose weak-duality bound (as in :func:`_certify_margin`) must exceed the
      achieved margin by at most :data:`MARGIN_GAP_TOL`; the margin must exceed
      ``margin_tol`` (borderline cases are left to ProxQP and the free-motion search) and
      x must pass :func:`check_null_vector` (so the caller need not check it again);
    * infeasible: the Farkas vector u must be a free motion (Bᵀu ≥ −tol·scale·‖u‖); the
      margin LP's optimum is then (y, t) = 0, with multipliers λ = max(Bᵀu, 0)/Σ, ρ = 0.

    Returns (result, x, u): the result in the margin LP's variables (y, t) and
    multipliers, like :func:`_margin_lp`'s; x the checked null vector (Σx = 1), or 0 when
    not closed; u the checked unit free motion when not closed, else None.
    """
    m, n = B.shape
    k = Z.shape[1]
    if k == 1:
        return _line_margin(B, Z[:, 0], s, margin_tol, tol, rank_rtol, scale)
    z1 = Z.sum(axis=0)  # Zᵀ1
    x0 = Z @ z1
    guess = np.argpartition(x0, n - m)[n - m :]
    rhs = -B.sum(axis=1)
    cost = np.ones(n)
    sol = solve_standard_lp(B, rhs, cost, guess)
    if sol.status is LPStatus.NOT_RUN:
        # the guessed columns are dependent (coincident or parallel contacts): take m
        # independent ones by column-pivoted QR, weighted towards large entries of x0
        order = np.argsort(-x0)
        weights = np.empty(n)
        weights[order] = 1.0 / np.arange(1, n + 1)
        qr = lapack.dgeqp3(B * weights)
        if qr[-1] != 0:
            return None
        sol = solve_standard_lp(B, rhs, cost, qr[1][:m] - 1)
    z = np.zeros(n + 1)
    if sol.status is LPStatus.SOLVED:
        x = sol.x
        if not float(x.min()) >= 0.0:  # written so that NaN fails too
            return None
        x += 1.0
        total = float(x.sum())
        x /= total
        r = np.maximum(sol.reduced_costs, 0.0)
        total_r = float(r.sum())
        if not total_r > 0.0:
            return None
        # λ = r/Σr, ρ = 1/Σr: t* ≤ (1 + ‖Zᵀr − Zᵀ1‖)/Σr, against t = min x = 1/total
        bound, residual, _ = _weak_duality_bound(Z, z1, r, 1.0)
        stationarity = residual / total_r
        gap = n * (bound - 1.0 / total)
        margin = n / total
        if not (gap <= MARGIN_GAP_TOL and margin > margin_tol):
            return None
        if not _null_vector_ok(B, x, s, tol, rank_rtol, scale):
            return None
        np.divide(r, -total_r, out=z[:n])
        z[n] = 1.0 / total_r
        primal = np.empty(k + 1)
        primal[:k] = x @ Z
        primal[k] = 1.0 / total
        free = None
    elif sol.status is LPStatus.PRIMAL_INFEASIBLE and sol.ray is not None:
        u = sol.ray
        norm = math.sqrt(float(u @ u))
        if not norm > 0.0:
            return None
        u /= norm
        g = u @ B
        if not float(g.min()) >= -tol * scale:  # a free motion, as check_free_motion asks
            return None
        np.maximum(g, 0.0, out=g)
        total_g = float(g.sum())
        if not total_g > 0.0:
            return None
        np.divide(g, -total_g, out=z[:n])
        bound, residual, _ = _weak_duality_bound(Z, z1, g, 0.0)  # ρ = 0
        stationarity = residual / total_g
        gap = n * bound  # against t = 0
        if not gap <= MARGIN_GAP_TOL:
            return None
        x = np.zeros(n)
        primal = np.zeros(k + 1)
        free = u
    else:
        return None
    result = _basis_result(
        primal, z, stationarity, max(gap, 0.0) / n, sol.pivots, "SIMPLEX_OPTIMAL_BASIS"
    )
    return result, x, free


def _line_margin(
    B: NDArray[np.float64],
    z: NDArray[np.float64],
    s: NDArray[np.float64],
    margin_tol: float,
    tol: float,
    rank_rtol: float,
    scale: float,
) -> tuple[LPResult, NDArray[np.float64], NDArray[np.float64] | None] | None:
    """:func:`_basis_margin` when N(B) is the line through z (n = m + 1): in closed form.

    The null vectors are y·z, so x = z/Σz (z oriented to Σz ≥ 0) is the only candidate:
    form closure iff it is positive, margin n·min x, with the margin LP's multipliers
    λ = e_i at the smallest entry i and ρ = x_i. Otherwise z has entries z_i > 0 ≥ z_j (or
    a zero one), and λ = (−z_j e_i + z_i e_j)/(z_i − z_j) ≥ 0 is orthogonal to z, so
    λ = Bᵀu for the free motion u = (BBᵀ)⁻¹Bλ (t* = 0 with multipliers λ, ρ = 0). The same
    checks as :func:`_basis_margin` apply; None when one fails or the case is borderline.
    """
    n = B.shape[1]
    total = float(z.sum())
    sign = 1.0
    if total < 0.0:
        z, total, sign = -z, -total, -1.0
    i = int(z.argmin())
    mult = np.zeros(n + 1)  # the margin LP's multipliers (ProxQP signs)
    if total > 0.0 and z[i] > 0.0:
        x = z / total
        margin = n * float(x[i])
        if not (margin > margin_tol and _null_vector_ok(B, x, s, tol, rank_rtol, scale)):
            return None
        mult[i] = -1.0
        mult[n] = float(x[i])
        result = _basis_result(np.array([sign / total, x[i]]), mult, 0.0, 0.0, 0, "NULLSPACE_LINE")
        return result, x, None
    j = int(z.argmax())
    lam = np.zeros(n)
    if z[i] == 0.0 or z[j] <= 0.0:
        lam[i] = 1.0
    else:
        lam[j] = -z[i] / (z[j] - z[i])
        lam[i] = z[j] / (z[j] - z[i])
    try:
        u = np.asarray(np.linalg.solve(B @ B.T, B @ lam), dtype=np.float64)
    except np.linalg.LinAlgError:
        return None
    free = _escape(B, u, tol, scale)
    if free is None:
        return None
    mult[:n] = -lam
    result = _basis_result(np.zeros(2), mult, abs(float(z @ lam)), 0.0, 0, "NULLSPACE_LINE")
    return result, np.zeros(n), free


def _basis_result(
    primal: NDArray[np.float64],
    z: NDArray[np.float64],
    stationarity: float,
    gap: float,
    pivots: int,
    name: str,
) -> LPResult:
    """The margin LP's :class:`LPResult` from an exact solve: (y, t) and multipliers z."""
    return LPResult(
        x=primal,
        status=LPStatus.SOLVED,
        objective=-float(primal[-1]),
        primal_residual=0.0,
        dual_residual=stationarity,
        duality_gap=gap,
        iterations=pivots,
        y=_EMPTY,
        z=z,
        z_bounds=_EMPTY,
        solver_status=name,
    )


def _margin_lp(Z: NDArray[np.float64]) -> tuple[LPResult, NDArray[np.float64]]:
    """Solve max t s.t. Z y ≥ t·1, 1ᵀZ y ≤ 1: feasible at 0, bounded (t ≤ 1ᵀZy/n ≤ 1/n).

    t ≥ 0 need not be imposed: (y, t) = (0, 0) is feasible, so t* ≥ 0 anyway. Returns the
    result and x = Z y. ProxQP's answer is accepted when it passes :func:`_certify_margin`
    (a weak-duality bound on its own multipliers); otherwise the LP is solved again through
    :func:`solve_lp` with its full residual recheck, at tighter settings.
    """
    n, k = Z.shape
    lp = _margin_rows(n, k)
    # rows: Z y − t ≥ 0 (n), 1ᵀZ y ≤ 1; only the Z blocks change from one problem of this
    # shape to the next
    C = lp.C
    C[:n, :k] = Z
    np.sum(Z, axis=0, out=C[n, :k])
    raw = lp.solve_unchecked()
    if raw.status is LPStatus.SOLVED:
        checked = _certify_margin(Z, C, raw)
        if checked is not None:
            return checked
    c, lo, up = _margin_data(n, k)
    for retry in _LP_RETRIES:
        result = solve_lp(c, C=C, l=lo, u=up, settings=retry, validate=False)
        if result.success:
            break
    if not result.success:
        raise SolverError(
            f"the form-closure LP did not solve (ProxQP {result.solver_status}, status "
            f"{result.status.value}, primal residual {result.primal_residual:.2g}, dual "
            f"residual {result.dual_residual:.2g}, gap {result.duality_gap:.2g}); the verdict "
            "is undecided"
        )
    return result, Z @ result.x[:k]


def _weak_duality_bound(
    Z: NDArray[np.float64], z1: NDArray[np.float64], lam: NDArray[np.float64], rho: float
) -> tuple[float, float, float]:
    """The margin LP's bound t* ≤ (ρ + ‖Zᵀ(λ − ρ1)‖)/Σλ for multipliers λ ≥ 0, ρ ≥ 0.

    Derived in :func:`_certify_margin`; λ and ρ may share any positive scale. ``z1`` is Zᵀ1.
    Returns the bound (inf unless Σλ > 0 and the residual is finite), the residual
    ‖Zᵀ(λ − ρ1)‖ and Σλ.
    """
    weight = float(lam.sum())
    d = lam @ Z
    if rho > 0:
        d -= rho * z1
    residual = math.sqrt(float(d @ d))
    if not (weight > 0 and math.isfinite(residual)):
        return math.inf, residual, weight
    return (rho + residual) / weight, residual, weight


def _certify_margin(
    Z: NDArray[np.float64], C: NDArray[np.float64], raw: RawSolution
) -> tuple[LPResult, NDArray[np.float64]] | None:
    """Check ProxQP's margin-LP answer by weak duality; the checked result, or None.

    The primal side is x = Z y itself: x/Σx is feasible with t = min x/Σx (when Σx > 0),
    so n·min x/Σx is an achieved margin. The dual side: with λ = max(−z_rows, 0) ≥ 0 and
    ρ = max(z_Σ, 0) ≥ 0, any feasible (y', t') with t' ≥ 0 (where the optimum lies) has
    x' = Z y' ≥ 0, Σx' ≤ 1, hence ‖y'‖ = ‖x'‖ ≤ 1 and

        t'·1ᵀλ ≤ λᵀZ y' = ρ·1ᵀZ y' + (Zᵀ(λ − ρ1))ᵀy' ≤ ρ + ‖Zᵀ(λ − ρ1)‖,

    an upper bound on t* whatever the accuracy of z. The answer is accepted when the
    margin bound n·t_up exceeds the achieved margin by at most :data:`MARGIN_GAP_TOL`.
    """
    n, k = Z.shape
    x = Z @ raw.x[:k]
    total = float(x.sum())
    xmin = float(x.min())
    achieved = xmin / total if total > 0 and xmin > 0 else 0.0
    z = raw.z
    lam = np.negative(z[:n])
    np.maximum(lam, 0.0, out=lam)
    rho = max(float(z[n]), 0.0)
    bound, stationarity, weight = _weak_duality_bound(Z, C[n, :k], lam, rho)  # C[n]: 1ᵀZ
    if not (weight > 0 and math.isfinite(stationarity) and math.isfinite(total)):
        return None
    gap = n * (bound - achieved)
    if not gap <= MARGIN_GAP_TOL:  # written so that NaN fails too
        return None
    t = float(raw.x[k])
    result = LPResult(
        x=raw.x,
        status=LPStatus.SOLVED,
        objective=-t,
        primal_residual=max(0.0, t - xmin, total - 1.0),
        dual_residual=max(stationarity, abs(weight - 1.0)),
        duality_gap=max(gap, 0.0) / n,
        iterations=raw.iterations,
        y=_EMPTY,
        z=z,
        z_bounds=_EMPTY,
        solver_status=raw.solver_status,
    )
    return result, x


_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


def _margin_data(
    n: int, k: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Cost and row bounds of the margin LP in k + 1 variables (y, t) with n + 1 rows."""
    lo = np.zeros(n + 1)
    lo[n] = -np.inf
    up = np.full(n + 1, np.inf)
    up[n] = 1.0
    c = np.zeros(k + 1)
    c[k] = -1.0
    return c, lo, up


class _MarginLPs(threading.local):
    """Per-thread :class:`RowLP` objects of the margin LP, one per shape (n, k)."""

    def __init__(self) -> None:
        self.by_shape: dict[tuple[int, int], RowLP] = {}


_MARGIN_LPS = _MarginLPs()
# shapes kept per thread (each holds a ProxQP object and a few small arrays)
_MARGIN_LP_CACHE = 64


def _margin_rows(n: int, k: int) -> RowLP:
    """The margin LP of shape (n, k), its constant column (−t) in place."""
    cache = _MARGIN_LPS.by_shape
    lp = cache.get((n, k))
    if lp is None:
        if len(cache) >= _MARGIN_LP_CACHE:
            cache.clear()
        c, lo, up = _margin_data(n, k)
        C = np.zeros((n + 1, k + 1))
        C[:n, k] = -1.0
        lp = cache[(n, k)] = RowLP(c, C, lo, up, _LP_SETTINGS)
    return lp


def _free_motion_lp(
    B: NDArray[np.float64],
    U_r: NDArray[np.float64],
    s_r: NDArray[np.float64],
    Vt_r: NDArray[np.float64],
    tol: float,
    scale: float,
) -> NDArray[np.float64] | None:
    """A free motion outside N(Bᵀ) by max 1ᵀBᵀv s.t. Bᵀv ≥ 0, in SVD coordinates, or None.

    With Bᵀv = V_r q (q = S_r U_rᵀ v): maximise 1ᵀV_r q subject to V_r q ≥ 0, −1 ≤ q ≤ 1,
    feasible at q = 0 and bounded. An optimum above tolerance gives v = U_r S_r⁻¹ q.
    """
    V_r = Vt_r.T
    r = V_r.shape[1]
    result = solve_lp(
        -V_r.sum(axis=0),
        C=V_r,
        l=np.zeros(V_r.shape[0]),
        lb=-np.ones(r),
        ub=np.ones(r),
        settings=_LP_SETTINGS,
        validate=False,
    )
    if not result.success or -result.objective <= tol:
        return None
    return _escape(B, U_r @ (result.x / s_r), tol, scale)


def _escape(
    B: NDArray[np.float64], v: NDArray[np.float64], tol: float, scale: float
) -> NDArray[np.float64] | None:
    """Return v as a checked unit free motion of B (Bᵀv ≥ −tol·scale), cleaned if need be."""
    norm = math.sqrt(float(v @ v))
    if not math.isfinite(norm) or norm == 0.0:
        return None
    u = v / norm
    if float((B.T @ u).min()) >= -tol * scale:
        return u
    u2 = _purify(B, u, scale)
    if u2 is None or float((B.T @ u2).min()) < -tol * scale:
        return None
    return u2


def _purify(
    B: NDArray[np.float64], v: NDArray[np.float64], scale: float
) -> NDArray[np.float64] | None:
    """Make the nearly active constraints at v exactly active (project onto their N(B_Jᵀ))."""
    w = B.T @ v
    top = float(np.abs(w).max(initial=0.0))
    if top == 0.0:
        return None
    J = w <= PURIFY_RTOL * top
    if J.any():
        BJ = B[:, J]
        coef, *_ = np.linalg.lstsq(BJ, v, rcond=None)
        v = v - BJ @ coef
    norm = math.sqrt(float(v @ v))
    if norm <= PURIFY_RTOL * top / max(scale, np.finfo(float).tiny):
        return None  # the projection all but annihilated v: no clean motion near it
    return v / norm


def _subsets(n: int, k: int) -> Iterator[NDArray[np.intp]]:
    """All k-subsets of range(n) in batches (rows of indices)."""
    combos = itertools.combinations(range(n), k)
    while True:
        chunk = np.fromiter(
            itertools.chain.from_iterable(itertools.islice(combos, _CHUNK)), dtype=np.intp
        )
        if chunk.size == 0:
            return
        yield chunk.reshape(-1, k)


def _intersections(
    B: NDArray[np.float64], k: int, rank_rtol: float
) -> Iterator[NDArray[np.float64]]:
    """Unit vectors spanning ∩ W_i over every k-subset of constraints (k = r − 1, in R^r).

    A complete QR of each subset's k x r block (as columns) gives the orthogonal
    complement of their span in its last column: the intersection when the k constraints
    are independent, one vector of it otherwise. Subsets with a small diagonal entry of R
    (possibly dependent: σ_min ≤ min|R_ii|) are redone by SVD, which gives the rank and the
    whole intersection, all of whose basis vectors the paper keeps.
    """
    scale = _norm2(B)
    flag = np.sqrt(rank_rtol) * scale  # generous: QR without pivoting only bounds σ_min
    for idx in _subsets(B.shape[1], k):
        Mt = np.transpose(B[:, idx], (1, 0, 2))  # (s, r, k): the subset's constraints
        q, rr = np.linalg.qr(Mt, mode="complete")
        diag = np.abs(np.diagonal(rr, axis1=1, axis2=2)).min(axis=1)
        suspect = diag <= flag
        yield q[~suspect, :, -1]
        if np.any(suspect):
            M = np.transpose(Mt[suspect], (0, 2, 1))  # (s', k, r)
            _, sv, vt = np.linalg.svd(M, full_matrices=True)
            rank = np.sum(sv > rank_rtol * scale, axis=1)
            # rows rank..r−1 of Vᵀ span the intersection
            keep = np.arange(vt.shape[1])[None, :] >= rank[:, None]
            yield vt[keep]


def _sign_test(B: NDArray[np.float64], W: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Algorithm 1's test on candidate rows W: keep if Bᵀw ≥ 0, negate if ≤ 0, else drop."""
    norms = np.linalg.norm(W, axis=1)
    W = W[norms > 0] / norms[norms > 0, None]
    S = W @ B  # (N, n): aᵢᵀw for every candidate
    slack = tol * np.linalg.norm(B, axis=0)[None, :]
    keep = np.all(S >= -slack, axis=1)
    flip = np.all(S <= slack, axis=1) & ~keep
    return np.vstack([W[keep], -W[flip]])


def _minimal(
    B: NDArray[np.float64], W: NDArray[np.float64], tol: float, rank_rtol: float
) -> NDArray[np.float64]:
    """The extreme rays among the free unit rows W (the vertices of their convex hull).

    In the pointed cone {w : Bᵀw ≥ 0} (B of full row rank r), w is extreme iff the
    constraints active at w have rank r − 1; an extreme ray is fixed by its active set, so
    one candidate per active set is enough.
    """
    r = B.shape[0]
    if W.shape[0] == 0:
        return np.zeros((0, r))
    S = W @ B
    active = np.abs(S) <= tol * np.linalg.norm(B, axis=0)[None, :]
    _, first = np.unique(np.packbits(active, axis=1), axis=0, return_index=True)
    first = np.sort(first)
    W, active = W[first], active[first]
    if r == 1:
        extreme = np.ones(W.shape[0], dtype=bool)
    else:
        M = B.T[None, :, :] * active[:, :, None]  # (N, n, r): only the active constraints
        sv = np.linalg.svd(M, compute_uv=False)
        extreme = np.sum(sv > rank_rtol * _norm2(B), axis=1) == r - 1
    W = W[extreme]
    # merge numerically equal rays whose active sets differ by a borderline constraint
    gram = W @ W.T
    unique = np.ones(W.shape[0], dtype=bool)
    for i in range(W.shape[0]):
        if unique[i]:
            unique[i + 1 :] &= gram[i, i + 1 :] <= 1.0 - tol
    return W[unique]


def _sorted_columns(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit columns in a deterministic order (lexicographic on rounded coordinates)."""
    R = R / np.linalg.norm(R, axis=0)
    keys = np.round(R, 9)
    order = np.lexsort(keys[::-1])
    return np.ascontiguousarray(R[:, order])


def _canonical_signs(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flip columns so that each one's largest entry is positive (a reproducible basis)."""
    if M.shape[1] == 0:
        return M
    idx = np.argmax(np.abs(M), axis=0)
    signs = np.sign(M[idx, np.arange(M.shape[1])])
    signs[signs == 0] = 1.0
    return M * signs


def _range_basis(M: NDArray[np.float64], rank_rtol: float) -> NDArray[np.float64]:
    U, s, _ = np.linalg.svd(M, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return np.zeros((M.shape[0], 0))
    return U[:, s > rank_rtol * s[0]]


def _svd(
    M: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Full SVD by LAPACK's gesdd directly (numpy's wrapper costs more than the work here)."""
    u, s, vt, info = lapack.dgesdd(M, full_matrices=1)
    if info != 0:  # gesdd did not converge: try numpy's (same driver, own workspace)
        try:
            u, s, vt = np.linalg.svd(M)
        except np.linalg.LinAlgError as exc:
            raise SolverError(f"the SVD of the {M.shape} constraint matrix failed") from exc
    return u, s, vt


def _rank(M: NDArray[np.float64], rank_rtol: float) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > rank_rtol * s[0])) if s[0] > 0 else 0


def _norm2(M: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0
