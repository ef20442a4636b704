"""The exact-cone problem behind the optimal grip and the capacity, gathered once per grasp.

A grip of the load w is p = p_w + E y (Eq. 9; p_w from the stiffness,
:mod:`prehensile.quality.grasp_stiffness`) with every p_i − f_min n̄_i in its exact cone
and every ``|J_jᵀp|`` ≤ τmax_j (:mod:`prehensile.quality.grip_certificates` states them). Here
they become the rows of one second-order cone program in y, the form of the compiled
kernels (:mod:`prehensile.numerics.cone_kernel`; built by
:mod:`prehensile.numerics.rows_kernel`):

* cone coordinates u_i = C_i (p_i − f_min n̄_i) ∈ Q^k, with C_i = (μ n̄ᵀ; t₁ᵀ; t₂ᵀ) for a
  point contact in space (t₁, t₂, n an orthonormal frame), (μ nᵀ; tᵀ) in the plane,
  (μ n̄ᵀ; t₁ᵀ; t₂ᵀ; (μ/μ_t) e_mᵀ) for a soft finger, (1) frictionless, each divided by the
  largest of 1 and its entries (a positive scale keeps a cone); a point contact with μ = 0
  gives the row n̄ᵀ (f_n ≥ f_min) and the equalities t₁ᵀp_i = t₂ᵀp_i = 0;
* two rows (τmax_j ∓ J_jᵀp) / ‖J_j‖ ≥ 0 per joint with a finite positive limit; a zero
  limit gives the equality J_jᵀp = 0; no row for an unbounded joint.

So u = R (p_w + E y) + r₀ ∈ K. The equalities Q̃ (p_w + E y) = 0 (rows Q̃, Q = Q̃ E) are
eliminated: y = y_p + Z z with y_p = Q⁺(−Q̃ p_w) and Z an orthonormal basis of N(Q); they
are consistent unless the part of −Q̃ p_w outside R(Q), η, is nonzero, and then
λ = Q̃ᵀη (tangential and zero-limit parts only) is a Farkas certificate on its own. The
kernel works on z with A = R E Z and b = R (p_w + E y_p) + r₀; its duals λ_u ∈ K map back to
p-space as v = Rᵀλ_u + Q̃ᵀη = λ − J(ν⁺ − ν⁻), the form the certificates take.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.linalg import RANK_RTOL, norm2, svd
from ..numerics.validation import MAX_FORCE, as_floats, summary
from .grasp_stiffness import ParticularForces
from .grip_certificates import GripData, dual_margins, dual_margins_many
from .grip_settings import GripSettings
from .kernels import kernels

FloatArray = NDArray[np.float64]

#: A grip returned is inside every cone and limit row by at least this fraction of its rows'
#: largest ``|entry|`` (else it is moved toward a strictly feasible point, :meth:`GripProblem.
#: retreat`): far above the rounding of recomputing p.
STRICT_MARGIN = 1e-12
#: The equalities Q̃ (p_w + E y) = 0 are consistent when the part of Q̃ p_w outside R(Q) is
#: below this fraction of ‖Q̃‖ ‖p_w‖ + ‖Q̃ p_w‖.
EQUALITY_RTOL = 1e-10


def effort_limits_of(grasp: Grasp, effort_limits: Any) -> FloatArray:
    """The effort limits τmax (q,), inf where unbounded, checked.

    None: the grasp's hand's ``effort_limits`` if it has that attribute, else unbounded.

    Raises:
        InvalidInputError: naming ``effort_limits`` for a wrong length, NaN or a negative
            entry, or limits given for a grasp without a Jacobian.
    """
    q = 0 if grasp.J is None else int(grasp.J.shape[1])
    if effort_limits is None:
        effort_limits = getattr(grasp.hand, "effort_limits", None)
        if effort_limits is None:
            return np.full(q, np.inf)
    if (
        isinstance(effort_limits, np.ndarray)
        and effort_limits.dtype == np.float64
        and effort_limits.shape == (q,)
    ):
        arr = effort_limits.copy()  # the caller's array is not aliased
    else:
        arr = as_floats(effort_limits, "effort_limits", "a vector").reshape(-1)
    if arr.size == 1 and q > 1:
        arr = np.full(q, arr[0])
    if arr.size != q:
        what = "no Jacobian J (no joints)" if grasp.J is None else f"{q} actuated DoF"
        raise InvalidInputError(
            f"effort_limits has {arr.size} entries but the grasp has {what}; give one "
            "limit per actuated DoF (inf: unbounded)"
        )
    if arr.size and not float(arr.min()) >= 0:  # NaN fails this too
        j = int(np.flatnonzero(np.isnan(arr) | (arr < 0))[0])
        raise InvalidInputError(
            f"effort_limits[{j}] = {arr[j]} must be >= 0 (inf for an unbounded joint)"
        )
    if arr.size and float(arr.max()) > MAX_FORCE:
        big = np.flatnonzero(np.isfinite(arr) & (arr > MAX_FORCE))
        if big.size:
            j = int(big[0])
            raise InvalidInputError(f"effort_limits[{j}] = {arr[j]:.3g} is above {MAX_FORCE:.0e}")
    return arr


@dataclass(frozen=True, eq=False)
class LoadRows:
    """One load's data in the problem's coordinates (from :meth:`GripProblem.rows_for`).

    Attributes:
        w: The wrench.
        p_w: The particular contact forces.
        outside: Relative size of w's part outside R(G) (see ``ParticularForces``).
        motion: The motion u with Gᵀu = 0, uᵀw > 0 (meaningful when ``outside`` is large).
        b: The kernel's b = R (p_w + E y_p) + r₀.
        y_p: The particular solution of the equalities.
        eta: The equalities' inconsistency η (zeros when consistent).
        consistent: Whether the equalities hold for some y.
    """

    w: FloatArray
    p_w: FloatArray
    outside: float
    motion: FloatArray
    b: FloatArray
    y_p: FloatArray
    eta: FloatArray
    consistent: bool


class GripProblem:
    """The rows, objective and dual maps of the grip problem of one grasp (module docstring).

    Built once per grasp, effort limits and effort, and used for any number of loads (the
    capacity uses one for all its directions).

    Args:
        grasp: The grasp.
        effort_limits: τmax (q,), already checked (:func:`effort_limits_of`).
        effort: ``"torque"`` or ``"force"``.
        settings: The settings (f_min, the torque effort's force weight).

    Attributes:
        R: The rows u = R p + r₀ (cone blocks, then the limited joints' two rows each).
        r0: Their constant part r₀.
        starts: First row of each block.
        sizes: Size of each block (1: a linear row).
        n_cone_rows: How many of the rows are the contacts' cone coordinates.
        axes: The stacked cone axes n̄ (m,).
        limited: The joints with a finite positive effort limit.
        zero_limit: The joints whose limit is 0 (equalities).
        row_scale: ‖J_j‖ per joint (1 for a zero column): the limit rows' scale.
        A: The rows in z (A = R E Z).
        H: The effort's Hessian in z.
        M: The effort's metric in p (½ pᵀM p).
        squeeze: Zᵀ Eᵀ n̄, the start direction of :func:`~prehensile.numerics.cone_kernel.
            ray_start`.
        inverse_limits: 1/τmax per joint (0 where unbounded or zero), for torque fractions.
        equalities: Whether there are equalities (μ = 0 contacts, zero limits) to eliminate.
        particular: The :class:`~prehensile.quality.grasp_stiffness.ParticularForces`.
    """

    def __init__(
        self, grasp: Grasp, effort_limits: FloatArray, effort: str, settings: GripSettings
    ) -> None:
        E = grasp.E
        m, h = E.shape
        J = grasp.J
        f_min = float(settings.min_normal_force)
        self.grasp = grasp
        self.effort = effort
        self.f_min = f_min
        self.limits = effort_limits
        self.particular = ParticularForces(grasp)
        R_c, starts_c, eq_rows, self.axes = cone_rows(grasp)
        self.n_cone_rows = R_c.shape[0]
        torque = effort == "torque"
        (
            self.R, self.r0, self.starts, self.sizes, self.A_y, self.M, self.H_y, self.limited,
            self.row_scale, self.force_weight, squeeze, self.inverse_limits,
        ) = kernels().rows.grip_rows(
            R_c, starts_c, self.axes, f_min, np.zeros((m, 0)) if J is None else J,
            effort_limits, E, torque, float(settings.torque_force_weight) if torque else 0.0,
        )  # fmt: skip
        self.zero_limit = np.flatnonzero(effort_limits == 0) if q_zero(effort_limits) else _NONE
        if self.zero_limit.size:
            assert J is not None
            eq_rows.append((J[:, self.zero_limit] / self.row_scale[self.zero_limit]).T)
        self.E = E
        if eq_rows and h:
            self.Qt = np.vstack(eq_rows)
            Q = self.Qt @ E
            U, sv, Vt = svd(Q, True)
            r = int(np.count_nonzero(sv > RANK_RTOL * max(sv[0], 1e-300)))
            self._Z: FloatArray | None = np.ascontiguousarray(Vt[r:].T)
            self.Q_pinv = (Vt[:r].T / sv[:r]) @ U[:, :r].T
            self.A = np.ascontiguousarray(self.A_y @ self._Z)
            self.H = np.ascontiguousarray(self._Z.T @ self.H_y @ self._Z)
            self.squeeze = np.ascontiguousarray(self._Z.T @ squeeze)
        else:
            self.Qt = np.vstack(eq_rows) if eq_rows else np.zeros((0, m))
            Q = np.zeros((self.Qt.shape[0], h))
            self._Z = None  # y = z: the identity (made on demand, :attr:`Z`)
            self.Q_pinv = np.zeros((h, Q.shape[0]))
            self.A = self.A_y
            self.H = self.H_y
            self.squeeze = squeeze
        self.Q = Q
        self.equalities = bool(Q.shape[0])
        self.no_y = np.zeros(h)
        self.no_eta = np.zeros(0)

    @property
    def Z(self) -> FloatArray:
        """An orthonormal basis of N(Q): y = y_p + Z z (the identity without equalities)."""
        return np.eye(self.E.shape[1]) if self._Z is None else self._Z

    @cached_property
    def data(self) -> GripData:
        """The plain data of the certificate checks (:class:`GripData`)."""
        g = self.grasp
        return GripData(
            g.G, self.particular.K, self.E, g.J, self.limits, g.slices,
            tuple(c.cone_axis for c in g.contacts),
            tuple(c.norm_weights for c in g.contacts),
            np.array([c.friction for c in g.contacts], dtype=float),
            tuple(c.model for c in g.contacts),
            tuple(c.name or c.link or f"contact {i}" for i, c in enumerate(g.contacts)),
            self.f_min, self.effort, self.force_weight,
        )  # fmt: skip

    # ------------------------------------------------------------------ a load
    def rows_for(
        self, w: FloatArray, p_w: FloatArray, outside: float, motion: FloatArray
    ) -> LoadRows:
        """The kernel's b and the elimination of the equalities for the load w."""
        y_p = np.zeros(self.E.shape[1])
        eta = np.zeros(self.Qt.shape[0])
        consistent = True
        if self.Qt.shape[0]:
            d = -(self.Qt @ p_w)
            y_p = self.Q_pinv @ d
            eta = d - self.Q @ y_p
            size = norm2(self.Qt) * float(np.linalg.norm(p_w)) + float(np.linalg.norm(d))
            consistent = float(np.linalg.norm(eta)) <= EQUALITY_RTOL * max(size, 1e-300)
            if consistent:
                eta = np.zeros_like(eta)
        b = self.R @ (p_w + self.E @ y_p) + self.r0
        return LoadRows(w, p_w, outside, motion, b, y_p, eta, consistent)

    def objective(self, rows: LoadRows) -> tuple[FloatArray, float]:
        """(g, c) of the effort in z: f = ½ zᵀH z + gᵀz + c (H is :attr:`H`)."""
        p0 = rows.p_w + self.E @ rows.y_p
        Mp = self.M @ p0
        return self.Z.T @ (self.E.T @ Mp), 0.5 * float(p0 @ Mp)

    def forces(self, rows: LoadRows, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(y, p) of z: y = y_p + Z z, p = p_w + E y."""
        y = rows.y_p + self.Z @ z if self.equalities else z
        return y, rows.p_w + self.E @ y

    # ------------------------------------------------------------------ duals
    def split(self, v_u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(λ, ν⁺, ν⁻) in p-space of a dual λ_u of the kernel's rows (no equality part)."""
        m = self.E.shape[0]
        q = 0 if self.grasp.J is None else int(self.grasp.J.shape[1])
        nc = self.n_cone_rows
        lam = self.R[:nc].T @ v_u[:nc] if nc else np.zeros(m)
        nu_plus, nu_minus = np.zeros(q), np.zeros(q)
        L = self.limited.size
        if L:
            scale = self.row_scale[self.limited]
            nu_plus[self.limited] = v_u[nc : nc + L] / scale
            nu_minus[self.limited] = v_u[nc + L : nc + 2 * L] / scale
        return lam, nu_plus, nu_minus

    def add_equalities(
        self, dual: tuple[FloatArray, FloatArray, FloatArray], eta: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The dual with the equalities' multipliers η added (v += Q̃ᵀη).

        The tangential rows of μ = 0 contacts go to λ (free in K*), the zero-limit joints'
        rows to ν (ν⁺ − ν⁻ = −η_j / ‖J_j‖, split by sign).
        """
        if not eta.size:
            return dual
        lam, nu_plus, nu_minus = (x.copy() for x in dual)
        zl = self.zero_limit.size
        nt = eta.size - zl
        if nt:
            lam += self.Qt[:nt].T @ eta[:nt]
        if zl:
            nu = -eta[nt:] / self.row_scale[self.zero_limit]
            nu_plus[self.zero_limit] = np.maximum(nu, 0.0)
            nu_minus[self.zero_limit] = np.maximum(-nu, 0.0)
        return lam, nu_plus, nu_minus

    def equality_multipliers(self, residual: FloatArray) -> FloatArray:
        """η minimising ‖Qᵀη − residual‖ (least squares; zeros when there are no equalities)."""
        if not self.Q.shape[0]:
            return np.zeros(0)
        return self.Q_pinv.T @ residual

    def combined(self, dual: tuple[FloatArray, FloatArray, FloatArray]) -> FloatArray:
        """The combination v = λ − J(ν⁺ − ν⁻) of a p-space dual."""
        lam, nu_plus, nu_minus = dual
        J = self.grasp.J
        return lam if J is None else lam - J @ (nu_plus - nu_minus)

    def project(
        self, dual: tuple[FloatArray, FloatArray, FloatArray]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The dual with Eᵀv made zero: η fitted, then λ −= E Eᵀv (E has orthonormal columns)."""
        v = self.combined(dual)
        eta = self.equality_multipliers(-(self.E.T @ v))
        dual = self.add_equalities(dual, eta)
        lam, nu_plus, nu_minus = dual
        r = self.E.T @ self.combined(dual)
        return lam - self.E @ r, nu_plus, nu_minus

    def repair(
        self, dual: tuple[FloatArray, FloatArray, FloatArray]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The dual with each λ_i moved into K_i* along n̄_i where rounding left it outside.

        n̄_i is inside K_i*, and adding δ n̄_i raises the dual margin n̄ᵀλ_i − μ‖D⁻¹λ_t‖ by δ;
        it changes Eᵀv by δ Eᵀn̄_i, a residual the certificate checks (a projection first,
        :meth:`project`, leaves only such rounding-size moves).
        """
        lam = dual[0]
        margins = dual_margins(self.data, lam)
        if margins.min(initial=0.0) >= 0:
            return dual
        lam = lam.copy()
        size = float(np.abs(lam).max(initial=0.0))
        for i in np.flatnonzero(margins < 0):
            sl = self.grasp.slices[i]
            lam[sl] += (-float(margins[i]) * (1 + 1e-9) + 1e-15 * size) * self.data.axes[i]
        return lam, dual[1], dual[2]

    def retreat(self, A: FloatArray, b: FloatArray, x: FloatArray, inner: FloatArray) -> FloatArray:
        """The point x moved toward a strictly feasible ``inner``, if needed.

        Moved until u = A x + b is inside K by at least STRICT_MARGIN · ``max |u|``, so that
        the forces recomputed from x stay strictly inside the cones and limits despite
        rounding (the margin is concave along the segment).
        """
        K = kernels().cone
        u = A @ x + b
        need = STRICT_MARGIN * float(np.abs(u).max(initial=0.0))
        have = float(K.margin(u, self.starts, self.sizes))
        if have >= need:
            return x
        inside = float(K.margin(A @ inner + b, self.starts, self.sizes))
        if not inside > need:
            return x
        theta = min(1.0, (need - have) / (inside - have))
        return (1.0 - theta) * x + theta * inner

    # ------------------------------------------------------------------ N duals at once
    def split_many(self, lam_u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`split` of N duals (rows of ``lam_u``, N x R)."""
        N = lam_u.shape[0]
        q = self.limits.size
        nc = self.n_cone_rows
        lam = lam_u[:, :nc] @ self.R[:nc]
        nu_plus, nu_minus = np.zeros((N, q)), np.zeros((N, q))
        L = self.limited.size
        if L:
            scale = self.row_scale[self.limited]
            nu_plus[:, self.limited] = lam_u[:, nc : nc + L] / scale
            nu_minus[:, self.limited] = lam_u[:, nc + L : nc + 2 * L] / scale
        return lam, nu_plus, nu_minus

    def project_many(
        self, dual: tuple[FloatArray, FloatArray, FloatArray]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`project` then :meth:`repair` of N duals (a problem without equalities)."""
        lam, nu_plus, nu_minus = dual
        J = self.grasp.J
        v = lam if J is None else lam - (nu_plus - nu_minus) @ J.T
        lam = lam - (v @ self.E) @ self.E.T
        margins = dual_margins_many(self.data, lam)
        low = margins < 0
        if low.any():
            size = np.abs(lam).max(axis=1)
            for i in np.flatnonzero(low.any(axis=0)):
                sl = self.grasp.slices[i]
                delta = np.where(low[:, i], -margins[:, i] * (1 + 1e-9) + 1e-15 * size, 0.0)
                lam[:, sl] += delta[:, None] * self.data.axes[i]
        return lam, nu_plus, nu_minus

    @cached_property
    def _cone_arrays(self) -> tuple[FloatArray, ...]:
        """The contacts' stacked axes, inverse weights, block starts and sizes, μ, ray flags."""
        d = self.data
        pairs = zip(d.models, d.friction, strict=True)
        rays = [model == "frictionless" or float(mu) == 0.0 for model, mu in pairs]
        return (
            np.concatenate(d.axes), 1.0 / np.concatenate(d.weights),
            np.array([s.start for s in d.slices], dtype=np.int64),
            np.array([s.stop - s.start for s in d.slices], dtype=np.int64),
            np.asarray(d.friction, dtype=float), np.array(rays, dtype=np.int64),
        )  # fmt: skip

    def certify_many(
        self, P1: FloatArray, dual: tuple[FloatArray, FloatArray, FloatArray]
    ) -> tuple[tuple[FloatArray, FloatArray, FloatArray], FloatArray, FloatArray, Any]:
        """:meth:`project_many` then ``capacity_bounds_many`` of N capacity duals, compiled.

        (:func:`~prehensile.numerics.capacity_kernel.certify_many`.) Returns the dual made
        exact, s_hi, the residuals and the admissibility flags, per row of P1.
        """
        lam = np.array(dual[0], dtype=float, order="C")
        N, m = lam.shape
        q = self.limits.size
        J = self.grasp.J
        nu_plus = np.ascontiguousarray(dual[1], dtype=float).reshape(N, q)
        nu_minus = np.ascontiguousarray(dual[2], dtype=float).reshape(N, q)
        s_hi, residual, ok = np.empty(N), np.empty(N), np.empty(N, dtype=bool)
        kernels().capacity.certify_many(
            lam, nu_plus, nu_minus, np.ascontiguousarray(P1), self.E,
            np.zeros((m, 0)) if J is None else J, self.limits, *self._cone_arrays,
            self.f_min, s_hi, residual, ok,
        )  # fmt: skip
        return (lam, nu_plus, nu_minus), s_hi, residual, ok

    def __repr__(self) -> str:
        return (
            f"GripProblem(rows={self.R.shape[0]}, y={self.E.shape[1]}, z={self.Z.shape[1]}, "
            f"equalities={self.Qt.shape[0]}, effort={self.effort!r})"
        )


def checked_effort(grasp: Grasp, effort: Any) -> str:
    """``effort`` checked: ``"torque"`` (the default when the grasp has a J) or ``"force"``.

    Raises:
        InvalidInputError: for another value, or ``"torque"`` without a Jacobian.
    """
    if effort is None:
        return "torque" if grasp.J is not None else "force"
    if effort not in ("torque", "force"):
        raise InvalidInputError(f'effort = {summary(effort)} must be "torque" or "force"')
    if effort == "torque" and grasp.J is None:
        raise InvalidInputError(
            'effort = "torque" needs the grasp\'s Jacobian J; this grasp has none (give J, '
            'or effort="force")'
        )
    return str(effort)


_NONE = np.zeros(0, dtype=np.intp)


def q_zero(limits: FloatArray) -> bool:
    """Whether some effort limit is exactly 0 (an equality J_jᵀp = 0)."""
    return bool(limits.size) and float(limits.min()) == 0.0


#: The contact models' codes in :func:`prehensile.numerics.cone_kernel.contact_rows`.
MODEL_CODES = {"frictionless": 0, "point_with_friction": 1, "soft_finger": 2}


def cone_rows(grasp: Grasp) -> tuple[FloatArray, NDArray[np.int64], list[FloatArray], FloatArray]:
    """(R_c, block starts, equality rows, stacked axes n̄) of the contacts' cone coordinates.

    R_c maps the stacked forces p to the cone coordinates C_i p_i, block after block (module
    docstring; :func:`~prehensile.numerics.cone_kernel.contact_rows`); the equality rows are
    the tangential rows of the point contacts with μ = 0.
    """
    rows = []
    for c, s in zip(grasp.contacts, grasp.slices, strict=True):
        n = c.normal.tolist()  # plain floats: a list of lists is converted at once
        rows.append((MODEL_CODES[c.model], len(n), c.friction, c.torsional_friction, *n,
                     *(0.0,) * (3 - len(n)), s.start))  # fmt: skip
    data = np.array(rows, dtype=float)
    R, starts, T, axes = kernels().rows.contact_rows(data, grasp.m)
    return R, starts, ([T] if T.shape[0] else []), axes
