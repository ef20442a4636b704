"""URDF files read and checked before Pinocchio sees them, and the text Pinocchio gets.

Checks, in order: a regular file (not a link loop), well-formed XML, every element and
attribute a URDF must have (:mod:`prehensile.hands.urdf_schema`: names, joint types and ends,
limits, geometry, materials, inertials), every number of the links, joints and materials finite
and of the right count (``<origin xyz>``, ``<axis>``, ``<limit>``, ...), a connected tree of
uniquely named links and joints, ordered limits on revolute and prismatic joints (and a
non-negative effort), a non-zero axis on every movable joint, mimic leaders that exist (and no
mimic cycle), every mesh file found and looking like a mesh of its format. The checks read the
XML tree alone: loading a hand imports no URDF library (nor trimesh, until a mesh's triangles
are read). A ``<mimic>`` on a fixed joint is dropped with a
:class:`~prehensile.errors.PrehensileWarning`, as Pinocchio and ROS ignore it. The
``<transmission>`` elements are read too (:mod:`prehensile.hands.transmission`).
Each problem raises :class:`~prehensile.errors.URDFError` naming the file and the element (a
mesh file that is not a mesh: :class:`~prehensile.errors.MeshError` naming the mesh file; the
value checks are in :mod:`prehensile.hands.urdf_checks`). Every joint of a hand has one DoF
(revolute, prismatic or continuous) or none (fixed).

:mod:`prehensile.hands.subtree` keeps the part of a URDF below one link (a hand on an arm)
and locks joints; :func:`pinocchio_xml` drops the ``<mimic>`` tags (the coupling carries them, see
:mod:`prehensile.hands.coupling`) and makes mesh paths absolute.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from lxml import etree

from ..errors import PrehensileWarning, URDFError
from . import mjcf_document
from .catalogue import package_dirs
from .transmission import Transmission, read_transmissions
from .urdf_checks import check_axis, check_mesh_file, check_numbers
from .urdf_schema import check_schema

#: Joint types that carry one DoF.
MOVABLE = ("revolute", "prismatic", "continuous")


@dataclasses.dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a checked URDF.

    Attributes:
        name: The joint's name.
        type: ``"revolute"``, ``"prismatic"``, ``"continuous"`` or ``"fixed"``.
        parent: The parent link.
        child: The child link.
        lower: Lower limit (rad or m); -inf without one.
        upper: Upper limit; inf without one.
        mimic: (leader, multiplier, offset) of a ``<mimic>`` tag, or None.
        effort: The ``<limit effort>`` (N or N·m); inf without one.
    """

    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None  # (leader, multiplier, offset)
    effort: float = math.inf


@dataclasses.dataclass
class CheckedUrdf:
    """A checked URDF: its XML tree and the facts the hand needs.

    Attributes:
        path: The URDF file.
        root: The lxml element of ``<robot>``.
        links: Link name -> ``<link>`` element.
        joints: Joint name -> :class:`UrdfJoint`.
        root_link: The root of the kinematic tree.
        meshes: Mesh filename as written -> resolved absolute path.
        transmissions: The ``<transmission>`` elements.
    """

    path: Path
    root: Any  # lxml Element of <robot>
    links: dict[str, Any]  # name -> <link> element
    joints: dict[str, UrdfJoint]
    root_link: str
    meshes: dict[str, str]  # filename as written -> resolved absolute path
    transmissions: tuple[Transmission, ...] = ()


def read_urdf(path: str | Path, extra_package_dirs: Sequence[str | Path] = ()) -> CheckedUrdf:
    """Read and check a URDF file (required elements, numbers, structure, limits, mimics, meshes).

    Args:
        path: The URDF file.
        extra_package_dirs: Folders searched for ``package://NAME/...`` meshes before
            example-robot-data's ``share`` folder.

    Warns:
        PrehensileWarning: for ``<mimic>`` tags on fixed joints, which are dropped.

    Raises:
        URDFError: naming the file and the offending element.
    """
    path = _regular_file(Path(path).expanduser())
    try:
        tree = etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise URDFError(path, f"not well-formed XML: {exc.msg}") from None
    return check_urdf(path, tree.getroot(), extra_package_dirs)


