"""The gradient of the quality index w.r.t. the contacts, against central finite differences.

Every expected derivative is a central difference of an independent re-evaluation: the grasp
is rebuilt through the public API with its contacts moved (``Grasp.from_matrices`` with the
same J, stiffness, E carried as documented) and ``ph.quality_index`` is called on it. A
random direction δ over every coordinate is taken per grasp and (f(θ + hδ) − f(θ − hδ))/2h
is compared with ∇f·δ, relative to ‖∇f‖ ‖δ‖.
"""

from dataclasses import replace

import numpy as np
import pytest
from socp_oracle import random_grasp

import prehensile as ph
from prehensile.model.internal_forces import InternalForces

#: The index's Newton stopped at rounding level in the re-evaluations (decrement ≤ 1e-20 V̄).
TIGHT = ph.QualitySettings(decrement_rtol=1e-20)
#: Central-difference step: truncation h² f''' / 6 ~ 1e-12, rounding eps V̄ / h ~ 1e-10
#: relative on these unit-sized grasps.
STEP = 1e-6
#: Agreement required of the gradient with the central difference (relative to ‖∇‖ ‖δ‖).
FD_RTOL = 1e-6
#: The gradient with a rotated basis E Q equals the original one to this size relative to
#: its norm: the two minimisations stop at different rounding-level ȳ (the gradient is
#: first order in ȳ's error; up to 3.3e-10 measured on these grasps, h up to 13).
BASIS_RTOL = 1e-9
#: Differentiable random hand-less grasps checked.
RANDOM_GRASPS = 120


def moved(grasp, positions, normals, **kw):
    """The grasp rebuilt with its contacts at new points and normals (J, K kept)."""
    contacts = [
        ph.Contact(
            p, n, friction=c.friction, model=c.model, torsional_friction=c.torsional_friction,
            name=c.name, link=c.link,
        )
        for c, p, n in zip(grasp.contacts, positions, normals)
    ]  # fmt: skip
    return ph.Grasp.from_matrices(contacts, object_origin=grasp.object_origin, **kw)


def index(grasp):
    return ph.quality_index(grasp, settings=TIGHT).value


def directional_error(grad, rebuild, grasp, rng, step=STEP):
    """|central difference − ∇·δ| / (‖∇‖ ‖δ‖) along a random δ over points and normals."""
    pos = np.array([c.position for c in grasp.contacts])
    nrm = np.array([c.normal for c in grasp.contacts])
    dp, dn = rng.normal(size=pos.shape), rng.normal(size=nrm.shape)
    plus = index(rebuild(grasp, pos + step * dp, nrm + step * dn))
    minus = index(rebuild(grasp, pos - step * dp, nrm - step * dn))
    fd = (plus - minus) / (2 * step)
    exact = float((grad.positions * dp).sum() + (grad.normals * dn).sum())
    size = np.sqrt((grad.positions**2).sum() + (grad.normals**2).sum())
    return abs(fd - exact) / (size * np.sqrt((dp**2).sum() + (dn**2).sum()))


def same_J(grasp, pos, nrm):
    return moved(grasp, pos, nrm, J=grasp.J)


def differentiable_random_grasps(seed, count, **kw):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        g = random_grasp(rng, **kw)
        grad = ph.quality_gradient(g, settings=TIGHT)
        if grad.differentiable:
            out.append((g, grad))
    return out, rng


# ------------------------------------------------------------------ object-centric (a)


def test_gradient_matches_central_differences_on_random_handless_grasps():
    cases, rng = differentiable_random_grasps(2026, RANDOM_GRASPS)
    errors = [directional_error(grad, same_J, g, rng) for g, grad in cases]
    kinds = {c.model for g, _ in cases for c in g.contacts}
    assert kinds == {"frictionless", "point_with_friction", "soft_finger"}
    assert any(g.is_defective for g, _ in cases) and any(g.is_planar for g, _ in cases)
    assert max(errors) <= FD_RTOL, max(errors)


