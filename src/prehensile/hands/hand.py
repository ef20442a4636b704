"""Robot hands from URDF, on Pinocchio, and the contact Jacobian J of a grasp.

A :class:`Hand` is a Pinocchio model of a URDF plus a linear *coupling* from the hand's
actuated DoF z to the full joint vector,

    q_full = S z + offset,

so that the contact Jacobian is taken with respect to the actuated DoF: J = J_full S. URDF
``<mimic>`` tags make S: Pinocchio builds the model with every mimic joint as an ordinary
joint, and the coupling (chains of mimics resolved) ties it to its leader. This loads
hands whose mimic leader comes later in the kinematic tree, which Pinocchio's own mimic
support refuses. A user may give any S (a synergy matrix) instead.

Every joint of a hand has one DoF (revolute, prismatic or continuous). S has one row per
joint, in the model's joint order, acting in the joints' tangent space: for a continuous joint
(two configuration entries in Pinocchio) the row is its angle, and q_full is
``pin.integrate(model, pin.neutral(model), S z + offset)``.

URDF files are checked before Pinocchio sees them: well-formed XML, a connected tree of
named links and joints, limits on revolute and prismatic joints, mimic leaders that exist,
every mesh file found, then yourdfpy's own validation. Each problem raises
:class:`~prehensile.errors.URDFError` naming the file and the element.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yourdfpy
from lxml import etree
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    ConfigurationError,
    HandNotFoundError,
    InvalidInputError,
    NameNotFoundError,
    URDFError,
)
from ..model.contact import ROTATION_TOL, Contact, is_rotation
from ..model.grasp import Grasp
from ..model.grasp_matrix import (
    as_origin,
    contact_dimension,
    grasp_matrix,
    point_grasp_matrix,
)
from ..model.internal_forces import RANK_RTOL, Stiffness
from .catalogue import HANDS, HandSpec, package_dirs, spec_urdf_path

#: Joint values may pass their limits by this much (rad or m) and still count as inside.
LIMIT_TOL = 1e-9


_EMPTY = np.zeros((0, 0))
_ONE = np.ones(1)  # the homogeneous coordinate appended to stacked contact points

_LAYOUT_CACHE = 256  # contact sets (dimension, links, models) whose layout a Hand keeps

_MOVABLE = ("revolute", "prismatic", "continuous")
_JOINT_TYPES = (*_MOVABLE, "fixed", "floating", "planar")
_URDF_SUFFIXES = (".urdf", ".xml")


# ====================================================================== URDF reading


@dataclasses.dataclass(frozen=True)
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None  # (leader, multiplier, offset)


@dataclasses.dataclass
class _Urdf:
    """A checked URDF: its XML tree and the facts the hand needs."""

    path: Path
    root: Any  # lxml Element of <robot>
    links: dict[str, Any]  # name -> <link> element
    joints: dict[str, _Joint]
    root_link: str
    meshes: dict[str, str]  # filename as written -> resolved absolute path


def _read_urdf(path: str | Path, extra_package_dirs: Sequence[str | Path] = ()) -> _Urdf:
    """Read and check a URDF file (structure, limits, mimics, meshes, yourdfpy validation).

    Args:
        path: The URDF file.
        extra_package_dirs: Folders searched for ``package://NAME/...`` meshes before
            example-robot-data's ``share`` folder.

    Raises:
        URDFError: naming the file and the offending element.
    """
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise URDFError(path, "file not found")
    try:
        tree = etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise URDFError(path, f"not well-formed XML: {exc.msg}") from None
    root = tree.getroot()
    if root.tag != "robot":
        raise URDFError(path, f"the root element is <{root.tag}>, expected <robot>")
    links = _read_links(path, root)
    joints = _read_joints(path, root, links)
    root_link = _check_tree(path, links, joints)
    _check_mimics(path, joints)
    dirs = [Path(d) for d in extra_package_dirs] + package_dirs()
    meshes = _resolve_meshes(path, links, dirs)
    _yourdfpy_validate(path)
    return _Urdf(path, root, links, joints, root_link, meshes)


def _where(element: Any) -> str:
    line = getattr(element, "sourceline", None)
    return f" (line {line})" if line else ""


def _read_links(path: Path, root: Any) -> dict[str, Any]:
    links: dict[str, Any] = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise URDFError(path, f"a <link>{_where(el)} has no name")
        if name in links:
            raise URDFError(path, f'link "{name}"{_where(el)} is defined twice')
        links[name] = el
    if not links:
        raise URDFError(path, "the robot has no <link>")
    return links


def _read_joints(path: Path, root: Any, links: Mapping[str, Any]) -> dict[str, _Joint]:
    joints: dict[str, _Joint] = {}
    for el in root.findall("joint"):
        name = el.get("name")
        if not name:
            raise URDFError(path, f"a <joint>{_where(el)} has no name")
        if name in joints:
            raise URDFError(path, f'joint "{name}"{_where(el)} is defined twice')
        kind = el.get("type")
        if kind not in _JOINT_TYPES:
            raise URDFError(
                path,
                f'joint "{name}"{_where(el)}: type "{kind}" is not one of {list(_JOINT_TYPES)}',
            )
        if kind not in (*_MOVABLE, "fixed"):
            raise URDFError(
                path,
                f'joint "{name}"{_where(el)}: a hand joint must be revolute, prismatic, '
                f'continuous or fixed, not "{kind}"',
            )
        ends = {}
        for end in ("parent", "child"):
            sub = el.find(end)
            link = sub.get("link") if sub is not None else None
            if not link:
                raise URDFError(path, f'joint "{name}"{_where(el)} has no <{end} link="...">')
            if link not in links:
                raise URDFError(
                    path, f'joint "{name}"{_where(el)}: {end} link "{link}" is not defined'
                )
            ends[end] = link
        lower, upper = -math.inf, math.inf
        if kind in ("revolute", "prismatic"):
            limit = el.find("limit")
            if limit is None:
                raise URDFError(path, f'joint "{name}"{_where(el)} ({kind}) has no <limit>')
            lower = _float(path, limit.get("lower", "0"), f'joint "{name}" <limit lower>')
            upper = _float(path, limit.get("upper", "0"), f'joint "{name}" <limit upper>')
            if not lower <= upper:
                raise URDFError(
                    path, f'joint "{name}"{_where(el)}: limit lower {lower} > upper {upper}'
                )
        mimic = None
        mel = el.find("mimic")
        if mel is not None:
            leader = mel.get("joint")
            if not leader:
                raise URDFError(path, f'joint "{name}"{_where(mel)}: <mimic> has no joint')
            mult = _float(path, mel.get("multiplier", "1"), f'joint "{name}" <mimic multiplier>')
            off = _float(path, mel.get("offset", "0"), f'joint "{name}" <mimic offset>')
            mimic = (leader, mult, off)
        joints[name] = _Joint(name, kind, ends["parent"], ends["child"], lower, upper, mimic)
    return joints


def _float(path: Path, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise URDFError(path, f'{what} = "{text}" is not a number') from None
    if math.isnan(value):
        raise URDFError(path, f"{what} is NaN")
    return value


def _check_tree(path: Path, links: Mapping[str, Any], joints: Mapping[str, _Joint]) -> str:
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


def _check_mimics(path: Path, joints: Mapping[str, _Joint]) -> None:
    for j in joints.values():
        if j.mimic is None:
            continue
        if j.type not in _MOVABLE:
            raise URDFError(path, f'joint "{j.name}" is {j.type} and cannot mimic another')
        leader = joints.get(j.mimic[0])
        if leader is None:
            raise URDFError(
                path,
                f'joint "{j.name}": <mimic joint="{j.mimic[0]}"> names a joint that is not '
                f"defined; joints: {', '.join(joints)}",
            )
        if leader.type not in _MOVABLE:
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
                if not filename:
                    raise URDFError(
                        path, f'link "{link_name}"{_where(el)}: {kind} <mesh> has no filename'
                    )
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
                found[filename] = str(hit)
    return found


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


def _yourdfpy_validate(path: Path) -> None:
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as exc:  # yourdfpy raises bare ValueError/KeyError/AttributeError
        raise URDFError(path, f"yourdfpy cannot read it: {exc}") from None
    errors: list[Any] = []

    def collect(errs: list[Any]) -> bool:
        errors.extend(errs)
        return not errs

    if not urdf.validate(validation_fn=collect):
        raise URDFError(path, "yourdfpy validation failed: " + "; ".join(map(str, errors)))


def _subtree(urdf: _Urdf, root_link: str) -> _Urdf:
    """The part of ``urdf`` below ``root_link`` (whose frame becomes the base frame)."""
    if root_link not in urdf.links:
        raise NameNotFoundError("link", root_link, list(urdf.links), str(urdf.path))
    children: dict[str, list[_Joint]] = {}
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
                f'"{root_link}"',
            )
    root = etree.Element("robot", name=f"{urdf.root.get('name', 'robot')}_{root_link}")
    for el in urdf.root:
        tag = el.tag
        if (
            tag == "material"
            or (tag == "link" and el.get("name") in keep_links)
            or (tag == "joint" and el.get("name") in keep_joints)
        ):
            root.append(_copy(el))
    links = {name: el for name, el in urdf.links.items() if name in keep_links}
    joints = {name: j for name, j in urdf.joints.items() if name in keep_joints}
    return _Urdf(urdf.path, root, links, joints, root_link, urdf.meshes)


def _copy(el: Any) -> Any:
    return etree.fromstring(etree.tostring(el))


def _pinocchio_xml(urdf: _Urdf) -> str:
    """The URDF text Pinocchio gets: no <mimic> tags, mesh paths made absolute."""
    root = _copy(urdf.root)
    for mimic in root.iterfind("joint/mimic"):
        mimic.getparent().remove(mimic)
    for mesh in root.iter("mesh"):
        resolved = urdf.meshes.get(mesh.get("filename", ""))
        if resolved is not None:
            mesh.set("filename", resolved)
    return str(etree.tostring(root, encoding="unicode"))


# ====================================================================== coupling


def _mimic_coupling(
    urdf: _Urdf, names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[str]]:
    """S, offset and actuated joint names from the URDF's mimic tags (chains resolved)."""
    actuated = [n for n in names if urdf.joints[n].mimic is None]
    col = {n: i for i, n in enumerate(actuated)}
    S = np.zeros((len(names), len(actuated)))
    offset = np.zeros(len(names))
    for row, name in enumerate(names):
        mult, off = 1.0, 0.0
        while (mimic := urdf.joints[name].mimic) is not None:
            # q_name = k q_leader + c, so the chain composes as mult (k q + c) + off.
            leader, k, c = mimic
            off += mult * c
            mult *= k
            name = leader
        S[row, col[name]] = mult
        offset[row] = off
    return S, offset, actuated


