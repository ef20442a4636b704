"""Closing a hand with the options of contact detection, on a one-DoF vice with a fixed jaw.

tests/data/fixed_jaw_gripper.urdf is a vice: a palm slab, a jaw welded to it and a jaw that
one prismatic joint slides towards it. Every expected stop, contact point and normal below
is derived from the URDF's dimensions (its comment and the constants here): flat faces
meeting flat faces. The verdicts come from the rank of G for two opposing contacts and from
Bicchi's definitions (a squeeze strictly inside the cones, G of full rank).
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest

import prehensile as ph
from prehensile.errors import ConfigurationError, ContactError, InvalidInputError
from prehensile.hands.contact_options import DEFAULT_TOLERANCE, option_names

DATA = Path(__file__).parent / "data"
VICE = DATA / "fixed_jaw_gripper.urdf"
TOL = DEFAULT_TOLERANCE
#: coal resolves a distance to about its GJK tolerance: a face on a face is 0 within this.
COAL_EPS = 1e-9

# The vice's geometry (fixed_jaw_gripper.urdf), world frame = palm frame, m.
PALM_TOP = 0.0  # the palm's top face: the plane y = 0
PALM_X = (-0.08, 0.08)
FIXED_FACE = -0.05  # the fixed jaw's inner face: the plane x = -0.05
MOVING_FACE_AT_0 = 0.07  # the moving jaw's inner face at q = 0: x = 0.07 - q
JAW_Y = (0.0, 0.06)  # both jaws' faces span these y and z
JAW_Z = (-0.02, 0.02)
Q_RANGE = (0.0, 0.11)


@pytest.fixture(scope="module")
def vice() -> ph.Hand:
    # Both jaws name a finger: the fixed one too (the URDF's leaf links are the moving ones).
    return ph.load_hand(VICE, fingertips=["fixed_jaw", "moving_jaw"])


def box_between(x0: float, x1: float, y0: float, y1: float, z: float = 0.01) -> ph.Box:
    """The box [x0, x1] x [y0, y1] x [-z, z]."""
    return ph.Box(
        [x1 - x0, y1 - y0, 2 * z], position=[(x0 + x1) / 2, (y0 + y1) / 2, 0.0], name="box"
    )


def expected_stop(box_right_face: float) -> tuple[float, float]:
    """The q interval where the moving jaw's face is within [0, TOL] of the box's face."""
    q_touch = MOVING_FACE_AT_0 - box_right_face
    return q_touch - TOL, q_touch


def on_rectangle(p: np.ndarray, axes: tuple[int, int], a: tuple, b: tuple) -> bool:
    """Whether coordinates ``axes`` of p lie in the rectangle a x b (COAL_EPS slack)."""
    u, v = p[axes[0]], p[axes[1]]
    return bool(a[0] - COAL_EPS <= u <= a[1] + COAL_EPS and b[0] - COAL_EPS <= v <= b[1] + COAL_EPS)


# ---------------------------------------------------------------- one DoF, fixed links


def test_a_one_dof_hand_closes(vice: ph.Hand) -> None:
    """Pinocchio gives a one-DoF model's joint Jacobian as a 6-vector; closing must not care."""
    assert vice.nq == 1 and vice.model.nv == 1
    box = box_between(-0.03, 0.01, 0.005, 0.035)  # clear of the palm and the fixed jaw
    result = vice.close([0.0], box, direction=[1.0])
    lo, hi = expected_stop(0.01)
    assert lo <= result.q[0] <= hi + COAL_EPS
    assert result.stopped_by == {"jaw_joint": "contact"}
    assert result.contacts.links == ("moving_jaw",)
    assert result.static_links == ()
    assert result.touched == ("moving_jaw",) and result.untouched == ("fixed_jaw",)
    # The fixed jaw is a finger that no DoF moves: it does not touch, and nothing stopped it.
    assert result.fingers["fixed_jaw"].reasons == {}
    assert "fixed_jaw: does not touch (stopped by: no DoF moves it)" in result.summary()


