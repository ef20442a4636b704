"""The catalogue's grippers of whole robots close on an object and are analysed end to end.

TALOS (left), PR2, Baxter and the G1 Dex3 (left) each close on an object placed between their
fingertips by forward kinematics; the grasp is analysed through the API and through the
command line (a grasp file with the hand's name, the closed q, the object and the contacts by
link), and both verdicts are checked against one derived here from the contact points and
normals alone, without the analysis code:

* G (d x m) is built here from the points and normals, its rank and null space N(G) by SVD;
* J from the contact points carried by their links under finite differences in q (and, for a
  soft finger, the links' angular velocity about the normal);
* with the default isotropic stiffness, K = (I + J Jᵀ)⁻¹, the controllable internal forces
  F_hc = N(G) ∩ K(R(J) + R(Gᵀ)) of Eq. (10) are the orthogonal projection of R(J) onto N(G):
  R^m = N(G) ⊕ K R(Gᵀ), the two parts orthogonal in the K⁻¹ inner product, so F_hc is the
  K⁻¹-orthogonal projection of K R(J) onto N(G), N (Nᵀ K⁻¹ N)⁻¹ Nᵀ J, and by Woodbury
  (Nᵀ K⁻¹ N = NᵀN + C Cᵀ with C = Nᵀ J) its range is that of N (NᵀN)⁻¹ Nᵀ J;
* the grasp is prehensile when some vector of F_hc lies strictly inside every friction cone
  (a witness found here is the certificate), and force closure when it is prehensile and
  G has full rank (Corollary 1); G of rank 5 disproves force closure whatever the forces.

The cases: two point contacts with friction on a ball (rank G = 5: prehensile when μ
exceeds the tangent of the angle between their line and the normals, never force closure);
the same contacts as soft fingers (the torsional moments give the sixth rank: force
closure); the TALOS gripper's three pads on a ball (rank 6, the friction threshold μ* of
its one squeeze, checked on both sides); Baxter's two flat pads on a box face as contact
patches: squeezed exactly along their normals with G of full rank, force closure for any
μ > 0 (Corollary 1).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from cli_processes import CliProcesses

import prehensile as ph

#: A finite-difference step in q (rad or m) for J; central differences are exact to
#: O(step²) times the kinematics' curvature, far below RANK_EPS.
FD_STEP = 1e-6
#: Singular values below this fraction of the largest are zero (ranks, null spaces); J by
#: finite differences is accurate to ~1e-10 relative, the smallest genuine singular values
#: of these grasps are above 1e-3 relative.
RANK_EPS = 1e-7
#: Entries of the squeeze this small relative to its largest are zero (Corollary 1's
#: tangential parts).
SQUEEZE_EPS = 1e-8
#: The ball's radius is this fraction of the clearance between its centre and the hand
#: at the open end of the travel: apart at the start, large enough to be reached.
BALL_FRACTION = 0.8
#: Coulomb μ of the verdict tests, and a soft finger's μ_t (m).
MU, MU_T = 0.5, 0.01
#: The threshold tests take the friction this factor on either side of μ*.
THRESHOLD_MARGIN = 1.25
#: Directions tried in a two-dimensional F_hc when looking for a witness force.
WITNESS_ANGLES = 720


@dataclass(frozen=True)
class Case:
    """How a gripper closes on its object in these tests."""

    pads: tuple[str, ...]  # the fingertips between which the object is placed
    direction: tuple[float, ...] | None = None  # closing direction (the hand's if None)
    ball: tuple[float, float, float, float] | None = None  # centre and radius if fixed
    slide: bool = False  # the object may slide until every jaw of the DoF touches
    touching: tuple[str, ...] = field(default=())  # links expected in contact


CASES = {
    # One motor; the object slides towards the two-pad finger until all three pads touch.
    "talos_left_gripper": Case(
        pads=("gripper_left_fingertip_1_link", "gripper_left_fingertip_3_link"),
        ball=(0.0, 0.0, -0.16, 0.02),
        slide=True,
        touching=tuple(f"gripper_left_fingertip_{i}_link" for i in (1, 2, 3)),
    ),
    "pr2_gripper": Case(pads=("r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link")),
    "baxter_gripper": Case(pads=("l_gripper_l_finger_tip", "l_gripper_r_finger_tip")),
    # The thumb against the index; the middle finger stays open.
    "g1_dex3_left": Case(
        pads=("left_hand_thumb_2_link", "left_hand_index_1_link"),
        direction=(-1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 1.0),
    ),
}
TWO_POINT = ("pr2_gripper", "baxter_gripper", "g1_dex3_left")


@pytest.fixture(scope="module")
def hands() -> dict[str, ph.Hand]:
    return {name: ph.load_hand(name) for name in CASES}


@pytest.fixture(scope="module")
def cli():
    processes = CliProcesses()
    yield processes
    processes.close()


# ----------------------------------------------------------------- derivations


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def grasp_matrix(P: np.ndarray, N: np.ndarray, soft: bool, origin: np.ndarray) -> np.ndarray:
    """G: each contact's force (3 columns) and, for a soft finger, its moment about n."""
    blocks = []
    for p, n in zip(P, N, strict=True):
        force = np.vstack([np.eye(3), skew(p - origin)])
        blocks.append(np.hstack([force, np.r_[np.zeros(3), n][:, None]]) if soft else force)
    return np.hstack(blocks)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The axis-angle vector of a small rotation (its skew part, exact to second order)."""
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def contact_jacobian(hand: ph.Hand, q: np.ndarray, P, N, links, soft: bool) -> np.ndarray:
    """J by central differences: each contact point carried by its link, per DoF."""
    rows = 4 if soft else 3
    J = np.zeros((rows * len(P), hand.nq))
    for k, (p, n, link) in enumerate(zip(P, N, links, strict=True)):
        T = hand.link_placement(q, link)
        local = T[:3, :3].T @ (p - T[:3, 3])
        for i in range(hand.nq):
            dq = np.zeros(hand.nq)
            dq[i] = FD_STEP
            Tp, Tm = hand.link_placement(q + dq, link), hand.link_placement(q - dq, link)
            v = (Tp[:3, :3] @ local + Tp[:3, 3] - Tm[:3, :3] @ local - Tm[:3, 3]) / (2 * FD_STEP)
            J[rows * k : rows * k + 3, i] = v
            if soft:
                w = rotation_vector(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * FD_STEP)
                J[rows * k + 3, i] = n @ w
    return J


def span(A: np.ndarray) -> np.ndarray:
    """An orthonormal basis of R(A)."""
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return U[:, :0]
    return U[:, s > RANK_EPS * s[0]]


def null_space(G: np.ndarray) -> np.ndarray:
    _, s, Vt = np.linalg.svd(G)
    rank = int(np.sum(s > RANK_EPS * s[0]))
    return Vt[rank:].T


def inside(f: np.ndarray, N: np.ndarray, soft: bool, mu: float, mu_t: float) -> bool:
    """Whether f lies strictly inside every contact's friction cone (elliptic for a soft
    finger: ‖f_t‖²/μ² + m_n²/μ_t² < f_n²)."""
    rows = 4 if soft else 3
    for k, n in enumerate(N):
        force = f[rows * k : rows * k + 3]
        fn = force @ n
        ft = np.linalg.norm(force - fn * n)
        moment = f[rows * k + 3] if soft else 0.0
        if not (fn > 0 and (ft / mu) ** 2 + (moment / mu_t) ** 2 < fn**2):
            return False
    return True


@dataclass(frozen=True)
class Derived:
    """The verdict derived here from the points, the normals and the links' motion."""

    rank_G: int
    h: int
    F_hc: np.ndarray  # orthonormal basis, m x h
    prehensile: bool
    force_closure: bool


