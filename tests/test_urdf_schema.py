"""The URDF schema checks (hands/urdf_schema.py) against yourdfpy and Pinocchio as oracles.

- Real URDFs (the star gripper, the Allegro hand, the Panda from example-robot-data) lose one
  attribute or one element at a time, every kind the tree holds: whenever yourdfpy's parser
  and validation refuse the result, so does prehensile's check, with a one-line URDFError
  naming the file, the line of the element that lost it and what it lost.
- Every URDF of example-robot-data's ``robots/`` prehensile reads, yourdfpy reads and
  validates too.
- What yourdfpy lets through but urdfdom (Pinocchio's parser) drops or refuses is refused:
  Pinocchio's own model of each case shows what it loses.
- Loading a hand imports neither yourdfpy nor trimesh.
"""

from __future__ import annotations

import ast
import copy
import io
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pinocchio as pin
import pytest
import yourdfpy
from lxml import etree

import prehensile as ph
from prehensile.errors import PrehensileError, URDFError
from prehensile.hands.catalogue import HANDS, example_robot_data_dir, spec_urdf_path
from prehensile.hands.urdf import check_urdf, read_urdf

ROBOTS = example_robot_data_dir() / "example-robot-data" / "robots"  # type: ignore[operator]
CORPUS = sorted(ROBOTS.rglob("*.urdf"))
#: The hands whose URDFs lose one attribute or element at a time.
MUTATED = ("star_gripper", "allegro_right", "panda_hand")
#: Pinocchio's colour of a visual without a material (RGBA).
PINOCCHIO_DEFAULT_COLOR = (0.9, 0.9, 0.9, 1.0)


def _parse(path: Path) -> Any:
    return etree.parse(str(path), etree.XMLParser(remove_comments=True)).getroot()


def yourdfpy_refuses(path: Path, root: Any) -> bool:
    """Whether yourdfpy's parser or its validation refuses the tree (mesh folder: the file's)."""
    text = io.BytesIO(etree.tostring(root, xml_declaration=True, encoding="utf-8"))
    try:
        urdf = yourdfpy.URDF.load(
            text, build_scene_graph=False, load_meshes=False, mesh_dir=str(path.parent)
        )
    except Exception:  # its parser raises bare KeyError, TypeError, ValueError, ...
        return True
    return not urdf.validate(validation_fn=lambda errors: not errors)


def _signature(el: Any) -> tuple[str, ...]:
    """The tags from ``<robot>`` down to ``el``, a joint's with its type."""
    tags = []
    node = el
    while node is not None:
        tag = node.tag if isinstance(node.tag, str) else "?"
        tags.append(f"{tag}:{node.get('type')}" if tag == "joint" else tag)
        node = node.getparent()
    return tuple(reversed(tags))


def mutations(root: Any) -> Iterator[tuple[str, int, str]]:
    """Every removal of one attribute or one element, one of each kind.

    A kind is the attribute (or element) and the tags down to it, joints told apart by type:
    the Allegro hand's 16 joints give one ``<limit lower>`` removal per joint type, not 16.
    Yields (``"attribute"`` or ``"element"``, the element's index in document order, the
    attribute or tag).
    """
    seen = set()
    for index, el in enumerate(root.iter()):
        signature = _signature(el)
        for attribute in el.attrib:
            if (key := (*signature, "@" + attribute)) not in seen:
                seen.add(key)
                yield "attribute", index, attribute
        if index and signature not in seen:
            seen.add(signature)
            yield "element", index, el.tag


def mutant(root: Any, kind: str, index: int, what: str) -> tuple[Any, int]:
    """The tree with the attribute or element removed, and the line of the element losing it."""
    tree = copy.deepcopy(root)  # keeps every element's source line
    el = list(tree.iter())[index]
    if kind == "attribute":
        del el.attrib[what]
        return tree, el.sourceline
    parent = el.getparent()
    parent.remove(el)
    return tree, parent.sourceline


def _prehensile_refusal(path: Path, root: Any) -> PrehensileError | None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ph.PrehensileWarning)  # a dropped mimic's
            check_urdf(path, root)
    except PrehensileError as exc:  # anything else (a crash) fails the test
        return exc
    return None


@pytest.mark.parametrize("name", MUTATED)
def test_what_yourdfpy_refuses_prehensile_refuses_naming_the_element(name) -> None:
    path = spec_urdf_path(HANDS[name])
    root = _parse(path)
    assert not yourdfpy_refuses(path, root) and _prehensile_refusal(path, root) is None
    refused = 0
    for kind, index, what in mutations(root):
        tree, line = mutant(root, kind, index, what)
        ours = _prehensile_refusal(path, tree)
        if not yourdfpy_refuses(path, tree):
            continue
        refused += 1
        case = f"{kind} {what} removed at line {line}: {ours}"
        assert isinstance(ours, URDFError), case
        assert ours.path == str(path), case
        message = ours.problem
        assert "\n" not in message and f"(line {line})" in message, case
        assert (what if kind == "attribute" else f"<{what}") in message, case
    assert refused >= 10  # names, joint types and ends, limits, geometry: each kind once


