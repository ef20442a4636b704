"""The Section 4 quality index against Example 6, a 1-D oracle and invariances."""

import json

import numpy as np
import pytest
from problems import random_rigid_motion
from scipy.optimize import minimize_scalar
from socp_oracle import random_grasp
from test_force_closure import example6

import prehensile as ph
from prehensile.quality.index import DominantConstraint, QualityResult, quality_index, sweep

KAPPA, F_MIN, F_MAX = 1e-5, 0.1, 100.0  # Example 6
ALPHA = np.sqrt(2) / 2  # 45° cones, μ = 1


def example6_grasp(theta):
    contacts, J = example6(theta)
    return ph.Grasp.from_matrices(contacts, J=J)


def vbar_1d(theta, kappa=KAPPA, f_min=F_MIN, f_max=F_MAX):
    """V̄(y) of Example 6 written out from Eqs. (11), (13), (15), (16) and Section 4.

    E(θ) = J(θ)/‖J‖ (isotropic stiffness, paper) and each finger's unit direction J_i gives
    p_i = y J_i/√3; the paper's α = √2/2.
    """
    a, b, c = 3 / (2 * kappa**4), 4 / kappa**3, 3 / kappa**2
    contacts, J = example6(theta)
    Ji = J[:, 0].reshape(3, 3)
    ni = np.array([con.normal for con in contacts])
    cos = np.einsum("ij,ij->i", Ji, ni)  # n_iᵀJ_i, ‖J_i‖ = 1

    def V(s):
        return np.where(s < -kappa, 1 / (2 * np.minimum(s, -kappa) ** 2), a * s**2 + b * s + c)

    def total(y):
        f = abs(y) / np.sqrt(3)
        fn = y * cos / np.sqrt(3)
        return float(np.sum(V(ALPHA * f - fn) + V(f_min - fn) + V(f - f_max)))

    return total


def oracle_quality(theta, **kw):
    f = vbar_1d(theta, **kw)
    best = min(
        (
            minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
            for lo, hi in ((1e-6, 400.0), (-400.0, -1e-6))
        ),
        key=lambda r: r.fun,
    )
    return 1 / best.fun


# ------------------------------------------------------------------ Example 6 (Fig. 9)


def test_example6_sweep_from_matrices_reproduces_fig9():
    thetas = np.arange(0, 121)
    grasps = [example6_grasp(t) for t in thetas]
    calls = []
    warm = sweep(grasps, F_MIN, F_MAX, KAPPA, callback=lambda i, r: calls.append(i))
    assert calls == list(range(121))
    q = np.array([r.value for r in warm])
    fc = np.array([ph.force_closure(g).is_force_closure for g in grasps])
    # Paper: force closure exactly for 15° < θ < 105°
    assert np.array_equal(fc, (thetas > 15) & (thetas < 105))
    # the index is large inside, "tiny" (≤ κ²/3, some σ ≥ 0 at ȳ) outside
    assert np.all(q[fc] > 0.5) and np.all(q[~fc] <= KAPPA**2 / 3 * (1 + 1e-9))
    # at θ = 15°, 105° all three friction constraints are marginal: V̄ → 3m/κ², m = 3
    for t in (15, 105):
        assert q[t] == pytest.approx(KAPPA**2 / 9, rel=1e-6)
    # optimum at θ = 60° (fingers mid-face), curve symmetric about 60°
    assert int(np.argmax(q)) == 60
    for d in range(1, 61):
        rel = 1e-8 if d == 45 else 1e-9  # the stall pair, see below
        assert q[60 - d] == pytest.approx(q[60 + d], rel=rel, abs=1e-30)
    # warm-started 1° steps give the cold-start values
    cold = [quality_index(g, F_MIN, F_MAX, KAPPA) for g in grasps]
    for w, c in zip(warm, cold):
        # at 15° and 105° σ_f ≡ 0 to rounding: ȳ is defined only to ~1e-9 (not converged)
        rel = 1e-9 if w.converged and c.converged else 1e-8
        assert w.value == pytest.approx(c.value, rel=rel)
    assert {t for t, r in enumerate(warm) if not r.converged} <= {15, 105}
    inside = fc & (thetas > 20) & (thetas < 100)
    warm_steps = np.array([r.iterations for r in warm])[inside]
    cold_steps = np.array([r.iterations for r in cold])[inside]
    assert warm_steps.mean() < cold_steps.mean() and np.median(warm_steps) <= 3


@pytest.mark.parametrize("theta", [0, 10, 16, 30, 45, 60, 75, 100, 104, 120])
def test_example6_index_matches_a_one_dimensional_minimisation(theta):
    r = quality_index(example6_grasp(theta), F_MIN, F_MAX, KAPPA)
    assert r.value == pytest.approx(oracle_quality(theta), rel=1e-7)
    assert r.V == pytest.approx(1 / r.value)


def test_dominant_constraint_follows_the_limits():
    # near the 15° boundary the finger force is almost on its cone: friction dominates
    r = quality_index(example6_grasp(17), F_MIN, F_MAX, KAPPA)
    assert isinstance(r.dominant, DominantConstraint)
    assert r.dominant.kind == "friction" and 0 < r.dominant.share <= 1
    # at 60° friction is comfortable (45° margin); a tight force window dominates instead
    r = quality_index(example6_grasp(60), 0.1, 0.12, KAPPA)
    assert r.dominant.kind in ("min_force", "max_force")
    assert r.sigma.shape == (3, 3) and np.all(r.sigma < 0)