def check_urdf(
    path: str | Path, root: Any, extra_package_dirs: Sequence[str | Path] = ()
) -> CheckedUrdf:
    """Check an already parsed ``<robot>`` tree as :func:`read_urdf` checks a file's.

    Nothing is read or written but the mesh files it names: a translated URDF (an MJCF
    hand's) is checked in memory.

    Args:
        path: The file the tree stands for: errors name it, and relative mesh paths and
            ``package://`` folders among its ancestors are resolved from it.
        root: The lxml element of ``<robot>`` (comments removed).
        extra_package_dirs: As for :func:`read_urdf`.

    Warns:
        PrehensileWarning: for ``<mimic>`` tags on fixed joints, which are dropped.

    Raises:
        URDFError: naming ``path`` and the offending element.
    """
    path = Path(path)
    if root.tag != "robot":
        raise URDFError(path, f"the root element is <{root.tag}>, expected <robot>")
    check_schema(path, root)
    check_numbers(path, root)
    links = _read_links(path, root)
    joints = _read_joints(path, root, links)
    root_link = _check_tree(path, links, joints)
    _check_mimics(path, joints)
    transmissions = read_transmissions(path, root)
    dirs = [Path(d) for d in extra_package_dirs] + package_dirs()
    meshes = _resolve_meshes(path, links, dirs)
    return CheckedUrdf(path, root, links, joints, root_link, meshes, transmissions)


def _regular_file(path: Path) -> Path:
    """The absolute path of an existing regular file: not a link loop, a folder or a FIFO."""
    try:
        resolved = path.resolve(strict=True)
    except FileNotFoundError:
        raise URDFError(path.absolute(), "file not found") from None
    except (RuntimeError, OSError) as exc:  # Python 3.11 raises RuntimeError on a loop
        raise URDFError(path.absolute(), f"cannot resolve the path ({exc})") from None
    if not resolved.is_file():
        raise URDFError(resolved, "not a regular file")
    return resolved


def _where(element: Any) -> str:
    line = getattr(element, "sourceline", None)
    return f" (line {line})" if line else ""


def _new_name(path: Path, el: Any, seen: Mapping[str, Any]) -> str:
    """The name of a <link> or <joint> element (it has one), which it shares with none seen."""
    name = el.get("name")
    if name in seen:
        raise URDFError(path, f'{el.tag} "{name}"{_where(el)} is defined twice')
    return str(name)


def _read_links(path: Path, root: Any) -> dict[str, Any]:
    links: dict[str, Any] = {}
    for el in root.findall("link"):
        links[_new_name(path, el, links)] = el
    if not links:
        raise URDFError(path, "the robot has no <link>")
    return links