def derive(hand, q, P, N, links, soft: bool, mu: float, origin) -> Derived:
    G = grasp_matrix(P, N, soft, origin)
    rank_G = int(np.linalg.matrix_rank(G, tol=RANK_EPS * np.linalg.norm(G, 2)))
    J = contact_jacobian(hand, q, P, N, links, soft)
    null_G = null_space(G)
    F_hc = span(null_G @ (null_G.T @ J))
    h = F_hc.shape[1]
    assert h <= 2, "a witness search in more than two dimensions is not done here"
    if h == 0:
        candidates: list[np.ndarray] = []
    elif h == 1:
        candidates = [F_hc[:, 0], -F_hc[:, 0]]
    else:
        angles = np.linspace(0.0, 2 * np.pi, WITNESS_ANGLES, endpoint=False)
        candidates = [F_hc @ [np.cos(a), np.sin(a)] for a in angles]
    prehensile = any(inside(f, N, soft, mu, MU_T) for f in candidates)
    return Derived(rank_G, h, F_hc, prehensile, prehensile and rank_G == 6)


# ----------------------------------------------------------------- closing


def travel_ends(hand: ph.Hand, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    still = hand.neutral()
    q_open = np.where(direction > 0, hand.lower, np.where(direction < 0, hand.upper, still))
    q_shut = np.where(direction > 0, hand.upper, np.where(direction < 0, hand.lower, still))
    return q_open, q_shut


def pad_centre(hand: ph.Hand, q: np.ndarray, link: str) -> np.ndarray:
    """The centre of a link's collision geometry in the world (the mean of its boxes')."""
    cm = hand.collision_model
    data, gdata = hand.model.createData(), cm.createData()
    pin.updateGeometryPlacements(hand.model, data, cm, gdata, hand.q_full(q))
    centres = []
    for i, g in enumerate(cm.geometryObjects):
        if hand.model.frames[g.parentFrame].name == link:
            g.geometry.computeLocalAABB()
            centres.append(gdata.oMg[i].act(np.array(g.geometry.aabb_center)))
    return np.mean(centres, axis=0)


@dataclass(frozen=True)
class Closed:
    hand: ph.Hand
    result: ph.CloseResult
    ball: ph.Sphere  # where the closing left it


def close_on_ball(hand: ph.Hand, case: Case) -> Closed:
    d = np.asarray(case.direction if case.direction else hand.closing_direction, float)
    q_open, q_shut = travel_ends(hand, d)
    if case.ball is not None:
        ball = ph.Sphere(case.ball[3], position=case.ball[:3], name="ball")
    else:  # between the pads half-way through the travel, apart from the hand when open
        mid = 0.5 * (q_open + q_shut)
        centre = np.mean([pad_centre(hand, mid, p) for p in case.pads], axis=0)
        probe = hand.find_contacts(q_open, ph.Sphere(1e-9, position=centre), tolerance=1.0)
        clearance = min(x.distance for x in probe)
        ball = ph.Sphere(BALL_FRACTION * clearance, position=centre, name="ball")
    result = hand.close(
        q_open, ball, direction=d, patches="point", slide_object=case.slide, friction=MU
    )
    moved = result.obj if result.obj is not None else ball
    assert isinstance(moved, ph.Sphere)
    return Closed(hand, result, moved)


@pytest.fixture(scope="module")
def closed(hands) -> dict[str, Closed]:
    return {name: close_on_ball(hands[name], case) for name, case in CASES.items()}


def geometry(c: Closed) -> tuple[np.ndarray, np.ndarray, list[str]]:
    found = list(c.result.contacts)
    P = np.array([x.contact.position for x in found])
    N = np.array([x.contact.normal for x in found])
    return P, N, [x.link for x in found]


def api_grasp(c: Closed, model: str, mu: float) -> ph.Grasp:
    P, N, links = geometry(c)
    contacts = [
        ph.Contact(p, n, friction=mu, model=model, link=link, torsional_friction=MU_T)
        for p, n, link in zip(P, N, links, strict=True)
    ]
    return c.hand.grasp(c.result.q, contacts, object_origin=c.ball.position, obj=c.ball)


def grasp_file(folder: Path, name: str, c: Closed, model: str, contacts: list) -> Path:
    data = {
        "name": f"{name}_{model}",
        "hand": name,
        "q": [float(x) for x in c.result.q],
        "friction": MU,
        "model": model,
        "torsional_friction": MU_T,
        "object": {
            "shape": "sphere",
            "radius": float(c.ball.radius),
            "position": [float(x) for x in c.ball.position],
        },
        "contacts": contacts,
    }
    path = folder / f"{name}_{model}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def listed_contacts(c: Closed) -> list[dict]:
    P, N, links = geometry(c)
    return [
        {"link": link, "position": p.tolist(), "normal": n.tolist()}
        for p, n, link in zip(P, N, links, strict=True)
    ]


# ----------------------------------------------------------------- tests


@pytest.mark.parametrize("name", list(CASES))
def test_the_gripper_closes_on_the_ball_with_its_pads(closed, name) -> None:
    c = closed[name]
    expected = CASES[name].touching or CASES[name].pads
    assert sorted(c.result.contacts.links) == sorted(expected)
    assert "contact" in c.result.stopped_by.values()
    # Each contact lies on the ball with the normal into it (the ball's centre).
    P, N, _ = geometry(c)
    radial = P - c.ball.position
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), c.ball.radius, atol=1e-9)
    np.testing.assert_allclose(N, -radial / c.ball.radius, atol=1e-6)


