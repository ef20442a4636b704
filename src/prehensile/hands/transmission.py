"""URDF ``<transmission>`` elements, and the joints that share an actuator coupled as mimics.

A robot description often says which joints one motor drives in its transmissions rather
than in ``<mimic>`` tags: TIAGo's Hey5 hand has three motors and 19 joints, each joint in a
transmission of its own that names the motor it shares. Read as independent joints, such a
hand has far too many DoF; :func:`transmission_mimics` turns the joints that share an
actuator into mimics of one of them (a leader), so that the coupling machinery of
:mod:`prehensile.hands.coupling` folds them into one DoF.

How a transmission is read (:func:`read_transmissions`):

- its joints are its ``<joint name>`` children and any other child whose tag ends in
  ``joint`` or ``Joint`` (PR2's ``<gap_joint>``, ``<passive_joint>``, ``<flexJoint>``);
  its actuators are its ``<actuator name>`` children and any child whose tag ends in
  ``actuator`` or ``Actuator`` (PR2's ``<rightActuator>``);
- the rate of a one-joint, one-actuator transmission is its ``mechanicalReduction`` (inside
  the ``<actuator>`` as ROS 1 writes it, or a child of the ``<transmission>`` as older files
  do, or a ``mechanicalReduction`` attribute), 1 if none is given. It is read as the joint's
  motion per unit of the actuator's: q_joint = rate · a. That is how Hey5's reducers use it
  (the motor's own joint has rate 1, each finger joint a fraction); note that ROS's
  ``SimpleTransmission`` divides instead (q = a / reduction). The rate enters only through
  ratios between joints that share an actuator, so the convention matters only there: pass
  a coupling to :func:`prehensile.load_hand` to read a file otherwise.

How the joints are coupled (:func:`transmission_mimics`), considering only the *free* joints
(movable, kept in the hand, without a ``<mimic>`` of their own and not named by a user
coupling): the one-joint transmissions that name the same actuator make one DoF; its
leader is the first of them whose rate is 1 (else the first), and every other joint j
mimics it with multiplier rate_j / rate_leader. A transmission with as many actuators as
free joints (a differential wrist) leaves them independent: its map is invertible, so the
joints' space is the DoF space. A transmission with fewer actuators than free joints cannot
be read as a linear coupling unless locked joints make up the difference:
:class:`~prehensile.errors.URDFError` says so and that a coupling (or ``<mimic>`` tags) is
needed. Locking the leader of a shared actuator locks the joints that follow it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

from ..errors import URDFError


@dataclasses.dataclass(frozen=True)
class Transmission:
    """One ``<transmission>`` of a URDF.

    Attributes:
        name: The transmission's name.
        kind: Its type (``<type>`` text or ``type`` attribute), "" if none.
        joints: Names of the joints it names (``<joint>``, ``<gap_joint>``, ...), in order.
        actuators: Names of its actuators, in order.
        rate: The ``mechanicalReduction`` of a one-joint, one-actuator transmission (1 if
            absent); None for any other.
    """

    name: str
    kind: str
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    rate: float | None


def read_transmissions(path: Path, root: Any) -> tuple[Transmission, ...]:
    """The ``<transmission>`` elements of a URDF's ``<robot>``.

    Args:
        path: The URDF file, for messages.
        root: The lxml element of ``<robot>``.

    Raises:
        URDFError: for a ``mechanicalReduction`` that is not a finite non-zero number.
    """
    out = []
    for k, el in enumerate(root.findall("transmission")):
        name = el.get("name") or f"transmission #{k}"
        kind = (el.findtext("type") or el.get("type") or "").strip()
        joints, actuators = [], []
        for child in el:
            tag = child.tag if isinstance(child.tag, str) else ""
            label = child.get("name")
            if not label:
                continue
            if tag == "joint" or tag.endswith(("_joint", "Joint")):
                joints.append(label)
            elif tag == "actuator" or tag.endswith(("_actuator", "Actuator")):
                actuators.append(label)
        rate = None
        if len(joints) == 1 and len(actuators) == 1:
            rate = _reduction(path, el, name)
        out.append(Transmission(name, kind, tuple(joints), tuple(actuators), rate))
    return tuple(out)


def _reduction(path: Path, el: Any, name: str) -> float:
    """The mechanicalReduction of a one-joint transmission, wherever the file writes it."""
    texts = [
        el.findtext("actuator/mechanicalReduction"),
        el.findtext("mechanicalReduction"),
        el.find("actuator").get("mechanicalReduction") if el.find("actuator") is not None else None,
    ]
    text = next((t for t in texts if t is not None and t.strip()), None)
    if text is None:
        return 1.0
    try:
        value = float(text)
    except ValueError:
        raise URDFError(
            path, f'transmission "{name}": mechanicalReduction "{text.strip()}" is not a number'
        ) from None
    if not math.isfinite(value) or value == 0:
        raise URDFError(
            path,
            f'transmission "{name}": mechanicalReduction {text.strip()} must be a finite '
            "non-zero number",
        )
    return value


def transmission_mimics(
    path: Path,
    transmissions: tuple[Transmission, ...],
    free: Collection[str],
    locked: Collection[str] = (),
) -> dict[str, tuple[str, float, float]]:
    """Mimics (leader, multiplier, 0) that couple the free joints sharing an actuator.

    Args:
        path: The URDF file, for messages.
        transmissions: The URDF's transmissions (:func:`read_transmissions`).
        free: The free joints (see the module docstring); transmissions are read on them only.
        locked: Joints about to be locked: they follow their leader's lock like any mimic,
            and are not counted against a transmission's actuators.

    Returns:
        follower joint -> (leader joint, multiplier, offset 0).

    Raises:
        URDFError: for a transmission that drives more free joints than it has actuators,
            which no linear coupling read from the file describes.
    """
    shared: dict[str, list[tuple[str, float, str]]] = {}
    driver: dict[str, str] = {}  # joint -> the actuator of its one-joint transmission
    for t in transmissions:
        joints = [j for j in t.joints if j in free]
        if not joints:
            continue
        if t.rate is not None:
            actuator = driver.setdefault(joints[0], t.actuators[0])
            if actuator != t.actuators[0]:
                raise URDFError(
                    path,
                    f'joint "{joints[0]}" is driven by two actuators ("{actuator}" and '
                    f'"{t.actuators[0]}", transmission "{t.name}"): not a coupling a joint can '
                    "follow; give one (load_hand(coupling=...)) or lock the joint",
                )
            shared.setdefault(t.actuators[0], []).append((joints[0], t.rate, t.name))
        elif len(t.actuators) < len([j for j in joints if j not in locked]):
            raise URDFError(
                path,
                f'transmission "{t.name}" ({t.kind or "no type"}) drives the joints '
                f"{', '.join(joints)} from {len(t.actuators)} actuator(s): it cannot be read "
                "as a linear coupling; give one (load_hand(coupling={dof: {joint: rate}}) or a "
                "grasp file's coupling), <mimic> tags, or lock the joints",
            )
    return _mimics(path, shared)


def _mimics(
    path: Path, shared: Mapping[str, list[tuple[str, float, str]]]
) -> dict[str, tuple[str, float, float]]:
    """The mimics of the joints that share an actuator (module docstring).

    Raises:
        URDFError: for two reductions whose ratio is not a finite non-zero number (1e300
            and 1e-300: the follower would move infinitely fast, or not at all).
    """
    out: dict[str, tuple[str, float, float]] = {}
    for group in shared.values():
        joints = list(dict.fromkeys(j for j, _, _ in group))
        if len(joints) < 2:
            continue
        rates = {j: r for j, r, _ in group}
        names = {j: n for j, _, n in group}
        leader = next((j for j in joints if rates[j] == 1.0), joints[0])
        for joint in joints:
            if joint != leader:
                ratio = rates[joint] / rates[leader]
                if not (math.isfinite(ratio) and ratio != 0):
                    raise URDFError(
                        path,
                        f'transmissions "{names[joint]}" and "{names[leader]}" share an '
                        f"actuator with mechanicalReductions {rates[joint]:g} and "
                        f'{rates[leader]:g}: joint "{joint}" would follow "{leader}" at the '
                        f"rate {ratio:g}; give reductions of comparable size, or a coupling",
                    )
                out[joint] = (leader, ratio, 0.0)
    return out
