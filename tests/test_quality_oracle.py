"""The Section 4 index of soft-finger grasps against V̄ written out here and scipy's minimiser.

The oracle takes nothing from prehensile but the grasp's E and its contacts: p = E y, and
for each soft finger (force f_i, torsional moment m_i about the normal n_i, Coulomb μ_i and
torsional μ_t,i) the three constraints of Section 4,

    σ_f = α_i ‖(f_i, (μ_i/μ_t,i) m_i)‖ − n_iᵀf_i     (Eq. 11, the cone of Eq. 5 with D_i),
    σ_m = f_min − n_iᵀf_i                            (Eq. 13),
    σ_M = ‖f_i‖ − f_max                              (the maximum force: the force, not m_i),

each behind the barrier of Eq. (15) (1/(2σ²), and Lemma 3's quadratic beyond −κ), summed
into V̄ (Eq. 16) and minimised by BFGS. The grasps are chosen so that f_max binds (the index
drops as f_max shrinks), which is where bounding the torsional moment by f_max, too, would
change the index.
"""

import numpy as np
import pytest
from scipy.optimize import minimize
from socp_oracle import random_grasp

import prehensile as ph

KAPPA, F_MIN = 1e-5, 0.1  # Example 6


def vbar_oracle(grasp: ph.Grasp, f_min: float, f_max: float, kappa: float = KAPPA):
    """V̄(y) of Section 4 for a grasp of soft fingers, from E and the contacts alone."""
    a, b, c = 3 / (2 * kappa**4), 4 / kappa**3, 3 / kappa**2  # Lemma 3
    E = grasp.E
    blocks = [E[sl] for sl in grasp.slices]

    def barrier(s: float) -> float:
        return 1 / (2 * s**2) if s < -kappa else a * s**2 + b * s + c

    def V(y: np.ndarray) -> float:
        total = 0.0
        for con, Ei in zip(grasp.contacts, blocks):
            assert con.model == "soft_finger"
            p = Ei @ y
            f, m = p[:3], p[3]
            alpha = 1 / np.sqrt(1 + con.friction**2)
            fn = float(con.normal @ f)
            weighted = np.sqrt(f @ f + (con.friction / con.torsional_friction * m) ** 2)
            total += barrier(alpha * weighted - fn)
            total += barrier(f_min - fn)
            total += barrier(float(np.linalg.norm(f)) - f_max)
        return total

    return V


def soft_finger_grasps(rng: np.random.Generator, count: int) -> list[ph.Grasp]:
    out = []
    while len(out) < count:
        g = random_grasp(rng, n=3, planar=False, models="soft_finger", spread=0.3)
        if ph.force_closure(g).is_prehensile:
            out.append(g)
    return out


def interior_start(grasp: ph.Grasp, f_min: float, f_max: float) -> np.ndarray:
    """A start inside the cones: the force-closure certificate, its largest force √(f_min f_max).

    V̄ is strictly convex (Lemma 3), so the start does not change the minimum; starting
    inside keeps BFGS off the steep continuation beyond −κ.
    """
    fc = ph.force_closure(grasp)
    assert fc.check()
    top = max(float(np.linalg.norm(f[:3])) for f in fc.contact_forces)
    return fc.y * (np.sqrt(f_min * f_max) / top)


@pytest.mark.parametrize("f_max", [100.0, 5.0])
def test_soft_finger_index_equals_the_written_out_minimum(f_max):
    rng = np.random.default_rng(7)
    for g in soft_finger_grasps(rng, 4):
        V = vbar_oracle(g, F_MIN, f_max)
        y0 = interior_start(g, F_MIN, f_max)
        assert np.isfinite(V(y0))
        best = minimize(V, y0, method="BFGS", options={"gtol": 1e-12, "maxiter": 10_000})
        for _ in range(3):
            if best.success:
                break
            # BFGS stuck on rounding in the steep continuation (which start gets stuck
            # changes with the start's last digits): a derivative-free polish moves it on
            options = {"xatol": 1e-12, "fatol": 1e-15, "maxiter": 20_000}
            polished = minimize(V, best.x, method="Nelder-Mead", options=options)
            best = minimize(V, polished.x, method="BFGS", options={"gtol": 1e-12})
        # a restart from there resets BFGS's Hessian estimate and polishes the minimum
        best = minimize(V, best.x, method="BFGS", options={"gtol": 1e-14, "maxiter": 10_000})
        oracle = 1 / best.fun
        q = ph.quality_index(g, f_min=F_MIN, f_max=f_max, kappa=KAPPA)
        assert q.converged
        # the index is V̄ of this definition at ȳ, and ȳ its minimiser
        assert 1 / V(q.y) == pytest.approx(q.value, rel=1e-9)
        assert q.value == pytest.approx(oracle, rel=1e-6)
        assert q.check()


def test_f_max_binds_on_these_grasps():
    """The premise of the test above: the index depends on f_max at these grasps."""
    rng = np.random.default_rng(7)
    for g in soft_finger_grasps(rng, 4):
        loose = ph.quality_index(g, f_min=F_MIN, f_max=100.0).value
        tight = ph.quality_index(g, f_min=F_MIN, f_max=5.0).value
        assert tight < 0.5 * loose
