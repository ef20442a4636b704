"""Classic grasp-quality metrics, as GraspIt! and Dex-Net users know them.

None of these look at the hand: they assume every contact force inside the friction cone can
be applied, i.e. a non-defective hand. A kinematically defective hand (``grasp.is_defective``)
may score well here and still be unable to squeeze the object; the exact answer is
:func:`prehensile.force_closure` and the index of Section 4 is :func:`prehensile.quality_index`.

Sources:

- σ_min(G) and the isotropy index σ_min/σ_max of G: Li and Sastry, "Task-oriented optimal
  grasping by multifingered robot hands", IEEE J. Robotics and Automation, 1988; Kim, Shim and
  Park, 2001 (grasp isotropy).
- ε (largest origin-centred ball in the grasp wrench space) and the wrench-space volume:
  Ferrari and Canny, "Planning optimal grasps", ICRA 1992; Miller and Allen, "GraspIt!", 2004.
  The L1 space is the hull of all contact wrenches (total normal force ≤ 1), the L∞ space the
  Minkowski sum of the per-contact hulls (each normal force ≤ 1). Friction cones are cut into
  k-edge pyramids with unit normal force, as GraspIt! does.

The hull's facets and volume come from the compiled kernel of
:mod:`prehensile.numerics.hull_kernel` (facet planes exact to rounding, checked against every
point), qhull (through scipy) where that kernel cannot decide and for the large L∞ spaces.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..model.grasp import Grasp
from ..numerics.linalg import svd

#: Default number of pyramid edges per friction cone.
DEFAULT_EDGES = 8
#: The L∞ space has k^n candidate points; above this many, it is refused rather than slow.
MAX_LINF_POINTS = 200_000
#: Hulls of up to this many points are computed by the compiled kernel
#: (:mod:`prehensile.numerics.hull_kernel`, each point added in turn); larger ones, and any
#: the kernel cannot certify, by qhull. Measured on wrench spaces of 8-edge pyramids: the
#: kernel 2-2.7x faster than qhull up to 6 contacts, 1.1-1.3x at 8-12, even near 100 points.
MAX_KERNEL_POINTS = 96


@dataclass(frozen=True)
class WrenchSpace:
    """A grasp wrench space (GWS) built from friction pyramids.

    Attributes:
        epsilon: Ferrari–Canny ε: distance from the origin to the nearest facet of the hull
            (0 when the origin is not strictly inside: the pyramid grasp is not force closure).
        volume: d-dimensional volume of the hull (0 when it is flat).
        norm: ``"L1"`` or ``"Linf"``.
        edges: Pyramid edges per contact.
        torque_scale: Length the moments were divided by before measuring.
        points: The wrenches whose hull is the GWS (N x d).
    """

    epsilon: float
    volume: float
    norm: str
    edges: int
    torque_scale: float
    points: NDArray[np.float64]


@dataclass(frozen=True)
class ClassicMetrics:
    """The kinematics-blind metrics of one grasp (see the module docstring for sources)."""

    min_singular_value: float
    isotropy: float
    epsilon_l1: float
    volume_l1: float
    epsilon_linf: float | None
    volume_linf: float | None

    def to_dict(self) -> dict[str, float | None]:
        """JSON-safe dictionary."""
        return dict(self.__dict__)


def min_singular_value(grasp: Grasp) -> float:
    """σ_min(G): the smallest wrench gain over unit contact forces (0 if G is rank-deficient)."""
    s = np.linalg.svd(grasp.G, compute_uv=False)
    return float(s[-1]) if s.size == grasp.d else 0.0


def isotropy_index(grasp: Grasp) -> float:
    """σ_min(G)/σ_max(G) in [0, 1]; 1 when every wrench direction is equally easy."""
    s = np.linalg.svd(grasp.G, compute_uv=False)
    if s.size < grasp.d or s[0] == 0:
        return 0.0
    return float(s[-1] / s[0])


def pyramid_wrenches(
    grasp: Grasp, edges: int = DEFAULT_EDGES, torque_scale: float = 1.0
) -> list[NDArray[np.float64]]:
    """Per contact, the wrenches of the friction-pyramid edges with unit normal force.

    Frictionless contacts give one wrench (the normal); a soft finger's torsional friction is
    ignored, as in GraspIt!. Moments are divided by ``torque_scale`` (m).

    Returns:
        One (k_i x d) array per contact.
    """
    if edges < 3 and not grasp.is_planar:
        raise InvalidInputError(f"a 3-D friction pyramid needs at least 3 edges, got {edges}")
    if torque_scale <= 0 or not np.isfinite(torque_scale):
        raise InvalidInputError(f"torque_scale must be a positive length, got {torque_scale}")
    contacts = grasp.contacts
    origin = grasp.object_origin
    normals = np.array([c.normal for c in contacts], dtype=float)
    mu = np.array([0.0 if c.model == "frictionless" else float(c.friction) for c in contacts])
    r = np.array([c.position for c in contacts], dtype=float) - origin
    if grasp.is_planar:
        t = np.column_stack([-normals[:, 1], normals[:, 0]])
        signs = np.array([1.0, -1.0])
        forces = normals[:, None, :] + (mu[:, None] * signs)[:, :, None] * t[:, None, :]
        moments = (r[:, None, 0] * forces[:, :, 1] - r[:, None, 1] * forces[:, :, 0])[..., None]
    else:
        t1, t2 = _tangents(normals)
        phi = 2 * np.pi * np.arange(edges) / edges
        forces = (
            normals[:, None, :]
            + (mu[:, None] * np.cos(phi))[:, :, None] * t1[:, None, :]
            + (mu[:, None] * np.sin(phi))[:, :, None] * t2[:, None, :]
        )
        moments = _cross(np.broadcast_to(r[:, None, :], forces.shape), forces)
    wrenches = np.concatenate([forces, moments / torque_scale], axis=2)
    # frictionless contacts (and μ = 0) push along the normal only: one wrench
    return [w[:1] if m == 0 else w for w, m in zip(wrenches, mu, strict=True)]


def _tangents(n: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per row of n, the tangents of :func:`prehensile.model.contact.normal_frame`, batched.

    t1 = helper × n / ‖·‖ with helper = x̂ (ŷ when |n_x| ≥ 0.9), t2 = n × t1: the same
    arithmetic, so the pyramids are the same to the last bit.
    """
    x_axis = np.abs(n[:, 0]) < 0.9
    h = np.zeros_like(n)
    h[x_axis, 0] = 1.0
    h[~x_axis, 1] = 1.0
    t1 = _cross(h, n)
    t1 /= np.sqrt((t1 * t1).sum(axis=1))[:, None]
    return t1, _cross(n, t1)


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """The cross product over the last axis, each component as numpy.cross forms it."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def wrench_space(
    grasp: Grasp,
    norm: Literal["L1", "Linf"] = "L1",
    edges: int = DEFAULT_EDGES,
    torque_scale: float = 1.0,
) -> WrenchSpace:
    """The Ferrari–Canny grasp wrench space, its ε and its volume (via qhull, through scipy).

    Args:
        grasp: The grasp (its hand is ignored, see the module docstring).
        norm: ``"L1"`` (hull of all edge wrenches) or ``"Linf"`` (Minkowski sum of the
            per-contact hulls conv({0} ∪ edges); (k+1)^n points, refused above
            ``MAX_LINF_POINTS``).
        edges: Pyramid edges per contact.
        torque_scale: Moments are divided by this length so forces and moments compare.
    """
    per_contact = pyramid_wrenches(grasp, edges, torque_scale)
    if norm == "L1":
        points = np.vstack(per_contact)
    elif norm == "Linf":
        # each contact force may be anything from zero to a pyramid edge: add the origin
        per_contact = [np.vstack([np.zeros((1, w.shape[1])), w]) for w in per_contact]
        count = int(np.prod([len(w) for w in per_contact]))
        if count > MAX_LINF_POINTS:
            raise InvalidInputError(
                f"the L∞ wrench space has {count} candidate points (> {MAX_LINF_POINTS}); "
                "use fewer edges or the L1 space"
            )
        points = np.array([np.sum(combo, axis=0) for combo in itertools.product(*per_contact)])
    else:
        raise InvalidInputError(f'norm must be "L1" or "Linf", got "{norm}"')
    epsilon, volume = _hull_epsilon(points)
    return WrenchSpace(epsilon, volume, norm, edges, torque_scale, points)


def classic_metrics(
    grasp: Grasp, edges: int = DEFAULT_EDGES, torque_scale: float = 1.0, linf: bool = False
) -> ClassicMetrics:
    """The classic metrics of a grasp.

    Args:
        grasp: The grasp.
        edges: Pyramid edges per friction cone.
        torque_scale: Length dividing the moments (m).
        linf: Also compute the L∞ space. Its hull has up to (k+1)^n points in 6-D, which
            qhull takes about a second for with 3 contacts and 8 edges, and many seconds
            with 4; so it is off by default and None when skipped or above
            ``MAX_LINF_POINTS``.
    """
    l1 = wrench_space(grasp, "L1", edges, torque_scale)
    space: WrenchSpace | None = None
    if linf:
        try:
            space = wrench_space(grasp, "Linf", edges, torque_scale)
        except InvalidInputError:
            space = None
    s = np.linalg.svd(grasp.G, compute_uv=False)  # both G metrics from one decomposition
    full = s.size == grasp.d and s[0] > 0
    return ClassicMetrics(
        min_singular_value=float(s[-1]) if s.size == grasp.d else 0.0,
        isotropy=float(s[-1] / s[0]) if full else 0.0,
        epsilon_l1=l1.epsilon,
        volume_l1=l1.volume,
        epsilon_linf=None if space is None else space.epsilon,
        volume_linf=None if space is None else space.volume,
    )


def _hull_epsilon(points: NDArray[np.float64]) -> tuple[float, float]:
    """ε and volume of conv(points); (0, 0) for a flat hull.

    The compiled kernel works on the points whitened (centred, unit singular values); qhull
    decides where the kernel cannot (see :mod:`prehensile.numerics.hull_kernel`) and for
    more than :data:`MAX_KERNEL_POINTS` points.
    """
    N, d = points.shape
    if N <= d:
        return 0.0, 0.0
    centre = points.mean(axis=0)
    U, s, Vt = svd(points - centre, full=False)
    # numpy.linalg.matrix_rank's tolerance
    if not s[-1] > s[0] * max(N, d) * np.finfo(float).eps:
        return 0.0, 0.0
    if N <= MAX_KERNEL_POINTS:
        K = _hull_kernel()
        X = np.ascontiguousarray(U)
        distance, volume, _, code = K.hull_metrics(X, np.ascontiguousarray(Vt.T / s), centre)
        if code == K.OK:
            return max(float(distance), 0.0), float(volume)
    return _qhull_epsilon(points)


def _qhull_epsilon(points: NDArray[np.float64]) -> tuple[float, float]:
    """ε and volume of conv(points) by qhull (through scipy); (0, 0) if qhull finds it flat."""
    from scipy.spatial import ConvexHull, QhullError  # deferred: rarely needed, slow to import

    try:
        hull = ConvexHull(points)
    except QhullError:
        return 0.0, 0.0
    # Facet equations are [normal, offset] with normalᵀx + offset ≤ 0 inside: the distance
    # from the origin to facet j is −offset_j, negative when the origin is outside.
    distance = float(np.min(-hull.equations[:, -1]))
    return max(distance, 0.0), float(hull.volume)


@lru_cache(maxsize=1)
def _hull_kernel() -> Any:
    """The compiled hull, imported on first use (numba's import is not free)."""
    from ..numerics import hull_kernel

    return hull_kernel
