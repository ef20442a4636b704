"""Verdicts that do not depend on the choice of origin or of the length unit.

Every rank and null space of a wrench matrix is decided on the matrix normalised
(prehensile.numerics.linalg.normalised_wrenches: moments about the grasp's central point,
force and moment rows of unit size). The sweeps below move the origin of the wrenches
1e-3 to 1e8 grasp sizes away and change the length unit by 1e-6 to 1e9, on Examples 1 and 6
of the paper and on random grasps: the verdicts, ranks and margins stay the same and every
certificate, returned in the user's frame, passes its check(). The free-motion cone
(Algorithm 1) is swept on Examples 1-5 and random sets: the same classification, number of
rays and lineality dimension in every frame, check() valid in each, and the rays cdd's.
"""

from __future__ import annotations

import numpy as np
import pytest
from problems import (
    PAPER_CONES,
    example1_cube,
    example3_planar,
    example6,
    gn_matrix,
    paper_example,
    random_contacts,
)
from test_free_motion_cone import cdd_cone, same_rays, same_subspace

import prehensile as ph
from prehensile.errors import InvalidInputError
from prehensile.numerics.linalg import normalised_wrenches

OFFSETS = (0.0, 1e-3, 1.0, 1e2, 1e4, 1e5, 1e6, 1e8)
SCALES = (1e-6, 1e-3, 1.0, 1e3, 1e6, 1e9)
# a fixed direction of the origin offset, not along any axis of the examples
DIRECTION = np.array([0.6, -0.48, 0.64])


def frames(k: int) -> list[tuple[float, float, np.ndarray]]:
    """(offset, scale, origin in the scaled unit) for every offset and unit of the sweep."""
    direction = DIRECTION[:k] / np.linalg.norm(DIRECTION[:k])
    return [(o, s, o * s * direction) for o in OFFSETS for s in SCALES]


def form_closure_in(points, normals, origin, scale):
    A = ph.constraint_matrix(points * scale, normals, origin=origin)
    return A, ph.form_closure(A)


def test_example1_form_closure_in_every_frame():
    points, normals = example1_cube()
    for offset, scale, origin in frames(3):
        A, r = form_closure_in(points, normals, origin, scale)
        where = f"offset {offset:g}, unit {scale:g}"
        assert r.is_form_closure and r.rank == 6, where
        assert r.margin == pytest.approx(0.875, rel=1e-6), where
        assert r.check().valid, where
        # the certificate is the paper's x = [1 1 1 1 1 1 2] / 8 in every frame
        np.testing.assert_allclose(r.certificate, np.array([1, 1, 1, 1, 1, 1, 2]) / 8, atol=1e-6)
        # one contact fewer: Proposition 1, a free motion that is one in the user's frame
        cut = ph.form_closure(A[:, :6])
        assert not cut.is_form_closure and cut.check().valid, where


def test_example1_extreme_magnitudes():
    points, normals = example1_cube()
    A = gn_matrix(points, normals)
    for factor in (1e-200, 1e-100, 1e100, 1e200, 1e300):
        r = ph.form_closure(A * factor)
        assert r.is_form_closure and r.margin == pytest.approx(0.875), factor
        assert r.check().valid, factor


@pytest.mark.parametrize("theta, closed", [(60.0, True), (10.0, False)])
def test_example6_force_closure_in_every_frame(theta, closed):
    points, normals, J, _ = example6(theta)
    for offset, scale, origin in frames(3):
        contacts = [ph.Contact(p * scale, n, friction=1.0) for p, n in zip(points, normals)]
        # prismatic fingers: J (contact velocity per joint velocity) has no length unit
        g = ph.Grasp.from_matrices(contacts, J=J, object_origin=origin)
        where = f"θ = {theta}, offset {offset:g}, unit {scale:g}"
        assert (g.rank_G, g.h0, g.h) == (6, 3, 1), where
        fc = ph.force_closure(g)
        assert fc.is_force_closure is closed, where
        # frictionless, three contacts: Proposition 1 in every frame
        fm = ph.form_closure(g)
        assert not fm.is_form_closure and fm.check().valid, where