def test_one_joint_hand_without_collision_geometry_runs_to_its_limit() -> None:
    hand = ph.load_hand(DATA / "one_joint.urdf")
    result = hand.close([0.0], ph.Sphere(0.01, position=[0.5, 0.0, 0.1]), direction=[1.0])
    assert result.stopped_by == {"slide": "limit"} and result.q[0] == 1.0  # its upper limit
    assert len(result.contacts) == 0 and result.touched == ()


def test_vice_reports_the_fixed_jaw_and_the_palm(vice: ph.Hand) -> None:
    """A box on the palm against the fixed jaw: three faces touch it at the stop."""
    x0, x1, y1 = FIXED_FACE, 0.0, 0.03
    box = box_between(x0, x1, PALM_TOP, y1)
    result = vice.close([0.0], box, direction=[1.0])
    lo, hi = expected_stop(x1)
    assert lo <= result.q[0] <= hi + COAL_EPS
    assert result.stopped_by == {"jaw_joint": "contact"}
    assert sorted(result.contacts.links) == ["fixed_jaw", "moving_jaw", "palm"]
    assert result.static_links == ("palm", "fixed_jaw")  # in the order of the contacts
    assert result.all_touched and result.fingers["fixed_jaw"].contact_links == ("fixed_jaw",)
    assert "also touching, moved by no DoF: palm, fixed_jaw" in result.summary()
    by = result.contacts.by_link()
    # Each contact lies on the box's face, inside the overlap of that face and the hand's.
    fixed, moving, palm = by["fixed_jaw"], by["moving_jaw"], by["palm"]
    overlap_y = (max(JAW_Y[0], PALM_TOP), min(JAW_Y[1], y1))
    assert fixed.point[0] == pytest.approx(x0, abs=COAL_EPS)
    assert on_rectangle(fixed.point, (1, 2), overlap_y, (-0.01, 0.01))
    assert np.allclose(fixed.normal, [1, 0, 0], atol=1e-12)  # into the box
    assert abs(fixed.distance) <= COAL_EPS
    assert moving.point[0] == pytest.approx(x1, abs=COAL_EPS)
    assert on_rectangle(moving.point, (1, 2), overlap_y, (-0.01, 0.01))
    assert np.allclose(moving.normal, [-1, 0, 0], atol=1e-12)
    assert 0.0 <= moving.distance <= TOL
    # The moving jaw's face is where q puts it: x = 0.07 - q, the gap away from the box.
    assert moving.hand_point[0] == pytest.approx(MOVING_FACE_AT_0 - result.q[0], abs=COAL_EPS)
    assert moving.hand_point[0] - x1 == pytest.approx(moving.distance, abs=COAL_EPS)
    assert palm.point[1] == pytest.approx(PALM_TOP, abs=COAL_EPS)
    assert on_rectangle(palm.point, (0, 2), (max(x0, PALM_X[0]), min(x1, PALM_X[1])), (-0.01, 0.01))
    assert np.allclose(palm.normal, [0, 1, 0], atol=1e-12)


def test_links_option_leaves_the_palm_out(vice: ph.Hand) -> None:
    box = box_between(FIXED_FACE, 0.0, PALM_TOP, 0.03)
    result = vice.close([0.0], box, direction=[1.0], links=["fixed_jaw", "moving_jaw"])
    assert sorted(result.contacts.links) == ["fixed_jaw", "moving_jaw"]
    assert result.static_links == ("fixed_jaw",)
    assert result.options.links == ("fixed_jaw", "moving_jaw")


# ---------------------------------------------------------------- verdicts of the vice


def vice_grasp(vice: ph.Hand, **options) -> tuple[ph.Grasp, ph.CloseResult]:
    """The vice closed on a box held against the fixed jaw, clear of the palm."""
    box = box_between(FIXED_FACE, 0.0, 0.01, 0.04)
    result = vice.close([0.0], box, direction=[1.0], **options)
    assert sorted(result.contacts.links) == ["fixed_jaw", "moving_jaw"]
    g = vice.grasp(result.q, result.contacts.contacts, object_origin=box.position, obj=box)
    return g, result


def squeeze(g: ph.Grasp) -> np.ndarray:
    """The unit squeeze of two opposing contacts along x, in g's force components."""
    p = np.zeros(g.G.shape[1])
    for k, c in enumerate(g.contacts):
        # both contacts push into the box along their normals, ±x
        start = sum(x.n_components for x in g.contacts[:k])
        p[start : start + 3] = c.normal
    return p / np.linalg.norm(p)


