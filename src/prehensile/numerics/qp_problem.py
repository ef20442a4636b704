"""A QP in ProxQP's form, validated, and the residual recheck that does not trust the solver.

The problem form of :mod:`prehensile.numerics.proxqp`::

    minimise    ½ xᵀ H x + gᵀ x
    subject to  A_eq x = b_eq,   l ≤ C x ≤ u,   lb ≤ x ≤ ub

:func:`qp_problem` checks the data and folds the finite variable bounds into rows of C;
:func:`residuals` recomputes the primal and dual residuals and the complementarity gap of an
answer from its x and multipliers alone. Plain numpy: ProxQP itself is called only in
:mod:`prehensile.numerics.proxqp`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from .validation import as_floats, require_finite

#: Magnitude ProxQP treats as an infinite bound (bounds are clipped to it before the solve).
INFINITE_BOUND = 1e20


@dataclass(slots=True)
class QPProblem:
    """A validated problem in ProxQP's form, bounds folded into C (built by :func:`qp_problem`).

    Attributes:
        n: Number of variables.
        H: n x n Hessian, or None for an LP.
        g: Linear cost (length n).
        A: Equality matrix, or None.
        b: Equality right-hand side, or None.
        C: Inequality rows: the user's C, then one identity row per bounded variable; or None.
        lo: Lower bounds of C x (±inf allowed; empty when C is None).
        up: Upper bounds of C x.
        n_user_in: Number of the user's rows of C (the rest are variable bounds).
        bounded: Indices of the variables with a finite bound.
        scale: Largest magnitude in the data, for the relative tolerance of the recheck.
        bounds2: (u; −l) with infinite bounds replaced by 0, for the recheck.
        finite2: 1.0 where the matching entry of ``bounds2`` is finite, else 0.0.
        infinite2: 1 − ``finite2``.
        lo_q: ``lo`` clipped to ProxQP's infinity (:data:`INFINITE_BOUND`).
        up_q: ``up`` clipped likewise.
    """

    n: int
    H: NDArray[np.float64] | None
    g: NDArray[np.float64]
    A: NDArray[np.float64] | None
    b: NDArray[np.float64] | None
    C: NDArray[np.float64] | None
    lo: NDArray[np.float64]  # bounds of C x, ±inf allowed (empty when C is None)
    up: NDArray[np.float64]
    n_user_in: int
    bounded: NDArray[np.intp]
    scale: float
    # derived once for the residual recheck: the upper and lower bounds stacked as
    # (u; −l) with infinities replaced by 0, 1.0 where finite, 1.0 where infinite; and the
    # bounds clipped to ProxQP's infinity
    bounds2: NDArray[np.float64] = field(repr=False)  # (up0; −lo0)
    finite2: NDArray[np.float64] = field(repr=False)
    infinite2: NDArray[np.float64] = field(repr=False)
    lo_q: NDArray[np.float64] = field(repr=False)
    up_q: NDArray[np.float64] = field(repr=False)

    @property
    def n_eq(self) -> int:
        """Number of equality rows."""
        return 0 if self.A is None else int(self.A.shape[0])

    @property
    def n_in(self) -> int:
        """Number of inequality rows (the variable bounds included)."""
        return 0 if self.C is None else int(self.C.shape[0])


def qp_problem(
    H: ArrayLike | None,
    g: ArrayLike,
    A_eq: ArrayLike | None,
    b_eq: ArrayLike | None,
    C: ArrayLike | None,
    l: ArrayLike | None,  # noqa: E741
    u: ArrayLike | None,
    lb: ArrayLike | None,
    ub: ArrayLike | None,
    regularization: float,
    validate: bool = True,
) -> QPProblem:
    """Check the data of :func:`prehensile.numerics.proxqp.solve_qp` and fold the bounds into C.

    Args:
        H: n x n Hessian, or None for an LP.
        g: Linear cost (length n).
        A_eq: Equality matrix (k x n), or None.
        b_eq: Equality right-hand side (length k; zeros if None).
        C: Inequality matrix (p x n), or None.
        l: Lower bounds of C x (default ``-inf``).
        u: Upper bounds of C x (default ``inf``).
        lb: Lower bounds of x, or None.
        ub: Upper bounds of x, or None.
        regularization: ρ_H ≥ 0 added to H's diagonal.
        validate: Check shapes, finiteness and bounds (False trusts the caller).

    Raises:
        InvalidInputError: on inconsistent shapes, non-finite data or crossed bounds.
    """
    g_arr = as_array(g, "g (cost)", 1, None, validate)
    n = int(g_arr.size)
    if n == 0:
        raise InvalidInputError("an LP/QP needs at least one variable")
    H_arr = None if H is None else as_array(H, "H", 2, (n, n), validate)
    if regularization > 0:
        H_arr = (np.zeros((n, n)) if H_arr is None else H_arr) + regularization * np.eye(n)
    A_arr = b_arr = None
    if A_eq is not None:
        A_arr = as_array(A_eq, "A_eq", 2, (None, n), validate)
        k = A_arr.shape[0]
        b_arr = np.zeros(k) if b_eq is None else as_array(b_eq, "b_eq", 1, (k,), validate)
        if k == 0:
            A_arr = b_arr = None
    elif b_eq is not None:
        raise InvalidInputError("b_eq given without A_eq")
    blocks: list[NDArray[np.float64]] = []
    lows: list[NDArray[np.float64]] = []
    ups: list[NDArray[np.float64]] = []
    n_user = 0
    if C is not None:
        C_arr = as_array(C, "C", 2, (None, n), validate)
        n_user = C_arr.shape[0]
        blocks.append(C_arr)
        lows.append(as_bound(l, n_user, -np.inf, "l", validate))
        ups.append(as_bound(u, n_user, np.inf, "u", validate))
    elif l is not None or u is not None:
        raise InvalidInputError("l or u given without C")
    if lb is None and ub is None:
        bounded = np.zeros(0, dtype=np.intp)
    else:
        lo = as_bound(lb, n, -np.inf, "lb", validate)
        hi = as_bound(ub, n, np.inf, "ub", validate)
        bounded = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
    if bounded.size:
        blocks.append(np.eye(n)[bounded])
        lows.append(lo[bounded])
        ups.append(hi[bounded])
    C_all = None
    l_all = u_all = np.zeros(0)
    if blocks:
        C_all = np.vstack(blocks) if len(blocks) > 1 else blocks[0]
        l_all = np.concatenate(lows) if len(lows) > 1 else lows[0]
        u_all = np.concatenate(ups) if len(ups) > 1 else ups[0]
        crossed = np.flatnonzero(l_all > u_all) if validate else np.zeros(0, dtype=np.intp)
        if crossed.size:
            i = int(crossed[0])
            raise InvalidInputError(
                f"bounds cross at inequality row {i}: lower {l_all[i]} > upper {u_all[i]}"
            )
    lo_ok = np.isfinite(l_all)
    up_ok = np.isfinite(u_all)
    lo0 = np.where(lo_ok, l_all, 0.0)
    up0 = np.where(up_ok, u_all, 0.0)
    bounds2 = np.concatenate((up0, -lo0))
    scale = max(
        float(np.abs(M).max()) if M is not None and M.size else 0.0
        for M in (g_arr, H_arr, A_arr, b_arr, C_all, bounds2)
    )
    finite2 = np.concatenate((up_ok, lo_ok)).astype(float)
    return QPProblem(
        n,
        H_arr,
        g_arr,
        A_arr,
        b_arr,
        C_all,
        l_all,
        u_all,
        n_user,
        bounded,
        scale,
        bounds2,
        finite2,
        1.0 - finite2,
        np.maximum(l_all, -INFINITE_BOUND),
        np.minimum(u_all, INFINITE_BOUND),
    )


def as_array(
    value: ArrayLike,
    name: str,
    ndim: int,
    shape: tuple[int | None, ...] | None = None,
    validate: bool = True,
) -> NDArray[np.float64]:
    """``value`` as a finite float array of ``ndim`` dimensions and ``shape`` (None: any).

    A 1-D ``value`` of ``shape[1]`` entries is read as one row of a 2-D array. With
    ``validate`` False nothing is checked (float arrays of the right shape by construction).

    Raises:
        InvalidInputError: on another shape or non-finite entries.
    """
    if not validate:
        return np.asarray(value, dtype=float)
    arr = as_floats(value, name)
    if ndim == 2 and arr.ndim == 1 and shape is not None and shape[1] == arr.size:
        arr = arr[None, :]
    if arr.ndim != ndim or (
        shape is not None
        and any(w is not None and w != s for w, s in zip(shape, arr.shape, strict=True))
    ):
        raise InvalidInputError(f"{name} has shape {arr.shape}, expected {shape or ndim}")
    return require_finite(arr, name)


def as_bound(
    value: ArrayLike | None, size: int, default: float, name: str, validate: bool = True
) -> NDArray[np.float64]:
    """A bound vector of ``size`` entries: ``default`` everywhere when None, a scalar repeated.

    Infinite entries are allowed, NaN is not. With ``validate`` False nothing is checked.

    Raises:
        InvalidInputError: on another size or NaN entries.
    """
    if value is None:
        return np.full(size, default)
    if not validate:
        return np.asarray(value, dtype=float)
    arr = as_floats(value, name, "a vector").reshape(-1)
    if arr.size == 1 and size != 1:
        arr = np.full(size, arr[0])
    if arr.size != size:
        raise InvalidInputError(f"{name} has {arr.size} entries, expected {size}")
    if np.isnan(arr).any():
        raise InvalidInputError(f"{name} has NaN entries")
    return arr


def residuals(
    p: QPProblem, x: NDArray[np.float64], y: NDArray[np.float64], z: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """Primal residual, dual residual, complementarity gap and objective, recomputed.

    From a solver's x, y (equality multipliers) and z (inequality multipliers, ProxQP's
    signs), in numpy, trusting nothing the solver measured: see
    :class:`~prehensile.numerics.lp.LPResult` for what each residual is.
    """
    grad = p.g.copy()
    objective = float(p.g @ x)
    if p.H is not None:
        Hx = p.H @ x
        grad += Hx
        objective += 0.5 * float(x @ Hx)
    primal = 0.0
    if p.A is not None and p.b is not None:
        primal = float(np.abs(p.A @ x - p.b).max())
        grad += p.A.T @ y
    dual_sign = 0.0
    gap = 0.0
    if p.C is not None:
        Cx = p.C @ x
        grad += p.C.T @ z
        # upper and lower sides stacked: slack ≥ 0 when feasible (0 on infinite bounds),
        # multiplier z⁺ on the upper side, z⁻ on the lower one (ProxQP's signs)
        slack = (p.bounds2 - np.concatenate((Cx, -Cx))) * p.finite2
        primal = max(primal, -float(slack.min()))
        z2 = np.maximum(np.concatenate((z, -z)), 0.0)
        gap = float(z2 @ np.abs(slack))
        # a multiplier pushing against an infinite bound is dual infeasibility
        dual_sign = float((z2 * p.infinite2).max())
    dual = max(float(np.abs(grad).max()), dual_sign)
    return primal, dual, gap, objective
