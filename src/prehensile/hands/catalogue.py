"""Catalogue of the hands :func:`prehensile.load_hand` knows by name.

Two sources:

* ``bundled``: URDF files shipped with prehensile (the top-level ``robots/`` folder of the
  repository, installed as ``prehensile/robots`` inside the wheel). Primitive geometry only,
  each with visual and collision elements.
* ``example-robot-data``: hands from the example-robot-data package, whose ``share`` folder is
  the ``package://`` root of their meshes. Most are the gripper of a whole robot (TALOS, PR2,
  Baxter, Unitree G1, the Panda): the entry names the link the hand's subtree starts from.

Every entry names its fingertip links (the pads that touch an object, not linkage bars, IMUs
or camera frames) and a default closing direction in the space of the hand's actuated DoF
(positive travel along it closes the hand: the fingertips approach each other).
"""

from __future__ import annotations

import importlib.metadata as metadata
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Literal

from ..errors import HandNotFoundError, URDFError

Source = Literal["bundled", "example-robot-data"]

#: Path of the example-robot-data ``package.xml`` inside its distribution.
_ERD_PACKAGE_XML = "example-robot-data/package.xml"


@dataclass(frozen=True)
class HandSpec:
    """One catalogue entry.

    Attributes:
        name: Short name given to :func:`prehensile.load_hand`.
        description: One line saying what the hand is.
        source: ``"bundled"`` or ``"example-robot-data"``.
        urdf: Path of the URDF relative to the source's root folder.
        dof: Number of actuated DoF once mimic joints are coupled.
        fingertips: Names of the fingertip links.
        closing: Closing direction as (actuated joint name, rate) pairs; joints left out do
            not move when the hand closes.
        root_link: If set, only the subtree rooted at this link is kept (an arm is removed and
            the link's frame becomes the hand's base frame).
        mimic_limits: The policy for follower limits (see :func:`prehensile.load_hand`);
            ``"leader"`` for a file whose follower limits are known to be wrong.
    """

    name: str
    description: str
    source: Source
    urdf: str
    dof: int
    fingertips: tuple[str, ...]
    closing: tuple[tuple[str, float], ...]
    root_link: str | None = None
    mimic_limits: str = "auto"


def _talos(side: Literal["left", "right"]) -> HandSpec:
    pre = f"gripper_{side}"
    return HandSpec(
        name=f"talos_{side}_gripper",
        description=(
            f"PAL TALOS {side} gripper (robot removed): a two-pad finger against a one-pad "
            "finger, one motor driving the six linkage joints"
        ),
        source="example-robot-data",
        urdf="talos_data/robots/talos_full_v2.urdf",
        dof=1,
        fingertips=tuple(f"{pre}_fingertip_{i}_link" for i in (1, 2, 3)),
        # The motor joint runs from 0 (open) to -0.96 rad (closed).
        closing=((f"{pre}_joint", -1.0),),
        root_link=f"{pre}_base_link",
    )


def _g1_dex3(side: Literal["left", "right"]) -> HandSpec:
    pre = f"{side}_hand"
    sign = 1.0 if side == "right" else -1.0  # the right hand mirrors the left
    return HandSpec(
        name=f"g1_dex3_{side}",
        description=(
            f"Unitree Dex3-1 {side} hand of the G1 humanoid (robot removed): a three-joint "
            "thumb and two two-joint fingers"
        ),
        source="example-robot-data",
        urdf="g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf",
        dof=7,
        fingertips=(f"{pre}_thumb_2_link", f"{pre}_index_1_link", f"{pre}_middle_1_link"),
        # Fingers flex towards the thumb, the thumb towards them; its base rotation stays.
        closing=(
            *(
                (f"{pre}_{finger}_{i}_joint", sign)
                for finger in ("index", "middle")
                for i in (0, 1)
            ),
            (f"{pre}_thumb_1_joint", -sign),
            (f"{pre}_thumb_2_joint", -sign),
        ),
        root_link=f"{pre}_palm_link",
    )


def _allegro(side: Literal["right", "left"]) -> HandSpec:
    # Abduction joints 0, 4, 8 stay put; flexion joints and the thumb close positively.
    closing = tuple((f"joint_{i}.0", 1.0) for i in range(16) if i not in (0, 4, 8))
    return HandSpec(
        name=f"allegro_{side}",
        description=f"Wonik Allegro {side} hand: four fingers of four revolute joints",
        source="example-robot-data",
        urdf=f"allegro_hand_description/urdf/allegro_{side}_hand.urdf",
        dof=16,
        fingertips=("link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"),
        closing=closing,
    )