def test_point_contacts_on_the_vice_are_prehensile_not_force_closure(vice: ph.Hand) -> None:
    g, _ = vice_grasp(vice, friction=0.5, patches="point")
    # Two point contacts on one line: the rotation about the line is free, rank G = 5, and
    # the only internal force is the squeeze along it (dim N(G) = 6 - 5 = 1).
    assert g.rank_G == 5 and g.h0 == 1
    # The one DoF drives it: through the fixed jaw's compliance the squeeze is controllable.
    assert g.h == 1
    assert abs(float(g.E[:, 0] @ squeeze(g))) == pytest.approx(1.0, abs=1e-9)
    fc = ph.force_closure(g)
    assert fc.is_prehensile and not fc.is_force_closure
    assert fc.check()


def test_soft_fingers_on_the_vice_are_force_closure(vice: ph.Hand) -> None:
    g, result = vice_grasp(
        vice, model="soft_finger", friction=0.5, torsional_friction=0.005, patches="point"
    )
    assert all(c.model == "soft_finger" for c in g.contacts)
    assert all(c.torsional_friction == 0.005 for c in result.contacts.contacts)
    # Torsion about the line now resists the rotation about it: rank G = 6; N(G) holds the
    # squeeze and the opposed torsion pair (8 - 6 = 2), of which the jaw drives the squeeze.
    assert g.rank_G == 6 and g.h0 == 2 and g.h == 1
    assert abs(float(g.E[:, 0] @ squeeze(g))) == pytest.approx(1.0, abs=1e-9)
    # The squeeze is strictly inside every cone (no tangential force, no torsion) and G has
    # full rank: force closure.
    fc = ph.force_closure(g)
    assert fc.is_force_closure and fc.check()


# ---------------------------------------------------------------- one set of options


OPTION_SETS = [
    {},
    {"friction": 0.9},
    {"model": "frictionless"},
    {"model": "soft_finger", "friction": 0.4, "torsional_friction": 0.01},
    {"tolerance": 1e-3},
    {"all_links": True},
    {"links": ["moving_jaw", "palm"]},
    {"check_limits": False},
    {"patches": "point"},
    {"patches": "soft_finger", "friction": 0.4},
    {"patch_tolerance": 1e-3},
]


@pytest.mark.parametrize("options", OPTION_SETS, ids=lambda o: ",".join(o) or "defaults")
def test_close_reports_what_find_contacts_finds_with_the_same_options(
    vice: ph.Hand, options: dict
) -> None:
    box = box_between(FIXED_FACE, 0.0, PALM_TOP, 0.03)
    result = vice.close([0.0], box, direction=[1.0], **options)
    found = vice.find_contacts(result.q, box, **options)
    as_object = vice.close([0.0], box, direction=[1.0], options=ph.ContactOptions(**options))
    assert as_object.q[0] == result.q[0]
    for report in (found, as_object.contacts):
        assert [d.geometry for d in report] == [d.geometry for d in result.contacts]
        for a, b in zip(report, result.contacts, strict=True):
            assert np.array_equal(a.point, b.point) and np.array_equal(a.normal, b.normal)
            assert (a.contact.model, a.contact.friction, a.contact.torsional_friction) == (
                b.contact.model,
                b.contact.friction,
                b.contact.torsional_friction,
            )
    for name, value in options.items():
        expected = tuple(value) if isinstance(value, list) else value
        assert getattr(result.options, name) == expected
    assert result.tolerance == options.get("tolerance", TOL)


def test_the_options_are_defined_once() -> None:
    """Neither function repeats a contact option as a parameter of its own."""
    for function in (ph.find_contacts, ph.close_hand):
        parameters = inspect.signature(function).parameters
        assert not set(option_names()) & set(parameters), function.__name__
        assert parameters["options"].default is None
    fields = set(inspect.signature(ph.ContactOptions).parameters)
    assert (
        fields
        == set(option_names())
        == {
            "tolerance",
            "friction",
            "model",
            "torsional_friction",
            "links",
            "all_links",
            "check_limits",
            "patches",
            "patch_tolerance",
        }
    )


