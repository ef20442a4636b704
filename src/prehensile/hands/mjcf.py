"""MJCF hands: an MJCF file translated into the URDF of the same kinematics, then checked.

:func:`read_mjcf` reads the file (:mod:`prehensile.hands.mjcf_document`: includes, the
compiler's units, default classes), builds the equivalent URDF tree and passes it through
every check of a URDF, in memory (:func:`prehensile.hands.urdf.check_urdf`: no file is
written), so that an MJCF hand loads as a URDF hand does: Pinocchio's URDF reader for the model
and its geometry, the coupling from the mimics. ``prehensile.load_hand("hand.xml")`` takes
this path for a file whose root element is ``<mujoco>``. The translation, checked against
MuJoCo's own forward kinematics:

- The ``<worldbody>`` is the root link ``world``; each body is a link of the body's name
  (``body<i>`` if it has none, i its MuJoCo index) whose frame is the body's frame, MuJoCo's
  ``xpos``/``xquat``. ``<frame>`` elements compose their pose with what they hold.
- A body without joints hangs from its parent by a fixed joint ``<body>__fixed``; a hinge
  becomes a revolute joint (continuous if unlimited), a slide a prismatic one, named as in the
  MJCF. Several joints in one body make a chain, in the MJCF's order, through massless links
  ``<body>__<joint>``; a hinge whose ``pos`` is off the body's origin rotates a massless link
  ``<body>__<joint>`` at its anchor, and a fixed joint ``<body>__anchor`` brings the frame back
  to the body's. A joint's ``ref`` is folded into its origin: q is MuJoCo's qpos.
- Geoms become ``<collision>`` elements when they collide (contype or conaffinity not 0) and
  ``<visual>`` ones (with their rgba) when they are in the groups 0-2 MuJoCo's viewer shows, or
  collide with nothing. Spheres, boxes and cylinders map directly, capsules exactly through
  Pinocchio's ``<collision_checking><capsule>``, ``fromto`` gives the geom's centre and axis
  (+z from the second point towards the first, as MuJoCo compiles it), mesh assets (STL or
  OBJ, with their ``scale``) are placed at the mesh file's frame (MuJoCo's ``geom_xpos`` of a
  mesh is its centroid's frame instead). The worldbody's own geoms (a floor) are not the hand.
- ``<equality><joint>`` with a linear ``polycoef`` is a ``<mimic>``: MuJoCo's
  y - y0 = a0 + a1 (x - x0), about the reference positions y0 and x0; an
  ``<equality><tendon>`` between two fixed tendons of one joint each likewise.
- Effort limits (``<limit effort>``): the joint's ``actuatorfrcrange``, the
  ``forcerange`` x ``gear`` of the actuators on the joint, or the ``ctrlrange`` x ``gear`` of a
  ``<motor>`` (a ``<general>`` without bias), whichever is smaller; several actuators add up.
  Zero where none is defined, which :func:`prehensile.load_hand` reads as no limit.
- A free joint of a top-level body is dropped (the body stays at its pose; ``base`` places the
  hand), as are sites, cameras, lights, inertials, sensors and contact pairs.

Refused with :class:`~prehensile.errors.MJCFError` naming the file and element: ball joints,
free joints below the top level, ellipsoids, planes, height fields, primitives fitted to a
mesh, ``<composite>``, ``<replicate>``, ``<attach>`` and the like, an ``<include>`` whose
file is missing, a closed kinematic loop (``<equality><connect>`` or ``<weld>``; the message
names the loop), a nonlinear or multi-joint coupling (see :mod:`prehensile.hands.mjcf_coupling`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree
from numpy.typing import NDArray

from ..errors import MJCFError, URDFError
from .mjcf_coupling import Constraints, MjcfJoint
from .mjcf_document import ORIENTATION, MjcfDocument, quat_matrix, read_document, z_to_quat
from .urdf import CheckedUrdf, check_urdf
from .urdf_checks import check_mesh_file

#: The root link: MuJoCo's body 0.
WORLD = "world"
#: A ``fromto`` segment shorter than this (m) gives no axis.
MIN_SEGMENT = 1e-12
#: A joint axis shorter than this is refused as zero.
MIN_AXIS = 1e-12
#: MuJoCo's default geom colour.
DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)
#: Geoms in groups below this are drawn (MuJoCo's viewer shows groups 0, 1 and 2).
VISIBLE_GROUPS = 3
#: Body children prehensile does not translate.
UNSUPPORTED = ("composite", "flexcomp", "replicate", "attach", "plugin", "skin")
_SIZES = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "mesh": 0}
_MESH_SUFFIXES = (".stl", ".obj")


def is_mjcf(path: str | Path) -> bool:
    """Whether the file's root element is ``<mujoco>``.

    False for anything that is not a regular file (a FIFO or a device is never opened, a
    folder never read) or cannot be read as XML.
    """
    try:
        if not Path(path).is_file():
            return False
        for _, el in etree.iterparse(str(path), events=("start",), resolve_entities=False):
            return bool(el.tag == "mujoco")
    except (OSError, ValueError, etree.XMLSyntaxError):  # ValueError: a NUL in the path
        return False
    return False


def read_mjcf(path: str | Path) -> CheckedUrdf:
    """Read an MJCF hand as the checked URDF of the same kinematics and geometry.

    Args:
        path: The MJCF file (its ``<include>`` files and meshes relative to its folder).

    Returns:
        The :class:`~prehensile.hands.urdf.CheckedUrdf` of the translation (its ``path`` is the
        MJCF file), ready for :func:`prehensile.load_hand`'s pipeline.

    Raises:
        MJCFError: naming the file and element, for a missing or malformed file, a construct
            that is not translated (see the module's documentation) or a closed loop.
        MeshError: for a mesh file that is not a mesh of its format.
    """
    file = Path(path).expanduser()
    try:
        resolved = file.resolve(strict=True)
    except FileNotFoundError:
        raise MJCFError(file.absolute(), "file not found") from None
    except (RuntimeError, OSError) as exc:  # Python 3.11 raises RuntimeError on a link loop
        raise MJCFError(file.absolute(), f"cannot resolve the path ({exc})") from None
    if not resolved.is_file():
        raise MJCFError(resolved, "not a regular file")
    doc = read_document(resolved)
    tree = _Tree(doc)
    for world in doc.root.iterfind("worldbody"):
        tree.children(world, WORLD, np.eye(4), None)
    constraints = Constraints(doc, tree.body_parent, tree.site_body, tree.mjcf_joints)
    mimics = constraints.mimics()
    efforts = constraints.efforts()
    for name, joint in tree.joints.items():
        joint.mimic = mimics.get(name)
        joint.effort = efforts.get(name, 0.0)
    robot = tree.urdf(doc.root.get("model") or resolved.stem)
    try:  # checked in memory, as standing in the MJCF's folder: no file written
        return check_urdf(resolved, robot)
    except URDFError as exc:
        raise MJCFError(resolved, f"its URDF translation is refused: {exc.problem}") from None


@dataclasses.dataclass
class _Geom:
    name: str
    shape: str  # sphere, box, cylinder, capsule, mesh
    sizes: dict[str, str]  # URDF attributes of the shape element
    placement: NDArray[np.float64]  # in the link's (the body's) frame
    rgba: tuple[float, ...]
    collision: bool
    visual: bool


@dataclasses.dataclass
class _Joint:
    name: str
    kind: str  # revolute, continuous, prismatic, fixed
    parent: str
    child: str
    origin: NDArray[np.float64]
    axis: NDArray[np.float64] | None = None
    lower: float = -math.inf
    upper: float = math.inf
    mimic: tuple[str, float, float] | None = None
    effort: float = 0.0


class _Tree:
    """The links and joints of an MJCF's bodies, as a URDF tree."""

    def __init__(self, doc: MjcfDocument) -> None:
        self.doc = doc
        self.links: dict[str, list[_Geom]] = {WORLD: []}
        self.joints: dict[str, _Joint] = {}
        self.body_parent: dict[str, str] = {}
        self.site_body: dict[str, str] = {}
        self.mjcf_joints: dict[str, MjcfJoint] = {}
        self.bodies = 0
        self.meshes: dict[str, tuple[Path, str]] = {}
        self.materials: dict[str, tuple[float, ...]] = {}
        for asset in doc.root.iterfind("asset"):
            for el in asset.iterfind("mesh"):
                self._mesh_asset(el)
            for el in asset.iterfind("material"):
                a = doc.attributes(el, "material")
                if el.get("name") and "rgba" in a:
                    self.materials[el.get("name")] = tuple(doc.floats(el, "rgba", a["rgba"], 4))

    def children(self, el: Any, link: str, T: NDArray[np.float64], childclass: str | None) -> None:
        """Translate what a body, frame or worldbody holds; T: its frame in ``link``'s."""
        doc = self.doc
        for child in el:
            tag = child.tag
            if tag == "body":
                self._body(child, link, T, childclass)
            elif tag == "frame":
                inner = self._childclass(child, childclass)
                self.children(
                    child, link, T @ doc.pose(child, doc.attributes(child, "frame")), inner
                )
            elif tag == "geom":
                if link != WORLD:
                    self._geom(child, link, T, childclass)
            elif tag == "site":
                if child.get("name"):
                    self.site_body[child.get("name")] = link
            elif tag in ("joint", "freejoint") and el.tag != "body":
                raise doc.error(child, f"a joint inside <{el.tag}> is not supported")
            elif tag in UNSUPPORTED:
                raise doc.error(child, f"<{tag}> is not supported; expand it into bodies")

    def _childclass(self, el: Any, inherited: str | None) -> str | None:
        name = el.get("childclass")
        if name is None:
            return inherited
        if name not in self.doc.classes:
            raise self.doc.error(el, f'childclass "{name}" is not a <default> class of the file')
        return str(name)

    def _body(self, el: Any, parent: str, T: NDArray[np.float64], childclass: str | None) -> None:
        doc = self.doc
        self.bodies += 1
        name = str(el.get("name") or f"body{self.bodies}")
        self._new_link(el, name)
        self.body_parent[name] = parent
        inner = self._childclass(el, childclass)
        placement = T @ doc.pose(el, doc.attributes(el, "body"))
        movable = []
        for j in el:
            if j.tag not in ("joint", "freejoint"):
                continue
            a = {"type": "free"} if j.tag == "freejoint" else doc.attributes(j, "joint", inner)
            kind = a.get("type", "hinge")
            if kind == "free":
                if parent != WORLD:
                    raise doc.error(
                        j, f'a free joint in body "{name}", below the top level: the hand would '
                        "fall apart into two free bodies; make it a hinge or slide, or remove it",
                    )  # fmt: skip
                continue  # the top-level body of a floating hand: it stays at its pose
            if kind == "ball":
                raise doc.error(
                    j, "a ball joint is not supported (a hand joint has one DoF); write it as "
                    "three hinges in the same body",
                )  # fmt: skip
            if kind not in ("hinge", "slide"):
                raise doc.error(j, f'joint type "{kind}" is not hinge, slide, ball or free')
            movable.append((j, a, kind))
        current, D = parent, placement
        for i, (j, a, kind) in enumerate(movable):
            jname = str(j.get("name") or f"{name}_joint{i}")
            axis = np.array(doc.floats(j, "axis", a.get("axis", "0 0 1"), 3))
            if np.linalg.norm(axis) < MIN_AXIS:
                raise doc.error(j, f'axis="{a.get("axis")}" is zero; the joint cannot move')
            axis = axis / np.linalg.norm(axis)
            anchor = np.array(doc.floats(j, "pos", a.get("pos", "0 0 0"), 3))
            scale = doc.angle if kind == "hinge" else 1.0
            ref = doc.floats(j, "ref", a.get("ref", "0"), 1)[0] * scale
            urdf_kind, lower, upper = self._limits(j, a, kind, scale)
            if kind == "hinge":
                # MuJoCo turns the body by q - ref about the axis through the anchor.
                origin = D @ _translation(anchor) @ _rotation(axis, -ref)
                D = _translation(-anchor)
            else:
                origin = D @ _translation(-ref * axis)
                D = np.eye(4)
            last = i == len(movable) - 1
            child = name if last and np.array_equal(D, np.eye(4)) else f"{name}__{jname}"
            if child != name:
                self._new_link(j, child)
            self._new_joint(j, _Joint(jname, urdf_kind, current, child, origin, axis, lower, upper))
            self.mjcf_joints[jname] = MjcfJoint(j, a, kind, ref)
            current = child
        if current != name:
            fixed = f"{name}__anchor" if movable else f"{name}__fixed"
            self._new_joint(el, _Joint(fixed, "fixed", current, name, D))
        self.children(el, name, np.eye(4), inner)

    def _limits(
        self, el: Any, a: dict[str, str], kind: str, scale: float
    ) -> tuple[str, float, float]:
        doc = self.doc
        if not doc.limited(el, a, "limited", "range"):
            if kind == "slide":
                raise doc.error(
                    el, "an unlimited slide joint: give it a range (a prismatic joint needs limits)"
                )
            return "continuous", -math.inf, math.inf
        if "range" not in a:
            raise doc.error(el, 'limited="true" but no range is given')
        lower, upper = (v * scale for v in doc.floats(el, "range", a["range"], 2))
        if lower > upper:
            raise doc.error(el, f'range="{a["range"]}": the lower limit exceeds the upper')
        return ("revolute" if kind == "hinge" else "prismatic"), lower, upper

    def _geom(self, el: Any, link: str, T: NDArray[np.float64], childclass: str | None) -> None:
        doc = self.doc
        a = doc.attributes(el, "geom", childclass)
        shape = a.get("type", "sphere")
        if shape == "ellipsoid":
            raise doc.error(
                el, "an ellipsoid has no URDF equivalent Pinocchio reads; use a sphere, capsule "
                "or box, or a mesh of it",
            )  # fmt: skip
        if shape not in _SIZES:
            raise doc.error(el, f'geom type "{shape}" is not one of {", ".join(_SIZES)}')
        if "mesh" in a and shape != "mesh":
            raise doc.error(el, f'a {shape} fitted to mesh "{a["mesh"]}" is not supported')
        size = doc.floats(el, "size", a["size"], 3, at_most=True) if "size" in a else []
        need = 1 if "fromto" in a else _SIZES[shape]
        if len(size) < need or any(s <= 0 for s in size[:need]):
            raise doc.error(
                el, f'size="{a.get("size", "")}": a {shape} needs {need} positive numbers'
            )
        if "fromto" in a:
            if shape not in ("capsule", "cylinder", "box"):
                raise doc.error(el, f"fromto does not apply to a {shape}")
            if any(k in el.attrib for k in ("pos", *ORIENTATION)):
                raise doc.error(el, "gives both fromto and a pos or orientation")
            ends = np.array(doc.floats(el, "fromto", a["fromto"], 6))
            v = ends[:3] - ends[3:]
            length = float(np.linalg.norm(v))
            if length < MIN_SEGMENT:
                raise doc.error(el, "fromto: the two points coincide; the geom has no axis")
            placement = np.eye(4)
            placement[:3, :3] = quat_matrix(z_to_quat(v / length))
            placement[:3, 3] = 0.5 * (ends[:3] + ends[3:])
            size = size[:1] * (2 if shape == "box" else 1) + [0.5 * length]
        else:
            placement = doc.pose(el, a)
        if shape == "sphere":
            sizes = {"radius": repr(size[0])}
        elif shape == "box":
            sizes = {"size": _text([2 * s for s in size[:3]])}
        elif shape in ("cylinder", "capsule"):
            sizes = {"radius": repr(size[0]), "length": repr(2 * size[1])}
        else:
            mesh = a.get("mesh")
            if mesh not in self.meshes:
                raise doc.error(el, f'mesh "{mesh}" is not a <mesh> asset of the file')
            file, scale = self.meshes[str(mesh)]
            sizes = {"filename": str(file), "scale": scale}
        collides = any(_integer(doc, el, a, k, 1) != 0 for k in ("contype", "conaffinity"))
        visual = _integer(doc, el, a, "group", 0) < VISIBLE_GROUPS or not collides
        if "rgba" in a:
            rgba = tuple(doc.floats(el, "rgba", a["rgba"], 4))
        else:
            rgba = self.materials.get(a.get("material", ""), DEFAULT_RGBA)
        name = str(el.get("name") or f"geom{len(self.links[link])}")
        self.links[link].append(_Geom(name, shape, sizes, T @ placement, rgba, collides, visual))

    def _mesh_asset(self, el: Any) -> None:
        doc = self.doc
        a = doc.attributes(el, "mesh")
        file = a.get("file")
        path = doc.mesh_path(el)
        if not file or path is None:
            raise doc.error(el, "a mesh without a file (inline vertices) is not supported")
        for unsupported in ("refpos", "refquat"):
            if unsupported in a:
                raise doc.error(el, f"{unsupported} is not supported (MuJoCo removed it too)")
        if not path.is_file():
            raise doc.error(el, f'mesh file "{file}" not found (looked for {path})')
        if path.suffix.lower() not in _MESH_SUFFIXES:
            raise doc.error(el, f'mesh file "{file}": only STL and OBJ meshes are supported')
        check_mesh_file(path, f"{doc.where(el)} of {doc.path}")
        scale = _text(doc.floats(el, "scale", a.get("scale", "1 1 1"), 3))
        self.meshes[str(a.get("name") or Path(file).stem)] = (path.resolve(), scale)

    def _new_link(self, el: Any, name: str) -> None:
        if name in self.links:
            raise self.doc.error(el, f'link "{name}" of the translation is defined twice')
        self.links[name] = []

    def _new_joint(self, el: Any, joint: _Joint) -> None:
        if joint.name in self.joints:
            raise self.doc.error(el, f'joint "{joint.name}" of the translation is defined twice')
        self.joints[joint.name] = joint

    def urdf(self, name: str) -> Any:
        """The URDF ``<robot>`` element of the tree."""
        robot = etree.Element("robot", name=name)
        for link, geoms in self.links.items():
            el = etree.SubElement(robot, "link", name=link)
            capsules = []
            for g in geoms:
                for role in ("visual", "collision"):
                    if not getattr(g, role):
                        continue
                    item = etree.SubElement(el, role, name=g.name)
                    _origin(item, g.placement)
                    geometry = etree.SubElement(item, "geometry")
                    etree.SubElement(
                        geometry, g.shape if g.shape != "capsule" else "cylinder", g.sizes
                    )
                    if role == "visual":
                        material = etree.SubElement(item, "material", name=f"{link}__{g.name}")
                        etree.SubElement(material, "color", rgba=_text(g.rgba))
                if g.shape == "capsule":
                    capsules.append(g.name)
            if capsules:  # Pinocchio's reader makes these cylinders capsules of the same size
                checking = etree.SubElement(el, "collision_checking")
                for capsule in capsules:
                    etree.SubElement(checking, "capsule", name=capsule)
        for j in self.joints.values():
            el = etree.SubElement(robot, "joint", name=j.name, type=j.kind)
            etree.SubElement(el, "parent", link=j.parent)
            etree.SubElement(el, "child", link=j.child)
            _origin(el, j.origin)
            if j.axis is None:
                continue
            etree.SubElement(el, "axis", xyz=_text(j.axis))
            limit = etree.SubElement(el, "limit", effort=repr(j.effort), velocity="0.0")
            if j.kind != "continuous":
                limit.set("lower", repr(j.lower))
                limit.set("upper", repr(j.upper))
            if j.mimic is not None:
                leader, multiplier, offset = j.mimic
                etree.SubElement(
                    el, "mimic", joint=leader, multiplier=repr(multiplier), offset=repr(offset)
                )
        return robot


def _integer(doc: MjcfDocument, el: Any, a: dict[str, str], name: str, default: int) -> int:
    value = doc.floats(el, name, a[name], 1)[0] if name in a else default
    if value != int(value):
        raise doc.error(el, f'{name}="{a[name]}" is not an integer')
    return int(value)


def _text(values: Any) -> str:
    return " ".join(repr(float(v)) for v in values)


def _origin(el: Any, T: NDArray[np.float64]) -> None:
    rpy = pin.rpy.matrixToRpy(T[:3, :3])
    etree.SubElement(el, "origin", xyz=_text(T[:3, 3]), rpy=_text(rpy))


def _translation(p: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _rotation(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    T = np.eye(4)
    if angle != 0.0:
        T[:3, :3] = pin.AngleAxis(angle, axis).matrix()
    return T
