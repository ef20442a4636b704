"""An MJCF's equality constraints and actuators, as URDF mimics and effort limits.

:class:`Constraints` reads, for :mod:`prehensile.hands.mjcf`:

- ``<equality><joint joint1 joint2 polycoef>``: MuJoCo holds
  y - y0 = a0 + a1 (x - x0) + a2 (x - x0)² + a3 (x - x0)³ + a4 (x - x0)⁴, with y and x the
  values of joint1 and joint2 and y0, x0 their reference positions (``ref``). When
  a2 = a3 = a4 = 0 it is a ``<mimic>`` of joint2 with multiplier a1 and offset
  y0 + a0 - a1 x0. A constraint without joint2, or with a1 = 0, holds joint1 still: refused,
  with the advice to lock the joint (``load_hand(locked_joints=...)``).
- ``<equality><tendon tendon1 tendon2 polycoef>``: the same polynomial on the lengths of two
  fixed tendons, l = sum of coef_i q_i, about their lengths at the reference positions; a mimic
  when each tendon holds one joint, refused otherwise (several joints, a spatial tendon).
- ``<equality><connect>`` and ``<weld>`` close a kinematic loop (a four-bar linkage):
  refused, the message naming the loop body by body. ``<flex>`` and other constraints are
  refused too. Constraints with ``active="false"`` are not enforced and are ignored.
- Effort limits of the hinge and slide joints (N·m or N): the joint's ``actuatorfrcrange``,
  and the actuators whose transmission is the joint: each contributes ``gear`` x the largest
  force it can produce, its ``forcerange`` or, for a ``<motor>`` (or a ``<general>`` of fixed
  gain without bias), its ``ctrlrange`` x gain, whichever is smaller; several actuators on one
  joint add up. The joint's limit is the smaller of the joint's and the actuators' (an
  actuator without a bound leaves only the joint's); both are taken symmetric, the larger
  magnitude of each range.

A tendon's range is not translated: a :class:`~prehensile.errors.PrehensileWarning` says so.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from typing import Any

from ..errors import PrehensileWarning
from .mjcf_document import ACTUATORS, MjcfDocument

_WORLD = "world"


@dataclasses.dataclass(frozen=True)
class MjcfJoint:
    """A hinge or slide joint of the MJCF, as the translation read it.

    Attributes:
        element: Its lxml element.
        attributes: Its attributes, default classes resolved.
        kind: ``"hinge"`` or ``"slide"``.
        ref: Its reference position (rad or m).
    """

    element: Any
    attributes: dict[str, str]
    kind: str
    ref: float


class Constraints:
    """The equality constraints and actuators of an MJCF whose bodies were translated.

    Args:
        doc: The MJCF document.
        body_parent: Body name -> parent body name (``"world"`` for a top-level body).
        site_body: Site name -> the body that holds it.
        joints: The hinge and slide joints by name.
    """

    def __init__(
        self,
        doc: MjcfDocument,
        body_parent: Mapping[str, str],
        site_body: Mapping[str, str],
        joints: Mapping[str, MjcfJoint],
    ) -> None:
        self.doc = doc
        self.body_parent = body_parent
        self.site_body = site_body
        self.joints = joints
        self.tendons: dict[str, tuple[Any, list[tuple[str, float]] | None]] = {}
        for section in doc.root.iterfind("tendon"):
            for el in section:
                if el.tag in ("fixed", "spatial"):
                    self._tendon(el)

    def mimics(self) -> dict[str, tuple[str, float, float]]:
        """Joint -> (leader, multiplier, offset) of every joint or tendon equality.

        Raises:
            MJCFError: for a loop, a nonlinear or locking coupling, an unknown joint or
                tendon, a joint coupled twice, or an unsupported constraint.
        """
        out: dict[str, tuple[str, float, float]] = {}
        for section in self.doc.root.iterfind("equality"):
            for el in section:
                if not isinstance(el.tag, str):
                    continue
                a = self.doc.attributes(el, "equality")
                if a.get("active", "true") == "false":
                    continue
                if el.tag in ("connect", "weld"):
                    raise self.doc.error(el, self._loop(el, a))
                if el.tag not in ("joint", "tendon"):
                    raise self.doc.error(el, f"an <equality><{el.tag}> constraint is not supported")
                follower, mimic = (
                    self._joint_mimic(el, a) if el.tag == "joint" else self._tendon_mimic(el, a)
                )
                if follower in out:
                    raise self.doc.error(
                        el, f'joint "{follower}" is coupled by two equality constraints'
                    )
                out[follower] = mimic
        return out

    def efforts(self) -> dict[str, float]:
        """Joint -> effort limit, for the joints where one is defined (see the module)."""
        doc = self.doc
        actuators: dict[str, list[float | None]] = {}
        for section in doc.root.iterfind("actuator"):
            for el in section:
                if el.tag not in ACTUATORS:
                    continue
                a = doc.attributes(el, "actuator")
                target = a.get("joint") or a.get("jointinparent")
                if target is None:
                    continue  # a tendon, site or body transmission: no joint's own limit
                if target not in self.joints:
                    raise doc.error(el, f'joint "{target}" is not a hinge or slide of the file')
                gear = abs(doc.floats(el, "gear", a.get("gear", "1"), 6, at_most=True)[0])
                actuators.setdefault(target, []).append(self._force(el, a, gear))
        out = {}
        for name, joint in self.joints.items():
            bounds = []
            forces = actuators.get(name, [])
            if forces and all(f is not None for f in forces):
                bounds.append(sum(f for f in forces if f is not None))
            if doc.limited(
                joint.element, joint.attributes, "actuatorfrclimited", "actuatorfrcrange"
            ):
                bounds.append(self._magnitude(joint.element, joint.attributes, "actuatorfrcrange"))
            if bounds:
                out[name] = min(bounds)
        return out

    def _force(self, el: Any, a: dict[str, str], gear: float) -> float | None:
        """The largest force of an actuator times its gear, None if it has no bound."""
        doc = self.doc
        force = None
        if doc.limited(el, a, "forcelimited", "forcerange"):
            force = self._magnitude(el, a, "forcerange")
        plain = el.tag == "motor" or (
            el.tag == "general"
            and a.get("gaintype", "fixed") == "fixed"
            and a.get("biastype", "none") == "none"
        )
        if plain and doc.limited(el, a, "ctrllimited", "ctrlrange"):
            gain = 1.0
            if el.tag == "general":
                gain = abs(doc.floats(el, "gainprm", a.get("gainprm", "1"), 10, at_most=True)[0])
            control = gain * self._magnitude(el, a, "ctrlrange")
            force = control if force is None else min(force, control)
        return None if force is None else gear * force

    def _magnitude(self, el: Any, a: dict[str, str], name: str) -> float:
        if name not in a:
            raise self.doc.error(el, f"limited, but {name} is not given")
        lo, hi = self.doc.floats(el, name, a[name], 2)
        if lo > hi:
            raise self.doc.error(el, f'{name}="{a[name]}": the lower bound exceeds the upper')
        return max(abs(lo), abs(hi))

    def _joint_mimic(self, el: Any, a: dict[str, str]) -> tuple[str, tuple[str, float, float]]:
        y = self._joint_name(el, a, "joint1")
        if y is None:
            raise self.doc.error(el, "has no joint1")
        a0, a1, x = self._linear(el, a, y, self._joint_name(el, a, "joint2"))
        return y, (x, a1, self.joints[y].ref + a0 - a1 * self.joints[x].ref)

    def _tendon_mimic(self, el: Any, a: dict[str, str]) -> tuple[str, tuple[str, float, float]]:
        ends: list[tuple[str, float] | None] = []
        for key in ("tendon1", "tendon2"):
            name = a.get(key)
            if name is None:
                ends.append(None)
                continue
            if name not in self.tendons:
                raise self.doc.error(el, f'{key}="{name}" is not a tendon of the file')
            joints = self.tendons[name][1]
            if joints is None or len(joints) != 1:
                kind = "a spatial tendon" if joints is None else f"{len(joints)} joints"
                raise self.doc.error(
                    el, f'tendon "{name}" ({kind}) couples the joints nonlinearly or several at '
                    "once; give the coupling to load_hand(coupling=...)",
                )  # fmt: skip
            ends.append(joints[0])
        if ends[0] is None:
            raise self.doc.error(el, "has no tendon1")
        y, cy = ends[0]
        a0, a1, x = self._linear(el, a, y, None if ends[1] is None else ends[1][0])
        cx = 1.0 if ends[1] is None else ends[1][1]
        # cy (y - y0) = a0 + a1 cx (x - x0)
        multiplier = a1 * cx / cy
        offset = self.joints[y].ref + a0 / cy - multiplier * self.joints[x].ref
        return y, (x, multiplier, offset)

    def _joint_name(self, el: Any, a: dict[str, str], key: str) -> str | None:
        name = a.get(key)
        if name is None:
            return None
        if name not in self.joints:
            raise self.doc.error(el, f'{key}="{name}" is not a hinge or slide joint of the file')
        return name

    def _linear(
        self, el: Any, a: dict[str, str], y: str, x: str | None
    ) -> tuple[float, float, str]:
        """a0, a1 and joint x of a linear polycoef coupling y to x."""
        coef = self.doc.floats(el, "polycoef", a.get("polycoef", "0 1 0 0 0"), 5, at_most=True)
        coef += [0.0] * (5 - len(coef))
        if any(c != 0.0 for c in coef[2:]):
            raise self.doc.error(
                el, f'polycoef="{a.get("polycoef")}" couples the joints nonlinearly; only a '
                "linear coupling (a0 a1 0 0 0) is a mimic",
            )  # fmt: skip
        if x is None or coef[1] == 0.0:
            raise self.doc.error(
                el, f'holds joint "{y}" at a fixed value; lock it instead: '
                f"load_hand(locked_joints={{{y!r}: value}})",
            )  # fmt: skip
        if x == y:
            raise self.doc.error(el, f'couples joint "{y}" with itself')
        return coef[0], coef[1], x

    def _loop(self, el: Any, a: dict[str, str]) -> str:
        bodies = []
        for k in ("1", "2"):
            body = a.get(f"body{k}")
            site = a.get(f"site{k}")
            if site is not None:
                if site not in self.site_body:
                    raise self.doc.error(el, f'site{k}="{site}" is not a site of the file')
                body = self.site_body[site]
            if body is not None and body != _WORLD and body not in self.body_parent:
                raise self.doc.error(el, f'body{k}="{body}" is not a body of the file')
            bodies.append(body or _WORLD)
        up = self._ancestors(bodies[0])
        down = self._ancestors(bodies[1])
        common = next(b for b in up if b in down)
        loop = up[: up.index(common) + 1] + down[: down.index(common)][::-1] + [bodies[0]]
        return (
            "closes a kinematic loop " + " -> ".join(loop) + "; prehensile models hands that "
            "are kinematic trees (a four-bar linkage needs its closed chain, which a URDF "
            "cannot hold)"
        )

    def _ancestors(self, body: str) -> list[str]:
        out = [body]
        while out[-1] != _WORLD:
            out.append(self.body_parent[out[-1]])
        return out

    def _tendon(self, el: Any) -> None:
        doc = self.doc
        a = doc.attributes(el, "tendon")
        joints: list[tuple[str, float]] | None = None
        if el.tag == "fixed":
            joints = []
            for j in el.iterfind("joint"):
                name = j.get("joint")
                if name not in self.joints:
                    raise doc.error(j, f'joint="{name}" is not a hinge or slide joint of the file')
                coef = doc.floats(j, "coef", j.get("coef", "1"), 1)[0]
                if coef == 0.0:
                    raise doc.error(j, 'coef="0": the tendon does not depend on the joint')
                joints.append((name, coef))
        if el.get("name"):
            self.tendons[el.get("name")] = (el, joints)
        if doc.limited(el, a, "limited", "range"):
            warnings.warn(
                f"{doc.path}: {doc.where(el)}: the tendon's range is not translated; the hand "
                "accepts configurations that it excludes",
                PrehensileWarning,
                stacklevel=4,
            )