def test_example6_force_certificates_and_partial_closure_in_every_frame():
    points, normals, J, _ = example6(60.0)
    rng = np.random.default_rng(2)
    for offset, scale, origin in frames(3):
        contacts = [ph.Contact(p * scale, n, friction=1.0) for p, n in zip(points, normals)]
        g = ph.Grasp.from_matrices(contacts, J=J, object_origin=origin)
        where = f"offset {offset:g}, unit {scale:g}"
        fc = ph.force_closure(g)
        check = fc.check()
        assert fc.is_force_closure and check.valid, (where, check.message)
        # the equilibrium residual is measured on G normalised too: tight in every frame
        assert check.values["equilibrium_residual"] <= 1e-12, where
        part = ph.partial_force_closure(g)
        assert part.is_partial_force_closure and part.check().valid, where
        w = g.G @ rng.normal(size=g.G.shape[1])  # a wrench the contacts can balance
        p = np.concatenate(part.contact_forces(w))
        np.testing.assert_allclose(g.G @ p, w, atol=1e-9 * np.abs(g.G).max() * np.abs(p).max())


def test_equilibrium_residual_does_not_loosen_at_far_origins():
    from prehensile.closure.force.certificates import equilibrium_residual

    points, normals, _, _ = example6(60.0)
    contacts = [ph.Contact(p, n, friction=1.0) for p, n in zip(points, normals)]
    near = ph.Grasp.from_matrices(contacts).G
    # p: an internal force plus a moment imbalance about the grasp's centre of 1e-6
    p = np.random.default_rng(4).normal(size=near.shape[1])
    p -= near.T @ np.linalg.lstsq(near.T, p, rcond=None)[0]
    p += np.linalg.lstsq(near, np.r_[0, 0, 0, 0, 0, 1e-6 * np.linalg.norm(p)], rcond=None)[0]
    ref = equilibrium_residual(near, p)
    assert ref > 1e-8
    for offset in (1e2, 1e3):
        # the same residual (the user's frame alone divides it by the offset)
        G = ph.Grasp.from_matrices(contacts, object_origin=offset * DIRECTION).G
        assert equilibrium_residual(G, p) == pytest.approx(ref, rel=1e-3), offset
    # beyond 1/MOMENT_FLOOR grasp sizes the moments are scaled down no more than the floor
    G = ph.Grasp.from_matrices(contacts, object_origin=1e6 * DIRECTION).G
    user = np.linalg.norm(G @ p) / (np.linalg.norm(G, 2) * np.linalg.norm(p))
    assert user < 1e-11 and equilibrium_residual(G, p) > 1e-3 * ref


def test_example6_through_the_hand_at_far_origins():
    hand = ph.load_hand("star_gripper")
    a = 1 / (2 * np.sqrt(3))
    tips = [(90, "finger_1_tip"), (210, "finger_2_tip"), (330, "finger_3_tip")]
    contacts = [
        ph.Contact(
            link=link,
            position=[a * np.cos(np.radians(t)), a * np.sin(np.radians(t)), 0],
            normal=[-np.cos(np.radians(t)), -np.sin(np.radians(t)), 0],
            friction=1.0,
        )
        for t, link in tips
    ]
    for offset in OFFSETS:
        g = hand.grasp([0.8 - a], contacts, object_origin=offset * DIRECTION)
        assert (g.rank_G, g.h0, g.h) == (6, 3, 1), offset
        assert ph.force_closure(g).is_force_closure, offset


def test_random_grasps_in_every_frame():
    rng = np.random.default_rng(7)
    for trial in range(12):
        n = int(rng.integers(6, 12))
        points, normals = random_contacts(rng, n, spread=0.4)
        J = rng.normal(size=(3 * n, int(rng.integers(1, 3 * n))))
        ref = None
        for offset, scale, origin in frames(3):
            _, r = form_closure_in(points, normals, origin, scale)
            contacts = [ph.Contact(p * scale, q, friction=0.5) for p, q in zip(points, normals)]
            # J's rows are contact velocities: they scale with the unit of length (K given:
            # the default stiffness has units of its own)
            g = ph.Grasp.from_matrices(contacts, J=J * scale, K=np.eye(3 * n), object_origin=origin)
            got = (r.is_form_closure, r.rank, g.rank_G, g.h0, g.h)
            where = f"trial {trial}, offset {offset:g}, unit {scale:g}"
            assert r.check().valid, where
            if ref is None:
                ref, margin = got, r.margin
            assert got == ref, where
            assert r.margin == pytest.approx(margin, rel=1e-5, abs=1e-9), where