def _read_joints(path: Path, root: Any, links: Mapping[str, Any]) -> dict[str, UrdfJoint]:
    joints: dict[str, UrdfJoint] = {}
    for el in root.findall("joint"):
        name = _new_name(path, el, joints)
        kind = el.get("type")
        if kind not in (*MOVABLE, "fixed"):
            raise URDFError(
                path,
                f'joint "{name}"{_where(el)}: a hand joint must be revolute, prismatic, '
                f'continuous or fixed, not "{kind}"',
            )
        ends = {}
        for end in ("parent", "child"):
            link = el.find(end).get("link")
            if link not in links:
                raise URDFError(
                    path, f'joint "{name}"{_where(el)}: {end} link "{link}" is not defined'
                )
            ends[end] = link
        if kind in MOVABLE:
            check_axis(path, el, name)
        lower, upper, effort = -math.inf, math.inf, math.inf
        limit = el.find("limit")
        if limit is not None and limit.get("effort") is not None:
            effort = _float(path, limit.get("effort"), f'joint "{name}" <limit effort>')
            if effort < 0:
                raise URDFError(
                    path, f'joint "{name}"{_where(limit)}: <limit effort="{effort:g}"> is negative'
                )
        if kind in ("revolute", "prismatic"):
            lower = _float(path, limit.get("lower"), f'joint "{name}" <limit lower>')
            upper = _float(path, limit.get("upper"), f'joint "{name}" <limit upper>')
            if not lower <= upper:
                raise URDFError(
                    path, f'joint "{name}"{_where(el)}: limit lower {lower} > upper {upper}'
                )
        mimic = None
        mel = el.find("mimic")
        if mel is not None:
            leader = mel.get("joint")
            mult = _float(path, mel.get("multiplier", "1"), f'joint "{name}" <mimic multiplier>')
            off = _float(path, mel.get("offset", "0"), f'joint "{name}" <mimic offset>')
            mimic = (leader, mult, off)
        joints[name] = UrdfJoint(
            name, kind, ends["parent"], ends["child"], lower, upper, mimic, effort
        )
    return joints


