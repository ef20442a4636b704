"""The pieces of the quality index's gradient, gathered for the compiled adjoint.

:mod:`prehensile.quality.index_gradient` derives the gradient of 1/V̄ (its module docstring
has the derivation); :func:`index_adjoint` hands one grasp at its minimiser ȳ to the compiled
kernel (:mod:`prehensile.numerics.index_adjoint_kernel`), which computes, in one call:

* g = ∇_p Φ(p*) of V̄ as a function of the contact forces p (p* = E ȳ), and ∂Φ/∂n_i, the
  explicit dependence on the normals at fixed p;
* the vectors w_g, w_a, M g and λ* with which the derivative of the subspace F_hc (Eq. 10)
  contracts to gᵀ dP p*;
* the gradient of wᵀ G v with respect to every contact point and normal (Eq. 7) for those
  (w, v) pairs, the compliance adjoints of a stiffness model, and the contraction with a
  :class:`~prehensile.GraspMotion`'s derivatives.

Arrays follow :class:`prehensile.closure.barrier.ConeArrays` for one grasp (per contact the
k cone coordinates u_i = D_i p_i, zero-padded).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..closure.force.problem import ForceClosureProblem
from ..model.grasp import Grasp
from ..model.grasp_motion import GraspMotion
from ..model.stiffness import Stiffness
from ..numerics.linalg import RANK_RTOL, TINY
from .index import QualityResult

FloatArray = NDArray[np.float64]
# k = 0 parameters, and no joints: shared, writeable (one array type for the kernel, which
# only reads them)
_NO_MOTION = np.zeros((0, 0, 0))
_NO_JOINTS = np.zeros(0)
_NO_COMPLIANCE = np.zeros((0, 0))


class IndexAdjoint(NamedTuple):
    """d(1/V̄) at ȳ (see :func:`index_adjoint`)."""

    positions: FloatArray  # (n, dim) d(1/V̄)/dc_i
    normals: FloatArray  # (n, dim) (I − n nᵀ) d(1/V̄)/dn_i
    jacobian: FloatArray  # (m, q) d(1/V̄)/dJ (q = 0 for a grasp without J)
    parameters: FloatArray  # (k,) d(1/V̄)/dθ along the motion (k = 0 without one)
    finite: bool  # False when a solve gave a non-finite entry


def index_adjoint(
    grasp: Grasp,
    problem: ForceClosureProblem,
    result: QualityResult,
    C: FloatArray | None,
    model: Stiffness | None,
    motion: GraspMotion | None,
) -> IndexAdjoint:
    """The derivatives of 1/V̄ at ``result``'s ȳ, by the compiled adjoint (module docstring).

    Args:
        grasp: The grasp.
        problem: Its one-grasp problem, the one ``result`` was computed on (ȳ in its E).
        result: The index at ȳ (converged, every σ < 0).
        C: The compliance K⁻¹ the subspace F_hc moves with (J, K), or None when F_hc is
            N(G) or carried with it (then only G moves it).
        model: The stiffness model C comes from (K moving with J and the normals), or None
            for a fixed matrix.
        motion: Derivatives along parameters θ (checked against the grasp's shape), or None.
    """
    c = problem.cones
    s = result.settings
    fmin = result.f_min
    nullspace = grasp.internal.nullspace
    m = nullspace.shape[0]
    J = grasp.J
    defective = C is not None and J is not None and grasp.h != nullspace.shape[1]
    if J is None:
        J = np.zeros((m, 0))
    coef, joint_inv = 0.0, _NO_JOINTS
    if defective and model is not None:
        coef, joint_inv = _model_compliances(model, J.shape[1])
    d_points = d_normals = d_J = _NO_MOTION
    if motion is not None:
        d_points, d_normals = _floats(motion.positions), _floats(motion.normals)
        if defective:
            dJ = motion.jacobian
            d_J = np.zeros((motion.size, *J.shape)) if dJ is None else _floats(dJ)
    points = np.array([x.position for x in grasp.contacts], dtype=float)
    normals = np.array([x.normal for x in grasp.contacts], dtype=float)
    out = _kernel().gradient(
        _floats(c.M[0]), _floats(problem.E[0]), _floats(result.y), _floats(c.axis[0]),
        _floats(c.weights[0]), _floats(c.alpha[0]), _kinds(problem.models), fmin, result.f_max,
        (s.norm_smoothing * fmin) ** 2, s.kappa, result.V, _floats(grasp.G), _floats(nullspace),
        _floats(J), _NO_COMPLIANCE if C is None else _floats(C), grasp.h, defective, points,
        normals, _floats(grasp.object_origin), model is not None, coef, joint_inv, d_points,
        d_normals, d_J, RANK_RTOL, TINY,
    )  # fmt: skip
    return IndexAdjoint(out[0], out[1], out[2], out[3], bool(out[4]))


# ====================================================================== internals


@lru_cache(maxsize=1)
def _kernel() -> Any:
    """The compiled kernel, imported on first use (numba's import is not free)."""
    from ..numerics import index_adjoint_kernel

    return index_adjoint_kernel


@lru_cache(maxsize=256)
def _kinds(models: tuple[str, ...]) -> NDArray[np.int64]:
    """The kernel's code of each contact model (read-only, shared per layout)."""
    k = _kernel()
    codes = {"frictionless": k.FRICTIONLESS, "soft_finger": k.SOFT}
    out = np.array([codes.get(mdl, k.POINT) for mdl in models], dtype=np.int64)
    out.setflags(write=False)
    return out


def _model_compliances(model: Stiffness, q: int) -> tuple[float, FloatArray]:
    """1/k_n − 1/k_t of a model's contact compliance, and its (q,) 1/k_q (0: rigid joint)."""
    coef = 1.0 / model.normal - 1.0 / model.tangential
    joint = model.joint
    if isinstance(joint, (int, float)):
        return coef, np.full(q, 1.0 / joint)
    return coef, 1.0 / np.broadcast_to(np.asarray(joint, dtype=float).reshape(-1), (q,))


def _floats(a: Any) -> FloatArray:
    """A C-contiguous, writeable float64 array (a copy only when ``a`` is not one).

    One array type for every call, so that numba compiles the kernel once.
    """
    if (
        isinstance(a, np.ndarray)
        and a.dtype == np.float64
        and a.flags.c_contiguous
        and a.flags.writeable
    ):
        return a
    return np.array(a, dtype=np.float64, order="C")
