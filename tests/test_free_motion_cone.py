"""The free-motion cone (Algorithm 1) against the paper's examples, cdd's vertex enumeration
and an exact (rational) enumeration of integer constraint matrices.

Both methods of :func:`prehensile.free_motion_cone` are checked: the double description (the
default) and the paper's enumeration of intersections.
"""

import itertools
import json
import math
import sys
from fractions import Fraction
from pathlib import Path

import cdd
import numpy as np
import pytest
from problems import PAPER_CONES, example1_cube, gn_matrix, paper_example, random_contacts
from problems import random_rigid_motion as rigid
from scipy.optimize import linprog

import prehensile as ph
from prehensile.numerics.linalg import RANK_RTOL, normalised_wrenches

# ------------------------------------------------------------------ independent oracles


def cdd_cone(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lineality basis and extreme rays of {u : Aᵀu ≥ 0} by cdd's double description.

    Rays are returned projected onto the orthogonal complement of the lineality space and
    normalised, so they compare with prehensile's rays up to positive scaling.
    """
    d, n = A.shape
    rows = [[0.0, *A[:, i]] for i in range(n)] or [[0.0] * (d + 1)]
    mat = cdd.matrix_from_array(rows, rep_type=cdd.RepType.INEQUALITY)
    gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    arr = np.array(gen.array, dtype=float).reshape(-1, d + 1)
    lin = sorted(gen.lin_set)
    L = arr[lin, 1:].T if lin else np.zeros((d, 0))
    if L.shape[1]:
        Q, s, _ = np.linalg.svd(L, full_matrices=False)
        L = Q[:, s > 1e-9 * s[0]]
    rays = []
    for i in range(arr.shape[0]):
        if i in lin or arr[i, 0] != 0.0:  # skip lineality and the origin vertex
            continue
        r = arr[i, 1:] - L @ (L.T @ arr[i, 1:])
        if np.linalg.norm(r) > 1e-9:
            rays.append(r / np.linalg.norm(r))
    return L, np.array(rays).T.reshape(d, -1)


def same_subspace(P: np.ndarray, Q: np.ndarray) -> bool:
    if P.shape[1] != Q.shape[1]:
        return False
    if P.shape[1] == 0:
        return True
    Pp = P @ np.linalg.pinv(P)
    Qq = Q @ np.linalg.pinv(Q)
    return np.allclose(Pp, Qq, atol=1e-8)


def same_rays(R: np.ndarray, S: np.ndarray, lineality: np.ndarray | None = None) -> bool:
    """Same set of rays up to positive scaling (after removing any lineality component)."""

    def unit(M: np.ndarray) -> np.ndarray:
        if lineality is not None and lineality.shape[1]:
            Q = np.linalg.qr(lineality)[0]
            M = M - Q @ (Q.T @ M)
        return M / np.linalg.norm(M, axis=0)

    if R.shape[1] != S.shape[1]:
        return False
    if R.shape[1] == 0:
        return True
    cos = unit(R).T @ unit(S)
    return bool(np.all(cos.max(axis=1) > 1 - 1e-7) and np.all(cos.max(axis=0) > 1 - 1e-7))


def highs_strongly_accessible(A: np.ndarray) -> bool:
    """Interior of U_f non-empty: some u with aᵢᵀu > 0 for every non-zero column."""
    cols = A[:, np.linalg.norm(A, axis=0) > 1e-12]
    d, n = cols.shape
    if n == 0:
        return True
    c = np.zeros(d + 1)
    c[-1] = -1.0
    A_ub = np.hstack([-cols.T / np.linalg.norm(cols, axis=0)[:, None], np.ones((n, 1))])
    res = linprog(
        c, A_ub=A_ub, b_ub=np.zeros(n), bounds=[(-1, 1)] * d + [(None, 1)], method="highs"
    )
    assert res.status == 0
    return -res.fun > 1e-9


def assert_minimal(cone: ph.FreeMotionCone) -> None:
    """No ray is a non-negative combination of the others plus a lineality vector (HiGHS)."""
    R, L = cone.rays, cone.lineality
    for j in range(R.shape[1]):
        others = np.delete(R, j, axis=1)
        M = np.hstack([others, L, -L])
        if M.shape[1] == 0:
            continue
        res = linprog(np.zeros(M.shape[1]), A_eq=M, b_eq=R[:, j], bounds=(0, None), method="highs")
        assert res.status == 2, f"ray {j} is a combination of the others"


def assert_matches_cdd(A: np.ndarray, cone: ph.FreeMotionCone) -> None:
    L, rays = cdd_cone(A)
    assert same_subspace(cone.lineality, L)
    assert same_rays(cone.rays, rays, L), (cone.rays, rays)


METHODS = ("double_description", "enumeration")


# ------------------------------------------------------------------ exact oracle


def exact_nullspace(rows: list[list[Fraction]], d: int) -> list[list[Fraction]]:
    """A basis of {u ∈ Q^d : r·u = 0 for every row r}, by Gauss–Jordan in rationals."""
    M = [list(r) for r in rows]
    pivots: list[int] = []
    row = 0
    for col in range(d):
        pivot = next((i for i in range(row, len(M)) if M[i][col] != 0), None)
        if pivot is None:
            continue
        M[row], M[pivot] = M[pivot], M[row]
        M[row] = [x / M[row][col] for x in M[row]]
        for i in range(len(M)):
            if i != row and M[i][col] != 0:
                f = M[i][col]
                M[i] = [a - f * b for a, b in zip(M[i], M[row])]
        pivots.append(col)
        row += 1
    basis = []
    for free in (c for c in range(d) if c not in pivots):
        u = [Fraction(0)] * d
        u[free] = Fraction(1)
        for i, col in enumerate(pivots):
            u[col] = -M[i][free]
        basis.append(u)
    return basis


def exact_cone(A: np.ndarray) -> tuple[int, list[np.ndarray], bool, bool]:
    """h, the extreme rays (unit floats of exact rationals), A.D. and S.A.D. of an integer A.

    Algorithm 1 in exact arithmetic, written here from Propositions 3, 5 and 6: the lineality
    is N(Aᵀ); every ray of the pointed part, in its orthogonal complement, is fixed by
    r − 1 independent active constraints, so each (r − 1)-subset whose constraints and the
    lineality leave a one-dimensional solution gives a candidate, kept (or negated) when
    every constraint is non-negative on it.
    """
    d, n = A.shape
    cols = [[Fraction(int(x)) for x in A[:, i]] for i in range(n)]
    L = exact_nullspace(cols, d)
    h = len(L)
    r = d - h
    rays: dict[tuple[Fraction, ...], list[Fraction]] = {}
    for subset in itertools.combinations(range(n), r - 1):
        N = exact_nullspace([cols[i] for i in subset] + L, d)
        if len(N) != 1:
            continue
        u = N[0]
        s = [sum(a * b for a, b in zip(c, u)) for c in cols]
        if all(x <= 0 for x in s):
            u = [-x for x in u]
        elif not all(x >= 0 for x in s):
            continue
        top = max(abs(x) for x in u)
        rays[tuple(x / top for x in u)] = u
    units = [np.array([float(x) for x in u]) for u in rays.values()]
    units = [u / np.linalg.norm(u) for u in units]
    exact_rank = d - len(exact_nullspace(list(rays.values()), d)) if rays else 0
    return h, units, h > 0 or bool(rays), h + exact_rank == d


def integer_constraints(rng: np.random.Generator, n: int, planar: bool, box: bool) -> np.ndarray:
    """GN of n contacts at integer points with integer normals: integer entries.

    Either anywhere in [−2, 2]^dim with normals in {−1, 0, 1}^dim, or (``box``) on the faces
    of that cube with the inward face normals, where form closure and opposed pairs (A.D.
    but not S.A.D.) are common. Small integers make coincident, parallel, coplanar and
    concurrent contacts common too: the degenerate cases, where an active set is decided to
    a tolerance in floating point.
    """
    dim = 2 if planar else 3
    points = rng.integers(-2, 3, size=(n, dim))
    if box:
        axis = rng.integers(0, dim, size=n)
        side = rng.choice([-2, 2], size=n)
        points[np.arange(n), axis] = side
        normals = np.zeros((n, dim), dtype=int)
        normals[np.arange(n), axis] = -np.sign(side)
    else:
        normals = rng.integers(-1, 2, size=(n, dim))
        normals[~normals.any(axis=1), 0] = 1
    if planar:
        moment = points[:, 0] * normals[:, 1] - points[:, 1] * normals[:, 0]
        return np.vstack([normals.T, moment]).astype(float)
    return np.vstack([normals.T, np.cross(points, normals).T]).astype(float)


# ------------------------------------------------------------------ the paper's examples


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", sorted(PAPER_CONES))
def test_paper_examples_convex_basis(name, method):
    lineality, rays, accessible, strongly = PAPER_CONES[name]
    A = gn_matrix(*paper_example(name))
    cone = ph.free_motion_cone(A, method=method)
    assert same_subspace(cone.lineality, lineality)
    assert same_rays(cone.rays, rays)
    assert cone.is_accessible is accessible
    assert cone.is_strongly_accessible is strongly
    assert cone.check()
    assert_matches_cdd(A, cone)
    # CB(U_f) = ±lineality basis plus the rays; Proposition 6: S.A.D. needs |CB| ≥ d
    assert cone.convex_basis.shape[1] == 2 * lineality.shape[1] + rays.shape[1]
    if strongly:
        assert cone.convex_basis.shape[1] >= cone.d


@pytest.mark.parametrize(
    ("name", "intersections"),
    [("example2", math.comb(4, 2)), ("example3", 3), ("example4", 3), ("example5", 6)],
)
def test_algorithm1_forms_the_papers_number_of_intersections(name, intersections):
    # Ex. 2: C(4, 2) two-by-two; Ex. 3: one at a time (d − h − 1 = 1); Ex. 4: the limit
    # case takes the three constraints themselves; Ex. 5: C(6, 5)
    cone = ph.free_motion_cone(gn_matrix(*paper_example(name)), method="enumeration")
    assert cone.intersections == intersections
    assert cone.method == "enumeration"


@pytest.mark.parametrize("method", METHODS)
def test_example1_cube_has_no_free_motion(method):
    cone = ph.free_motion_cone(gn_matrix(*example1_cube()), method=method)
    assert cone.h == 0 and cone.rays.shape[1] == 0
    assert not cone.is_accessible and not cone.is_strongly_accessible
    assert cone.check()


def test_accepts_a_grasp():
    points, normals = paper_example("example5")
    grasp = ph.Grasp.from_matrices([ph.Contact(p, n) for p, n in zip(points, normals)])
    cone = ph.free_motion_cone(grasp)
    assert same_rays(cone.rays, PAPER_CONES["example5"][1])


# ------------------------------------------------------------------ random sets vs cdd


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_random_cones_match_cdd(rng, planar, method):
    nontrivial = 0
    for trial in range(60):
        n = int(rng.integers(1, 8 if planar else 10))
        spread = [0.3, 1.0, 3.0][trial % 3]
        A = gn_matrix(*random_contacts(rng, n, planar, spread))
        cone = ph.free_motion_cone(A, method=method)
        assert cone.check()
        assert_matches_cdd(A, cone)
        assert_minimal(cone)
        assert cone.is_strongly_accessible == highs_strongly_accessible(A)
        assert cone.is_accessible == (not ph.form_closure(A).is_form_closure)
        nontrivial += cone.rays.shape[1] > 0
    assert nontrivial >= 30


def rank_deficient_sets(rng):
    """Constructions with 0 < h ≤ d − 1, in space and in the plane."""
    s = rng.uniform(-1, 1, size=7)
    yield "collinear-3d", np.column_stack([s, 0 * s, 0 * s]), rng.normal(size=(7, 3))
    p = rng.normal(size=(8, 3))
    yield "parallel-normals-3d", p, np.tile([0.0, 0.0, 1.0], (8, 1)) * np.sign(p[:, :1])
    ang = rng.uniform(0, 2 * np.pi, size=5)
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    yield "concurrent-normals-planar", ring, -ring  # all normals through the origin (h = 1)
    z = rng.uniform(-1, 1, size=4)
    yield "one-line-3d", np.column_stack([0 * z, 0 * z, z]), np.tile([0, 0, 1.0], (4, 1))
    yield (
        "one-line-3d-opposed",
        np.column_stack([0 * z, 0 * z, z]),
        np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, 1.0], [0, 0, 1.0]]),
    )
    yield "planar-parallel", np.column_stack([s[:4], 0 * s[:4]]), np.tile([0, 1.0], (4, 1))


@pytest.mark.parametrize("method", METHODS)
def test_rank_deficient_and_limit_cases_match_cdd(rng, method):
    seen = set()
    for name, points, normals in rank_deficient_sets(rng):
        A = gn_matrix(points, normals)
        cone = ph.free_motion_cone(A, method=method)
        assert 0 < cone.h < cone.d, name
        assert cone.check(), name
        assert_matches_cdd(A, cone)
        assert_minimal(cone)
        assert cone.is_strongly_accessible == highs_strongly_accessible(A), name
        seen.add("limit" if cone.h == cone.d - 1 else "deficient")
    assert seen == {"limit", "deficient"}


def test_twenty_contacts_in_space(rng):
    # contacts on the lower half of a sphere pushing up: the object can lift off
    points, normals = random_contacts(rng, 20, False, 0.2)
    points[:, 2] = -np.abs(points[:, 2])
    normals[:, 2] = np.abs(normals[:, 2])
    A = gn_matrix(points, normals)
    enumerated = ph.free_motion_cone(A, method="enumeration")
    assert enumerated.intersections == math.comb(20, 5)
    cone = ph.free_motion_cone(A)
    assert cone.method == "double_description"
    assert cone.rays.shape[1] > 0
    assert cone.check() and enumerated.check()
    assert_matches_cdd(A, cone)
    assert_matches_cdd(A, enumerated)
    # the double description forms a few candidates per ray, not one per subset
    assert cone.intersections < math.comb(20, 5) / 10


def test_many_contacts_match_cdd(rng):
    # beyond what the enumeration affords in a test: C(40, 5) = 658 008 subsets
    for n in (30, 40):
        for _ in range(3):
            points, normals = random_contacts(rng, n, False, 0.2)
            points[:, 2] = -np.abs(points[:, 2])
            normals[:, 2] = np.abs(normals[:, 2])
            A = gn_matrix(points, normals)
            cone = ph.free_motion_cone(A)
            assert cone.check()
            assert_matches_cdd(A, cone)
            assert cone.is_strongly_accessible == highs_strongly_accessible(A)


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_integer_grasps_match_exact_arithmetic(rng, planar):
    """Degenerate integer grasps: rays, lineality and the classification of Definition 3."""
    seen = {"not_accessible": 0, "accessible": 0, "strongly_accessible": 0}
    degenerate = 0
    for trial in range(100):
        box = trial % 2 == 1
        n = int(rng.integers(1, 8 if planar else 11))
        A = integer_constraints(rng, n, planar, box)
        h, rays, accessible, strongly = exact_cone(A)
        for method in METHODS:
            cone = ph.free_motion_cone(A, method=method)
            assert cone.h == h, (A, method)
            assert cone.rays.shape[1] == len(rays), (A, method)
            if rays:
                cos = cone.rays.T @ np.column_stack(rays)
                assert np.all(cos.max(axis=1) > 1 - 1e-12), (A, method)
            assert (cone.is_accessible, cone.is_strongly_accessible) == (accessible, strongly)
            assert cone.check(), (A, method)
        seen[ph.free_motion_cone(A).status] += 1
        if rays:  # more active constraints at a ray than the d − h − 1 that fix it
            slack = A.T @ np.column_stack(rays)
            degenerate += int(np.any((np.abs(slack) < 1e-12).sum(axis=0) > A.shape[0] - h - 1))
    assert min(seen.values()) >= 3, seen
    assert degenerate >= 10


def test_refuses_beyond_max_intersections(rng):
    A = gn_matrix(*random_contacts(rng, 12, False, 1.0))
    with pytest.raises(ph.InvalidInputError, match="C\\(12, 5\\) = 792"):
        ph.free_motion_cone(A, method="enumeration", max_intersections=100)


def test_refuses_an_unknown_method():
    A = gn_matrix(*paper_example("example2"))
    with pytest.raises(ph.InvalidInputError, match="method"):
        ph.free_motion_cone(A, method="qhull")  # type: ignore[arg-type]


# ------------------------------------------------------------------ invariances


def twist_transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """T with GN(moved) = T GN for points p ↦ R p + t, normals n ↦ R n (about the origin)."""
    if R.shape == (2, 2):
        T = np.zeros((3, 3))
        T[:2, :2] = R
        T[2, :2] = [-t[1], t[0]] @ R
        T[2, 2] = 1.0
        return T
    S = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    T = np.zeros((6, 6))
    T[:3, :3] = R
    T[3:, :3] = S @ R
    T[3:, 3:] = R
    return T


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_rigid_motion_maps_the_cone(rng, planar):
    for _ in range(15):
        points, normals = random_contacts(rng, int(rng.integers(3, 8)), planar, 1.0)
        R, t = rigid(rng, planar)
        A = gn_matrix(points, normals)
        A_moved = gn_matrix(points @ R.T + t, normals @ R.T)
        T = twist_transform(R, t)
        np.testing.assert_allclose(A_moved, T @ A, atol=1e-12)
        cone, moved = ph.free_motion_cone(A), ph.free_motion_cone(A_moved)
        Tinv_T = np.linalg.inv(T).T  # Aᵀu ≥ 0 ⇔ (TA)ᵀ(T⁻ᵀu) ≥ 0
        assert same_subspace(moved.lineality, Tinv_T @ cone.lineality)
        assert same_rays(moved.rays, Tinv_T @ cone.rays, moved.lineality)
        assert moved.is_strongly_accessible == cone.is_strongly_accessible


@pytest.mark.parametrize("method", METHODS)
def test_permutation_and_duplicates_leave_the_cone_unchanged(rng, method):
    for _ in range(15):
        points, normals = random_contacts(rng, 6, False, 1.0)
        A = gn_matrix(points, normals)
        cone = ph.free_motion_cone(A, method=method)
        perm = rng.permutation(6)
        permuted = ph.free_motion_cone(A[:, perm], method=method)
        np.testing.assert_allclose(permuted.rays, cone.rays, atol=1e-9)  # same sorted order
        doubled = ph.free_motion_cone(np.hstack([A, A[:, :3]]), method=method)  # coincident
        assert same_rays(doubled.rays, cone.rays)


# ------------------------------------------------------------------ degenerate input


def test_no_contacts_everything_is_free():
    for d in (3, 6):
        cone = ph.free_motion_cone(np.zeros((d, 0)))
        assert cone.h == d and cone.rays.shape[1] == 0
        assert cone.is_accessible and cone.is_strongly_accessible
        assert cone.check()


def test_one_contact_halfspace():
    A = gn_matrix(np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]]))
    cone = ph.free_motion_cone(A)
    # the half-space a1ᵀu ≥ 0: five free directions both ways and a1 itself
    assert cone.h == 5
    assert same_rays(cone.rays, A)
    assert cone.is_strongly_accessible


def test_contains_and_tampered_cone():
    A = gn_matrix(*paper_example("example2"))
    cone = ph.free_motion_cone(A)
    assert cone.contains([0.0, 1.0, 1.0]) and not cone.contains([1.0, 0.0, 0.0])
    fake = ph.FreeMotionCone(
        cone.lineality,
        np.hstack([cone.rays, (cone.rays[:, :1] + cone.rays[:, 1:2]) / np.sqrt(2)]),
        True,
        False,
        cone.rank,
        0,
        A,
    )
    assert not fake.check()  # the added ray is not extreme


def test_nan_is_refused():
    A = np.ones((3, 3))
    A[1, 1] = np.inf
    with pytest.raises(ph.InvalidInputError, match="not finite"):
        ph.free_motion_cone(A)


# ------------------------------------------------------------------ near-opposite normals

#: Half the length of the near-opposite pair (m): contacts at x = ∓PAIR_HALF_LENGTH.
PAIR_HALF_LENGTH = 0.05
#: δ, the angle between n₁ and −n₂: exactly opposite, below the rank tolerance, in the band
#: where the two rays of the wedge are closer than the check's activity tolerance (3e-9) or
#: than 64 eps in 1 − cos (3e-8, 1e-7), and plainly generic.
NEAR_OPPOSITE = (0.0, 1e-14, 1e-11, 1e-9, 3e-9, 3e-8, 1e-7, 1e-5, 1e-3)
#: The closed-form rays are met to this (the computed ones are exact to ~1e-16, and the two
#: rays of the thinnest wedge here are 3e-9 apart).
PAIR_RAY_ATOL = 1e-12
#: cdd's floating-point arithmetic (zero tolerance ~1e-7 on its own scaling) resolves a wedge
#: whose singular-value ratio is at least this; between RANK_RTOL and it, it may see none.
CDD_RESOLVES = 1e-5


def near_opposite_pair(delta: float) -> np.ndarray:
    """GN of two contacts on the x axis, normals opposite but for the angle δ (each tilted δ/2).

    n₁ = (c, s, 0) at (−ρ, 0, 0) and n₂ = (−c, s, 0) at (ρ, 0, 0), c = cos δ/2, s = sin δ/2.
    """
    c, s = math.cos(delta / 2), math.sin(delta / 2)
    points = np.array([[-PAIR_HALF_LENGTH, 0.0, 0.0], [PAIR_HALF_LENGTH, 0.0, 0.0]])
    return gn_matrix(points, np.array([[c, s, 0.0], [-c, s, 0.0]]))


def pair_is_generic(delta: float) -> bool:
    """The decided rank of the pair is 2, by the closed form of its normalised singular values.

    The two lines of action meet at (0, ρ tan(δ/2), 0), where both moments vanish: A
    normalised (moments about that point, force rows of unit Frobenius norm) is [n₁ n₂]/√2
    over zero moment rows, with singular values cos(δ/2) and sin(δ/2). Rank 2 iff
    tan(δ/2) > RANK_RTOL.
    """
    return math.tan(delta / 2) > RANK_RTOL


def pair_closed_form(delta: float) -> tuple[np.ndarray, np.ndarray]:
    """Lineality basis and rays of {u : a₁ᵀu ≥ 0, a₂ᵀu ≥ 0} for the pair, derived by hand.

    a₁ = N g + s e₂ and a₂ = −N g + s e₂ with g = (c e₁ − ρ s e₆)/N, N = √(c² + ρ²s²): the
    lineality is span(g, e₂)^⊥ and, in the plane (α g + β e₂), β ≥ (N/s)|α|, whose edges are
    (∓s, N), orthogonal to a₁ and to a₂. For δ = 0 (a₂ = −a₁ = −e₁) the cone is the subspace
    e₁ᵀu = 0: lineality e₁^⊥ and no ray.
    """
    e = np.eye(6)
    if delta == 0.0:
        return e[:, 1:], np.zeros((6, 0))
    c, s, rho = math.cos(delta / 2), math.sin(delta / 2), PAIR_HALF_LENGTH
    N = math.hypot(c, rho * s)
    g = (c * e[0] - rho * s * e[5]) / N
    lineality = np.linalg.svd(np.column_stack([g, e[1]]))[0][:, 2:]
    rays = np.column_stack([(sign * s * g + N * e[1]) / math.hypot(s, N) for sign in (-1, 1)])
    return lineality, rays


def projector(L: np.ndarray) -> np.ndarray:
    return L @ np.linalg.pinv(L) if L.shape[1] else np.zeros((L.shape[0],) * 2)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("delta", NEAR_OPPOSITE)
def test_near_opposite_normals_decide_one_rank(delta, method):
    A = near_opposite_pair(delta)
    cone = ph.free_motion_cone(A, method=method)
    check = cone.check()
    assert check, check.message
    generic = pair_is_generic(delta)
    assert cone.rank == (2 if generic else 1)
    assert cone.is_accessible and not ph.form_closure(A).is_form_closure
    if generic:
        lineality, rays = pair_closed_form(delta)
        assert cone.h == 4 and cone.rays.shape[1] == 2 and cone.is_strongly_accessible
        assert np.abs(projector(cone.lineality) - projector(lineality)).max() <= 1e-12
        gap = np.abs(cone.rays[:, :, None] - rays[:, None, :]).max(axis=0)
        assert gap.min(axis=0).max() <= PAIR_RAY_ATOL and gap.min(axis=1).max() <= PAIR_RAY_ATOL
        assert cone.dimension == 6
    else:
        # the exactly degenerate cone (δ = 0), up to the tolerance: the subspace e₁ᵀu = 0,
        # tilted by at most the decided-zero singular value's angle, sin(δ/2)
        lineality, _ = pair_closed_form(0.0)
        assert cone.h == 5 and cone.rays.shape[1] == 0 and not cone.is_strongly_accessible
        bound = math.sin(delta / 2) + 1e-15
        assert np.abs(projector(cone.lineality) - projector(lineality)).max() <= bound
        assert cone.dimension == 5
    if not generic or math.tan(delta / 2) >= CDD_RESOLVES:
        assert_matches_cdd(A, cone)


@pytest.mark.parametrize("delta", NEAR_OPPOSITE[1:])
def test_the_check_decides_the_rank_the_construction_decides(delta):
    # the cone on the other side of the decision fails: below the tolerance the exact wedge
    # of A (4 + 2 rays), above it the degenerate subspace e₁ᵀu = 0 (5 + none)
    A = near_opposite_pair(delta)
    generic = pair_is_generic(delta)
    lineality, rays = pair_closed_form(0.0 if generic else delta)
    other = ph.FreeMotionCone(lineality, rays, True, not generic, 1 if generic else 2, 0, A)
    check = other.check()
    assert not check and "d − rank A" in check.message


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("delta", NEAR_OPPOSITE)
def test_near_opposite_pair_in_a_form_closed_grasp_has_the_trivial_cone(delta, method):
    # Example 1's cube is form closure (Proposition 2): adding the pair keeps it so
    A = np.hstack([gn_matrix(*example1_cube()), near_opposite_pair(delta)])
    assert ph.form_closure(A).is_form_closure
    cone = ph.free_motion_cone(A, method=method)
    assert cone.h == 0 and cone.rays.shape[1] == 0 and not cone.is_accessible
    assert cone.check()


@pytest.fixture(scope="module")
def parallel_jaw_rows(tmp_path_factory) -> list[dict]:
    """examples/make_grasp_dataset.py's parallel-jaw lines: boxes, spheres and cylinders."""
    examples = str(Path(__file__).parents[1] / "examples")
    sys.path.insert(0, examples)
    try:
        import make_grasp_dataset
    finally:
        sys.path.remove(examples)
    path = tmp_path_factory.mktemp("jaw") / "grasps.jsonl"
    args = [str(path), "--count", "150", "--frictions", "1", "--hands", "parallel_jaw"]
    assert make_grasp_dataset.main(args) == 0
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_parallel_jaw_dataset_cones_pass_their_checks(parallel_jaw_rows):
    thin = generic = 0
    for row in parallel_jaw_rows:
        points = np.array([c["position"] for c in row["contacts"]])
        normals = np.array([c["normal"] for c in row["contacts"]])
        A = gn_matrix(points, normals)
        # the rank the decision must take: numpy's singular values of A normalised
        sv = np.linalg.svd(normalised_wrenches(A)[0], compute_uv=False)
        ratios = sv / sv[0]
        expected_rank = int(np.sum(ratios > RANK_RTOL))
        cones = [ph.free_motion_cone(A, method=method) for method in METHODS]
        for cone in cones:
            check = cone.check()
            assert check, (row["name"], cone.method, check.message)
            assert cone.rank == expected_rank, row["name"]
            assert cone.is_accessible == (not ph.form_closure(A).is_form_closure)
        assert cones[0].h == cones[1].h and same_rays(cones[0].rays, cones[1].rays)
        if np.all((ratios <= RANK_RTOL) | (ratios >= CDD_RESOLVES)):
            assert_matches_cdd(A, cones[0])
            generic += 1
        else:
            thin += 1
    # the dataset has both: pairs decided with a margin, and wedges thinner than cdd resolves
    assert thin >= 5 and generic >= 50, (thin, generic)