def _float(path: Path, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise URDFError(path, f'{what} = "{text}" is not a number') from None
    if math.isnan(value):
        raise URDFError(path, f"{what} is NaN")
    return value


def _check_tree(path: Path, links: Mapping[str, Any], joints: Mapping[str, UrdfJoint]) -> str:
    parent_of: dict[str, str] = {}
    for j in joints.values():
        if j.child in parent_of:
            raise URDFError(
                path,
                f'link "{j.child}" is the child of two joints ("{parent_of[j.child]}" and '
                f'"{j.name}"); a URDF must be a tree',
            )
        parent_of[j.child] = j.name
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        detail = ", ".join(f'"{r}"' for r in roots) if roots else "none (a cycle)"
        raise URDFError(path, f"a URDF needs exactly one root link; found {detail}")
    children: dict[str, list[str]] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j.child)
    seen, stack = {roots[0]}, [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in seen:
                seen.add(child)
                stack.append(child)
    lost = [name for name in links if name not in seen]
    if lost:
        raise URDFError(
            path, f'link "{lost[0]}" is not connected to the root link "{roots[0]}" (a cycle)'
        )
    return roots[0]


def _check_mimics(path: Path, joints: dict[str, UrdfJoint]) -> None:
    """Check the mimics; drop (with one warning) those of fixed joints, which cannot move."""
    fixed = [j.name for j in joints.values() if j.mimic is not None and j.type not in MOVABLE]
    if fixed:
        warnings.warn(
            f"{path}: <mimic> ignored on the fixed joint(s) {', '.join(fixed)} (a fixed joint "
            "cannot follow another; Pinocchio and ROS ignore it too)",
            PrehensileWarning,
            stacklevel=5,
        )
        for name in fixed:
            joints[name] = dataclasses.replace(joints[name], mimic=None)
    for j in joints.values():
        if j.mimic is None:
            continue
        leader = joints.get(j.mimic[0])
        if leader is None:
            raise URDFError(
                path,
                f'joint "{j.name}": <mimic joint="{j.mimic[0]}"> names a joint that is not '
                f"defined; joints: {', '.join(joints)}",
            )
        if leader.type not in MOVABLE:
            raise URDFError(
                path, f'joint "{j.name}" mimics "{leader.name}", which is {leader.type}'
            )
    for j in joints.values():
        chain = [j.name]
        while (mimic := joints[chain[-1]].mimic) is not None:
            if mimic[0] in chain:
                raise URDFError(
                    path, "mimic joints form a cycle: " + " -> ".join([*chain, mimic[0]])
                )
            chain.append(mimic[0])


def _resolve_meshes(path: Path, links: Mapping[str, Any], dirs: Sequence[Path]) -> dict[str, str]:
    found: dict[str, str] = {}
    for link_name, link in links.items():
        for kind in ("visual", "collision"):
            for el in link.iterfind(f"{kind}/geometry/mesh"):
                filename = el.get("filename")
                if filename in found:
                    continue
                candidates = _mesh_candidates(filename, path, dirs)
                hit = next((c for c in candidates if c.is_file()), None)
                if hit is None:
                    looked = ", ".join(str(c) for c in candidates) or "nowhere"
                    raise URDFError(
                        path,
                        f'link "{link_name}"{_where(el)}: {kind} mesh "{filename}" not found '
                        f"(looked for {looked})",
                    )
                check_mesh_file(hit, f'link "{link_name}" {kind} mesh of {path}{_where(el)}')
                found[filename] = str(hit)
    return found


def mesh_files(path: str | Path, extra_package_dirs: Sequence[str | Path] = ()) -> list[Path]:
    """The mesh files a URDF (or an MJCF file) names that exist, found as the loader does.

    A cheap look (the XML only, nothing checked) for a caller that must not write over them.
    For an MJCF file (root ``<mujoco>``), the files of its ``<mesh>`` assets, found as
    :func:`prehensile.hands.mjcf.read_mjcf` finds them
    (:func:`prehensile.hands.mjcf_document.mesh_files`).

    Args:
        path: The URDF or MJCF file.
        extra_package_dirs: As for :func:`read_urdf`.

    Returns:
        The existing mesh files; empty for a file that is not readable XML (or not a regular
        file: a FIFO is never opened).
    """
    urdf = Path(path)
    try:
        if not urdf.is_file():
            return []
        root = etree.parse(str(urdf), etree.XMLParser(remove_comments=True)).getroot()
    except (OSError, ValueError, etree.XMLSyntaxError):
        return []
    if root.tag == "mujoco":
        return mjcf_document.mesh_files(urdf)
    dirs = [Path(d) for d in extra_package_dirs] + package_dirs()
    out = []
    for el in root.iterfind("link/*/geometry/mesh"):
        candidates = _mesh_candidates(el.get("filename", ""), urdf, dirs)
        hit = next((c for c in candidates if c.is_file()), None)
        if hit is not None:
            out.append(hit)
    return out


def _mesh_candidates(filename: str, urdf: Path, dirs: Sequence[Path]) -> list[Path]:
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        out = [d / package / rest for d in dirs]
        # A package folder among the URDF's ancestors (the usual ROS layout).
        for parent in urdf.parents:
            if parent.name == package:
                out.append(parent / rest)
        return out
    if filename.startswith("file://"):
        return [Path(filename[len("file://") :])]
    p = Path(filename)
    return [p if p.is_absolute() else urdf.parent / p]


def copy_element(el: Any) -> Any:
    """A deep copy of an lxml element, detached from its tree."""
    return etree.fromstring(etree.tostring(el))


def pinocchio_xml(urdf: CheckedUrdf) -> str:
    """The URDF text Pinocchio gets: no <mimic> tags, mesh paths made absolute."""
    root = copy_element(urdf.root)
    for mimic in root.iterfind("joint/mimic"):
        mimic.getparent().remove(mimic)
    for mesh in root.iter("mesh"):
        resolved = urdf.meshes.get(mesh.get("filename", ""))
        if resolved is not None:
            mesh.set("filename", resolved)
    return str(etree.tostring(root, encoding="unicode"))


def leaf_links(urdf: CheckedUrdf) -> tuple[str, ...]:
    """Links without child joints that some movable joint carries."""
    parents = {j.parent for j in urdf.joints.values()}
    joint_of = {j.child: j for j in urdf.joints.values()}
    out = []
    for link in urdf.links:
        if link in parents:
            continue
        j = joint_of.get(link)
        while j is not None and j.type == "fixed":
            j = joint_of.get(j.parent)
        if j is not None:
            out.append(link)
    return tuple(out)