def test_random_planar_form_closure_in_every_frame():
    rng = np.random.default_rng(11)
    verdicts = set()
    for trial in range(12):
        points, normals = random_contacts(rng, int(rng.integers(3, 7)), planar=True)
        ref = None
        for offset, scale, origin in frames(2):
            _, r = form_closure_in(points, normals, origin, scale)
            where = f"trial {trial}, offset {offset:g}, unit {scale:g}"
            assert r.check().valid, where
            got = (r.is_form_closure, r.rank)
            ref = ref or got
            assert got == ref, where
        verdicts.add(ref[0])
    assert verdicts == {True, False}  # both kinds were swept


def test_partial_closure_and_free_motions_map_back_to_the_user_frame():
    # Example 3: the normals meet at the origin; the rotation about it is free (Prop. 3)
    points, normals = example3_planar()
    for offset in (0.0, 1.0, 1e3, 1e6):
        origin = -offset * DIRECTION[:2] / np.linalg.norm(DIRECTION[:2])
        A = ph.constraint_matrix(points, normals, origin=origin)
        # the rotation about the meeting point, in the user's frame: v = ω × (o − c)
        c = -origin
        u = np.array([c[1], -c[0], 1.0])
        r = ph.partial_form_closure(A, u)
        assert not r.is_form_closure and r.rank == 0 and r.check().valid, offset
        full = ph.form_closure(A)
        assert not full.is_form_closure and full.rank == 2 and full.check().valid, offset
        assert full.free_motion is not None


def test_normalised_wrenches_is_a_change_of_frame():
    rng = np.random.default_rng(3)
    points, normals = random_contacts(rng, 8)
    A = gn_matrix(points, normals)
    An, W = normalised_wrenches(A)
    c = np.abs(A).max()
    np.testing.assert_allclose(W @ A / c, An, atol=1e-14)
    # the force rows and the moment rows have unit size
    assert np.linalg.norm(An[:3]) == pytest.approx(1.0)
    assert np.linalg.norm(An[3:]) == pytest.approx(1.0)
    # moved (by less than 1e4 grasp sizes: MOMENT_FLOOR) and rescaled, the same matrix
    for origin, scale in (([3e-4, -1e-4, 2e-4], 1e-4), ([1e9, 0, 0], 1e7), ([0, 50, 0], 1)):
        Bn, _ = normalised_wrenches(ph.constraint_matrix(points * scale, normals, origin=origin))
        np.testing.assert_allclose(Bn, An, atol=1e-10)
    # point contacts with friction: moments about the contacts' centroid
    G = ph.Grasp.from_matrices([ph.Contact(p, q, friction=0.5) for p, q in zip(points, normals)]).G
    W = normalised_wrenches(G)[1]
    p = np.array([W[4, 2], W[5, 0], W[3, 1]]) / W[5, 5]  # −S(p) / b below the diagonal
    np.testing.assert_allclose(p, points.mean(axis=0), atol=1e-9)
    # a single point: its moments stay zero (the length floor)
    one = ph.Grasp.from_matrices([ph.Contact(points[0], normals[0], friction=0.5)] * 2).G
    assert np.abs(normalised_wrenches(one)[0][3:]).max() < 1e-9
    assert ph.Grasp.from_matrices([ph.Contact(points[0], normals[0], friction=0.5)] * 2).rank_G == 3


def cone_signature(cone: ph.FreeMotionCone) -> tuple[str, int, int]:
    """What a change of origin or unit must leave alone: class, number of rays, h."""
    return cone.status, cone.rays.shape[1], cone.h


def sweep_cone(
    points: np.ndarray, normals: np.ndarray, label: str, skip=lambda offset, scale: False
) -> tuple[str, int, int]:
    """The cone's signature, the same in every frame of the sweep and checked in each."""
    ref = None
    for offset, scale, origin in frames(points.shape[1]):
        if skip(offset, scale):
            continue
        A = ph.constraint_matrix(points * scale, normals, origin=origin)
        cone = ph.free_motion_cone(A)
        where = f"{label}, offset {offset:g}, unit {scale:g}"
        check = cone.check()
        assert check.valid, (where, check.message)
        assert (cone.dimension == cone.d) is cone.is_strongly_accessible, where
        assert cone.is_accessible == (not ph.form_closure(A).is_form_closure), where
        ref = ref or cone_signature(cone)
        assert cone_signature(cone) == ref, where
        # every generator is a free motion of A, in the user's frame
        for u in cone.convex_basis.T:
            assert cone.contains(u), where
    assert ref is not None
    return ref


