"""Cost of ``hand.grasp`` for the Allegro hand with four fingertip contacts.

Side by side in one run, interleaved so that machine load hits all of them alike:

* floor: the bare Pinocchio work, ``computeJointJacobians`` + ``getFrameJacobian`` of the
  four fingertip links;
* ``hand.contact_jacobian``: J of the four contacts (checks q, shifts to the contact points);
* ``Grasp.from_matrices``: G, K and E (Eq. 10) from a given J, no kinematics;
* ``hand.grasp``: all of it, the Grasp a planner gets.

Prints medians (µs) and the ratios to the floor. Run:
``python benchmarks/bench_hand_grasp.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import prehensile as ph


def measure(repeats: int = 20000) -> dict[str, float]:
    """Median seconds per call of each case, by name (the floor first)."""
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=20000)
    args = parser.parse_args()
    medians = measure(args.repeats)
    base = medians["pinocchio floor"]
    print("Allegro right hand, 4 point contacts with friction, nq = 16")
    print(f"{'':24s} {'median µs':>10s} {'x floor':>8s}")
    for name, med in medians.items():
        print(f"{name:24s} {med * 1e6:10.1f} {med / base:8.1f}")


if __name__ == "__main__":
    main()
