"""Force closure (Section 3, Algorithm 2) against independent oracles and closed forms."""

import collections
import json

import numpy as np
import problems
import pytest
import scipy.linalg as sla
from socp_oracle import grasp_margin, oracle_margin, random_grasp

import prehensile as ph
from prehensile.closure import barrier as _barrier
from prehensile.closure.force import (
    ForceClosureProblem,
    dual_bound,
    force_closure,
    force_closure_batch,
    partial_force_closure,
    planar_force_closure,
)

S3 = np.sqrt(3.0)


# ------------------------------------------------------------------ helpers written for tests


def in_cone(c: ph.Contact, f: np.ndarray, strict_tol: float = 0.0) -> bool:
    """Coulomb cone membership from the contact's definition (no prehensile code)."""
    if c.model == "frictionless":
        return f[0] > strict_tol
    n = c.normal
    fn = float(n @ f[: c.dim])
    ft = f[: c.dim] - fn * n
    tang = np.linalg.norm(ft)
    if c.model == "soft_finger":
        tang = np.hypot(tang, f[3] * c.friction / c.torsional_friction)
    return c.friction * fn - tang > strict_tol * max(fn, 1e-300) and fn > 0


def one_dof_prehensile(grasp: ph.Grasp) -> bool:
    """h = 1: prehensile iff +e or −e puts every contact force strictly inside its cone."""
    e = grasp.E[:, 0]
    return any(
        all(in_cone(c, s * e[sl], 1e-9) for c, sl in zip(grasp.contacts, grasp.slices))
        for s in (1.0, -1.0)
    )


def example6(theta_deg: float):
    """Example 6: contacts, normals and J(θ) exactly as printed in the paper."""
    points, normals, J, _ = problems.example6(theta_deg)
    contacts = [
        ph.Contact(ci, ni, friction=1.0, name=f"finger {i + 1}")
        for i, (ci, ni) in enumerate(zip(points, normals))
    ]
    return contacts, J


def triangle_contacts(mu: float):
    """Fig. 1-c/1-d: three contacts at the face midpoints of a triangle, normals inward."""
    r = 1 / (2 * S3)
    pts = [[-r, 0.0], [r / 2, r * S3 / 2], [r / 2, -r * S3 / 2]]
    nrm = [[1.0, 0.0], [-0.5, -S3 / 2], [-0.5, S3 / 2]]
    return [
        ph.Contact(p, n, friction=mu, name=f"c{i + 1}") for i, (p, n) in enumerate(zip(pts, nrm))
    ]


# ------------------------------------------------------------------ the barrier (Lemma 3)


@pytest.mark.parametrize("kappa", [1e-5, 1e-2, 0.1, 2.0])
def test_lemma3_coefficients_make_the_barrier_twice_differentiable(kappa):
    a, b, c = _barrier.barrier_coefficients(kappa)
    assert (a, b, c) == pytest.approx((3 / (2 * kappa**4), 4 / kappa**3, 3 / kappa**2), rel=1e-15)
    s = -kappa
    # inside piece 1/(2σ²) and its derivatives, closed form, at σ = −κ
    inside = (1 / (2 * s**2), -1 / s**3, 3 / s**4)
    outside = (a * s**2 + b * s + c, 2 * a * s + b, 2 * a)
    assert outside == pytest.approx(inside, rel=1e-12)


