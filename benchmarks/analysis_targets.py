"""Side-by-side targets of two analyses: the free-motion cone and the Section 4 index.

* ``free_motion_cone`` against cdd's double description (pycddlib), 8, 12 and 20 contacts in
  space: the same extreme rays (up to scaling), the same lineality space and the same
  classification (A.D., S.A.D.), derived here from cdd's generators; target: at least as
  fast as cdd.
* ``quality_index`` against ``scipy.optimize.minimize`` (L-BFGS-B, with the gradient) on the
  same V̄ of Section 4, written here from the contacts and E alone, started inside the cones
  (from the force-closure certificate, untimed); the same optimum to 1e-6 relative or the
  benchmark fails; target: 20 times faster. L-BFGS-B is the scipy method that reaches that
  optimum in one call on these grasps (BFGS stops short on some without a restart).

Both follow ``common.py``'s protocol (same inputs, interleaved rounds, medians, answers
compared); ``benchmarks/run.py`` calls them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import common
import numpy as np
from common import Row, interleaved, need, speedup_target

import prehensile as ph

#: Relative agreement of the index with scipy's minimum that the target requires.
INDEX_RTOL = 1e-6
#: Two unit rays are one when their cosine exceeds 1 − RAY_TOL (cdd's floating point).
RAY_TOL = 1e-7
#: Singular values below this fraction of the largest count as zero in the classification
#: derived from cdd's generators.
RANK_TOL = 1e-9


def _settings(quick: bool) -> dict[str, Any]:
    """Rounds and time budget per comparison (as ``targets.py``): tiny when only checking."""
    if quick:
        return {"rounds": 3, "budget": 0.05, "min_rounds": 2}
    return {"rounds": 41, "budget": 3.0}


# ====================================================================== free-motion cone


def lifted_contacts(rng: np.random.Generator, n: int) -> np.ndarray:
    """GN of n random contacts on the lower half of a sphere pushing up (a cone with rays)."""
    from problems import gn_matrix, random_contacts

    points, normals = random_contacts(rng, n, False, 0.2)
    points[:, 2] = -np.abs(points[:, 2])
    normals[:, 2] = np.abs(normals[:, 2])
    return gn_matrix(points, normals)


def cdd_generators(A: np.ndarray) -> Any:
    """The generators of {u : Aᵀu ≥ 0} by cdd: what is timed."""
    cdd = need("cdd")
    rows = [[0.0, *A[:, i]] for i in range(A.shape[1])]
    mat = cdd.matrix_from_array(rows, rep_type=cdd.RepType.INEQUALITY)
    return cdd.copy_generators(cdd.polyhedron_from_matrix(mat))


def cdd_cone(A: np.ndarray, gen: Any) -> tuple[np.ndarray, np.ndarray, bool, bool]:
    """Lineality basis, unit rays orthogonal to it, A.D. and S.A.D. from cdd's generators."""
    d = A.shape[0]
    arr = np.array(gen.array, dtype=float).reshape(-1, d + 1)
    lin = sorted(gen.lin_set)
    L = arr[lin, 1:].T if lin else np.zeros((d, 0))
    if L.shape[1]:
        U, s, _ = np.linalg.svd(L, full_matrices=False)
        L = U[:, s > RANK_TOL * s[0]]
    rays = []
    for i in range(arr.shape[0]):
        if i in lin or arr[i, 0] != 0.0:  # lineality, or the origin vertex
            continue
        r = arr[i, 1:] - L @ (L.T @ arr[i, 1:])
        if np.linalg.norm(r) > RANK_TOL:
            rays.append(r / np.linalg.norm(r))
    R = np.array(rays).T.reshape(d, -1)
    rank = 0
    if R.shape[1]:
        s = np.linalg.svd(R, compute_uv=False)
        rank = int(np.sum(s > RANK_TOL * s[0]))
    return L, R, bool(L.shape[1] or R.shape[1]), L.shape[1] + rank == d