# the frame the cdd oracle is compared in: origin 1e2 grasp sizes away, millimetres
ORACLE_OFFSET, ORACLE_SCALE = 1e2, 1e3


def matches_cdd_in_a_moved_frame(points: np.ndarray, normals: np.ndarray) -> None:
    k = points.shape[1]
    origin = ORACLE_OFFSET * ORACLE_SCALE * DIRECTION[:k] / np.linalg.norm(DIRECTION[:k])
    for scale, at in ((1.0, np.zeros(k)), (ORACLE_SCALE, origin)):
        A = ph.constraint_matrix(points * scale, normals, origin=at)
        cone = ph.free_motion_cone(A)
        L, rays = cdd_cone(A)
        assert same_subspace(cone.lineality, L)
        assert same_rays(cone.rays, rays, L), (cone.rays, rays)


def moments_all_round_off(offset: float, scale: float) -> bool:
    """Example 3's frames whose moments are round-off alone, above the length floor.

    Its contact lines meet at the grasp's centre: with the origin there (offset ≲ 1e-3
    sizes) every moment of A is round-off, of size ε·|c| in the length unit, and nothing in
    A tells it from a real moment but LENGTH_FLOOR (1e-6 units): in units of 1e3 or more
    the round-off passes the rank threshold and the lineality is lost (form closure's rank
    too). At any other origin the moments are real and the sweep holds.
    """
    return offset < 1.0 and scale > 1.0


@pytest.mark.parametrize("name", ["example1", *sorted(PAPER_CONES)])
def test_paper_free_motion_cones_in_every_frame(name):
    points, normals = paper_example(name)
    skip = moments_all_round_off if name == "example3" else lambda offset, scale: False
    status, rays, h = sweep_cone(points, normals, name, skip)
    if name in PAPER_CONES:
        lineality, expected, accessible, strongly = PAPER_CONES[name]
        assert (rays, h) == (expected.shape[1], lineality.shape[1])
        assert status == (
            "strongly_accessible" if strongly else "accessible" if accessible else "x"
        )
    else:
        assert (status, rays, h) == ("not_accessible", 0, 0)  # Example 1: form closure
    matches_cdd_in_a_moved_frame(points, normals)


@pytest.mark.xfail(strict=True, reason="moments that are all round-off: LENGTH_FLOOR")
def test_example3_with_its_origin_at_the_meeting_point_in_millimetres():
    points, normals = example3_planar()
    cone = ph.free_motion_cone(ph.constraint_matrix(points * 1e3, normals))
    assert cone.h == 1 and cone.check().valid


@pytest.mark.parametrize("planar", [False, True], ids=["3d", "planar"])
def test_random_free_motion_cones_in_every_frame(planar):
    rng = np.random.default_rng(29 if planar else 31)
    seen = set()
    for trial in range(10):
        n = int(rng.integers(2, 7 if planar else 9))
        points, normals = random_contacts(rng, n, planar, [0.3, 1.0, 3.0][trial % 3])
        seen.add(sweep_cone(points, normals, f"trial {trial}")[0])
        matches_cdd_in_a_moved_frame(points, normals)
    assert len(seen) >= 2  # more than one class was swept


def test_rank_deficient_free_motion_cones_in_every_frame():
    # Example 3 moved off its meeting point and a line of contacts in space: 0 < h < d
    rng = np.random.default_rng(5)
    z = rng.uniform(-1, 1, size=4)
    line = np.column_stack([0.3 + 0 * z, -0.2 + 0 * z, z])
    ring = rng.uniform(0, 2 * np.pi, size=5)
    centre = np.array([0.4, -0.7])
    circle = centre + np.column_stack([np.cos(ring), np.sin(ring)])
    for label, points, normals in (
        ("line", line, np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, 1.0], [0, 0, 1.0]])),
        ("concurrent", circle, centre - circle),
    ):
        _, _, h = sweep_cone(points, normals, label)
        assert 0 < h < (6 if points.shape[1] == 3 else 3), label
        matches_cdd_in_a_moved_frame(points, normals)


@pytest.mark.parametrize("name", ["margin_tol", "rank_rtol", "certificate_tol"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -1.0, 1.0, "1e-9", None])
def test_tolerances_are_refused_unless_finite_and_in_range(name, value):
    A = gn_matrix(*example1_cube())
    with pytest.raises(InvalidInputError, match=name):
        ph.form_closure(A, **{name: value})
    with pytest.raises(InvalidInputError, match=name):
        ph.partial_form_closure(A, np.eye(6)[:, :2], **{name: value})


