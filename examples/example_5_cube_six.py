"""Example 5 of the paper: the cube of Example 1 without its seventh contact.

Problem: by Reuleaux–Somov (Proposition 1) six contacts cannot form-close a body in space,
and by Proposition 4 they can restrain at most a 5-dimensional subspace of motions. GN (the
first six columns of Example 1's) is still full rank; Algorithm 1 intersects the constraint
nullspaces C(6, 5) = 6 at a time, every w_j passes the sign test, the six are linearly
independent, so CB(U_f) = {w_1, ..., w_6} spans R^6 and the set is S.A.D.

Corrections to the converted text: the printed w_1 ... w_6 have 7 to 11 entries each
(stray entries from the PDF's column layout). Only their first six entries are meaningful:
with those, each w_j is orthogonal to five of the six columns of GN and positive on the
sixth, exactly the edges Algorithm 1 must find. Those six-entry vectors are compared below.
The contacts are Example 1's (see example_1_cube.py for how they are reconstructed); the
paper's "cube of fig. 2" means Fig. 3.
"""

import sys

import numpy as np

import prehensile as ph

POINTS = np.array([[1, 0, 1], [1, 0, 1], [1, 0, 1], [0, 1, 0], [0, 1, 0], [1, 1, 1]], float)
NORMALS = np.array([[0, 0, -1], [0, 1, 0], [-1, 0, 0], [0, 0, 1], [0, -1, 0], [-1, 0, 0]], float)
PAPER_GN = np.array(
    [
        [0, 0, -1, 0, 0, -1],
        [0, 1, 0, 0, -1, 0],
        [-1, 0, 0, 1, 0, 0],
        [0, -1, 0, 1, 0, 0],
        [1, 0, -1, 0, 0, -1],
        [0, 1, 0, 0, 0, 1],
    ],
    float,
)
# the paper's w_1 ... w_6, first six entries (corrected, see the docstring)
PAPER_W = [
    [1, 0, -1, 1, -1, 1],
    [-1, -1, 1, -1, 1, 0],
    [-1, 0, 1, 0, 1, 0],
    [-2, 0, 1, -1, 1, -1],
    [-1, 0, 1, -1, 1, 0],
    [-1, 0, 0, 0, 1, 0],
]

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    GN = ph.constraint_matrix(POINTS, NORMALS)
    print("GN:\n", GN)
    expect(np.allclose(GN, PAPER_GN), "GN equals the paper's matrix")
    expect(np.linalg.matrix_rank(GN) == 6, "GN is still full rank")

    fc = ph.form_closure(GN)
    print(f"\nform closure: {fc.reason}")
    expect(not fc.is_form_closure and fc.reuleaux_somov is not None, "Reuleaux–Somov decides")
    expect(fc.check(), "the free motion is certified from GN alone")

    cone = ph.free_motion_cone(GN, method="enumeration")  # Algorithm 1 as printed
    W = np.array(PAPER_W, float).T
    W /= np.linalg.norm(W, axis=0)
    cos = cone.rays.T @ W
    print(f"\n{cone.intersections} intersections; rays (columns, unit):\n", cone.rays)
    print("cosines between our rays and the paper's w_j (rows: ours):\n", cos)
    expect(cone.intersections == 6, "C(6, 5) = 6 intersections")
    expect(
        cone.rays.shape[1] == 6
        and np.all(cos.max(axis=0) > 1 - 1e-12)
        and np.all(cos.max(axis=1) > 1 - 1e-12),
        "CB(U_f) = {w_1, ..., w_6}, the paper's vectors up to positive scaling",
    )
    expect(np.all(GN.T @ W >= -1e-12), "NᵀGᵀw_j ≥ 0 for all j")
    expect(np.linalg.matrix_rank(W) == 6, "the w_j are linearly independent")
    expect(cone.is_strongly_accessible and cone.dimension == 6, "dim span CB(U_f) = 6: S.A.D.")
    expect(cone.check(), "the cone checks from GN alone")

    # Proposition 4: a 5-dimensional subspace can be restrained. Since GN is invertible,
    # U_f is the simplicial cone GN⁻ᵀ(R^6_+), and the hyperplane {u : 1ᵀGNᵀu = 0} meets it
    # only at 0.
    a = GN @ np.ones(6)
    U = np.linalg.svd(a[None, :])[2][1:].T  # 6 x 5 basis of a⊥
    part = ph.partial_form_closure(GN, U)
    print(f"\npartial form closure w.r.t. the hyperplane (GN 1)⊥: {part.reason}")
    expect(part.is_form_closure and part.check(), "a 5-D subspace is form-restrained")
    whole = ph.partial_form_closure(GN, np.eye(6))
    expect(not whole.is_form_closure, "the whole 6-D space is not")

    print("\nExample 5 reproduced." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
