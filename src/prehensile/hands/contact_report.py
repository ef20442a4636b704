"""What contact detection reports: detected contacts, their report, and a closing's outcome.

Plain frozen records (:class:`DetectedContact`, :class:`ContactReport`,
:class:`FingerOutcome`, :class:`CloseResult`), made by
:func:`~prehensile.find_contacts` and :func:`~prehensile.close_hand`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Literal, overload

import numpy as np
from numpy.typing import NDArray

from ..model.contact import Contact, ContactPatch, contact_patches
from .collision import GJK_TOLERANCE
from .contact_options import ContactOptions
from .objects import GraspObject

#: Why a DoF stopped in :func:`~prehensile.close_hand`.
StopReason = Literal["contact", "limit", "iterations", "not moved"]


@dataclass(frozen=True, eq=False)
class DetectedContact:
    """One hand geometry near the object.

    Attributes:
        contact: The contact for grasp analysis: the point on the object's surface, the
            normal into the object, the link, the friction and model asked for.
        link: The hand link the geometry belongs to.
        geometry: Name of the collision geometry (Pinocchio's ``GeometryObject.name``).
        distance: Signed distance (m) between the geometry and the object: > 0 a gap,
            < 0 penetration (for a patch vertex, its geometry's).
        hand_point: The witness point on the hand geometry (world frame); ``hand_point −
            contact.position`` is ``distance`` times the outward normal. For a patch vertex,
            the matching corner of the hand's side of coal's patch (at ``distance`` from the
            object's side along the normal; on the pad itself where the pad is parallel to
            the face).
    """

    contact: Contact
    link: str
    geometry: str
    distance: float
    hand_point: NDArray[np.float64]

    @property
    def depth(self) -> float:
        """Penetration depth (m): −distance if the geometry penetrates the object, else 0."""
        return max(0.0, -self.distance)

    @property
    def penetrating(self) -> bool:
        """Whether the geometry penetrates the object: distance below −:data:`GJK_TOLERANCE`.

        coal resolves signed distances to about its GJK/EPA tolerance, so a geometry exactly
        on the surface may come out a few 1e-11 m negative; that is touching, not
        penetrating.
        """
        return self.distance < -GJK_TOLERANCE

    @property
    def point(self) -> NDArray[np.float64]:
        """The contact point on the object's surface (world frame)."""
        return self.contact.position

    @property
    def normal(self) -> NDArray[np.float64]:
        """Unit normal into the object at ``point`` (world frame)."""
        return self.contact.normal


@dataclass(frozen=True, eq=False)
class ContactReport(Sequence[DetectedContact]):
    """The contacts :func:`find_contacts` found, a sequence of :class:`DetectedContact`.

    Attributes:
        detected: The detected contacts, in the order of the hand's collision geometries.
        tolerance: The distance (m) under which a geometry counted as touching.
        penetration_tolerance: Depth (m) beyond which :attr:`penetrating` lists a contact.
    """

    detected: tuple[DetectedContact, ...]
    tolerance: float
    penetration_tolerance: float = 0.0

    @property
    def contacts(self) -> list[Contact]:
        """The contacts as :class:`~prehensile.Contact` (for :meth:`Hand.grasp`)."""
        return [d.contact for d in self.detected]

    @property
    def patches(self) -> tuple[ContactPatch, ...]:
        """The contact patches: the vertex contacts of each face or edge contact, together.

        One :class:`~prehensile.ContactPatch` per touching geometry whose contact is a
        polygon or a segment (``patches="vertices"``, the default); the contacts of a
        single point belong to none.
        """
        return contact_patches(self.contacts)

    @property
    def links(self) -> tuple[str, ...]:
        """The links in contact, without repeats, in order."""
        return tuple(dict.fromkeys(d.link for d in self.detected))

    @property
    def penetrating(self) -> tuple[DetectedContact, ...]:
        """The contacts deeper than ``penetration_tolerance`` inside the object."""
        return tuple(d for d in self.detected if d.depth > self.penetration_tolerance)

    @property
    def max_depth(self) -> float:
        """Largest penetration depth (m), 0 if nothing penetrates."""
        return max((d.depth for d in self.detected), default=0.0)

    def by_link(self) -> dict[str, DetectedContact]:
        """The nearest detected contact of each link."""
        out: dict[str, DetectedContact] = {}
        for d in self.detected:
            if d.link not in out or d.distance < out[d.link].distance:
                out[d.link] = d
        return out

    @overload
    def __getitem__(self, i: int) -> DetectedContact: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[DetectedContact, ...]: ...

    def __getitem__(self, i: int | slice) -> DetectedContact | tuple[DetectedContact, ...]:
        """The i-th detected contact (or a slice of them)."""
        return self.detected[i]

    def __len__(self) -> int:
        return len(self.detected)

    def __iter__(self) -> Iterator[DetectedContact]:
        return iter(self.detected)

    def summary(self) -> str:
        """One line per contact (a patch: one line, then its vertices): link, gap, point."""
        if not self.detected:
            return f"no hand geometry within {self.tolerance:g} m of the object"
        lines = []
        patches = {p.name: p for p in self.patches}
        for d in self.detected:
            gap = f"penetrates by {d.depth:.3g} m" if d.penetrating else f"gap {d.distance:.3g} m"
            patch = patches.pop(d.contact.patch, None) if d.contact.patch else None
            if patch is not None:
                centroid = (np.round(patch.centroid, 6) + 0.0).tolist()
                lines.append(
                    f"{d.link} ({d.geometry}): {gap}, patch of {len(patch)} vertices, area "
                    f"{patch.area:.3g} m², centroid {centroid}, "
                    f"normal {(np.round(patch.normal, 6) + 0.0).tolist()}"
                )
            if d.contact.patch:
                lines.append(f"  vertex {d.contact.label}: {np.round(d.point, 6).tolist()}")
                continue
            lines.append(
                f"{d.link} ({d.geometry}): {gap}, point {np.round(d.point, 6).tolist()}, "
                f"normal {np.round(d.normal, 6).tolist()}"
            )
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class FingerOutcome:
    """What one finger did in :func:`close_hand`.

    Attributes:
        fingertip: The fingertip link naming the finger.
        links: The links of the finger (those its joints move).
        touched: Whether some link of the finger touches the object at the end.
        contact_links: The finger's links in contact.
        reasons: Why each DoF moving the finger stopped, by actuated joint name.
    """

    fingertip: str
    links: tuple[str, ...]
    touched: bool
    contact_links: tuple[str, ...]
    reasons: dict[str, StopReason]


@dataclass(frozen=True, eq=False)
class CloseResult:
    """The outcome of :func:`close_hand`.

    Attributes:
        q: Actuated configuration where the hand stopped (``hand.joint_names`` order).
        q_open: The configuration it started from.
        direction: The closing direction used.
        contacts: :func:`find_contacts` at ``q`` with the same tolerance.
        fingers: One :class:`FingerOutcome` per fingertip, by fingertip name.
        stopped_by: Why each actuated DoF stopped, by joint name: ``"contact"`` (a link it
            moves touches), ``"limit"`` (a joint limit), ``"iterations"`` (the evaluation
            budget ran out) or ``"not moved"`` (zero rate in ``direction``).
        iterations: Distance evaluations used (marching steps and bisection).
        tolerance: Every touching geometry ends at a distance in [0, tolerance] (m).
        static_links: The links in contact that no actuated DoF moves (a palm, a fixed
            jaw), in the order of ``contacts``; their contacts are in ``contacts`` too.
        options: The :class:`~prehensile.ContactOptions` the contacts were found with.
        object_shift: How far the object slid (world translation, m): zero unless the
            closing was asked to slide it (``slide_object=True``).
        obj: The object where the closing left it (moved by ``object_shift``): the pose
            ``contacts`` were found at, for :meth:`~prehensile.Hand.grasp`.
    """

    q: NDArray[np.float64]
    q_open: NDArray[np.float64]
    direction: NDArray[np.float64]
    contacts: ContactReport
    fingers: dict[str, FingerOutcome]
    stopped_by: dict[str, StopReason]
    iterations: int
    tolerance: float
    static_links: tuple[str, ...] = ()
    options: ContactOptions = field(default_factory=ContactOptions)
    object_shift: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    obj: GraspObject | None = None

    @property
    def touched(self) -> tuple[str, ...]:
        """Fingertips whose finger touches the object."""
        return tuple(f for f, o in self.fingers.items() if o.touched)

    @property
    def untouched(self) -> tuple[str, ...]:
        """Fingertips whose finger does not touch the object."""
        return tuple(f for f, o in self.fingers.items() if not o.touched)

    @property
    def all_touched(self) -> bool:
        """Whether every finger touches the object."""
        return all(o.touched for o in self.fingers.values())

    @property
    def converged(self) -> bool:
        """Whether every DoF stopped for a reason other than the evaluation budget."""
        return "iterations" not in self.stopped_by.values()

    def summary(self) -> str:
        """A few lines saying which fingers touched, why the others stopped, and what else."""
        lines = [
            f"closed in {self.iterations} distance evaluations; "
            f"{len(self.touched)} of {len(self.fingers)} fingers touch the object"
        ]
        for tip, o in self.fingers.items():
            if o.touched:
                lines.append(f"  {tip}: touches with {', '.join(o.contact_links)}")
            else:
                why: list[str] = sorted(set(o.reasons.values())) or ["no DoF moves it"]
                lines.append(f"  {tip}: does not touch (stopped by: {', '.join(why)})")
        if self.static_links:
            lines.append(f"  also touching, moved by no DoF: {', '.join(self.static_links)}")
        moved = float(np.linalg.norm(self.object_shift))
        if moved > 0:
            lines.append(
                f"  the object slid {moved:.4g} m, by {np.round(self.object_shift, 9).tolist()}"
            )
        return "\n".join(lines)
