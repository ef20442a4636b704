"""One protocol for every result: ``status``, ``check() -> CertificateCheck``, ``to_dict()``.

The verdicts come from the paper's own examples (Example 1's cube, Example 6's star gripper at
θ = 60° and 10°), so each status below is known without running prehensile; a tampered
certificate must fail its check (the check does not trust the solver).
"""

import dataclasses
import json

import numpy as np
import pytest
from problems import example1_cube, example2_planar, example6

import prehensile as ph
from prehensile.results import MARGINAL, UNDECIDED, CertificateCheck, Result

STATUSES = {
    "FormClosureResult": {"form_closure", "not_form_closure", MARGINAL},
    "FreeMotionCone": {"not_accessible", "accessible", "strongly_accessible"},
    "ForceClosureResult": {"prehensile", "not_prehensile", MARGINAL, UNDECIDED},
    "PartialForceClosureResult": {"prehensile", "not_prehensile", MARGINAL, UNDECIDED},
    "QualityResult": {"converged", "not_converged"},
}


def example6_grasp(theta: float) -> ph.Grasp:
    points, normals, J, _ = example6(theta)
    contacts = [ph.Contact(p, n, friction=1.0) for p, n in zip(points, normals)]
    return ph.Grasp.from_matrices(contacts, J=J)


def follows_the_protocol(result: object) -> CertificateCheck:
    assert isinstance(result, Result), type(result).__name__
    status = result.status
    name = type(result).__name__
    if name in STATUSES:
        assert status in STATUSES[name], (name, status)
    check = result.check()
    assert isinstance(check, CertificateCheck), (name, type(check))
    assert bool(check) is bool(check.valid)
    json.dumps(check.to_dict(), allow_nan=False)
    json.dumps(result.to_dict(), allow_nan=False)
    return check


def test_form_closure_of_example_1_and_its_planar_counterexample():
    closed = ph.form_closure(ph.constraint_matrix(*example1_cube()))
    assert closed.status == "form_closure" and follows_the_protocol(closed)
    # Example 2 without c4 is not form closure (the paper's Fig. 4): a free motion escapes.
    open_ = ph.form_closure(ph.constraint_matrix(*example2_planar(remove_c4=True)))
    assert open_.status == "not_form_closure" and follows_the_protocol(open_)
    # a free motion turned around violates the constraints it grazed: the check must fail
    u = open_.certificate
    A = open_.A
    if (A.T @ -u).min() < -1e-6:
        bad = dataclasses.replace(open_, certificate=-u)
        assert not bad.check()
    bad = dataclasses.replace(closed, certificate=-closed.certificate)
    assert not bad.check()


def test_free_motion_cone_of_example_1():
    cone = ph.free_motion_cone(ph.constraint_matrix(*example1_cube()))
    assert cone.status == "not_accessible" and follows_the_protocol(cone)


@pytest.mark.parametrize(("theta", "status"), [(60.0, "prehensile"), (10.0, "not_prehensile")])
def test_force_closure_of_example_6(theta, status):
    g = example6_grasp(theta)
    r = ph.force_closure(g)
    assert r.status == status and follows_the_protocol(r)
    batch = ph.force_closure_batch([g, g])
    assert follows_the_protocol(batch)
    if status == "prehensile":
        tampered = dataclasses.replace(
            r, y=-r.y, contact_forces=tuple(-f for f in r.contact_forces)
        )
        assert not tampered.check()


def test_quality_index_of_example_6():
    q = ph.quality_index(example6_grasp(60.0))
    assert q.status == "converged" and follows_the_protocol(q)
    wrong = dataclasses.replace(q, value=2 * q.value)
    assert not wrong.check()


def test_the_report_of_an_analysis():
    report = ph.analyse(example6_grasp(60.0))
    check = follows_the_protocol(report)
    assert check.valid
    assert np.isfinite(report.to_dict()["quality"]["value"])
