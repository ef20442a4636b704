"""Grasps of a hand at many configurations (Hand.grasp_batch), and the compiled Eq. (10).

The batch is checked against hand.grasp one configuration at a time (its own Pinocchio
placements of the carried contacts, carry_contacts(...).at(q)), against Pinocchio's frame
Jacobians and scipy's null spaces, and its force-closure verdicts against force_closure of
each Grasp. The compiled fallback of Eq. (10) (rank-deficient G, defective hands, an
anisotropic stiffness) is checked against subspace algebra done with numpy and scipy.
"""

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sla

import prehensile as ph

#: Agreement of the batch with the one-at-a-time path and with the oracles: round-off of a
#: few hundred operations on entries of size one.
MATCH_TOL = 1e-10


def projector(B: np.ndarray) -> np.ndarray:
    return B @ B.T


def subspace_intersection(U: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Oracle: orthonormal basis of R(U) ∩ R(V) from N([U, -V]) (scipy, no prehensile code)."""
    U, V = sla.orth(U), sla.orth(V)
    if U.shape[1] == 0 or V.shape[1] == 0:
        return np.zeros((U.shape[0], 0))
    null = sla.null_space(np.hstack([U, -V]), rcond=1e-9)
    if null.shape[1] == 0:
        return np.zeros((U.shape[0], 0))
    return sla.orth(U @ null[: U.shape[1]])


def fingertip_contacts(hand: ph.Hand, q: np.ndarray, mu: float = 0.5, model="point_with_friction"):
    """A contact at each fingertip origin, its normal towards the tips' centroid."""
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [
        ph.Contact(p, centre - p, friction=mu, model=model, link=t, torsional_friction=0.01)
        for t, p in tips.items()
    ]
    return contacts, centre


def configurations(hand: ph.Hand, q: np.ndarray, rng, count: int, spread: float = 0.15):
    """Configurations around q, inside the limits."""
    lo, hi = hand.lower, hand.upper
    width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    Q = q + spread * rng.uniform(-1.0, 1.0, size=(count, hand.nq)) * width
    return np.clip(Q, lo, hi)


@pytest.fixture(scope="module")
def allegro():
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    contacts, centre = fingertip_contacts(hand, q)
    rng = np.random.default_rng(17)
    Q = configurations(hand, q, rng, 300)
    carried = ph.carry_contacts(hand, q, contacts)
    return hand, carried, centre, Q, hand.grasp_batch(Q, carried, object_origin=centre)


def test_batch_rows_are_the_grasps_one_at_a_time(allegro) -> None:
    """300 configurations: G, J, K equal, and the same subspaces N(G) and E, as hand.grasp."""
    hand, carried, centre, Q, batch = allegro
    assert len(batch) == len(Q) and batch.E.shape[:2] == (len(Q), 12)
    for b, q in enumerate(Q):
        g = hand.grasp(q, carried.at(q), object_origin=centre)
        np.testing.assert_allclose(batch.G[b], g.G, atol=MATCH_TOL)
        np.testing.assert_allclose(batch.J[b], g.J, atol=MATCH_TOL)
        np.testing.assert_allclose(batch.K[b], g.K, atol=MATCH_TOL)
        assert (batch.rank_G[b], batch.h0[b], batch.h[b]) == (g.rank_G, g.h0, g.h)
        E = batch.E[b, :, : batch.h[b]]
        np.testing.assert_allclose(projector(E), projector(g.E), atol=MATCH_TOL)
        N = batch.nullspace[b, :, : batch.h0[b]]
        np.testing.assert_allclose(projector(N), projector(g.internal.nullspace), atol=MATCH_TOL)
        assert not batch.E[b, :, batch.h[b] :].any()  # zero padding


def test_batch_against_pinocchio_frames_and_scipy(allegro) -> None:
    """Independent of the library: the contact points from Pinocchio's frame placements, J
    from getFrameJacobian (LOCAL_WORLD_ALIGNED, shifted to the point), N(G) from scipy."""
    hand, carried, _, Q, batch = allegro
    model, data = hand.model, hand.model.createData()
    fids = [model.getFrameId(c.link, pin.FrameType.BODY) for c in carried.contacts]
    for b in range(0, len(Q), 50):
        pin.computeJointJacobians(model, data, Q[b])
        pin.updateFramePlacements(model, data)
        rows = []
        for i, f in enumerate(fids):
            M = data.oMf[f]
            p = M.rotation @ carried.local_positions[i] + M.translation
            n = M.rotation @ carried.local_normals[i]
            np.testing.assert_allclose(batch.points_normals[b, i], np.r_[p, n], atol=MATCH_TOL)
            Jf = pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            r = p - M.translation
            rows.append(Jf[:3] - np.cross(r, Jf[3:].T).T)  # the velocity of the point p
        np.testing.assert_allclose(batch.J[b], np.vstack(rows), atol=MATCH_TOL)
        null = sla.null_space(batch.G[b])
        h0 = batch.h0[b]
        assert h0 == null.shape[1]
        np.testing.assert_allclose(
            projector(batch.nullspace[b, :, :h0]), projector(null), atol=MATCH_TOL
        )


def test_batch_verdicts_are_force_closure_one_at_a_time(allegro) -> None:
    """force_closure_batch of the GraspBatch: each verdict that of force_closure(hand.grasp)."""
    hand, carried, centre, Q, batch = allegro
    result = ph.force_closure_batch(batch)
    single = [ph.force_closure(hand.grasp(q, carried.at(q), object_origin=centre)) for q in Q]
    np.testing.assert_array_equal(result.is_force_closure, [r.is_force_closure for r in single])
    np.testing.assert_array_equal(result.is_prehensile, [r.is_prehensile for r in single])
    assert 0 < np.count_nonzero(result.is_force_closure)  # both verdicts occur (spread)
    assert result.check().valid  # every certificate, checked from E, G and the contacts


def test_grasp_of_a_row_is_that_grasp(allegro) -> None:
    hand, carried, centre, Q, batch = allegro
    g = batch.grasp(7)
    ref = hand.grasp(Q[7], carried.at(Q[7]), object_origin=centre)
    for a, b in zip(g.contacts, ref.contacts, strict=True):
        np.testing.assert_allclose(a.position, b.position, atol=MATCH_TOL)
        np.testing.assert_allclose(a.normal, b.normal, atol=MATCH_TOL)
    np.testing.assert_allclose(projector(g.E), projector(ref.E), atol=MATCH_TOL)
    assert ph.force_closure(g).is_force_closure == ph.force_closure(ref).is_force_closure


@pytest.mark.parametrize(
    ("name", "model"),
    [("panda_hand", "point_with_friction"), ("allegro_right", "soft_finger"),
     ("allegro_right", "frictionless"), ("underactuated_gripper", "point_with_friction")],
)  # fmt: skip
def test_coupled_hands_and_contact_models_in_a_batch(name, model) -> None:
    """Mimic and synergy couplings, soft fingers and frictionless contacts: rows as grasp."""
    hand = ph.load_hand(name)
    q = hand.neutral()
    contacts, centre = fingertip_contacts(hand, q, model=model)
    carried = ph.carry_contacts(hand, q, contacts)
    Q = configurations(hand, q, np.random.default_rng(3), 20)
    stiffness = ph.Stiffness(normal=2.0, tangential=1.0, torsional=0.5, joint=3.0)
    batch = hand.grasp_batch(Q, carried, object_origin=centre, stiffness=stiffness)
    for b, z in enumerate(Q):
        g = hand.grasp(z, carried.at(z), object_origin=centre, stiffness=stiffness)
        np.testing.assert_allclose(batch.J[b], g.J, atol=MATCH_TOL)
        np.testing.assert_allclose(batch.K[b], g.K, atol=MATCH_TOL)
        assert (batch.rank_G[b], batch.h[b]) == (g.rank_G, g.h)
        E = batch.E[b, :, : batch.h[b]]
        np.testing.assert_allclose(projector(E), projector(g.E), atol=MATCH_TOL)


def test_world_fixed_and_planar_contacts() -> None:
    """Contacts given as a sequence stay where they are; planar ones are never carried."""
    hand = ph.load_hand("planar_three_finger")
    q = hand.neutral()
    flat = {t: hand.link_placement(q, t)[:2, 3] for t in hand.fingertips}
    middle = np.mean(list(flat.values()), axis=0)
    contacts = [ph.Contact(p, middle - p, friction=0.5, link=t) for t, p in flat.items()]
    Q = configurations(hand, q, np.random.default_rng(5), 10)
    for given in (contacts, ph.carry_contacts(hand, q, contacts)):
        batch = hand.grasp_batch(Q, given)
        for b, z in enumerate(Q):
            g = hand.grasp(z, contacts)
            np.testing.assert_allclose(batch.G[b], g.G, atol=MATCH_TOL)
            np.testing.assert_allclose(batch.J[b], g.J, atol=MATCH_TOL)


def test_bad_configurations_and_contacts_are_refused(allegro) -> None:
    hand, carried, _, Q, _ = allegro
    with pytest.raises(ph.ConfigurationError, match=r"Q has shape \(16,\)"):
        hand.grasp_batch(Q[0], carried)
    bad = Q[:5].copy()
    bad[3, 2] = hand.upper[2] + 0.5
    with pytest.raises(ph.ConfigurationError, match=r"Q\[3\].*outside its limits"):
        hand.grasp_batch(bad, carried)
    assert len(hand.grasp_batch(bad, carried, check_limits=False)) == 5
    bad[1, 0] = np.nan
    with pytest.raises(ph.ConfigurationError, match=r"Q\[1\].*not finite"):
        hand.grasp_batch(bad, carried, check_limits=False)
    other = ph.load_hand("allegro_right")
    with pytest.raises(ph.InvalidInputError, match="carried by another hand"):
        other.grasp_batch(Q, carried)
    with pytest.raises(ph.InvalidInputError, match="object_origin"):
        hand.grasp_batch(Q, carried, object_origin=[np.inf, 0, 0])


# ------------------------------------------------------------------ the compiled Eq. (10)


def _compliance(contacts, J, kn, kt, kr, kq):
    """C = Ks⁻¹ + J Kq⁻¹ Jᵀ written out per contact (the Cutkosky–Kao series springs)."""
    blocks = []
    for c in contacts:
        if c.model == "frictionless":
            blocks.append(np.array([[1.0 / kn]]))
            continue
        nn = np.outer(c.normal, c.normal)
        block = nn / kn + (np.eye(3) - nn) / kt
        if c.model == "soft_finger":
            block = sla.block_diag(block, [[1.0 / kr]])
        blocks.append(block)
    return sla.block_diag(*blocks) + J @ np.diag(1.0 / np.asarray(kq)) @ J.T


@pytest.mark.parametrize("q", [1, 2, 4])
@pytest.mark.parametrize(
    ("models", "collinear"),
    [(("point_with_friction", "point_with_friction", "frictionless"), True),
     (("point_with_friction", "soft_finger", "frictionless"), False)],
)  # fmt: skip
def test_defective_hands_against_subspace_algebra(q, models, collinear) -> None:
    """A hand of q < h0 DoF, an anisotropic stiffness, collinear contacts (rank G = 5) or
    a soft finger: the compiled fallback of Eq. (10) (no certificate holds for NᵀJ).

    E must span N(G) ∩ (R(KJ) + R(KGᵀ)) (Eq. 10) with K the inverse of the compliance
    written out here, h = rank(NᵀJ), rank G numpy's, and K must be that inverse.
    """
    rng = np.random.default_rng(21 + q)
    direction = rng.normal(size=3)
    points = [t * direction for t in (-1.0, 0.5, 2.0)] if collinear else rng.normal(size=(3, 3))
    contacts = [
        ph.Contact(p, rng.normal(size=3), 0.5, model, torsional_friction=0.02)
        for p, model in zip(points, models, strict=True)
    ]
    G = ph.grasp_matrix(contacts)
    m = G.shape[1]
    J = rng.normal(size=(m, q))
    kq = rng.uniform(1.0, 3.0, size=q)
    stiffness = ph.Stiffness(normal=3.0, tangential=1.5, torsional=0.7, joint=tuple(kq))
    g = ph.Grasp.from_matrices(contacts, J=J, K=stiffness)
    C = _compliance(contacts, J, 3.0, 1.5, 0.7, kq)
    K = np.linalg.inv(C)
    np.testing.assert_allclose(g.K, K, rtol=1e-9, atol=1e-12)
    null = sla.null_space(G)
    rank = np.linalg.matrix_rank(G)
    assert rank == (5 if collinear else 6)
    assert g.rank_G == rank and g.h0 == null.shape[1] == m - rank
    np.testing.assert_allclose(projector(g.internal.nullspace), projector(null), atol=1e-9)
    oracle = subspace_intersection(null, np.hstack([K @ J, K @ G.T]))
    assert g.h == oracle.shape[1] == min(q, m - rank)
    np.testing.assert_allclose(projector(g.E), projector(oracle), atol=1e-8)
    np.testing.assert_allclose(g.E.T @ g.E, np.eye(g.h), atol=1e-12)
    largest = g.E[np.abs(g.E).argmax(axis=0), np.arange(g.h)]
    assert (largest > 0).all()  # the sign convention


def test_frictionless_contacts_fewer_than_d_have_no_internal_forces() -> None:
    """Four frictionless contacts: G is 6 x 4 of rank 4 (numpy), N(G) = 0, E empty."""
    rng = np.random.default_rng(8)
    contacts = [
        ph.Contact(rng.normal(size=3), rng.normal(size=3), model="frictionless") for _ in range(4)
    ]
    g = ph.Grasp.from_matrices(contacts, J=rng.normal(size=(4, 3)))
    assert g.rank_G == np.linalg.matrix_rank(ph.grasp_matrix(contacts)) == 4
    assert g.h0 == g.h == 0 and g.E.shape == (4, 0)
