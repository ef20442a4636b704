"""The results of force closure: one grasp, a batch, with their certificates.

Both follow the protocol of :mod:`prehensile.results`: ``status``, ``check()`` returning a
:class:`~prehensile.results.CertificateCheck` (verified from E, G and the contacts alone by
:func:`~prehensile.closure.force.certificates.check_certificate`) and a JSON-safe
``to_dict()``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import NDArray

from ...numerics.jsonable import jsonable
from ...results import CertificateCheck
from .certificates import CHECK_RTOL, check_certificate
from .problem import ContactData, ForceClosureProblem

FloatArray = NDArray[np.float64]
#: The verdicts; "marginal" and "undecided" are the shared spellings of prehensile.results.
Status = Literal["prehensile", "not_prehensile", "marginal", "undecided"]
Method = Literal["exact", "pyramid", "planar_form_closure"]

#: The statuses by the compiled kernel's codes (0 undecided, 1 prehensile, 2 not, 3 marginal).
STATUS_CODES: tuple[Status, ...] = ("undecided", "prehensile", "not_prehensile", "marginal")
_STATUS_NAMES = np.array(STATUS_CODES)
#: A contact is named as blocking when its share of the dual certificate's normal
#: components exceeds this fraction.
BLOCKING_SHARE = 1e-6


@dataclass(frozen=True, eq=False)
class ForceClosureResult:
    """Verdict of :func:`force_closure`, with its certificate.

    Attributes:
        status: ``"prehensile"``, ``"not_prehensile"``, ``"marginal"`` (t* = 0 to within
            ``margin_tol``: internal forces reach the cones' boundary, not their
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
    _data: ContactData | tuple[ForceClosureProblem, int] | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (numbers, lists, strings; non-finite numbers become None)."""
        return {
            "status": self.status,
            "is_prehensile": bool(self.is_prehensile),
            "is_force_closure": bool(self.is_force_closure),
            "full_rank": bool(self.full_rank),
            "y": self.y.tolist(),
            "contact_forces": [f.tolist() for f in self.contact_forces],
            "friction_margins": jsonable(self.friction_margins),
            "dual": None if self.dual is None else [d.tolist() for d in self.dual],
            "margin_bounds": jsonable(list(self.margin_bounds)),
            "iterations": int(self.iterations),
            "V": jsonable(self.V),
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

        See :func:`~prehensile.closure.force.certificates.check_certificate` for what is
        checked per status and the ``values`` reported (``equilibrium_residual``,
        ``span_residual``, ``margin_lower``, ``margin_upper``).

        Args:
            rtol: Relative tolerance for G p = 0 and p ∈ span(E).

        Returns:
            A :class:`~prehensile.results.CertificateCheck` (truthy when valid).
        """
        data = self._data
        if isinstance(data, tuple):  # built on demand: (problem, index in its batch)
            data = data[0].contact_data(data[1])
        return check_certificate(self.status, self.y, self.p, self.dual, data, rtol)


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

    def check(self, rtol: float = CHECK_RTOL) -> CertificateCheck:
        """Verify every grasp's certificate (:meth:`ForceClosureResult.check`).

        Returns:
            A :class:`~prehensile.results.CertificateCheck`, valid when every grasp's is;
            its ``values`` are ``grasps``, ``failed`` (how many checks fail) and the
            largest ``equilibrium_residual`` and ``span_residual`` over the batch.
        """
        checks = [self[b].check(rtol) for b in range(len(self))]
        failed = [b for b, c in enumerate(checks) if not c.valid]
        values = {
            "grasps": float(len(checks)),
            "failed": float(len(failed)),
            "equilibrium_residual": max((c["equilibrium_residual"] for c in checks), default=0.0),
            "span_residual": max((c["span_residual"] for c in checks), default=0.0),
        }
        if failed:
            b = failed[0]
            msg = f"{len(failed)} of {len(checks)} certificates fail; grasp {b}: "
            msg += checks[b].message
        else:
            msg = f"all {len(checks)} certificates hold"
        return CertificateCheck(not failed, "batch", msg, values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary of the arrays, one entry per grasp (non-finite: None)."""
        out: dict[str, Any] = jsonable(
            {
                "status": self.status,
                "is_prehensile": self.is_prehensile,
                "is_force_closure": self.is_force_closure,
                "y": self.y,
                "contact_forces": self.contact_forces,
                "friction_margins": self.friction_margins,
                "dual": self.dual,
                "margin_lower": self.margin_lower,
                "margin_upper": self.margin_upper,
                "iterations": self.iterations,
                "V": self.V,
            }
        )
        return out


def _single_result(batch: BatchForceClosureResult, b: int) -> ForceClosureResult:
    """The full result of grasp b of a batch (copies: it shares no array with the batch)."""
    problem = batch.problem
    dual = None
    normal_parts = None
    if not bool(batch.is_prehensile[b]) and np.all(np.isfinite(batch.dual[b])):
        lam = batch.dual[b]
        dual = tuple(lam[s].copy() for s in problem.slices)
        normal_parts = _normal_parts(problem, b, lam)
    return exact_result(
        problem,
        b,
        cast(Status, str(batch.status[b])),
        batch.y[b].copy(),
        batch.contact_forces[b].copy(),
        batch.friction_margins[b].copy(),
        dual,
        normal_parts,
        (float(batch.margin_lower[b]), float(batch.margin_upper[b])),
        int(batch.iterations[b]),
        float(batch.V[b]),
    )


def _normal_parts(problem: ForceClosureProblem, b: int, lam: FloatArray) -> list[float]:
    """n̄_iᵀλ_i in cone coordinates of grasp b's stacked p-space dual.

    The cone axis n̄_i has no torsion component, where alone λ_u = D⁻¹λ_p differs from λ_p:
    n̄_iᵀλ_i is the normal's product with the force components of λ_p (1 frictionless).
    """
    normals = problem.normals[b]
    share = []
    for i, (s, model) in enumerate(zip(problem.slices, problem.models, strict=True)):
        if model == "frictionless":
            share.append(float(lam[s.start]))
        else:
            share.append(float(normals[i] @ lam[s.start : s.start + problem.dim]))
    return share


def exact_result(
    problem: ForceClosureProblem,
    b: int,
    status: Status,
    y: FloatArray,
    p: FloatArray,
    sigma_f: FloatArray,
    dual: tuple[FloatArray, ...] | None,
    normal_parts: Sequence[float] | None,
    margin_bounds: tuple[float, float],
    iterations: int,
    V: float,
) -> ForceClosureResult:
    """The :class:`ForceClosureResult` of Algorithm 2 for grasp ``b`` of ``problem``.

    The one builder of an exact result, whether from the kernel's outputs for one grasp
    (:func:`~prehensile.closure.force.force_closure`) or from a batch result's arrays
    (``batch[b]``): the contact forces are views of ``p``, the blocking contacts
    (:func:`blocking_labels`) and the reason (:func:`reason_text`) follow from the rest.

    Args:
        problem: The problem the grasp belongs to.
        b: The grasp's index in ``problem``.
        status: The verdict.
        y: The internal-force coordinates reached.
        p: The stacked contact forces E_b y, an array of the result's own.
        sigma_f: σ_f,i of Eq. (11) per contact.
        dual: The dual certificate λ_i (p-space, one per contact), or None.
        normal_parts: n̄_iᵀλ_i per contact (cone coordinates), given with ``dual``.
        margin_bounds: (t_lower, t_upper), inf above when prehensile.
        iterations: Newton steps taken.
        V: V(0, y).
    """
    full = bool(problem.full_rank[b])
    blocking = () if normal_parts is None else blocking_labels(problem.labels, normal_parts)
    lower, upper = margin_bounds
    return grasp_result(
        status,
        full,
        y,
        tuple(p[s] for s in problem.slices),
        sigma_f,
        dual,
        margin_bounds,
        reason_text(status, full, problem, sigma_f, blocking, lower, upper),
        (problem, b),
        blocking=blocking,
        iterations=iterations,
        V=V,
    )


def grasp_result(
    status: Status,
    full: bool,
    y: FloatArray,
    forces: tuple[FloatArray, ...],
    sigma_f: FloatArray,
    dual: tuple[FloatArray, ...] | None,
    margin_bounds: tuple[float, float],
    reason: str | None,
    data: ContactData | tuple[ForceClosureProblem, int],
    *,
    blocking: tuple[str, ...] = (),
    iterations: int = 0,
    V: float = math.nan,
    method: Method = "exact",
) -> ForceClosureResult:
    """A :class:`ForceClosureResult`, whatever the method, its flags from the verdict.

    Prehensile (Definition 6) exactly when ``status`` is ``"prehensile"``; force closure
    when also ``full`` (rank G = d, Corollary 1). ``iterations`` and ``V`` are Algorithm 2's
    (0 and NaN for the methods decided by one solve: the pyramid LP, the Fig. 7
    reduction); ``data`` is what :meth:`ForceClosureResult.check` verifies against.
    """
    prehensile = status == "prehensile"
    # the dataclass's __init__ without its frozen per-field object.__setattr__ (~0.3 µs a
    # field, a fifth of a single test's Python time); a test checks every field, equal
    result = object.__new__(ForceClosureResult)
    result.__dict__.update(
        status=status, is_prehensile=prehensile, is_force_closure=prehensile and full,
        full_rank=full, y=y, contact_forces=forces, friction_margins=sigma_f, dual=dual,
        margin_bounds=margin_bounds, iterations=iterations, V=V, reason=reason,
        blocking_contacts=blocking, method=method, _data=data,
    )  # fmt: skip
    return result


def blocking_labels(labels: Sequence[str], normal_parts: Sequence[float]) -> tuple[str, ...]:
    """The contacts a dual certificate involves: normal parts n̄_iᵀλ_i above BLOCKING_SHARE.

    Args:
        labels: The contacts' names.
        normal_parts: n̄_iᵀλ_i (cone coordinates) per contact; negative parts count as 0.
    """
    share = [max(v, 0.0) for v in normal_parts]
    total = sum(share)
    if total <= 0:
        return ()
    return tuple(
        label for label, v in zip(labels, share, strict=True) if v > BLOCKING_SHARE * total
    )


def reason_text(
    status: str,
    full: bool,
    problem: ForceClosureProblem,
    sigma_f: FloatArray,
    blocking: tuple[str, ...],
    lower: float,
    upper: float,
) -> str | None:
    """Why a grasp is not prehensile / not force closure, in one sentence (None if it is).

    Args:
        status: The verdict.
        full: rank G = d.
        problem: The problem (for the contacts' labels and d).
        sigma_f: σ_f,i of Eq. (11) per contact (names the violated cones without a dual).
        blocking: The contacts the dual certificate involves.
        lower: The lower bound on t*.
        upper: The upper bound on t*.
    """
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
