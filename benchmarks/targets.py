"""The side-by-side measurements behind the project's performance targets.

Each ``*_rows(quick)`` function times prehensile and the tool a user would pick instead, on
the same inputs, interleaved (see ``common.py``), checks that both gave the same verdicts
(raising :class:`common.VerdictMismatch` if not) and returns :class:`common.Row` s. The
module benchmarks of the analyses (``bench_form_closure.py``, ``bench_hand_grasp.py``, ...)
are reused where they provide the alternative's code. ``benchmarks/run.py`` calls them all.

Targets (issue "Benchmarks against the tools users would pick instead"):

* form closure: >= 15x faster than scipy's HiGHS (random 3-D contact sets of 10 and 20
  contacts, a plain A or a Grasp; also Example 1 and planar sets);
* exact force closure: a single call >= 20x faster than Clarabel called directly, for every
  call shape (point contacts at 4, 10 and 20 contacts, soft fingers, frictionless contacts,
  planar, a defective hand, the Allegro hand's grasp); the batch path >= 50x per grasp;
* ``hand.grasp`` for the Allegro hand with 4 contacts within 5x of the bare Pinocchio
  floor (computeJointJacobians + getFrameJacobian, contact frames added to the model once);
  every call shape of ``bench_hand_grasp.py`` (origin given, soft fingers, frictionless, a
  user stiffness, a coupled and a planar hand) within 3x of its fingertip-frame floor; 10,000
  configurations from q to the exact force-closure verdict at >= 40,000 per second;
* the full ``analyse`` of an Allegro grasp, quality index and classic metrics included: <= 2 ms;
* Example 6's 121-configuration sweep through the URDF in under 1 s;
* the optimal grip on the exact cones >= 5x faster than Clarabel on the same SOCP, >= 20x
  faster than the problem written plainly in cvxpy; the capacity of an Allegro grasp over
  100 gravity directions in under 20 ms.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import common
import numpy as np
import pinocchio as pin
from common import Row, check_verdicts, interleaved, need, speedup_target

import prehensile as ph
from prehensile.closure.form_closure import MARGIN_TOL

#: |t*| or |margin| of the reference solver below this is within its tolerances: the input
#: is timed but its verdict not compared (interior-point and simplex tolerances ~1e-8).
DECISIVE = 1e-6
#: Agreement of hand.grasp's J with the Pinocchio floor's contact-frame Jacobians.
JACOBIAN_ATOL = 1e-10


def _settings(quick: bool) -> dict[str, Any]:
    """Rounds and time budget per comparison: tiny when only checking that things run."""
    return (
        {"rounds": 3, "budget": 0.05, "min_rounds": 2} if quick else {"rounds": 41, "budget": 3.0}
    )


# ====================================================================== form closure


def form_closure_rows(quick: bool = False) -> list[Row]:
    """``ph.form_closure`` (ProxQP) vs scipy's HiGHS on the textbook LP of Proposition 2.

    HiGHS solves max t s.t. A x = 0, x ≥ t, Σx ≤ 1 (``bench_form_closure.highs_textbook``,
    the LP a user would write) and the verdict adds the rank test a user needs too; prehensile
    does the whole test with its certificate checked.
    """
    from bench_form_closure import family, highs_textbook
    from problems import EXAMPLE1_GN

    rng = np.random.default_rng(1995)
    count = 6 if quick else 60
    families = [
        ("Example 1 cube, 7 contacts", [EXAMPLE1_GN] * (2 if quick else 20)),
        ("random 3-D, 10 contacts", family(rng, 10, False, count)),
        ("random 3-D, 20 contacts", family(rng, 20, False, count)),
        ("random planar, 6 contacts", family(rng, 6, True, count)),
    ]
    rows = []
    for name, problems in families:
        rows.append(_form_closure_row(name, problems, highs_textbook, quick))
    for n in (10, 20):
        grasps = _form_closure_grasps(rng, n, count)
        rows.append(_form_closure_row(f"from a Grasp, {n} contacts", grasps, highs_textbook, quick))
    return rows


def _form_closure_grasps(rng: np.random.Generator, n: int, count: int) -> list[ph.Grasp]:
    """Grasps of n frictionless contacts from the random 3-D contact sets (no hand).

    ``ph.form_closure(grasp)`` builds the constraint matrix itself; the HiGHS side is given
    ``ph.constraint_matrix(grasp)``, built inside its timed call too.
    """
    from problems import random_contacts

    spreads = (0.1, 0.3, 1.0)
    out = []
    for i in range(count):
        points, normals = random_contacts(rng, n, False, spreads[i % 3])
        contacts = [
            ph.Contact(p, v, friction=0.0, model="frictionless") for p, v in zip(points, normals)
        ]
        out.append(ph.Grasp.from_matrices(contacts))
    return out


def highs_verdict(A: np.ndarray, margin: float) -> bool:
    """The verdict a HiGHS user reaches: full row rank and a positive LP optimum."""
    return bool(margin > MARGIN_TOL and np.linalg.matrix_rank(A) == A.shape[0])


def _form_closure_row(
    name: str, problems: Sequence[np.ndarray | ph.Grasp], highs: Any, quick: bool
) -> Row:
    def ours() -> list[ph.FormClosureResult]:
        return [ph.form_closure(A) for A in problems]

    def theirs() -> list[tuple[float, bool]]:
        out = []
        for P in problems:
            A = ph.constraint_matrix(P) if isinstance(P, ph.Grasp) else P
            margin = highs(A)
            out.append((margin, highs_verdict(A, margin)))
        return out

    timings, results = interleaved({"ours": ours, "theirs": theirs}, **_settings(quick))
    mine = results["ours"]
    ref = results["theirs"]
    if not all(r.check() for r in mine):
        raise common.VerdictMismatch(f"form closure, {name}: a certificate failed its check")
    compared = check_verdicts(
        f"form closure, {name}",
        [r.is_form_closure for r in mine],
        [v for _, v in ref],
        other="HiGHS",
        # LP optima between MARGIN_TOL and DECISIVE are within the solvers' tolerances
        decisive=[t > DECISIVE or t <= MARGIN_TOL or not v for t, v in ref],
    )
    n = len(problems)
    closed = sum(r.is_form_closure for r in mine)
    row = Row(
        "form closure",
        name,
        timings["ours"].median / n,
        "scipy HiGHS",
        timings["theirs"].median / n,
        inputs=n,
        compared=compared,
        note=f"{closed}/{n} form closure",
    )
    return speedup_target(row, 15)


# ====================================================================== hand.grasp


def allegro_setup() -> tuple[ph.Hand, np.ndarray, list[ph.Contact]]:
    """The Allegro right hand at its neutral q, with a contact at each fingertip.

    Point contacts with friction (μ = 0.5), normals towards the fingertips' centroid, as in
    ``bench_hand_grasp.py``.
    """
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [
        ph.Contact(p, centre - p, friction=0.5, model="point_with_friction", link=t)
        for t, p in tips.items()
    ]
    return hand, q, contacts


class ContactFrameFloor:
    """The bare Pinocchio work behind a contact Jacobian, as a Pinocchio user writes it.

    A frame is added to a copy of the model at each contact point once (its link's frame,
    shifted to the contact); each call is ``computeJointJacobians`` plus one
    ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` per contact frame. Nothing else: no checks
    of q, no coupling, no G, K or E.
    """

    def __init__(self, hand: ph.Hand, q: np.ndarray, contacts: Sequence[ph.Contact]) -> None:
        self.model = pin.Model(hand.model)
        links = [str(c.link) for c in contacts]
        placements = hand.link_placements(q, links)
        self.fids = []
        for i, (c, name) in enumerate(zip(contacts, links)):
            link = self.model.frames[hand.frame_id(name)]
            T = placements[name]
            local = T[:3, :3].T @ (np.asarray(c.position) - T[:3, 3])
            frame = pin.Frame(
                f"contact_{i}",
                link.parentJoint,
                hand.frame_id(name),
                link.placement * pin.SE3(np.eye(3), local),
                pin.FrameType.OP_FRAME,
            )
            self.fids.append(self.model.addFrame(frame))
        self.data = self.model.createData()
        self.q_full = hand.q_full(q)

    def __call__(self) -> list[np.ndarray]:
        """computeJointJacobians, then the 6 x nv Jacobian of each contact frame."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self.q_full)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return [pin.getFrameJacobian(model, data, f, world) for f in self.fids]

    def jacobian(self, frames: Sequence[np.ndarray]) -> np.ndarray:
        """The stacked translational rows (3 per contact) of the floor's frame Jacobians."""
        # Pinocchio returns a 6-vector rather than a 6 x 1 matrix when nv = 1
        return np.vstack([np.reshape(Jf, (6, self.model.nv))[:3] for Jf in frames])


def hand_grasp_row(
    hand: ph.Hand, q: np.ndarray, contacts: Sequence[ph.Contact], quick: bool, case: str
) -> Row:
    """``hand.grasp`` against the contact-frame floor, with J checked against the floor's."""
    floor = ContactFrameFloor(hand, q, contacts)
    timings, results = interleaved(
        {"ours": lambda: hand.grasp(q, contacts), "floor": floor},
        **(_settings(quick) | {"rounds": 3 if quick else 2001}),
    )
    g: ph.Grasp = results["ours"]
    J_floor = floor.jacobian(results["floor"]) @ hand.coupling
    assert g.J is not None
    error = float(np.max(np.abs(g.J - J_floor)))
    if error > JACOBIAN_ATOL:
        raise common.VerdictMismatch(
            f"hand.grasp, {case}: J differs from Pinocchio's contact-frame Jacobians by {error:.3g}"
        )
    row = Row(
        "hand.grasp",
        case,
        timings["ours"].median,
        "Pinocchio floor",
        timings["floor"].median,
        compared=1,
        note=f"J equal to {JACOBIAN_ATOL:g}; m = {g.m}, h0 = {g.h0}, h = {g.h}",
        relation="floor",
    )
    row.target = "<= 5x floor"
    row.met = bool(row.overhead <= 5)
    return row


def hand_rows(quick: bool = False) -> list[Row]:
    """hand.grasp for the Allegro hand with 4 contacts vs the Pinocchio floor.

    Followed by the breakdown of ``bench_hand_grasp.py`` (whose own floor uses the
    fingertip frames rather than contact frames).
    """
    hand, q, contacts = allegro_setup()
    rows = [hand_grasp_row(hand, q, contacts, quick, "Allegro, 4 contacts, 16 DoF")]
    import bench_hand_grasp

    medians = bench_hand_grasp.measure(repeats=3 if quick else 5000)
    base = medians["pinocchio floor"]
    for name, seconds in medians.items():
        if name == "pinocchio floor":
            continue
        row = Row(
            "hand.grasp",
            name,
            seconds,
            "Allegro floor (fingertip frames)",
            base,
            note="bench_hand_grasp.py",
            relation="floor",
        )
        if name.startswith("hand.grasp"):  # every call shape of hand.grasp: <= 3x the floor
            row.target = "<= 3x floor"
            row.met = bool(row.overhead <= 3)
        rows.append(row)
    count = 200 if quick else 10000
    rates = bench_hand_grasp.bulk(count, check=20 if quick else 200)
    bulk = Row(
        "hand.grasp",
        f"bulk: {count} Allegro configurations, 4 carried contacts, q to exact verdict",
        1.0 / rates["bulk"],
        "one at a time",
        1.0 / rates["one at a time"],
        inputs=count,
        compared=20 if quick else 200,
        note=f"{rates['bulk']:,.0f} configurations/s; grasp_batch + force_closure_batch",
    )
    bulk.target = ">= 40,000 configurations/s"
    bulk.met = bool(rates["bulk"] >= 40000)
    rows.append(bulk)
    return rows


# ====================================================================== force closure


def clarabel_margin(E: np.ndarray, contacts: Sequence[ph.Contact]) -> float:
    """t* of the margin SOCP from one direct Clarabel call (nan if Clarabel did not solve)."""
    need("clarabel")
    from socp_oracle import margin

    return margin(E, contacts).t


def _fc_inputs(rng: np.random.Generator, count: int, n: int) -> list[ph.Grasp]:
    """The grasps of ``bench_force_closure.py`` (its ``grasps_3d``).

    Random 3-D grasps of n point contacts with friction, hands from 1 DoF (defective) to
    full rank.
    """
    from bench_force_closure import grasps_3d

    return grasps_3d(rng, count, n)


def _decisive(margins: Sequence[float]) -> list[bool]:
    return [math.isfinite(t) and abs(t) > DECISIVE for t in margins]


def force_closure_pair(
    grasps: Sequence[ph.Grasp], quick: bool, *, batch: bool = True, case: str = ""
) -> tuple[list[Row], dict[str, float]]:
    """Exact force closure, single and batched, vs Clarabel direct on the same grasps.

    Returns the rows and the medians per grasp (s) by side, for the scaling plots.
    """
    from prehensile.closure.force import force_closure, force_closure_batch

    def ours() -> list[bool]:
        return [force_closure(g).is_prehensile for g in grasps]

    def ours_batch() -> list[bool]:
        return list(force_closure_batch(grasps).is_prehensile)

    def clarabel() -> list[float]:
        return [clarabel_margin(g.E, g.contacts) for g in grasps]

    cases = {"ours": ours, "clarabel": clarabel}
    if batch:
        cases["batch"] = ours_batch
    timings, results = interleaved(cases, **_settings(quick))
    t = results["clarabel"]
    decisive = _decisive(t)
    ref = [x > 0 for x in t]
    n = len(grasps)
    labels = [f"grasp {i}" for i in range(n)]
    compared = check_verdicts(
        f"force closure{case}",
        results["ours"],
        ref,
        other="Clarabel",
        decisive=decisive,
        labels=labels,
    )
    per = {k: v.median / n for k, v in timings.items()}
    skipped = n - sum(decisive)
    note = f"{sum(results['ours'])}/{n} prehensile" + (
        f"; {skipped} within {DECISIVE:g} of the boundary not compared" if skipped else ""
    )
    rows = [
        speedup_target(
            Row(
                "force closure",
                f"single{case}",
                per["ours"],
                "Clarabel direct",
                per["clarabel"],
                inputs=n,
                compared=compared,
                note=note,
            ),
            20,
        )
    ]
    if batch:
        check_verdicts(
            f"force closure batch{case}",
            results["batch"],
            ref,
            other="Clarabel",
            decisive=decisive,
            labels=labels,
        )
        rows.append(
            speedup_target(
                Row(
                    "force closure",
                    f"batched, per grasp{case}",
                    per["batch"],
                    "Clarabel direct",
                    per["clarabel"],
                    inputs=n,
                    compared=compared,
                    note=note,
                ),
                50,
            )
        )
    return rows, per


def cvxpy_margin(E: np.ndarray, contacts: Sequence[ph.Contact]) -> float:
    """t* of the margin SOCP in cvxpy, solved by Clarabel; nan if it did not solve.

    Written the plain way, a new ``cp.Problem`` per grasp, as a user scoring grasps would.
    """
    cp = need("cvxpy")
    h = E.shape[1]
    y, t = cp.Variable(h), cp.Variable()
    total = 0
    cons = []
    start = 0
    for c in contacts:
        k = c.n_components
        Ei = E[start : start + k]
        start += k
        n = np.asarray(c.normal)
        fn = (n @ Ei) @ y
        total = total + fn
        # tangential part (I − n nᵀ) p_i of a point contact with friction
        cons.append(cp.norm((np.eye(k) - np.outer(n, n)) @ Ei @ y) <= c.friction * fn - t)
    cons.append(total == 1)
    problem = cp.Problem(cp.Maximize(t), cons)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return math.nan
    if problem.status == "infeasible":
        return -math.inf  # no internal force pushes on the object at all
    return float(t.value) if problem.status == "optimal" and t.value is not None else math.nan


def force_closure_rows(quick: bool = False) -> list[Row]:
    """Exact force closure vs Clarabel direct (single, batched) and vs cvxpy + Clarabel.

    Random 3-D grasps of 3 point contacts with friction, random μ, hand Jacobians from 1 DoF
    (defective) to full rank (``tests/socp_oracle.random_grasp``), single and batched; then
    a single call on every call shape of ``bench_force_closure.call_shapes``. Clarabel
    solves the margin SOCP of ``tests/socp_oracle.py`` (max t, ‖f_t,i‖ ≤ μ_i f_n,i − t,
    Σ f_n = 1, p = E y); prehensile iff t* > 0.
    """
    from bench_force_closure import call_shapes

    from prehensile.closure.force import force_closure

    rng = np.random.default_rng(4)
    grasps = _fc_inputs(rng, 6 if quick else 200, 3)
    rows, _ = force_closure_pair(grasps, quick, case=", 3 contacts")
    for shape, family in call_shapes(np.random.default_rng(17), 4 if quick else 60):
        rows += force_closure_pair(family, quick, batch=False, case=f", {shape}")[0]
    few = grasps[: 4 if quick else 40]
    try:
        need("cvxpy")
    except common.MissingTool as exc:
        if not quick:
            raise
        rows.append(
            Row(
                "force closure",
                "single, 3 contacts",
                math.nan,
                "cvxpy + Clarabel",
                note=f"skipped: {exc}",
            )
        )
        return rows

    def ours() -> list[bool]:
        return [force_closure(g).is_prehensile for g in few]

    def theirs() -> list[float]:
        return [cvxpy_margin(g.E, g.contacts) for g in few]

    timings, results = interleaved({"ours": ours, "cvxpy": theirs}, **_settings(quick))
    t = results["cvxpy"]
    compared = check_verdicts(
        "force closure vs cvxpy",
        results["ours"],
        [x > 0 for x in t],
        other="cvxpy",
        decisive=_decisive(t),
    )
    n = len(few)
    rows.append(
        Row(
            "force closure",
            "single, 3 contacts",
            timings["ours"].median / n,
            "cvxpy + Clarabel",
            timings["cvxpy"].median / n,
            inputs=n,
            compared=compared,
            note="a new cvxpy Problem per grasp, as plainly written",
        )
    )
    return rows


# ====================================================================== analyse

#: ``analyse`` of the Allegro grasp, quality index and classic metrics included (seconds).
ANALYSE_TARGET = 2e-3
ANALYSE_TARGET_TEXT = "<= 2 ms"


def analyse_rows(quick: bool = False) -> list[Row]:
    """The full ``analyse`` of the Allegro grasp, alone and after ``hand.grasp``.

    Checked against the independent tools: its form-closure verdict against HiGHS, its
    force-closure verdict against Clarabel's margin, and both certificates.
    """
    from bench_form_closure import highs_textbook

    from prehensile.outputs.analysis import analyse

    hand, q, contacts = allegro_setup()
    g = hand.grasp(q, contacts)
    timings, results = interleaved(
        {
            "analyse": lambda: analyse(g),
            "grasp+analyse": lambda: analyse(hand.grasp(q, contacts)),
        },
        **(_settings(quick) | {"rounds": 2 if quick else 21}),
    )
    report = results["analyse"]
    if not report.form_closure.check() or not report.force_closure.check():
        raise common.VerdictMismatch("analyse, Allegro: a certificate failed its check")
    A = ph.constraint_matrix(g)
    margin = highs_textbook(A)
    check_verdicts(
        "analyse, form closure",
        [report.form_closure.is_form_closure],
        [highs_verdict(A, margin)],
        other="HiGHS",
        decisive=[margin > DECISIVE or margin <= MARGIN_TOL],
    )
    t = clarabel_margin(g.E, g.contacts)
    check_verdicts(
        "analyse, force closure",
        [report.force_closure.is_prehensile],
        [t > 0],
        other="Clarabel",
        decisive=_decisive([t]),
    )
    parts = ", ".join(
        f"{k} {common.fmt_time(v)}" for k, v in report.seconds.items() if k != "total"
    )
    fc = report.force_closure
    verdict = "force closure" if fc.is_force_closure else "not force closure"
    median = timings["analyse"].median
    return [
        Row(
            "analyse",
            "Allegro, 4 contacts",
            median,
            compared=2,
            relation="absolute",
            target=ANALYSE_TARGET_TEXT,
            met=bool(median <= ANALYSE_TARGET),
            note=f"{verdict} (HiGHS and Clarabel agree); one call: {parts}",
        ),
        Row(
            "analyse",
            "Allegro, hand.grasp + analyse",
            timings["grasp+analyse"].median,
            relation="absolute",
        ),
    ]


# ====================================================================== Example 6 sweep

#: Example 6: force closure exactly for 15° < θ < 105° (paper text), the best at θ = 60°.
EXAMPLE6_RANGE = (15.0, 105.0)
EXAMPLE6_OPTIMUM = 60.0


def sweep_rows(quick: bool = False) -> list[Row]:
    """Example 6 through the star-gripper URDF, θ = 0…120° in 1° steps.

    Times the code of ``examples/star_gripper_sweep.py`` from contacts to verdicts: the
    121 grasps through the URDF (``urdf_grasp``: Pinocchio kinematics, G, J, K, E), then its
    ``sweep``: the quality index of Section 4 along θ, each θ warm-started from the previous
    optimum (the paper's Fig. 9 procedure), and exact force closure at each θ. Checked
    against the paper: force closure exactly for 15° < θ < 105°, the best grasp at 60°.
    """
    if str(common.ROOT / "examples") not in sys.path:
        sys.path.insert(0, str(common.ROOT / "examples"))
    import star_gripper_sweep as example

    hand = ph.load_hand("star_gripper")
    thetas = [float(t) for t in example.THETAS][:: 10 if quick else 1]

    def run() -> tuple[np.ndarray, np.ndarray]:
        return example.sweep([example.urdf_grasp(hand, th) for th in thetas])

    settings = _settings(quick) | {"rounds": 2 if quick else 7}
    timings, results = interleaved({"sweep": run}, **settings)
    quality, closure = results["sweep"]
    lo, hi = EXAMPLE6_RANGE
    check_verdicts(
        "Example 6 sweep",
        [bool(c) for c in closure],
        [lo < th < hi for th in thetas],
        other="the paper (15° < θ < 105°)",
        decisive=[th not in EXAMPLE6_RANGE for th in thetas],  # the boundary is marginal
        labels=[f"θ = {th:g}°" for th in thetas],
    )
    best = thetas[int(np.argmax(quality))]
    if best != EXAMPLE6_OPTIMUM:
        raise common.VerdictMismatch(
            f"Example 6 sweep: best quality at θ = {best:g}°, the paper's optimum is 60°"
        )
    n = len(thetas)
    full = n == 121
    return [
        Row(
            "Example 6 sweep",
            f"{n} configurations through the URDF",
            timings["sweep"].median,
            inputs=n,
            compared=sum(th not in EXAMPLE6_RANGE for th in thetas),
            relation="absolute",
            target="< 1 s" if full else None,
            met=bool(timings["sweep"].median < 1.0) if full else None,
            note="hand.grasp, warm-started quality index, force closure; "
            f"{int(np.sum(closure))} force closure, best θ = {best:g}°",
        )
    ]


# ====================================================================== loads

#: The optimal grip's effort and the capacity agree with Clarabel's to this relative
#: tolerance (the grip's gap is 1e-8, the capacity's bounds 1e-6 apart).
LOADS_RTOL = 1e-6


def allegro_loads(count: int) -> tuple[ph.Grasp, np.ndarray, np.ndarray]:
    """The Allegro grasp of :func:`allegro_setup`, its URDF effort limits and ``count`` loads.

    A 0.2 kg object whose centre of mass is 1 cm above the fingertips' centroid, gravity in
    ``count`` orientations (:func:`prehensile.gravity_directions`).
    """
    hand, q, contacts = allegro_setup()
    g = hand.grasp(q, contacts)
    centre = np.mean([c.position for c in contacts], axis=0) + np.array([0.0, 0.0, 0.01])
    load = ph.Load(mass=0.2, center_of_mass=centre, gravity=ph.gravity_directions(count))
    return g, np.asarray(hand.effort_limits, dtype=float), load.wrenches(g)


def cvxpy_grip(grasp: ph.Grasp, w: np.ndarray, limits: np.ndarray) -> float:
    """The least torque effort holding w, written plainly in cvxpy (nan if not solved)."""
    cp = need("cvxpy")
    from grip_oracle import metric, particular

    f_min = ph.GripSettings().min_normal_force
    E, J = grasp.E, grasp.J
    p_w = particular(grasp, w)
    y = cp.Variable(E.shape[1])
    p = p_w + E @ y
    cons = []
    for c, s in zip(grasp.contacts, grasp.slices, strict=True):
        n = np.asarray(c.normal)
        ps = p[s.start : s.stop]
        tangential = (np.eye(3) - np.outer(n, n)) @ ps
        cons.append(cp.norm(tangential) <= c.friction * (n @ ps - f_min))
    tau = J.T @ p
    cons += [tau <= limits, -tau <= limits]
    M = metric(grasp, "torque", ph.GripSettings().torque_force_weight)
    problem = cp.Problem(cp.Minimize(0.5 * cp.quad_form(p, cp.psd_wrap(M))), cons)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return math.nan
    return float(problem.value) if problem.status == "optimal" else math.nan


def _agree(name: str, ours: Sequence[Any], theirs: Sequence[float], other: str) -> int:
    """Compare held verdicts and efforts (nan: not held); raise VerdictMismatch otherwise."""
    compared = check_verdicts(
        name, [r.held for r in ours], [math.isfinite(v) for v in theirs], other=other
    )
    for i, (r, v) in enumerate(zip(ours, theirs, strict=True)):
        if r.held and not abs(r.effort - v) <= LOADS_RTOL * abs(v):
            raise common.VerdictMismatch(
                f"{name}: load {i}: effort {r.effort:.10g}, {other} {v:.10g}"
            )
    return compared


def loads_rows(quick: bool = False) -> list[Row]:
    """The optimal grip and the capacity of the Allegro grasp against Clarabel and cvxpy.

    Optimal grip: the least torque effort on the exact cones within the URDF's effort limits
    (``ph.optimal_grip``) against Clarabel solving the same SOCP (``tests/grip_oracle.grip``,
    p_w by numpy's pseudo-inverse, cones from each contact's frame) and against the problem
    written plainly in cvxpy; efforts compared to 1e-6. Capacity: the largest multiple of
    each of 100 loads (gravity in 100 orientations) held, against 100 Clarabel SOCPs.
    """
    from grip_oracle import capacity, grip

    need("clarabel")
    count = 4 if quick else 20
    g, limits, W = allegro_loads(count)

    def ours() -> list[ph.GripResult]:
        return [ph.optimal_grip(g, w, limits) for w in W]

    def pyramid() -> list[ph.GripResult]:
        return [ph.optimal_grip(g, w, limits, method="pyramid") for w in W]

    def clarabel() -> list[float]:
        return [grip(g, w, limits).value for w in W]

    timings, results = interleaved(
        {"ours": ours, "pyramid": pyramid, "clarabel": clarabel}, **_settings(quick)
    )
    if not all(r.check() for r in results["ours"] + results["pyramid"]):
        raise common.VerdictMismatch("optimal grip, Allegro: a certificate failed its check")
    compared = _agree("optimal grip", results["ours"], results["clarabel"], "Clarabel")
    steps = np.mean([r.iterations for r in results["ours"]])
    pyramid_gap = max(
        (p.effort - r.effort) / r.effort
        for p, r in zip(results["pyramid"], results["ours"], strict=True)
        if p.held and r.held
    )
    case = "Allegro, 4 contacts, 16 limited joints"
    rows = [
        speedup_target(
            Row("optimal grip", case, timings["ours"].median / count, "Clarabel direct",
                timings["clarabel"].median / count, inputs=count, compared=compared,
                note=f"exact cones; {sum(r.held for r in results['ours'])}/{count} held, "
                f"{steps:.1f} interior-point iterations on average")
        , 5),
        Row("optimal grip", "Allegro, pyramid QP (ProxQP)", timings["pyramid"].median / count,
            inputs=count, relation="absolute",
            note="method='pyramid': the 8-edge inscribed pyramids most tools solve; each "
            f"a grip (checked), {pyramid_gap:.2g} more effort than the exact optimum at most"),
    ]  # fmt: skip
    few = W[: 2 if quick else 5]
    try:
        need("cvxpy")
    except common.MissingTool as exc:
        if not quick:
            raise
        rows.append(Row("optimal grip", case, math.nan, "cvxpy + Clarabel", note=f"skipped: {exc}"))
    else:
        t2, r2 = interleaved(
            {
                "ours": lambda: [ph.optimal_grip(g, w, limits) for w in few],
                "cvxpy": lambda: [cvxpy_grip(g, w, limits) for w in few],
            },
            **(_settings(quick) | {"rounds": 3 if quick else 11}),
        )
        compared = _agree("optimal grip vs cvxpy", r2["ours"], r2["cvxpy"], "cvxpy")
        rows.append(
            speedup_target(
                Row("optimal grip", case, t2["ours"].median / len(few), "cvxpy + Clarabel",
                    t2["cvxpy"].median / len(few), inputs=len(few), compared=compared,
                    note="a new cvxpy Problem per load, as plainly written")
            , 20)
        )  # fmt: skip
    rows.append(capacity_row(quick, capacity))
    return rows


def capacity_row(quick: bool, capacity: Any) -> Row:
    """``ph.load_capacity`` over 100 gravity directions of the Allegro grasp (< 20 ms)."""
    count = 10 if quick else 100
    g, limits, W = allegro_loads(count)
    load = ph.Load(wrench=W)
    timings, results = interleaved(
        {
            "ours": lambda: ph.load_capacity(g, load, limits),
            "clarabel": lambda: [capacity(g, w, limits).value for w in W],
        },
        **(_settings(quick) | {"rounds": 3 if quick else 21}),
    )
    r, ref = results["ours"], np.array(results["clarabel"])
    if not r.check():
        raise common.VerdictMismatch(f"capacity, Allegro: {r.check().message}")
    finite = np.isfinite(ref)
    statuses = np.array([s == "bounded" for s in r.statuses])
    compared = check_verdicts("capacity", list(statuses), list(finite), other="Clarabel")
    if not np.allclose(r.capacities[finite], ref[finite], rtol=LOADS_RTOL, atol=0):
        worst = float(np.max(np.abs(r.capacities[finite] / ref[finite] - 1)))
        raise common.VerdictMismatch(f"capacity: relative difference {worst:.2g} from Clarabel")
    seconds = timings["ours"].median
    full = count == 100
    return Row(
        "capacity",
        f"Allegro, {count} gravity directions",
        seconds,
        "Clarabel, one SOCP per direction",
        timings["clarabel"].median,
        inputs=count,
        compared=compared,
        target="< 20 ms" if full else None,
        met=bool(seconds < 0.020) if full else None,
        note=f"worst direction {r.worst_direction}: s* = {r.capacity:.4g} "
        f"({r.force_capacity[r.worst_direction]:.3g} N), bounds certified both sides",
    )
