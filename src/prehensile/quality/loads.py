"""External loads on the grasped object: a wrench, or a mass under gravity in N orientations.

A :class:`Load` is what the grasp must resist. The equilibrium of the object is

    G p + w = 0,

w the load's wrench about ``grasp.object_origin`` (force; moment), p the contact forces the
hand applies. (The paper's Eq. (7), w = G p, names the wrench the contacts supply; here w is
the load itself, its opposite.) A load is either

* a wrench w, d entries (6: force and moment; 3 for a planar grasp: fx, fy, mz), or several
  as the rows of an N x d array;
* a mass m (kg) with centre of mass c and gravity g (m/s²): the weight m g applied at c,

      w = (m g, (c − o) × m g)        (planar: (m g, (c − o)_x m g_y − (c − o)_y m g_x)),

  o the grasp's ``object_origin``. ``gravity`` may be N x 3 (N x 2 in the plane): the object
  in N orientations, seen from the object's frame (:func:`gravity_directions` makes a set
  spread evenly over the sphere or the circle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..numerics.jsonable import jsonable
from ..numerics.validation import (
    MAX_COORDINATE,
    MAX_COUNT,
    REPRESENTABLE,
    as_floats,
    as_scalar,
    is_real_number,
    require_bounded,
    summary,
)

FloatArray = NDArray[np.float64]

#: Standard gravity (m/s²), the default magnitude of :func:`gravity_directions` and of a
#: mass's gravity (pointing down −z, or −y for a planar grasp).
STANDARD_GRAVITY = 9.80665
#: Gravity vectors shorter than this (m/s²) are refused as having no direction.
MIN_GRAVITY = 1e-12


@dataclass(frozen=True, eq=False)
class Load:
    """An external load on the object: a wrench (or several), or a mass under gravity.

    Build one with ``Load(wrench=w)`` or ``Load(mass=m, center_of_mass=c, gravity=g)``.

    Attributes:
        wrench: The given wrench(es), N x d (d = 6, or 3 planar), or None for a mass.
        mass: The mass (kg), or None for a wrench.
        center_of_mass: Where the weight acts (world frame, m), or None: the grasp's
            ``object_origin``.
        gravity: N x k gravity vectors (m/s², k = 3 or 2), or None: (0, 0, −g₀) in space,
            (0, −g₀) in the plane, g₀ = :data:`STANDARD_GRAVITY`.
    """

    wrench: FloatArray | None
    mass: float | None
    center_of_mass: FloatArray | None
    gravity: FloatArray | None

    def __init__(
        self,
        wrench: ArrayLike | None = None,
        *,
        mass: float | None = None,
        center_of_mass: ArrayLike | None = None,
        gravity: ArrayLike | None = None,
    ) -> None:
        if wrench is not None and (mass is not None or center_of_mass is not None):
            raise InvalidInputError("give a Load a wrench or a mass (with its centre), not both")
        if wrench is None and mass is None:
            raise InvalidInputError("a Load needs a wrench or a mass")
        w = m = c = gv = None
        if wrench is not None:
            if gravity is not None:
                raise InvalidInputError("Load.gravity goes with a mass, not with a wrench")
            w = _rows(wrench, "Load.wrench", (6, 3), REPRESENTABLE)
        else:
            m = as_scalar(mass, "Load.mass", limit=REPRESENTABLE)
            if m < 0:
                raise InvalidInputError(f"Load.mass = {m} is negative")
            if center_of_mass is not None:
                c = _rows(center_of_mass, "Load.center_of_mass", (3, 2), MAX_COORDINATE)
                if c.shape[0] != 1:
                    raise InvalidInputError("Load.center_of_mass must be one point")
                c = c[0]
            if gravity is not None:
                gv = _rows(gravity, "Load.gravity", (3, 2), REPRESENTABLE)
                lengths = np.sqrt(np.einsum("ij,ij->i", gv, gv))
                short = np.flatnonzero(~(lengths >= MIN_GRAVITY))
                if short.size:
                    i = int(short[0])
                    where = "" if gv.shape[0] == 1 else f"[{i}]"
                    raise InvalidInputError(
                        f"Load.gravity{where} = {gv[i].tolist()} has zero length: it gives "
                        "the weight no direction"
                    )
            if c is not None and gv is not None and c.size != gv.shape[1]:
                raise InvalidInputError(
                    f"Load.center_of_mass has {c.size} coordinates but Load.gravity {gv.shape[1]}"
                )
        for name, value in (("wrench", w), ("center_of_mass", c), ("gravity", gv)):
            if value is not None:
                value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "mass", m)

    @property
    def count(self) -> int:
        """Number of wrenches the load stands for (gravity directions, or wrench rows)."""
        if self.wrench is not None:
            return int(self.wrench.shape[0])
        return 1 if self.gravity is None else int(self.gravity.shape[0])

    def wrenches(self, grasp: Any) -> FloatArray:
        """The load's wrenches about ``grasp.object_origin``: N x d (module docstring).

        Args:
            grasp: A :class:`~prehensile.Grasp` (its ``d`` and ``object_origin``).

        Raises:
            InvalidInputError: naming the field whose size does not fit the grasp's d.
        """
        d = int(grasp.d)
        if self.wrench is not None:
            if self.wrench.shape[1] != d:
                raise InvalidInputError(
                    f"Load.wrench has {self.wrench.shape[1]} entries but this grasp's wrenches "
                    f"have {d} (6 in space: force, moment; 3 in the plane: fx, fy, mz)"
                )
            return np.array(self.wrench)
        k = 3 if d == 6 else 2
        origin = np.asarray(grasp.object_origin, dtype=float)
        centre = origin if self.center_of_mass is None else self.center_of_mass
        if centre.size != k:
            raise InvalidInputError(
                f"Load.center_of_mass has {centre.size} coordinates; this grasp needs {k}"
            )
        if self.gravity is None:
            g = np.zeros((1, k))
            g[0, -1] = -STANDARD_GRAVITY
        else:
            g = self.gravity
            if g.shape[1] != k:
                raise InvalidInputError(
                    f"Load.gravity has {g.shape[1]} coordinates; this grasp needs {k}"
                )
        assert self.mass is not None
        force = self.mass * g
        r = centre - origin
        if k == 3:
            moment = np.cross(r, force)
        else:
            moment = (r[0] * force[:, 1] - r[1] * force[:, 0])[:, None]
        out = np.hstack([force, moment])
        return require_bounded(out, "the load's wrench", REPRESENTABLE)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary of the given fields."""
        out: dict[str, Any] = jsonable(
            {
                "wrench": self.wrench,
                "mass": self.mass,
                "center_of_mass": self.center_of_mass,
                "gravity": self.gravity,
            }
        )
        return out

    def __repr__(self) -> str:
        if self.wrench is not None:
            return f"Load(wrench={summary(self.wrench.tolist())})"
        return f"Load(mass={self.mass}, count={self.count})"


