"""The public Python API under hostile arguments (issue 19, items 3, 5 and 8).

Property: every call returns a result whose numbers are finite where documented and whose
``check()`` is valid, or raises a :class:`prehensile.PrehensileError`: never another
exception type (AttributeError, TypeError, ZeroDivisionError, LinAlgError, numba's typing
errors), never a NaN in a verdict, never a hang. Arguments mix plausible values with NaN,
±inf, huge and tiny magnitudes, wrong shapes and types, strings, complex numbers, object
arrays, empty inputs and None.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import prehensile as ph
from prehensile.numerics.validation import (
    MAX_COORDINATE,
    MAX_FORCE,
    MAX_FRICTION,
    MAX_MATRIX_ENTRY,
    MAX_STIFFNESS,
    MIN_FORCE,
    MIN_STIFFNESS,
)

SETTINGS = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

# ------------------------------------------------------------------ hostile values

MAGNITUDES = st.sampled_from(
    [0.0, 1e-300, 1e-30, 1e-9, 1.0, 1e9, 1e30, 1e31, 1e200, 1e300, 1.7e308]
)
NASTY_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 5e-324, -1e300])
PLAIN_FLOATS = st.floats(-10.0, 10.0, allow_nan=False)
SCALARS = st.one_of(
    PLAIN_FLOATS,
    MAGNITUDES,
    MAGNITUDES.map(lambda x: -x),
    NASTY_FLOATS,
    st.integers(-3, 3),
    st.just(10**400),
    st.sampled_from([np.float64(0.5), np.int64(2), np.float32(1.5), np.array(0.3)]),
)
NOT_NUMBERS = st.sampled_from(
    ["0.5", "x", b"1", "", None, True, 1 + 1j, [1.0], {"a": 1}, object(), np.complex128(1)]
)
ANY_SCALAR = st.one_of(SCALARS, SCALARS, NOT_NUMBERS)


def vectors(size: int | None = None) -> st.SearchStrategy[Any]:
    """Lists and arrays of ``size`` entries (or 0–5), some hostile."""
    n = st.integers(0, 5) if size is None else st.sampled_from([size, size, size, 0, 2, 4])
    lists = n.flatmap(lambda k: st.lists(st.one_of(PLAIN_FLOATS, SCALARS), min_size=k, max_size=k))
    arrays = lists.map(lambda v: np.array([float(x) if _real(x) else 0.0 for x in v]))
    odd = st.sampled_from(
        [
            np.array([1.0, 2.0, 3.0], dtype=complex),
            np.array([1.0, None, 0.0], dtype=object),
            np.array(["1", "0", "0"]),
            np.array([True, False, True]),
            np.array(["2020-01-01"] * 3, dtype="datetime64[D]"),
            [[1.0, 2.0], [3.0]],
            "abc",
            None,
            [],
            np.zeros((3, 3)),
        ]
    )
    return st.one_of(lists, arrays, arrays, odd)


def _real(x: Any) -> bool:
    try:
        return bool(np.isfinite(float(x))) or True
    except (TypeError, ValueError, OverflowError):
        return False


def scaled(scale: float, v: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.asarray(v * scale, dtype=float)


def outcome(call: Callable[[], Any]) -> Any:
    """The call's result, or None when it raised a PrehensileError (any other escapes)."""
    try:
        with np.errstate(all="ignore"):
            return call()
    except ph.PrehensileError:
        return None


def finite(*arrays: Any) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


# ------------------------------------------------------------------ reference grasps


def triangle(friction: float = 1.0, scale: float = 1.0) -> list[ph.Contact]:
    """Example 6's three mid-face contacts (θ = 60°), scaled."""
    a = 1 / (2 * np.sqrt(3))
    out = []
    for t in (90.0, 210.0, 330.0):
        r = np.radians(t)
        out.append(
            ph.Contact(
                position=np.array([a * np.cos(r), a * np.sin(r), 0.0]) * scale,
                normal=[-np.cos(r), -np.sin(r), 0.0],
                friction=friction,
            )
        )
    return out


@functools.cache
def reference_grasp() -> ph.Grasp:
    return ph.Grasp.from_matrices(triangle())


@functools.cache
def star_gripper() -> Any:
    return ph.load_hand("star_gripper")


def star_contacts() -> list[ph.Contact]:
    a = 1 / (2 * np.sqrt(3))
    tips = [(90, "finger_1_tip"), (210, "finger_2_tip"), (330, "finger_3_tip")]
    return [
        ph.Contact(
            link=link,
            position=[a * np.cos(np.radians(t)), a * np.sin(np.radians(t)), 0],
            normal=[-np.cos(np.radians(t)), -np.sin(np.radians(t)), 0],
            friction=1.0,
        )
        for t, link in tips
    ]