@pytest.mark.parametrize("name", TWO_POINT)
def test_two_point_contacts_are_prehensile_not_force_closure(closed, name) -> None:
    c = closed[name]
    P, N, links = geometry(c)
    line = (P[1] - P[0]) / np.linalg.norm(P[1] - P[0])
    # The internal force is a squeeze along the line between the points, inside both cones
    # when μ > tan θ, θ the angle between the line and each normal.
    tan_theta = [np.tan(np.arccos(abs(line @ n))) for n in N]
    assert max(tan_theta) < MU / THRESHOLD_MARGIN
    derived = derive(c.hand, c.result.q, P, N, links, False, MU, c.ball.position)
    assert (derived.rank_G, derived.h) == (5, 1)
    assert derived.prehensile and not derived.force_closure
    squeeze = derived.F_hc[:, 0].reshape(2, 3)
    assert abs(abs(squeeze[0] @ line) - np.linalg.norm(squeeze[0])) < SQUEEZE_EPS
    g = api_grasp(c, "point_with_friction", MU)
    assert (g.rank_G, g.h) == (derived.rank_G, derived.h)
    fc = ph.force_closure(g)
    assert (fc.is_prehensile, fc.is_force_closure) == (True, False)
    assert fc.check()


@pytest.mark.parametrize("name", TWO_POINT)
def test_the_same_contacts_as_soft_fingers_are_force_closure(closed, name) -> None:
    c = closed[name]
    P, N, links = geometry(c)
    derived = derive(c.hand, c.result.q, P, N, links, True, MU, c.ball.position)
    # The moments about the normals give the moment about the line: rank 6.
    assert derived.rank_G == 6 and derived.h >= 1
    assert derived.prehensile and derived.force_closure
    g = api_grasp(c, "soft_finger", MU)
    assert (g.rank_G, g.h) == (derived.rank_G, derived.h)
    fc = ph.force_closure(g)
    assert fc.is_force_closure
    assert fc.check()


