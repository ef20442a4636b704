"""The grip on inscribed pyramids: the small dense QP ProxQP is built for.

Each cone block of the grip problem (:mod:`prehensile.quality.grip_problem`, cone
coordinates u = (u_0, ū) with ‖ū‖ ≤ u_0) is replaced by an inscribed polyhedral cone, its
facets as linear rows aᵀu ≥ 0:

* Q³ (a point contact in space): the k-edge pyramid whose edges are (1, cos φ_j, sin φ_j),
  φ_j = 2πj/k, on the cone; its facets, at ψ_j = 2π(j + ½)/k,
  cos(π/k) u_0 − cos ψ_j u_1 − sin ψ_j u_2 ≥ 0;
* Q⁴ (a soft finger): the bipyramid with those k edges and the two torsion edges
  (1, 0, 0, ±1); its 2k facets u_0 − (cos ψ_j u_1 + sin ψ_j u_2)/cos(π/k) ∓ u_3 ≥ 0 pass
  through two adjacent edges and one torsion edge;
* Q² (a planar contact) is polyhedral already: u_0 ∓ u_1 ≥ 0, exact; Q¹ stays u_0 ≥ 0.

Each vertex of a pyramid lies on its cone and the cone is convex, so the pyramid is inside
it: a grip on the pyramids is a grip on the exact cones. With ``margin`` δ > 0 every u_0
coefficient is multiplied by 1 − δ and every row must exceed δ times the block's
f_min-share of b (its value at p = 0), so that the optimum is strictly inside the exact
constraints. One slack ξ ≥ 0 added to every row (rows of unit norm), priced in the
objective, makes the QP feasible whatever the load: ξ = 0 at the optimum proves the pyramid
problem feasible, ξ > 0 only that the price or the pyramids were too small (the exact stage
then starts its own phase one from the QP's point).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..numerics.proxqp import SolverSettings, solve_qp

FloatArray = NDArray[np.float64]

#: ProxQP settings of the QP stage: strictly convex in z, so ProxQP's own duality-gap
#: stopping is not needed; its answer is rechecked anyway, and only warm-starts the exact
#: stage (or, for ``method="pyramid"``, is checked as a grip by the certificate). The
#: smaller starting penalty and tolerance exponent save about a tenth of the iterations on
#: the Allegro grasp's QP (7 variables, 65 rows).
QP_SETTINGS = SolverSettings(eps=1e-9, check_duality_gap=False, initial_mu_in=1e-3, bcl_beta=0.5)


@lru_cache(maxsize=64)
def facets(size: int, edges: int, margin: float) -> FloatArray:
    """The inscribed pyramid's facet rows over one block's coordinates (module docstring)."""
    shrink = 1.0 - margin
    if size == 1:
        out = np.ones((1, 1))
    elif size == 2:
        out = np.array([[shrink, -1.0], [shrink, 1.0]])
    else:
        psi = 2.0 * math.pi * (np.arange(edges) + 0.5) / edges
        c = math.cos(math.pi / edges)
        if size == 3:
            out = np.column_stack([np.full(edges, shrink * c), -np.cos(psi), -np.sin(psi)])
        else:
            base = np.column_stack([np.full(edges, shrink), -np.cos(psi) / c, -np.sin(psi) / c])
            out = np.vstack(
                [np.column_stack([base, -np.ones(edges)]), np.column_stack([base, np.ones(edges)])]
            )
    out = out / np.linalg.norm(out, axis=1, keepdims=True)
    out.setflags(write=False)
    return out


def pyramid_rows(
    starts: NDArray[np.int64], sizes: NDArray[np.int64], r0: FloatArray, edges: int, margin: float
) -> tuple[FloatArray, FloatArray]:
    """(Π, ε): the facet rows Π (L x R) over all the problem's rows u, and the margins ε.

    A grip on the (shrunk) pyramids is Π u ≥ ε; ε is ``margin`` times ``|r₀|`` of each block's
    first row (its f_min or τmax share) times the facet's u_0 coefficient.
    """
    blocks = [facets(int(k), edges, margin) for k in sizes]
    L = sum(b.shape[0] for b in blocks)
    R = int(sizes.sum())
    Pi = np.zeros((L, R))
    eps = np.zeros(L)
    row = 0
    for s0, k, b in zip(starts, sizes, blocks, strict=True):
        n = b.shape[0]
        Pi[row : row + n, s0 : s0 + k] = b
        eps[row : row + n] = margin * abs(float(r0[s0])) * b[:, 0]
        row += n
    return Pi, eps


def solve_pyramid_qp(
    H: FloatArray,
    g: FloatArray,
    A: FloatArray,
    b: FloatArray,
    Pi: FloatArray,
    eps: FloatArray,
    penalty: float,
) -> tuple[FloatArray, float, bool]:
    """Solve min ½zᵀHz + gᵀz + M (ξ + ½ξ²)  s.t.  Π(A z + b) + ξ ≥ ε, ξ ≥ 0, by ProxQP.

    M = ``penalty`` · (1 + max |g| + max |H|). Returns (z, ξ, solved): ``solved`` when
    ProxQP's answer passed the wrapper's recheck of residuals.
    """
    n = A.shape[1]
    C = np.empty((Pi.shape[0] + 1, n + 1))
    C[:-1, :n] = Pi @ A
    C[:-1, n] = 1.0
    C[-1, :n] = 0.0
    C[-1, n] = 1.0
    lower = np.empty(Pi.shape[0] + 1)
    lower[:-1] = eps - Pi @ b
    lower[-1] = 0.0
    Hx = np.zeros((n + 1, n + 1))
    Hx[:n, :n] = H
    price = penalty * (1.0 + float(np.abs(g).max(initial=0.0)) + float(np.abs(H).max(initial=0.0)))
    Hx[n, n] = price  # ½ M ξ² + M ξ: strictly convex, and ξ = 0 still where it can be
    gx = np.append(g, price)
    result = solve_qp(Hx, gx, None, None, C, lower, None, settings=QP_SETTINGS, validate=False)
    x = result.x
    return x[:n], float(x[n]), result.success
