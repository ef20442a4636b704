"""analyse(): one report bundling every analysis, JSON-safe."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec

GRASPS = Path(__file__).parents[1] / "examples" / "grasps"


@pytest.fixture(scope="module")
def star60():
    return build_grasp(load_spec(GRASPS / "star_gripper_example6.yaml"))


def test_report_bundles_the_analyses(star60):
    report = ph.analyse(star60)
    assert report.force_closure.is_force_closure
    assert report.force_closure.check()
    # the frictionless reading of three contacts cannot form-close (Reuleaux–Somov, d + 1 = 7)
    assert not report.form_closure.is_form_closure
    assert report.quality is not None and report.quality.value > 0
    assert report.metrics is not None and report.free_motion is not None
    d = report.to_dict()
    text = json.dumps(d, allow_nan=False)  # strictly JSON: no NaN, no numpy types
    back = json.loads(text)
    assert (back["h0"], back["h"], back["is_defective"]) == (3, 1, True)
    assert back["hand"]["name"] == "star_gripper"
    assert len(back["contacts"]) == 3
    # the reported certificate forces are internal: G p = 0 (checked from the JSON alone)
    p = np.concatenate([c["force"] for c in back["contacts"]])
    G = np.array(
        ph.grasp_matrix([ph.Contact(c["position"], c["normal"]) for c in back["contacts"]])
    )
    assert np.abs(G @ p).max() < 1e-9 * max(1.0, np.abs(p).max())


def test_report_of_a_grasp_without_hand():
    contacts = [
        ph.Contact([-1, 0], [1, 0], friction=0.5),
        ph.Contact([1, 0], [-1, 0], friction=0.5),
    ]
    report = ph.analyse(ph.Grasp.from_matrices(contacts))
    d = json.loads(json.dumps(report.to_dict(), allow_nan=False))
    assert d["hand"] is None and d["d"] == 3
    # two antipodal planar contacts with friction: force closure (non-defective, rank G = 3)
    assert d["force_closure"]["is_force_closure"] is True
    # the L1 ε of this grasp in closed form: μ/√(μ² + 2)
    assert d["metrics"]["epsilon_l1"] == pytest.approx(0.5 / math.sqrt(0.5**2 + 2))


def test_optional_parts_can_be_skipped(star60):
    report = ph.analyse(star60, quality=False, metrics=False, free_motion=False)
    assert report.quality is None and report.metrics is None and report.free_motion is None
    assert json.loads(json.dumps(report.to_dict()))["quality"] is None


def test_analyse_refuses_non_grasps():
    with pytest.raises(ph.InvalidInputError, match="Grasp"):
        ph.analyse("grasp.yaml")  # type: ignore[arg-type]
