"""Shared problem builders: the paper's examples and random contact sets.

Import as ``from problems import ...`` (tests/conftest.py puts this folder on sys.path).
Every builder returns plain numpy data derived from the paper's text and figures, never
from prehensile's own output, so tests can use them as independent expected values.
"""

from __future__ import annotations

import numpy as np

S2 = np.sqrt(2.0) / 2.0
S3 = np.sqrt(3.0)

# ------------------------------------------------------------------ Section 2, Examples 1-5

#: Example 1's GN exactly as printed in the paper (Fig. 3, a cube with seven contacts).
EXAMPLE1_GN = np.array(
    [
        [0, 0, -1, 0, 0, -1, 1],
        [0, 1, 0, 0, -1, 0, 0],
        [-1, 0, 0, 1, 0, 0, 0],
        [0, -1, 0, 1, 0, 0, 0],
        [1, 0, -1, 0, 0, -1, 0.5],
        [0, 1, 0, 0, 0, 1, -1],
    ],
    dtype=float,
)

#: The paper's positive null vector of Example 1 (printed with one entry missing, as
#: "[1 1 1 1 1 2]"; GN has seven columns and GN x = 0 needs seven entries).
EXAMPLE1_X = np.array([1, 1, 1, 1, 1, 1, 2], dtype=float)


