"""What the contacts found on a hand are, and which geometry may make them: :class:`ContactOptions`.

One set of options, checked once, shared by :func:`~prehensile.find_contacts` and
:func:`~prehensile.close_hand` (and the ``find_contacts``/``close`` methods of
:class:`~prehensile.Hand` and :class:`~prehensile.ContactDetector`): either as one
:class:`ContactOptions` or as its fields given by keyword, ``hand.close(q, obj, friction=0.8,
model="soft_finger", torsional_friction=0.005, check_limits=False)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Literal, cast, get_args

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from ..model.contact import Contact
from ..numerics.validation import summary

#: A hand geometry this close to the object (m) touches it.
DEFAULT_TOLERANCE = 1e-4

#: How a flat contact region is reported (:attr:`ContactOptions.patches`).
PatchMode = Literal["vertices", "point", "soft_finger"]
PATCH_MODES: tuple[str, ...] = get_args(PatchMode)

#: Where the options' friction and model are checked: a contact made with them.
_PROBE = ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ContactOptions:
    """How contacts between a hand and an object are found, and what contacts they are.

    Every field is checked when the options are made (a bad friction is refused even when
    no contact is found).

    Attributes:
        tolerance: A hand geometry within this distance (m) of the object touches it; a
            closing stops each touching geometry at a distance in [0, tolerance].
        friction: Coulomb μ of the contacts.
        model: Contact model of the contacts: ``"frictionless"``, ``"point_with_friction"``
            or ``"soft_finger"`` (see :class:`~prehensile.Contact`).
        torsional_friction: μ_t (m) of ``soft_finger`` contacts, ``|m_n| ≤ μ_t f_n``.
        links: Only the collision geometry of these links is considered, by contact
            detection and by a closing alike (every link if None).
        all_links: One contact per touching collision geometry, instead of one per link
            (the link's nearest geometry).
        check_limits: If False, a configuration outside the joint limits is accepted (for
            hands whose URDF limits exclude the configurations to analyse). A closing then
            starts from such a configuration too; a DoF still stops at the limit ahead of
            it, at once if it is already past it.
        patches: What a touching geometry that meets the object along a face or an edge
            gives (coal's contact patch, :mod:`prehensile.hands.patches`): ``"vertices"``
            (the default) one contact of ``model`` at each corner of the patch polygon,
            sharing the patch's name (:class:`~prehensile.ContactPatch`: the exact
            first-order model of a flat patch with Coulomb friction); ``"point"`` one
            contact at the distance query's witness point (a single, arbitrary point of the
            patch); ``"soft_finger"`` one soft finger at the patch's centroid with
            μ_t = μ ρ̄ from the patch size (:meth:`~prehensile.ContactPatch.soft_finger`).
            Curved surfaces (a sphere, a cylinder's or a capsule's side) and non-convex
            meshes touch at one point whatever the mode.
        patch_tolerance: Points of a touching geometry within this distance (m) of the
            object's surface belong to its patch (``tolerance`` if None): the depth over
            which a pad is taken to conform to the object.
    """

    tolerance: float = DEFAULT_TOLERANCE
    friction: float = 0.5
    model: str = "point_with_friction"
    torsional_friction: float = 0.0
    links: tuple[str, ...] | None = None
    all_links: bool = False
    check_limits: bool = True
    patches: PatchMode = "vertices"
    patch_tolerance: float | None = None

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "tolerance", check_tolerance(self.tolerance))
        if self.patch_tolerance is not None:
            set_field(
                self, "patch_tolerance", check_tolerance(self.patch_tolerance, "patch_tolerance")
            )
        if not (isinstance(self.patches, str) and self.patches in PATCH_MODES):
            raise InvalidInputError(
                f"patches must be one of {', '.join(map(repr, PATCH_MODES))}, got "
                f"{summary(self.patches)}"
            )
        set_field(self, "patches", cast(PatchMode, str(self.patches)))
        probe = Contact(
            *_PROBE,
            friction=self.friction,
            model=self.model,
            torsional_friction=self.torsional_friction,
            name="contact options",
        )  # raises ContactError naming the option
        set_field(self, "friction", probe.friction)
        set_field(self, "torsional_friction", probe.torsional_friction)
        if self.patches == "soft_finger" and self.friction == 0:  # a float now
            raise InvalidInputError(
                'patches="soft_finger" needs friction > 0: the equivalent soft finger\'s '
                "torsional friction is μ times the patch's mean radius"
            )
        set_field(self, "links", _link_names(self.links))
        for name in ("all_links", "check_limits"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise InvalidInputError(f"{name} must be True or False, got {summary(value)}")
            set_field(self, name, bool(value))

    @classmethod
    def of(
        cls, options: ContactOptions | None = None, overrides: Mapping[str, Any] | None = None
    ) -> ContactOptions:
        """The options ``options`` (the defaults if None) with the fields ``overrides`` set.

        Raises:
            InvalidInputError: for ``options`` that is not a :class:`ContactOptions`, or an
                override that is not one of its fields (the message lists them).
            ContactError: for a bad friction, torsional friction or contact model.
        """
        if options is not None and not isinstance(options, ContactOptions):
            raise InvalidInputError(
                f"options must be a ContactOptions, got {summary(options)}; give the "
                f"contact options by keyword ({', '.join(option_names())}) or as one "
                "ContactOptions"
            )
        if not overrides:
            return _DEFAULTS if options is None else options
        unknown = [name for name in overrides if name not in option_names()]
        if unknown:
            raise InvalidInputError(
                f"unknown option {', '.join(map(repr, unknown))}; the contact options are "
                f"{', '.join(option_names())}"
            )
        return cls(**overrides) if options is None else replace(options, **overrides)

    @property
    def patch_depth(self) -> float:
        """The patch tolerance in use (m): ``patch_tolerance``, else ``tolerance``."""
        return self.tolerance if self.patch_tolerance is None else self.patch_tolerance

    def contact(
        self, point: ArrayLike, normal: ArrayLike, link: str, name: str, patch: str | None = None
    ) -> Contact:
        """A contact with these options' friction and model at ``point`` on ``link``."""
        return Contact(
            point,
            normal,
            friction=self.friction,
            model=self.model,
            link=link,
            torsional_friction=self.torsional_friction,
            name=name,
            patch=patch,
        )


def option_names() -> tuple[str, ...]:
    """The names of the fields of :class:`ContactOptions`, in order."""
    return tuple(f.name for f in fields(ContactOptions))


def check_tolerance(tolerance: float, what: str = "tolerance") -> float:
    """A contact tolerance (m) as a float, checked (``what`` names it in messages).

    Raises:
        InvalidInputError: for a value that is not a positive, finite number.
    """
    if isinstance(tolerance, bool | np.bool_ | str | bytes):
        raise InvalidInputError(f"{what} is not a number: {tolerance!r}")
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} is not a number: {tolerance!r}") from None
    if not np.isfinite(tol) or tol <= 0:
        raise InvalidInputError(f"{what} = {tol} must be a positive distance (m)")
    return tol


def _link_names(links: Sequence[str] | None) -> tuple[str, ...] | None:
    if links is None:
        return None
    if isinstance(links, str) or not isinstance(links, Sequence | set | frozenset):
        raise InvalidInputError(
            f"links must be a list of link names, got {summary(links)}"
            + (f' (for one link, links=["{links}"])' if isinstance(links, str) else "")
        )
    names = tuple(links)
    for name in names:
        if not isinstance(name, str):
            raise InvalidInputError(f"links must be link names (strings), got {summary(name)}")
    return names


#: The default options, made once (every call without options shares them).
_DEFAULTS = ContactOptions()