def check_grasp(g: ph.Grasp) -> None:
    assert finite(g.G, g.E)
    assert g.J is None or finite(g.J)
    assert g.K is None or finite(g.K)
    if g.h:
        np.testing.assert_allclose(g.E.T @ g.E, np.eye(g.h), atol=1e-8)


def check_verdict(r: Any) -> None:
    """A force-closure result: a decided verdict and a certificate that proves it."""
    assert r.status in ("prehensile", "not_prehensile", "marginal"), r.status
    assert finite(r.y, *r.contact_forces)
    assert not any(math.isnan(b) for b in r.margin_bounds)
    check = r.check()
    assert check.valid, check.message


# ------------------------------------------------------------------ the regressions


ITEM_8 = [
    lambda: star_gripper().grasp([0.5], [1, 2]),
    lambda: ph.Grasp.from_matrices([1, 2, 3]),
    lambda: ph.force_closure(None),
    lambda: ph.quality_index("grasp"),
    lambda: ph.force_closure(reference_grasp(), f_min=1e300),
    lambda: ph.force_closure(reference_grasp(), y0=np.full(3, 1e300)),
    lambda: ph.Stiffness(normal="x"),
]
ITEM_5_AND_3 = [
    lambda: ph.Contact(position=[0, 0, 0], normal=[1, 0, 0], friction="0.5"),
    lambda: ph.force_closure(reference_grasp(), max_iterations=0),
    lambda: ph.Grasp.from_matrices(triangle(), J=np.ones((9, 2)) * 1e300),
    lambda: ph.Contact(position=[0, 0, 0], normal=[1, 0, 0], friction=1e308),
    lambda: ph.Stiffness(normal=1e308),
    lambda: ph.Stiffness(joint=1e-308),
    lambda: ph.quality_index(reference_grasp(), kappa=1e308),
    lambda: ph.Contact(position=[1e200, -1e200, 0], normal=[1, 0, 0]),
    lambda: ph.force_closure_batch([reference_grasp()], y0=np.full((1, 3), 1e300)),
]


@pytest.mark.parametrize("call", ITEM_8 + ITEM_5_AND_3)
def test_issue_cases_raise_typed_errors(call):
    with pytest.raises(ph.PrehensileError):
        call()


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: ph.Contact(position=[0, 0, 0], normal=[1, 0, 0], friction="0.5"), "friction"),
        (lambda: star_gripper().grasp([0.5], [1, 2]), "contacts[0]"),
        (lambda: ph.Grasp.from_matrices(triangle(), J=np.ones((9, 2)) * 1e300), "J"),
        (lambda: ph.force_closure(reference_grasp(), f_min=1e300), "f_min"),
        (lambda: ph.force_closure(reference_grasp(), max_iterations=0), "max_iterations"),
        (lambda: ph.Stiffness(normal="x"), "Stiffness.normal"),
        (lambda: ph.quality_index(reference_grasp(), kappa=1e308), "kappa"),
        (lambda: ph.force_closure(None), "force_closure"),
    ],
)
def test_messages_name_the_argument(call, words):
    with pytest.raises(ph.PrehensileError, match=words.replace("[", r"\[").replace("]", r"\]")):
        call()


def test_numpy_scalars_and_ints_are_numbers():
    c = ph.Contact(position=np.array([0, 0, 1]), normal=[0, 0, -2], friction=np.float32(0.5))
    assert c.friction == 0.5 and c.normal.tolist() == [0.0, 0.0, -1.0]
    assert ph.Contact(position=[0, 0, 0], normal=[1, 0, 0], friction=np.int64(1)).friction == 1
    assert ph.Stiffness(normal=np.float64(2.0), joint=np.array([1.0, 2.0])).normal == 2.0


def test_a_huge_normal_is_normalised_without_overflow():
    c = ph.Contact(position=[0, 0, 0], normal=[1e200, 0, 0])
    assert c.normal.tolist() == [1.0, 0.0, 0.0]
    c = ph.Contact(position=[0, 0, 0], normal=[1.7e308, 1.7e308, 0])
    np.testing.assert_allclose(c.normal, [math.sqrt(0.5), math.sqrt(0.5), 0])