def test_talos_three_pads_close_exactly_above_the_friction_threshold(closed) -> None:
    c = closed["talos_left_gripper"]
    P, N, links = geometry(c)
    base = derive(c.hand, c.result.q, P, N, links, False, MU, c.ball.position)
    assert (base.rank_G, base.h) == (6, 1)
    # One squeeze p spans F_hc: inside every cone exactly when μ > μ* = max ‖p_t‖ / p_n.
    p = base.F_hc[:, 0].reshape(-1, 3)
    pn = np.einsum("ij,ij->i", p, N)
    assert np.all(pn > 0) or np.all(pn < 0)
    mu_star = float(np.max(np.linalg.norm(p - pn[:, None] * N, axis=1) / np.abs(pn)))
    # The side pads touch the ball on their edges, their normals mostly across the squeeze.
    assert mu_star > MU
    for mu, closes in ((mu_star * THRESHOLD_MARGIN, True), (mu_star / THRESHOLD_MARGIN, False)):
        derived = derive(c.hand, c.result.q, P, N, links, False, mu, c.ball.position)
        assert derived.force_closure is closes
        fc = ph.force_closure(api_grasp(c, "point_with_friction", mu))
        assert (fc.is_prehensile, fc.is_force_closure) == (closes, closes), (mu, mu_star)
        assert fc.check()