HANDS: dict[str, HandSpec] = {
    spec.name: spec
    for spec in (
        HandSpec(
            name="star_gripper",
            description=(
                "Example 6 star gripper: three prismatic fingers at 120°, mimic-coupled, "
                "closing towards the centre"
            ),
            source="bundled",
            urdf="star_gripper.urdf",
            dof=1,
            fingertips=("finger_1_tip", "finger_2_tip", "finger_3_tip"),
            closing=(("finger_1_joint", 1.0),),
        ),
        HandSpec(
            name="parallel_jaw",
            description="Parallel-jaw gripper of Fig. 1-d: two mimic-coupled jaws along x",
            source="bundled",
            urdf="parallel_jaw.urdf",
            dof=1,
            fingertips=("left_jaw", "right_jaw"),
            closing=(("left_jaw_joint", 1.0),),
        ),
        HandSpec(
            name="planar_three_finger",
            description=(
                "Planar three-fingered hand of Fig. 1-c: three 2-link revolute fingers, "
                "fully actuated"
            ),
            source="bundled",
            urdf="planar_three_finger.urdf",
            dof=6,
            fingertips=("finger_1_tip", "finger_2_tip", "finger_3_tip"),
            closing=tuple(
                (f"finger_{i}_{part}_joint", 1.0)
                for i in (1, 2, 3)
                for part in ("proximal", "distal")
            ),
        ),
        HandSpec(
            name="underactuated_gripper",
            description=("Underactuated two-finger gripper: distal joints mimic the proximal ones"),
            source="bundled",
            urdf="underactuated_gripper.urdf",
            dof=2,
            fingertips=("left_tip", "right_tip"),
            closing=(("left_proximal_joint", 1.0), ("right_proximal_joint", 1.0)),
        ),
        _allegro("right"),
        _allegro("left"),
        HandSpec(
            name="panda_hand",
            description=(
                "Franka Emika Panda gripper (arm removed): two mimic-coupled prismatic fingers"
            ),
            source="example-robot-data",
            urdf="panda_description/urdf/panda.urdf",
            dof=1,
            fingertips=("panda_leftfinger", "panda_rightfinger"),
            # q is each finger's opening; closing decreases it.
            closing=(("panda_finger_joint1", -1.0),),
            root_link="panda_hand",
        ),
        _talos("left"),
        _talos("right"),
        HandSpec(
            name="pr2_gripper",
            description=(
                "Willow Garage PR2 right gripper (robot removed): two mimic-coupled fingers "
                "with parallel tips"
            ),
            source="example-robot-data",
            urdf="pr2_description/urdf/pr2.urdf",
            dof=1,
            fingertips=("r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link"),
            # q runs from 0 (closed) to 0.548 rad (open).
            closing=(("r_gripper_l_finger_joint", -1.0),),
            root_link="r_gripper_palm_link",
            # r_gripper_r_parallel_root_joint's mimic limits contradict its leader's (a sign
            # error of the file); the leader's range is the gripper's.
            mimic_limits="leader",
        ),
        HandSpec(
            name="baxter_gripper",
            description=(
                "Rethink Baxter left electric gripper (robot removed): two mimic-coupled "
                "prismatic fingers with paddle tips"
            ),
            source="example-robot-data",
            urdf="baxter_description/urdf/baxter.urdf",
            dof=1,
            fingertips=("l_gripper_l_finger_tip", "l_gripper_r_finger_tip"),
            # q runs from 0 (closed) to 0.0208 m (open).
            closing=(("l_gripper_l_finger_joint", -1.0),),
            root_link="left_gripper_base_link",
        ),
        _g1_dex3("left"),
        _g1_dex3("right"),
    )
}


def available_hands() -> dict[str, str]:
    """The hands :func:`prehensile.load_hand` knows by name.

    Returns:
        Mapping name -> description with the number of actuated DoF and the source, e.g.
        ``{"star_gripper": "Example 6 star gripper: ... (1 DoF, bundled)", ...}``.
    """
    return {
        name: f"{spec.description} ({spec.dof} DoF, {spec.source})" for name, spec in HANDS.items()
    }


def hand_spec(name: str) -> HandSpec:
    """The catalogue entry of a hand.

    Raises:
        HandNotFoundError: if ``name`` is not in the catalogue; the message lists the names.
    """
    try:
        return HANDS[name]
    except KeyError:
        raise HandNotFoundError(name, sorted(HANDS)) from None


def bundled_dir() -> Path:
    """Folder of the bundled URDF files.

    Inside an installed wheel it is ``prehensile/robots``; in a source checkout (editable
    install) it is the repository's top-level ``robots/`` folder.
    """
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "robots", package.parents[1] / "robots"):
        if candidate.is_dir():
            return candidate
    raise URDFError(package / "robots", "the folder of bundled hands is missing from this install")


@cache
def example_robot_data_dir() -> Path | None:
    """The example-robot-data ``share`` folder (the ``package://`` root), None if absent."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    xml = next((f for f in dist.files or () if str(f).endswith(_ERD_PACKAGE_XML)), None)
    if xml is None:
        return None
    return Path(str(dist.locate_file(xml))).resolve().parent.parent


def spec_urdf_path(spec: HandSpec) -> Path:
    """Absolute path of a catalogue hand's URDF file.

    Raises:
        URDFError: if example-robot-data is not installed or lacks the file.
    """
    if spec.source == "bundled":
        return bundled_dir() / spec.urdf
    share = example_robot_data_dir()
    if share is None:
        raise URDFError(
            spec.urdf,
            f'hand "{spec.name}" needs the example-robot-data package: '
            "pip install example-robot-data",
        )
    return share / "example-robot-data" / "robots" / spec.urdf


def package_dirs() -> list[Path]:
    """Folders searched for ``package://NAME/...`` mesh paths, in order."""
    share = example_robot_data_dir()
    return [share] if share is not None else []