@pytest.mark.parametrize("path", CORPUS, ids=[str(p.relative_to(ROBOTS)) for p in CORPUS])
def test_every_robot_prehensile_reads_yourdfpy_reads(path) -> None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ph.PrehensileWarning)
            read_urdf(path)
    except URDFError as exc:  # MeshError, or a crash, fails the test
        assert "\n" not in exc.problem and exc.path == str(path)
        return
    assert not yourdfpy_refuses(path, _parse(path))


def test_the_corpus_is_mostly_read() -> None:
    """The corpus above is not empty, and holds the catalogue's robots among those read."""
    assert len(CORPUS) >= 60
    for name in ("allegro_right", "panda_hand", "talos_left_gripper", "g1_dex3_left"):
        read_urdf(spec_urdf_path(HANDS[name]))


def test_loading_a_hand_imports_neither_yourdfpy_nor_trimesh() -> None:
    code = (
        "import sys, prehensile as ph; ph.load_hand('star_gripper'); ph.load_hand('allegro_right')"
        "; print(sorted({m.split('.')[0] for m in sys.modules}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(ast.literal_eval(out.stdout))
    assert "pinocchio" in loaded  # the hands were loaded
    assert not loaded & {"yourdfpy", "trimesh", "networkx"}, loaded


# ------------------------------------------------------- what urdfdom drops, Pinocchio shows

#: A two-link hand with every element the cases below take one piece from.
BASE = """<robot name="pad_hand">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base">
    <inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="grey"/></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <visual><geometry><sphere radius="0.01"/></geometry><material name="red"><color rgba="1 0 0 1"/></material></visual>
    <collision name="pad"><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="tip"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="1" velocity="1"/>
    <dynamics damping="0.1"/>
    <safety_controller soft_lower_limit="-0.09" soft_upper_limit="0.09" k_position="10" k_velocity="1"/>
  </joint>
</robot>
"""  # noqa: E501


def pinocchio_view(text: str) -> dict[str, Any] | None:
    """What Pinocchio builds: None if it refuses, else the masses, visuals and collisions."""
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError):
        return None
    visual = pin.buildGeomFromUrdfString(model, text, pin.VISUAL)
    collision = pin.buildGeomFromUrdfString(model, text, pin.COLLISION)
    return {
        "tip mass": model.inertias[1].mass,
        "visual": {
            model.frames[g.parentFrame].name: tuple(g.meshColor) for g in visual.geometryObjects
        },
        "collision": [
            (model.frames[g.parentFrame].name, type(g.geometry).__name__)
            for g in collision.geometryObjects
        ],
    }


def _tip_link_dropped(v: dict[str, Any] | None) -> bool:
    """urdfdom drops a link whose inertial it cannot read: its visual and collision go too."""
    return v is not None and "tip" not in v["visual"] and not _tip_collisions(v)


def _tip_collisions(v: dict[str, Any] | None) -> list[str]:
    return [] if v is None else [kind for link, kind in v["collision"] if link == "tip"]


#: The tip's collision shape, and its inertia.
CYLINDER = '<cylinder radius="0.01" length="0.02"/>'
TIP_INERTIA = '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>'
TIP = r'link "tip" '


def _refused(v: dict[str, Any] | None) -> bool:
    return v is None