# ------------------------------------------------------------------ properties


def test_finite_positive_for_force_closure_and_tiny_otherwise(rng):
    seen = {True: 0, False: 0}
    for _ in range(60):
        g = random_grasp(rng)
        fc = ph.force_closure(g)
        if fc.status == "marginal":
            continue
        r = quality_index(g)
        assert np.isfinite(r.value) and r.value > 0 and np.all(np.isfinite(r.y))
        if fc.is_prehensile:
            assert r.value > KAPPA**2 / 3 and np.all(r.sigma < 0)
        else:
            assert r.value <= KAPPA**2 / 3 * (1 + 1e-9)  # some σ ≥ 0 ⇒ V̄ ≥ c = 3/κ²
        seen[fc.is_prehensile] += 1
    assert seen[True] > 5 and seen[False] > 5


def _prehensile_grasps(rng, count, **kw):
    out = []
    while len(out) < count:
        g = random_grasp(rng, **kw)
        if ph.force_closure(g).is_prehensile:
            out.append(g)
    return out


def test_invariant_to_contact_order_and_rigid_motion(rng):
    for g in _prehensile_grasps(rng, 8, spread=0.3):
        q = quality_index(g).value
        n = len(g.contacts)
        perm = rng.permutation(n)
        contacts = [g.contacts[i] for i in perm]
        J = None if g.J is None else np.vstack([g.J[g.slices[i]] for i in perm])
        q_perm = quality_index(ph.Grasp.from_matrices(contacts, J=J)).value
        assert q_perm == pytest.approx(q, rel=1e-7)
        planar = g.is_planar
        R, t = random_rigid_motion(rng, planar)
        moved = [
            ph.Contact(
                R @ c.position + t,
                R @ c.normal,
                c.friction,
                c.model,
                torsional_friction=c.torsional_friction,
            )
            for c in g.contacts
        ]
        Jm = None
        if g.J is not None:
            blocks = []
            for c, s in zip(g.contacts, g.slices):
                block = g.J[s]
                if c.model == "point_with_friction":
                    block = R @ block
                elif c.model == "soft_finger":
                    block = np.vstack([R @ block[:3], block[3:]])
                blocks.append(block)
            Jm = np.vstack(blocks)
        q_moved = quality_index(ph.Grasp.from_matrices(moved, J=Jm, object_origin=t)).value
        assert q_moved == pytest.approx(q, rel=1e-7)


def test_increases_with_friction(rng):
    for g in _prehensile_grasps(rng, 6, models="point_with_friction", spread=0.3):
        values = []
        for scale in (1.0, 1.5, 2.5):
            contacts = [
                ph.Contact(c.position, c.normal, c.friction * scale, c.model) for c in g.contacts
            ]
            values.append(quality_index(ph.Grasp.from_matrices(contacts, J=g.J)).value)
        assert values[0] <= values[1] * (1 + 1e-9) <= values[2] * (1 + 2e-9)
    # strictly, where friction is the binding limit (Example 6 near 15°)
    base = quality_index(example6_grasp(20)).value
    contacts, J = example6(20)
    wider = [ph.Contact(c.position, c.normal, 1.2, name=c.name) for c in contacts]
    assert quality_index(ph.Grasp.from_matrices(wider, J=J)).value > base * 1.01


def test_warm_started_sweep_equals_cold_starts(rng):
    g = _prehensile_grasps(rng, 1, n=4, planar=False, models="point_with_friction", spread=0.3)[0]
    family = []
    for a in np.linspace(0, 0.3, 16):
        c0 = g.contacts[0]
        c, s = np.cos(a), np.sin(a)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        contacts = [ph.Contact(c0.position, Rz @ c0.normal, c0.friction), *g.contacts[1:]]
        family.append(ph.Grasp.from_matrices(contacts, J=g.J))
    warm = sweep(family)
    cold = [quality_index(x) for x in family]
    for w, c in zip(warm, cold):
        assert w.value == pytest.approx(c.value, rel=1e-9)
        np.testing.assert_allclose(
            np.concatenate(w.contact_forces), np.concatenate(c.contact_forces), rtol=1e-6, atol=1e-8
        )


def test_per_contact_limits(rng):
    g = example6_grasp(40)
    scalar = quality_index(g, 0.1, 100.0)
    arrays = quality_index(g, [0.1] * 3, np.full(3, 100.0))
    assert arrays.value == pytest.approx(scalar.value, rel=1e-12)
    tighter = quality_index(g, 0.1, [100.0, 100.0, 5.0])
    assert tighter.value < scalar.value
    with pytest.raises(ph.InvalidInputError, match="f_max"):
        quality_index(g, 0.1, [100.0, 0.05, 100.0])
    with pytest.raises(ph.InvalidInputError, match="f_min"):
        quality_index(g, [0.1, -1.0, 0.1], 100.0)
    with pytest.raises(ph.InvalidInputError, match="kappa"):
        quality_index(g, kappa=0.0)


def test_models_and_results_are_json_safe(rng):
    for planar, models in ((True, None), (False, "soft_finger"), (False, None)):
        g = _prehensile_grasps(rng, 1, planar=planar, models=models, spread=0.3)[0]
        r = quality_index(g)
        assert isinstance(r, QualityResult) and r.value > KAPPA**2
        json.dumps(r.to_dict())
    # a warm start from a force-closure certificate works across bases
    g = example6_grasp(50)
    fc = ph.force_closure(g)
    assert quality_index(g, y0=fc).value == pytest.approx(quality_index(g).value, rel=1e-9)
