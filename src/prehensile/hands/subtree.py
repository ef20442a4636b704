"""The hand inside a robot: the subtree below one link, and joints locked at a value.

Users rarely have a hand-only URDF: the gripper is part of a whole robot. :func:`subtree`
keeps the links and joints below ``root_link`` (whose frame becomes the hand's base frame;
the rest of the robot is dropped), and :func:`lock_joints` turns named joints into fixed
joints at a given value, the value folded into the joint's ``<origin>``: origin · exp(v ξ),
a rotation by v about the axis for a revolute or continuous joint, a translation by v along
it for a prismatic one. A locked joint is no DoF of the hand and no column of its Jacobian;
the joints that mimic it are locked with it, at multiplier · v + offset.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree
from numpy.typing import NDArray

from ..errors import InvalidInputError, NameNotFoundError, URDFError
from .coupling import LIMIT_TOL
from .urdf import MOVABLE, CheckedUrdf, UrdfJoint, copy_element
from .urdf_checks import numbers


def subtree(urdf: CheckedUrdf, root_link: str) -> CheckedUrdf:
    """The part of ``urdf`` below ``root_link`` (whose frame becomes the base frame).

    Raises:
        NameNotFoundError: if ``root_link`` is not a link of the URDF.
        URDFError: if a joint kept mimics one that is dropped.
    """
    if root_link not in urdf.links:
        raise NameNotFoundError("link", root_link, list(urdf.links), str(urdf.path))
    children: dict[str, list[UrdfJoint]] = {}
    for j in urdf.joints.values():
        children.setdefault(j.parent, []).append(j)
    keep_links, keep_joints, stack = {root_link}, set(), [root_link]
    while stack:
        for j in children.get(stack.pop(), []):
            keep_joints.add(j.name)
            keep_links.add(j.child)
            stack.append(j.child)
    for name in keep_joints:
        mimic = urdf.joints[name].mimic
        if mimic is not None and mimic[0] not in keep_joints:
            raise URDFError(
                urdf.path,
                f'joint "{name}" mimics "{mimic[0]}", which lies outside the subtree of '
                f'"{root_link}"; give a coupling, or choose a root link above both',
            )
    root = etree.Element("robot", name=f"{urdf.root.get('name', 'robot')}_{root_link}")
    for el in urdf.root:
        tag = el.tag
        if (
            tag == "material"
            or (tag == "link" and el.get("name") in keep_links)
            or (tag == "joint" and el.get("name") in keep_joints)
        ):
            root.append(copy_element(el))
    links = {name: el for name, el in urdf.links.items() if name in keep_links}
    joints = {name: j for name, j in urdf.joints.items() if name in keep_joints}
    return dataclasses.replace(urdf, root=root, links=links, joints=joints, root_link=root_link)


def with_mimics(urdf: CheckedUrdf, mimics: Mapping[str, tuple[str, float, float]]) -> CheckedUrdf:
    """``urdf`` with more mimic relations (follower -> (leader, multiplier, offset)).

    Used for the couplings read from transmissions; the XML is unchanged (Pinocchio gets no
    mimic tags in any case).
    """
    if not mimics:
        return urdf
    joints = dict(urdf.joints)
    for name, mimic in mimics.items():
        joints[name] = dataclasses.replace(joints[name], mimic=mimic)
    return dataclasses.replace(urdf, joints=joints)


def lock_joints(urdf: CheckedUrdf, values: Mapping[str, float]) -> CheckedUrdf:
    """``urdf`` with the named joints fixed at the given values (rad or m).

    Args:
        urdf: The checked URDF (cut to the hand already, if it is).
        values: Joint name -> value; each a movable joint of ``urdf``, not a mimic follower.

    Returns:
        The URDF with those joints, and the joints that mimic them, turned into fixed joints
        whose origins hold the values.

    Raises:
        NameNotFoundError: for a name that is not a joint of ``urdf`` (of the hand, once cut).
        InvalidInputError: for a value that is not a finite number or is outside the joint's
            limits, a joint that is fixed already, or one that mimics another (lock its
            leader instead).
    """
    if not values:
        return urdf
    where = f'the hand below "{urdf.root_link}" in {urdf.path}'
    locked: dict[str, float] = {}
    for name, value in values.items():
        joint = urdf.joints.get(name)
        if joint is None:
            raise NameNotFoundError("joint", str(name), list(urdf.joints), where)
        v = _value(name, value)
        if joint.type not in MOVABLE:
            raise InvalidInputError(f'locked_joints["{name}"]: the joint is fixed already')
        if joint.mimic is not None:
            raise InvalidInputError(
                f'locked_joints["{name}"]: the joint follows "{joint.mimic[0]}" (a mimic or a '
                "shared transmission); lock that joint instead"
            )
        if not joint.lower - LIMIT_TOL <= v <= joint.upper + LIMIT_TOL:
            raise InvalidInputError(
                f'locked_joints["{name}"] = {v:.6g} is outside the joint\'s limits '
                f"[{joint.lower:.6g}, {joint.upper:.6g}]"
            )
        locked[name] = v
    for j in urdf.joints.values():  # followers, chains included, lock with their leaders
        follower = _follower_value(urdf.joints, j.name, locked)
        if follower is not None:
            locked[j.name] = follower
    root = copy_element(urdf.root)
    for el in root.iterfind("joint"):
        name = el.get("name")
        if name in locked:
            _fix(urdf, el, urdf.joints[name], locked[name])
    joints = {
        name: dataclasses.replace(j, type="fixed", mimic=None) if name in locked else j
        for name, j in urdf.joints.items()
    }
    return dataclasses.replace(urdf, root=root, joints=joints)


def _value(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidInputError(f'locked_joints["{name}"] must be a number, got {value!r}')
    v = float(value)
    if not math.isfinite(v):
        raise InvalidInputError(f'locked_joints["{name}"] = {v} is not finite')
    return v


def _follower_value(
    joints: Mapping[str, UrdfJoint], name: str, locked: Mapping[str, float]
) -> float | None:
    """The value of a joint whose mimic chain ends at a locked joint, else None."""
    mult, off = 1.0, 0.0
    while (mimic := joints[name].mimic) is not None:
        leader, k, c = mimic
        off += mult * c
        mult *= k
        name = leader
    return None if name not in locked else mult * locked[name] + off


def _fix(urdf: CheckedUrdf, el: Any, joint: UrdfJoint, value: float) -> None:
    """Make the joint element ``el`` fixed with ``value`` folded into its origin."""
    origin = el.find("origin")
    what = f'joint "{joint.name}" <origin>'
    xyz = numbers(urdf.path, "0 0 0" if origin is None else origin.get("xyz", "0 0 0"), 3, what)
    rpy = numbers(urdf.path, "0 0 0" if origin is None else origin.get("rpy", "0 0 0"), 3, what)
    axis_el = el.find("axis")
    axis_text = "1 0 0" if axis_el is None else axis_el.get("xyz", "1 0 0")
    axis = np.array(numbers(urdf.path, axis_text, 3, f'joint "{joint.name}" <axis> xyz'))
    axis /= np.linalg.norm(axis)  # check_axis refused a zero axis
    R: NDArray[np.float64] = np.asarray(pin.rpy.rpyToMatrix(*rpy))
    p = np.array(xyz)
    if joint.type == "prismatic":
        p = p + R @ axis * value
    else:
        R = R @ np.asarray(pin.exp3(axis * value))
    if origin is None:
        origin = etree.SubElement(el, "origin")
    origin.set("xyz", " ".join(repr(float(x)) for x in p))
    origin.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(R)))
    el.set("type", "fixed")
    for child in el.findall("mimic"):
        el.remove(child)
