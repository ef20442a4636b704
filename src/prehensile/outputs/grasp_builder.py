"""Building the :class:`~prehensile.Grasp` a grasp file describes: :func:`build_grasp`.

The hand is loaded (or reused) with the file's hand options (subtree, locked joints,
coupling, closing direction, mesh folders), q resolved (by name or in order, degrees
converted), the object made, contacts given by their link alone found where the link touches
the object, and ``Hand.grasp`` called; every problem raises a :class:`~prehensile.SpecError`
naming the file and the field.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import (
    ConfigurationError,
    ContactError,
    HandNotFoundError,
    InvalidInputError,
    NameNotFoundError,
    PrehensileError,
)
from ..hands.loading import load_hand
from ..hands.objects import Box, Capsule, ConvexHull, Cylinder, GraspObject, Sphere
from ..model.contact import Contact
from ..model.grasp import Grasp
from ..model.stiffness import Stiffness
from .grasp_file import ContactSpec, GraspSpec, HandOptions, ObjectSpec
from .spec_validator import SpecValidator, describe, shorten


def build_grasp(spec: GraspSpec, hand: Any = None) -> Grasp:
    """Load the hand of a grasp file and build its :class:`~prehensile.Grasp`.

    Args:
        spec: A validated grasp file.
        hand: An already loaded hand to reuse (must be the file's hand); loaded if None.

    Raises:
        SpecError: naming the file and field for every problem found while building: an unknown
            hand, link or joint, a q of the wrong length or outside the limits, a bad contact.
        URDFError: if the hand's URDF is broken.
    """
    v = SpecValidator(spec.source)
    if hand is None:
        hand = _load(v, spec)
    q = _resolve_q(v, spec, hand)
    obj = make_object(spec.obj, v) if spec.obj is not None else None
    contacts: list[Contact] = []
    for i, cs in enumerate(spec.contacts):
        path = f"contacts[{i}]"
        if cs.link is not None and cs.link not in hand.links:
            known = ", ".join(hand.fingertips) or ", ".join(hand.links[:20])
            raise v.error(
                f"{path}.link", f'"{shorten(cs.link)}" is not a link of {hand.name} (e.g. {known})'
            )
        if cs.position is None or cs.normal is None:
            contacts.extend(_found_contacts(v, spec, hand, q, cs, path))
            continue
        try:
            contacts.append(_contact(cs, cs.position, cs.normal, path))
        except ContactError as exc:
            # the message starts with the contact's label, which the field path already names
            label = f"{_label(cs, path)}: "
            text = str(exc)
            raise v.error(path, text[len(label) :] if text.startswith(label) else text) from exc
    for i, c in enumerate(contacts):
        if c.dim != contacts[0].dim:
            raise v.error(
                f"contacts[{i}]", f"{c.dim}-D, but contacts[0] is {contacts[0].dim}-D (a contact "
                "found on the object is 3-D)")  # fmt: skip
    stiffness = None
    if spec.stiffness is not None:
        joint = spec.stiffness.get("joint")
        if isinstance(joint, tuple) and len(joint) != len(hand.joint_names):
            raise v.error(
                "stiffness.joint",
                f"{hand.name} has {len(hand.joint_names)} actuated DoF, got {len(joint)} "
                "values (give one number, or one per DoF)",
            )
        try:
            stiffness = Stiffness(**spec.stiffness)
        except InvalidInputError as exc:
            raise v.error("stiffness", str(exc)) from exc
    origin = spec.object_origin
    if origin is None and spec.obj is not None:
        origin = spec.obj.position[: contacts[0].dim]
    elif origin is not None and len(origin) != contacts[0].dim:
        raise v.error(
            "object_origin",
            f"expected {contacts[0].dim} numbers like the contacts' positions, got {len(origin)}",
        )
    try:
        return hand.grasp(
            q,
            contacts,
            object_origin=origin,
            stiffness=stiffness,
            check_limits=spec.check_limits,
            obj=obj,
        )
    except ConfigurationError as exc:
        raise v.error("q", str(exc)) from exc
    except InvalidInputError as exc:
        raise v.error("contacts", str(exc)) from exc


def _load(v: SpecValidator, spec: GraspSpec) -> Any:
    """The file's hand, loaded with its hand options; their errors named by field."""
    options = spec.hand_options
    try:
        return load_hand(spec.hand, **options.keywords())
    except HandNotFoundError as exc:
        raise v.error("hand", str(exc)) from exc
    except OSError as exc:  # a path the system refuses (too long, a loop of links)
        raise v.error("hand", f"cannot read {describe(spec.hand)} ({exc.strerror})") from None
    except NameNotFoundError as exc:
        raise v.error(_field_of(options, exc), str(exc)) from exc
    except InvalidInputError as exc:
        text = str(exc)
        field = next((f for f in _OPTION_FIELDS if text.startswith(f)), "hand")
        raise v.error(field, text) from exc


#: The hand options whose errors (from load_hand) start with their own name.
_OPTION_FIELDS = ("locked_joints", "coupling", "closing_direction", "mimic_limits", "offset")


def _field_of(options: HandOptions, exc: NameNotFoundError) -> str:
    """The field of a hand option that names something the hand lacks."""
    if exc.kind == "link":
        return "root_link"
    if exc.kind == "DoF":
        return f"closing_direction.{exc.name}"
    if exc.name in options.locked_joints:
        return f"locked_joints.{exc.name}"
    for dof, rates in (options.coupling or {}).items():
        if exc.name in rates:
            return f"coupling.{dof}.{exc.name}"
    return "hand"


def make_object(spec: ObjectSpec, v: SpecValidator | None = None) -> GraspObject:
    """The :mod:`prehensile.objects` geometry of a grasp file's ``object``."""
    kw: dict[str, Any] = {"position": spec.position, "rotation": _rpy_matrix(spec.rpy)}
    try:
        if spec.shape == "sphere":
            return Sphere(spec.radius, **kw)  # type: ignore[arg-type]
        if spec.shape == "box":
            return Box(spec.size, **kw)
        if spec.shape == "cylinder":
            return Cylinder(spec.radius, spec.length, **kw)  # type: ignore[arg-type]
        if spec.shape == "capsule":
            return Capsule(spec.radius, spec.length, **kw)  # type: ignore[arg-type]
        return ConvexHull(spec.vertices, **kw)
    except InvalidInputError as exc:
        raise (v or SpecValidator(None)).error("object", str(exc)) from exc


def _rpy_matrix(rpy: tuple[float, float, float]) -> list[list[float]]:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def _found_contacts(
    v: SpecValidator, spec: GraspSpec, hand: Any, q: list[float], cs: ContactSpec, path: str
) -> list[Contact]:
    """A contact given by its link alone: where that link touches the object.

    One contact, or the corners of the link's contact patch (a pad on a face), each named
    ``NAME[j]`` and sharing the patch name ``NAME``.
    """
    if spec.obj is None:
        raise v.error(path, "give position and normal, or an object to find the contact on")
    obj = make_object(spec.obj, v)
    try:
        report = hand.find_contacts(
            q,
            obj,
            links=[cs.link],
            friction=cs.friction,
            model=cs.model,
            torsional_friction=cs.torsional_friction,
            check_limits=spec.check_limits,
        )
    except ConfigurationError as exc:
        raise v.error("q", str(exc)) from exc
    except PrehensileError as exc:
        raise v.error(path, str(exc)) from exc
    found = list(report.contacts)
    if not found:
        raise v.error(
            f"{path}.link",
            f'"{cs.link}" does not touch the object at this q; close the hand further or '
            "give position and normal",
        )
    if found[0].patch is None:
        return [_contact(cs, found[0].position, found[0].normal, path)]
    label = _label(cs, path)
    return [
        Contact(
            c.position,
            c.normal,
            friction=cs.friction,
            model=cs.model,
            link=cs.link,
            torsional_friction=cs.torsional_friction,
            name=f"{label}[{j}]",
            patch=label,
        )
        for j, c in enumerate(c for c in found if c.patch == found[0].patch)
    ]


def _contact(cs: ContactSpec, position: Any, normal: Any, path: str) -> Contact:
    """The Contact of a contact spec at a point and normal, named after its place in the file."""
    return Contact(
        position,
        normal,
        friction=cs.friction,
        model=cs.model,
        link=cs.link,
        torsional_friction=cs.torsional_friction,
        name=_label(cs, path),
    )


def _label(cs: ContactSpec, path: str) -> str:
    """A contact's name: its own, else its place in the file and its link."""
    return cs.name or (f"{path}:{cs.link}" if cs.link else path)


def _resolve_q(v: SpecValidator, spec: GraspSpec, hand: Any) -> list[float]:
    names: tuple[str, ...] = hand.joint_names
    if isinstance(spec.q, dict):
        unknown = [k for k in spec.q if k not in names]
        if unknown:
            raise v.error(f"q.{unknown[0]}", f"not an actuated joint of {hand.name}: {list(names)}")
        missing = [k for k in names if k not in spec.q]
        if missing:
            raise v.error("q", f"missing values for joints {missing} of {hand.name}")
        values = [spec.q[k] for k in names]
    else:
        values = list(spec.q)
        if len(values) != len(names):
            raise v.error(
                "q", f"{hand.name} has {len(names)} actuated DoF {list(names)}, got {len(values)}"
            )
    if spec.q_unit == "deg":
        model = hand.model
        for i, name in enumerate(names):
            kind = model.joints[model.getJointId(name)].shortname()
            if kind.startswith("JointModelR"):  # RX, RY, RZ, RevoluteUnaligned, RUB*
                values[i] = math.radians(values[i])
    return values