@pytest.mark.parametrize("kappa", [1e-5, 0.1])
def test_barrier_values_follow_eq15(rng, kappa):
    a, b, c = 3 / (2 * kappa**4), 4 / kappa**3, 3 / kappa**2
    sigma = np.concatenate([-kappa * np.exp(rng.uniform(0, 5, 50)), kappa * rng.normal(size=50)])
    V, dV, d2V = _barrier.barrier(sigma, kappa)
    inside = sigma < -kappa
    expect = np.where(inside, 1 / (2 * sigma**2), a * sigma**2 + b * sigma + c)
    np.testing.assert_allclose(V, expect, rtol=1e-12)
    np.testing.assert_allclose(dV, np.where(inside, -(sigma**-3.0), 2 * a * sigma + b), rtol=1e-11)
    np.testing.assert_allclose(d2V, np.where(inside, 3 * sigma**-4.0, 2 * a), rtol=1e-12)
    # continuity of value, slope and curvature across σ = −κ (one-sided differences)
    h = kappa * 1e-7
    lo, hi = (
        _barrier.barrier(np.array([-kappa - h]), kappa),
        _barrier.barrier(np.array([-kappa + h]), kappa),
    )
    for left, right in zip(lo, hi):
        assert left[0] == pytest.approx(right[0], rel=1e-5)


@pytest.mark.parametrize("with_max", [False, True])
def test_gradient_and_hessian_match_finite_differences(rng, with_max):
    kappa = 0.1
    for trial in range(12):
        g = random_grasp(rng, planar=trial % 3 == 0)
        if g.h == 0:
            continue
        c = ForceClosureProblem.from_grasp(g).cones
        n = len(g.contacts)
        fmin = np.full((1, n), 0.5)
        fmax = np.full((1, n), 4.0) if with_max else None
        eps = np.full((1, n), 1e-18)  # ε²
        y = rng.normal(size=(1, g.h)) * 2

        def V(z, c=c, fmin=fmin, fmax=fmax, eps=eps):
            return _barrier.evaluate(c, z[None], fmin, kappa, eps, fmax).V[0]

        pt = _barrier.evaluate(c, y, fmin, kappa, eps, fmax)
        der = _barrier.derivatives(c, pt, kappa)
        step = 1e-6
        basis = np.eye(g.h)
        fd = np.array([(V(y[0] + step * e) - V(y[0] - step * e)) / (2 * step) for e in basis])
        scale = np.abs(fd).max() + 1e-3
        np.testing.assert_allclose(der.grad[0], fd, atol=1e-5 * scale)
        np.testing.assert_allclose(der.R[0].T @ der.r[0], der.grad[0], atol=1e-9 * scale)

        def grad(z, c=c, fmin=fmin, fmax=fmax, eps=eps):
            p = _barrier.evaluate(c, z[None], fmin, kappa, eps, fmax)
            return _barrier.derivatives(c, p, kappa).grad[0]

        H = der.R[0].T @ der.R[0]
        fdH = np.array(
            [(grad(y[0] + step * e) - grad(y[0] - step * e)) / (2 * step) for e in basis]
        )
        np.testing.assert_allclose(H, fdH, atol=1e-4 * (np.abs(fdH).max() + 1e-3))


# ------------------------------------------------------------------ agreement with the SOCP


def test_agrees_with_the_clarabel_socp_on_2000_random_grasps():
    rng = np.random.default_rng(4)
    counts = collections.Counter()
    marginal = []
    by_layout = collections.defaultdict(list)
    for _ in range(2000):
        g = random_grasp(rng)
        r = force_closure(g)
        oracle = grasp_margin(g)
        assert not np.isnan(oracle.t), oracle.status
        counts[r.status] += 1
        assert r.status != "undecided", r.reason
        assert np.all(np.isfinite(r.y)) and np.isfinite(r.V)
        if abs(oracle.t) > 1e-6:
            assert r.is_prehensile == (oracle.t > 0), (r.status, oracle.t, r.margin_bounds)
        else:
            marginal.append((oracle.t, r.status))
        # every certificate checked, without the solver
        assert r.check(), r.check().message
        lo, up = r.margin_bounds
        if np.isfinite(oracle.t):
            assert lo <= oracle.t + 1e-7 * (1 + abs(oracle.t))
            assert oracle.t <= up + 1e-7 * (1 + abs(oracle.t))
        assert r.is_force_closure == (r.is_prehensile and g.rank_G == g.d)
        json.dumps(r.to_dict())
        by_layout[(tuple(c.model for c in g.contacts), g.d)].append((g, r))
    print(f"\nstatuses {dict(counts)}; |t*| <= 1e-6 (marginal band): {len(marginal)} {marginal}")
    assert counts["prehensile"] > 300 and counts["not_prehensile"] > 300
    # the batch path gives the same verdicts, layout by layout
    checked = 0
    for items in by_layout.values():
        if len(items) < 3:
            continue
        batch = force_closure_batch([g for g, _ in items])
        assert list(batch.status) == [r.status for _, r in items]
        for b in range(len(items)):
            assert batch[b].check()
        checked += len(items)
    assert checked > 500


