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
  the accessibility classification of Definition 3 / Proposition 6. It lives in
  :mod:`prehensile.closure.free_motion_cone`.

Every rank, null space and LP is computed on A normalised
(:func:`~prehensile.numerics.linalg.normalised_wrenches`: moments about the contacts'
central point, force and moment rows scaled to unit size, An = W A / c with W invertible), so
that verdicts do not depend on the choice of origin or of the length unit: N(An) = N(A),
hence the same null vectors and margin, and a free motion u' of An is the motion u = Wᵀu' of
the user's frame, in which certificates are returned.

The LPs are :mod:`prehensile.closure.form_closure_lp`'s, the certificate checks
:mod:`prehensile.closure.certificates`'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, SolverError
from ..model.grasp import Grasp
from ..numerics.jsonable import result_dict
from ..numerics.linalg import RANK_RTOL, norm2, svd
from ..numerics.lp import LPResult
from ..numerics.validation import as_floats, require_finite
from ..results import MARGINAL, CertificateCheck
from . import certificates, form_closure_lp
from .certificates import (
    CERTIFICATE_TOL,
    as_constraint_matrix,
    free_motion_check,
    normalised_constraints,
    normalised_frame,
    null_vector_check,
    null_vector_ok,
)

__all__ = [
    "MARGIN_TOL",
    "FormClosureResult",
    "form_closure",
    "partial_form_closure",
]

