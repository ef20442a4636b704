"""Grasp files: schema validation names the file and the field path."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import prehensile as ph
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec, parse_spec

GRASPS = Path(__file__).parents[1] / "examples" / "grasps"

BASE = {
    "hand": "star_gripper",
    "q": [0.511324865],
    "friction": 1.0,
    "contacts": [
        {"link": "finger_1_tip", "position": [0.0, 0.288675135, 0.0], "normal": [0, -1, 0]},
        {"link": "finger_2_tip", "position": [-0.25, -0.144337567, 0.0],
         "normal": [0.866025404, 0.5, 0.0]},
        {"link": "finger_3_tip", "position": [0.25, -0.144337567, 0.0],
         "normal": [-0.866025404, 0.5, 0.0]},
    ],
}  # fmt: skip


def write(tmp_path: Path, data, name="grasp.yaml") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return p


def with_(path: str, value):
    """BASE with one field replaced; path like 'contacts.1.normal' (None deletes)."""
    data = json.loads(json.dumps(BASE))
    keys = path.split(".")
    target = data
    for k in keys[:-1]:
        target = target[int(k)] if isinstance(target, list) else target[k]
    last = int(keys[-1]) if isinstance(target, list) else keys[-1]
    if value is None:
        del target[last]
    else:
        target[last] = value
    return data


def test_yaml_and_json_give_the_same_grasp(tmp_path):
    a = build_grasp(load_spec(write(tmp_path, BASE)))
    b = build_grasp(load_spec(write(tmp_path, json.dumps(BASE), "grasp.json")))
    np.testing.assert_array_equal(a.G, b.G)
    np.testing.assert_array_equal(a.J, b.J)


def test_example6_file_matches_the_paper():
    g = build_grasp(load_spec(GRASPS / "star_gripper_example6.yaml"))
    # Example 6: J is 9 x 1, N(G) is 3-D, only one internal force is controllable
    assert g.J.shape == (9, 1) and (g.h0, g.h) == (3, 1)
    a = 1 / (2 * math.sqrt(3))
    for c in g.contacts:
        assert np.linalg.norm(c.position) == pytest.approx(a, abs=1e-8)
        assert c.alpha == pytest.approx(math.sqrt(2) / 2)


def test_q_as_mapping_and_degrees(tmp_path):
    spec = parse_spec(with_("q", {"finger_1_joint": 0.511324865}))
    assert build_grasp(spec).q.tolist() == [0.511324865]
    data = {
        "hand": "underactuated_gripper",
        "q": [20.0, 30.0],
        "q_unit": "deg",
        "contacts": [{"link": "left_tip", "position": [0, 0.08], "normal": [-1, 0]}],
    }
    g = build_grasp(parse_spec(data))
    np.testing.assert_allclose(g.q, np.radians([20.0, 30.0]))


def test_hand_path_is_relative_to_the_file(tmp_path):
    urdf = Path(ph.load_hand("star_gripper").urdf_path)
    (tmp_path / "hands").mkdir()
    (tmp_path / "hands" / "star.urdf").write_text(urdf.read_text())
    g = build_grasp(load_spec(write(tmp_path, with_("hand", "hands/star.urdf"))))
    assert g.hand.urdf_path.resolve() == (tmp_path / "hands" / "star.urdf").resolve()


BROKEN = [
    ("hand", None, "hand: required"),
    ("hand", 3, "hand: expected a non-empty string"),
    ("hand", "no_such_hand", "no_such_hand"),
    ("q", None, "q: required"),
    ("q", "abc", "q: expected a list"),
    ("q", [0.1, 0.2], "has 1 actuated DoF"),
    ("q", [float("nan")], "q[0]: expected a finite number"),
    ("q", [5.0], "q:"),
    ("q", {"nope": 0.1}, "q.nope: not an actuated joint"),
    ("q_unit", "grad", "q_unit"),
    ("contacts", None, "contacts: expected a non-empty list"),
    ("contacts", [], "contacts: expected a non-empty list"),
    ("contacts.1", "finger", "contacts[1]: expected a mapping"),
    ("contacts.1.normal", [0, 0, 0], "contacts[1].normal: [0.0, 0.0, 0.0] is zero"),
    ("contacts.1.normal", None, "contacts[1].normal: give both"),
    ("contacts.2.normal", [1, 0], "contacts[2].normal: expected 3 numbers"),
    ("contacts.0.position", [0, "x", 0], "contacts[0].position[1]: expected a number"),
    ("contacts.0.friction", -0.5, "contacts[0].friction: must be ≥ 0"),
    ("contacts.0.model", "sticky", "contacts[0].model: expected one of"),
    ("contacts.0.link", "finger_9_tip", 'contacts[0].link: "finger_9_tip" is not a link'),
    ("contacts.0.colour", "red", "contacts[0].colour: unknown field"),
    ("friction", -1, "friction: must be ≥ 0"),
    ("friction", "high", "friction: expected a number"),
    ("colour", "red", "colour: unknown field"),
    ("object", {"shape": "torus"}, "object.shape"),
    ("object", {"shape": "box", "size": [1, 2]}, "object.size"),
    ("object", {"shape": "sphere"}, "object.radius"),
    ("object", {"shape": "cylinder", "radius": 0.1}, "object.length"),
    ("object", {"shape": "convex_hull", "vertices": [[0, 0, 0]]}, "object.vertices"),
    ("stiffness", {"normal": -1}, "stiffness.normal: expected a positive number"),
    ("stiffness", {"colour": 1}, "stiffness.colour"),
    ("quality", {"f_min": 10, "f_max": 1}, "quality.f_max"),
    ("check_limits", "yes", "check_limits"),
    ("object_origin", [0, 0, 0, 0], "object_origin: expected 2 or 3 numbers"),
]


@pytest.mark.parametrize(("path", "value", "message"), BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_grasp_files_name_the_file_and_field(tmp_path, path, value, message):
    data = with_(path, value) if value is not None or "." in path or path in BASE else None
    if path == "hand" and value is None:
        data = with_("hand", None)
    elif data is None:
        data = with_(path, value)
    f = write(tmp_path, data)
    with pytest.raises(ph.PrehensileError) as info:
        build_grasp(load_spec(f))
    text = str(info.value)
    assert message in text
    assert str(f) in text


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("hand: [unclosed", "not valid YAML"),
        ("- just\n- a list\n", "top level must be a mapping"),
        ("", "top level must be a mapping"),
    ],
)
def test_syntax_errors(tmp_path, text, message):
    with pytest.raises(ph.SpecError, match=message):
        load_spec(write(tmp_path, text))


def test_bad_json_and_missing_file(tmp_path):
    with pytest.raises(ph.SpecError, match="not valid JSON"):
        load_spec(write(tmp_path, "{nope", "grasp.json"))
    with pytest.raises(ph.SpecError, match="no such grasp file"):
        load_spec(tmp_path / "absent.yaml")


def test_out_of_limits_q_is_allowed_only_on_request(tmp_path):
    data = with_("q", [0.9])
    with pytest.raises(ph.SpecError, match="q:"):
        build_grasp(parse_spec(data))
    data["check_limits"] = False
    assert build_grasp(parse_spec(data)).q.tolist() == [0.9]


def test_contacts_named_by_link_are_found_on_the_object():
    g = build_grasp(load_spec(GRASPS / "allegro_sphere.yaml"))
    centre, radius = np.array([0.088, 0.0, 0.024]), 0.043
    assert sorted(c.link for c in g.contacts) == sorted(g.hand.fingertips)
    for c in g.contacts:
        # on the sphere's surface, normal towards its centre (geometry, not the detector)
        assert abs(np.linalg.norm(c.position - centre) - radius) < 1e-9
        to_centre = (centre - c.position) / np.linalg.norm(centre - c.position)
        np.testing.assert_allclose(c.normal, to_centre, atol=1e-9)
    np.testing.assert_allclose(g.object_origin, centre)


def test_link_that_does_not_touch_is_named(tmp_path):
    data = {
        "hand": "panda_hand",
        "q": [0.04],
        "object": {"shape": "box", "size": [0.03, 0.04, 0.03], "position": [0, 0, 0.1]},
        "contacts": [{"link": "panda_leftfinger"}],
    }
    with pytest.raises(ph.SpecError, match=r"contacts\[0\].link: \"panda_leftfinger\" does not"):
        build_grasp(load_spec(write(tmp_path, data)))
    del data["object"]
    with pytest.raises(ph.SpecError, match=r"contacts\[0\]: give position and normal, or an"):
        build_grasp(load_spec(write(tmp_path, data)))


def test_a_contact_refused_by_the_model_is_named_once():
    """The library's ContactError names the contact; the grasp-file message names it once."""
    import dataclasses

    spec = load_spec(GRASPS / "star_gripper_example6.yaml")
    bad = dataclasses.replace(spec.contacts[0], normal=(0.0, 0.0, 0.0))
    spec = dataclasses.replace(spec, contacts=(bad, *spec.contacts[1:]))
    with pytest.raises(ph.SpecError) as info:
        build_grasp(spec)
    message = str(info.value)
    assert "contacts[0]: " in message and "is zero" in message
    assert message.count("contacts[0]") == 1, message