def test_one_dof_hands_agree_with_the_sign_test(rng):
    # h = 1: the closed-form test "±e inside every cone" decides prehensility. J is a
    # squeeze along the normals (projected onto N(G) by scipy) plus noise, so both answers
    # occur.
    seen = collections.Counter()
    for _ in range(150):
        g = random_grasp(rng, n=int(rng.integers(2, 5)), spread=0.3)
        axes = np.concatenate([c.cone_axis for c in g.contacts])
        null = sla.null_space(g.G)
        if null.shape[1] == 0:
            continue
        squeeze = null @ (null.T @ axes)
        J = squeeze + 0.3 * np.linalg.norm(squeeze) * rng.normal(size=g.m) / np.sqrt(g.m)
        g = ph.Grasp.from_matrices(g.contacts, J=J[:, None])
        if g.h != 1:
            continue
        r = force_closure(g)
        expected = one_dof_prehensile(g)
        seen[expected] += 1
        if r.status != "marginal":
            assert r.is_prehensile == expected
    assert seen[True] > 5 and seen[False] > 5


def test_frictionless_prehensility_is_a_positive_null_vector_of_GN(rng):
    # With frictionless contacts and a non-defective hand, prehensile force closure is
    # exactly form closure of GN (Proposition 2), decided by the form-closure LP.
    agree = collections.Counter()
    for trial in range(40):
        planar = trial % 2 == 0
        g = random_grasp(rng, n=int(rng.integers(3, 9)), planar=planar, models="frictionless")
        g = ph.Grasp.from_matrices(g.contacts)
        r = force_closure(g)
        fc = ph.form_closure(ph.constraint_matrix(g))
        if fc.margin > 1e-6 or not fc.is_form_closure:
            assert r.is_force_closure == fc.is_form_closure
            agree[fc.is_form_closure] += 1
    assert agree[True] > 3 and agree[False] > 3


# ------------------------------------------------------------------ closed forms and the paper


def test_fig1_three_fingers_force_closure_parallel_jaw_not():
    contacts = triangle_contacts(mu=0.5)
    # Fig. 1-c: three independently actuated fingers (2 DoF each): J = I.
    hand = ph.Grasp.from_matrices(contacts, J=np.eye(6))
    r = force_closure(hand)
    assert r.is_force_closure and r.check()
    # Fig. 1-d: a parallel jaw, one DoF: the left jaw pushes c1 along +x, the right jaw
    # carries the pins c2, c3 and moves along −x (contact velocities per unit closing).
    J = np.array([[1.0, 0.0, -1.0, 0.0, -1.0, 0.0]]).T
    jaw = ph.Grasp.from_matrices(contacts, J=J)
    assert jaw.h == 1 and jaw.is_defective
    r = force_closure(jaw)
    # the jaw squeezes along x: at c2 the force is along −x, 60° from the normal
    # (−1/2, −√3/2), outside a cone of half-angle atan 0.5 = 26.6°.
    assert not r.is_prehensile and not r.is_force_closure and r.check()
    assert r.status == "not_prehensile" and "c2" in r.reason and "c3" in r.reason
    # with μ > tan 60° = √3 the same jaw squeezes inside all three cones
    jaw2 = ph.Grasp.from_matrices(triangle_contacts(mu=1.8), J=J)
    r2 = force_closure(jaw2)
    assert r2.is_force_closure and r2.check()
    assert force_closure(ph.Grasp.from_matrices(triangle_contacts(mu=1.7), J=J)).status == (
        "not_prehensile"
    )