def same_cone(cone: ph.FreeMotionCone, ref: tuple[np.ndarray, np.ndarray, bool, bool]) -> bool:
    """Same lineality subspace, same rays up to scaling, same classification."""
    L, R, accessible, strongly = ref
    if cone.lineality.shape != L.shape or cone.rays.shape != R.shape:
        return False
    if L.shape[1] and not np.allclose(cone.lineality @ cone.lineality.T, L @ L.T, atol=1e-8):
        return False
    if R.shape[1]:
        cos = cone.rays.T @ R
        if not (np.all(cos.max(axis=0) > 1 - RAY_TOL) and np.all(cos.max(axis=1) > 1 - RAY_TOL)):
            return False
    return (cone.is_accessible, cone.is_strongly_accessible) == (accessible, strongly)


def free_motion_rows(quick: bool = False) -> list[Row]:
    """``free_motion_cone`` vs cdd at 8, 12 and 20 contacts in space (per cone)."""
    need("cdd")
    rng = np.random.default_rng(1995)
    count = 2 if quick else 6
    rows = []
    for n in (8, 12, 20):
        problems = [lifted_contacts(rng, n) for _ in range(count)]

        def ours(problems: Sequence[np.ndarray] = problems) -> list[ph.FreeMotionCone]:
            return [ph.free_motion_cone(A) for A in problems]

        def theirs(problems: Sequence[np.ndarray] = problems) -> list[Any]:
            return [cdd_generators(A) for A in problems]

        timings, results = interleaved({"ours": ours, "cdd": theirs}, **_settings(quick))
        agree = [
            same_cone(c, cdd_cone(A, gen))
            for c, gen, A in zip(results["ours"], results["cdd"], problems)
        ]
        common.check_verdicts(
            f"free-motion cone, {n} contacts",
            agree,
            [True] * len(agree),
            other="cdd (rays, lineality, classification)",
        )
        if not all(c.check() for c in results["ours"]):
            raise common.VerdictMismatch(f"free-motion cone, {n} contacts: a cone failed check()")
        rays = np.mean([c.rays.shape[1] for c in results["ours"]])
        rows.append(
            speedup_target(
                Row(
                    "free-motion cone",
                    f"{n} contacts in space",
                    timings["ours"].median / count,
                    "cdd (pycddlib)",
                    timings["cdd"].median / count,
                    inputs=count,
                    compared=count,
                    note=f"{rays:.0f} rays on average; same rays, lineality and A.D./S.A.D.",
                ),
                1,
            )
        )
    return rows


# ====================================================================== quality index


def vbar(grasp: ph.Grasp, f_min: float, f_max: float, kappa: float, eps: float) -> Callable:
    """V̄(y) and its gradient for point contacts with friction, from E and the contacts.

    σ_f = α_i ‖p_i‖_ε − n_iᵀp_i (Eq. 11), σ_m = f_min − n_iᵀp_i (Eq. 13), σ_M = ‖p_i‖_ε − f_max,
    p_i = E_i y, ‖p‖_ε = √(‖p‖² + ε²) (the index's smoothed norm), each behind 1/(2σ²) for
    σ < −κ and Lemma 3's quadratic beyond (Eq. 15).
    """
    a, b, c = 1.5 / kappa**4, 4.0 / kappa**3, 3.0 / kappa**2
    E = np.stack([grasp.E[sl] for sl in grasp.slices])  # (n, 3, h)
    normals = np.array([con.normal for con in grasp.contacts])
    alpha = np.array([1 / math.sqrt(1 + con.friction**2) for con in grasp.contacts])
    NE = np.einsum("nk,nkh->nh", normals, E)  # normal-force rows
    n = len(alpha)

    def value_and_gradient(y: np.ndarray) -> tuple[float, np.ndarray]:
        p = E @ y
        s = np.sqrt((p * p).sum(axis=1) + eps**2)
        fn = NE @ y
        sig = np.concatenate([alpha * s - fn, f_min - fn, s - f_max])
        inside = sig < -kappa
        safe = np.where(inside, sig, -1.0)
        V = np.where(inside, 0.5 / safe**2, a * sig**2 + b * sig + c)
        dV = np.where(inside, -1.0 / safe**3, 2 * a * sig + b)
        ds = np.einsum("nk,nkh->nh", p / s[:, None], E)  # ∂‖p_i‖_ε/∂y
        grad = (
            (dV[:n, None] * (alpha[:, None] * ds - NE)).sum(axis=0)
            - (dV[n : 2 * n, None] * NE).sum(axis=0)
            + (dV[2 * n :, None] * ds).sum(axis=0)
        )
        return float(V.sum()), grad

    return value_and_gradient


