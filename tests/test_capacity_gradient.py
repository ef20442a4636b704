"""The capacity's gradient against central differences of independent re-evaluations.

Every finite difference rebuilds the grasp through the public API with the moved
parameter (``Grasp.from_matrices`` with the moved contacts and the grasp's own J and K, as
the object-centric gradient holds them; or the moved effort limits, friction, load) and
calls ``ph.load_capacity`` with its bounds closed to 1e-11, so the capacity is accurate
to ~1e-11 relative. A directional derivative g·δ along a random δ must then match
(s(θ + hδ) − s(θ − hδ)) / 2h to 1e-6 of ‖g‖‖δ‖.

Closed forms (derived in tests/test_grip_capacity.py's docstring): the parallel jaw
holding a load f = m g (cos a, −sin a, 0) has s* = (τmax − 2 f_min) / (m g (|cos a| +
|sin a|/μ)), set by the pad whose normal force the load lowers (the left pad for cos a > 0):

    ds*/dτmax = 1 / (m g (|cos a| + |sin a|/μ)),
    ds*/dμ_left = s* (|sin a|/μ²) / (|cos a| + |sin a|/μ),   ds*/dμ_right = 0,

so the force capacity F* = m g s* has dF*/dτmax → μ as a → 90° (F* = 2μ(τmax/2 − f_min)
there). At a = 90° exactly both pads' cones bind together (a tie: F* is the smaller of
the two pads' μ_i (τmax − 2 f_min)), and the gradient is reported as not differentiable.
"""

from __future__ import annotations

import numpy as np
import pytest
from problems import example6, random_contacts

import prehensile as ph
from prehensile import capacity_gradient

F_MIN = ph.GripSettings().min_normal_force
#: The re-evaluations close the capacity's bounds to this: a re-evaluation is used only when
#: its certified bounds s_lo ≤ s* ≤ s_hi agree to REFERENCE_RTOL (else the case is skipped,
#: and counted: the solver cannot always close them that far).
TIGHT = ph.GripSettings(capacity_rtol=1e-10)
REFERENCE_RTOL = 5e-10
#: Central differences' step (relative to the parameter's scale; the reference's 1e-10 over
#: it is its noise) and the agreement asked.
STEP = 1e-3
#: Two difference quotients (h, 2h) that differ by more than this straddle a kink.
KINK_RTOL = 1e-5
RTOL = 1e-6
#: A gradient below this fraction of s* (per unit of θ) is compared absolutely, at that size.
ZERO_FLOOR = 1e-3
#: The closed forms hold to rounding (the gradient's optimum is made exact).
CLOSED_RTOL = 1e-9
MU, MASS, GRAVITY, TAU_MAX = 0.5, 0.3, 9.81, 50.0


def capacity(grasp: ph.Grasp, load, limits) -> float:
    """s* re-evaluated, NaN unless its certified bounds agree to REFERENCE_RTOL."""
    r = ph.load_capacity(grasp, load, limits, settings=TIGHT)
    lo, hi = float(r.capacities[0]), float(r.upper_bounds[0])
    certified = r.status in ("bounded", "undecided") and abs(hi - lo) <= REFERENCE_RTOL * hi
    return lo if certified else np.nan


def moved(grasp: ph.Grasp, dr=None, dn=None, dmu=None) -> ph.Grasp:
    """The grasp rebuilt with moved contacts, its J and K held (the public API only)."""
    contacts = []
    for i, c in enumerate(grasp.contacts):
        contacts.append(
            ph.Contact(
                c.position + (0 if dr is None else dr[i]),
                c.normal + (0 if dn is None else dn[i]),
                friction=c.friction + (0 if dmu is None else dmu[i]),
                model=c.model,
                torsional_friction=c.torsional_friction,
            )
        )
    return ph.Grasp.from_matrices(contacts, J=grasp.J, K=grasp.K, object_origin=grasp.object_origin)


def tangent(grasp: ph.Grasp, rng) -> np.ndarray:
    n = np.array([c.normal for c in grasp.contacts])
    d = rng.normal(size=n.shape)
    return d - np.sum(d * n, axis=1)[:, None] * n


GROUPS = ("effort_limits", "wrench", "positions", "normals", "friction")


def unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def central(f, h: float) -> float:
    """Central differences at h and 2h, Richardson-extrapolated (error O(h⁴)).

    NaN when the two disagree by more than KINK_RTOL of their size: the stencil crosses a
    change of active set (a kink within 2h), where no difference quotient is the derivative.
    """
    d1 = (f(h) - f(-h)) / (2 * h)
    d2 = (f(2 * h) - f(-2 * h)) / (4 * h)
    if not abs(d1 - d2) <= KINK_RTOL * max(abs(d1), abs(d2), 1e-300):
        return np.nan
    return (4 * d1 - d2) / 3


def assert_directional(g: np.ndarray, delta: np.ndarray, fd: float, what: str, s: float) -> float:
    """|g·δ − fd| / (‖g‖‖δ‖), or / (ZERO_FLOOR s*‖δ‖) when ‖g‖ is below that (θ binds nothing)."""
    if np.isnan(fd):
        return np.nan  # a re-evaluation was not certified to REFERENCE_RTOL
    size = float(np.linalg.norm(delta))
    scale = max(float(np.linalg.norm(g)), ZERO_FLOOR * s) * size
    err = abs(float(np.sum(g * delta)) - fd) / max(scale, 1e-300)
    assert err <= RTOL, f"{what}: gradient {np.sum(g * delta):.12g}, differences {fd:.12g}"
    return err


def check_against_differences(grasp, load, limits, rng, length: float = 1.0) -> dict:
    """Each parameter group's directional derivative vs central differences: its error.

    NaN for a group whose re-evaluations could not be certified to REFERENCE_RTOL (or
    straddle a kink).
    """
    grad = capacity_gradient(grasp, load, limits)
    assert grad.differentiable, grad.reason
    h = STEP * length
    errors = {}
    if limits is not None:
        dt = unit(rng.normal(size=len(limits)) * np.isfinite(limits))
        fd = central(lambda e: capacity(grasp, load, limits + e * dt), STEP)
        errors["effort_limits"] = assert_directional(
            grad.effort_limits, dt, fd, "effort limits", grad.capacity
        )
    w = np.asarray(load, dtype=float)
    dw = unit(rng.normal(size=w.size))
    fd = central(lambda e: capacity(grasp, w + e * dw, limits), STEP * float(np.linalg.norm(w)))
    errors["wrench"] = assert_directional(grad.wrench, dw, fd, "wrench", grad.capacity)
    dr = unit(rng.normal(size=grad.positions.shape))
    fd = central(lambda e: capacity(moved(grasp, dr=e * dr), load, limits), h)
    errors["positions"] = assert_directional(grad.positions, dr, fd, "positions", grad.capacity)
    dn = unit(tangent(grasp, rng))
    fd = central(lambda e: capacity(moved(grasp, dn=e * dn), load, limits), STEP)
    errors["normals"] = assert_directional(grad.normals, dn, fd, "normals", grad.capacity)
    mu = np.array([c.friction for c in grasp.contacts])
    dmu = unit(rng.normal(size=mu.size) * mu)
    fd = central(lambda e: capacity(moved(grasp, dmu=e * dmu), load, limits), STEP)
    errors["friction"] = assert_directional(grad.friction, dmu, fd, "friction", grad.capacity)
    return errors


# ------------------------------------------------------------------ random grasps


def handless(rng) -> ph.Grasp:
    """3–5 contacts on the unit sphere, normals near inward, point or soft, random J."""
    n = int(rng.integers(3, 6))
    contacts = []
    for _ in range(n):
        pos = rng.normal(size=3)
        pos /= np.linalg.norm(pos)
        model = "soft_finger" if rng.random() < 0.35 else "point_with_friction"
        contacts.append(
            ph.Contact(pos, -pos + 0.2 * rng.normal(size=3), friction=float(rng.uniform(0.4, 1.0)),
                       model=model, torsional_friction=float(rng.uniform(0.05, 0.2)))
        )  # fmt: skip
    m = sum(c.n_components for c in contacts)
    dof = int(rng.integers(max(1, m - 6), m + 1)) if rng.random() < 0.6 else int(rng.integers(1, 4))
    return ph.Grasp.from_matrices(contacts, J=rng.normal(size=(m, dof)))