def test_example6_force_closure_exactly_between_15_and_105_degrees():
    y0 = None
    for theta in range(0, 121):
        contacts, J = example6(theta)
        g = ph.Grasp.from_matrices(contacts, J=J)
        r = force_closure(g, y0=y0)
        y0 = r
        assert r.check(), (theta, r.check().message)
        # Paper: "force-closure grasps (15 deg. < θ < 105 deg.)"; the finger force is
        # |θ − 60°| off the face normal and the cones have 45° half-angle.
        if 15 < theta < 105:
            assert r.is_force_closure, theta
        elif theta in (15, 105):
            assert r.status in ("marginal", "not_prehensile"), (theta, r.status)
        else:
            assert r.status == "not_prehensile", theta


@pytest.mark.parametrize(
    "tilt_deg, mu, prehensile",
    [(30, 0.7, True), (40, 0.7, False), (10, 0.2, True), (15, 0.2, False)],
)
def test_two_antipodal_point_contacts(rng, tilt_deg, mu, prehensile):
    # The only internal force of two point contacts squeezes along the line joining them;
    # prehensile iff the normals are less than atan μ off that line. Never force closure:
    # rotation about the line is unresisted (rank G = 5).
    t = np.radians(tilt_deg)
    axis = rng.normal(size=3)
    axis -= axis[0] * np.array([1.0, 0, 0])
    axis /= np.linalg.norm(axis)
    n1 = np.cos(t) * np.array([1.0, 0, 0]) + np.sin(t) * axis
    n2 = np.cos(t) * np.array([-1.0, 0, 0]) + np.sin(t) * axis
    contacts = [ph.Contact([-1, 0, 0], n1, friction=mu), ph.Contact([1, 0, 0], n2, friction=mu)]
    g = ph.Grasp.from_matrices(contacts)
    r = force_closure(g)
    assert r.is_prehensile == prehensile and r.check()
    assert not r.is_force_closure and not r.full_rank


def test_two_soft_fingers_are_force_closure_where_point_contacts_are_not():
    # Antipodal soft fingers resist the torque about their line by torsional friction.
    pts = [[-1, 0, 0], [1, 0, 0]]
    nrm = [[1, 0, 0], [-1, 0, 0]]
    soft = [
        ph.Contact(p, n, friction=0.5, model="soft_finger", torsional_friction=0.05)
        for p, n in zip(pts, nrm)
    ]
    point = [ph.Contact(p, n, friction=0.5) for p, n in zip(pts, nrm)]
    rs = force_closure(ph.Grasp.from_matrices(soft))
    rp = force_closure(ph.Grasp.from_matrices(point))
    assert rs.is_force_closure and rs.check()
    assert rp.is_prehensile and not rp.is_force_closure


def _three_with_side(J):
    contacts = [
        ph.Contact([-1, 0, 0], [1, 0, 0], friction=0.3, name="left"),
        ph.Contact([1, 0, 0], [-1, 0, 0], friction=0.3, name="right"),
        ph.Contact([0, 1, 0], [0, -1, 0], friction=0.3, name="side"),
    ]
    return ph.Grasp.from_matrices(contacts, J=np.array(J, dtype=float)[:, None])


def test_reason_names_the_contact_pushed_along_its_surface():
    # the jaw drags "side" tangentially (+x) while squeezing left/right
    r = force_closure(_three_with_side([1, 0, 0, -1, 0, 0, 1, 0, 0]))
    assert r.status == "not_prehensile" and r.check()
    assert "side" in r.blocking_contacts and "side" in r.reason


