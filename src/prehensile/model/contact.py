"""Contacts between a hand and the grasped object.

A contact is a world-frame point, a unit normal pointing INTO the object (the paper's Eq. 1),
a Coulomb friction coefficient μ and a contact model. The model fixes how many force
components the contact transmits and the friction constraint that bounds them:

=====================  =========  =================================================
model                  components friction constraint, Eq. (14) form
=====================  =========  =================================================
``frictionless``       1          λ > 0 (the normal force pushes)
``point_with_friction`` 3 (2 in    α‖p‖ − pᵀn < 0 with α = 1/√(1+μ²)   (Eq. 11)
                       the plane)
``soft_finger``        4          α‖D p‖ − pᵀn̄ < 0, D = diag(1, 1, 1, μ/μ_t):
                                  ‖f_t‖²/μ² + m_n²/μ_t² < f_n² (elliptic)
=====================  =========  =================================================

For a soft finger, the fourth component is the torsional moment m_n about the normal
(N·m) and ``torsional_friction`` μ_t is a length (m): ``|m_n| ≤ μ_t f_n`` without tangential load.

A contact with a 2-D ``position`` and ``normal`` is planar (d = 3); the paper's Examples 2–4
and Fig. 1 are planar grasps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal, cast, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ContactError
from ..numerics.validation import (
    MAX_COORDINATE,
    MAX_FRICTION,
    MIN_FRICTION,
    as_coordinates,
    as_scalar,
    summary,
    unit_vector,
)

ContactModel = Literal["frictionless", "point_with_friction", "soft_finger"]
CONTACT_MODELS: tuple[str, ...] = get_args(ContactModel)

#: Normals shorter than this are refused rather than normalised.
MIN_NORMAL_NORM = 1e-9
#: The vertices of one :class:`ContactPatch` have normals equal to this (unit-vector norm).
PATCH_NORMAL_TOL = 1e-6
#: A patch whose doubled area is below this times its extent squared is a segment.
PATCH_DEGENERATE_RTOL = 1e-9
#: A rotation matrix (a hand's base, an object's pose) must be orthonormal with determinant
#: +1 to this tolerance.
ROTATION_TOL = 1e-6
_LARGEST_FLOAT = float(np.finfo(float).max)


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact between a hand link and the object.

    Attributes:
        position: Contact point in the world frame (m), shape (3,) or (2,) for a planar grasp;
            every coordinate at most :data:`~prehensile.numerics.validation.MAX_COORDINATE`.
        normal: Unit normal pointing INTO the object, same shape as ``position``. A non-unit
            normal is normalised (without overflow: ``[1e200, 0, 0]`` is ``[1, 0, 0]``); a
            zero or non-finite one is refused.
        friction: Coulomb coefficient μ ≥ 0 (not the paper's α = 1/√(1+μ²), see ``alpha``):
            0, or between ``MIN_FRICTION`` and ``MAX_FRICTION`` (1e-30 and 1e30). A number
            is required (``int``, ``float``, a numpy integer or floating scalar); a string,
            ``bool`` or complex value is refused.
        model: ``"frictionless"``, ``"point_with_friction"`` or ``"soft_finger"``.
        link: Name of the hand link that touches the object (``None`` for a hand-less grasp).
        torsional_friction: μ_t (m) of a soft finger, ``|m_n| ≤ μ_t f_n``; must be > 0 for
            ``soft_finger`` (and within the range of ``friction``) and is ignored by the
            other models.
        name: Optional label used in messages and reports (defaults to the link name).
        patch: Name of the contact patch this contact is a vertex of (None for a contact
            of its own): the vertices of one flat contact region, each a point contact at a
            corner of its polygon, share it (see :class:`ContactPatch`).
        point_normal: ``position`` then ``normal`` in one read-only array (2k entries),
            as the compiled kernels read a contact set: the two attributes are its halves.
            Not a dataclass field (it is derived from them).
    """

    if TYPE_CHECKING:  # set by __init__, not a field: no entry in fields() or to_dict
        point_normal: NDArray[np.float64]

    position: NDArray[np.float64]
    normal: NDArray[np.float64]
    friction: float = 0.5
    model: ContactModel = "point_with_friction"
    link: str | None = None
    torsional_friction: float = 0.0
    name: str | None = field(default=None)
    patch: str | None = field(default=None)

    def __init__(
        self,
        position: ArrayLike,
        normal: ArrayLike,
        friction: float = 0.5,
        model: str = "point_with_friction",
        link: str | None = None,
        torsional_friction: float = 0.0,
        name: str | None = None,
        patch: str | None = None,
    ) -> None:
        if not (link is None or isinstance(link, str)):
            raise ContactError(f"link must be a link name (a string), got {summary(link)}")
        if not (name is None or isinstance(name, str)):
            raise ContactError(f"name must be a string, got {summary(name)}")
        if not (patch is None or isinstance(patch, str)):
            raise ContactError(f"patch must be a patch name (a string), got {summary(patch)}")
        label = name or link or "contact"
        pos = as_coordinates(position, f"{label}: position", error=ContactError)
        nrm = as_coordinates(normal, f"{label}: normal", error=ContactError, limit=_LARGEST_FLOAT)
        if pos.shape != nrm.shape:
            raise ContactError(
                f"{label}: position has {pos.size} coordinates but normal has {nrm.size}"
            )
        nrm = unit_vector(nrm, f"{label}: normal", MIN_NORMAL_NORM, error=ContactError)
        if not (isinstance(model, str) and model in CONTACT_MODELS):
            raise ContactError(
                f'{label}: unknown contact model "{_shown(model)}"; expected one of '
                f"{list(CONTACT_MODELS)}"
            )
        mu = as_scalar(friction, f"{label}: friction", error=ContactError, limit=MAX_FRICTION)
        if mu < 0:
            raise ContactError(f"{label}: friction coefficient μ = {mu} is negative")
        mu_t = as_scalar(
            torsional_friction,
            f"{label}: torsional_friction",
            error=ContactError,
            limit=MAX_COORDINATE,
        )
        if mu_t < 0:
            raise ContactError(f"{label}: torsional_friction μ_t = {mu_t} is negative")
        for value, what in ((mu, "friction"), (mu_t if model == "soft_finger" else 0.0, "")):
            if 0 < value < MIN_FRICTION:
                what = what or "torsional_friction"
                raise ContactError(
                    f"{label}: {what} = {value:.3g} is below {MIN_FRICTION:.0e}, the smallest "
                    "accepted (give 0 for none)"
                )
        if model == "soft_finger":
            if pos.size != 3:
                raise ContactError(f"{label}: a soft finger contact needs 3-D position and normal")
            if mu <= 0 or mu_t <= 0:
                raise ContactError(
                    f"{label}: a soft finger needs friction > 0 and torsional_friction > 0 "
                    f"(got μ = {mu}, μ_t = {mu_t}); use point_with_friction otherwise"
                )
        # position and normal are the two halves of one read-only array (point_normal)
        both = np.concatenate([pos, nrm])
        both.setflags(write=False)
        object.__setattr__(self, "point_normal", both)
        object.__setattr__(self, "position", both[: pos.size])
        object.__setattr__(self, "normal", both[pos.size :])
        object.__setattr__(self, "friction", mu)
        object.__setattr__(self, "model", cast(ContactModel, model))
        object.__setattr__(self, "link", link)
        object.__setattr__(self, "torsional_friction", mu_t)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "patch", patch)

    @property
    def label(self) -> str:
        """Name used in messages: ``name``, else ``link``, else ``"contact"``."""
        return self.name or self.link or "contact"

    @property
    def dim(self) -> int:
        """Dimension of the contact point: 3, or 2 for a planar grasp."""
        return int(self.position.size)

    @property
    def n_components(self) -> int:
        """Number of force components the contact transmits (its columns in G)."""
        if self.model == "frictionless":
            return 1
        if self.model == "soft_finger":
            return 4
        return self.dim

    @property
    def alpha(self) -> float:
        """The paper's α_i of Eq. (11): cosine of the friction cone half-angle, 1/√(1+μ²)."""
        return 0.0 if self.model == "frictionless" else float(cone_cosine(self.friction))

    @property
    def cone_axis(self) -> NDArray[np.float64]:
        """The normal in the contact's force-component space (n, or (n, 0), or [1])."""
        if self.model == "frictionless":
            return np.ones(1)
        if self.model == "soft_finger":
            return np.append(self.normal, 0.0)
        return np.array(self.normal)

    @property
    def norm_weights(self) -> NDArray[np.float64]:
        """Diagonal of D in the friction constraint α‖D p‖ − pᵀn̄ (ones but for soft fingers)."""
        w = np.ones(self.n_components)
        if self.model == "soft_finger":
            w[3] = self.friction / self.torsional_friction
        return w

    def wrench_basis(self, origin: ArrayLike | None = None) -> NDArray[np.float64]:
        """This contact's block of the grasp matrix G (Eq. 7), wrenches about ``origin``.

        Returns:
            d x k matrix mapping the k force components to the wrench (force; moment) on the
            object, d = 6 (3-D) or 3 (planar: fx, fy, mz).
        """
        o = np.zeros(self.dim) if origin is None else np.asarray(origin, dtype=float)
        r = self.position - o
        if self.dim == 2:
            forces = np.eye(2) if self.model != "frictionless" else self.normal[:, None]
            moment = r[0] * forces[1] - r[1] * forces[0]
            return np.vstack([forces, moment[None, :]])
        if self.model == "frictionless":
            return np.concatenate([self.normal, np.cross(r, self.normal)])[:, None]
        block = np.zeros((6, self.n_components))
        block[:3, :3] = np.eye(3)
        block[3:, :3] = skew(r)
        if self.model == "soft_finger":
            block[3:, 3] = self.normal
        return block

    def tangent_basis(self) -> NDArray[np.float64]:
        """An orthonormal frame (columns t1, t2, n) with n the normal (3-D contacts only)."""
        return normal_frame(self.normal)

    def __repr__(self) -> str:
        link = f"link={self.link!r}, " if self.link else ""
        patch = f", patch={self.patch!r}" if self.patch else ""
        return (
            f"Contact({link}position={self.position.tolist()}, normal={self.normal.tolist()}, "
            f"friction={self.friction}, model={self.model!r}{patch})"
        )