def _derived_limits(
    S: NDArray[np.float64],
    offset: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    names: Sequence[str],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Box limits on z implied by the joints that depend on exactly one actuated DoF.

    Returns the box and the rows (joints) that mix several DoF, whose limits are checked
    on q_full instead.
    """
    k = S.shape[1]
    lo, hi = np.full(k, -np.inf), np.full(k, np.inf)
    nonzero = S != 0
    for row in np.flatnonzero(nonzero.sum(axis=1) == 1):
        col = int(np.flatnonzero(nonzero[row])[0])
        a, b = (lower[row] - offset[row]) / S[row, col], (upper[row] - offset[row]) / S[row, col]
        lo[col] = max(lo[col], min(a, b))
        hi[col] = min(hi[col], max(a, b))
    for col in range(k):
        if lo[col] > hi[col] + LIMIT_TOL:
            raise InvalidInputError(
                f'the coupling leaves no admissible value of "{names[col]}": the joints it '
                f"drives need {lo[col]:.6g} <= q <= {hi[col]:.6g}"
            )
    mixed = np.flatnonzero(nonzero.sum(axis=1) > 1)
    return lo, hi, mixed


# ====================================================================== the hand


@dataclasses.dataclass(frozen=True)
class _Layout:
    """What the Jacobian of a contact set needs that depends only on its shape.

    The shape: the contacts' dimension, links and models (the key of ``Hand._layouts``).

    Attributes:
        mask: 3 nc x nv, 1.0 where a joint moves the link of the contact of that row (each
            contact's support mask, repeated for its three point-velocity rows).
        points: Every contact is a point contact with friction.
        m: Number of force components (rows of J).
    """

    mask: NDArray[np.float64]
    points: bool
    m: int


class Hand:
    """A robot hand: a Pinocchio model, its coupling and its fingertip links.

    Build one with :func:`load_hand`. A Hand keeps one ``pin.Data`` for its computations,
    so one Hand must not be used from two threads at once (load one per thread).

    Attributes:
        name: The hand's name (catalogue name, or the URDF file's stem).
        urdf_path: The URDF file the hand was loaded from.
        model: The Pinocchio model (mimic joints as ordinary joints; placed at ``base``).
        joint_names: Names of the actuated DoF, in the order of ``q``.
        full_joint_names: Names of all the model's joints, in the order of S's rows.
        coupling: S, (number of joints) x nq: q_full = S q + offset, in tangent space.
        offset: The coupling's offset, one entry per joint.
        lower: Lower limits of the actuated DoF (implied by the joints they drive).
        upper: Upper limits of the actuated DoF.
        full_lower: Lower limit of every joint (a row of S); -inf for continuous joints.
        full_upper: Upper limit of every joint.
        mixed_rows: Joints (rows of S) driven by more than one DoF: their limits are not in
            ``lower``/``upper`` and are checked on q_full instead.
        fingertips: Names of the fingertip links.
        closing_direction: Direction in q that closes the hand (None if unknown).
        base: 4 x 4 placement of the hand's root link in the world frame.
        links: Names of all the hand's links.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        urdf_path: Path,
        pinocchio_xml: str,
        coupling: NDArray[np.float64],
        offset: NDArray[np.float64],
        joint_names: Sequence[str],
        full_lower: NDArray[np.float64],
        full_upper: NDArray[np.float64],
        fingertips: Sequence[str],
        closing_direction: NDArray[np.float64] | None,
        base: NDArray[np.float64],
    ) -> None:
        self.name = name
        self.urdf_path = urdf_path
        self.model = model
        self.data = model.createData()
        self._xml = pinocchio_xml
        self.full_joint_names: tuple[str, ...] = tuple(model.names[1:])
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        self.coupling = _frozen(coupling)
        self.offset = _frozen(offset)
        self.base = _frozen(base)
        self.full_lower = self._full_lower = _frozen(full_lower)
        self.full_upper = self._full_upper = _frozen(full_upper)
        lo, hi, self._mixed_rows = _derived_limits(
            coupling, offset, full_lower, full_upper, self.joint_names
        )
        self.lower, self.upper = _frozen(lo), _frozen(hi)
        big = np.finfo(float).max
        self._shape = (len(self.joint_names),)
        self._mixed_rows.setflags(write=False)
        self.mixed_rows = self._mixed_rows
        self._mixed = bool(self._mixed_rows.size)
        self._finite = (np.full(self._shape, -big), np.full(self._shape, big))
        self._bounds = (
            np.where(np.isfinite(lo), lo - LIMIT_TOL, -big),
            np.where(np.isfinite(hi), hi + LIMIT_TOL, big),
        )
        self._frame_ids: dict[str, int] = {
            f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY
        }
        self.links: tuple[str, ...] = tuple(self._frame_ids)
        for tip in fingertips:
            self.frame_id(tip)
        self.fingertips: tuple[str, ...] = tuple(fingertips)
        self.closing_direction = None if closing_direction is None else _frozen(closing_direction)
        # The fast paths: all joints with nq = nv (no continuous joint), S = I, offset = 0.
        self._linear = model.nq == model.nv
        self._identity = (
            coupling.shape[0] == coupling.shape[1]
            and bool(np.array_equal(coupling, np.eye(coupling.shape[0])))
            and not offset.any()
        )
        self._q0 = pin.neutral(model)
        self._neutral = self._find_neutral()
        self._support = _support_masks(model)
        # Layouts of the contact sets seen, by (dimension, (link, model) ...).
        self._layouts: dict[tuple[Any, ...], _Layout] = {}

    # ----------------------------------------------------------------- configuration
    @property
    def nq(self) -> int:
        """Number of actuated DoF (the length of ``q``)."""
        return int(self.coupling.shape[1])

    def neutral(self) -> NDArray[np.float64]:
        """A configuration inside the limits: mid-range where both limits are finite, else 0.

        Raises:
            ConfigurationError: if the coupling admits no such point (a user coupling whose
                mixed joints exclude every candidate); pass an explicit q instead.
        """
        if self._neutral is None:
            raise ConfigurationError(
                f'hand "{self.name}": no neutral configuration satisfies the joint limits '
                "through this coupling; give q explicitly"
            )
        return self._neutral.copy()

    def _find_neutral(self) -> NDArray[np.float64] | None:
        lo, hi = self.lower, self.upper
        both = np.isfinite(lo) & np.isfinite(hi)
        mid = np.clip(0.0, lo, hi)
        mid[both] = 0.5 * (lo[both] + hi[both])
        candidates = [mid]
        if self._mixed_rows.size:
            # Aim the joints at the middle of their own ranges, then stay in the box.
            lo_f, hi_f = self._full_lower, self._full_upper
            target = np.where(np.isfinite(lo_f) & np.isfinite(hi_f), 0.5 * (lo_f + hi_f), 0.0)
            z = np.linalg.lstsq(self.coupling, target - self.offset, rcond=None)[0]
            candidates.append(np.clip(z, lo, hi))
        for z in candidates:
            if self._limit_violation(z) is None:
                return z
        return None

    def _limit_violation(self, z: NDArray[np.float64]) -> str | None:
        bad = np.flatnonzero((z < self.lower - LIMIT_TOL) | (z > self.upper + LIMIT_TOL))
        if bad.size:
            i = int(bad[0])
            return (
                f'q[{i}] ("{self.joint_names[i]}") = {z[i]:.6g} is outside its limits '
                f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]"
            )
        if self._mixed_rows.size:
            rows = self._mixed_rows
            v = self.coupling[rows] @ z + self.offset[rows]
            out = (v < self._full_lower[rows] - LIMIT_TOL) | (
                v > self._full_upper[rows] + LIMIT_TOL
            )
            if out.any():
                k = int(np.flatnonzero(out)[0])
                r = int(rows[k])
                return (
                    f'joint "{self.full_joint_names[r]}" = {v[k]:.6g} (through the coupling) is '
                    f"outside its limits [{self._full_lower[r]:.6g}, {self._full_upper[r]:.6g}]"
                )
        return None

    def check_configuration(self, q: ArrayLike, check_limits: bool = True) -> NDArray[np.float64]:
        """``q`` as a float vector, checked: length nq, finite, inside the limits.

        Args:
            q: Actuated configuration, one entry per name in ``joint_names``.
            check_limits: If False, values outside the joint limits are accepted (for
                analysing configurations a URDF's limits exclude).

        Raises:
            ConfigurationError: naming the entry, its joint, its value and its limits.
        """
        try:
            z = np.array(q, dtype=float)
        except (TypeError, ValueError):
            raise ConfigurationError(f"q is not a vector of numbers: {q!r}") from None
        if z.shape != self._shape:
            raise ConfigurationError(
                f'q has shape {z.shape}; hand "{self.name}" has {self.nq} actuated DoF: '
                f"{', '.join(self.joint_names)}"
            )
        # One pass for the common case: NaN and ±inf fail these bounds, as do values outside
        # the (tolerance-widened) limits; the slow path below says which.
        lo, hi = self._bounds if check_limits else self._finite
        inside = np.count_nonzero((lo <= z) & (z <= hi)) == z.size
        if inside and not (check_limits and self._mixed):
            return z
        if not np.isfinite(z).all():
            i = int(np.flatnonzero(~np.isfinite(z))[0])
            raise ConfigurationError(f'q[{i}] ("{self.joint_names[i]}") = {z[i]} is not finite')
        if check_limits:
            problem = self._limit_violation(z)
            if problem is not None:
                raise ConfigurationError(
                    f'hand "{self.name}": {problem}; pass check_limits=False to analyse it anyway'
                )
        return z

    def q_full(self, q: ArrayLike) -> NDArray[np.float64]:
        """The Pinocchio configuration (length ``model.nq``) of actuated configuration q.

        q_full = S q + offset in tangent coordinates, integrated from ``pin.neutral`` (a
        continuous joint's angle becomes its (cos, sin) pair). Limits are not checked.
        """
        return self._q_full(self.check_configuration(q, check_limits=False))

    def _q_full(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._identity:
            return z
        v = self.coupling @ z + self.offset
        return v if self._linear else np.asarray(pin.integrate(self.model, self._q0, v))

    # ----------------------------------------------------------------- kinematics
    def frame_id(self, link: str | None) -> int:
        """Pinocchio frame index of a link.

        Raises:
            NameNotFoundError: if ``link`` is not one of the hand's links.
        """
        fid = self._frame_ids.get(link) if link is not None else None
        if fid is None:
            raise NameNotFoundError(
                "link", str(link), list(self.links), f'hand "{self.name}" ({self.urdf_path})'
            )
        return fid

    def link_placement(
        self, q: ArrayLike, link: str, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """World placement of a link's frame at configuration q, as a 4 x 4 matrix.

        Raises:
            ConfigurationError: for a bad q (limits only if ``check_limits``).
            NameNotFoundError: if ``link`` is not a link of the hand.
        """
        return self.link_placements(q, [link], check_limits)[link]

    def link_placements(
        self, q: ArrayLike, links: Iterable[str] | None = None, check_limits: bool = True
    ) -> dict[str, NDArray[np.float64]]:
        """World placements (4 x 4) of several links (default: all) at configuration q.

        Raises:
            ConfigurationError: for a bad q (limits only if ``check_limits``).
            NameNotFoundError: for a name that is not a link of the hand.
        """
        fids = {link: self.frame_id(link) for link in (self.links if links is None else links)}
        z = self.check_configuration(q, check_limits)
        pin.forwardKinematics(self.model, self.data, self._q_full(z))
        return {
            link: np.array(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)
            for link, fid in fids.items()
        }

    def contact_jacobian(
        self, q: ArrayLike, contacts: Sequence[Contact], check_limits: bool = True
    ) -> NDArray[np.float64]:
        """The hand Jacobian J (m x nq) of a contact set, w.r.t. the actuated DoF.

        Rows match the columns of G (Eq. 7): for a contact on link L at world point c,
        J_c = Jv − S(c − o_L) Jω is the velocity of the point of L at c, with [Jv; Jω] the
        frame Jacobian of L in LOCAL_WORLD_ALIGNED and o_L its origin. It is computed from
        L's WORLD-frame Jacobian, the same twist taken at the world origin, as Jv − S(c) Jω:
        one Pinocchio call per contact instead of two. A point contact with friction takes
        the three rows of J_c, a frictionless one nᵀJ_c, a soft finger adds the angular
        velocity about the normal nᵀJω. Planar (2-D) contacts lie in the world x-y plane
        (z = 0) and take the rows vx, vy (or nᵀ(vx, vy)).

        Args:
            q: Actuated configuration (``joint_names`` order).
            contacts: The contacts; each ``link`` must be one of the hand's links.
            check_limits: If False, a q outside the joint limits is accepted.

        Raises:
            ConfigurationError: for a bad q.
            NameNotFoundError: for a contact whose link is not a link of the hand.
            ContactError: for an empty or mixed (planar and 3-D) contact set.
        """
        return self._matrices(q, tuple(contacts), check_limits, None, with_G=False)[0]

    def grasp(
        self,
        q: ArrayLike,
        contacts: Sequence[Contact],
        object_origin: ArrayLike | None = None,
        stiffness: ArrayLike | Stiffness | None = None,
        check_limits: bool = True,
        obj: Any = None,
    ) -> Grasp:
        """The grasp of these contacts by the hand at configuration q.

        Args:
            q: Actuated configuration (``joint_names`` order).
            contacts: The contacts; each ``link`` must be one of the hand's links.
            object_origin: Point wrenches are taken about (world frame); the origin if None.
            stiffness: m x m K or a :class:`~prehensile.Stiffness` (isotropic if None).
            check_limits: If False, a q outside the joint limits is analysed anyway.
            obj: The grasped object's geometry, kept on the Grasp for reports.

        Returns:
            A :class:`~prehensile.Grasp` with G, J (see :meth:`contact_jacobian`), K and E
            (Eq. 10), and ``hand``, ``q``, ``obj`` set.

        Raises:
            ConfigurationError: for a bad q.
            NameNotFoundError: for a contact whose link is not a link of the hand.
            ContactError: for an empty or mixed (planar and 3-D) contact set.
        """
        contacts = tuple(contacts)
        kin = self._kinematics(q, contacts, check_limits)
        J, G, z, origin = self._assemble(contacts, kin, object_origin, with_G=True)
        z.setflags(write=False)
        # G and J are d x m and m x nq and finite here (a checked q, checked contacts).
        return Grasp.from_checked(
            contacts, G, J, stiffness, origin, RANK_RTOL, hand=self, q=z, obj=obj
        )

    def _kinematics(
        self, q: ArrayLike, contacts: tuple[Contact, ...], check_limits: bool
    ) -> tuple[_Layout, NDArray[np.float64], int, int, NDArray[np.float64], Any]:
        """What J and G of a contact set need at q, checked.

        Returns the set's layout, its points (stacked, then a 1), their number and dimension,
        the checked q, and the joint twists at q (Pinocchio's WORLD-frame ``data.J``, 6 x nv).
        """
        points = [c.position for c in contacts]
        points.append(_ONE)
        r1 = np.concatenate(points)  # the points stacked, and a 1 (homogeneous coordinates)
        nc = len(contacts)
        size = r1.size - 1
        dim = 3 if size == 3 * nc else 2 if size == 2 * nc else contact_dimension(contacts)
        # the dimension is part of the key: it sets the number of force components
        key = (dim, *[(c.link, c.model) for c in contacts])
        layout = self._layouts.get(key)
        if layout is None:
            layout = self._layout(key, contacts)  # checks the links and the dimensions
        z = self.check_configuration(q, check_limits)
        pin.computeJointJacobians(self.model, self.data, self._q_full(z))
        Jw = self.data.J
        if Jw.ndim != 2:
            Jw = np.reshape(Jw, (6, self.model.nv))  # a one-joint model's data.J is a 6-vector
        return layout, r1, nc, dim, z, Jw

    def _matrices(
        self,
        q: ArrayLike,
        contacts: tuple[Contact, ...],
        check_limits: bool,
        object_origin: ArrayLike | None,
        with_G: bool,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """J w.r.t. the actuated DoF, G (Eq. 7, if with_G), the checked q and the origin."""
        kin = self._kinematics(q, contacts, check_limits)
        return self._assemble(contacts, kin, object_origin, with_G)

    def _assemble(
        self,
        contacts: tuple[Contact, ...],
        kin: tuple[_Layout, NDArray[np.float64], int, int, NDArray[np.float64], Any],
        object_origin: ArrayLike | None,
        with_G: bool,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`_matrices` from the :meth:`_kinematics` of the contact set at q."""
        layout, r1, nc, dim, z, Jw = kin
        # data.J is the WORLD-frame Jacobian of every joint at once: column k is joint k's twist
        # taken at the world origin. That of a link is the same columns, restricted to the
        # joints that move it (its frame's support mask), the WORLD-frame Jacobian [Jv; Jω]
        # getFrameJacobian would return. Jv is the velocity of the link's point passing through
        # the world origin, so that of its point at c is Jv + ω × c = (Jv − S(c) Jω) q̇
        # (J_c = Jv − S(c − o_L) Jω in LOCAL_WORLD_ALIGNED). For all contacts at once that is
        # G0ᵀ Jw with G0 the grasp matrix of point contacts about the world origin (rows
        # [I, −S(c_i)] of G0ᵀ, S(c)ᵀ = −S(c)), masked: compiled in 3-D, one product in the plane.
        Jc = np.empty((3 * nc, Jw.shape[1]))  # the point velocity rows of every contact
        if dim == 3:
            G0 = np.empty((6, 3 * nc))
            _kernels().point_contacts(Jw, r1, layout.mask, Jc, G0)
        else:  # planar contacts lie in the z = 0 plane
            G0 = point_grasp_matrix(np.hstack([r1[:-1].reshape(nc, 2), np.zeros((nc, 1))]))
            np.dot(G0.T, Jw, out=Jc)
            Jc *= layout.mask
        G = _EMPTY
        if layout.points and dim == 3:
            J = Jc
            if object_origin is None:
                origin = np.zeros(3)
                G = G0
            else:
                origin = as_origin(object_origin, 3)
                if with_G:
                    G = point_grasp_matrix(r1[:-1].reshape(nc, 3) - origin)
        else:
            origin = as_origin(object_origin, dim)
            if with_G:
                G = grasp_matrix(contacts, origin)
            J = self._rows(contacts, Jc, Jw, layout, dim)
        if not self._identity:
            J = J @ self.coupling
        return J, G, z, origin

    def _rows(
        self,
        contacts: tuple[Contact, ...],
        Jc: NDArray[np.float64],
        Jw: NDArray[np.float64],
        layout: _Layout,
        dim: int,
    ) -> NDArray[np.float64]:
        """J's rows of a contact set that is not all 3-D point contacts with friction."""
        J = np.empty((layout.m, Jc.shape[1]))
        row = 0
        for i, c in enumerate(contacts):
            rows = Jc[3 * i : 3 * i + dim]
            if c.model == "frictionless":
                J[row] = c.normal @ rows
            else:
                J[row : row + dim] = rows
                if c.model == "soft_finger":
                    J[row + 3] = (c.normal @ Jw[3:]) * layout.mask[3 * i]
            row += c.n_components
        return J

    def _layout(self, key: tuple[Any, ...], contacts: tuple[Contact, ...]) -> _Layout:
        """The contact set's :class:`_Layout`, made and kept (links checked here)."""
        contact_dimension(contacts)  # ContactError for an empty or a mixed set
        fids = [self.frame_id(c.link) for c in contacts]  # NameNotFoundError for the culprit
        mask = np.repeat(self._support[fids], 3, axis=0)
        mask.setflags(write=False)
        layout = _Layout(
            mask,
            all(c.model == "point_with_friction" for c in contacts),
            sum(c.n_components for c in contacts),
        )
        if len(self._layouts) >= _LAYOUT_CACHE:
            self._layouts.clear()
        return self._layouts.setdefault(key, layout)

    # ----------------------------------------------------------------- geometry
    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Pinocchio visual geometry (meshes resolved), placed like the model."""
        return pin.buildGeomFromUrdfString(self.model, self._xml, pin.GeometryType.VISUAL)

    @cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Pinocchio collision geometry (meshes resolved), placed like the model."""
        return pin.buildGeomFromUrdfString(self.model, self._xml, pin.GeometryType.COLLISION)

    def find_contacts(self, q: ArrayLike, obj: Any, **options: Any) -> Any:
        """The contacts of this hand at q with an object.

        Same as :func:`prehensile.find_contacts` ``(self, q, obj, **options)``, which
        documents the options (tolerance, links, friction, model, all_links, ...).

        Returns:
            A :class:`~prehensile.ContactReport`; its ``contacts`` feed :meth:`grasp`.
        """
        from .contact_detection import find_contacts

        return find_contacts(self, q, obj, **options)

    def close(self, q_open: ArrayLike, obj: Any, **options: Any) -> Any:
        """Close this hand from q_open until it touches an object (auto-grasp).

        Same as :func:`prehensile.close_hand` ``(self, q_open, obj, **options)``, which
        documents the options (direction, tolerance, max_iterations, ...).

        Returns:
            A :class:`~prehensile.CloseResult`: q at first contact, the contacts, and which
            fingers touched.
        """
        from .contact_detection import close_hand

        return close_hand(self, q_open, obj, **options)

    def __repr__(self) -> str:
        return (
            f"Hand({self.name!r}, nq={self.nq}, joints={len(self.full_joint_names)}, "
            f"fingertips={list(self.fingertips)})"
        )


@functools.cache
def _kernels() -> Any:
    """The compiled kernels, imported on first use (numba's import is not free)."""
    from ..numerics import internal_kernel

    return internal_kernel


def _support_masks(model: pin.Model) -> NDArray[np.float64]:
    """One row per frame: 1.0 in the velocity columns of the joints that move the frame."""
    joints = np.zeros((model.njoints, model.nv))
    for j in range(1, model.njoints):
        for k in model.supports[j]:
            if k > 0:
                joints[j, model.idx_vs[k] : model.idx_vs[k] + model.nvs[k]] = 1.0
    masks = joints[[f.parentJoint for f in model.frames]]
    masks.setflags(write=False)
    return masks


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


# ====================================================================== loading


def load_hand(
    name_or_path: str | Path,
    *,
    coupling: ArrayLike | None = None,
    offset: ArrayLike | None = None,
    base: ArrayLike | pin.SE3 | None = None,
    fingertips: Sequence[str] | None = None,
    closing_direction: ArrayLike | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> Hand:
    """Load a hand by catalogue name (see :func:`prehensile.available_hands`) or URDF path.

    Args:
        name_or_path: A bundled hand (``"star_gripper"``, ...), an example-robot-data hand
            (``"allegro_right"``, ``"panda_hand"``, ...) or the path of a URDF file.
        coupling: S, (number of joints) x k: replaces the URDF's mimic coupling by
            q_full = S z + offset, z the k actuated DoF (a synergy matrix). Rows follow the
            model's joint order (``Hand.full_joint_names``, mimic joints included).
        offset: The coupling's offset, one entry per joint; the mimic offsets by default
            (zeros with a user ``coupling``).
        base: Placement of the hand's root link in the world: a 4 x 4 homogeneous matrix or
            a ``pin.SE3``; the identity if None.
        fingertips: Fingertip link names; the catalogue's, or the URDF's leaf links.
        closing_direction: Direction in z that closes the hand; the catalogue's if None.
        package_dirs: Extra folders searched for ``package://`` meshes.

    Raises:
        HandNotFoundError: if ``name_or_path`` is neither a catalogue name nor a URDF path.
        URDFError: if the URDF is missing or broken (message names the file and element).
        NameNotFoundError: for fingertip names that are not links of the hand.
        InvalidInputError: for a coupling, offset or base of the wrong shape or value.
    """
    spec: HandSpec | None = HANDS.get(str(name_or_path))
    if spec is not None:
        path = spec_urdf_path(spec)
        name = spec.name
    else:
        text = str(name_or_path)
        looks_like_path = (
            isinstance(name_or_path, Path) or text.endswith(_URDF_SUFFIXES) or "/" in text
        )
        if not looks_like_path and not Path(text).is_file():
            raise HandNotFoundError(text, sorted(HANDS))
        path = Path(text)
        name = path.stem
    urdf = _read_urdf(path, package_dirs)
    if spec is not None and spec.root_link is not None:
        urdf = _subtree(urdf, spec.root_link)
    xml = _pinocchio_xml(urdf)
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise URDFError(urdf.path, f"Pinocchio cannot build a model from it: {exc}") from None
    base_matrix = _placement(base)
    _place(model, base_matrix)

    names = list(model.names[1:])
    joints = [urdf.joints[n] for n in names]
    full_lower = np.array([j.lower for j in joints])
    full_upper = np.array([j.upper for j in joints])
    S_mimic, off_mimic, actuated = _mimic_coupling(urdf, names)
    if coupling is None:
        S, joint_names = S_mimic, actuated
        off = off_mimic if offset is None else _vector(offset, "offset", len(names))
    else:
        S = _coupling(coupling, len(names))
        off = np.zeros(len(names)) if offset is None else _vector(offset, "offset", len(names))
        joint_names = _column_names(S, names)

    if fingertips is None:
        fingertips = spec.fingertips if spec is not None else _leaf_links(urdf)
    direction: NDArray[np.float64] | None = None
    if closing_direction is not None:
        direction = _vector(closing_direction, "closing_direction", S.shape[1])
    elif spec is not None:
        z_mimic = np.zeros(len(actuated))
        for joint, rate in spec.closing:
            z_mimic[actuated.index(joint)] = rate
        # With a user coupling, the closest direction to the catalogue's joint motion.
        direction = (
            z_mimic
            if coupling is None
            else np.asarray(np.linalg.lstsq(S, S_mimic @ z_mimic, rcond=None)[0], dtype=float)
        )
    return Hand(
        model,
        name=name,
        urdf_path=urdf.path,
        pinocchio_xml=xml,
        coupling=S,
        offset=off,
        joint_names=joint_names,
        full_lower=full_lower,
        full_upper=full_upper,
        fingertips=fingertips,
        closing_direction=direction,
        base=base_matrix,
    )


def _placement(base: ArrayLike | pin.SE3 | None) -> NDArray[np.float64]:
    if base is None:
        return np.eye(4)
    if isinstance(base, pin.SE3):
        return np.array(base.homogeneous)
    try:
        T = np.array(base, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"base is not a 4 x 4 matrix or a pin.SE3: {base!r}") from None
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise InvalidInputError(f"base must be a finite 4 x 4 homogeneous matrix, got {T.shape}")
    R = T[:3, :3]
    if not is_rotation(R) or np.abs(T[3] - (0, 0, 0, 1)).max() > ROTATION_TOL:
        raise InvalidInputError("base must be a rigid placement (orthonormal R, last row 0 0 0 1)")
    return T


def _place(model: pin.Model, T: NDArray[np.float64]) -> None:
    """Move the model's root to placement T (joints and frames hanging off the universe)."""
    if np.array_equal(T, np.eye(4)):
        return
    M = pin.SE3(T[:3, :3], T[:3, 3])
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = M * model.jointPlacements[j]
    for i in range(1, len(model.frames)):
        frame = model.frames[i]
        if frame.parentJoint == 0:
            frame.placement = M * frame.placement
            model.frames[i] = frame


def _coupling(S: ArrayLike, rows: int) -> NDArray[np.float64]:
    try:
        arr = np.array(S, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("coupling is not a matrix of numbers") from None
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != rows or arr.shape[1] == 0:
        raise InvalidInputError(
            f"coupling must be {rows} x k (one row per joint of the model), got {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise InvalidInputError("coupling has non-finite entries")
    return arr


def _vector(value: ArrayLike, what: str, size: int) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} is not a vector of numbers: {value!r}") from None
    if arr.size != size or not np.isfinite(arr).all():
        raise InvalidInputError(f"{what} must be {size} finite numbers, got {arr.tolist()}")
    return arr


def _column_names(S: NDArray[np.float64], names: Sequence[str]) -> list[str]:
    """A joint's name for a column that drives it alone with rate 1, else ``synergy_i``."""
    out = []
    for col in range(S.shape[1]):
        alone = np.flatnonzero((S[:, col] == 1.0) & (np.count_nonzero(S, axis=1) == 1))
        out.append(names[int(alone[0])] if alone.size else f"synergy_{col}")
    return out


def _leaf_links(urdf: _Urdf) -> tuple[str, ...]:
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
