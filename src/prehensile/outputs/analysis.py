"""One call that answers everything the paper asks of a grasp: :func:`analyse`."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..closure.force import ForceClosureProblem, ForceClosureResult, force_closure
from ..closure.form_closure import FormClosureResult, form_closure
from ..closure.free_motion_cone import FreeMotionCone, free_motion_cone
from ..errors import InvalidInputError
from ..model.contact import Contact, contact_patches
from ..model.grasp import Grasp
from ..model.grasp_matrix import constraint_matrix
from ..numerics.jsonable import jsonable
from ..quality.index import DEFAULT_QUALITY, QualityResult, quality_index
from ..quality.loads import Load
from ..quality.metrics import ClassicMetrics, classic_metrics
from ..results import CertificateCheck
from .load_analysis import LoadReport, analyse_load

#: Above this many contacts the free-motion cone (C(n, d−1) intersections) is skipped.
MAX_CONE_CONTACTS = 20


@dataclass(frozen=True)
class GraspReport:
    """Everything :func:`analyse` found about one grasp.

    Attributes:
        grasp: The grasp analysed.
        form_closure: Form closure of the frictionless reading of the contacts (Section 2).
        free_motion: The free-motion cone (Algorithm 1), or None when skipped.
        force_closure: The exact force-closure test (Algorithm 2) with its certificate.
        quality: The index 1/V̄ of Section 4, or None when skipped.
        metrics: The kinematics-blind classic metrics, or None when skipped.
        seconds: Wall time of each part of the analysis.
        load: What the grasp does under the load it was given (the optimal grip, the
            capacity, the stiffness), or None without a load.
    """

    grasp: Grasp
    form_closure: FormClosureResult
    free_motion: FreeMotionCone | None
    force_closure: ForceClosureResult
    quality: QualityResult | None
    metrics: ClassicMetrics | None
    seconds: dict[str, float] = field(default_factory=dict)
    load: LoadReport | None = None

    @property
    def status(self) -> str:
        """The force-closure verdict's status (``prehensile``, ``not_prehensile``, ...)."""
        return self.force_closure.status

    def check(self) -> CertificateCheck:
        """Every part's certificate checked without its solver; valid when all of them are.

        The values are each part's validity (1.0 or 0.0) by part name; with a load, ``load``
        is :meth:`LoadReport.check` (the grip, the capacities, the stiffness, and the grip's
        verdict against the capacity).
        """
        parts: dict[str, Any] = {
            "form_closure": self.form_closure,
            "free_motion": self.free_motion,
            "force_closure": self.force_closure,
            "quality": self.quality,
            "load": self.load,
        }
        checks = {name: r.check() for name, r in parts.items() if r is not None}
        failed = [f"{name}: {c.message}" for name, c in checks.items() if not c]
        return CertificateCheck(
            not failed,
            "report",
            "; ".join(failed)
            if failed
            else f"{len(checks)} certificates hold: {', '.join(checks)}",
            {name: float(bool(c)) for name, c in checks.items()},
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dictionary of the whole report (numbers, strings, lists, None)."""
        g = self.grasp
        hand = g.hand
        contacts = []
        for i, (c, s) in enumerate(zip(g.contacts, g.slices, strict=True)):
            fc = self.force_closure
            contacts.append(
                {
                    "index": i,
                    "name": c.label,
                    "link": c.link,
                    "model": c.model,
                    "position": c.position,
                    "normal": c.normal,
                    "friction": c.friction,
                    "torsional_friction": c.torsional_friction,
                    "force": fc.contact_forces[i],
                    "friction_margin": fc.friction_margins[i],
                    "columns": [s.start, s.stop],
                    "patch": c.patch,
                }
            )
        out: dict[str, Any] = {
            "hand": None
            if hand is None
            else {
                "name": hand.name,
                "urdf": str(hand.urdf_path),
                "dof": hand.nq,
                "joint_names": list(hand.joint_names),
            },
            "q": g.q,
            "object_origin": g.object_origin,
            "d": g.d,
            "m": g.m,
            "rank_G": g.rank_G,
            "rank_J": g.rank_J,
            "h0": g.h0,
            "h": g.h,
            "is_defective": g.is_defective,
            "contacts": contacts,
            "patches": patch_entries(g.contacts),
            "status": self.status,
            "form_closure": self.form_closure.to_dict(),
            "free_motion": None if self.free_motion is None else self.free_motion.to_dict(),
            "force_closure": self.force_closure.to_dict(),
            "quality": None if self.quality is None else self.quality.to_dict(),
            "metrics": None if self.metrics is None else self.metrics.to_dict(),
            "load": None if self.load is None else self.load.to_dict(),
            "seconds": self.seconds,
        }
        return jsonable(out)


def patch_entries(contacts: tuple[Contact, ...]) -> list[dict[str, Any]]:
    """The report's ``patches``: each contact patch, its vertex contacts by index, its size.

    A patch is the corners of one flat contact region (``Contact.patch`` names it); its
    ``contacts`` index the report's ``contacts``, in order around the polygon.
    """
    out = []
    for p in contact_patches(contacts):
        out.append(
            {
                "name": p.name,
                "link": p.link,
                "contacts": [i for i, c in enumerate(contacts) if c.patch == p.name],
                "normal": p.normal,
                "centroid": p.centroid,
                "area": p.area,
                "mean_radius": p.mean_radius,
            }
        )
    return out


def analyse(
    grasp: Grasp,
    *,
    quality: bool = True,
    metrics: bool = True,
    free_motion: bool = True,
    f_min: float = DEFAULT_QUALITY.f_min,
    f_max: float = DEFAULT_QUALITY.f_max,
    kappa: float = DEFAULT_QUALITY.kappa,
    load: Load | ArrayLike | None = None,
    effort_limits: ArrayLike | Mapping[str, float] | None = None,
    gravity_directions: int | ArrayLike | None = None,
) -> GraspReport:
    """Run every analysis on a grasp: ranks, Eq. (10), form and force closure, quality.

    With a ``load``, also what the grasp does under it
    (:func:`~prehensile.outputs.load_analysis.analyse_load`): the optimal grip, the capacity
    (over ``gravity_directions`` too), the grasp stiffness; without one, nothing more is
    computed.

    Args:
        grasp: The grasp.
        quality: Compute the Section 4 index.
        metrics: Compute the classic (kinematics-blind) metrics.
        free_motion: Compute the free-motion cone (skipped above ``MAX_CONE_CONTACTS``).
        f_min: Minimum normal force of the quality index (N; the paper's 0.1 by default,
            :class:`~prehensile.quality.index.QualitySettings`).
        f_max: Maximum contact force of the quality index (N; 100 by default).
        kappa: Barrier margin κ of the quality index (1e-5 by default).
        load: A :class:`~prehensile.Load` of one wrench (a mass under one gravity vector),
            or the wrench (d entries about ``grasp.object_origin``).
        effort_limits: Overrides of the hand's effort limits (one per actuated DoF, or
            {DoF name: value}; inf: unbounded); with a load only.
        gravity_directions: The object's orientations whose capacity is wanted: a count,
            or gravity vectors (N x 3; N x 2 planar); with a mass load only.

    Returns:
        The :class:`GraspReport`; ``report.to_dict()`` is JSON-safe.

    Raises:
        InvalidInputError: for a grasp that is not a Grasp, or a bad load, effort limit or
            gravity direction (naming the argument).
    """
    if not isinstance(grasp, Grasp):
        raise InvalidInputError(f"analyse needs a prehensile.Grasp, got {type(grasp).__name__}")
    if load is None and (effort_limits is not None or gravity_directions is not None):
        given = "effort_limits" if effort_limits is not None else "gravity_directions"
        raise InvalidInputError(f"{given} goes with a load: give analyse a load too")
    seconds: dict[str, float] = {}

    def timed(name: str, fn: Any, *args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        result = fn(*args, **kwargs)
        seconds[name] = time.perf_counter() - t0
        return result

    # the constraint matrix GN and the force-closure problem are built once: the form
    # closure's A serves the free-motion cone, Algorithm 2's arrays the quality index
    fc = timed("form_closure", lambda: form_closure(constraint_matrix(grasp)))
    cone = None
    if free_motion and len(grasp.contacts) <= MAX_CONE_CONTACTS:
        cone = timed("free_motion", free_motion_cone, fc.A)

    def exact() -> tuple[ForceClosureProblem, ForceClosureResult]:
        problem = ForceClosureProblem.from_grasp(grasp)
        return problem, force_closure(problem)

    problem, force = timed("force_closure", exact)
    q = None
    if quality:
        q = timed("quality", quality_index, problem, f_min=f_min, f_max=f_max, kappa=kappa)
    m = timed("metrics", classic_metrics, grasp) if metrics else None
    held = None
    if load is not None:
        held = timed("load", analyse_load, grasp, load, effort_limits, gravity_directions)
    seconds["total"] = float(np.sum(list(seconds.values())))
    return GraspReport(grasp, fc, cone, force, q, m, seconds, held)