# ---------------------------------------------------------------- a pad sliding on a face

#: Quality indices of one patch, its object moved, agree to this (relative): the same
#: Newton problem up to the order of the contacts and the origin of the wrenches.
INDEX_RTOL = 1e-9


def jaw_on_box(hand: ph.Hand, size, position, mu: float = 0.5):
    box = ph.Box(size, position=position)
    closed = hand.close([0.0], box, friction=mu)
    g = hand.grasp(closed.q, closed.contacts.contacts, object_origin=box.position, obj=box)
    return closed.contacts.patches, ph.force_closure(g), ph.quality_index(g).value


@pytest.mark.parametrize(
    "size, shift",
    [
        ([0.06, 0.04, 0.03], [0.0, 0.005, 0.0]),  # the box face inside the pad, moved in y
        ([0.06, 0.04, 0.03], [0.0, 0.0, -0.005]),  # ... and in z
        ([0.06, 0.04, 0.03], [0.0, 0.0, 0.01]),  # now overhanging the pad's top edge
        ([0.06, 0.1, 0.05], [0.0, 0.0, 0.005]),  # the pad inside the box face
    ],
)
def test_a_box_sliding_along_the_jaws_keeps_its_verdict_and_index(size, shift):
    """The parallel jaw on a box slid along its pads, through detection, G, Eq. (10), the
    Newton test and the index.

    Each jaw's patch is the overlap rectangle of its face and the box's; the two are one
    rectangle translated along x (tests/test_patches.py checks them). Whatever that
    rectangle, the one squeeze of the jaw is p* = the unit normal at each of the 8 vertices
    (Corollary 1, derived in tests/test_patches.py), so E = p*/‖p*‖, and the index, which
    depends on E, the normals, μ and the force bounds alone, is the same for every slide:
    the overlap shrinking (third case) changes the patch, not the index.
    """
    hand = ph.load_hand("parallel_jaw")
    _, fc, index = jaw_on_box(hand, size, [0.0, 0.0, 0.0])
    moved_patches, moved_fc, moved_index = jaw_on_box(hand, size, shift)
    assert fc.is_force_closure and moved_fc.is_force_closure and moved_fc.check()
    assert moved_index == pytest.approx(index, rel=INDEX_RTOL)
    pad_z = (-0.02, 0.02)  # robots/parallel_jaw.urdf: the jaws' boxes are 4 cm tall
    lo, hi = max(pad_z[0], shift[2] - size[2] / 2), min(pad_z[1], shift[2] + size[2] / 2)
    for p in moved_patches:
        assert len(p) == 4 and np.ptp(p.vertices[:, 2]) == pytest.approx(hi - lo, abs=1e-9)


def test_a_box_sliding_along_the_pr2_pads_keeps_its_verdict_and_index():
    """PR2's pads on a box face that contains them: slid 5 mm along the face (x, then z),
    the box leaves both patches where they are (the pads do not move), so the grasp is the
    same but for the origin of its wrenches (the box's centre): same verdict, same index."""
    from test_patches import GAP, pad_meshes

    hand = ph.load_hand("pr2_gripper")
    q = np.array([0.3])
    meshes = pad_meshes(hand, q)
    half = min(float(np.abs(W[:, 1]).min()) for W in meshes.values()) - GAP
    every = np.vstack(list(meshes.values()))
    centre = np.array([every[:, 0].mean(), 0.0, every[:, 2].mean()])
    results = []
    for shift in ([0.0, 0.0, 0.0], [0.005, 0.0, 0.0], [0.0, 0.0, 0.005]):
        box = ph.Box([0.2, 2 * half, 0.2], position=centre + shift)
        found = hand.find_contacts(q, box, links=list(hand.fingertips), friction=0.1)
        g = hand.grasp(q, found.contacts, object_origin=box.position)
        fc = ph.force_closure(g)
        assert fc.is_force_closure and fc.check()
        results.append((found.patches, ph.quality_index(g).value))
    (patches, index), *moved = results
    for other_patches, other_index in moved:
        assert other_index == pytest.approx(index, rel=INDEX_RTOL)
        for a, b in zip(patches, other_patches, strict=True):
            assert np.allclose(a.vertices, b.vertices, atol=1e-12)