def planar(rng) -> ph.Grasp:
    """4–6 planar contacts, point or frictionless, a random J."""
    n = int(rng.integers(4, 7))
    points, normals = random_contacts(rng, n, planar=True, spread=0.2)
    contacts = [
        ph.Contact(p, q, friction=float(rng.uniform(0.3, 0.9)),
                   model="frictionless" if rng.random() < 0.4 else "point_with_friction")
        for p, q in zip(points, normals, strict=True)
    ]  # fmt: skip
    m = sum(c.n_components for c in contacts)
    return ph.Grasp.from_matrices(contacts, J=rng.normal(size=(m, int(rng.integers(1, m + 1)))))


def smooth_cases(make, rng, want: int, tries: int, limits_of, load_of):
    """Up to ``want`` (grasp, load, limits) whose capacity is differentiable."""
    out = []
    for _ in range(tries):
        g = make(rng)
        load, limits = load_of(g, rng), limits_of(g, rng)
        grad = capacity_gradient(g, load, limits)
        if grad.differentiable:
            out.append((g, load, limits))
        if len(out) == want:
            break
    return out


def random_limits(g, rng):
    q = g.J.shape[1]
    limits = rng.uniform(2.0, 10.0, size=q)
    limits[rng.random(q) < 0.15] = np.inf
    return limits


def random_wrench(g, rng):
    return rng.normal(size=g.d) * rng.uniform(0.2, 2.0)


@pytest.fixture(scope="module")
def allegro():
    hand = ph.load_hand("allegro_right")
    return hand


def allegro_grasp(hand, rng) -> ph.Grasp:
    q = hand.neutral() + rng.uniform(-0.05, 0.05, size=hand.neutral().size)
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [
        ph.Contact(p, centre - p + 0.003 * rng.normal(size=3),
                   friction=float(rng.uniform(0.4, 0.9)), link=t)
        for t, p in tips.items()
    ]  # fmt: skip
    return hand.grasp(q, contacts)


def star(rng) -> ph.Grasp:
    points, normals, J, _ = example6(float(rng.uniform(20.0, 100.0)))
    contacts = [
        ph.Contact(c, n, friction=float(rng.uniform(0.6, 1.2))) for c, n in zip(points, normals)
    ]
    return ph.Grasp.from_matrices(contacts, J=J)


def jaw_soft(hand, rng) -> ph.Grasp:
    width = float(rng.uniform(0.02, 0.05))
    contacts = [
        ph.Contact([-width, 0, 0], [1, 0, 0], friction=float(rng.uniform(0.3, 0.9)),
                   model="soft_finger", torsional_friction=float(rng.uniform(0.005, 0.02)),
                   link="left_jaw"),
        ph.Contact([width, 0, 0], [-1, 0, 0], friction=float(rng.uniform(0.3, 0.9)),
                   model="soft_finger", torsional_friction=float(rng.uniform(0.005, 0.02)),
                   link="right_jaw"),
    ]  # fmt: skip
    return hand.grasp([0.06], contacts)


def star_load(g, rng):
    return np.r_[rng.normal(size=2), 0.0, 0.0, 0.0, 0.02 * rng.normal()]


def jaw_load(g, rng):
    return np.r_[rng.normal(size=3), 0.01 * rng.normal(size=3)]


def urdf_limits(g, rng):
    return np.asarray(g.hand.effort_limits, dtype=float)