def wrenches_of(load: Load | ArrayLike, grasp: Any) -> FloatArray:
    """The N x d wrenches of a :class:`Load`, or of a wrench array given directly.

    An array (d entries, or N x d) is checked as ``Load(wrench=...)`` checks it, without
    building the Load.

    Raises:
        InvalidInputError: naming ``Load.wrench`` (or the Load's field).
    """
    if isinstance(load, Load):
        return load.wrenches(grasp)
    d = int(grasp.d)
    if isinstance(load, np.ndarray) and load.dtype == np.float64 and load.shape == (d,):
        arr = load.copy()
    else:
        arr = as_floats(load, "Load.wrench", "a vector")
    if arr.ndim == 1 and arr.size == d:
        arr = arr.reshape(1, d)
        if float(np.abs(arr).max()) <= REPRESENTABLE:  # finite and representable
            return arr
    return Load(wrench=arr).wrenches(grasp)


def gravity_directions(
    count: int, planar: bool = False, magnitude: float = STANDARD_GRAVITY
) -> FloatArray:
    """``count`` gravity vectors spread evenly over the sphere (the circle if ``planar``).

    The object in ``count`` orientations, as seen from its own frame. On the sphere, the
    Fibonacci lattice: z_k = 1 − (2k + 1)/count, azimuth k · π(3 − √5); in the plane, angles
    2πk/count. Each vector has length ``magnitude``.

    Raises:
        InvalidInputError: for a count that is not a positive integer (at most
            ``MAX_COUNT``), a ``planar`` that is not a bool, or a magnitude that is not
            finite and > 0.
    """
    # 1 <= count <= MAX_COUNT first: it refuses NaN and inf before int() sees them
    if not (is_real_number(count) and 1 <= count <= MAX_COUNT and int(count) == count):
        raise InvalidInputError(
            f"count = {summary(count)} must be an integer from 1 to {MAX_COUNT}"
        )
    if not isinstance(planar, (bool, np.bool_)):
        raise InvalidInputError(f"planar = {summary(planar)} must be True or False")
    g = as_scalar(magnitude, "magnitude", limit=REPRESENTABLE)
    if not g > 0:
        raise InvalidInputError(f"magnitude = {g} must be > 0")
    k = np.arange(int(count), dtype=float)
    if planar:
        angle = 2.0 * math.pi * k / count
        return g * np.column_stack([np.cos(angle), np.sin(angle)])
    z = 1.0 - (2.0 * k + 1.0) / count
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return g * np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])


def _rows(value: ArrayLike, what: str, sizes: tuple[int, int], limit: float) -> FloatArray:
    """``value`` as an N x k float array (one vector is one row), k one of ``sizes``."""
    arr = as_floats(value, what, "a vector")
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] not in sizes or arr.shape[0] == 0:
        raise InvalidInputError(
            f"{what} must have {sizes[0]} entries (or {sizes[1]} for a planar grasp), or be "
            f"N rows of them; got shape {np.shape(value)}"
        )
    if not np.isfinite(arr).all():
        row = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        where = "" if arr.shape[0] == 1 else f"[{row}]"
        raise InvalidInputError(f"{what}{where} has non-finite entries: {arr[row].tolist()}")
    return require_bounded(arr, what, limit)
