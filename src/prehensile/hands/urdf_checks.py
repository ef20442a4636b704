"""Checks of a URDF's values: numbers, joint axes, mesh files.

They run before Pinocchio parses the file (whose messages are lines of parser output on
stderr), after :func:`prehensile.hands.urdf_schema.check_schema` has found every element and
attribute a URDF must have.

- :func:`check_numbers`: every numeric attribute URDF defines (``<origin xyz rpy>``,
  ``<axis xyz>``, ``<limit lower upper effort velocity>``, ``<mass value>``, ``<box size>``,
  ...) holds the right count of finite numbers (``1e400``, ``nan`` and ``inf`` are refused).
- :func:`check_axis`: a movable joint's axis is not zero (a jaw that cannot move).
- :func:`check_mesh_file`: a mesh file looks like a mesh of the format its suffix names
  (binary or ASCII STL, Wavefront OBJ, COLLADA, PLY), read from its first bytes (an OBJ is
  scanned for a vertex); other formats are left to the mesh loader.

Each problem raises :class:`~prehensile.errors.URDFError` naming the URDF, the element (with its
line) and the attribute, or :class:`~prehensile.errors.MeshError` naming the mesh file.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from lxml import etree

from ..errors import MeshError, URDFError

#: A movable joint's axis shorter than this is refused as zero (Pinocchio normalises it).
AXIS_MIN_NORM = 1e-12
#: Numeric attributes of URDF elements and how many numbers each holds.
NUMBERS: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "mimic": {"multiplier": 1, "offset": 1},
    "dynamics": {"damping": 1, "friction": 1},
    "safety_controller": {
        "soft_lower_limit": 1,
        "soft_upper_limit": 1,
        "k_position": 1,
        "k_velocity": 1,
    },
    "calibration": {"rising": 1, "falling": 1},
    "mass": {"value": 1},
    "inertia": {name: 1 for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "box": {"size": 3},
    "cylinder": {"radius": 1, "length": 1},
    "capsule": {"radius": 1, "length": 1},
    "sphere": {"radius": 1},
    "mesh": {"scale": 3},
    "color": {"rgba": 4},
}
#: The elements of ``<robot>`` whose descendants are checked.
_CHECKED = ("link", "joint", "material")
_VALUE_SHOWN = 60


def check_numbers(path: Path, root: Any) -> None:
    """Refuse a numeric attribute that is not the right count of finite numbers.

    Args:
        path: The URDF file, for messages.
        root: The lxml element of ``<robot>``.

    Raises:
        URDFError: naming the file, the link or joint, the element, its line and the attribute.
    """
    for top in root:
        if top.tag not in _CHECKED:
            continue
        for el in top.iter():
            attributes = NUMBERS.get(el.tag) if isinstance(el.tag, str) else None
            if not attributes:
                continue
            for attribute, count in attributes.items():
                text = el.get(attribute)
                if text is not None:
                    numbers(path, text, count, f"{_where(top, el)} {attribute}", el)


def numbers(path: Path, text: str, count: int, what: str, el: Any = None) -> list[float]:
    """The ``count`` finite numbers of an attribute's text.

    Args:
        path: The URDF file, for messages.
        text: The attribute's value (numbers separated by white space).
        count: How many numbers it must hold.
        what: The element and attribute, for messages (``joint "j" <axis> xyz``).
        el: The element, whose line the message gives.

    Raises:
        URDFError: for a count other than ``count``, a word that is not a number, or a
            number that is not finite (``nan``, ``inf``, or one too large for a float).
    """
    words = text.split()
    line = _line(el)
    shown = _shown(text)
    if len(words) != count:
        need = "a number" if count == 1 else f"{count} numbers"
        raise URDFError(path, f'{what} = "{shown}"{line}: expected {need}, got {len(words)}')
    values = []
    for word in words:
        try:
            value = float(word)
        except ValueError:
            raise URDFError(
                path, f'{what} = "{shown}"{line}: "{_shown(word)}" is not a number'
            ) from None
        if not math.isfinite(value):
            raise URDFError(
                path, f'{what} = "{shown}"{line}: {_shown(word)} is not a finite number'
            )
        values.append(value)
    return values


def check_axis(path: Path, joint: Any, name: str) -> None:
    """Refuse a movable joint whose axis (``1 0 0`` if absent) is zero.

    Raises:
        URDFError: naming the file, the joint and its line.
    """
    axis = joint.find("axis")
    text = "1 0 0" if axis is None else axis.get("xyz", "1 0 0")
    xyz = numbers(path, text, 3, f'joint "{name}" <axis> xyz', axis)
    if math.hypot(*xyz) < AXIS_MIN_NORM:
        raise URDFError(
            path,
            f'joint "{name}" <axis xyz="{_shown(text)}">{_line(axis)}: the axis is zero; '
            "the joint cannot move",
        )


def check_mesh_file(mesh: Path, used_by: str) -> None:
    """Refuse a mesh file that is not a mesh of the format its suffix names.

    Args:
        mesh: The mesh file (it exists).
        used_by: Where the URDF names it, for the message (``link "tip" visual mesh of
            hand.urdf, line 4``).

    Raises:
        MeshError: naming the mesh file, what is wrong with it, and ``used_by``.
    """
    suffix = mesh.suffix.lower()
    try:
        size = mesh.stat().st_size
        if size == 0:
            problem: str | None = "an empty file"
        elif suffix == ".stl":
            problem = _stl_problem(mesh, size)
        elif suffix == ".obj":
            found = re.search(rb"(?m)^[ \t]*v[ \t]", mesh.read_bytes())
            problem = None if found else "no vertex line (v x y z): not a Wavefront OBJ mesh"
        elif suffix == ".dae":
            problem = _collada_problem(mesh)
        elif suffix == ".ply":
            with mesh.open("rb") as f:
                problem = None if f.read(4) in (b"ply\n", b"ply\r") else "not a PLY mesh"
        else:
            problem = None
    except OSError as exc:
        problem = f"cannot be read ({exc.strerror or exc})"
    if problem is not None:
        raise MeshError(mesh, f"{problem} ({used_by})")


def _stl_problem(mesh: Path, size: int) -> str | None:
    with mesh.open("rb") as f:
        head = f.read(4096)
    triangles = int.from_bytes(head[80:84], "little") if size >= 84 else 0
    if 0 < triangles and 84 + 50 * triangles <= size:
        return None
    if head.lstrip().startswith(b"solid") and b"facet" in head:
        return None
    return "neither a binary STL (84 + 50 n bytes) nor an ASCII one (solid ... facet)"


def _collada_problem(mesh: Path) -> str | None:
    try:
        with mesh.open("rb") as f:  # closed here: iterparse leaves a file it opened open
            for _, el in etree.iterparse(f, events=("start",), resolve_entities=False):
                tag = etree.QName(el).localname
                return None if tag == "COLLADA" else f"the root element is <{tag}>, not <COLLADA>"
    except etree.XMLSyntaxError as exc:
        return f"not a COLLADA mesh: not well-formed XML ({_shown(str(exc.msg))})"
    return "not a COLLADA mesh"


def _where(top: Any, el: Any) -> str:
    """``link "tip" <visual><origin>``: the link or joint, and the tags down to ``el``."""
    tags = []
    node = el
    while node is not None and node is not top:
        tags.append(f"<{node.tag}>")
        node = node.getparent()
    return f'{top.tag} "{top.get("name", "?")}" ' + "".join(reversed(tags))


def _line(el: Any) -> str:
    line = getattr(el, "sourceline", None)
    return f" (line {line})" if line else ""


def _shown(text: str) -> str:
    return text if len(text) <= _VALUE_SHOWN else text[:_VALUE_SHOWN] + "..."
