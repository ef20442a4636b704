"""The elements and attributes a URDF must have, checked on the XML tree alone.

What URDF readers refuse, or silently drop, when it is missing: yourdfpy raises a ``KeyError``
or lists a validation error, and urdfdom (the parser Pinocchio uses) prints a line and drops
the ``<visual>``, ``<collision>`` or ``<inertial>`` it cannot read (a link without its
geometry, or without its mass) or refuses the whole file. Checked here, each refused with a
:class:`~prehensile.errors.URDFError` naming the file, the element with its line and the
attribute (or child element) it lacks:

- ``<robot name>``; ``<link name>``; ``<joint name type>`` with ``type`` one of
  :data:`JOINT_TYPES`, ``<parent link>`` and ``<child link>``;
- ``<limit>`` on a revolute or prismatic joint, with ``lower`` and ``upper``; ``effort`` and
  ``velocity`` on every ``<limit>``; ``<mimic joint>``; ``<dynamics>`` with ``damping`` or
  ``friction``; ``<safety_controller k_velocity>``;
- a ``<geometry>`` in every ``<visual>`` and ``<collision>``, holding exactly one of
  :data:`SHAPES` with its sizes (``<box size>``, ``<cylinder radius length>``, ``<sphere
  radius>``, ``<mesh filename>``). A ``<capsule>`` is refused: Pinocchio's reader drops it; a
  capsule is a ``<cylinder>`` named in the link's ``<collision_checking><capsule name>``;
- ``<material name>`` (at the top level and in a ``<visual>``) and ``<color rgba>``;
- ``<inertial>`` with ``<mass value>`` and ``<inertia>`` of its six moments
  ``ixx ixy ixz iyy iyz izz``.

An attribute that is empty (or white space) is missing, but for a material's name (urdfdom
reads ``name=""``, which files exported from CAD tools write). What the values must be (finite
numbers, their counts) is :func:`prehensile.hands.urdf_checks.check_numbers`'s; that the
links and joints named exist and form a tree, :mod:`prehensile.hands.urdf`'s.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import URDFError

#: The joint types of the URDF format.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: The ``<geometry>`` shapes of the URDF format and the attributes each must have.
SHAPES: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("filename",),
}
#: The six moments of an ``<inertia>``.
INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_schema(path: Path, root: Any) -> None:
    """Refuse a URDF missing an element or attribute its readers need.

    Args:
        path: The URDF file, for messages.
        root: The lxml element of ``<robot>`` (comments removed).

    Raises:
        URDFError: naming the file, the element (its link or joint, the tags down to it and
            its line) and what it lacks.
    """
    if _missing(root, "name"):
        raise URDFError(path, f"<robot>{_line(root)} has no name")
    for el in root.iterfind("link"):
        _check_link(path, el)
    for el in root.iterfind("joint"):
        _check_joint(path, el)
    for el in root.iterfind("material"):
        _check_material(path, el, el)


def _check_link(path: Path, link: Any) -> None:
    if _missing(link, "name"):
        raise URDFError(path, f"a <link>{_line(link)} has no name")
    for kind in ("visual", "collision"):
        for item in link.iterfind(kind):
            _check_geometry(path, link, item)
            if kind == "visual":
                for material in item.iterfind("material"):
                    _check_material(path, link, material)
    for inertial in link.iterfind("inertial"):
        mass = _child(path, link, inertial, "mass")
        _require(path, link, mass, "value")
        inertia = _child(path, link, inertial, "inertia")
        for moment in INERTIA:
            _require(path, link, inertia, moment)


def _check_geometry(path: Path, link: Any, item: Any) -> None:
    geometry = _child(path, link, item, "geometry")
    shapes = list(geometry)
    if len(shapes) != 1:
        found = ", ".join(_tag(s) for s in shapes) or "none"
        raise URDFError(
            path,
            f"{_where(link, geometry)}{_line(geometry)} must hold exactly one of "
            f"{_tags(SHAPES)}; found {found}",
        )
    shape = shapes[0]
    tag = _tag(shape)
    if shape.tag == "capsule":
        raise URDFError(
            path,
            f"{_where(link, shape)}{_line(shape)}: Pinocchio's URDF reader drops a <capsule>; "
            "write a <cylinder> and name its <collision> in the link's <collision_checking>"
            '<capsule name="..."/>',
        )
    if shape.tag not in SHAPES:
        raise URDFError(
            path,
            f"{_where(link, geometry)}{_line(geometry)} holds {tag}, which is not one of "
            f"{_tags(SHAPES)}",
        )
    for attribute in SHAPES[shape.tag]:
        _require(path, link, shape, attribute)


def _check_material(path: Path, top: Any, material: Any) -> None:
    # urdfdom takes name="" (files exported from CAD tools write it) but not a missing name.
    if material.get("name") is None:
        raise URDFError(path, f'{_where(top, material)}{_line(material)} has no name="..."')
    for color in material.iterfind("color"):
        _require(path, top, color, "rgba")


def _check_joint(path: Path, joint: Any) -> None:
    if _missing(joint, "name"):
        raise URDFError(path, f"a <joint>{_line(joint)} has no name")
    name = joint.get("name")
    kind = joint.get("type")
    if _missing(joint, "type"):
        raise URDFError(path, f'joint "{name}"{_line(joint)} has no type="..."')
    if kind not in JOINT_TYPES:
        raise URDFError(
            path, f'joint "{name}"{_line(joint)}: type "{kind}" is not one of {list(JOINT_TYPES)}'
        )
    for end in ("parent", "child"):
        sub = joint.find(end)
        if sub is None:
            raise URDFError(path, f'joint "{name}"{_line(joint)} has no <{end} link="...">')
        _require(path, joint, sub, "link")
    limit = joint.find("limit")
    if kind in ("revolute", "prismatic"):
        if limit is None:
            raise URDFError(path, f'joint "{name}"{_line(joint)} ({kind}) has no <limit>')
        for bound in ("lower", "upper"):
            if _missing(limit, bound):
                endless = "; a joint that turns without end is continuous" * (kind == "revolute")
                raise URDFError(
                    path,
                    f'{_where(joint, limit)}{_line(limit)} has no {bound}="..." (a {kind} '
                    f"joint needs both bounds{endless})",
                )
    for each in joint.iterfind("limit"):
        for attribute in ("effort", "velocity"):
            _require(path, joint, each, attribute)
    for mimic in joint.iterfind("mimic"):
        _require(path, joint, mimic, "joint")
    for dynamics in joint.iterfind("dynamics"):
        if _missing(dynamics, "damping") and _missing(dynamics, "friction"):
            where = f"{_where(joint, dynamics)}{_line(dynamics)}"
            raise URDFError(path, f'{where} has neither damping="..." nor friction="..."')
    for safety in joint.iterfind("safety_controller"):
        _require(path, joint, safety, "k_velocity")


def _child(path: Path, top: Any, el: Any, tag: str) -> Any:
    """The one ``<tag>`` child of ``el``, which must have one."""
    found = el.findall(tag)
    if not found:
        raise URDFError(path, f"{_where(top, el)}{_line(el)} has no <{tag}>")
    if len(found) > 1:
        raise URDFError(
            path, f"{_where(top, el)}{_line(el)} has {len(found)} <{tag}> elements; it takes one"
        )
    return found[0]


def _require(path: Path, top: Any, el: Any, attribute: str) -> None:
    if _missing(el, attribute):
        raise URDFError(path, f'{_where(top, el)}{_line(el)} has no {attribute}="..."')


def _missing(el: Any, attribute: str) -> bool:
    value = el.get(attribute)
    return value is None or not value.strip()


def _where(top: Any, el: Any) -> str:
    """``link "tip" <visual><geometry>``: the link, joint or material and the tags to ``el``."""
    tags = []
    node = el
    while node is not None and node is not top:
        tags.append(_tag(node))
        node = node.getparent()
    name = top.get("name")
    named = f'{top.tag} "{name}"' if name else f"a <{top.tag}>"
    return named + (" " + "".join(reversed(tags)) if tags else "")


def _tag(el: Any) -> str:
    return f"<{el.tag}>" if isinstance(el.tag, str) else "a processing instruction"


def _tags(names: Any) -> str:
    return ", ".join(f"<{n}>" for n in names)


def _line(el: Any) -> str:
    line = getattr(el, "sourceline", None)
    return f" (line {line})" if line else ""