def test_the_bounds_are_accepted_and_one_beyond_refused():
    ph.Contact(position=[MAX_COORDINATE, 0, 0], normal=[1, 0, 0], friction=MAX_FRICTION)
    with pytest.raises(ph.ContactError, match="position"):
        ph.Contact(position=[MAX_COORDINATE * 10, 0, 0], normal=[1, 0, 0])
    ph.Stiffness(normal=MAX_STIFFNESS, tangential=MIN_STIFFNESS, joint=math.inf)
    r = ph.force_closure(reference_grasp(), f_min=MAX_FORCE)
    assert r.is_force_closure and r.check().valid
    r = ph.force_closure(reference_grasp(), f_min=MIN_FORCE)
    assert r.is_force_closure and r.check().valid
    with pytest.raises(ph.InvalidInputError, match="G"):
        ph.Grasp.from_matrices(triangle(), G=np.full((6, 9), MAX_MATRIX_ENTRY * 10))


def test_a_long_warm_start_is_shortened_not_undecided():
    g = reference_grasp()
    for length in (1e10, 1e20, MAX_FORCE):
        r = ph.force_closure(g, y0=np.full(g.h, length))
        assert r.status == "prehensile" and r.check().valid
    b = ph.force_closure_batch([g, g], y0=np.full((2, g.h), 1e20))
    assert list(b.status) == ["prehensile", "prehensile"]


def test_a_singular_compliance_is_a_typed_error():
    J = np.random.default_rng(0).standard_normal((9, 2)) * 1e10  # |J|² ≫ 1/eps × contacts
    with pytest.raises(ph.InvalidInputError, match="compliance"):
        ph.Grasp.from_matrices(triangle(), J=J)


# ------------------------------------------------------------------ properties


@SETTINGS
@given(
    position=vectors(3),
    normal=vectors(3),
    friction=ANY_SCALAR,
    torsion=ANY_SCALAR,
    model=st.sampled_from(["point_with_friction", "frictionless", "soft_finger", "x", None]),
)
def test_contact(position, normal, friction, torsion, model):
    c = outcome(lambda: ph.Contact(position, normal, friction, model, torsional_friction=torsion))
    if c is not None:
        assert finite(c.position, c.normal, c.friction, c.alpha, c.norm_weights)
        assert abs(float(np.linalg.norm(c.normal)) - 1.0) < 1e-12
        assert 0 <= c.friction <= MAX_FRICTION


@SETTINGS
@given(
    scale=MAGNITUDES,
    friction=st.one_of(MAGNITUDES, PLAIN_FLOATS.map(abs)),
    J=st.one_of(st.none(), vectors(), MAGNITUDES.map(lambda s: np.ones((9, 2)) * s)),
    G=st.one_of(st.none(), st.none(), vectors(), st.just(np.full((6, 9), np.nan))),
    origin=st.one_of(st.none(), vectors(3)),
    rtol=st.one_of(st.just(1e-10), ANY_SCALAR),
)
def test_grasp_from_matrices(scale, friction, J, G, origin, rtol):
    contacts = outcome(lambda: triangle(friction, scale))
    if contacts is None:
        return
    if isinstance(J, np.ndarray) and J.shape == (9, 2):
        J = J * np.random.default_rng(1).standard_normal((9, 2))
    g = outcome(
        lambda: ph.Grasp.from_matrices(contacts, G=G, J=J, object_origin=origin, rank_rtol=rtol)
    )
    if g is not None:
        check_grasp(g)


@SETTINGS
@given(contacts=st.one_of(NOT_NUMBERS, st.lists(st.one_of(NOT_NUMBERS, st.integers()), max_size=3)))
def test_grasp_from_matrices_of_non_contacts(contacts):
    assert outcome(lambda: ph.Grasp.from_matrices(contacts)) is None


@SETTINGS
@given(points=vectors(), normals=vectors(), scale=MAGNITUDES)
def test_constraint_matrix_and_form_closure(points, normals, scale):
    A = outcome(lambda: ph.constraint_matrix(points, normals))
    pts, nrm = np.array([c.position for c in triangle()]), np.array([c.normal for c in triangle()])
    B = outcome(lambda: ph.constraint_matrix(scaled(scale, pts), scaled(scale, nrm)))
    for M in (A, B):
        if M is None:
            continue
        assert finite(M)
        r = outcome(lambda M=M: ph.form_closure(M))
        if r is not None:
            assert r.check().valid


@SETTINGS
@given(
    grasp=st.one_of(NOT_NUMBERS, st.just("reference")),
    f_min=st.one_of(st.none(), ANY_SCALAR),
    kappa=st.one_of(st.none(), ANY_SCALAR),
    max_iterations=st.one_of(st.none(), ANY_SCALAR),
    y0=st.one_of(st.none(), vectors(3)),
    margin_tol=st.one_of(st.none(), ANY_SCALAR),
)
def test_force_closure(grasp, f_min, kappa, max_iterations, y0, margin_tol):
    g = reference_grasp() if grasp == "reference" else grasp
    r = outcome(
        lambda: ph.force_closure(
            g, f_min=f_min, kappa=kappa, y0=y0, max_iterations=max_iterations, margin_tol=margin_tol
        )
    )
    if r is not None:
        check_verdict(r)