def test_keywords_override_an_options_object(vice: ph.Hand) -> None:
    box = box_between(FIXED_FACE, 0.0, 0.01, 0.04)
    base = ph.ContactOptions(friction=0.3, model="frictionless")
    result = ph.close_hand(vice, [0.0], box, [1.0], base, model="point_with_friction")
    assert {(c.model, c.friction) for c in result.contacts.contacts} == {
        ("point_with_friction", 0.3)
    }
    assert base.model == "frictionless"  # the object itself is left alone (frozen)


@pytest.mark.parametrize(
    "options, error, culprit",
    [
        ({"frction": 0.5}, InvalidInputError, "frction"),
        ({"friction": -1.0}, ContactError, "friction"),
        ({"model": "sticky"}, ContactError, "sticky"),
        ({"model": "soft_finger"}, ContactError, "torsional_friction"),
        ({"links": "palm"}, InvalidInputError, "links"),
        ({"links": [3]}, InvalidInputError, "links"),
        ({"check_limits": "no"}, InvalidInputError, "check_limits"),
        ({"all_links": 1}, InvalidInputError, "all_links"),
        ({"tolerance": 0.0}, InvalidInputError, "tolerance"),
        ({"tolerance": True}, InvalidInputError, "tolerance"),
        ({"options": 1e-4}, InvalidInputError, "ContactOptions"),
        ({"max_iterations": True}, InvalidInputError, "max_iterations"),
        ({"patches": "corners"}, InvalidInputError, "patches"),
        ({"patches": None}, InvalidInputError, "patches"),
        ({"patch_tolerance": -1e-3}, InvalidInputError, "patch_tolerance"),
        ({"patch_tolerance": "1mm"}, InvalidInputError, "patch_tolerance"),
        ({"slide_object": "yes"}, InvalidInputError, "slide_object"),
    ],
)
def test_bad_options_are_refused_before_anything_closes(
    vice: ph.Hand, options: dict, error: type, culprit: str
) -> None:
    far = ph.Sphere(0.01, position=[0.0, 1.0, 0.0])  # nothing would ever touch it
    with pytest.raises(error, match=culprit):
        vice.close([0.0], far, direction=[1.0], **options)
    if "max_iterations" not in options and "slide_object" not in options:
        with pytest.raises(error, match=culprit):
            vice.find_contacts([0.0], far, **options)


def test_unknown_link_in_the_options(vice: ph.Hand) -> None:
    with pytest.raises(ph.NameNotFoundError, match="thumb"):
        vice.close([0.0], ph.Sphere(0.01, position=[0, 1, 0]), direction=[1.0], links=["thumb"])


# ---------------------------------------------------------------- check_limits


def test_closing_from_outside_the_limits(vice: ph.Hand) -> None:
    box = box_between(-0.03, 0.01, 0.005, 0.035)
    q_open = [Q_RANGE[0] - 0.01]  # the jaw opened past its lower limit
    with pytest.raises(ConfigurationError, match="jaw_joint"):
        vice.close(q_open, box, direction=[1.0])
    result = vice.close(q_open, box, direction=[1.0], check_limits=False)
    lo, hi = expected_stop(0.01)
    assert lo <= result.q[0] <= hi + COAL_EPS and result.stopped_by == {"jaw_joint": "contact"}
    assert result.q_open[0] == q_open[0]


def test_a_dof_past_its_limit_ahead_stops_where_it_is(vice: ph.Hand) -> None:
    far = box_between(-0.02, 0.02, 0.07, 0.09)  # above both jaws: never touched
    q_open = Q_RANGE[1] + 0.005  # past the upper limit
    result = vice.close([q_open], far, direction=[1.0], check_limits=False)
    # Closing further: the DoF stops at once, and is not pulled back into its range.
    assert result.stopped_by == {"jaw_joint": "limit"} and result.q[0] == q_open
    # Opening: it moves back through its range, to the lower limit.
    back = vice.close([q_open], far, direction=[-1.0], check_limits=False)
    assert back.stopped_by == {"jaw_joint": "limit"} and back.q[0] == Q_RANGE[0]


# ---------------------------------------------------------------- coupled jaws, object free

#: robots/parallel_jaw.urdf: each jaw's inner face at x = ∓(JAW_OPEN - q) (a mimic joint).
JAW_OPEN = 0.1