#: (what is taken, text replaced, its replacement, the message: element, line and what it
#: lacks; what Pinocchio makes of it: True when it drops or refuses what the file says).
DROPPED = [
    ("inertial without mass", '<mass value="0.2"/>', "",
     TIP + r"<inertial> \(line 9\) has no <mass>", _tip_link_dropped),
    ("mass without value", '<mass value="0.2"/>', "<mass/>",
     TIP + r"<inertial><mass> \(line 9\) has no value=", _tip_link_dropped),
    ("inertial without inertia", TIP_INERTIA, "",
     TIP + r"<inertial> \(line 9\) has no <inertia>", _tip_link_dropped),
    ("inertia without ixy", 'ixx="1e-4" ixy="0"', 'ixx="1e-4"',
     TIP + r"<inertial><inertia> \(line 9\) has no ixy=", _tip_link_dropped),
    ("visual material without name", '<material name="red">', "<material>",
     TIP + r"<visual><material> \(line 10\) has no name=",
     lambda v: v is not None and "tip" not in v["visual"]),
    ("material without name", '<material name="grey"><color', "<material><color",
     r"a <material> \(line 2\) has no name=",
     lambda v: v is not None and v["visual"]["base"] == PINOCCHIO_DEFAULT_COLOR),
    ("color without rgba", '<color rgba="0.5 0.5 0.5 1"/>', "<color/>",
     r'material "grey" <color> \(line 2\) has no rgba=',
     lambda v: v is not None and v["visual"]["base"] == (0.0, 0.0, 0.0, 1.0)),
    ("a capsule", CYLINDER, CYLINDER.replace("cylinder", "capsule"),
     TIP + r"<collision><geometry><capsule> \(line 11\): Pinocchio.* <collision_checking>",
     lambda v: not _tip_collisions(v)),
    ("an unknown shape", CYLINDER, '<cone radius="0.01"/>',
     TIP + r"<collision><geometry> \(line 11\) holds <cone>, which is not one of <box>",
     lambda v: not _tip_collisions(v)),
    ("two shapes", CYLINDER, CYLINDER + '<sphere radius="0.01"/>',
     TIP + r"<collision><geometry> \(line 11\) must hold exactly one .*<cylinder>, <sphere>",
     lambda v: _tip_collisions(v) == ["Cylinder"]),
    ("two geometries", CYLINDER + "</geometry>",
     CYLINDER + '</geometry><geometry><sphere radius="0.01"/></geometry>',
     TIP + r"<collision> \(line 11\) has 2 <geometry> elements; it takes one",
     lambda v: _tip_collisions(v) == ["Cylinder"]),
    ("dynamics without damping or friction", '<dynamics damping="0.1"/>', "<dynamics/>",
     r'joint "slide" <dynamics> \(line 17\) has neither damping=".*" nor friction=', _refused),
    ("safety controller without k_velocity", 'k_position="10" k_velocity="1"',
     'k_position="10"', r'joint "slide" <safety_controller> \(line 18\) has no k_velocity=',
     _refused),
]  # fmt: skip


def test_the_base_hand_loads_whole() -> None:
    v = pinocchio_view(BASE)
    assert v is not None and v["tip mass"] == pytest.approx(0.2)
    assert v["visual"] == {"base": (0.5, 0.5, 0.5, 1.0), "tip": (1.0, 0.0, 0.0, 1.0)}
    assert v["collision"] == [("base", "Box"), ("tip", "Cylinder")]
    assert _prehensile_refusal(Path("pad_hand.urdf"), etree.fromstring(BASE)) is None


@pytest.mark.parametrize(
    ("case", "old", "new", "message", "dropped"), DROPPED, ids=[c[0] for c in DROPPED]
)
def test_what_pinocchio_drops_is_refused(tmp_path, case, old, new, message, dropped) -> None:
    assert BASE.count(old) == 1
    text = BASE.replace(old, new)
    assert dropped(pinocchio_view(text)), f"Pinocchio reads {case} whole"
    path = tmp_path / "pad_hand.urdf"
    path.write_text(text)
    with pytest.raises(URDFError, match=message) as info:
        ph.load_hand(path)
    assert info.value.path == str(path) and "\n" not in str(info.value)


#: (text replaced, its replacement, the message): refusals yourdfpy shares.
SHARED = [
    ('<robot name="pad_hand">', "<robot>", r"<robot> \(line 1\) has no name"),
    ('<robot name="pad_hand">', '<robot name="">', r"<robot> \(line 1\) has no name"),
    ('<joint name="slide" type="prismatic">', '<joint name="slide">',
     r'joint "slide" \(line 13\) has no type='),
    ('<child link="tip"/>', '<child link=""/>', r'joint "slide" <child> \(line 14\) has no link='),
    ('<child link="tip"/>', "", r'joint "slide" \(line 13\) has no <child link='),
    ('lower="-0.1" ', "",
     r'joint "slide" <limit> \(line 16\) has no lower=".*" \(a prismatic joint needs both'),
    ('effort="1" ', "", r'joint "slide" <limit> \(line 16\) has no effort='),
    ('<sphere radius="0.01"/>', "",
     TIP + r"<visual><geometry> \(line 10\) must hold exactly one of .*found none"),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "message"), SHARED)
def test_refusals_name_the_element_its_line_and_what_it_lacks(tmp_path, old, new, message) -> None:
    """Refusals yourdfpy shares, on the hand above: the line is the element's in the file."""
    text = BASE.replace(old, new)
    assert yourdfpy_refuses(tmp_path, etree.fromstring(text))
    path = tmp_path / "pad_hand.urdf"
    path.write_text(text)
    with pytest.raises(URDFError, match=message):
        ph.load_hand(path)


def test_a_material_named_empty_is_read_as_urdfdom_reads_it(tmp_path) -> None:
    """Files exported from CAD tools write ``<material name="">``: urdfdom keeps the colour."""
    text = BASE.replace('<material name="red">', '<material name="">')
    v = pinocchio_view(text)
    assert v is not None and v["visual"]["tip"] == (1.0, 0.0, 0.0, 1.0)
    path = tmp_path / "pad_hand.urdf"
    path.write_text(text)
    assert ph.load_hand(path).visual_model.ngeoms == 2