def scipy_index(grasp: ph.Grasp, y0: np.ndarray) -> float:
    """1/min V̄ by scipy.optimize.minimize (L-BFGS-B, analytic gradient) from y0."""
    from scipy.optimize import minimize

    s = ph.QualitySettings()
    fg = vbar(grasp, s.f_min, s.f_max, s.kappa, s.norm_smoothing * s.f_min)
    r = minimize(fg, y0, jac=True, method="L-BFGS-B", options={"gtol": 1e-12, "ftol": 1e-15})
    return 1.0 / float(r.fun)


def interior_start(grasp: ph.Grasp) -> np.ndarray:
    """The force-closure certificate, its largest force √(f_min f_max): inside every cone."""
    s = ph.QualitySettings()
    fc = ph.force_closure(grasp)
    top = max(float(np.linalg.norm(f)) for f in fc.contact_forces)
    return np.asarray(fc.y * (math.sqrt(s.f_min * s.f_max) / top), dtype=float)


def prehensile_grasps(rng: np.random.Generator, count: int) -> list[ph.Grasp]:
    """Random 3-D grasps of 3 point contacts with friction that are prehensile."""
    from socp_oracle import random_grasp

    out: list[ph.Grasp] = []
    while len(out) < count:
        g = random_grasp(rng, n=3, planar=False, models="point_with_friction", spread=0.3)
        if ph.force_closure(g).is_prehensile:
            out.append(g)
    return out


def quality_rows(quick: bool = False) -> list[Row]:
    """``quality_index`` vs scipy's minimiser on the same V̄: Allegro, and random grasps."""
    from targets import allegro_setup

    need("scipy")
    hand, q, contacts = allegro_setup()
    families = [
        ("Allegro, 4 contacts, h = 6", [hand.grasp(q, contacts)]),
        ("random 3-D, 3 contacts", prehensile_grasps(np.random.default_rng(3), 3 if quick else 20)),
    ]
    rows = []
    for name, grasps in families:
        starts = [interior_start(g) for g in grasps]

        def ours(grasps: Sequence[ph.Grasp] = grasps) -> list[float]:
            return [ph.quality_index(g).value for g in grasps]

        def theirs(grasps: Sequence[ph.Grasp] = grasps, starts: list = starts) -> list[float]:
            return [scipy_index(g, y) for g, y in zip(grasps, starts)]

        settings = _settings(quick) | ({} if quick else {"rounds": 15})
        timings, results = interleaved({"ours": ours, "scipy": theirs}, **settings)
        mine, ref = results["ours"], results["scipy"]
        worst = max(abs(a - b) / abs(b) for a, b in zip(mine, ref))
        common.check_verdicts(
            f"quality index, {name}",
            [abs(a - b) <= INDEX_RTOL * abs(b) for a, b in zip(mine, ref)],
            [True] * len(mine),
            other="scipy L-BFGS-B (same optimum to 1e-6)",
        )
        k = len(grasps)
        rows.append(
            speedup_target(
                Row(
                    "quality index",
                    name,
                    timings["ours"].median / k,
                    "scipy minimize (L-BFGS-B)",
                    timings["scipy"].median / k,
                    inputs=k,
                    compared=k,
                    note=f"same V̄, same optimum: largest relative difference {worst:.1e}; "
                    "scipy started inside the cones, its start untimed",
                ),
                20,
            )
        )
    return rows