def _shown(value: object) -> str:
    """A string as it is (cut to a line), anything else as its bounded repr."""
    return value[:60] if isinstance(value, str) else summary(value)


@dataclass(frozen=True, eq=False)
class ContactPatch:
    """A flat contact region, as the point contacts at the corners of its polygon.

    A planar patch with Coulomb friction at each of its points transmits exactly the
    wrenches its vertices do as point contacts with friction: every point r of the polygon
    is a convex combination Σ λ_j r_j of its vertices, and the wrench (f, r × f) of a force
    f in the (common) friction cone is then Σ λ_j (f, r_j × f), a combination of vertex
    wrenches; so the patch and its k vertices have the same wrench cone (the classic
    first-order model of a planar contact). Torsion about the normal is carried by the
    vertices' tangential forces. A segment (k = 2) is a line contact, a single vertex a
    point.

    :meth:`soft_finger` gives the documented alternative: one soft finger at the centroid
    whose torsional friction comes from the patch size (:attr:`mean_radius`).

    Args:
        name: The patch's name (the ``patch`` of its vertex contacts).
        contacts: The vertex contacts, in order around the polygon: 3-D, one link, normals
            equal to :data:`PATCH_NORMAL_TOL`.

    Raises:
        ContactError: for no contacts, planar ones, or vertices on different links or with
            different normals (the message names the patch).
    """

    name: str
    contacts: tuple[Contact, ...]

    def __post_init__(self) -> None:
        cs = tuple(self.contacts)
        object.__setattr__(self, "contacts", cs)
        if not cs or not all(isinstance(c, Contact) for c in cs):
            raise ContactError(f"patch {self.name}: needs one or more Contact vertices")
        if any(c.dim != 3 for c in cs):
            raise ContactError(f"patch {self.name}: vertices must be 3-D contacts")
        if len({c.link for c in cs}) != 1:
            raise ContactError(f"patch {self.name}: vertices on several links")
        n = cs[0].normal
        if max(float(np.abs(c.normal - n).max()) for c in cs) > PATCH_NORMAL_TOL:
            raise ContactError(f"patch {self.name}: vertices with different normals")

    def __len__(self) -> int:
        return len(self.contacts)

    @property
    def link(self) -> str | None:
        """The link the patch is on."""
        return self.contacts[0].link

    @property
    def normal(self) -> NDArray[np.float64]:
        """The unit normal into the object, common to the vertices."""
        return self.contacts[0].normal

    @property
    def vertices(self) -> NDArray[np.float64]:
        """The polygon's corners (k x 3, world frame), in order around it."""
        return np.array([c.position for c in self.contacts])

    @cached_property
    def _plane(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Centroid (3,), the corners about it in the patch plane (k x 2), and the area."""
        V = self.vertices
        F = normal_frame(self.normal)[:, :2]
        uv = (V - V[0]) @ F
        # The corners' mean offset along the normal (0 for a polygon square to it).
        lift = self.normal * float(np.mean((V - V[0]) @ self.normal))
        if len(uv) >= 3:
            x, y = uv[:, 0], uv[:, 1]
            cross = x * np.roll(y, -1) - np.roll(x, -1) * y
            area2 = float(cross.sum())
            extent = float(np.ptp(uv, axis=0).max())
            if abs(area2) > PATCH_DEGENERATE_RTOL * extent**2:
                c = np.array(
                    [((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]
                ) / (3.0 * area2)
                return V[0] + F @ c + lift, uv - c, 0.5 * abs(area2)
        # A segment (or corners on one line): its ends are the extreme corners along it.
        axis = uv[-1] - uv[0] if len(uv) > 1 else np.zeros(2)
        if len(uv) > 2:
            axis = np.linalg.svd(uv - uv.mean(axis=0))[2][0]
        s = uv @ axis
        ends = uv[[int(np.argmin(s)), int(np.argmax(s))]]
        c = ends.mean(axis=0)
        return V[0] + F @ c + lift, ends - c, 0.0

    @property
    def centroid(self) -> NDArray[np.float64]:
        """The polygon's area centroid (a segment's midpoint; the point of a single vertex)."""
        return self._plane[0]

    @property
    def area(self) -> float:
        """The polygon's area (m²); 0 for a segment or a point."""
        return self._plane[2]

    @property
    def mean_radius(self) -> float:
        """ρ̄ (m): the mean distance of the patch's points from its centroid.

        ρ̄ = (1/A) ∫ ``|r − c|`` dA over the polygon (exact: a fan of triangles from the
        centroid, each in closed form, see :func:`fan_moment`), L/4 for a segment of length
        L (the mean over its points), 0 for a point.
        """
        _, uv, area = self._plane
        if area > 0:
            # The fan's signed moments sum with the polygon's orientation.
            moment = sum(fan_moment(p, q) for p, q in zip(uv, np.roll(uv, -1, axis=0), strict=True))
            return abs(moment) / area
        return 0.25 * float(np.linalg.norm(uv[-1] - uv[0]))

    def soft_finger(self, friction: float | None = None, name: str | None = None) -> Contact:
        """The soft-finger equivalent: one contact at the centroid with μ_t = μ ρ̄.

        With a uniform pressure over the patch and every point's friction spent on torsion,
        the moment about the normal it resists is μ ∫ ``|r − c|`` p dA = μ ρ̄ f_n, hence
        ``torsional_friction`` μ_t = μ :attr:`mean_radius`; the soft finger's elliptic
        limit (``|f_t|²/μ² + m_n²/μ_t² ≤ f_n²``) then stands for the patch's limit surface.
        An approximation, unlike the vertex contacts themselves.

        Args:
            friction: μ (the vertices' smallest if None).
            name: The contact's name (the patch's if None).

        Raises:
            ContactError: for a patch with no extent (a single point) or no friction.
        """
        mu = min(c.friction for c in self.contacts) if friction is None else friction
        rho = self.mean_radius
        if not rho > 0:
            raise ContactError(f"patch {self.name}: a single point has no soft-finger equivalent")
        return Contact(
            self.centroid,
            self.normal,
            friction=mu,
            model="soft_finger",
            link=self.link,
            torsional_friction=mu * rho,
            name=name or self.name,
        )


