"""The LPs that decide form closure: the margin LP and the free-motion LP (Section 2).

With Z an orthonormal basis of N(B) (B = A, or UᵀA for partial closure), the margin LP of
Proposition 2 is::

    maximise t  over (y, t)   subject to   Z y ≥ t·1,   1ᵀZ y ≤ 1

always feasible and bounded; margin = n t*, and t* > 0 iff a positive null vector exists.

* :func:`basis_margin` solves it exactly on its optimal basis (in closed form when N(B) is
  a line, else by the simplex of :mod:`prehensile.numerics.simplex` on an equivalent
  m-row standard form), and accepts the answer only on a weak-duality bound and a checked
  certificate;
* :func:`proxqp_margin` solves it with ProxQP where that does not check out, accepted on
  the same bound (:func:`_certify_margin`), else re-solved with the full residual recheck;
* :func:`free_motion_lp` looks for a free motion outside N(Bᵀ) when the multipliers of
  the margin LP give none.
"""

from __future__ import annotations

import math
import threading

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from ..errors import SolverError
from ..numerics.lp import NO_MULTIPLIERS, LPResult, LPStatus
from ..numerics.proxqp import RawSolution, RowLP, SolverSettings, solve_lp
from ..numerics.simplex import solve_standard_lp
from . import certificates
from .certificates import null_vector_ok

#: The margin LP's answer is accepted when the weak-duality bound from its multipliers
#: exceeds the margin achieved by its x by at most this (both in margin units, n·t): the
#: reported margin is then within this of the LP optimum.
MARGIN_GAP_TOL = 1e-6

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


def basis_margin(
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
      x must pass :func:`~prehensile.closure.certificates.null_vector_ok` (so the caller
      need not check it again);
    * infeasible: the Farkas vector u must be a free motion (Bᵀu ≥ −tol·scale·‖u‖); the
      margin LP's optimum is then (y, t) = 0, with multipliers λ = max(Bᵀu, 0)/Σ, ρ = 0.

    Returns (result, x, u): the result in the margin LP's variables (y, t) and
    multipliers, like :func:`proxqp_margin`'s; x the checked null vector (Σx = 1), or 0 when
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
        if not null_vector_ok(B, x, s, tol, rank_rtol, scale):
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
    result = _margin_result(
        primal, z, 0.0, stationarity, max(gap, 0.0) / n, sol.pivots, "SIMPLEX_OPTIMAL_BASIS"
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
    """:func:`basis_margin` when N(B) is the line through z (n = m + 1): in closed form.

    The null vectors are y·z, so x = z/Σz (z oriented to Σz ≥ 0) is the only candidate:
    form closure iff it is positive, margin n·min x, with the margin LP's multipliers
    λ = e_i at the smallest entry i and ρ = x_i. Otherwise z has entries z_i > 0 ≥ z_j (or
    a zero one), and λ = (−z_j e_i + z_i e_j)/(z_i − z_j) ≥ 0 is orthogonal to z, so
    λ = Bᵀu for the free motion u = (BBᵀ)⁻¹Bλ (t* = 0 with multipliers λ, ρ = 0). The same
    checks as :func:`basis_margin` apply; None when one fails or the case is borderline.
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
        if not (margin > margin_tol and null_vector_ok(B, x, s, tol, rank_rtol, scale)):
            return None
        mult[i] = -1.0
        mult[n] = float(x[i])
        primal = np.array([sign / total, x[i]])
        result = _margin_result(primal, mult, 0.0, 0.0, 0.0, 0, "NULLSPACE_LINE")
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
    free = certificates.unit_free_motion(B, u, tol, scale)
    if free is None:
        return None
    mult[:n] = -lam
    result = _margin_result(np.zeros(2), mult, 0.0, abs(float(z @ lam)), 0.0, 0, "NULLSPACE_LINE")
    return result, np.zeros(n), free


def _margin_result(
    primal: NDArray[np.float64],
    z: NDArray[np.float64],
    primal_residual: float,
    dual_residual: float,
    gap: float,
    iterations: int,
    name: str,
) -> LPResult:
    """The margin LP's :class:`LPResult` of a checked answer: (y, t), multipliers z (rows).

    An answer is ``SOLVED`` here only once its weak-duality bound has been checked: by
    :func:`basis_margin` (an exact solve, no primal residual) or :func:`_certify_margin`
    (ProxQP's).
    """
    return LPResult(
        x=primal,
        status=LPStatus.SOLVED,
        objective=-float(primal[-1]),
        primal_residual=primal_residual,
        dual_residual=dual_residual,
        duality_gap=gap,
        iterations=iterations,
        y=NO_MULTIPLIERS,
        z=z,
        z_bounds=NO_MULTIPLIERS,
        solver_status=name,
    )


def proxqp_margin(Z: NDArray[np.float64]) -> tuple[LPResult, NDArray[np.float64]]:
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
    result = _margin_result(
        raw.x,
        z,
        max(0.0, t - xmin, total - 1.0),
        max(stationarity, abs(weight - 1.0)),
        max(gap, 0.0) / n,
        raw.iterations,
        raw.solver_status,
    )
    return result, x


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


def free_motion_lp(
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
    return certificates.unit_free_motion(B, U_r @ (result.x / s_r), tol, scale)
