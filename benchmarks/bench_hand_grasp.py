"""Cost of ``hand.grasp`` for the Allegro hand with four fingertip contacts.

Side by side in one run, interleaved so that machine load hits all of them alike:

* floor: the bare Pinocchio work, ``computeJointJacobians`` + ``getFrameJacobian`` of the
  four fingertip links;
* ``hand.contact_jacobian``: J of the four contacts (checks q, shifts to the contact points);
* ``Grasp.from_matrices``: G, K and E (Eq. 10) from a given J, no kinematics;
* ``hand.grasp``: all of it, the Grasp a planner gets;
* the other call shapes of the same general path, each its own row: ``object_origin``
  given, soft-finger and frictionless contacts, a user stiffness (anisotropic contacts and
  per-joint springs), a coupled hand (``panda_hand``, one DoF drives both fingers), a
  planar hand (``planar_three_finger``), and ``Grasp.from_matrices`` with an origin and
  with soft fingers.

Prints medians (µs) and the ratios to the floor. ``--steps`` adds the cost of each step of
``hand.grasp`` on its own (internal functions, called on the inputs ``hand.grasp`` gives
them), interleaved with the floor the same way. Then the bulk row (:func:`bulk`): the
configurations per second from q to the exact force-closure verdict of 10,000 Allegro
configurations, contacts carried with their links, against the one-at-a-time path. Run:
``python benchmarks/bench_hand_grasp.py [--repeats N] [--steps] [--no-shapes] [--bulk B]``.

Only public API outside ``--steps``: the same script times an older checkout.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import prehensile as ph


def measure(repeats: int = 20000, steps: bool = False, shapes: bool = True) -> dict[str, float]:
    """Median seconds per call of each case, by name (the floor first).

    With ``shapes``, also the other call shapes (:func:`_shapes`); with ``steps``, each
    step of ``hand.grasp`` alone (names indented by depth).
    """
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    # Contacts at the fingertip frames, normals towards the hand's centroid of the tips.
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [
        ph.Contact(p, centre - p, friction=0.5, model="point_with_friction", link=t)
        for t, p in tips.items()
    ]
    model, data = hand.model, hand.model.createData()
    q_full = hand.q_full(q)
    fids = [model.getFrameId(t, pin.FrameType.BODY) for t in hand.fingertips]
    J = hand.contact_jacobian(q, contacts)

    def floor() -> None:
        pin.computeJointJacobians(model, data, q_full)
        for f in fids:
            pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    cases: dict[str, Callable[[], object]] = {
        "pinocchio floor": floor,
        "hand.contact_jacobian": lambda: hand.contact_jacobian(q, contacts),
        "Grasp.from_matrices": lambda: ph.Grasp.from_matrices(contacts, J=J),
        "hand.grasp": lambda: hand.grasp(q, contacts),
    }
    if shapes:
        cases |= _shapes(hand, q, contacts, centre)
    if steps:
        cases |= _steps(hand, q, contacts)
    times: dict[str, list[float]] = {name: [] for name in cases}
    for fn in cases.values():  # warm up
        fn()
    clock = time.perf_counter
    for _ in range(repeats):
        for name, fn in cases.items():
            t0 = clock()
            fn()
            times[name].append(clock() - t0)

    return {name: float(np.median(ts)) for name, ts in times.items()}


def _shapes(
    hand: ph.Hand, q: np.ndarray, contacts: list[ph.Contact], centre: np.ndarray
) -> dict[str, Callable[[], object]]:
    """The other call shapes of ``hand.grasp`` and ``Grasp.from_matrices``, by row name."""

    def remodel(model: str) -> list[ph.Contact]:
        return [
            ph.Contact(c.position, c.normal, 0.5, model, c.link, torsional_friction=0.1)
            for c in contacts
        ]

    soft, frictionless = remodel("soft_finger"), remodel("frictionless")
    stiffness = ph.Stiffness(normal=2.0, tangential=1.0, torsional=0.5, joint=tuple(range(1, 17)))
    J_soft = hand.contact_jacobian(q, soft)
    J = hand.contact_jacobian(q, contacts)

    panda = ph.load_hand("panda_hand")
    qp = panda.neutral()
    tips = [panda.link_placement(qp, t)[:3, 3] for t in panda.fingertips]
    mid = np.mean(tips, axis=0)
    two = [ph.Contact(p, mid - p, friction=0.5, link=t) for t, p in zip(panda.fingertips, tips)]

    planar = ph.load_hand("planar_three_finger")
    qs = planar.neutral()
    flat = {t: planar.link_placement(qs, t)[:2, 3] for t in planar.fingertips}
    middle = np.mean(list(flat.values()), axis=0)
    three = [ph.Contact(p, middle - p, friction=0.5, link=t) for t, p in flat.items()]

    return {
        "hand.grasp object_origin": lambda: hand.grasp(q, contacts, object_origin=centre),
        "hand.grasp soft_finger": lambda: hand.grasp(q, soft),
        "hand.grasp frictionless": lambda: hand.grasp(q, frictionless),
        "hand.grasp user stiffness": lambda: hand.grasp(q, contacts, stiffness=stiffness),
        "hand.grasp panda (coupled)": lambda: panda.grasp(qp, two),
        "hand.grasp planar 3-finger": lambda: planar.grasp(qs, three),
        "from_matrices object_origin": lambda: ph.Grasp.from_matrices(
            contacts, J=J, object_origin=centre
        ),
        "from_matrices soft_finger": lambda: ph.Grasp.from_matrices(soft, J=J_soft),
    }


def _steps(
    hand: ph.Hand, q: np.ndarray, contacts: list[ph.Contact]
) -> dict[str, Callable[[], object]]:
    """The steps of ``hand.grasp`` one by one, on the arguments it passes them.

    Reading the contacts (``ContactJacobians.prepare``: points, normals and the layout),
    Pinocchio's ``computeJointJacobians``, the stiffness model, the one compiled call for J,
    G, K and E (``grasp_kernel.hand_grasp``, with and without its wrapper) and the Grasp.
    """
    from prehensile.model.internal_forces import InternalForces
    from prehensile.model.stiffness import compliance_model
    from prehensile.numerics import grasp_kernel
    from prehensile.numerics.linalg import RANK_RTOL, kernel_tolerances

    cs = tuple(contacts)
    jacobians = hand.jacobians
    layout, pn = prepared = jacobians.prepare(cs)
    z = hand.check_configuration(q)
    Jw = jacobians.joint_jacobians(hand.q_full(z))
    springs, C, _ = compliance_model(None, cs, hand.nq, layout.m)
    tol, origin = kernel_tolerances(), np.zeros(3)
    lo, hi = hand.lower - 1e-9, hand.upper + 1e-9
    m = layout.m
    out = [np.empty((m, hand.nq)), np.empty((6, m)), np.empty((m, m)), np.empty(2 * m * m)]
    grasp = hand.grasp(q, cs)
    G, J, K, internal = grasp.G, grasp.J, grasp.K, grasp.internal
    model, data = hand.model, hand.data
    return {
        " contacts (prepare)": lambda: jacobians.prepare(cs),
        " check_configuration": lambda: hand.check_configuration(q),
        " computeJointJacobians": lambda: pin.computeJointJacobians(model, data, z),
        " stiffness model": lambda: compliance_model(None, cs, hand.nq, m),
        " J, G, K, E (wrapper)": lambda: jacobians.grasp(
            prepared, Jw, origin, springs, C, tol, (z, lo, hi)
        ),
        "  compiled kernel alone": lambda: grasp_kernel.hand_grasp(
            Jw,
            pn,
            layout.codes,
            layout.mask,
            jacobians.S,
            origin,
            springs,
            C,
            tol,
            z,
            lo,
            hi,
            *out,
        ),
        " InternalForces + Grasp": lambda: ph.Grasp.from_parts(
            cs,
            G,
            J,
            K,
            InternalForces(internal.E, internal.nullspace, 6, J, RANK_RTOL),
            origin,
            hand,
            z,
        ),
    }


def bulk(count: int = 10000, check: int = 200, seed: int = 0) -> dict[str, float]:
    """Configurations per second from q to the exact force-closure verdict, Allegro hand.

    Four fingertip contacts carried with their links (``carry_contacts`` at the neutral q),
    ``count`` configurations around it (±15 % of each joint's range, inside the limits):
    ``force_closure_batch(hand.grasp_batch(Q, carried, object_origin=centre))`` against the
    one-at-a-time path ``force_closure(hand.grasp(q, carried.at(q), ...))`` on the first
    ``check`` rows, whose verdicts must be equal (``AssertionError`` otherwise).

    Returns:
        Configurations per second of each path (``bulk``, ``one at a time``), the seconds of
        the bulk path's two steps, and how many of the rows are force closure.
    """
    hand = ph.load_hand("allegro_right")
    q = hand.neutral()
    tips = {t: hand.link_placement(q, t)[:3, 3] for t in hand.fingertips}
    centre = np.mean(list(tips.values()), axis=0)
    contacts = [ph.Contact(p, centre - p, friction=0.5, link=t) for t, p in tips.items()]
    carried = ph.carry_contacts(hand, q, contacts)
    rng = np.random.default_rng(seed)
    width = hand.upper - hand.lower
    Q = np.clip(q + 0.15 * rng.uniform(-1, 1, (count, hand.nq)) * width, hand.lower, hand.upper)
    ph.force_closure_batch(hand.grasp_batch(Q[:10], carried, object_origin=centre))  # warm up
    clock = time.perf_counter
    t0 = clock()
    batch = hand.grasp_batch(Q, carried, object_origin=centre)
    t1 = clock()
    verdicts = ph.force_closure_batch(batch).is_force_closure
    t2 = clock()
    single = [
        ph.force_closure(hand.grasp(z, carried.at(z), object_origin=centre)).is_force_closure
        for z in Q[:check]
    ]
    t3 = clock()
    assert list(verdicts[:check]) == single, "bulk verdicts differ from one at a time"
    return {
        "bulk": count / (t2 - t0),
        "one at a time": check / (t3 - t2),
        "grasp_batch": t1 - t0,
        "force_closure_batch": t2 - t1,
        "force closure rows": float(np.count_nonzero(verdicts)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=20000)
    parser.add_argument("--steps", action="store_true", help="time each step of hand.grasp")
    parser.add_argument("--no-shapes", action="store_true", help="the Allegro rows only")
    parser.add_argument("--bulk", type=int, default=10000, help="configurations of the bulk row")
    parser.add_argument("--no-bulk", action="store_true", help="skip the bulk row")
    args = parser.parse_args()
    medians = measure(args.repeats, args.steps, not args.no_shapes)
    base = medians["pinocchio floor"]
    print("Allegro right hand, 4 point contacts with friction, nq = 16")
    print(f"{'':28s} {'median µs':>10s} {'x floor':>8s}")
    for name, med in medians.items():
        print(f"{name:28s} {med * 1e6:10.2f} {med / base:8.2f}")
    if not args.no_bulk:
        rates = bulk(args.bulk)
        print(
            f"\nbulk, {args.bulk} configurations, 4 carried contacts, q to exact verdict: "
            f"{rates['bulk']:,.0f} configurations/s (grasp_batch {rates['grasp_batch']:.3f} s, "
            f"force_closure_batch {rates['force_closure_batch']:.3f} s); one at a time "
            f"{rates['one at a time']:,.0f}/s; {rates['bulk'] / rates['one at a time']:.1f}x"
        )


if __name__ == "__main__":
    main()
