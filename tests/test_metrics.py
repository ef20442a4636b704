"""Classic metrics against closed forms, a brute-force facet enumeration and qhull."""

import itertools

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import prehensile as ph
from prehensile.quality import metrics
from prehensile.quality.metrics import (
    _hull_epsilon,
    classic_metrics,
    isotropy_index,
    min_singular_value,
    pyramid_wrenches,
    wrench_space,
)


def brute_force_epsilon(points: np.ndarray, tol: float = 1e-9) -> float:
    """Oracle: min distance from the origin to a supporting hyperplane through d of the points.

    Enumerates every d-subset (no qhull): a hyperplane is a facet's if all points lie on one
    side; the origin must lie on the inner side of all of them.
    """
    d = points.shape[1]
    best = np.inf
    for idx in itertools.combinations(range(len(points)), d):
        P = points[list(idx)]
        diffs = P[1:] - P[0]
        _, s, vt = np.linalg.svd(diffs)
        if s.size < d - 1 or s[d - 2] < 1e-9:
            continue
        normal = vt[-1]
        offset = normal @ P[0]
        side = points @ normal - offset
        if np.all(side <= tol):
            pass
        elif np.all(side >= -tol):
            normal, offset = -normal, -offset
        else:
            continue
        # inside is normalᵀx ≤ offset; the origin's distance to the plane is offset
        if offset < -tol:
            return 0.0
        best = min(best, offset)
    return float(best)


def antipodal_planar(mu: float) -> ph.Grasp:
    contacts = [ph.Contact([-1, 0], [1, 0], friction=mu), ph.Contact([1, 0], [-1, 0], friction=mu)]
    return ph.Grasp.from_matrices(contacts)


@pytest.mark.parametrize("mu", [0.2, 0.5, 1.0, 2.0])
def test_epsilon_l1_of_antipodal_planar_grasp_matches_hand_computation(mu):
    # The four edge wrenches (1, ±μ, ∓μ), (−1, ∓μ, ∓μ) form a tetrahedron whose facets are
    # s1 x + (s2 y + s3 z)/μ = 1 with s1 s2 s3 = 1: ε = 1/√(1 + 2/μ²) = μ/√(μ² + 2).
    ws = wrench_space(antipodal_planar(mu), "L1")
    assert ws.epsilon == pytest.approx(mu / np.sqrt(mu**2 + 2), rel=1e-12)
    # volume of that tetrahedron: regular in (x, y/μ, z/μ) with edge 2√2 → 8/3 · μ²
    assert ws.volume == pytest.approx(8 / 3 * mu**2, rel=1e-12)


def sphere_grasp(mu: float, n: int = 4) -> ph.Grasp:
    # contacts at the vertices of a regular tetrahedron on the unit sphere, normals inward
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float) / np.sqrt(3)
    return ph.Grasp.from_matrices([ph.Contact(p, -p, friction=mu) for p in v[:n]])


@pytest.mark.parametrize("norm", ["L1", "Linf"])
def test_epsilon_against_brute_force_facets(norm):
    g = antipodal_planar(0.7) if norm == "Linf" else sphere_grasp(0.6)
    ws = wrench_space(g, norm, edges=4)
    assert ws.epsilon > 0
    assert ws.epsilon == pytest.approx(brute_force_epsilon(ws.points), rel=1e-9)


def test_epsilon_zero_when_not_force_closure():
    # two contacts on the same side: the object can always be pulled away
    contacts = [ph.Contact([0, 0, 0], [0, 0, 1]), ph.Contact([1, 0, 0], [0, 0, 1])]
    g = ph.Grasp.from_matrices(contacts)
    assert wrench_space(g, "L1").epsilon == 0.0


def test_singular_values_of_six_axis_contacts():
    # contacts at ±x, ±y, ±z on the unit sphere: G Gᵀ = diag(6 I, 4 I) (Σ S(c)S(c)ᵀ = Σ(I − ccᵀ))
    pts = np.vstack([np.eye(3), -np.eye(3)])
    g = ph.Grasp.from_matrices([ph.Contact(p, -p) for p in pts])
    assert min_singular_value(g) == pytest.approx(2.0)
    assert isotropy_index(g) == pytest.approx(2.0 / np.sqrt(6.0))


