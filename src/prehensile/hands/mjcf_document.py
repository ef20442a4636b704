"""MJCF documents as :mod:`prehensile.hands.mjcf` reads them: includes, compiler, defaults.

:func:`read_document` parses an MJCF file (lxml), splices every ``<include file>`` in place
(a relative file is taken from the main file's folder, as MuJoCo does), reads the
``<compiler>`` settings the translation needs (``angle``, ``eulerseq``, ``meshdir`` or
``assetdir``, ``autolimits``) and the ``<default>`` classes.

:meth:`MjcfDocument.attributes` resolves an element's attributes as MuJoCo does: those of its
class (its ``class``, else the ``childclass`` of the nearest body or frame around it that has
one, else ``main``), each nested class holding its parent's unless it sets them, and the
element's own on top. The orientation (``quat``, ``euler``, ``axisangle``, ``xyaxes``,
``zaxis``) is one setting: the most specific one given wins whole. The actuator shortcuts of a
class (``<motor>``, ``<position>``, ``<general>``, ...) share one set of attributes.
:meth:`MjcfDocument.pose` turns ``pos`` and the orientation into a 4 x 4 placement, angles in
the compiler's unit and Euler angles in its ``eulerseq`` (lower case about the moving axes,
upper case about the fixed ones).

Every problem raises :class:`~prehensile.errors.MJCFError` naming the file, the element (with
its name and line) and the attribute.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
from lxml import etree
from numpy.typing import NDArray

from ..errors import MJCFError

#: Orientation attributes; an element gives at most one.
ORIENTATION = ("quat", "euler", "axisangle", "xyaxes", "zaxis")
#: Actuator elements; in a default class they set one shared set of attributes.
ACTUATORS = (
    "general",
    "motor",
    "position",
    "velocity",
    "intvelocity",
    "damper",
    "cylinder",
    "muscle",
    "adhesion",
)
#: A quaternion, axis or frame vector shorter than this is refused (MuJoCo's mjEPS).
MIN_VECTOR_NORM = 1e-14
#: Below this sine the axis of ``zaxis`` (or ``fromto``) is +z or -z (MuJoCo's z2quat).
Z_PARALLEL = 1e-10
#: Nested ``<include>`` deeper than this is refused (a cycle through different paths).
MAX_INCLUDE_DEPTH = 32
_VALUE_SHOWN = 60


@dataclasses.dataclass
class MjcfDocument:
    """A parsed MJCF file, its includes spliced in.

    Attributes:
        path: The main MJCF file.
        root: The lxml element of ``<mujoco>``.
        angle: Radians per unit of the file's angles (``<compiler angle>``; degree by default).
        eulerseq: The ``<compiler eulerseq>`` (``"xyz"`` by default).
        meshdir: Folder of relative mesh files (``meshdir``, else ``assetdir``, else the file's).
        autolimits: ``<compiler autolimits>``: a range given makes a joint limited.
        classes: Default class -> element kind -> attributes (inheritance resolved).
        sources: Spliced top elements of included files -> their file.
    """

    path: Path
    root: Any
    angle: float
    eulerseq: str
    meshdir: Path
    autolimits: bool
    classes: dict[str, dict[str, dict[str, str]]]
    sources: dict[Any, Path]

    def where(self, el: Any) -> str:
        """``<geom name="pad"> (line 12)``, with the included file it comes from."""
        name = el.get("name")
        label = f'<{el.tag} name="{name}">' if name else f"<{el.tag}>"
        line = getattr(el, "sourceline", None)
        node, source = el, None
        while node is not None and source is None:
            source = self.sources.get(node)
            node = node.getparent()
        place = f"line {line}" if line else ""
        if source is not None:
            place = f"{source.name}, {place}" if place else source.name
        return f"{label} ({place})" if place else label

    def error(self, el: Any, problem: str) -> MJCFError:
        """An :class:`~prehensile.errors.MJCFError` naming the file and element ``el``."""
        return MJCFError(self.path, f"{self.where(el)}: {problem}")

    def attributes(self, el: Any, kind: str, childclass: str | None = None) -> dict[str, str]:
        """The attributes of ``el`` (a ``kind`` element) with its default class's beneath.

        Raises:
            MJCFError: for an unknown class or an element with two orientations.
        """
        name = el.get("class") or childclass or "main"
        if name not in self.classes and name != "main":
            raise self.error(el, f'class "{name}" is not a <default> class of the file')
        out = dict(self.classes.get(name, {}).get(kind, {}))
        own = {k: v for k, v in el.attrib.items() if k != "class"}
        _check_orientations(self, el, own)
        merge(out, own)
        return out

    def floats(
        self, el: Any, attribute: str, text: str, count: int, at_most: bool = False
    ) -> list[float]:
        """The numbers of an attribute: exactly ``count`` (at most, if ``at_most``), finite.

        Raises:
            MJCFError: naming the element and attribute.
        """
        words = text.split()
        shown = text if len(text) <= _VALUE_SHOWN else text[:_VALUE_SHOWN] + "..."
        if len(words) > count or (not at_most and len(words) != count) or not words:
            need = f"at most {count}" if at_most else str(count)
            raise self.error(el, f'{attribute}="{shown}": expected {need} numbers')
        values = []
        for word in words:
            try:
                value = float(word)
            except ValueError:
                raise self.error(el, f'{attribute}="{shown}": "{word}" is not a number') from None
            if not math.isfinite(value):
                raise self.error(el, f'{attribute}="{shown}": {word} is not a finite number')
            values.append(value)
        return values

    def flag(self, el: Any, attributes: dict[str, str], name: str, default: str) -> str:
        """A ``true``/``false``/``auto`` attribute, checked."""
        value = attributes.get(name, default)
        if value not in ("true", "false", "auto"):
            raise self.error(el, f'{name}="{value}" is not true, false or auto')
        return value

    def limited(self, el: Any, attributes: dict[str, str], flag: str, range_name: str) -> bool:
        """Whether a range applies: ``flag`` true, or auto with a range given (autolimits).

        Raises:
            MJCFError: for auto with a range given but autolimits off (MuJoCo refuses it).
        """
        value = self.flag(el, attributes, flag, "auto")
        if value != "auto":
            return value == "true"
        if range_name in attributes and not self.autolimits:
            raise self.error(
                el, f'{range_name} is given but {flag} is auto and <compiler autolimits="false">'
            )
        return range_name in attributes

    def pose(self, el: Any, attributes: dict[str, str]) -> NDArray[np.float64]:
        """The 4 x 4 placement of ``pos`` and the orientation among ``attributes``."""
        T = np.eye(4)
        T[:3, :3] = self.rotation(el, attributes)
        if "pos" in attributes:
            T[:3, 3] = self.floats(el, "pos", attributes["pos"], 3)
        return T

    def rotation(self, el: Any, attributes: dict[str, str]) -> NDArray[np.float64]:
        """The rotation of the orientation among ``attributes`` (identity if none)."""
        given = [k for k in ORIENTATION if k in attributes]
        if not given:
            return np.eye(3)
        kind = given[0]
        text = attributes[kind]
        if kind == "quat":
            return quat_matrix(self._unit(el, kind, self.floats(el, kind, text, 4)))
        if kind == "axisangle":
            v = self.floats(el, kind, text, 4)
            return axis_angle(self._unit(el, kind, v[:3]), v[3] * self.angle)
        if kind == "euler":
            R = np.eye(3)
            for axis, angle in zip(self.eulerseq, self.floats(el, kind, text, 3), strict=True):
                turn = axis_angle(np.eye(3)["xyz".index(axis.lower())], angle * self.angle)
                R = R @ turn if axis.islower() else turn @ R
            return R
        if kind == "xyaxes":
            v = self.floats(el, kind, text, 6)
            x = self._unit(el, kind, v[:3])
            y = np.array(v[3:]) - x * float(np.dot(x, v[3:]))
            y = self._unit(el, kind, y)
            return np.column_stack([x, y, np.cross(x, y)])
        return quat_matrix(z_to_quat(self._unit(el, kind, self.floats(el, kind, text, 3))))

    def mesh_path(self, el: Any) -> Path | None:
        """The file a ``<mesh>`` asset names (a relative one in ``meshdir``); None without one.

        Raises:
            MJCFError: for an unknown class.
        """
        file = self.attributes(el, "mesh").get("file")
        if not file:
            return None
        return Path(file) if Path(file).is_absolute() else self.meshdir / file

    def _unit(self, el: Any, attribute: str, v: Any) -> NDArray[np.float64]:
        a = np.array(v, dtype=float)
        norm = float(np.linalg.norm(a))
        if norm < MIN_VECTOR_NORM:
            raise self.error(el, f"{attribute}: a zero vector gives no orientation")
        return a / norm


def read_document(path: Path) -> MjcfDocument:
    """Parse an MJCF file: includes spliced, compiler settings and default classes read.

    Raises:
        MJCFError: for XML that is not well-formed, a root other than ``<mujoco>``, an include
            whose file is missing or included twice, or a compiler setting not understood.
    """
    root = _parse(path, path)
    sources: dict[Any, Path] = {}
    _splice_includes(path, root, {path}, sources, 0)
    doc = MjcfDocument(path, root, math.pi / 180.0, "xyz", path.parent, True, {}, sources)
    for compiler in root.iterfind("compiler"):
        _read_compiler(doc, compiler)
    for top in root.iterfind("default"):
        _read_class(doc, top, {}, top.get("class", "main"))
    return doc


def mesh_files(path: str | Path) -> list[Path]:
    """The existing mesh files an MJCF file's ``<mesh>`` assets name, includes spliced.

    Found as :func:`prehensile.hands.mjcf.read_mjcf` finds them (:meth:`MjcfDocument.mesh_path`),
    nothing else checked: a cheap look for a caller that must not write over them.

    Returns:
        The mesh files, resolved; empty for a file that is not a readable MJCF document.
    """
    try:
        file = Path(path).resolve(strict=True)
        if not file.is_file():  # never open a FIFO or a folder
            return []
        doc = read_document(file)
    except (OSError, RuntimeError, MJCFError):  # RuntimeError: a link loop (Python 3.11)
        return []
    out = []
    for el in doc.root.iterfind("asset/mesh"):
        try:
            mesh = doc.mesh_path(el)
        except MJCFError:
            continue
        if mesh is not None and mesh.is_file():
            out.append(mesh.resolve())
    return out


def merge(base: dict[str, str], new: dict[str, str]) -> None:
    """Attributes ``new`` over ``base``; an orientation in ``new`` replaces ``base``'s whole."""
    if any(k in new for k in ORIENTATION):
        for k in ORIENTATION:
            base.pop(k, None)
    base.update(new)


def quat_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_angle(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """The rotation by ``angle`` (rad) about a unit axis (through a unit quaternion)."""
    s = math.sin(angle / 2.0)
    return quat_matrix(np.array([math.cos(angle / 2.0), *(s * axis)]))


def z_to_quat(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest rotation taking +z to the unit vector ``z``, as MuJoCo's ``z2quat``.

    Opposite to +z, it is the half turn about x.
    """
    axis = np.cross([0.0, 0.0, 1.0], z)
    s = float(np.linalg.norm(axis))
    axis = np.array([1.0, 0.0, 0.0]) if s < Z_PARALLEL else axis / s
    angle = math.atan2(s, float(z[2]))
    return np.array([math.cos(angle / 2.0), *(math.sin(angle / 2.0) * axis)])


def _check_orientations(doc: MjcfDocument, el: Any, attributes: dict[str, str]) -> None:
    given = [k for k in ORIENTATION if k in attributes]
    if len(given) > 1:
        raise doc.error(el, f"gives two orientations ({', '.join(given)}); give one")


def _parse(path: Path, main: Path, at: Any = None) -> Any:
    try:
        tree = etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except OSError as exc:
        raise MJCFError(main, f"cannot read {path}: {exc}") from None
    except etree.XMLSyntaxError as exc:
        where = f" (included from line {at.sourceline})" if at is not None else ""
        raise MJCFError(main, f"{path.name}{where} is not well-formed XML: {exc.msg}") from None
    root = tree.getroot()
    if root.tag != "mujoco":
        raise MJCFError(main, f"{path.name}: the root element is <{root.tag}>, expected <mujoco>")
    return root


def _splice_includes(
    main: Path, root: Any, seen: set[Path], sources: dict[Any, Path], depth: int
) -> None:
    """Replace each ``<include file>`` below ``root`` by the children of that file's root."""
    for include in list(root.iter("include")):
        line = include.sourceline
        file = include.get("file")
        if not file:
            raise MJCFError(main, f"<include> (line {line}) has no file attribute")
        target = Path(file) if Path(file).is_absolute() else main.parent / file
        if not target.is_file():
            raise MJCFError(main, f'<include file="{file}"> (line {line}): {target} not found')
        target = target.resolve()
        if target in seen or depth >= MAX_INCLUDE_DEPTH:
            raise MJCFError(
                main, f'<include file="{file}"> (line {line}): {target.name} is included twice'
            )
        seen.add(target)
        sub = _parse(target, main, include)
        _splice_includes(main, sub, seen, sources, depth + 1)
        parent = include.getparent()
        index = list(parent).index(include)
        parent.remove(include)
        for k, child in enumerate(list(sub)):
            parent.insert(index + k, child)
            sources.setdefault(child, target)


def _read_compiler(doc: MjcfDocument, el: Any) -> None:
    angle = el.get("angle")
    if angle is not None:
        if angle not in ("degree", "radian"):
            raise doc.error(el, f'angle="{angle}" is neither degree nor radian')
        doc.angle = math.pi / 180.0 if angle == "degree" else 1.0
    seq = el.get("eulerseq")
    if seq is not None:
        if len(seq) != 3 or any(c not in "xyzXYZ" for c in seq):
            raise doc.error(el, f'eulerseq="{seq}" is not three of x, y, z, X, Y, Z')
        doc.eulerseq = seq
    folder = el.get("meshdir") or el.get("assetdir")
    if folder is not None:
        doc.meshdir = Path(folder) if Path(folder).is_absolute() else doc.path.parent / folder
    autolimits = el.get("autolimits")
    if autolimits is not None:
        if autolimits not in ("true", "false"):
            raise doc.error(el, f'autolimits="{autolimits}" is neither true nor false')
        doc.autolimits = autolimits == "true"
    if el.get("coordinate", "local") != "local":
        raise doc.error(el, 'coordinate="global" is not supported (MuJoCo removed it too)')


def _read_class(doc: MjcfDocument, el: Any, parent: dict[str, dict[str, str]], name: str) -> None:
    """Class ``name`` of a ``<default>`` element: its parent's attributes, its own on top."""
    if name in doc.classes and name != "main":
        raise doc.error(el, f'default class "{name}" is defined twice')
    attributes = {kind: dict(values) for kind, values in parent.items()}
    for old_kind, values in doc.classes.get(name, {}).items():  # a second top-level <default>
        merge(attributes.setdefault(old_kind, {}), values)
    for child in el:
        if child.tag == "default":
            continue
        kind = "actuator" if child.tag in ACTUATORS else str(child.tag)
        own = dict(child.attrib)
        _check_orientations(doc, child, own)
        merge(attributes.setdefault(kind, {}), own)
    doc.classes[name] = attributes
    for child in el.iterfind("default"):
        sub = child.get("class")
        if not sub:
            raise doc.error(child, "a nested <default> needs a class name")
        _read_class(doc, child, attributes, sub)