@pytest.mark.parametrize("offset", [0.005, -0.005])
def test_coupled_jaws_centre_a_box_placed_off_their_midline(offset: float) -> None:
    """The parallel jaw on a 6 cm box centred at x = offset.

    Fixed (the default): the nearer jaw touches at q = JAW_OPEN - 0.03 - |offset| (within
    TOL) and stops the one DoF; the other jaw is 2 |offset| away. Free to slide: both jaws
    end within [0, TOL] of the box's faces, x_b - 0.03 - (-(JAW_OPEN - q)) and
    (JAW_OPEN - q) - (x_b + 0.03), so their difference bounds the box's centre,
    |x_b| ≤ TOL / 2, and q ∈ [JAW_OPEN - 0.03 - TOL, JAW_OPEN - 0.03]: the box slid by
    -offset along x (the jaws' normals), to TOL / 2.
    """
    hand = ph.load_hand("parallel_jaw")
    box = ph.Box([0.06, 0.04, 0.04], position=[offset, 0.0, 0.0])
    near = "right_jaw" if offset > 0 else "left_jaw"
    fixed = hand.close([0.0], box)
    assert fixed.touched == (near,)
    q_touch = JAW_OPEN - 0.03 - abs(offset)
    assert q_touch - TOL <= fixed.q[0] <= q_touch + COAL_EPS
    assert np.array_equal(fixed.object_shift, np.zeros(3)) and fixed.obj is box
    assert "slid" not in fixed.summary()

    free = hand.close([0.0], box, slide_object=True)
    assert free.all_touched and free.stopped_by == {"left_jaw_joint": "contact"}
    assert abs(free.object_shift[0] + offset) <= TOL / 2 + COAL_EPS
    assert np.array_equal(free.object_shift[1:], [0.0, 0.0])
    assert JAW_OPEN - 0.03 - TOL - COAL_EPS <= free.q[0] <= JAW_OPEN - 0.03 + COAL_EPS
    assert np.allclose(free.obj.position, box.position + free.object_shift, atol=0.0)
    assert box.position[0] == offset  # the caller's object is left where it was
    # The contacts are those at the box's new place: two full faces, 4 cm x 4 cm.
    for patch in free.contacts.patches:
        assert len(patch) == 4 and patch.area == pytest.approx(0.04 * 0.04, rel=1e-9)
        assert patch.centroid[0] == pytest.approx(
            free.obj.position[0] - 0.03 * patch.normal[0], abs=COAL_EPS
        )
    assert f"the object slid {abs(free.object_shift[0]):.4g} m" in free.summary()


def test_talos_pads_all_touch_a_box_off_the_midline_when_it_may_slide() -> None:
    """TALOS's two-pad finger against its one-pad finger, one motor: a box 5 mm towards the
    two pads is touched by them alone; free to slide, it is pushed 5 mm back (the pads sit
    symmetrically about y = 0 at this closing: tests/test_patches.py) and all three touch."""
    hand = ph.load_hand("talos_left_gripper")
    q_open = np.array([-0.2])
    pads = hand.fingertips
    box = ph.Box([0.1, 0.04, 0.02], position=[0.0, 0.005, -0.1453])
    fixed = hand.close(q_open, box)
    assert set(fixed.contacts.links) == set(pads[:2])
    free = hand.close(q_open, box, slide_object=True)
    assert set(free.contacts.links) == set(pads) and free.all_touched
    y, z = free.object_shift[1:]
    assert abs(y + 0.005) <= TOL and abs(z) <= 0.02 * abs(y)  # along the pads' normals
    assert len(free.contacts.patches) == 3


def test_sliding_leaves_hands_without_coupled_jaws_alone(vice: ph.Hand) -> None:
    """The vice's one DoF moves one jaw (the other is fixed): nothing to centre."""
    box = box_between(-0.03, 0.01, 0.005, 0.035)
    fixed = vice.close([0.0], box, direction=[1.0])
    free = vice.close([0.0], box, direction=[1.0], slide_object=True)
    assert free.q[0] == fixed.q[0] and np.array_equal(free.object_shift, np.zeros(3))
    assert free.touched == ("moving_jaw",)