def test_rank_deficient_grasp_has_zero_singular_metrics():
    contacts = [ph.Contact([-1, 0, 0], [1, 0, 0]), ph.Contact([1, 0, 0], [-1, 0, 0])]
    g = ph.Grasp.from_matrices(contacts)
    assert min_singular_value(g) == 0.0 and isotropy_index(g) == 0.0
    m = classic_metrics(g)
    assert m.epsilon_l1 == 0.0  # rotation about x is free: the wrench space is flat


def test_torque_scale_and_bad_arguments():
    g = antipodal_planar(1.0)
    with pytest.raises(ph.InvalidInputError, match="torque_scale"):
        wrench_space(g, torque_scale=0.0)
    with pytest.raises(ph.InvalidInputError, match="norm"):
        wrench_space(g, norm="L2")  # type: ignore[arg-type]
    with pytest.raises(ph.InvalidInputError, match="edges"):
        wrench_space(sphere_grasp(0.5), edges=2)


def test_linf_refuses_huge_products():
    pts = np.random.default_rng(0).normal(size=(8, 3))
    g = ph.Grasp.from_matrices([ph.Contact(p, -p) for p in pts])
    with pytest.raises(ph.InvalidInputError, match="candidate points"):
        wrench_space(g, "Linf", edges=8)
    assert classic_metrics(g, linf=True).epsilon_linf is None


def test_classic_metrics_linf_is_opt_in():
    g = antipodal_planar(0.7)
    assert classic_metrics(g).epsilon_linf is None
    assert classic_metrics(g, linf=True).epsilon_linf == pytest.approx(
        wrench_space(g, "Linf").epsilon
    )


# ------------------------------------------------------------------ the compiled hull


def wrench_points(rng: np.random.Generator, n: int, planar: bool, edges: int) -> np.ndarray:
    from socp_oracle import random_grasp

    g = random_grasp(rng, n=n, planar=planar, models=None, spread=0.3)
    return np.vstack(pyramid_wrenches(g, edges=edges))


def qhull_epsilon_volume(points: np.ndarray) -> tuple[float, float]:
    """Oracle: qhull through scipy (its default options, which leave the points as they are)."""
    hull = ConvexHull(points)
    return max(float(np.min(-hull.equations[:, -1])), 0.0), float(hull.volume)


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_hull_kernel_equals_qhull_on_wrench_spaces(rng, planar):
    # pyramids put k points of a contact on one 2-plane: facets of many points, the
    # degenerate input the kernel perturbs and then polishes back
    closed = 0
    for trial in range(40):
        n = int(rng.integers(2, 7))
        edges = int(rng.integers(3, 13))
        points = wrench_points(rng, n, planar, edges)
        if np.linalg.matrix_rank(points - points.mean(axis=0)) < points.shape[1]:
            continue
        ws_eps, ws_vol = _hull_epsilon(points)
        eps, vol = qhull_epsilon_volume(points)
        assert ws_vol == pytest.approx(vol, rel=1e-9), trial
        assert ws_eps == pytest.approx(eps, rel=1e-9, abs=1e-12), trial
        closed += eps > 0
    assert closed >= 5


def test_hull_kernel_against_brute_force_facets():
    # the tetrahedral sphere grasp with 4-edge pyramids: 16 points in 6-D, every facet
    # enumerated from 6-subsets without any hull code
    ws = wrench_space(sphere_grasp(0.6), "L1", edges=4)
    assert ws.epsilon == pytest.approx(brute_force_epsilon(ws.points), rel=1e-9)


def test_hull_kernel_decides_like_the_qhull_path(monkeypatch, rng):
    points = [wrench_points(rng, 4, False, 8) for _ in range(5)]
    kernel = [_hull_epsilon(p) for p in points]
    monkeypatch.setattr(metrics, "MAX_KERNEL_POINTS", 0)  # everything through qhull
    for p, (eps, vol) in zip(points, kernel):
        q_eps, q_vol = _hull_epsilon(p)
        assert eps == pytest.approx(q_eps, rel=1e-9, abs=1e-12)
        assert vol == pytest.approx(q_vol, rel=1e-9)


def test_flat_wrench_space_is_zero():
    # two contacts pushing along one line in the plane: every wrench on a line
    contacts = [ph.Contact([0, 0], [1, 0]), ph.Contact([1, 0], [1, 0])]
    assert _hull_epsilon(np.vstack(pyramid_wrenches(ph.Grasp.from_matrices(contacts)))) == (
        0.0,
        0.0,
    )