def fan_moment(p: NDArray[np.float64], q: NDArray[np.float64]) -> float:
    """∫ ``|r|`` dA over the plane triangle (0, p, q), signed by its orientation.

    In polar coordinates about 0 with the edge pq at distance h, at abscissa s along it
    (from the foot of the perpendicular), the integral is F(s_q) − F(s_p) with
    F(s) = (h s √(h² + s²) + h³ asinh(s/h)) / 6.
    """
    d = q - p
    length = float(np.hypot(d[0], d[1]))
    if length == 0:
        return 0.0
    u = d / length
    h = float(p[0] * u[1] - p[1] * u[0])
    sign, h = (1.0 if h >= 0 else -1.0), abs(h)  # counter-clockwise (0, p, q): p × u > 0
    if h == 0:
        return 0.0

    def F(s: float) -> float:
        return (h * s * float(np.hypot(h, s)) + h**3 * float(np.arcsinh(s / h))) / 6.0

    return sign * abs(F(float(q @ u)) - F(float(p @ u)))


def contact_patches(contacts: object) -> tuple[ContactPatch, ...]:
    """The patches of ``contacts``: those sharing a ``patch`` name, in order of appearance.

    Raises:
        ContactError: for contacts that are not Contact objects, or a patch whose vertices
            are not one (see :class:`ContactPatch`).
    """
    groups: dict[str, list[Contact]] = {}
    for c in checked_contacts(contacts):
        if c.patch is not None:
            groups.setdefault(c.patch, []).append(c)
    return tuple(ContactPatch(name, tuple(cs)) for name, cs in groups.items())