def test_a_contact_the_hand_cannot_load_makes_the_grasp_marginal():
    # Only left/right are squeezed (J ∈ N(G), so E = J/‖J‖): "side" always carries zero
    # force, on the boundary of its cone: t* = 0 exactly, the stall of Theorem 1.
    g = _three_with_side([1, 0, 0, -1, 0, 0, 0, 0, 0])
    assert g.h == 1
    r = force_closure(g)
    assert r.status == "marginal" and not r.is_prehensile and r.check()
    assert r.V >= 3 / 0.1**2  # V ≥ 3/κ² in the stall
    assert "side" in r.reason
    assert grasp_margin(g).t == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("elevation_deg, misses", [(45.0, True), (15.0, False)])
def test_a_cone_the_contact_plane_misses_is_a_single_contact_certificate(elevation_deg, misses):
    # Three point contacts squeeze only in their own plane (z = 0). The third cone's axis
    # rises `elevation` above that plane; with μ = 0.5 (half-angle 26.6°) the plane misses
    # its interior at 45°, so that contact alone blocks: t* = 0 (the other two can squeeze).
    b = np.radians(elevation_deg)
    contacts = [
        ph.Contact([-1, 0, 0], [1, 0.2, 0], friction=0.5, name="left"),
        ph.Contact([1, 0, 0], [-1, 0.2, 0], friction=0.5, name="right"),
        ph.Contact([0, 1, 0], [0, -np.cos(b), np.sin(b)], friction=0.5, name="top"),
    ]
    g = ph.Grasp.from_matrices(contacts)
    r = force_closure(g)
    t = grasp_margin(g).t
    assert r.check()
    if misses:
        assert abs(t) < 1e-7 and not r.is_prehensile
        assert r.blocking_contacts == ("top",) and r.iterations == 0
        assert np.allclose(r.dual[0], 0) and np.allclose(r.dual[1], 0)
    else:
        assert r.is_prehensile == (t > 0) and abs(t) > 1e-6


def test_V_is_eq16_written_out(rng):
    kappa, fmin = 0.1, 0.7
    a, b, c = 3 / (2 * kappa**4), 4 / kappa**3, 3 / kappa**2

    def Vij(s):
        return 1 / (2 * s**2) if s < -kappa else a * s**2 + b * s + c

    for _ in range(10):
        g = random_grasp(rng)
        if g.h == 0:
            continue
        y = rng.normal(size=g.h) * 3
        p = g.E @ y
        expected = 0.0
        for con, sl in zip(g.contacts, g.slices):
            pi = p[sl]
            fn = float(con.cone_axis @ pi)
            sf = (
                -fn
                if con.model == "frictionless"
                else con.alpha * np.linalg.norm(con.norm_weights * pi) - fn
            )
            expected += Vij(sf) + Vij(fmin - fn)  # Eqs. (11), (13), (15), (16)
        cones = ForceClosureProblem.from_grasp(g).cones
        n = len(g.contacts)
        got = _barrier.evaluate(
            cones, y[None], np.full((1, n), fmin), kappa, np.full((1, n), 1e-12)
        ).V[0]
        assert got == pytest.approx(expected, rel=1e-9)


# ------------------------------------------------------------------ certificates