def test_gradients_match_central_differences_on_random_grasps(allegro):
    rng = np.random.default_rng(20)
    jaw_hand = ph.load_hand("parallel_jaw")
    families = [  # (builder, wanted, tries, limits, load, length scale of the contacts)
        (handless, 90, 500, random_limits, random_wrench, 1.0),
        (planar, 40, 300, random_limits, random_wrench, 1.0),
        (star, 35, 80, lambda g, r: r.uniform(5, 15, 1), star_load, 0.3),
        (
            lambda r: jaw_soft(jaw_hand, r),
            35,
            80,
            lambda g, r: r.uniform(20, 60, 1),
            jaw_load,
            0.03,
        ),
        (lambda r: allegro_grasp(allegro, r), 35, 80, urdf_limits, random_wrench, 0.05),
    ]
    cases = []
    for make, want, tries, limits, load, length in families:
        cases += [(c, length) for c in smooth_cases(make, rng, want, tries, limits, load)]
    results = [check_against_differences(*c, rng, length=L) for c, L in cases]
    # each check asserted its own agreement to RTOL; here, how many were possible
    verified = [sum(1 for r in results if not np.isnan(r.get(k, np.nan))) for k in GROUPS]
    grasps = sum(1 for r in results if any(not np.isnan(e) for e in r.values()))
    worst = max((e for r in results for e in r.values() if not np.isnan(e)), default=0.0)
    print(f"verified {grasps}/{len(cases)} grasps", dict(zip(GROUPS, verified, strict=True)), worst)
    assert grasps >= 200, (grasps, len(cases))
    assert min(verified) >= 60, dict(zip(GROUPS, verified, strict=True))
    assert worst <= RTOL


# ------------------------------------------------------------------ closed forms


@pytest.fixture(scope="module")
def jaw() -> ph.Grasp:
    hand = ph.load_hand("parallel_jaw")
    contacts = [
        ph.Contact([-0.04, 0, 0], [1, 0, 0], friction=MU, link="left_jaw"),
        ph.Contact([0.04, 0, 0], [-1, 0, 0], friction=MU, link="right_jaw"),
    ]
    return hand.grasp([0.06], contacts)


def jaw_gravity(a_deg: float) -> np.ndarray:
    a = np.radians(a_deg)
    return GRAVITY * np.array([np.cos(a), -np.sin(a), 0.0])


@pytest.mark.parametrize("a_deg", [89.0, 91.0, 60.0, 30.0, 150.0, 120.0])
def test_parallel_jaw_gradient_in_closed_form(jaw, a_deg):
    a = np.radians(a_deg)
    c, s_ = abs(np.cos(a)), abs(np.sin(a))
    load = ph.Load(mass=MASS, gravity=jaw_gravity(a_deg))
    grad = capacity_gradient(jaw, load, [TAU_MAX])
    # two point contacts on one line: rank G = 5, so no contact or load gradient
    assert not grad.differentiable and grad.reason == "rank_G"
    assert grad.positions is None and grad.normals is None and grad.wrench is None
    s_star = (TAU_MAX - 2 * F_MIN) / (MASS * GRAVITY * (c + s_ / MU))
    assert grad.capacity == pytest.approx(s_star, rel=CLOSED_RTOL)
    assert grad.effort_limits[0] == pytest.approx(
        1 / (MASS * GRAVITY * (c + s_ / MU)), rel=CLOSED_RTOL
    )
    binding = 0 if np.cos(a) > 0 else 1  # the pad whose normal force the load lowers
    d_mu = s_star * (s_ / MU**2) / (c + s_ / MU)
    assert grad.friction[binding] == pytest.approx(d_mu, rel=CLOSED_RTOL, abs=1e-12)
    assert grad.friction[1 - binding] == pytest.approx(0.0, abs=1e-12)
    # the force capacity F* = m g s*: dF*/dτmax = 1/(|cos a| + |sin a|/μ) → μ at a = 90°
    force = MASS * GRAVITY * grad.effort_limits[0]
    assert force == pytest.approx(1 / (c + s_ / MU), rel=CLOSED_RTOL)
    if abs(a_deg - 90) <= 1:
        assert force == pytest.approx(MU, rel=0.01)


