"""Grasp files: one YAML (or JSON, same schema) file describing a grasp to analyse.

Schema (every field but ``hand``, ``q`` and ``contacts`` is optional)::

    hand: star_gripper          # bundled name, example-robot-data name, or a URDF (or MJCF
                                # .xml) path, relative paths relative to this file
    root_link: gripper_base     # keep only the hand below this link (of a whole robot)
    locked_joints: {wrist_joint: 0.0}   # joints fixed at a value (rad or m; q_unit not applied)
    coupling:                   # DoF by joint names: q_joint = sum of rate · z_dof
      motor_a: {joint1: 1.0, joint2: 0.5}
    closing_direction: {motor_a: 1.0}   # or one rate per DoF, in the hand's order
    package_dirs: [meshes]      # folders for package:// meshes (relative to this file)
    mimic_limits: auto          # auto | strict | leader (see prehensile.load_hand)
    q: [0.511]                  # actuated DoF in the hand's order, or {joint_name: value}
    q_unit: rad                 # rad (default) or deg; deg converts revolute joints only
    object_origin: [0, 0, 0]    # wrenches are taken about it (default: object position or 0);
                                # 2 numbers for a planar grasp (2-D positions and normals)
    object:                     # the grasped object, drawn in snapshots
      shape: box                # sphere | box | cylinder | capsule | convex_hull
      size: [0.05, 0.05, 0.05]  # box: edge lengths
      radius: 0.03              # sphere, cylinder, capsule
      length: 0.1               # cylinder, capsule (along the local z axis)
      vertices: [[x, y, z], ...]  # convex_hull: at least 4 points, not coplanar
      position: [0, 0, 0]
      rpy: [0, 0, 0]            # roll-pitch-yaw in rad (or rpy_deg)
    friction: 0.5               # defaults for every contact
    model: point_with_friction
    torsional_friction: 0.0
    contacts:
      - link: finger_1_tip
        position: [0.0, 0.2887, 0.0]   # world frame, m
        normal: [0, -1, 0]             # into the object
        friction: 1.0                  # per-contact overrides
      - link: finger_2_tip             # no position: found where the link touches the object
    stiffness: {normal: 1.0, tangential: 1.0, torsional: 1.0, joint: 1.0}
    quality: {f_min: 0.1, f_max: 100.0, kappa: 1.0e-5}
    check_limits: true
    load: {mass: 0.3, center_of_mass: [0, 0, 0.02], gravity_directions: 100}  # or {wrench: ...}
    effort_limits: {finger_1_joint: 40.0}   # overrides; schema in prehensile.outputs.load_spec

Every validation error is a :class:`~prehensile.SpecError` whose one-line message names the
file, the field path (``contacts[2].normal``) and what was expected. The file is read by
:func:`prehensile.outputs.document_loader.read_document`, which bounds its size, nesting and
lengths, refuses YAML anchors, aliases and repeated keys, and reads numbers as YAML 1.2 and
JSON do (``1e-5`` is a number); numbers are bounded as
:mod:`prehensile.outputs.spec_validator` documents. This module parses and validates;
:func:`prehensile.outputs.grasp_builder.build_grasp` turns a :class:`GraspSpec` into a
:class:`~prehensile.Grasp`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..hands.coupling import MIMIC_LIMITS
from ..model.contact import CONTACT_MODELS
from ..quality.index import QualitySettings
from .document_loader import read_document
from .load_spec import LoadSpec, parse_loads
from .spec_validator import (
    FORCE_RANGE,
    MAX_FRICTION,
    MAX_MAGNITUDE,
    MAX_STIFFNESS_RATIO,
    STIFFNESS_RANGE,
    SpecValidator,
    describe,
    number,
)

OBJECT_SHAPES = ("sphere", "box", "cylinder", "capsule", "convex_hull")
_TOP_FIELDS = {
    "hand",
    "q",
    "q_unit",
    "object",
    "object_origin",
    "friction",
    "model",
    "torsional_friction",
    "contacts",
    "stiffness",
    "quality",
    "check_limits",
    "name",
    "description",
    "root_link",
    "locked_joints",
    "coupling",
    "closing_direction",
    "package_dirs",
    "mimic_limits",
    "load",
    "effort_limits",
}
_CONTACT_FIELDS = {"link", "position", "normal", "friction", "model", "torsional_friction", "name"}


@dataclass(frozen=True)
class ContactSpec:
    """One contact of a grasp file, defaults already applied."""

    link: str | None
    position: tuple[float, ...] | None
    normal: tuple[float, ...] | None
    friction: float
    model: str
    torsional_friction: float
    name: str | None = None


@dataclass(frozen=True)
class ObjectSpec:
    """The grasped object of a grasp file."""

    shape: str
    size: tuple[float, ...] = ()
    radius: float | None = None
    length: float | None = None
    vertices: tuple[tuple[float, ...], ...] = ()
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class HandOptions:
    """How a grasp file loads its hand: the keyword arguments of :func:`prehensile.load_hand`.

    Attributes:
        root_link: Keep only the subtree below this link, if given.
        locked_joints: Joint name -> value (rad or m) of the joints fixed.
        coupling: A coupling by joint names, DoF -> {joint: rate}, if given.
        closing_direction: One rate per DoF, or {DoF: rate}, if given.
        package_dirs: Absolute folders searched for ``package://`` meshes.
        mimic_limits: The policy for follower limits, if given.
    """

    root_link: str | None = None
    locked_joints: dict[str, float] = field(default_factory=dict)
    coupling: dict[str, dict[str, float]] | None = None
    closing_direction: tuple[float, ...] | dict[str, float] | None = None
    package_dirs: tuple[str, ...] = ()
    mimic_limits: str | None = None

    def keywords(self) -> dict[str, Any]:
        """The keyword arguments of :func:`prehensile.load_hand` that are set."""
        out: dict[str, Any] = {
            "root_link": self.root_link,
            "locked_joints": self.locked_joints or None,
            "coupling": self.coupling,
            "closing_direction": self.closing_direction,
            "package_dirs": self.package_dirs,
            "mimic_limits": self.mimic_limits,
        }
        return {key: value for key, value in out.items() if value not in (None, ())}


@dataclass(frozen=True)
class GraspSpec:
    """A validated grasp file.

    Attributes:
        source: The file it came from (None for an in-memory mapping).
        hand: Hand name, or an absolute URDF path.
        q: Actuated configuration: a list in the hand's order or a joint-name mapping.
        q_unit: ``"rad"`` or ``"deg"``.
        contacts: The contacts, defaults applied.
        obj: The object, if given.
        object_origin: Reference point for wrenches, if given.
        stiffness: Keyword arguments of :class:`~prehensile.Stiffness`, if given.
        quality: Keyword arguments of the quality index (f_min, f_max, kappa).
        check_limits: Refuse a q outside the joint limits.
        name: A label for reports (defaults to the file name).
        hand_options: How the hand is loaded (subtree, locked joints, coupling, ...).
        loads: The load and effort-limit overrides, if the file gives a load.
    """

    source: Path | None
    hand: str
    q: tuple[float, ...] | dict[str, float]
    q_unit: str
    contacts: tuple[ContactSpec, ...]
    obj: ObjectSpec | None = None
    object_origin: tuple[float, ...] | None = None
    stiffness: dict[str, Any] | None = None
    quality: dict[str, float] = field(default_factory=dict)
    check_limits: bool = True
    name: str = "grasp"
    hand_options: HandOptions = field(default_factory=HandOptions)
    loads: LoadSpec | None = None


def load_spec(path: str | Path) -> GraspSpec:
    """Read and validate a grasp file (``.yaml``, ``.yml`` or ``.json``).

    Raises:
        SpecError: if the file is missing, unreadable, not YAML/JSON, breaks a limit of
            :mod:`~prehensile.outputs.document_loader` or the schema.
    """
    p = Path(path)
    return parse_spec(read_document(p), source=p)


def parse_spec(data: Any, source: Path | None = None) -> GraspSpec:
    """Validate a grasp description already parsed into Python objects.

    Args:
        data: The mapping (as YAML or JSON gives it).
        source: The file it came from; relative hand paths resolve against its folder.

    Raises:
        SpecError: naming the file and the field for anything that breaks the schema.
    """
    v = SpecValidator(source)
    if not isinstance(data, Mapping):
        raise v.error("", f"the top level must be a mapping of fields, got {describe(data)}")
    v.fields(data, _TOP_FIELDS)
    hand = v.string(data, "hand", required=True)
    assert hand is not None
    if hand.endswith((".urdf", ".xml")) or "/" in hand:  # a URDF or MJCF file
        base = source.parent if source is not None else Path.cwd()
        try:
            hand = str((base / hand).resolve())
        except (OSError, RuntimeError):
            # a link loop: the path as written, for load_hand to refuse with its own message
            hand = os.path.abspath(base / hand)
    hand_options = _parse_hand_options(v, data, source)
    q = _parse_q(v, data)
    q_unit = v.string(data, "q_unit") or "rad"
    if q_unit not in ("rad", "deg"):
        raise v.error("q_unit", f'expected "rad" or "deg", got {describe(q_unit)}')
    friction = v.coefficient(data, "friction", 0.5, MAX_FRICTION)
    model = v.choice(data, "model", CONTACT_MODELS, default="point_with_friction")
    torsional = v.coefficient(data, "torsional_friction", 0.0, MAX_MAGNITUDE)
    raw_contacts = data.get("contacts")
    if not isinstance(raw_contacts, list) or len(raw_contacts) == 0:
        raise v.error(
            "contacts", f"expected a non-empty list of contacts, got {describe(raw_contacts)}"
        )
    contacts = tuple(
        _parse_contact(v, item, f"contacts[{i}]", friction, model, torsional)
        for i, item in enumerate(raw_contacts)
    )
    dims = [(i, len(c.position)) for i, c in enumerate(contacts) if c.position is not None]
    for i, dim in dims[1:]:
        if dim != dims[0][1]:
            raise v.error(
                f"contacts[{i}].position",
                f"{dim} numbers, but contacts[{dims[0][0]}] has {dims[0][1]}; a grasp is "
                "planar (2) or spatial (3)",
            )
    obj = _parse_object(v, data["object"]) if data.get("object") is not None else None
    origin = v.vector(data, "object_origin", None, path="object_origin")
    if origin is not None and dims and len(origin) != dims[0][1]:
        raise v.error(
            "object_origin",
            f"expected {dims[0][1]} numbers like the contacts' positions, got {len(origin)}",
        )
    stiffness = _parse_stiffness(v, data.get("stiffness"))
    quality = _parse_quality(v, data.get("quality"))
    check_limits = data.get("check_limits", True)
    if not isinstance(check_limits, bool):
        raise v.error("check_limits", f"expected true or false, got {describe(check_limits)}")
    name = v.string(data, "name") or (source.stem if source is not None else "grasp")
    return GraspSpec(
        source=source,
        hand=hand,
        q=q,
        q_unit=q_unit,
        contacts=contacts,
        obj=obj,
        object_origin=None if origin is None else tuple(origin),
        stiffness=stiffness,
        quality=quality,
        check_limits=check_limits,
        name=name,
        hand_options=hand_options,
        loads=parse_loads(v, data),
    )


def _parse_hand_options(
    v: SpecValidator, data: Mapping[str, Any], source: Path | None
) -> HandOptions:
    """root_link, locked_joints, coupling, closing_direction, package_dirs, mimic_limits."""
    coupling = None
    raw = data.get("coupling")
    if raw is not None:
        if not isinstance(raw, Mapping) or not raw:
            raise v.error(
                "coupling",
                f"expected a mapping of DoF names to {{joint: rate}} mappings, got {describe(raw)}",
            )
        coupling = {}
        for dof, rates in raw.items():
            if not isinstance(dof, str) or not dof:
                raise v.error("coupling", f"DoF names must be strings, got {describe(dof)}")
            table = v.number_map(rates, f"coupling.{dof}")
            if not any(rate != 0 for rate in table.values()):
                raise v.error(f"coupling.{dof}", "give at least one joint with a non-zero rate")
            coupling[dof] = table
    direction: tuple[float, ...] | dict[str, float] | None = None
    raw = data.get("closing_direction")
    if isinstance(raw, Mapping):
        direction = v.number_map(raw, "closing_direction")
    elif raw is not None:
        if not isinstance(raw, list) or not raw:
            raise v.error(
                "closing_direction",
                f"expected one rate per DoF or a {{DoF: rate}} mapping, got {describe(raw)}",
            )
        direction = tuple(v.finite(x, f"closing_direction[{i}]") for i, x in enumerate(raw))
    raw = data.get("package_dirs")
    if raw is not None and not isinstance(raw, list):
        raise v.error("package_dirs", f"expected a list of folders, got {describe(raw)}")
    base = source.parent if source is not None else Path.cwd()
    folders = []
    for i, item in enumerate(raw or []):
        folder = v.string({"d": item}, "d", required=True, path=f"package_dirs[{i}]")
        folders.append(os.path.abspath(base / str(folder)))
    raw = data.get("locked_joints")
    return HandOptions(
        root_link=v.string(data, "root_link"),
        locked_joints={} if raw is None else v.number_map(raw, "locked_joints"),
        coupling=coupling,
        closing_direction=direction,
        package_dirs=tuple(folders),
        mimic_limits=v.choice(data, "mimic_limits", MIMIC_LIMITS, default=None),
    )


def _parse_q(v: SpecValidator, data: Mapping[str, Any]) -> tuple[float, ...] | dict[str, float]:
    raw = data.get("q")
    if raw is None:
        raise v.error("q", "required field is missing (a list of joint values or a mapping)")
    if isinstance(raw, Mapping):
        out = {}
        for key, value in raw.items():
            if not isinstance(key, str):
                raise v.error("q", f"joint names must be strings, got {describe(key)}")
            out[key] = v.finite(value, f"q.{key}")
        return out
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        raw = [raw]
    if not isinstance(raw, list):
        raise v.error(
            "q", f"expected a list of numbers or a joint-name mapping, got {describe(raw)}"
        )
    return tuple(v.finite(x, f"q[{i}]") for i, x in enumerate(raw))


def _parse_contact(
    v: SpecValidator, item: Any, path: str, friction: float, model: str, torsional: float
) -> ContactSpec:
    if not isinstance(item, Mapping):
        raise v.error(path, f"expected a mapping with link, position, normal; got {describe(item)}")
    v.fields(item, _CONTACT_FIELDS, path)
    link = v.string(item, "link", path=f"{path}.link")
    position = v.vector(item, "position", None, path=f"{path}.position")
    normal = v.vector(item, "normal", None, path=f"{path}.normal")
    if (position is None) != (normal is None):
        missing = "normal" if normal is None else "position"
        raise v.error(f"{path}.{missing}", "give both position and normal, or neither")
    if position is None and link is None:
        raise v.error(path, "a contact needs a link, or a position and a normal")
    if position is not None and normal is not None:
        if len(position) != len(normal):
            raise v.error(f"{path}.normal", f"expected {len(position)} numbers like position")
        if math.fsum(x * x for x in normal) < 1e-18:
            raise v.error(f"{path}.normal", f"{list(normal)} is zero; give a unit vector")
    spec = ContactSpec(
        link=link,
        position=position,
        normal=normal,
        friction=v.coefficient(item, "friction", friction, MAX_FRICTION, f"{path}.friction"),
        model=v.choice(item, "model", CONTACT_MODELS, default=model, path=f"{path}.model"),
        torsional_friction=v.coefficient(
            item, "torsional_friction", torsional, MAX_MAGNITUDE, f"{path}.torsional_friction"
        ),
        name=v.string(item, "name", path=f"{path}.name"),
    )
    if spec.model == "soft_finger":
        if position is not None and len(position) != 3:
            raise v.error(f"{path}.model", "a soft finger contact needs 3-D position and normal")
        for key, value in (
            ("friction", spec.friction),
            ("torsional_friction", spec.torsional_friction),
        ):
            if value == 0:
                raise v.error(
                    f"{path}.{key}",
                    f"a soft finger needs {key} > 0 (here or as the file's default)",
                )
    return spec


def _parse_object(v: SpecValidator, raw: Any) -> ObjectSpec:
    if not isinstance(raw, Mapping):
        raise v.error("object", f"expected a mapping with shape and size, got {describe(raw)}")
    allowed = {"shape", "size", "radius", "length", "vertices", "position", "rpy", "rpy_deg"}
    v.fields(raw, allowed, "object")
    shape = v.choice(raw, "shape", OBJECT_SHAPES, default=None, path="object.shape")
    if shape is None:
        raise v.error("object.shape", f"required; one of {list(OBJECT_SHAPES)}")
    size: tuple[float, ...] = ()
    radius = length = None
    vertices: tuple[tuple[float, ...], ...] = ()
    if shape == "convex_hull":
        raw_vertices = raw.get("vertices")
        if not isinstance(raw_vertices, list) or len(raw_vertices) < 4:
            raise v.error("object.vertices", "a convex_hull needs a list of at least 4 points")
        vertices = tuple(
            v.vector({"p": p}, "p", 3, path=f"object.vertices[{i}]") or ()
            for i, p in enumerate(raw_vertices)
        )
    elif shape == "box":
        vec = v.vector(raw, "size", 3, path="object.size")
        if vec is None or min(vec) <= 0:
            raise v.error("object.size", "a box needs size: three positive edge lengths (m)")
        size = vec
    else:
        radius = v.number(raw, "radius", default=None, minimum=0.0, path="object.radius")
        if radius is None or radius <= 0:
            raise v.error("object.radius", f"a {shape} needs a positive radius (m)")
        if shape in ("cylinder", "capsule"):
            length = v.number(raw, "length", default=None, minimum=0.0, path="object.length")
            if length is None or length <= 0:
                raise v.error("object.length", f"a {shape} needs a positive length (m)")
    position = v.vector(raw, "position", 3, path="object.position") or (0.0, 0.0, 0.0)
    rpy = v.vector(raw, "rpy", 3, path="object.rpy")
    rpy_deg = v.vector(raw, "rpy_deg", 3, path="object.rpy_deg")
    if rpy is not None and rpy_deg is not None:
        raise v.error("object.rpy_deg", "give rpy (rad) or rpy_deg, not both")
    if rpy_deg is not None:
        rpy = tuple(math.radians(x) for x in rpy_deg)
    return ObjectSpec(
        shape=shape,
        size=size,
        radius=radius,
        length=length,
        vertices=vertices,
        position=(position[0], position[1], position[2]),
        rpy=(0.0, 0.0, 0.0) if rpy is None else (rpy[0], rpy[1], rpy[2]),
    )


def _parse_stiffness(v: SpecValidator, raw: Any) -> dict[str, Any] | None:
    """The stiffness keywords, each in STIFFNESS_RANGE, within MAX_STIFFNESS_RATIO together."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise v.error(
            "stiffness", f"expected a mapping (normal, tangential, ...), got {describe(raw)}"
        )
    v.fields(raw, ("normal", "tangential", "torsional", "joint"), "stiffness")
    out: dict[str, Any] = {}
    values: list[tuple[str, float]] = []  # every value with its field path
    for key, value in raw.items():
        if key == "joint" and isinstance(value, list):
            if not value:
                raise v.error("stiffness.joint", "expected a number or one per actuated DoF")
            joint = [(f"stiffness.joint[{i}]", x) for i, x in enumerate(value)]
            out[key] = tuple(v.positive(x, where, STIFFNESS_RANGE) for where, x in joint)
            values.extend(zip((w for w, _ in joint), out[key], strict=True))
        else:
            out[key] = v.positive(value, f"stiffness.{key}", STIFFNESS_RANGE)
            values.append((f"stiffness.{key}", out[key]))
    if not values:
        return out
    # the defaults (1) are within MAX_STIFFNESS_RATIO of every value in STIFFNESS_RANGE
    (low_at, low), (high_at, high) = min(values, key=_second), max(values, key=_second)
    if high > MAX_STIFFNESS_RATIO * low:
        raise v.error(
            high_at,
            f"{number(high)} against {number(low)} ({low_at}): the stiffnesses may differ by a "
            f"factor of at most {MAX_STIFFNESS_RATIO:g} (MAX_STIFFNESS_RATIO), or K is singular",
        )
    return out


def _second(item: tuple[str, float]) -> float:
    return item[1]


def _parse_quality(v: SpecValidator, raw: Any) -> dict[str, float]:
    """f_min, f_max and kappa, each in FORCE_RANGE, with f_min < f_max (defaults counted)."""
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise v.error("quality", f"expected a mapping (f_min, f_max, kappa), got {describe(raw)}")
    v.fields(raw, ("f_min", "f_max", "kappa"), "quality")
    out = {key: v.positive(value, f"quality.{key}", FORCE_RANGE) for key, value in raw.items()}
    defaults = QualitySettings()
    f_min = out.get("f_min", defaults.f_min)
    f_max = out.get("f_max", defaults.f_max)
    if f_min >= f_max:
        if "f_max" in out:
            given = "" if "f_min" in out else " (the default)"
            raise v.error("quality.f_max", f"must exceed f_min = {number(f_min)}{given}")
        raise v.error("quality.f_min", f"must be below f_max = {number(f_max)} (the default)")
    return out
