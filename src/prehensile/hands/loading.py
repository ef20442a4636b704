"""Loading a hand: a catalogue name or a URDF path to a checked :class:`~prehensile.Hand`.

The URDF is read and checked (:mod:`prehensile.hands.urdf`), cut to the catalogue's subtree,
given to Pinocchio without its mimic tags, placed at ``base``; the coupling comes from the
mimics (:mod:`prehensile.hands.coupling`) or from the user.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import HandNotFoundError, InvalidInputError, URDFError
from ..model.contact import ROTATION_TOL, is_rotation
from .catalogue import HANDS, HandSpec, spec_urdf_path
from .coupling import check_coupling, check_vector, column_names, mimic_coupling
from .hand import Hand
from .urdf import leaf_links, pinocchio_xml, read_urdf, subtree

_URDF_SUFFIXES = (".urdf", ".xml")


def load_hand(
    name_or_path: str | Path,
    *,
    coupling: ArrayLike | None = None,
    offset: ArrayLike | None = None,
    base: ArrayLike | pin.SE3 | None = None,
    fingertips: Sequence[str] | None = None,
    closing_direction: ArrayLike | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> Hand:
    """Load a hand by catalogue name (see :func:`prehensile.available_hands`) or URDF path.

    Args:
        name_or_path: A bundled hand (``"star_gripper"``, ...), an example-robot-data hand
            (``"allegro_right"``, ``"panda_hand"``, ...) or the path of a URDF file.
        coupling: S, (number of joints) x k: replaces the URDF's mimic coupling by
            q_full = S z + offset, z the k actuated DoF (a synergy matrix). Rows follow the
            model's joint order (``Hand.full_joint_names``, mimic joints included).
        offset: The coupling's offset, one entry per joint; the mimic offsets by default
            (zeros with a user ``coupling``).
        base: Placement of the hand's root link in the world: a 4 x 4 homogeneous matrix or
            a ``pin.SE3``; the identity if None.
        fingertips: Fingertip link names; the catalogue's, or the URDF's leaf links.
        closing_direction: Direction in z that closes the hand; the catalogue's if None.
        package_dirs: Extra folders searched for ``package://`` meshes.

    Raises:
        HandNotFoundError: if ``name_or_path`` is neither a catalogue name nor a URDF path.
        URDFError: if the URDF is missing, not a regular file or broken: a non-finite or
            miscounted number, a zero joint axis, ... (message names the file and element).
        MeshError: for a mesh file that is not a mesh of its format (names the mesh file).
        NameNotFoundError: for fingertip names that are not links of the hand.
        InvalidInputError: for a coupling, offset or base of the wrong shape or value.
    """
    spec: HandSpec | None = HANDS.get(str(name_or_path))
    if spec is not None:
        path = spec_urdf_path(spec)
        name = spec.name
    else:
        text = str(name_or_path)
        looks_like_path = (
            isinstance(name_or_path, Path) or text.endswith(_URDF_SUFFIXES) or "/" in text
        )
        if not looks_like_path and not Path(text).is_file():
            raise HandNotFoundError(text, sorted(HANDS))
        path = Path(text)
        name = path.stem
    urdf = read_urdf(path, package_dirs)
    if spec is not None and spec.root_link is not None:
        urdf = subtree(urdf, spec.root_link)
    xml = pinocchio_xml(urdf)
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise URDFError(urdf.path, f"Pinocchio cannot build a model from it: {exc}") from None
    base_matrix = _placement(base)
    _place(model, base_matrix)

    names = list(model.names[1:])
    joints = [urdf.joints[n] for n in names]
    full_lower = np.array([j.lower for j in joints])
    full_upper = np.array([j.upper for j in joints])
    S_mimic, off_mimic, actuated = mimic_coupling(urdf, names)
    if coupling is None:
        S, joint_names = S_mimic, actuated
        off = off_mimic if offset is None else check_vector(offset, "offset", len(names))
    else:
        S = check_coupling(coupling, len(names))
        off = np.zeros(len(names)) if offset is None else check_vector(offset, "offset", len(names))
        joint_names = column_names(S, names)

    if fingertips is None:
        fingertips = spec.fingertips if spec is not None else leaf_links(urdf)
    direction: NDArray[np.float64] | None = None
    if closing_direction is not None:
        direction = check_vector(closing_direction, "closing_direction", S.shape[1])
    elif spec is not None:
        z_mimic = np.zeros(len(actuated))
        for joint, rate in spec.closing:
            z_mimic[actuated.index(joint)] = rate
        # With a user coupling, the closest direction to the catalogue's joint motion.
        direction = (
            z_mimic
            if coupling is None
            else np.asarray(np.linalg.lstsq(S, S_mimic @ z_mimic, rcond=None)[0], dtype=float)
        )
    return Hand(
        model,
        name=name,
        urdf_path=urdf.path,
        pinocchio_xml=xml,
        coupling=S,
        offset=off,
        joint_names=joint_names,
        full_lower=full_lower,
        full_upper=full_upper,
        fingertips=fingertips,
        closing_direction=direction,
        base=base_matrix,
    )


def _placement(base: ArrayLike | pin.SE3 | None) -> NDArray[np.float64]:
    if base is None:
        return np.eye(4)
    if isinstance(base, pin.SE3):
        return np.array(base.homogeneous)
    try:
        T = np.array(base, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"base is not a 4 x 4 matrix or a pin.SE3: {base!r}") from None
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise InvalidInputError(f"base must be a finite 4 x 4 homogeneous matrix, got {T.shape}")
    R = T[:3, :3]
    if not is_rotation(R) or np.abs(T[3] - (0, 0, 0, 1)).max() > ROTATION_TOL:
        raise InvalidInputError("base must be a rigid placement (orthonormal R, last row 0 0 0 1)")
    return T


def _place(model: pin.Model, T: NDArray[np.float64]) -> None:
    """Move the model's root to placement T (joints and frames hanging off the universe)."""
    if np.array_equal(T, np.eye(4)):
        return
    M = pin.SE3(T[:3, :3], T[:3, 3])
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = M * model.jointPlacements[j]
    for i in range(1, len(model.frames)):
        frame = model.frames[i]
        if frame.parentJoint == 0:
            frame.placement = M * frame.placement
            model.frames[i] = frame
