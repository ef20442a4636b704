"""Example 6 of Bicchi (1995), end to end: Fig. 9 through the star gripper's URDF.

Problem. A one-DoF star gripper (three prismatic fingers at 120°, coupled by URDF mimics)
grasps a triangular prism of unit side. The gripper is turned by θ relative to the prism,
θ = 0…120° in 1° steps, and closed until its fingers touch the faces: contacts at
a(θ) = 1/(2√3 sin(30° + θ)) from the centre, normals into the faces, 45° friction cones
(μ = 1, α = √2/2). For which θ is the grasp force closure, and which θ is best?

Strategy. Load the bundled ``star_gripper`` URDF into Pinocchio (J is 9 x 1 w.r.t. the one
actuated DoF), place the contacts on the finger axes where they meet the faces (the paper's
point fingers), and evaluate the Section 4 index 1/V̄ with f_min = 0.1, f_max = 100,
κ = 1e-5, each θ warm-started from the previous optimum as the paper does. The gripper stays
put and the prism turns by −θ, which is the same grasp seen from the gripper.

Cross checks (the script exits non-zero if one fails):
- force closure exactly for 15° < θ < 105° (paper text), by Algorithm 2;
- the optimum at θ = 60° (fingers mid-face), and the curve symmetric about 60°;
- the URDF sweep equals the sweep built from the paper's printed c_i, n_i, J(θ) alone, to
  1e-9 (1e-8 at the two marginal configurations θ = 15° and 105°);
- closing the URDF's fingers onto the prism with coal (``Hand.close``) at θ = 60°, where the
  flat fingertips meet the faces squarely, stops at the travel 0.8 − a(60°). (At other θ a
  flat fingertip's corner touches first; the paper's fingers are points, hence the contacts
  on the finger axes above.)

Run: ``python examples/star_gripper_sweep.py [--csv out.csv] [--plot out.png]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import prehensile as ph

MU = 1.0
F_MIN, F_MAX, KAPPA = 0.1, 100.0, 1e-5
THETAS = np.arange(0, 121)
MARGINAL_THETAS = (15, 105)  # every cone marginal: the boundaries of the force-closure range
CLOSE_TOL = 1e-7  # closing stops within this distance (m) of the faces
OPEN_RADIUS = 0.8  # the URDF's fingertips start 0.8 m from the centre; q is the travel
FINGER_ANGLES = np.radians([90.0, 210.0, 330.0])  # finger i's direction in the gripper frame
FACE_NORMALS = np.array([[np.sqrt(3) / 2, -0.5, 0], [0, 1, 0], [-np.sqrt(3) / 2, -0.5, 0]])


def contact_distance(theta_deg: float) -> float:
    """Paper: a(θ) = 1/(2√3 sin(30° + θ))."""
    return float(1 / (2 * np.sqrt(3) * np.sin(np.radians(30 + theta_deg))))


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def urdf_grasp(hand: ph.Hand, theta_deg: float) -> ph.Grasp:
    """The grasp at θ through the URDF: gripper fixed, prism turned by −θ."""
    a = contact_distance(theta_deg)
    R = rot_z(-np.radians(theta_deg))
    contacts = [
        ph.Contact(
            link=f"finger_{i + 1}_tip",
            position=a * np.array([np.cos(phi), np.sin(phi), 0.0]),
            normal=R @ FACE_NORMALS[i],
            friction=MU,
        )
        for i, phi in enumerate(FINGER_ANGLES)
    ]
    return hand.grasp([OPEN_RADIUS - a], contacts)


def prism(theta_deg: float, half_length: float = 0.04) -> ph.ConvexHull:
    """The unit-side prism turned by −θ; its vertices lie along the face normals, 1/√3 out."""
    R = rot_z(-np.radians(theta_deg))
    ring = FACE_NORMALS / np.sqrt(3)
    return ph.ConvexHull([R @ v + [0.0, 0.0, z] for z in (-half_length, half_length) for v in ring])


def paper_grasp(theta_deg: float) -> ph.Grasp:
    """The grasp at θ from the paper's printed c_i, n_i and J(θ) alone (no URDF)."""
    th, d30 = np.radians(theta_deg), np.radians(30)
    a = contact_distance(theta_deg)
    c = [
        [-a * np.sin(th), a * np.cos(th), 0],
        [-a * np.cos(d30 + th), -a * np.sin(d30 + th), 0],
        [a * np.cos(d30 - th), -a * np.sin(d30 - th), 0],
    ]
    J = np.array(
        [np.sin(th), -np.cos(th), 0, np.cos(d30 + th), np.sin(d30 + th), 0,
         -np.cos(d30 - th), np.sin(d30 - th), 0]
    )[:, None]  # fmt: skip
    contacts = [ph.Contact(ci, ni, friction=MU) for ci, ni in zip(c, FACE_NORMALS)]
    return ph.Grasp.from_matrices(contacts, J=J)