def checked_contacts(contacts: object, what: str = "contacts") -> tuple[Contact, ...]:
    """``contacts`` as a tuple of :class:`Contact`, or a :class:`ContactError` naming the item.

    Any iterable of contacts is accepted (a list, a tuple, a generator); a string, None, or
    an item that is not a Contact is refused.
    """
    if isinstance(contacts, (list, tuple)):
        out = tuple(contacts)
        for c in out:  # a plain loop: the check costs ~0.1 µs a contact in hand.grasp
            if type(c) is not Contact:
                break
        else:
            return out
    elif isinstance(contacts, (str, bytes, Contact)) or contacts is None:
        raise ContactError(f"{what} must be a sequence of Contact, got {summary(contacts)}")
    else:
        try:
            out = tuple(contacts)  # type: ignore[arg-type]
        except TypeError:
            raise ContactError(
                f"{what} must be a sequence of Contact, got {summary(contacts)}"
            ) from None
    for i, c in enumerate(out):
        if not isinstance(c, Contact):
            raise ContactError(f"{what}[{i}] is not a Contact: {summary(c)}")
    return out


def cone_cosine(mu: ArrayLike) -> NDArray[np.float64]:
    """The paper's α of Eq. (11) for Coulomb coefficients μ: α = 1/√(1+μ²), elementwise.

    α is the cosine of the friction cone's half-angle (Example 6: μ = 1, α = √2/2); the one
    place it is computed, for :attr:`Contact.alpha` and the force-closure problem's arrays.
    """
    return 1.0 / np.hypot(1.0, np.asarray(mu, dtype=float))


def skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross-product matrix S(v), S(v) x = v × x."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def is_rotation(R: NDArray[np.float64], tol: float = ROTATION_TOL) -> bool:
    """True when the 3 x 3 matrix R is orthonormal with determinant +1, to ``tol``."""
    return bool(np.abs(R.T @ R - np.eye(3)).max() <= tol and np.linalg.det(R) > 0)


def normal_frame(n: NDArray[np.float64]) -> NDArray[np.float64]:
    """A right-handed orthonormal frame whose third column is the unit vector ``n``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(helper, n)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    return np.column_stack([t1, t2, n])