@SETTINGS
@given(
    friction=st.one_of(MAGNITUDES, PLAIN_FLOATS.map(abs)),
    scale=MAGNITUDES,
    origin=st.one_of(st.none(), vectors(3)),
)
def test_force_closure_of_extreme_grasps(friction, scale, origin):
    contacts = outcome(lambda: triangle(friction, scale))
    g = (
        None
        if contacts is None
        else outcome(lambda: ph.Grasp.from_matrices(contacts, object_origin=origin))
    )
    if g is not None:
        check_grasp(g)
        check_verdict(ph.force_closure(g))


@SETTINGS
@given(
    grasps=st.one_of(
        NOT_NUMBERS, st.lists(st.one_of(st.just("reference"), NOT_NUMBERS), max_size=3)
    ),
    y0=st.one_of(st.none(), vectors()),
    f_min=st.one_of(st.none(), ANY_SCALAR),
)
def test_force_closure_batch(grasps, y0, f_min):
    if isinstance(grasps, list):
        grasps = [reference_grasp() if x == "reference" else x for x in grasps]
    if isinstance(y0, np.ndarray) and y0.ndim == 1 and isinstance(grasps, list):
        y0 = np.tile(y0, (len(grasps), 1))
    b = outcome(lambda: ph.force_closure_batch(grasps, y0=y0, f_min=f_min))
    if b is not None:
        for i in range(len(b.status)):
            check_verdict(b[i])


@SETTINGS
@given(
    grasp=st.one_of(NOT_NUMBERS, st.just("reference")),
    f_min=st.one_of(st.none(), ANY_SCALAR),
    f_max=st.one_of(st.none(), ANY_SCALAR),
    kappa=st.one_of(st.none(), ANY_SCALAR),
    y0=st.one_of(st.none(), vectors(3)),
)
def test_quality_index(grasp, f_min, f_max, kappa, y0):
    g = reference_grasp() if grasp == "reference" else grasp
    r = outcome(lambda: ph.quality_index(g, f_min=f_min, f_max=f_max, kappa=kappa, y0=y0))
    if r is not None:
        assert finite(r.value, r.V, r.y, r.sigma)
        if r.converged:
            assert r.check().valid


@SETTINGS
@given(
    normal=ANY_SCALAR,
    tangential=ANY_SCALAR,
    joint=st.one_of(ANY_SCALAR, vectors()),
    J_scale=MAGNITUDES,
)
def test_stiffness(normal, tangential, joint, J_scale):
    model = outcome(lambda: ph.Stiffness(normal=normal, tangential=tangential, joint=joint))
    if model is None:
        return
    J = scaled(J_scale, np.random.default_rng(2).standard_normal((9, 2)))
    g = outcome(lambda: ph.Grasp.from_matrices(triangle(), J=J, K=model))
    if g is not None:
        check_grasp(g)


@SETTINGS
@given(G_scale=MAGNITUDES, J_scale=st.one_of(st.none(), MAGNITUDES))
def test_controllable_internal_forces(G_scale, J_scale):
    G = scaled(G_scale, reference_grasp().G)
    J = None if J_scale is None else scaled(J_scale, np.ones((9, 2)))
    f = outcome(lambda: ph.controllable_internal_forces(G, J))
    if f is not None:
        assert finite(f.E)


@SETTINGS
@given(G=st.one_of(vectors(), st.just("G")), J=st.one_of(st.none(), vectors()))
def test_controllable_internal_forces_of_non_matrices(G, J):
    f = outcome(lambda: ph.controllable_internal_forces(G, J))
    if f is not None:
        assert finite(f.E)


@SETTINGS
@given(
    q=st.one_of(vectors(1), ANY_SCALAR),
    contacts=st.one_of(
        NOT_NUMBERS, st.just("star"), st.lists(st.one_of(NOT_NUMBERS, st.integers()), max_size=3)
    ),
    origin=st.one_of(st.none(), vectors(3)),
    stiffness=st.one_of(st.none(), NOT_NUMBERS, ANY_SCALAR),
)
def test_hand_grasp(q, contacts, origin, stiffness):
    hand = star_gripper()
    cs = star_contacts() if contacts == "star" else contacts
    g = outcome(lambda: hand.grasp(q, cs, object_origin=origin, stiffness=stiffness))
    if g is not None:
        check_grasp(g)
        check_verdict(ph.force_closure(g))
    J = outcome(lambda: hand.contact_jacobian(q, cs))
    if J is not None:
        assert finite(J)