def sweep(grasps: list[ph.Grasp]) -> tuple[np.ndarray, np.ndarray]:
    """Quality and force closure along θ, each θ warm-started from the previous optimum."""
    results = ph.sweep(grasps, f_min=F_MIN, f_max=F_MAX, kappa=KAPPA)
    quality = np.array([r.value for r in results])
    closure = np.array([ph.force_closure(g).is_force_closure for g in grasps])
    return quality, closure


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--csv", type=Path, help="write theta_deg,force_closure,quality")
    parser.add_argument("--plot", type=Path, help="write a PNG like Fig. 9-a/b")
    args = parser.parse_args()

    hand = ph.load_hand("star_gripper")
    t0 = time.perf_counter()
    grasps = [urdf_grasp(hand, th) for th in THETAS]
    quality, closure = sweep(grasps)
    elapsed = time.perf_counter() - t0
    print(f"{len(THETAS)} configurations through the URDF in {elapsed * 1e3:.0f} ms")
    assert grasps[0].J is not None and grasps[0].J.shape == (9, 1)

    checks: list[tuple[str, bool]] = []
    expected = (THETAS > 15) & (THETAS < 105)
    fc_range = THETAS[closure]
    print(f"force closure for θ in [{fc_range.min()}°, {fc_range.max()}°]")
    checks.append(("force closure exactly for 15° < θ < 105°", bool(np.all(closure == expected))))
    best = int(THETAS[np.argmax(quality)])
    print(f"optimum at θ = {best}°, 1/V̄ = {quality.max():.6g}")
    checks.append(("optimum at θ = 60°", best == 60))
    mirrored = quality[::-1]  # θ ↔ 120° − θ
    asym = float(np.max(np.abs(quality - mirrored) / np.maximum(quality, 1e-300)))
    checks.append(("curve symmetric about 60° (rel. 1e-6)", asym < 1e-6))
    paper_quality, paper_closure = sweep([paper_grasp(th) for th in THETAS])
    rel = np.abs(quality - paper_quality) / np.maximum(paper_quality, 1e-300)
    # At θ = 15° and 105° all three cones are marginal (V̄ stalls at 9/κ², Algorithm 2's
    # stall case): there round-off in the two frames moves the index by a few 1e-9.
    marginal = np.isin(THETAS, MARGINAL_THETAS)
    print(
        f"URDF vs paper matrices: max relative difference {rel[~marginal].max():.1e}, "
        f"{rel[marginal].max():.1e} at the marginal θ = 15°, 105°"
    )
    checks.append(("URDF sweep = matrices-only sweep (1e-9)", bool(rel[~marginal].max() < 1e-9)))
    checks.append(("... and at the marginal θ (1e-8)", bool(rel[marginal].max() < 1e-8)))
    checks.append(("same verdicts from the matrices", bool(np.all(paper_closure == closure))))
    # Closing the URDF's fingers onto the prism (coal distances, bisection) at θ = 60°, where
    # its flat fingertips meet the faces squarely, stops at the travel the geometry predicts.
    closed = hand.close([0.0], prism(60.0), tolerance=CLOSE_TOL)
    travel = OPEN_RADIUS - contact_distance(60.0)
    print(f"closing at θ = 60°: q = {closed.q[0]:.9f}, expected 0.8 − a = {travel:.9f}")
    checks.append(
        ("the fingers close onto the faces at 0.8 − a(60°)",
         len(closed.touched) == 3 and 0 <= travel - closed.q[0] <= CLOSE_TOL + 1e-12)
    )  # fmt: skip

    if args.csv:
        lines = ["theta_deg,force_closure,quality"]
        lines += [f"{t},{int(c)},{q:.12g}" for t, c, q in zip(THETAS, closure, quality)]
        args.csv.write_text("\n".join(lines) + "\n")
        print(f"wrote {args.csv}")
    if args.plot:
        plot(args.plot, quality, closure)
        print(f"wrote {args.plot}")

    for name, ok in checks:
        print(f"  [{'ok' if ok else 'FAILED'}] {name}")
    return 0 if all(ok for _, ok in checks) else 1


def plot(path: Path, quality: np.ndarray, closure: np.ndarray) -> None:
    """Fig. 9: the index vs θ on a log scale (a) and a zoom of the force-closure range (b)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(10, 4))
    ax_a.semilogy(THETAS, quality, "k-")
    ax_a.axvspan(15, 105, color="tab:green", alpha=0.1, label="force closure (paper)")
    ax_a.set(xlabel="θ (deg)", ylabel="1/V̄", title="(a) quality index vs gripper angle")
    ax_a.legend(loc="lower center")
    inside = closure & (THETAS >= 30) & (THETAS <= 90)
    ax_b.plot(THETAS[inside], quality[inside], "k.-")
    ax_b.axvline(60, color="tab:red", lw=0.8)
    ax_b.set(xlabel="θ (deg)", ylabel="1/V̄", title="(b) zoom: optimum at θ = 60°")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