def test_gradient_value_is_the_quality_index():
    (g, grad), = differentiable_random_grasps(7, 1)[0]  # fmt: skip
    assert grad.value == ph.quality_index(g, settings=TIGHT).value
    assert grad.status == "differentiable" and grad.reason == ""
    assert grad.check()


def test_normals_gradient_is_tangential():
    cases, _ = differentiable_random_grasps(11, 10)
    for g, grad in cases:
        nrm = np.array([c.normal for c in g.contacts])
        radial = np.abs((grad.normals * nrm).sum(axis=1))
        assert radial.max() <= 1e-12 * max(1.0, float(np.abs(grad.normals).max()))


def test_given_E_is_carried_by_the_projector_onto_the_moving_nullspace():
    """A grasp from E alone: F(θ) = R(P_N(θ) E₀), rebuilt with that E at each step."""
    rng = np.random.default_rng(5)
    done = 0
    while done < 20:
        g0 = random_grasp(rng, planar=False, models="point_with_friction", n=4)
        if g0.h0 < 2:
            continue
        E0 = g0.internal.nullspace @ np.linalg.qr(rng.normal(size=(g0.h0, g0.h0 - 1)))[0]
        g = ph.Grasp.from_matrices(list(g0.contacts), E=E0)
        grad = ph.quality_gradient(g, settings=TIGHT)
        if not grad.differentiable:
            continue

        def rebuild(grasp, pos, nrm, E0=E0):
            plain = moved(grasp, pos, nrm)  # E = N(G) at the moved contacts
            N = plain.internal.nullspace
            return moved(grasp, pos, nrm, E=N @ (N.T @ E0))

        assert directional_error(grad, rebuild, g, rng) <= FD_RTOL
        done += 1


def test_anisotropic_stiffness_moves_K_with_the_normals():
    model = ph.Stiffness(normal=3.0, tangential=0.5, torsional=2.0, joint=0.7)
    rng = np.random.default_rng(8)
    done = 0
    while done < 20:
        g0 = random_grasp(rng, n=3, planar=False)
        m = g0.m
        J = rng.normal(size=(m, int(rng.integers(1, m))))
        g = moved(g0, [c.position for c in g0.contacts], [c.normal for c in g0.contacts],
                  J=J, K=model)  # fmt: skip
        grad = ph.quality_gradient(g, stiffness=model, settings=TIGHT)
        if not grad.differentiable or not g.is_defective:
            continue

        def rebuild(grasp, pos, nrm):
            return moved(grasp, pos, nrm, J=grasp.J, K=model)

        assert directional_error(grad, rebuild, g, rng) <= FD_RTOL
        done += 1


# ------------------------------------------------------------------ basis invariance


def test_gradient_does_not_depend_on_the_basis_of_F_hc():
    rng = np.random.default_rng(3)
    done = 0
    while done < 30:
        g = random_grasp(rng)
        if g.h < 2:
            continue
        grad = ph.quality_gradient(g, settings=TIGHT)
        if not grad.differentiable:
            continue
        Q = np.linalg.qr(rng.normal(size=(g.h, g.h)))[0]
        internal = InternalForces(g.E @ Q, g.internal.nullspace, g.rank_G, g.J)
        rotated = replace(g, internal=internal)
        other = ph.quality_gradient(rotated, settings=TIGHT)
        assert np.allclose(rotated.E, g.E @ Q) and not np.allclose(rotated.E, g.E)
        a = np.concatenate([grad.positions.ravel(), grad.normals.ravel()])
        b = np.concatenate([other.positions.ravel(), other.normals.ravel()])
        assert np.linalg.norm(a - b) <= BASIS_RTOL * np.linalg.norm(a)
        assert other.quality.y == pytest.approx(Q.T @ grad.quality.y, rel=1e-6, abs=1e-9)
        done += 1


# ------------------------------------------------------------------ batches


