"""The load fields of a grasp file: ``load`` and ``effort_limits``, parsed and then resolved.

Schema (both optional; ``effort_limits`` only with a ``load``)::

    load:                          # a mass under gravity ...
      mass: 0.3                    # kg, > 0
      center_of_mass: [0, 0, 0.02] # where the weight acts (world frame, m; 2 numbers planar);
                                   # default: object_origin
      gravity: [0, 0, -9.81]       # m/s²; default (0, 0, −9.80665), (0, −9.80665) planar
      gravity_directions: 100      # also the capacity with the object in 100 orientations
                                   # (spread evenly, |gravity| long), or a list of vectors
    load:                          # ... or a wrench about object_origin
      wrench: [0, 0, -3, 0, 0, 0]  # N and N·m: fx, fy, fz, mx, my, mz (planar: fx, fy, mz)
    effort_limits:                 # overrides of the hand's <limit effort>, by DoF name
      left_jaw_joint: 40.0         # N or N·m, >= 0 (0: no torque; .inf: unbounded)

``effort_limits`` may also be a list, one value per actuated DoF in the hand's order.
:func:`parse_loads` checks what the file alone can tell (types, signs, lengths, a zero
gravity); :func:`load_options` checks the rest against the grasp built from the file (the
grasp's dimension, the hand's DoF names) and gives :func:`~prehensile.analyse` its keyword
arguments. Every problem is a :class:`~prehensile.SpecError` naming the file and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..quality.loads import MIN_GRAVITY, Load
from .spec_validator import SpecValidator, describe, number

#: Most gravity directions a grasp file may ask for (the capacity over 100 directions of an
#: Allegro grasp takes about 12 ms; this many, about a second).
MAX_DIRECTIONS = 10_000
_LOAD_FIELDS = ("mass", "center_of_mass", "gravity", "gravity_directions", "wrench")
_MASS_FIELDS = ("mass", "center_of_mass", "gravity", "gravity_directions")


@dataclass(frozen=True)
class LoadSpec:
    """The ``load`` and ``effort_limits`` of a grasp file, checked as far as the file goes.

    Attributes:
        source: The grasp file (named in the errors of :func:`load_options`).
        mass: kg, or None for a wrench.
        center_of_mass: m, or None (the object origin).
        gravity: m/s², or None (the default).
        wrench: N and N·m about the object origin, or None for a mass.
        gravity_directions: A count, the vectors, or None.
        effort_limits: {DoF: limit}, one limit per DoF, or None (the hand's).
    """

    source: Path | None
    mass: float | None = None
    center_of_mass: tuple[float, ...] | None = None
    gravity: tuple[float, ...] | None = None
    wrench: tuple[float, ...] | None = None
    gravity_directions: int | tuple[tuple[float, ...], ...] | None = None
    effort_limits: dict[str, float] | tuple[float, ...] | None = None


def parse_loads(v: SpecValidator, data: Mapping[str, Any]) -> LoadSpec | None:
    """The file's ``load`` and ``effort_limits`` (None when it has no load).

    Raises:
        SpecError: naming the field (``load.mass``, ``effort_limits.left_jaw_joint``, ...).
    """
    raw = data.get("load")
    limits = _effort_limits(v, data.get("effort_limits"))
    if raw is None:
        if limits is not None:
            raise v.error("effort_limits", "goes with a load: give the file a load too")
        return None
    if not isinstance(raw, Mapping):
        raise v.error("load", f"expected a mapping (mass, center_of_mass, gravity, or wrench), "
                      f"got {describe(raw)}")  # fmt: skip
    v.fields(raw, _LOAD_FIELDS, "load")
    if raw.get("wrench") is not None:
        both = next((k for k in _MASS_FIELDS if raw.get(k) is not None), None)
        if both is not None:
            raise v.error(f"load.{both}", "give the load a wrench or a mass, not both")
        w = raw["wrench"]
        if not isinstance(w, list) or len(w) not in (3, 6):
            raise v.error("load.wrench", "expected 6 numbers (fx, fy, fz, mx, my, mz; planar: "
                          f"3, fx, fy, mz), got {describe(w)}")  # fmt: skip
        wrench = tuple(v.finite(x, f"load.wrench[{i}]") for i, x in enumerate(w))
        return LoadSpec(v.source, wrench=wrench, effort_limits=limits)
    if raw.get("mass") is None:
        raise v.error("load.mass", "required: a mass (kg, with center_of_mass and gravity) or "
                      "a wrench")  # fmt: skip
    mass = v.positive(raw["mass"], "load.mass")
    centre = v.vector(raw, "center_of_mass", None, path="load.center_of_mass")
    gravity = v.vector(raw, "gravity", None, path="load.gravity")
    if gravity is not None:
        _nonzero(v, gravity, "load.gravity")
    if centre is not None and gravity is not None and len(centre) != len(gravity):
        raise v.error("load.gravity", f"{len(gravity)} numbers, but center_of_mass has "
                      f"{len(centre)}")  # fmt: skip
    return LoadSpec(
        v.source,
        mass=mass,
        center_of_mass=centre,
        gravity=gravity,
        gravity_directions=_directions(v, raw.get("gravity_directions")),
        effort_limits=limits,
    )


def load_options(loads: LoadSpec | None, grasp: Grasp) -> dict[str, Any]:
    """The keyword arguments of :func:`~prehensile.analyse` for the file's load ({} if none).

    Raises:
        SpecError: naming the field whose size does not fit the grasp (``load.wrench``,
            ``load.center_of_mass``, ...) or a DoF the hand does not have.
    """
    if loads is None:
        return {}
    v = SpecValidator(loads.source)
    d = int(grasp.d)
    k = 3 if d == 6 else 2
    kind = "spatial" if d == 6 else "planar"
    if loads.wrench is not None and len(loads.wrench) != d:
        what = "fx, fy, fz, mx, my, mz" if d == 6 else "fx, fy, mz"
        raise v.error("load.wrench", f"this {kind} grasp needs {d} numbers ({what}), "
                      f"got {len(loads.wrench)}")  # fmt: skip
    vectors = [("load.center_of_mass", loads.center_of_mass), ("load.gravity", loads.gravity)]
    if isinstance(loads.gravity_directions, tuple):
        vectors += [(f"load.gravity_directions[{i}]", g)
                    for i, g in enumerate(loads.gravity_directions)]  # fmt: skip
    for path, vec in vectors:
        if vec is not None and len(vec) != k:
            raise v.error(path, f"this {kind} grasp needs {k} numbers, got {len(vec)}")
    out: dict[str, Any] = {}
    try:
        if loads.wrench is not None:
            out["load"] = Load(wrench=list(loads.wrench))
        else:
            out["load"] = Load(
                mass=loads.mass, center_of_mass=loads.center_of_mass, gravity=loads.gravity
            )
    except InvalidInputError as exc:
        raise v.error("load", str(exc)) from exc
    if loads.gravity_directions is not None:
        g = loads.gravity_directions
        out["gravity_directions"] = g if isinstance(g, int) else [list(x) for x in g]
    if loads.effort_limits is not None:
        out["effort_limits"] = _resolve_limits(v, loads.effort_limits, grasp)
    return out


def _resolve_limits(
    v: SpecValidator, limits: dict[str, float] | tuple[float, ...], grasp: Grasp
) -> dict[str, float] | list[float]:
    """The effort limits checked against the hand's actuated DoF."""
    hand = grasp.hand
    names = tuple(getattr(hand, "joint_names", ()))
    label = getattr(hand, "name", "the hand")
    if isinstance(limits, dict):
        for name in limits:
            if name not in names:
                raise v.error(f"effort_limits.{name}",
                              f"not an actuated DoF of {label}: {list(names)}")  # fmt: skip
        return dict(limits)
    if len(limits) != len(names):
        raise v.error("effort_limits", f"{label} has {len(names)} actuated DoF {list(names)}, "
                      f"got {len(limits)} limits")  # fmt: skip
    return list(limits)


def _effort_limits(v: SpecValidator, raw: Any) -> dict[str, float] | tuple[float, ...] | None:
    """``effort_limits``: {DoF: limit} or a list, each limit >= 0 or .inf."""
    if raw is None:
        return None
    if isinstance(raw, Mapping):
        if not raw:
            raise v.error("effort_limits", "expected a mapping {DoF name: limit}, got an empty one")
        out = {}
        for key, value in raw.items():
            if not isinstance(key, str) or not key:
                raise v.error("effort_limits", f"DoF names must be strings, got {describe(key)}")
            out[key] = _limit(v, value, f"effort_limits.{key}")
        return out
    if not isinstance(raw, list) or not raw:
        raise v.error("effort_limits", "expected a mapping {DoF name: limit} or one limit per "
                      f"DoF, got {describe(raw)}")  # fmt: skip
    return tuple(_limit(v, x, f"effort_limits[{i}]") for i, x in enumerate(raw))


def _limit(v: SpecValidator, value: Any, path: str) -> float:
    """One effort limit: a number >= 0 (N or N·m), or .inf for an unbounded DoF."""
    if isinstance(value, float) and value == math.inf:
        return value
    x = v.finite(value, path)
    if x < 0:
        raise v.error(path, f"expected a limit >= 0 (N or N·m; .inf: unbounded), got {number(x)}")
    return x


def _directions(v: SpecValidator, raw: Any) -> int | tuple[tuple[float, ...], ...] | None:
    """``gravity_directions``: a count in [1, MAX_DIRECTIONS], or a list of gravity vectors."""
    path = "load.gravity_directions"
    if raw is None:
        return None
    if isinstance(raw, list):
        if not raw or len(raw) > MAX_DIRECTIONS:
            raise v.error(path, f"expected 1 to {MAX_DIRECTIONS} gravity vectors, got {len(raw)}")
        out: list[tuple[float, ...]] = []
        for i, item in enumerate(raw):
            vec = v.vector({"g": item}, "g", None, path=f"{path}[{i}]")
            assert vec is not None
            _nonzero(v, vec, f"{path}[{i}]")
            if len(vec) != len(out[0] if out else vec):
                raise v.error(f"{path}[{i}]", f"{len(vec)} numbers, but [0] has {len(out[0])}")
            out.append(vec)
        return tuple(out)
    if isinstance(raw, bool) or not isinstance(raw, int) or not 1 <= raw <= MAX_DIRECTIONS:
        raise v.error(path, f"expected a count from 1 to {MAX_DIRECTIONS} or a list of gravity "
                      f"vectors, got {describe(raw)}")  # fmt: skip
    return raw


def _nonzero(v: SpecValidator, vec: tuple[float, ...], path: str) -> None:
    """Refuse a gravity vector too short to give the weight a direction."""
    if math.sqrt(math.fsum(x * x for x in vec)) < MIN_GRAVITY:
        raise v.error(path, f"{list(vec)} has zero length: it gives the weight no direction")
