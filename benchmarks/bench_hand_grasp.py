"""Cost of ``hand.grasp`` for the Allegro hand with four fingertip contacts.

Side by side in one run, interleaved so that machine load hits all of them alike:

* floor: the bare Pinocchio work, ``computeJointJacobians`` + ``getFrameJacobian`` of the
  four fingertip links;
* ``hand.contact_jacobian``: J of the four contacts (checks q, shifts to the contact points);
* ``Grasp.from_matrices``: G, K and E (Eq. 10) from a given J, no kinematics;
* ``hand.grasp``: all of it, the Grasp a planner gets.

Prints medians (µs) and the ratios to the floor. ``--steps`` adds the cost of each step of
``hand.grasp`` on its own (private functions, called on the inputs ``hand.grasp`` gives them),
interleaved with the floor the same way. Run:
``python benchmarks/bench_hand_grasp.py [--repeats N] [--steps]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import prehensile as ph


def measure(repeats: int = 20000, steps: bool = False) -> dict[str, float]:
    """Median seconds per call of each case, by name (the floor first).

    With ``steps``, also each step of ``hand.grasp`` alone (names indented by depth).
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


def _steps(
    hand: ph.Hand, q: np.ndarray, contacts: list[ph.Contact]
) -> dict[str, Callable[[], object]]:
    """The steps of ``hand.grasp`` one by one, on the arguments it passes them.

    Through public entry points: the hand's J (with its checks), the model's
    ``Grasp.from_checked`` on that J and G, the compiled Eq. (10) kernel alone, N(G), and the
    Grasp constructor.
    """
    from prehensile.model.stiffness import DEFAULT_STIFFNESS
    from prehensile.numerics import internal_kernel, linalg

    cs = tuple(contacts)
    rtol = linalg.RANK_RTOL
    J = hand.contact_jacobian(q, cs)
    G = ph.grasp_matrix(cs)
    origin = np.zeros(3)
    m = J.shape[0]
    C, K_out, N = np.empty((m, m)), np.empty((m, m)), np.empty((m, m - 6))
    iso = DEFAULT_STIFFNESS.isotropic_coefficients()
    assert iso is not None
    grasp = hand.grasp(q, cs)
    K, internal = grasp.K, grasp.internal
    model, data = hand.model, hand.data
    z = hand.q_full(q)
    screen, tiny = linalg.FULL_RANK_SCREEN, linalg.TINY
    return {
        " J (contact_jacobian)": lambda: hand.contact_jacobian(q, cs),
        "  check_configuration": lambda: hand.check_configuration(q),
        "  computeJointJacobians": lambda: pin.computeJointJacobians(model, data, z),
        " K, E (Grasp.from_checked)": lambda: ph.Grasp.from_checked(cs, G, J, None, origin, rtol),
        "  compiled kernel alone": lambda: internal_kernel.run_isotropic(
            G, J, *iso, rtol, screen, tiny, C, K_out, N
        ),
        "  N(G) (linalg.nullspace)": lambda: linalg.nullspace(G, rtol),
        " Grasp(...)": lambda: ph.Grasp(cs, G, J, K, internal, origin, hand, z),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=20000)
    parser.add_argument("--steps", action="store_true", help="time each step of hand.grasp")
    args = parser.parse_args()
    medians = measure(args.repeats, args.steps)
    base = medians["pinocchio floor"]
    print("Allegro right hand, 4 point contacts with friction, nq = 16")
    print(f"{'':28s} {'median µs':>10s} {'x floor':>8s}")
    for name, med in medians.items():
        print(f"{name:28s} {med * 1e6:10.2f} {med / base:8.2f}")


if __name__ == "__main__":
    main()
