"""Closing every catalogue hand on a ball between its fingertips, checked against coal directly.

For each hand that :func:`prehensile.available_hands` lists (and that loads here), and a
one-DoF vice of the test data whose jaw closes against a fixed one, a ball is
placed between the fingertips by forward kinematics and the hand closed on it from the open
end of its closing travel. The result must be a :class:`~prehensile.CloseResult` whose every
DoF stopped for a stated reason, never an exception. The stop is then checked without the
closing code: the path the DoF took (each moved at its rate until it stopped) is replayed
with Pinocchio placements and coal's signed distances computed here, and, for one-DoF hands,
the first contact is found by bisection on those distances.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull as QHull

import prehensile as ph
from prehensile.errors import PrehensileError
from prehensile.hands.contact_options import DEFAULT_TOLERANCE

TOL = DEFAULT_TOLERANCE
#: coal resolves signed distances to about its GJK/EPA tolerance (1e-9 m asked for here);
#: a geometry this far inside the ball is touching it, not penetrating it.
COAL_EPS = 1e-8
#: The ball's radius is this fraction of the clearance between its centre and the hand at
#: the open configuration: apart at the start, large enough to be reached.
BALL_FRACTION = 0.8
#: Points of the replayed path (and of the bisection's bracketing grid).
PATH_SAMPLES = 300
#: A geometry moves with a DoF when a step of this size (rad or m) in it moves the
#: geometry's placement by more than MOVE_EPS.
PROBE_STEP = 1e-3
MOVE_EPS = 1e-9
#: Bisection on the distance stops when the bracket is this small (rad or m).
BISECTION_WIDTH = 1e-12


#: Hands of the test data closed beside the catalogue's: a one-DoF vice with a fixed jaw.
VICE = Path(__file__).parent / "data" / "fixed_jaw_gripper.urdf"
TEST_HANDS = {
    "fixed_jaw_gripper": {"fingertips": ["fixed_jaw", "moving_jaw"], "closing_direction": [1.0]}
}


def hands_to_close() -> list[str]:
    return [*ph.available_hands(), *TEST_HANDS]


@pytest.fixture(scope="module", params=hands_to_close())
def hand(request: pytest.FixtureRequest) -> ph.Hand:
    if request.param in TEST_HANDS:
        return ph.load_hand(VICE, **TEST_HANDS[request.param])
    try:
        return ph.load_hand(request.param)
    except PrehensileError as exc:  # example-robot-data missing: the hand is not available
        pytest.skip(f"{request.param} does not load here: {exc}")


def travel_ends(hand: ph.Hand) -> tuple[np.ndarray, np.ndarray]:
    """The open and the shut ends of the closing travel (still DoF at their neutral)."""
    d = np.asarray(hand.closing_direction, dtype=float)
    still = hand.neutral()
    q_open = np.where(d > 0, hand.lower, np.where(d < 0, hand.upper, still))
    q_shut = np.where(d > 0, hand.upper, np.where(d < 0, hand.lower, still))
    return q_open, q_shut


class CoalScene:
    """Signed distances from each collision geometry of a hand to a ball: Pinocchio + coal.

    Collision meshes are taken as their convex hulls (SciPy's Qhull), as prehensile
    documents that it takes them.
    """

    def __init__(self, hand: ph.Hand, ball: ph.Sphere) -> None:
        self.hand = hand
        self.model = hand.model
        self.data = self.model.createData()
        self.gmodel = hand.collision_model
        self.gdata = pin.GeometryData(self.gmodel)
        objects = list(self.gmodel.geometryObjects)
        self.links = [self.model.frames[g.parentFrame].name for g in objects]
        self.shapes = [self._signed(g.geometry) for g in objects]
        self.ball = coal.Sphere(float(ball.radius))
        self.ball_pose = coal.Transform3s(np.eye(3), np.asarray(ball.position, dtype=float))
        self.request = coal.DistanceRequest()
        self.request.enable_signed_distance = True
        self.request.gjk_tolerance = 1e-9
        self.request.epa_tolerance = 1e-9

    @staticmethod
    def _signed(geometry: coal.CollisionGeometry) -> coal.CollisionGeometry:
        if not isinstance(geometry, coal.BVHModelBase):
            return geometry
        points = np.array([geometry.vertex(i) for i in range(geometry.num_vertices)])
        hull = QHull(points)
        # Only the hull's corners: coal walks a convex's vertex graph for its support points.
        corners = points[hull.vertices]
        index = {int(v): k for k, v in enumerate(hull.vertices)}
        vertices = coal.StdVec_Vec3s()
        for p in corners:
            vertices.append(p)
        triangles = coal.StdVec_Triangle()
        centre = corners.mean(axis=0)
        for a, b, c in hull.simplices:
            n = np.cross(points[b] - points[a], points[c] - points[a])
            if n @ (points[a] - centre) < 0:
                b, c = c, b  # outward
            triangles.append(coal.Triangle(index[int(a)], index[int(b)], index[int(c)]))
        return coal.Convex(vertices, triangles)

    def placements(self, z: np.ndarray) -> list[np.ndarray]:
        pin.forwardKinematics(self.model, self.data, self.hand.q_full(z))
        pin.updateGeometryPlacements(self.model, self.data, self.gmodel, self.gdata)
        return [np.array(self.gdata.oMg[i].homogeneous) for i in range(len(self.shapes))]

    def distances(self, z: np.ndarray) -> np.ndarray:
        self.placements(z)
        out = np.empty(len(self.shapes))
        for i, shape in enumerate(self.shapes):
            M = self.gdata.oMg[i]
            pose = coal.Transform3s(M.rotation, M.translation)
            res = coal.DistanceResult()
            out[i] = coal.distance(self.ball, self.ball_pose, shape, pose, self.request, res)
        return out

    def movers(self, z: np.ndarray) -> np.ndarray:
        """moved[i, k]: whether DoF k moves geometry i (a finite step, not the coupling)."""
        base = self.placements(z)
        moved = np.zeros((len(self.shapes), self.hand.nq), dtype=bool)
        for k in range(self.hand.nq):
            step = np.zeros(self.hand.nq)
            step[k] = PROBE_STEP
            for i, M in enumerate(self.placements(z + step)):
                moved[i, k] = np.abs(M - base[i]).max() > MOVE_EPS
        return moved


def ball_between_fingertips(hand: ph.Hand) -> ph.Sphere:
    """A ball centred among the fingertips' collision geometry half-way through the travel.

    Its radius is a fraction of the clearance between that centre and the hand at the open
    end, so that the two start apart.
    """
    q_open, q_shut = travel_ends(hand)
    probe = CoalScene(hand, ph.Sphere(1e-9))
    mid = 0.5 * (q_open + q_shut)
    placements = probe.placements(mid)
    centres = []
    for tip in hand.fingertips:
        own = [M[:3, 3] for M, link in zip(placements, probe.links, strict=True) if link == tip]
        centres.append(np.mean(own, axis=0) if own else hand.link_placement(mid, tip)[:3, 3])
    centre = np.mean(centres, axis=0)
    clearance = CoalScene(hand, ph.Sphere(1e-9, position=centre)).distances(q_open).min()
    assert clearance > 0, f"the fingertips' centre lies inside the hand at {q_open}"
    return ph.Sphere(BALL_FRACTION * clearance, position=centre, name="ball")


def replay(result: ph.CloseResult, t: float) -> np.ndarray:
    """The configuration at time t of the closing: each DoF moved at its rate until its stop."""
    v = np.asarray(result.direction)
    z0, z1 = np.asarray(result.q_open), np.asarray(result.q)
    with np.errstate(divide="ignore", invalid="ignore"):
        stop = np.where(v != 0, (z1 - z0) / v, 0.0)
    return z0 + v * np.minimum(t, stop)


def first_crossing(f, s_max: float, level: float) -> float:
    """The first s in [0, s_max] where f(s) <= level: grid bracket, then bisection."""
    grid = np.linspace(0.0, s_max, PATH_SAMPLES)
    values = [f(s) for s in grid]
    below = [k for k, value in enumerate(values) if value <= level]
    if not below:
        return np.inf
    k = below[0]
    if k == 0:
        return 0.0
    lo, hi = grid[k - 1], grid[k]
    while hi - lo > BISECTION_WIDTH:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if f(mid) <= level else (mid, hi)
    return hi


def test_every_catalogue_hand_closes_on_a_ball_between_its_fingertips(hand: ph.Hand) -> None:
    ball = ball_between_fingertips(hand)
    q_open, _ = travel_ends(hand)
    result = hand.close(q_open, ball)  # a CloseResult, never an exception
    assert isinstance(result, ph.CloseResult)
    assert set(result.stopped_by) == set(hand.joint_names)
    assert set(result.stopped_by.values()) <= {"contact", "limit", "not moved"}
    # A clear result: contacts, or a stated reason for every finger that has none.
    summary = result.summary()
    for tip in result.untouched:
        assert f"{tip}: does not touch (stopped by:" in summary
    if not result.contacts:
        assert "contact" not in result.stopped_by.values()

    scene = CoalScene(hand, ball)
    moved = scene.movers(result.q)
    final = scene.distances(result.q)
    # Nothing penetrates the ball at the stop, and the contacts are the geometries within
    # the tolerance: one per link, the nearest.
    assert final.min() >= -COAL_EPS
    near = {link for link, d in zip(scene.links, final, strict=True) if d <= TOL}
    assert set(result.contacts.links) == near
    for d in result.contacts:
        assert d.distance == pytest.approx(
            min(x for link, x in zip(scene.links, final, strict=True) if link == d.link),
            abs=COAL_EPS,
        )
    v = np.asarray(result.direction)
    for k, name in enumerate(hand.joint_names):
        why = result.stopped_by[name]
        if why == "contact":  # a geometry it moves touches the ball
            assert (final[moved[:, k]] <= TOL).any(), name
        elif why == "limit":
            bound = hand.upper[k] if v[k] > 0 else hand.lower[k]
            assert result.q[k] == pytest.approx(bound, abs=1e-12), name
        else:
            assert v[k] == 0 and result.q[k] == q_open[k], name

    # The path to the stop never went through the ball.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_end = float(np.nanmax(np.where(v != 0, (result.q - q_open) / v, 0.0)))
    for t in np.linspace(0.0, t_end, PATH_SAMPLES):
        assert scene.distances(replay(result, t)).min() >= -COAL_EPS, t


def test_one_dof_stop_is_the_first_contact_by_bisection(hand: ph.Hand) -> None:
    """One DoF: the stop lies between the first s with a gap of TOL and the first with 0."""
    if hand.nq != 1:
        pytest.skip("one-DoF hands only")
    ball = ball_between_fingertips(hand)
    q_open, q_shut = travel_ends(hand)
    result = hand.close(q_open, ball)
    scene = CoalScene(hand, ball)
    v = float(np.sign(hand.closing_direction[0]))
    moving = scene.movers(q_open)[:, 0]

    def gap(s: float) -> float:
        return float(scene.distances(q_open + v * s)[moving].min())

    travel = abs(float(q_shut[0] - q_open[0]))
    s_tol, s_zero = first_crossing(gap, travel, TOL), first_crossing(gap, travel, 0.0)
    s = abs(float(result.q[0] - q_open[0]))
    if np.isinf(s_tol):  # never within reach: a stop at the limit
        assert result.stopped_by == {hand.joint_names[0]: "limit"} and s == travel
    else:
        assert result.stopped_by == {hand.joint_names[0]: "contact"}
        assert s_tol - BISECTION_WIDTH <= s <= min(s_zero, travel) + BISECTION_WIDTH