def baxter_on_a_box(hand: ph.Hand) -> tuple[ph.CloseResult, ph.Box]:
    """Baxter's pads closed on a 3 cm cube between them, as contact patches."""
    centre = pad_centre(hand, hand.neutral(), CASES["baxter_gripper"].pads[0])
    box = ph.Box([0.03, 0.03, 0.03], position=[0.0, 0.0, float(centre[2])], name="box")
    q_open, _ = travel_ends(hand, np.asarray(hand.closing_direction))
    return hand.close(q_open, box, friction=MU), box


@pytest.mark.parametrize("mu", [0.02, MU])
def test_baxter_pads_squeezed_along_their_normals_are_force_closure_for_any_friction(
    hands, mu
) -> None:
    hand = hands["baxter_gripper"]
    result, box = baxter_on_a_box(hand)
    found = list(result.contacts)
    assert {p.link for p in result.contacts.patches} == set(CASES["baxter_gripper"].pads)
    P = np.array([x.contact.position for x in found])
    N = np.array([x.contact.normal for x in found])
    links = [x.link for x in found]
    G = grasp_matrix(P, N, False, box.position)
    assert np.linalg.matrix_rank(G, tol=RANK_EPS * np.linalg.norm(G, 2)) == 6
    # The one DoF moves every corner along its normal, into the box: J is itself an
    # internal force (G J = 0) with no tangential part, so F_hc = span(J) lies strictly
    # inside every cone for any μ > 0; with G of full rank, force closure (Corollary 1).
    J = contact_jacobian(hand, result.q, P, N, links, False)[:, 0].reshape(-1, 3)
    J /= np.abs(J).max()
    assert np.abs(G @ J.ravel()).max() < SQUEEZE_EPS
    normal_part = np.einsum("ij,ij->i", J, N)
    assert np.all(normal_part > 0) or np.all(normal_part < 0)
    assert np.abs(J - normal_part[:, None] * N).max() < SQUEEZE_EPS
    contacts = [ph.Contact(x.contact.position, x.contact.normal, friction=mu, link=x.link,
                           patch=x.contact.patch) for x in found]  # fmt: skip
    fc = ph.force_closure(hand.grasp(result.q, contacts, object_origin=box.position))
    assert fc.is_force_closure
    assert fc.check()


def test_the_command_line_gives_the_derived_verdicts(hands, closed, cli, tmp_path) -> None:
    """Each grasp as a file (the hand by name, the closed q, the ball, the contacts by
    link), analysed by ``prehensile analyse --json -``: the derived ranks and verdicts."""
    jobs, expected = [], []
    for name, c in closed.items():
        P, N, links = geometry(c)
        models = ["point_with_friction"] + (["soft_finger"] if name in TWO_POINT else [])
        for model in models:
            soft = model == "soft_finger"
            d = derive(c.hand, c.result.q, P, N, links, soft, MU, c.ball.position)
            path = grasp_file(tmp_path, name, c, model, listed_contacts(c))
            jobs.append(["analyse", path, "--json", "-"])
            expected.append((path.name, d.rank_G, d.h, d.prehensile, d.force_closure))
    # Baxter's pads on the box, given by their links alone: the file finds the patches.
    result, box = baxter_on_a_box(hands["baxter_gripper"])
    data = {
        "hand": "baxter_gripper",
        "q": [float(x) for x in result.q],
        "friction": 0.02,
        "object": {"shape": "box", "size": [0.03, 0.03, 0.03],
                   "position": [float(x) for x in box.position]},
        "contacts": [{"link": link} for link in CASES["baxter_gripper"].pads],
    }  # fmt: skip
    path = tmp_path / "baxter_patches.yaml"
    path.write_text(yaml.safe_dump(data))
    jobs.append(["analyse", path, "--json", "-"])
    expected.append((path.name, 6, 1, True, True))  # Corollary 1, as derived above
    for r, (file, rank_G, h, prehensile, closure) in zip(cli.run_many(jobs), expected, strict=True):
        assert r.returncode == 0, (file, r.stderr)
        report = json.loads(r.stdout)
        verdict = report["force_closure"]
        got = (report["rank_G"], report["h"], verdict["is_prehensile"],
               verdict["is_force_closure"])  # fmt: skip
        assert got == (rank_G, h, prehensile, closure), file
    patches = report["patches"]
    assert [len(p["contacts"]) for p in patches] == [4, 4]
