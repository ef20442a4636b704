"""Form-closure results and the free-motion cone follow the one result protocol.

Verdicts from the paper: Example 1's cube is form closure (so its cone is {0}: not A.D.),
Example 2 without c4 is not (Fig. 4), and a planar grasp with fewer than d + 1 = 4 contacts
cannot be (Proposition 1); a single contact's cone has interior points (S.A.D.).
"""

import json
import re

import numpy as np
import pytest
from problems import example1_cube, example2_planar

import prehensile as ph
from prehensile.closure.form_closure_lp import proxqp_margin
from prehensile.numerics.lp import LPResult
from prehensile.results import CertificateCheck, Result


def round_trip(result):
    assert isinstance(result, Result), type(result).__name__
    check = result.check()
    assert isinstance(check, CertificateCheck)
    json.loads(json.dumps(check.to_dict(), allow_nan=False))
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["status"] == result.status
    return check, data


def test_form_closure_results_follow_the_protocol():
    closed = ph.form_closure(ph.constraint_matrix(*example1_cube()))
    check, data = round_trip(closed)
    assert closed.status == "form_closure" and check.valid and check.kind == "null_vector"
    assert check["residual"] <= 1e-8 and check["min_x"] > 0
    assert data["is_form_closure"] is True and "lp" not in data
    assert isinstance(closed.lp, LPResult)

    open_ = ph.form_closure(ph.constraint_matrix(*example2_planar(remove_c4=True)))
    check, data = round_trip(open_)
    assert open_.status == "not_form_closure" and check.valid and check.kind == "free_motion"
    assert check["min_slack"] >= -1e-8
    np.testing.assert_allclose(data["certificate"], open_.certificate)

    three = ph.constraint_matrix(*[v[:3] for v in example2_planar()])  # Proposition 1
    few = ph.form_closure(three)
    assert round_trip(few)[0].valid and few.reuleaux_somov is not None

    partial = ph.partial_form_closure(ph.constraint_matrix(*example1_cube()), np.eye(6)[:, :2])
    assert partial.status == "form_closure" and round_trip(partial)[0].valid


def test_a_tampered_certificate_says_what_failed():
    closed = ph.form_closure(ph.constraint_matrix(*example1_cube()))
    bad = ph.FormClosureResult(True, 1.0, 6, -closed.certificate, "", closed.A)
    check = bad.check()
    assert not check and "positive" in check.message
    zero = ph.FormClosureResult(False, 0.0, 6, np.zeros(6), "", closed.A)
    assert not zero.check() and "zero" in zero.check().message
    push = ph.FormClosureResult(False, 0.0, 6, np.eye(6)[0], "", closed.A)
    check = push.check()
    assert not check and check["min_slack"] < 0


def test_free_motion_cones_follow_the_protocol():
    A = ph.constraint_matrix(*example1_cube())
    cone = ph.free_motion_cone(A)
    check, data = round_trip(cone)
    assert cone.status == "not_accessible" and check.valid and check.kind == "cone"
    assert data["rays"] == [[] for _ in range(6)] or np.size(data["rays"]) == 0

    one = ph.free_motion_cone(A[:, :1])  # one contact: a half-space of free motions
    check, _ = round_trip(one)
    assert one.status == "strongly_accessible" and check.valid

    open_ = ph.free_motion_cone(ph.constraint_matrix(*example2_planar(remove_c4=True)))
    assert open_.status in ("accessible", "strongly_accessible") and round_trip(open_)[0].valid
    fake = ph.FreeMotionCone(
        open_.lineality, open_.rays, open_.is_accessible, not open_.is_strongly_accessible,
        open_.rank, open_.intersections, open_.A,
    )  # fmt: skip
    assert not fake.check() and "flags" in fake.check().message


def test_the_margin_lp_answer_is_a_public_lp_result():
    A = ph.constraint_matrix(*example1_cube())
    Z = np.linalg.svd(A)[2][6:].T
    result, x = proxqp_margin(Z)
    assert isinstance(result, LPResult) and result.success
    assert x.min() > 0 and np.abs(A @ x).max() <= 1e-8 * np.abs(x).max()


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("abc", "the constraint matrix A is not a matrix of numbers (give GN, d x n, or a Grasp)"),
        ([1.0, 2.0], "the constraint matrix A must be d x n"),
        ([[1.0, np.nan]], "A[0, 1] = nan is not finite (contact 1)"),
    ],
)
def test_constraint_matrix_messages(value, message):
    with pytest.raises(ph.InvalidInputError, match=re.escape(message)):
        ph.form_closure(value)