def test_parallel_jaw_along_the_pads_is_a_tie_of_both_cones(jaw):
    # a = 90°: F* = 2μ(τmax/2 − f_min) with both pads at their friction limit at once; with
    # different μ_i it is min_i μ_i (τmax − 2 f_min): a kink, no derivative in μ_i
    grad = capacity_gradient(jaw, ph.Load(mass=MASS, gravity=jaw_gravity(90.0)), [TAU_MAX])
    assert not grad.differentiable and grad.reason == "dual_not_unique"
    assert grad.effort_limits is None and grad.friction is None
    force = grad.capacity * MASS * GRAVITY
    assert force == pytest.approx(2 * MU * (TAU_MAX / 2 - F_MIN), rel=2e-6)
    left = ph.Grasp.from_matrices(
        [ph.Contact(c.position, c.normal, friction=c.friction * (1.01 if i == 0 else 1.0))
         for i, c in enumerate(jaw.contacts)], J=jaw.J, K=jaw.K
    )  # fmt: skip
    right = ph.Grasp.from_matrices(
        [ph.Contact(c.position, c.normal, friction=c.friction * (1.01 if i == 1 else 1.0))
         for i, c in enumerate(jaw.contacts)], J=jaw.J, K=jaw.K
    )  # fmt: skip
    load = ph.Load(mass=MASS, gravity=jaw_gravity(90.0))
    base = ph.load_capacity(jaw, load, [TAU_MAX]).capacity
    # raising one pad's μ alone does not raise F*: the other pad binds (a one-sided kink)
    for g in (left, right):
        assert ph.load_capacity(g, load, [TAU_MAX]).capacity == pytest.approx(base, rel=2e-6)


def test_parallel_jaw_pushed_along_its_pads_normal_is_a_vertex(jaw):
    # a = 0°: the left pad ends at exactly f_min and no friction force, the apex of its cone
    # (three active rows) with the torque row: four multipliers for two unknowns
    grad = capacity_gradient(jaw, ph.Load(mass=MASS, gravity=jaw_gravity(0.0)), [TAU_MAX])
    assert not grad.differentiable and grad.reason == "dual_not_unique"
    expected = (TAU_MAX - 2 * F_MIN) / (MASS * GRAVITY)
    assert grad.capacity == pytest.approx(expected, rel=2e-6)


def test_mirror_gravity_directions_tie_for_the_worst():
    jaw_hand = ph.load_hand("parallel_jaw")
    g = jaw_soft(jaw_hand, np.random.default_rng(4))
    # soft pads at ±x, the jaw symmetric under y → −y: directions (0, ±1, −1) tie
    gravity = GRAVITY * np.array([[0.3, 1.0, -1.0], [0.3, -1.0, -1.0]]) / np.sqrt(2.09)
    grad = capacity_gradient(g, ph.Load(mass=MASS, gravity=gravity), [40.0])
    assert [d.differentiable for d in grad.directions] == [True, True]
    assert grad.directions[0].capacity == pytest.approx(grad.directions[1].capacity, rel=1e-9)
    assert not grad.differentiable and grad.reason == "tied_directions"
    assert grad.positions is None and len(grad.directions) == 2


def test_center_of_mass_gradient_is_the_wrench_gradient_through_the_moment(rng):
    jaw_hand = ph.load_hand("parallel_jaw")
    g = jaw_soft(jaw_hand, rng)
    com = np.array([0.0, 0.004, -0.002])
    gravity = np.array([0.2, -0.3, -9.7])
    grad = capacity_gradient(g, ph.Load(mass=MASS, center_of_mass=com, gravity=gravity), [40.0])
    assert grad.differentiable, grad.reason
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0

        def f(t, e=e):
            load = ph.Load(mass=MASS, center_of_mass=com + t * e, gravity=gravity)
            return capacity(g, load, [40.0])

        fd = central(f, 1e-5)
        assert abs(grad.center_of_mass[k] - fd) <= RTOL * np.linalg.norm(grad.center_of_mass)


def test_non_differentiable_statuses_give_no_number():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    g = ph.Grasp.from_matrices([ph.Contact(p, -p, friction=0.8) for p in v])
    unbounded = capacity_gradient(g, np.r_[1.0, 0, 0, 0, 0, 0])
    assert not unbounded.differentiable and unbounded.reason == "unbounded"
    assert unbounded.effort_limits is None and unbounded.positions is None
    jaw_hand = ph.load_hand("parallel_jaw")
    weak = jaw_soft(jaw_hand, np.random.default_rng(1))
    zero = capacity_gradient(weak, ph.Load(mass=MASS), [0.5 * F_MIN])
    assert zero.reason == "zero_capacity" and zero.friction is None
    assert zero.to_dict()["reason"] == "zero_capacity"
    with pytest.raises(ph.InvalidInputError, match="grasp"):
        capacity_gradient("not a grasp", np.zeros(6))
    with pytest.raises(ph.InvalidInputError, match="effort_limits"):
        capacity_gradient(weak, ph.Load(mass=MASS), [-1.0])