def example1_cube() -> tuple[np.ndarray, np.ndarray]:
    """Points and inward normals on the unit cube [0, 1]³ that give EXAMPLE1_GN exactly.

    Column i of GN is (n_i; c_i × n_i), which fixes c_i up to a slide along n_i; the
    unique point of that line on the cube face with inward normal n_i is taken. Six of the
    seven land on cube vertices, the seventh on the midpoint of an edge: the paper's
    matrix idealises contacts drawn near the corners of Fig. 3.
    """
    points = np.array(
        [
            [1.0, 0.0, 1.0],  # top face z = 1, pushing down
            [1.0, 0.0, 1.0],  # face y = 0, pushing +y
            [1.0, 0.0, 1.0],  # face x = 1, pushing -x
            [0.0, 1.0, 0.0],  # bottom face z = 0, pushing up
            [0.0, 1.0, 0.0],  # face y = 1, pushing -y
            [1.0, 1.0, 1.0],  # face x = 1, pushing -x
            [0.0, 1.0, 0.5],  # face x = 0, pushing +x
        ]
    )
    normals = np.array(
        [
            [0.0, 0.0, -1.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        ]
    )
    return points, normals


def example1_cube_face_interior(inset: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Example 1's contacts moved ``inset`` into the interior of their faces (same normals).

    Each point slides inside its face plane towards the face centre by ``inset`` along each
    in-plane axis, so no contact sits on an edge or a vertex any more.
    """
    points, normals = example1_cube()
    moved = points.copy()
    for i, n in enumerate(normals):
        for axis in range(3):
            if n[axis] == 0:
                moved[i, axis] += inset if points[i, axis] < 0.5 else -inset
    return moved, normals


def example5_cube_six() -> tuple[np.ndarray, np.ndarray]:
    """Example 5: Example 1's cube without its seventh contact."""
    points, normals = example1_cube()
    return points[:6], normals[:6]


#: CB(U_f) of Example 5: the first six entries of the paper's w_1 ... w_6 (the converted
#: text appends stray entries to every vector; the constraint matrix is 6 x 6).
EXAMPLE5_RAYS = np.array(
    [
        [1, 0, -1, 1, -1, 1],
        [-1, -1, 1, -1, 1, 0],
        [-1, 0, 1, 0, 1, 0],
        [-2, 0, 1, -1, 1, -1],
        [-1, 0, 1, -1, 1, 0],
        [-1, 0, 0, 0, 1, 0],
    ],
    dtype=float,
).T


def example2_planar(remove_c4: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Example 2 (Fig. 4): four planar contacts, or three with c4 removed.

    The converted text labels the directions "n_1, c_2, c_3, c_4" and drops the spaces
    ("[10]" is [1 0]); read as n_1 = [1 0], n_2 = [1 0], n_3 = [0 1], n_4 = [-1 0]. That
    reading is the one consistent with the printed GN (column 2 = (1, 0, √2/2) needs
    n_2 = [1 0] at c_2 = [-√2/2, -√2/2]) and with W_2 and w_3 of the text.
    """
    points = np.array([[-1.0, 0.0], [-S2, -S2], [0.0, -1.0], [1.0, 0.0]])
    normals = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    if remove_c4:
        return points[:3], normals[:3]
    return points, normals


#: Example 2's GN as printed.
EXAMPLE2_GN = np.array([[1, 1, 0, -1], [0, 0, 1, 0], [0, S2, 0, 0]], dtype=float)


def example3_planar() -> tuple[np.ndarray, np.ndarray]:
    """Example 3 (Fig. 5): three contacts whose normals all pass through the origin."""
    points = np.array([[-1.0, 0.0], [-0.5, -S3 / 2], [0.5, -S3 / 2]])
    normals = np.array([[1.0, 0.0], [0.5, S3 / 2], [-0.5, S3 / 2]])
    return points, normals


def example4_planar(remove_c3: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Example 4 (Fig. 6): two coincident contacts at [-1 0] and an opposing one at [1 0]."""
    points = np.array([[-1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    normals = np.array([[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]])
    if remove_c3:
        return points[:2], normals[:2]
    return points, normals


#: Expected free-motion cones from the paper's text: (lineality basis, rays, A.D., S.A.D.).
PAPER_CONES: dict[str, tuple[np.ndarray, np.ndarray, bool, bool]] = {
    "example2": (np.zeros((3, 0)), np.array([[0, 1, 0], [0, 0, 1]], float).T, True, False),
    "example2_no_c4": (
        np.zeros((3, 0)),
        np.array([[0, 1, 0], [0, 0, 1], [1, 0, -np.sqrt(2)]], float).T,
        True,
        True,
    ),
    "example3": (
        np.array([[0, 0, 1]], float).T,
        np.array([[0, 1, 0], [S3, 1, 0]], float).T,
        True,
        True,
    ),
    "example4": (np.array([[0, 1, 0], [0, 0, 1]], float).T, np.zeros((3, 0)), True, False),
    "example4_no_c3": (
        np.array([[0, 1, 0], [0, 0, 1]], float).T,
        np.array([[1, 0, 0]], float).T,
        True,
        True,
    ),
    "example5": (np.zeros((6, 0)), EXAMPLE5_RAYS, True, True),
}


def paper_example(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Points and normals of a named example (the keys of PAPER_CONES, plus "example1")."""
    builders = {
        "example1": example1_cube,
        "example2": example2_planar,
        "example2_no_c4": lambda: example2_planar(remove_c4=True),
        "example3": example3_planar,
        "example4": example4_planar,
        "example4_no_c3": lambda: example4_planar(remove_c3=True),
        "example5": example5_cube_six,
    }
    return builders[name]()


# ------------------------------------------------------------------ Section 4, Example 6


def example6(theta_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Example 6 exactly as printed: contacts c_i, normals n_i (rows), J(θ) (9 x 1) and a(θ).

    The star gripper turned by θ on the unit-side prism, a = 1/(2√3 sin(30° + θ)).
    """
    th = np.radians(theta_deg)
    d30 = np.radians(30.0)
    a = 1 / (2 * S3 * np.sin(d30 + th))
    points = np.array(
        [
            [-a * np.sin(th), a * np.cos(th), 0],
            [-a * np.cos(d30 + th), -a * np.sin(d30 + th), 0],
            [a * np.cos(d30 - th), -a * np.sin(d30 - th), 0],
        ]
    )
    normals = np.array([[S3 / 2, -0.5, 0], [0, 1, 0], [-S3 / 2, -0.5, 0]])
    J = np.array(
        [np.sin(th), -np.cos(th), 0, np.cos(d30 + th), np.sin(d30 + th), 0,
         -np.cos(d30 - th), np.sin(d30 - th), 0]
    )[:, None]  # fmt: skip
    return points, normals, J, float(a)


# ------------------------------------------------------------------ random contact sets


def gn_matrix(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Reference GN built straight from Section 2's definition (columns (n; c × n)).

    Written independently of prehensile.constraint_matrix, for tests that compare the two.
    """
    points = np.asarray(points, float)
    normals = np.asarray(normals, float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    if points.shape[1] == 2:
        moment = points[:, 0] * normals[:, 1] - points[:, 1] * normals[:, 0]
        return np.vstack([normals.T, moment])
    return np.vstack([normals.T, np.cross(points, normals).T])


def random_contacts(
    rng: np.random.Generator, n: int, planar: bool = False, spread: float = 0.6
) -> tuple[np.ndarray, np.ndarray]:
    """n contacts on a random ellipsoid (ellipse), normals inward then tilted by ``spread``.

    Small ``spread`` gives near-surface-normal contacts (often form closure for enough
    contacts); large ``spread`` gives arbitrary pin directions.
    """
    k = 2 if planar else 3
    axes = rng.uniform(0.5, 2.0, size=k)
    centre = rng.normal(scale=0.5, size=k)
    u = rng.normal(size=(n, k))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    points = centre + u * axes
    inward = -u / axes  # gradient of the ellipsoid, pointing in
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    normals = inward + spread * rng.normal(size=(n, k))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return points, normals


def random_rigid_motion(rng: np.random.Generator, planar: bool) -> tuple[np.ndarray, np.ndarray]:
    """A random rotation matrix R (2x2 or 3x3, det +1) and translation t."""
    k = 2 if planar else 3
    Q, R = np.linalg.qr(rng.normal(size=(k, k)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q, rng.normal(scale=2.0, size=k)