def test_batch_stacks_the_gradients_of_each_grasp():
    """Example 6 at several θ (one layout): each row against its own central difference.

    (Not at θ = 60°, where the gradient vanishes and a relative comparison means nothing.)
    """
    from test_force_closure import example6

    grasps = []
    for theta in (30.0, 45.0, 55.0, 75.0, 90.0):
        contacts, J = example6(theta)
        grasps.append(ph.Grasp.from_matrices(contacts, J=J))
    batch = ph.quality_gradient_batch(grasps, settings=TIGHT)
    assert len(batch) == 5 and batch.differentiable.all()
    assert batch.positions.shape == (5, 3, 3) and batch.parameters is None
    rng = np.random.default_rng(0)
    for b, g in enumerate(grasps):
        assert batch.values[b] == pytest.approx(index(g), rel=1e-12)
        assert directional_error(batch.items[b], same_J, g, rng) <= FD_RTOL
        assert np.array_equal(batch.items[b].positions, batch.positions[b])


def test_batch_refuses_mixed_layouts():
    rng = np.random.default_rng(1)
    a = random_grasp(rng, n=3, planar=False, models="point_with_friction")
    b = random_grasp(rng, n=4, planar=False, models="point_with_friction")
    with pytest.raises(ph.InvalidInputError, match="layout"):
        ph.quality_gradient_batch([a, b])
    with pytest.raises(ph.InvalidInputError, match="at least one"):
        ph.quality_gradient_batch([])


# ------------------------------------------------------------------ no gradient, bad input


def test_non_prehensile_grasp_reports_no_gradient():
    """Two contacts pushing the same way: σ ≥ 0 at ȳ, so no gradient."""
    contacts = [
        ph.Contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], friction=0.5),
        ph.Contact([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], friction=0.5),
    ]
    grad = ph.quality_gradient(ph.Grasp.from_matrices(contacts))
    assert not grad.differentiable and grad.status == "not_differentiable"
    assert "not prehensile" in grad.reason and grad.positions is None
    assert grad.value <= grad.quality.kappa**2 / 3 * (1 + 1e-9)


def test_no_internal_force_reports_no_gradient():
    contacts = [ph.Contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], friction=0.5)]
    grad = ph.quality_gradient(ph.Grasp.from_matrices(contacts))
    assert not grad.differentiable and "h = 0" in grad.reason
    assert grad.to_dict()["positions"] is None


def test_bad_inputs_raise_typed_errors():
    from test_force_closure import example6

    contacts, J = example6(60.0)
    g = ph.Grasp.from_matrices(contacts, J=J)
    with pytest.raises(ph.InvalidInputError, match="Grasp"):
        ph.quality_gradient("grasp")
    with pytest.raises(ph.InvalidInputError, match="stiffness"):
        ph.quality_gradient(g, stiffness=ph.Stiffness(normal=5.0, tangential=1.0))
    with pytest.raises(ph.InvalidInputError, match="motion"):
        ph.quality_gradient(g, motion="q")
    wrong = ph.GraspMotion.from_arrays(np.zeros((2, 4, 3)), np.zeros((2, 4, 3)))
    with pytest.raises(ph.InvalidInputError, match="positions"):
        ph.quality_gradient(g, motion=wrong)
    with pytest.raises(ph.InvalidInputError, match="normals"):
        ph.GraspMotion.from_arrays(np.zeros((2, 3, 3)), np.zeros((2, 3, 2)))
    with pytest.raises(ph.InvalidInputError, match="non-finite"):
        ph.GraspMotion.from_arrays(np.full((1, 3, 3), np.nan), np.zeros((1, 3, 3)))