#: A margin (n · min x for the best x > 0, Σx = 1, with A x = 0) at or below this value
#: counts as "not form closure": the grasp is on the boundary to within round-off.
MARGIN_TOL = 1e-9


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
        lp: Diagnostics of the margin LP's solve (:mod:`prehensile.closure.form_closure_lp`),
            in its variables (y, t) and multipliers (``solver_status`` says which solve:
            ``NULLSPACE_LINE``, ``SIMPLEX_OPTIMAL_BASIS`` or ProxQP's status); None when no LP
            was needed.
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

    @property
    def status(self) -> str:
        """``form_closure``, ``not_form_closure``, or ``marginal`` (see :attr:`marginal`)."""
        if self.is_form_closure:
            return "form_closure"
        return MARGINAL if self.marginal else "not_form_closure"

    def check(self, tol: float = CERTIFICATE_TOL, rank_rtol: float = RANK_RTOL) -> CertificateCheck:
        """Verify the certificate from ``A`` (and ``subspace``) alone, without any solver.

        For a form closure: B = A (or UᵀA) has full row rank, x > 0, ‖B x‖ ≤ tol‖B‖‖x‖, and
        min x exceeds ‖B x‖/σ_min(B), so that the exact projection of x onto N(B) is still
        strictly positive. Otherwise: u is finite, non-zero, in span U for partial closure,
        and Aᵀu ≥ −tol‖A‖‖u‖. Both on A normalised (B = An, or QᵀAn with Q spanning
        W⁻ᵀ span U; u' = W⁻ᵀu), like the decision: whatever the origin and unit.

        Args:
            tol: Relative tolerance, see :data:`CERTIFICATE_TOL`.
            rank_rtol: Relative singular-value threshold for the rank of B.

        Returns:
            A ``"null_vector"`` check (form closure; values ``residual``, ``min_x``,
            ``sigma_min``) or a ``"free_motion"`` one (values ``min_slack``), valid when the
            certificate proves the verdict; see
            :func:`~prehensile.closure.certificates.null_vector_check` and
            :func:`~prehensile.closure.certificates.free_motion_check`.
        """
        if self.is_form_closure:
            B, scale = normalised_constraints(self.A, self.subspace, rank_rtol)
            return null_vector_check(B, self.certificate, tol, rank_rtol, scale)
        return free_motion_check(self.A, self.certificate, tol, self.subspace)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary: ``status`` and the fields but ``lp`` (solver diagnostics)."""
        return result_dict(self, skip=("lp",))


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
    _check_tolerances(margin_tol, rank_rtol, certificate_tol)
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
    _check_tolerances(margin_tol, rank_rtol, certificate_tol)
    d = A.shape[0]
    U_arr = as_floats(U, "U", "a matrix")
    if U_arr.ndim == 1:
        U_arr = U_arr[:, None]
    if U_arr.ndim != 2 or U_arr.shape[0] != d:
        raise InvalidInputError(f"U must be {d} x m (one motion per column), got {U_arr.shape}")
    require_finite(U_arr, "U")
    return _closure(A, U_arr, margin_tol, rank_rtol, certificate_tol)


def _check_tolerances(margin_tol: float, rank_rtol: float, certificate_tol: float) -> None:
    """Refuse a tolerance that is not a finite number in its range, naming the argument."""
    if (
        type(margin_tol) is float
        and type(rank_rtol) is float
        and type(certificate_tol) is float
        and 0.0 <= margin_tol < 1.0
        and 0.0 < rank_rtol < 1.0
        and 0.0 < certificate_tol < 1.0
    ):
        return  # plain floats in range (NaN fails every comparison): nothing to name
    for name, value, low_open in (
        ("margin_tol", margin_tol, False),
        ("rank_rtol", rank_rtol, True),
        ("certificate_tol", certificate_tol, True),
    ):
        ok = isinstance(value, int | float | np.floating | np.integer) and not isinstance(
            value, bool
        )
        v = float(value) if ok else math.nan
        if not (ok and (0.0 < v < 1.0 if low_open else 0.0 <= v < 1.0)):
            interval = "(0, 1)" if low_open else "[0, 1)"
            raise InvalidInputError(f"{name} must be a number in {interval}, got {value!r:.40}")


# ====================================================================== the decision


def _closure(
    A: NDArray[np.float64],
    U: NDArray[np.float64] | None,
    margin_tol: float,
    rank_rtol: float,
    certificate_tol: float,
) -> FormClosureResult:
    """Form closure of A (U None) or in span U, on A normalised; certificates in R^d.

    B = An, or QᵀAn with Q an orthonormal basis of W⁻ᵀ span U (:func:`normalised_frame`);
    a motion v of B is the motion u = Wᵀ v (Wᵀ Q v) of the user's frame.
    """
    An, Wn, Q = normalised_frame(A, U, rank_rtol)
    basis = None
    if Q is not None:
        if Q.shape[1] == 0:
            raise InvalidInputError("U spans only the zero motion; give at least one direction")
        basis = np.linalg.qr(Wn.T @ Q)[0]  # span U, orthonormal in the user's frame
    B = An if Q is None else Q.T @ An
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
        u = Wn.T @ (v if Q is None else Q @ v)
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
    try:
        Uf, s, Vt = svd(B, True)
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"the SVD of the {B.shape} constraint matrix failed") from exc
    # rank relative to ‖A‖: a UᵀA that is zero to round-off has rank 0, not 1
    ref = float(s[0]) if basis is None else max(float(s[0]), norm2(An))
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
    found = form_closure_lp.basis_margin(B, Z, s, margin_tol, certificate_tol, rank_rtol, ref)
    if found is not None and found[2] is not None:
        return not_closed(found[2], r, _no_null_vector(lhs, basis), lp=found[0])
    lp, x = found[:2] if found is not None else form_closure_lp.proxqp_margin(Z)
    total = float(x.sum())
    margin = n * float(x.min()) / total if total > 0 else 0.0
    if margin > margin_tol:
        x = x / total
        # a positive x from the basis solve has passed this check already
        if found is not None or null_vector_ok(B, x, s, certificate_tol, rank_rtol, ref):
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
    v: NDArray[np.float64] | None = certificates.unit_free_motion(B, inv, certificate_tol, ref)
    if v is None:
        v = form_closure_lp.free_motion_lp(B, Uf[:, :r], s[:r], Vt[:r], certificate_tol, ref)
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
