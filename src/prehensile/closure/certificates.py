"""The constraint matrix A = GN and the certificates that prove or disprove form closure.

A certificate is checked from A alone, without the solver that produced it:

* a null vector x > 0 with A x = 0 (B = UᵀA for partial closure) proves form closure
  (Proposition 2), checked by :func:`null_vector_check`;
* a free motion u ≠ 0 with Aᵀu ≥ 0, a feasible point of Eq. (5) (Eq. 6 in a subspace),
  disproves it, checked by :func:`check_free_motion`.

The ``*_check`` variants say what failed and measure it (a
:class:`~prehensile.results.CertificateCheck`), for the results' ``check()``;
:func:`unit_free_motion` turns a candidate motion from LP multipliers into a checked one.

Both tests are relative, and relative to A normalised
(:func:`~prehensile.numerics.linalg.normalised_wrenches`: moments about the contacts'
central point, force and moment rows of unit size), so that a certificate passes or fails
whatever the choice of origin and of the length unit: Aᵀu has the sign of Anᵀu' with
u' = W⁻ᵀu, and N(A) = N(An).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..model.grasp_matrix import constraint_matrix
from ..numerics.linalg import RANK_RTOL, norm2, normalised_wrenches, range_basis
from ..numerics.validation import as_floats
from ..results import CertificateCheck

#: Relative tolerance of certificate checks: ‖A x‖ ≤ tol‖A‖‖x‖ for a null vector, and
#: Aᵀu ≥ −tol‖A‖‖u‖ for a free motion (‖·‖ the 2-norm). Ten times ``RANK_RTOL``, so that a
#: singular vector of a singular value counted as zero passes as a free motion.
CERTIFICATE_TOL = 1e-8
#: A free motion computed from LP multipliers is cleaned by making the constraints with
#: aᵢᵀu ≤ PURIFY_RTOL · max_j aⱼᵀu exactly active (projection onto their common nullspace).
PURIFY_RTOL = 1e-6


def as_constraint_matrix(A_or_grasp: ArrayLike | Grasp) -> NDArray[np.float64]:
    """The d x n constraint matrix of a :class:`~prehensile.Grasp`, or a checked copy of A.

    Raises:
        InvalidInputError: if A is not a 2-D matrix of finite numbers with at least one row.
    """
    if isinstance(A_or_grasp, Grasp):
        return constraint_matrix(A_or_grasp)
    A = as_floats(
        A_or_grasp, "the constraint matrix A", "a matrix", hint="give GN, d x n, or a Grasp"
    )
    if A.ndim != 2 or A.shape[0] == 0:
        raise InvalidInputError(
            f"the constraint matrix A must be d x n (d = 6, or 3 in the plane), got shape {A.shape}"
        )
    if not np.isfinite(A).all():
        i, j = (int(v) for v in np.argwhere(~np.isfinite(A))[0])
        raise InvalidInputError(f"A[{i}, {j}] = {A[i, j]} is not finite (contact {j})")
    return A


def normalised_frame(
    A: NDArray[np.float64], U: NDArray[np.float64] | None, rank_rtol: float = RANK_RTOL
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """A normalised, its map W, and the motions U in the normalised frame: (An, W, Q).

    An = W A / c (:func:`~prehensile.numerics.linalg.normalised_wrenches`); Q is an
    orthonormal basis of W⁻ᵀ span U (None when U is None), so that the partial closure of A
    in span U is the form closure of QᵀAn: UᵀA x = 0 iff QᵀAn x = 0, and u = Wᵀ Q v is a
    free motion in span U iff v is one of QᵀAn. The rank of U is decided there too.
    """
    An, W = normalised_wrenches(A)
    if U is None:
        return An, W, None
    motions = np.asarray(np.linalg.solve(W.T, U), dtype=np.float64)
    return An, W, range_basis(motions, rank_rtol)


def normalised_constraints(
    A: NDArray[np.float64], U: NDArray[np.float64] | None, rank_rtol: float = RANK_RTOL
) -> tuple[NDArray[np.float64], float]:
    """B = An (or QᵀAn in a subspace, see :func:`normalised_frame`) and ‖An‖, for the checks."""
    An, _, Q = normalised_frame(A, U, rank_rtol)
    return (An if Q is None else Q.T @ An), norm2(An)


def null_vector_check(
    B: NDArray[np.float64],
    x: NDArray[np.float64],
    tol: float = CERTIFICATE_TOL,
    rank_rtol: float = RANK_RTOL,
    scale: float | None = None,
) -> CertificateCheck:
    """Whether x proves form closure of B (m x n): full row rank, x > 0, B x ≈ 0.

    The residual must be small (‖B x‖ ≤ tol‖B‖‖x‖) and smaller than min x · σ_min(B), so
    the exact null vector x − B⁺(B x) is still strictly positive. The check says what failed
    and what it measured.

    Args:
        B: The constraint matrix (or UᵀA for partial closure).
        x: The candidate null vector.
        tol: Relative residual tolerance.
        rank_rtol: Relative singular-value threshold of the rank test.
        scale: Reference for the rank test, σ_max(B) if None; for partial closure pass
            ‖A‖, so that a B = UᵀA that is zero to round-off does not count as full rank.

    Returns:
        A ``"null_vector"`` check whose values are ``residual`` (‖B x‖ / (σ_max(B) ‖x‖)),
        ``min_x`` and ``sigma_min`` (σ_min(B)); NaN where not reached.
    """
    if B.size == 0:
        failure, residual, xmin, smin = "there are no constraints to balance", *(math.nan,) * 3
    else:
        s = np.asarray(np.linalg.svd(B, compute_uv=False), dtype=np.float64)
        failure, residual, xmin, smin = _null_vector_failure(B, x, s, tol, rank_rtol, scale)
    return CertificateCheck(
        not failure,
        "null_vector",
        failure or "x > 0 with B x = 0 to within tolerance, B of full row rank (Proposition 2)",
        {"residual": residual, "min_x": xmin, "sigma_min": smin},
    )


def null_vector_ok(
    B: NDArray[np.float64],
    x: NDArray[np.float64],
    s: NDArray[np.float64],
    tol: float,
    rank_rtol: float,
    scale: float | None,
) -> bool:
    """:func:`null_vector_check` given the singular values s of B (for the LP's inner loop)."""
    return not _null_vector_failure(B, x, s, tol, rank_rtol, scale)[0]


def _null_vector_failure(
    B: NDArray[np.float64],
    x: NDArray[np.float64],
    s: NDArray[np.float64],
    tol: float,
    rank_rtol: float,
    scale: float | None,
) -> tuple[str, float, float, float]:
    """What fails in the null-vector test ("" if nothing), relative residual, min x, σ_min."""
    m, n = B.shape
    x = np.asarray(x, dtype=float)
    nan = math.nan
    if x.shape != (n,) or not np.isfinite(x).all() or m == 0 or n == 0:
        return "x is not a finite vector with one entry per constraint", nan, nan, nan
    ref = max(s[0], scale or 0.0)
    if s.size < m or s[m - 1] <= rank_rtol * ref:
        smin = float(s[m - 1]) if s.size >= m else 0.0
        return "B is not of full row rank (Proposition 2 needs it)", nan, nan, smin
    Bx = B @ x
    residual = math.sqrt(float(Bx @ Bx))
    xmin = float(x.min())
    xnorm = math.sqrt(float(x @ x))
    smin = float(s[m - 1])
    relative = residual / (s[0] * xnorm) if s[0] * xnorm > 0 else math.inf
    if not xmin > 0:
        return "x has an entry that is not strictly positive", relative, xmin, smin
    if not residual <= tol * s[0] * xnorm:
        return "the residual ‖B x‖ exceeds tol · ‖B‖ ‖x‖", relative, xmin, smin
    if not residual < xmin * smin:
        return (
            (
                "the residual ‖B x‖ is not below min x · σ_min(B): the exact null vector may "
                "not be positive"
            ),
            relative,
            xmin,
            smin,
        )
    return "", relative, xmin, smin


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
    return not _free_motion_failure(A, u, tol, subspace, allow_zero)[0]


def free_motion_check(
    A: NDArray[np.float64],
    u: NDArray[np.float64],
    tol: float = CERTIFICATE_TOL,
    subspace: NDArray[np.float64] | None = None,
) -> CertificateCheck:
    """:func:`check_free_motion` (u ≠ 0), saying what failed and what it measured.

    Returns:
        A ``"free_motion"`` check whose value ``min_slack`` is min Aᵀu / (‖A‖ ‖u‖) (≥ −tol
        when valid; NaN where not reached).
    """
    failure, slack = _free_motion_failure(A, u, tol, subspace, False)
    return CertificateCheck(
        not failure,
        "free_motion",
        failure or "u ≠ 0 violates no contact constraint: Aᵀu ≥ 0 to within tolerance (Eq. 4)",
        {"min_slack": slack},
    )


def _free_motion_failure(
    A: NDArray[np.float64],
    u: NDArray[np.float64],
    tol: float,
    subspace: NDArray[np.float64] | None,
    allow_zero: bool,
) -> tuple[str, float]:
    """What fails in the free-motion test ("" if nothing), and min Anᵀu' / (‖An‖ ‖u'‖).

    An = W A / c and u' = W⁻ᵀu (:func:`normalised_frame`): the test and the slack do not
    depend on the origin or the unit.
    """
    d = A.shape[0]
    u = np.asarray(u, dtype=float)
    if u.shape != (d,) or not np.isfinite(u).all():
        return f"u is not a finite vector of {d} numbers", math.nan
    norm = math.sqrt(float(u @ u))
    if norm == 0.0:
        return ("", math.nan) if allow_zero else ("u is zero: it proves nothing", math.nan)
    if subspace is not None and np.linalg.norm(u - subspace @ (subspace.T @ u)) > tol * norm:
        return "u is not in the subspace U of motions considered", math.nan
    if A.shape[1] == 0:
        return "", math.inf
    An, W = normalised_wrenches(A)
    u = np.asarray(np.linalg.solve(W.T, u), dtype=np.float64)  # the motion of An
    norm = math.sqrt(float(u @ u))
    scale = norm2(An)
    worst = float((An.T @ u).min())
    slack = worst / (scale * norm) if scale * norm > 0 else math.inf
    if not worst >= -tol * scale * norm:
        return "u violates a contact constraint: aᵢᵀu < −tol · ‖A‖ ‖u‖ (A normalised)", slack
    return "", slack


def unit_free_motion(
    B: NDArray[np.float64], v: NDArray[np.float64], tol: float, scale: float
) -> NDArray[np.float64] | None:
    """The motion v as a checked unit free motion of B (Bᵀv ≥ −tol·scale), or None.

    Cleaned if need be: a motion from LP multipliers may push against a constraint by
    round-off; then the nearly active constraints are made exactly active (see
    :data:`PURIFY_RTOL`), and the cleaned motion is taken if it pushes less (or by less than
    a thousandth of the tolerance); else the motion itself if within the tolerance.
    """
    norm = math.sqrt(float(v @ v))
    if not math.isfinite(norm) or norm == 0.0:
        return None
    u = v / norm
    worst = float((B.T @ u).min())
    if worst >= 0.0:
        return u
    # pushing against a constraint by round-off: cleaned when that can be done, so that the
    # motion stays free to round-off in any other frame it is mapped to (Wᵀ)
    u2 = _purify(B, u, scale)
    if u2 is not None and float((B.T @ u2).min()) >= min(worst, -tol * scale * 1e-3):
        return u2
    return u if worst >= -tol * scale else None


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