def test_a_motion_of_the_contacts_gives_the_directional_derivative():
    """A GraspMotion that moves the contacts (J fixed) along one θ: d(1/V̄)/dθ by FD."""
    cases, rng = differentiable_random_grasps(13, 10, planar=False)
    for g, _ in cases:
        pos = np.array([c.position for c in g.contacts])
        nrm = np.array([c.normal for c in g.contacts])
        dp, dn = rng.normal(size=pos.shape), rng.normal(size=nrm.shape)
        dn -= (dn * nrm).sum(axis=1)[:, None] * nrm  # unit normals move tangentially
        motion = ph.GraspMotion.from_arrays(dp[None], dn[None], names=("t",))
        grad = ph.quality_gradient(g, motion=motion, settings=TIGHT)
        plus = index(same_J(g, pos + STEP * dp, nrm + STEP * dn))
        minus = index(same_J(g, pos - STEP * dp, nrm - STEP * dn))
        fd = (plus - minus) / (2 * STEP)
        size = np.sqrt((grad.positions**2).sum() + (grad.normals**2).sum())
        assert grad.parameter_names == ("t",)
        scale = size * np.sqrt((dp**2).sum() + (dn**2).sum())
        assert abs(grad.parameters[0] - fd) <= FD_RTOL * scale


def defective_grasps(rng, model, count):
    """``count`` defective grasps with a random J under ``model`` whose gradient exists:
    (the contacts' grasp, the grasp, its gradient, J, positions, normals), half planar."""
    done = 0
    while done < count:
        g0 = random_grasp(rng, n=3, planar=bool(done % 2))
        m = g0.m
        J = rng.normal(size=(m, int(rng.integers(1, m))))
        pos, nrm = [c.position for c in g0.contacts], [c.normal for c in g0.contacts]
        g = moved(g0, pos, nrm, J=J, K=model)
        grad = ph.quality_gradient(g, stiffness=model, settings=TIGHT)
        if grad.differentiable and g.is_defective:
            done += 1
            yield g0, g, grad, J, pos, nrm


def test_isotropic_stiffness_other_than_the_default():
    """An isotropic model (C = J Jᵀ/k_q + I/k) other than the
    default, on defective grasps: the gradient against central differences, and the grasp
    refused by name when the default model is given instead of its own."""
    model = ph.Stiffness(normal=2.5, tangential=2.5, torsional=2.5, joint=0.4)
    rng = np.random.default_rng(21)
    for _, g, grad, _, _, _ in defective_grasps(rng, model, 10):
        with pytest.raises(ph.InvalidInputError, match="stiffness"):
            ph.quality_gradient(g)  # the default isotropic model is not this grasp's

        def rebuild(grasp, pos, nrm):
            return moved(grasp, pos, nrm, J=grasp.J, K=model)

        assert directional_error(grad, rebuild, g, rng) <= FD_RTOL


@pytest.mark.parametrize(
    "model",
    [
        ph.Stiffness(normal=2.5, tangential=2.5, torsional=2.5, joint=0.4),
        ph.Stiffness(normal=3.0, tangential=0.5, torsional=2.0, joint=0.7),
        ph.Stiffness(normal=3.0, tangential=0.5, torsional=2.0, joint=np.inf),
    ],
    ids=["isotropic", "anisotropic", "rigid joints"],
)
def test_jacobian_gradient_matches_central_differences_of_J(model):
    """d(1/V̄)/dJ with the contacts fixed: J moves F_hc, and K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ with
    it (not for rigid joints). The grasp rebuilt with J ± h δJ (the same model)."""
    rng = np.random.default_rng(22)
    for g0, _, grad, J, pos, nrm in defective_grasps(rng, model, 10):
        dJ = rng.normal(size=J.shape)
        plus = index(moved(g0, pos, nrm, J=J + STEP * dJ, K=model))
        minus = index(moved(g0, pos, nrm, J=J - STEP * dJ, K=model))
        fd = (plus - minus) / (2 * STEP)
        exact = float((grad.jacobian * dJ).sum())
        size = float(np.linalg.norm(grad.jacobian) * np.linalg.norm(dJ))
        assert abs(fd - exact) <= FD_RTOL * size, (fd, exact)