def test_certificates_are_independent_evidence(rng):
    kinds = collections.Counter()
    for _ in range(60):
        g = random_grasp(rng)
        r = force_closure(g)
        p = g.E @ r.y
        if r.is_prehensile:
            # G p = 0, p in span(E), each p_i strictly inside (checked here from scratch)
            assert np.linalg.norm(g.G @ p) <= 1e-9 * np.linalg.norm(g.G, 2) * np.linalg.norm(p)
            assert all(in_cone(c, p[sl]) for c, sl in zip(g.contacts, g.slices))
            kinds["interior"] += 1
        elif r.dual is not None:
            lam = np.concatenate(r.dual)
            # Farkas with slack, re-derived here: write λ_i (cone coordinates) as
            # λ_n n̄ + λ_t, δ_i = λ_n − μ‖λ_t‖ (‖λ_t‖ ≤ λ_n/μ is the dual cone). For any
            # internal force with ‖f_t‖ ≤ μ f_n − t, t ≥ 0, Σ f_n = 1:
            # λ_iᵀp_i ≥ t(δ_i⁺/μ + ‖λ_t‖) − δ_i⁻ and Σλ_iᵀp_i = (Eᵀλ)ᵀy ≤ ‖Eᵀλ‖ max ‖p‖.
            resid = np.linalg.norm(g.E.T @ lam)
            num, den, pmax = 0.0, 0.0, 1.0
            for c, sl in zip(g.contacts, g.slices):
                li = lam[sl] / c.norm_weights
                if c.model == "frictionless":
                    den += max(li[0], 0.0)
                    num += max(-li[0], 0.0)
                    continue
                ln = c.cone_axis @ li
                lt = np.linalg.norm(li - ln * c.cone_axis)
                delta = ln - c.friction * lt
                den += max(delta, 0.0) / c.friction + lt
                num += max(-delta, 0.0)
                pmax = max(pmax, np.hypot(1, c.friction) / min(1.0, c.norm_weights.min()))
            assert (resid * pmax + num) / den <= 1e-9
            kinds["dual"] += 1
    assert kinds["interior"] > 5 and kinds["dual"] > 5


def test_check_rejects_tampered_certificates(rng):
    found = {"p": False, "n": False}
    for _ in range(80):
        g = random_grasp(rng)
        r = force_closure(g)
        if r.is_prehensile and not found["p"]:
            bad = type(r)(**{**r.__dict__, "y": -r.y})
            assert not bad.check()
            found["p"] = True
        if r.status == "not_prehensile" and not found["n"] and g.h:
            lam = list(r.dual)
            lam[0] = -lam[0] - 1.0
            bad = type(r)(**{**r.__dict__, "dual": tuple(lam)})
            assert not bad.check()
            found["n"] = True
    assert all(found.values())


def test_dual_bound_is_an_upper_bound_on_the_oracle_margin(rng):
    # dual_bound holds for ANY λ (not only the solver's): random λ never undercut t*.
    for _ in range(30):
        g = random_grasp(rng)
        if g.h == 0:
            continue
        t = grasp_margin(g).t
        data = ForceClosureProblem.from_grasp(g).contact_data(0)
        for _ in range(5):
            lam = rng.normal(size=g.m)
            assert dual_bound(data, lam) >= t - 1e-7


# ------------------------------------------------------------------ numerics and API


def test_the_verdict_does_not_depend_on_kappa_or_f_min(rng):
    for _ in range(40):
        g = random_grasp(rng)
        verdicts = {
            force_closure(g, f_min=f, kappa=k).status
            for f, k in ((1.0, 0.1), (1e-3, 1e-4), (10.0, 10.0), (1.0, 1e-3))
        }
        assert len(verdicts) == 1, verdicts


def test_degenerate_grasps_never_give_nan():
    # h = 0: no internal force at all (a single contact)
    g0 = ph.Grasp.from_matrices([ph.Contact([0, 0, 1], [0, 0, -1])])
    r = force_closure(g0)
    assert r.status == "not_prehensile" and r.check() and r.y.shape == (0,)
    # a contact the hand can never load (its rows of E are zero) and μ = 0
    contacts = [
        ph.Contact([-1, 0, 0], [1, 0, 0], friction=0.5),
        ph.Contact([1, 0, 0], [-1, 0, 0], friction=0.0),
    ]
    r = force_closure(ph.Grasp.from_matrices(contacts))
    assert r.status in ("not_prehensile", "marginal") and np.isfinite(r.V) and r.check()
    # y0 = 0 (the kink of every ‖p_i‖) is replaced by the default start
    g = ph.Grasp.from_matrices(triangle_contacts(0.5))
    r = force_closure(g, y0=np.zeros(g.h))
    assert r.is_force_closure and np.all(np.isfinite(r.y))


