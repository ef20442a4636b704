"""The gathered force-closure problem: one compiled path for every call shape.

The cone arrays the compiled kernel builds are compared with the same quantities written
out here from each Contact's own definition (its cone axis, norm weights and α); every
call shape (point contacts, soft fingers, frictionless contacts, planar grasps, defective
hands, E given directly, plain arrays, a batch) gets the verdict of the independent margin
SOCP (Clarabel) and a certificate that checks; the fast constructors set every field.
"""

import dataclasses

import numpy as np
import pytest
from socp_oracle import grasp_margin, random_grasp

import prehensile as ph
from prehensile.closure.force import ForceClosureProblem, force_closure, force_closure_batch

#: |t*| of the oracle below this is within Clarabel's tolerances: the verdict is not compared.
DECISIVE = 1e-6


def written_out_cones(g: ph.Grasp) -> dict[str, np.ndarray]:
    """The cone arrays of one grasp from its contacts' definitions (no prehensile kernel)."""
    n = len(g.contacts)
    k = max(c.n_components for c in g.contacts)
    h = g.h
    E = g.E
    Ep = np.zeros((n, k, h))
    axis = np.zeros((n, k))
    weights = np.ones((n, k))
    alpha = np.zeros(n)
    mu_eff = np.ones(n)
    inv_d = np.ones(n)  # 1 / min D_i
    start = 0
    for i, c in enumerate(g.contacts):
        size = c.n_components
        Ep[i, :size] = E[start : start + size]
        start += size
        axis[i, :size] = c.cone_axis
        weights[i, :size] = c.norm_weights
        alpha[i] = c.alpha
        if c.model != "frictionless":
            mu_eff[i] = c.friction if c.friction > 0 else 1.0
            inv_d[i] = 1.0 / min(1.0, float(c.norm_weights.min()))
    M = weights[:, :, None] * Ep
    N = np.einsum("ik,ikh->ih", axis, M)
    free = np.array([c.model == "frictionless" for c in g.contacts])
    norm_factor = np.where(free, 1.0, inv_d / np.where(free, 1.0, alpha))
    # the bounds of certificates.dual_bound: F = max 1/(α min D), and Y
    Y = np.max((1 + mu_eff) * inv_d) * (1 + 2 * np.sum(1 / mu_eff)) + n * np.max(inv_d)
    return {
        "E": Ep,
        "M": M,
        "N": N,
        "axis": axis,
        "weights": weights,
        "alpha": alpha,
        "mu_eff": mu_eff,
        "norm_factor": norm_factor,
        "factor": np.array(norm_factor.max()),
        "Y": np.array(Y),
    }


def shapes(rng: np.random.Generator) -> list[ph.Grasp]:
    """Grasps of every call shape: models, planar, defective hands, E given directly."""
    out = []
    for models, planar, n in (
        ("point_with_friction", False, 4),
        ("soft_finger", False, 3),
        ("frictionless", False, 9),
        ("point_with_friction", True, 4),
        (None, False, 5),  # a mix of models
        (None, True, 4),
    ):
        for _ in range(6):
            out.append(random_grasp(rng, n=n, planar=planar, models=models))
    # E given directly (no hand), and a defective hand's grasp
    for g in out[:6]:
        out.append(ph.Grasp.from_matrices(g.contacts, E=g.E[:, : max(1, g.h - 1)]))
    return out


def test_kernel_cone_arrays_are_the_contacts_cones():
    rng = np.random.default_rng(31)
    for g in shapes(rng):
        cones = ForceClosureProblem.from_grasp(g).cones
        expected = written_out_cones(g)
        for name, value in expected.items():
            got = np.asarray(getattr(cones, name))[0]
            np.testing.assert_allclose(got, value, rtol=1e-14, atol=1e-15, err_msg=name)
        # stacked: each contact's M_i with N_i appended
        n, k, h = expected["M"].shape
        MN = np.concatenate([expected["M"], expected["N"][:, None]], axis=1)
        np.testing.assert_allclose(cones.MN[0], MN.reshape(n * (k + 1), h), atol=1e-15)
        assert bool(cones.zero_mu[0]) == any(
            c.model != "frictionless" and c.friction == 0 for c in g.contacts
        )


def test_every_call_shape_agrees_with_the_margin_socp():
    rng = np.random.default_rng(32)
    compared = 0
    for g in shapes(rng):
        r = force_closure(g)
        assert r.check(), r.check().message
        t = grasp_margin(g).t
        if np.isfinite(t) and abs(t) > DECISIVE:
            assert r.is_prehensile == (t > 0), (g, t, r.status)
            compared += 1
        # the batch of one and the single call are the same compiled code
        b = force_closure_batch([g])[0]
        assert b.to_dict() == r.to_dict()
    assert compared >= 30


def test_a_batch_of_mixed_h_matches_the_single_calls():
    rng = np.random.default_rng(33)
    grasps = [random_grasp(rng, n=4, planar=False, models="soft_finger") for _ in range(12)]
    assert len({g.h for g in grasps}) > 1  # padded columns of E
    batch = force_closure_batch(grasps)
    assert batch.check()
    for b, g in enumerate(grasps):
        single = force_closure(g)
        assert batch[b].status == single.status
        np.testing.assert_allclose(
            batch[b].p, single.p, rtol=1e-7, atol=1e-9 * np.abs(single.p).max()
        )


def test_plain_arrays_give_the_grasps_verdicts():
    rng = np.random.default_rng(34)
    for _ in range(8):
        g = random_grasp(rng, n=4, planar=False, models="soft_finger")
        problem = ForceClosureProblem.from_arrays(
            g.E,
            np.array([c.normal for c in g.contacts]),
            [c.friction for c in g.contacts],
            "soft_finger",
            [c.torsional_friction for c in g.contacts],
            G=g.G,
        )
        r = force_closure(problem)
        assert r.check()
        assert r.status == force_closure(g).status


def test_no_internal_force_is_not_prehensile_with_the_cone_axes_as_dual():
    # three frictionless contacts pushing along -x, -y, -z: their forces sum to zero only
    # when all vanish, so N(G) = 0 and h = 0 (Definition 6 needs an internal force strictly
    # inside every cone)
    contacts = [
        ph.Contact([1.0, 0, 0], [-1.0, 0, 0], model="frictionless"),
        ph.Contact([0, 1.0, 0], [0, -1.0, 0], model="frictionless"),
        ph.Contact([0, 0, 1.0], [0, 0, -1.0], model="frictionless"),
    ]
    g = ph.Grasp.from_matrices(contacts)
    assert g.h == 0
    r = force_closure(g)
    assert r.status == "not_prehensile" and r.check()
    assert r.dual is not None
    for lam, c in zip(r.dual, contacts, strict=True):
        np.testing.assert_array_equal(lam, c.cone_axis)


@pytest.mark.parametrize("models", ["point_with_friction", "soft_finger"])
def test_fast_constructors_set_every_field(models):
    g = random_grasp(np.random.default_rng(35), n=3, planar=False, models=models)
    for obj in (ForceClosureProblem.from_grasp(g), force_closure(g)):
        names = [f.name for f in dataclasses.fields(obj)]
        assert all(name in vars(obj) for name in names)
        again = dataclasses.replace(obj)  # through the dataclass's own __init__
        for name in names:
            assert getattr(again, name) is getattr(obj, name), name
