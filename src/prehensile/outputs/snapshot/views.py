"""What a snapshot draws, checked: the grasp, its results, the object, as drawing records.

:func:`unpack` takes a Grasp or a report; :func:`contact_views` checks that a force-closure
result belongs to the grasp and says how each contact is drawn (inside, marginal or violated,
by its friction margin σ_f of Eq. (11)); :func:`object_view` reads an object's drawing
interface; :func:`check_constraints` refuses a free-motion cone of another grasp;
:func:`limit_violations` names the joints a configuration puts outside their limits (a grasp
analysed with ``check_limits=False``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidInputError
from ...hands.coupling import LIMIT_TOL
from ...model.grasp import Grasp
from ...model.grasp_matrix import constraint_matrix

FloatArray = NDArray[np.float64]

#: A contact whose friction margin is within this fraction of its force, |σ_f| ≤ r‖D p‖, is
#: drawn as marginal (about 1° from the cone's surface for a 45° cone).
MARGINAL_RTOL = 0.02
#: A contact carrying less than this fraction of the largest contact force counts as
#: unloaded, hence marginal: it sits at the apex of its cone.
UNLOADED_RTOL = 1e-6
#: Results must belong to the grasp: certificate forces with ‖G p‖ above this fraction of
#: ‖G‖‖p‖, or a free-motion cone whose constraint columns differ from the grasp's by more
#: than this (as unit vectors), are refused.
RESULT_RTOL = 1e-6


@dataclass(frozen=True)
class ContactView:
    """How one contact is drawn.

    Attributes:
        label: The contact's label.
        status: ``"inside"``, ``"marginal"``, ``"violated"`` or ``"contact"`` (no result).
        margin: σ_f of Eq. (11) from the force-closure result (negative inside), or None.
        force: The certificate contact force p_i (world frame), or None.
    """

    label: str
    status: str
    margin: float | None
    force: FloatArray | None


def unpack(value: Any) -> tuple[Any, Any]:
    """(grasp, report or None) from a Grasp or anything carrying one as ``.grasp``."""
    if isinstance(value, Grasp):
        return value, None
    inner = getattr(value, "grasp", None)
    if isinstance(inner, Grasp):
        return inner, value
    raise InvalidInputError(
        f"snapshot needs a prehensile.Grasp or a GraspReport, got {type(value).__name__}"
    )


def contact_views(grasp: Any, result: Any) -> list[ContactView]:
    """How each contact is drawn, from a force-closure result (or none).

    Raises:
        InvalidInputError: for a result that is not a force-closure result of this grasp.
    """
    contacts = grasp.contacts
    if result is None:
        return [ContactView(c.label, "contact", None, None) for c in contacts]
    forces = getattr(result, "contact_forces", None)
    margins = getattr(result, "friction_margins", None)
    if forces is None or margins is None:
        raise InvalidInputError(
            "force_closure must be a force-closure result with contact_forces and "
            f"friction_margins, got {type(result).__name__}"
        )
    forces = [np.asarray(f, dtype=float).reshape(-1) for f in forces]
    margins = np.asarray(margins, dtype=float).reshape(-1)
    if len(forces) != len(contacts) or margins.size != len(contacts):
        raise InvalidInputError(
            f"the force-closure result has {len(forces)} contact forces and {margins.size} "
            f"margins, but the grasp has {len(contacts)} contacts"
        )
    loads = []
    for c, f in zip(contacts, forces, strict=True):
        if f.size != c.n_components or not np.isfinite(f).all():
            raise InvalidInputError(
                f"{c.label}: the force-closure result gives {f.tolist()}, not "
                f"{c.n_components} finite force components ({c.model})"
            )
        loads.append(float(np.linalg.norm(c.norm_weights * f)))
    p = np.concatenate(forces)
    residual = float(np.linalg.norm(grasp.G @ p))
    if residual > RESULT_RTOL * float(np.linalg.norm(grasp.G, 2)) * float(np.linalg.norm(p)):
        raise InvalidInputError(
            f"the force-closure result's contact forces are not internal forces of this grasp "
            f"(‖G p‖ = {residual:.3g}): it was computed for another grasp"
        )
    largest = max(loads, default=0.0)
    views = []
    for c, f, sigma, load in zip(contacts, forces, margins, loads, strict=True):
        if load <= UNLOADED_RTOL * largest or abs(sigma) <= MARGINAL_RTOL * load:
            status = "marginal"
        else:
            status = "inside" if sigma < 0 else "violated"  # σ_f < 0 inside (Eq. 11)
        views.append(ContactView(c.label, status, float(sigma), f))
    return views


@dataclass(frozen=True)
class ObjectView:
    """The drawing interface of a grasped object.

    Shape, dimensions, pose, and the vertices and faces (object frame) of hulls and meshes.
    """

    shape: str
    dims: dict[str, Any]
    pose: FloatArray
    vertices: FloatArray | None
    faces: NDArray[np.int64] | None
    name: str

    def world_points(self) -> FloatArray:
        """Points whose bounding box contains the object (world frame)."""
        if self.vertices is not None:
            local = self.vertices
        else:
            h = half_extents(self.shape, self.dims)
            local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        return np.asarray(local @ self.pose[:3, :3].T + self.pose[:3, 3])


def half_extents(shape: str, d: dict[str, Any]) -> FloatArray:
    """Half the bounding box of a primitive shape in its own frame."""
    if shape == "sphere":
        return np.full(3, float(d["radius"]))
    if shape == "box":
        return 0.5 * np.asarray(d["size"], dtype=float)
    r, half = float(d["radius"]), 0.5 * float(d["length"])
    return np.array([r, r, half + (r if shape == "capsule" else 0.0)])


def object_view(obj: Any) -> ObjectView | None:
    """The drawing interface of an object, as :mod:`prehensile.objects` has it.

    ``shape`` (a name), ``dimensions`` (a dict), ``pose`` (4 x 4) and, for hulls and meshes,
    ``vertices`` and ``faces`` in the object frame.
    """
    if obj is None:
        return None
    shape = getattr(obj, "shape", None)
    if not isinstance(shape, str) or not hasattr(obj, "pose") or not hasattr(obj, "dimensions"):
        raise InvalidInputError(
            f"cannot draw the grasp's object {type(obj).__name__}: it needs a shape name, "
            "dimensions, a pose and (for hulls and meshes) vertices and faces"
        )
    name = str(getattr(obj, "name", None) or shape)
    try:
        pose = np.asarray(obj.pose, dtype=float)
        dims = dict(obj.dimensions)
        vertices = getattr(obj, "vertices", None)
        faces = getattr(obj, "faces", None)
        if vertices is not None:
            vertices = np.asarray(vertices, dtype=float).reshape(-1, 3)
            if faces is None:
                raise ValueError("it has vertices but no faces")
            faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        view = ObjectView(shape, dims, pose, vertices, faces, name)
        points = view.world_points()
    except (TypeError, ValueError, KeyError) as exc:
        raise InvalidInputError(f"cannot draw the object {name!r} ({shape}): {exc}") from None
    if pose.shape != (4, 4) or not np.isfinite(points).all():
        raise InvalidInputError(f"cannot draw the object {name!r}: its pose or size is not finite")
    return view


@dataclass(frozen=True)
class LimitViolation:
    """A joint outside its limits at the grasp's configuration.

    Attributes:
        joint: The joint's name: an actuated DoF, or a joint several DoF drive together.
        value: Its value there (rad or m).
        lower: Its lower limit.
        upper: Its upper limit.
    """

    joint: str
    value: float
    lower: float
    upper: float

    def text(self) -> str:
        """``name = value (limits [lower, upper])``, four significant digits."""
        return f"{self.joint} = {self.value:.4g} (limits [{self.lower:.4g}, {self.upper:.4g}])"


def limit_violations(hand: Any, q: Any) -> tuple[LimitViolation, ...]:
    """The joints that configuration q puts outside their limits, as the hand checks them.

    The hand's test of ``check_limits``: each actuated DoF against the limits its joints
    imply (``lower``, ``upper``), and each joint several DoF drive (``mixed_rows``) against
    its own, both widened by :data:`~prehensile.hands.coupling.LIMIT_TOL`. A hand without
    limits (a stand-in with no ``lower``) has none to violate.
    """
    lower, upper = getattr(hand, "lower", None), getattr(hand, "upper", None)
    if q is None or lower is None or upper is None:
        return ()
    z = np.asarray(q, dtype=float).reshape(-1)
    out = [
        LimitViolation(name, float(v), float(lo), float(hi))
        for name, v, lo, hi in zip(hand.joint_names, z, lower, upper, strict=True)
        if v < lo - LIMIT_TOL or v > hi + LIMIT_TOL
    ]
    for r in np.asarray(getattr(hand, "mixed_rows", ()), dtype=np.intp):
        v = float(hand.coupling[r] @ z + hand.offset[r])
        lo, hi = float(hand.full_lower[r]), float(hand.full_upper[r])
        if v < lo - LIMIT_TOL or v > hi + LIMIT_TOL:
            out.append(LimitViolation(hand.full_joint_names[r], v, lo, hi))
    return tuple(out)


def point3(v: ArrayLike) -> FloatArray:
    """A 2-D or 3-D point or vector as a 3-vector (planar contacts lie in z = 0)."""
    a = np.asarray(v, dtype=float).reshape(-1)
    return a if a.size == 3 else np.append(a, 0.0)  # planar contacts lie in z = 0


def check_constraints(grasp: Any, A: FloatArray) -> None:
    """Refuse a free-motion cone computed from another constraint matrix than the grasp's."""
    own = constraint_matrix(grasp)
    if A.shape == own.shape:
        unit = A / np.maximum(np.linalg.norm(A, axis=0), np.finfo(float).tiny)
        own_unit = own / np.linalg.norm(own, axis=0)
        if np.abs(unit - own_unit).max() <= RESULT_RTOL:
            return
    raise InvalidInputError(
        "free_motion was computed for another constraint matrix than this grasp's (other "
        "contacts, or moments about another point than object_origin)"
    )