def test_bad_input_raises_typed_errors():
    g = ph.Grasp.from_matrices(triangle_contacts(0.5))
    with pytest.raises(ph.InvalidInputError, match="f_min"):
        force_closure(g, f_min=-1.0)
    with pytest.raises(ph.InvalidInputError, match="kappa"):
        force_closure(g, kappa=float("nan"))
    with pytest.raises(ph.InvalidInputError, match="y0"):
        force_closure(g, y0=np.ones(g.h + 1))
    with pytest.raises(ph.InvalidInputError, match="method"):
        force_closure(g, method="simplex")
    other = ph.Grasp.from_matrices([ph.Contact([0, 1], [0, -1], model="frictionless")] * 2)
    with pytest.raises(ph.InvalidInputError, match="layout"):
        force_closure_batch([g, other])
    with pytest.raises(ph.InvalidInputError, match="G"):
        ForceClosureProblem.from_arrays(np.zeros((6, 1)), np.ones((3, 2)), 0.5)


def test_warm_started_sweeps_converge_in_a_step_or_two():
    iters = []
    previous = None
    for theta in np.arange(20.0, 100.0, 1.0):
        contacts, J = example6(theta)
        r = force_closure(ph.Grasp.from_matrices(contacts, J=J), y0=previous)
        if previous is not None:
            iters.append(r.iterations)
        previous = r
    assert max(iters) <= 1
    # a sweep through grasps that stay non-prehensile
    iters = []
    previous = None
    for theta in np.arange(0.0, 14.0, 0.5):
        contacts, J = example6(theta)
        r = force_closure(ph.Grasp.from_matrices(contacts, J=J), y0=previous)
        assert r.status == "not_prehensile"
        if previous is not None:
            iters.append(r.iterations)
        previous = r
    assert max(iters) <= 2


def test_batch_from_arrays_matches_single_grasps(rng):
    grasps = [random_grasp(rng, n=3, planar=False, models="point_with_friction") for _ in range(40)]
    grasps = [g for g in grasps if g.h > 0]
    h = max(g.h for g in grasps)
    E = np.zeros((len(grasps), 9, h))
    for b, g in enumerate(grasps):
        E[b, :, : g.h] = g.E
    normals = np.array([[c.normal for c in g.contacts] for g in grasps])
    mu = np.array([[c.friction for c in g.contacts] for g in grasps])
    G = np.array([g.G for g in grasps])
    problem = ForceClosureProblem.from_arrays(E, normals, mu, G=G)
    batch = force_closure_batch(problem)
    singles = [force_closure(g) for g in grasps]
    assert list(batch.status) == [r.status for r in singles]
    assert list(batch.is_force_closure) == [r.is_force_closure for r in singles]
    for b in range(len(grasps)):
        assert batch[b].check()
    # warm start of the whole batch from its own answers: prehensile ones take no step
    again = force_closure_batch(problem, y0=batch.y)
    assert list(again.status) == list(batch.status)
    assert np.all(again.iterations[again.is_prehensile] == 0)


# ------------------------------------------------------------------ Proposition 7


def test_partial_force_closure_resists_every_wrench_of_W(rng):
    contacts = [
        ph.Contact([-1, 0, 0], [1, 0, 0], friction=0.5),
        ph.Contact([1, 0, 0], [-1, 0, 0], friction=0.5),
    ]
    g = ph.Grasp.from_matrices(contacts)  # rank G = 5: torque about x is not resistible
    full = partial_force_closure(g)
    assert full.is_partial_force_closure and full.W.shape[1] == 5
    W = rng.normal(size=(6, 2))
    W[3] = 0.0  # no torque about x
    part = partial_force_closure(g, W)
    assert part.is_partial_force_closure
    for _ in range(10):
        w = W @ rng.normal(size=2) * 10
        forces = part.contact_forces(w)
        p = np.concatenate(forces)
        np.testing.assert_allclose(g.G @ p, w, atol=1e-9 * (1 + np.linalg.norm(w)))
        assert all(in_cone(c, f) for c, f in zip(contacts, forces))
    twist = partial_force_closure(g, np.eye(6)[:, 3])
    assert not twist.is_partial_force_closure and twist.unresisted.shape[1] == 1
    with pytest.raises(ph.InvalidInputError):
        twist.contact_forces(np.eye(6)[3])
    # not prehensile: partial closure fails for any W (Proposition 7)
    contacts, J = example6(5.0)
    bad = partial_force_closure(ph.Grasp.from_matrices(contacts, J=J), np.eye(6)[:, :1])
    assert not bad.is_partial_force_closure and "Proposition 7" in bad.reason


