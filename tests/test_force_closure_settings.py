"""Settings and the result protocol of force closure and of the quality index."""

import dataclasses
import json

import numpy as np
import pytest
from socp_oracle import random_grasp
from test_force_closure import example6, triangle_contacts

import prehensile as ph
from prehensile.closure.force import (
    DEFAULT_SETTINGS,
    ForceClosureProblem,
    NewtonSettings,
    force_closure,
    force_closure_batch,
    partial_force_closure,
)
from prehensile.model.contact import cone_cosine
from prehensile.numerics import newton_kernel
from prehensile.quality.index import DEFAULT_QUALITY, QualitySettings, quality_index
from prehensile.results import MARGINAL, UNDECIDED, CertificateCheck, Result


def example6_grasp(theta: float) -> ph.Grasp:
    contacts, J = example6(theta)
    return ph.Grasp.from_matrices(contacts, J=J)


# ------------------------------------------------------------------ one settings object


def test_the_kernel_reads_settings_by_name():
    fields = {f.name for f in dataclasses.fields(NewtonSettings)}
    assert set(newton_kernel.PARAMETERS) - fields == {"default_start"}
    assert len(set(newton_kernel.PARAMETERS)) == newton_kernel.N_PARAMS
    s = NewtonSettings(kappa=0.25, expansion=4.0)
    vector = s.kernel_params(newton_kernel.PARAMETERS, default_start=False)
    assert vector[newton_kernel.P_KAPPA] == 0.25
    assert vector[newton_kernel.P_EXPANSION] == 4.0
    assert vector[newton_kernel.P_DEFAULT_START] == 0.0
    assert not vector.flags.writeable


def test_documented_defaults():
    # the values the module constants had, and Example 6's for the index
    s = DEFAULT_SETTINGS
    assert (s.f_min, s.kappa, s.margin_tol, s.max_iterations) == (1.0, 0.1, 1e-9, 100)
    q = DEFAULT_QUALITY
    assert (q.f_min, q.f_max, q.kappa, q.decrement_rtol) == (0.1, 100.0, 1e-5, 1e-14)
    assert (q.armijo, q.backtrack, q.norm_smoothing) == (s.armijo, s.backtrack, s.norm_smoothing)


def test_settings_argument_and_keywords_agree():
    rng = np.random.default_rng(3)
    for _ in range(10):
        g = random_grasp(rng)
        plain = force_closure(g, kappa=0.05, max_iterations=30)
        given = force_closure(g, settings=NewtonSettings(kappa=0.05, max_iterations=30))
        mixed = force_closure(g, settings=NewtonSettings(kappa=0.05), max_iterations=30)
        for r in (given, mixed):
            assert r.status == plain.status and r.iterations == plain.iterations
            np.testing.assert_array_equal(r.y, plain.y)
        batch = force_closure_batch([g], settings=NewtonSettings(kappa=0.05, max_iterations=30))
        assert batch.status[0] == plain.status
    g = example6_grasp(60.0)
    a = quality_index(g, kappa=1e-4)
    b = quality_index(g, settings=QualitySettings(kappa=1e-4))
    assert a.value == b.value and b.settings.kappa == 1e-4


def test_bad_settings_raise_typed_errors():
    with pytest.raises(ph.InvalidInputError, match="kappa"):
        NewtonSettings(kappa=0.0)
    with pytest.raises(ph.InvalidInputError, match="margin_tol"):
        NewtonSettings(margin_tol=-1.0)
    with pytest.raises(ph.InvalidInputError, match="max_iterations"):
        NewtonSettings(max_iterations=2.5)  # type: ignore[arg-type]
    with pytest.raises(ph.InvalidInputError, match="settings"):
        force_closure(example6_grasp(60.0), settings="fast")  # type: ignore[arg-type]
    with pytest.raises(ph.InvalidInputError, match="kappa_factor"):
        QualitySettings(kappa_factor=1.0)


