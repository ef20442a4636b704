"""Loading a hand: a catalogue name or a URDF path to a checked :class:`~prehensile.Hand`.

The URDF is read and checked (:mod:`prehensile.hands.urdf`), cut to the hand's subtree and
its locked joints fixed (:mod:`prehensile.hands.subtree`), its transmissions' shared
actuators turned into mimics (:mod:`prehensile.hands.transmission`), given to Pinocchio
without its mimic tags, placed at ``base``; the coupling comes from the mimics
(:mod:`prehensile.hands.coupling`) or from the user, the limits in force and the effort
limits from the coupling's leaders.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    HandNotFoundError,
    InvalidInputError,
    NameNotFoundError,
    PrehensileWarning,
    URDFError,
)
from ..model.contact import ROTATION_TOL, is_rotation
from .catalogue import HANDS, HandSpec, spec_urdf_path
from .coupling import (
    check_coupling,
    check_vector,
    column_names,
    effort_limits,
    follower_limits,
    leader_rows,
    mimic_coupling,
)
from .hand import Hand
from .mjcf import is_mjcf, read_mjcf
from .subtree import lock_joints, subtree, with_mimics
from .transmission import transmission_mimics
from .urdf import MOVABLE, CheckedUrdf, leaf_links, pinocchio_xml, read_urdf

_URDF_SUFFIXES = (".urdf", ".xml")
#: A coupling by joint names: DoF name -> {joint name: rate}.
NamedCoupling = Mapping[str, Mapping[str, float]]


def load_hand(
    name_or_path: str | Path,
    *,
    root_link: str | None = None,
    locked_joints: Mapping[str, float] | None = None,
    coupling: ArrayLike | NamedCoupling | None = None,
    offset: ArrayLike | None = None,
    base: ArrayLike | pin.SE3 | None = None,
    fingertips: Sequence[str] | None = None,
    closing_direction: ArrayLike | Mapping[str, float] | None = None,
    package_dirs: Sequence[str | Path] = (),
    mimic_limits: str | None = None,
) -> Hand:
    """Load a hand by catalogue name (see :func:`prehensile.available_hands`) or URDF path.

    A hand inside a whole robot: ``root_link`` keeps the links and joints below it (the
    rest of the robot is dropped and that link's frame is the hand's base frame), and
    ``locked_joints`` fixes joints at a value (a wrist, a joint the hand does not use).
    Joints that one actuator drives, written as ``<mimic>`` tags or as ``<transmission>``
    elements sharing an actuator, make one DoF named after the joint it drives with rate 1
    (see :mod:`prehensile.hands.transmission` for how transmissions are read; one that
    cannot be read as a linear coupling is a URDFError asking for ``coupling``).

    Args:
        name_or_path: A bundled hand (``"star_gripper"``, ...), an example-robot-data hand
            (``"allegro_right"``, ``"panda_hand"``, ``"talos_left_gripper"``, ...) or the path
            of a URDF file.
        root_link: Keep only the subtree below this link; the catalogue's for a catalogue
            hand, the URDF's root if None.
        locked_joints: Joint name -> value (rad or m): these joints become fixed joints at
            that value (folded into their origin), as do the joints that mimic them; they
            are no DoF, no column of J, no row of the coupling.
        coupling: The coupling q_full = S z + offset, either as the matrix S, (number of
            joints) x k, z the k actuated DoF (a synergy matrix; rows follow the model's joint
            order, ``Hand.full_joint_names``, mimic joints included, locked joints excluded;
            the URDF's mimics and transmissions are then not used), or by joint names,
            ``{dof: {joint: rate, ...}, ...}``: each joint named is q_joint = sum of rate ·
            z_dof (a joint in several DoF adds them up); the joints not named keep the URDF's
            coupling (their own DoF, or following their mimic leader).
        offset: The coupling's offset, one entry per joint; the mimic offsets by default
            (zeros with a coupling matrix).
        base: Placement of the hand's root link in the world: a 4 x 4 homogeneous matrix or
            a ``pin.SE3``; the identity if None.
        fingertips: Fingertip link names; the catalogue's, or the URDF's leaf links.
        closing_direction: Direction in z that closes the hand: one rate per DoF, or a
            mapping {DoF name: rate} (DoF left out do not move); the catalogue's if None.
        package_dirs: Extra folders searched for ``package://`` meshes.
        mimic_limits: How the limits of joints that follow a leader (mimic joints, joints
            sharing a transmission) are used: ``"auto"`` ignores, with a
            :class:`~prehensile.PrehensileWarning`, those that empty or collapse the leader's
            range (a sign error in the file, as PR2's gripper has), ``"strict"`` applies every
            joint's limits as written, ``"leader"`` only the leaders' (see
            :func:`prehensile.hands.coupling.follower_limits`). By default ``"auto"`` (or the
            catalogue entry's) for the file's coupling, ``"strict"`` when ``coupling`` or
            ``offset`` is given. ``Hand.full_lower`` and ``full_upper`` hold the limits in
            force (-inf and inf where ignored).

    Returns:
        The :class:`~prehensile.Hand`, with ``effort_limits`` read from its leaders'
        ``<limit effort>`` (inf where missing or zero, those DoF named in
        ``missing_effort_limits``).

    Warns:
        PrehensileWarning: for a ``<mimic>`` on a fixed joint (ignored) and, under
            ``mimic_limits="auto"``, for follower limits that contradict their leader's.

    Raises:
        HandNotFoundError: if ``name_or_path`` is neither a catalogue name nor a URDF path.
        URDFError: if the URDF is missing, not a regular file or broken: a non-finite or
            miscounted number, a zero joint axis, ... (message names the file and element),
            if a joint of the subtree mimics one outside it, or if a transmission cannot be
            read as a linear coupling.
        MeshError: for a mesh file that is not a mesh of its format (names the mesh file).
        NameNotFoundError: for a root link, locked joint, coupling joint, closing DoF or
            fingertip that is not part of the hand (of its subtree, once cut).
        InvalidInputError: for a coupling, offset, base or closing direction of the wrong
            shape or value, a locked value outside its joint's limits, or a mimic_limits
            other than the three above.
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
    # Only a regular file is looked into for <mujoco> (opening a FIFO would block); anything
    # else goes to read_urdf, which refuses it naming the file.
    mjcf = path.is_file() and is_mjcf(path)
    urdf = read_mjcf(path) if mjcf else read_urdf(path, package_dirs)
    root = root_link if root_link is not None else (spec.root_link if spec else None)
    if root is not None:
        urdf = subtree(urdf, root)
    if not isinstance(locked_joints, Mapping | None):
        raise InvalidInputError(
            f"locked_joints must be a mapping {{joint: value}}, got {locked_joints!r}"
        )
    locks = dict(locked_joints or {})
    named = coupling if isinstance(coupling, Mapping) else None
    if coupling is None or named is not None:
        urdf = _transmissions(urdf, set(named_joints(named or {})), set(locks))
    for joint in named_joints(named or {}):
        if joint in locks:
            raise InvalidInputError(
                f'coupling names the locked joint "{joint}"; lock it or couple it'
            )
    urdf = lock_joints(urdf, locks)
    xml = pinocchio_xml(urdf)
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise URDFError(urdf.path, f"Pinocchio cannot build a model from it: {exc}") from None
    base_matrix = _placement(base)
    _place(model, base_matrix)

    names = list(model.names[1:])
    joints = [urdf.joints[n] for n in names]
    S_mimic, off_mimic, actuated = mimic_coupling(urdf, names)
    if coupling is None or named is not None:
        S, off, joint_names = (
            (S_mimic, off_mimic, actuated) if named is None else mimic_coupling(urdf, names, named)
        )
        if offset is not None:
            off = check_vector(offset, "offset", len(names))
    else:
        S = check_coupling(cast(ArrayLike, coupling), len(names))
        off = np.zeros(len(names)) if offset is None else check_vector(offset, "offset", len(names))
        joint_names = column_names(S, names)
    leaders = leader_rows(S, names, joint_names)
    policy = mimic_limits
    if policy is None:  # a coupling the user gives is applied as given
        given = coupling is not None or offset is not None
        policy = "strict" if given else (spec.mimic_limits if spec else "auto")
    full_lower, full_upper = _limits(
        urdf, S, off, names, joint_names, leaders, np.array([j.lower for j in joints]),
        np.array([j.upper for j in joints]), policy,
    )  # fmt: skip

    if fingertips is None:
        fingertips = spec.fingertips if spec is not None else leaf_links(urdf)
    direction: NDArray[np.float64] | None = None
    if closing_direction is not None:
        direction = _direction(closing_direction, joint_names, name)
    elif spec is not None:
        z_mimic = np.zeros(len(actuated))
        for joint, rate in spec.closing:
            if joint in actuated:
                z_mimic[actuated.index(joint)] = rate
        # With another coupling, the closest direction to the catalogue's joint motion.
        direction = (
            z_mimic
            if S is S_mimic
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
        effort_limits=effort_limits(leaders, np.array([j.effort for j in joints])),
    )


def named_joints(named: NamedCoupling) -> list[str]:
    """The joints a coupling by joint names names, in order (each once)."""
    if not isinstance(named, Mapping):
        return []
    return list(
        dict.fromkeys(j for rates in named.values() if isinstance(rates, Mapping) for j in rates)
    )


def _transmissions(urdf: CheckedUrdf, named: set[str], locked: set[str]) -> CheckedUrdf:
    """``urdf`` with the joints sharing a transmission's actuator made mimics of a leader."""
    free = {
        n
        for n, j in urdf.joints.items()
        if j.type in MOVABLE and j.mimic is None and n not in named
    }
    return with_mimics(urdf, transmission_mimics(urdf.path, urdf.transmissions, free, locked))


def _limits(
    urdf: CheckedUrdf,
    S: NDArray[np.float64],
    off: NDArray[np.float64],
    names: Sequence[str],
    dofs: Sequence[str],
    leaders: Sequence[int | None],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    policy: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The joint limits in force under the mimic-limit policy; one warning for those ignored."""
    lo, hi, ignored = follower_limits(S, off, lower, upper, leaders, policy)
    if ignored:
        parts = []
        for row in ignored:
            col = int(np.flatnonzero(S[row])[0])
            leader = leaders[col]
            assert leader is not None  # follower_limits ignores only followers of a leader
            parts.append(
                f'"{names[row]}" [{lower[row]:.6g}, {upper[row]:.6g}] (q = {S[row, col]:g} '
                f'q_{dofs[col]} + {off[row]:g}) against "{names[leader]}" '
                f"[{lower[leader]:.6g}, {upper[leader]:.6g}]"
            )
        warnings.warn(
            f"{urdf.path}: the limits of {'; '.join(parts)} would empty or collapse the DoF's "
            'range and are ignored (mimic_limits="strict" applies them)',
            PrehensileWarning,
            stacklevel=3,
        )
    return lo, hi


def _direction(
    value: ArrayLike | Mapping[str, float], dofs: Sequence[str], hand: str
) -> NDArray[np.float64]:
    """A closing direction given as one rate per DoF or as {DoF name: rate}."""
    if not isinstance(value, Mapping):
        return check_vector(value, "closing_direction", len(dofs))
    out = np.zeros(len(dofs))
    for dof, rate in value.items():
        if dof not in dofs:
            raise NameNotFoundError("DoF", str(dof), list(dofs), f'hand "{hand}"')
        out[list(dofs).index(dof)] = check_vector([rate], f'closing_direction["{dof}"]', 1)[0]
    return out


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