# ------------------------------------------------------------------ Fig. 7 and pyramids


def test_planar_reduction_to_form_closure_agrees_with_algorithm_2(rng):
    agree = collections.Counter()
    for _ in range(80):
        g = random_grasp(rng, planar=True, n=int(rng.integers(2, 6)))
        g = ph.Grasp.from_matrices(g.contacts)  # non-defective
        exact = force_closure(g)
        planar = planar_force_closure(g)
        t = grasp_margin(g).t
        assert planar.check() or planar.status == "undecided"
        if abs(t) > 1e-6:
            assert planar.is_prehensile == exact.is_prehensile
            assert planar.is_force_closure == exact.is_force_closure
            agree[exact.is_force_closure] += 1
    assert agree[True] > 5 and agree[False] > 5
    with pytest.raises(ph.InvalidInputError, match="non-defective"):
        planar_force_closure(ph.Grasp.from_matrices(triangle_contacts(0.5), J=np.ones((6, 1))))


def test_pyramids_can_miss_a_prehensile_grasp_the_exact_test_finds():
    # Two point contacts squeezing along y, normals 40° off that line: inside 45° cones
    # (μ = 1), but outside an inscribed 4-edge pyramid whenever the tilt points between two
    # edges (the pyramid reaches only atan(cos 45°) = 35.3° there).
    wrong = 0
    ey = np.array([0.0, 1.0, 0.0])
    for psi in np.linspace(0, np.pi, 13):
        tilt = np.array([np.cos(psi), 0.0, np.sin(psi)])
        t = np.radians(40)
        n1 = np.cos(t) * ey + np.sin(t) * tilt
        n2 = -np.cos(t) * ey + np.sin(t) * tilt
        g = ph.Grasp.from_matrices(
            [ph.Contact(-ey, n1, friction=1.0), ph.Contact(ey, n2, friction=1.0)]
        )
        exact = force_closure(g)
        pyramid = force_closure(g, method="pyramid", edges=4)
        assert exact.is_prehensile and exact.check()
        assert grasp_margin(g).t > 1e-3
        if pyramid.is_prehensile:
            assert pyramid.check()  # an inscribed pyramid's certificate is a true one
        else:
            wrong += 1
            assert not pyramid.check()  # and its "no" carries no certificate for the cones
    assert wrong >= 4


def test_pyramid_yes_implies_exact_yes(rng):
    yes = 0
    for _ in range(60):
        g = random_grasp(rng)
        pyr = force_closure(g, method="pyramid", edges=6)
        if pyr.is_prehensile:
            yes += 1
            assert pyr.check() and force_closure(g).is_prehensile
    assert yes > 5


def test_oracle_margin_of_example6_matches_the_angle():
    # A sanity check of the oracle itself against the closed form: at θ the finger force
    # is |θ − 60°| off the normal; t* = (μ cos β − sin β)/(3 cos β) per unit normal force.
    for theta in (30.0, 60.0, 100.0):
        contacts, J = example6(theta)
        g = ph.Grasp.from_matrices(contacts, J=J)
        beta = np.radians(abs(theta - 60))
        expected = (np.cos(beta) - np.sin(beta)) / (3 * np.cos(beta))
        assert oracle_margin(g.E, g.contacts).t == pytest.approx(expected, rel=1e-6)
        lower = force_closure(g).margin_bounds[0]
        assert lower <= expected + 1e-12