def test_alpha_is_the_cone_cosine():
    rng = np.random.default_rng(5)
    for _ in range(5):
        g = random_grasp(rng, planar=False, models="point_with_friction")
        cones = ForceClosureProblem.from_grasp(g).cones
        mu = np.array([c.friction for c in g.contacts])
        np.testing.assert_array_equal(cones.alpha[0], cone_cosine(mu))
        np.testing.assert_allclose(cones.alpha[0], 1 / np.sqrt(1 + mu**2), rtol=1e-15)


# ------------------------------------------------------------------ one result protocol


def follows(result: object) -> CertificateCheck:
    assert isinstance(result, Result)
    check = result.check()
    assert isinstance(check, CertificateCheck)
    json.dumps(check.to_dict(), allow_nan=False)
    json.dumps(result.to_dict(), allow_nan=False)
    return check


def test_force_closure_results_follow_the_protocol():
    rng = np.random.default_rng(11)
    grasps = [random_grasp(rng, n=3, planar=False, models="point_with_friction") for _ in range(30)]
    for g in grasps:
        r = force_closure(g)
        assert r.status in ("prehensile", "not_prehensile", MARGINAL, UNDECIDED)
        check = follows(r)
        assert check.valid, check.message
        assert set(check.values) == {
            "equilibrium_residual",
            "span_residual",
            "margin_lower",
            "margin_upper",
        }
        lower, upper = r.margin_bounds
        if r.status == "prehensile":
            assert check["margin_lower"] == pytest.approx(lower, rel=1e-6)
        else:
            assert check["margin_upper"] == pytest.approx(upper, rel=1e-6, abs=1e-12)
    batch = force_closure_batch(grasps)
    check = follows(batch)
    assert check.valid and check["grasps"] == 30 and check["failed"] == 0
    assert batch.to_dict()["status"] == list(batch.status)
    # a tampered certificate fails the batch's check
    some = int(np.flatnonzero(batch.is_prehensile)[0])
    y = batch.y.copy()
    y[some] = -y[some]
    p = batch.contact_forces.copy()
    p[some] = -p[some]
    tampered = dataclasses.replace(batch, y=y, contact_forces=p)
    assert not tampered.check() and tampered.check()["failed"] == 1


def test_partial_force_closure_follows_the_protocol():
    fc = ph.Grasp.from_matrices(triangle_contacts(0.5), J=np.eye(6))
    r = partial_force_closure(fc)
    assert r.is_partial_force_closure and r.status == "prehensile" and follows(r).valid
    # a wrench outside R(G): here G of two opposite contacts cannot balance a torque about
    # the line joining them
    two = [
        ph.Contact([0, 0, 1], [0, 0, -1], friction=0.5),
        ph.Contact([0, 0, -1], [0, 0, 1], friction=0.5),
    ]
    g = ph.Grasp.from_matrices(two)
    torque = np.zeros(6)
    torque[5] = 1.0
    r = partial_force_closure(g, torque)
    assert not r.is_partial_force_closure and r.unresisted.shape[1] == 1
    check = follows(r)
    assert check.valid and check.kind == "unresisted_wrench"
    # not prehensile: the prehensility's dual certificate carries the verdict
    r = partial_force_closure(example6_grasp(10.0))
    assert r.status == "not_prehensile" and follows(r).valid


def test_quality_check_recomputes_the_index():
    rng = np.random.default_rng(2)
    checked = 0
    while checked < 10:
        g = random_grasp(rng, spread=0.3)
        if not ph.force_closure(g).is_prehensile:
            continue
        checked += 1
        q = quality_index(g)
        assert q.status == "converged"
        check = follows(q)
        assert check.valid and check.kind == "interior_minimiser", check.message
        assert check["value_error"] < 1e-12
        # a point that is not the minimiser fails: ȳ moved by 1 %
        moved = dataclasses.replace(q, y=1.01 * q.y)
        assert not moved.check()
    # not prehensile: some σ ≥ 0 at ȳ and the index is below κ²/3
    q = quality_index(example6_grasp(10.0))
    check = q.check()
    if q.converged:
        assert check.kind == "exterior_minimiser" and check.valid, check.message
    else:
        assert q.status == "not_converged" and not check.valid
