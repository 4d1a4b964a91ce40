"""Pinocchio kinematics of TIAGo++'s torso and both 7-DoF arms, with a fingertip and a palm frame per hand.

The reduced model keeps the torso lift and the 14 arm joints (``sim-stack.md`` section 2); each side also gets an
8-DoF chain model (torso + that arm), which is exact because the other arm does not move this arm's frames.
Joint order is Pinocchio's; everything outside this module addresses joints by name.

Hand frames (both added to ``hand_X_grasping_frame``, whose x axis runs along the open Hey5 fingers and whose +y
is the side the fingers close towards, measured on the URDF's finger joints):

* ``tip``: the fingertip centre point, 0.10 m along x; its x axis is the approach direction (button presses).
* ``palm``: the grasp point on the palm's inner face (:data:`PALM_POINT_M`); its x axis is the palm normal
  (pointing out of the palm, towards a held fruit) and its y axis runs along the fingers. A power grasp puts the
  fruit's surface on this point with the fruit's centre on the normal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from skills.errors import SkillsError

# the joint names, re-exported: they were defined here and most of the package imports them from here
from skills.joint_names import SIDES as SIDES
from skills.joint_names import TORSO_JOINT as TORSO_JOINT
from skills.joint_names import Side as Side
from skills.joint_names import arm_joint_names as arm_joint_names
from skills.joint_names import chain_joint_names as chain_joint_names

#: The locked, open Hey5 fingers reach 9.5 cm beyond ``hand_X_grasping_frame``: the TCP sits 0.10 m along its x.
FINGERTIP_OFFSET_M: Final[float] = 0.10
#: The palm grasp point in ``hand_X_grasping_frame``: 3 cm back from the finger roots (the palm's collision hull
#: spans x -0.13..0.013 m), on the palm's inner face (its hull ends at y = +0.002 m), centred across the palm.
PALM_POINT_M: Final[tuple[float, float, float]] = (-0.03, 0.002, 0.0)
#: Palm frame axes in ``hand_X_grasping_frame`` (columns): x = palm normal (+y), y = along the fingers (+x).
PALM_ROTATION: Final[tuple[tuple[float, ...], ...]] = ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0))

HandFrame = Literal["tip", "palm"]

Vector = npt.NDArray[np.float64]
#: TIAGo++ inside example-robot-data's share folder.
ROBOT_URDF_RELATIVE: Final[str] = "robots/tiago_description/robots/tiago_dual.urdf"


class RobotFilesError(SkillsError):
    """The robot description (example-robot-data) is not installed or incomplete."""


def example_robot_data_root() -> Path:
    """Returns the installed ``example-robot-data`` share folder (the one holding ``robots/``).

    Raises:
        RobotFilesError: the package is not installed or has no TIAGo++ description.
    """
    try:
        root = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")))
    except (PackageNotFoundError, OSError) as error:
        raise RobotFilesError(f"example-robot-data is not installed: {error}") from error
    if not (root / ROBOT_URDF_RELATIVE).is_file():
        raise RobotFilesError(f"{root / ROBOT_URDF_RELATIVE} does not exist; reinstall example-robot-data")
    return root


def raw_robot_urdf() -> Path:
    """Returns the installed, unmodified ``tiago_dual.urdf`` (enough for Pinocchio kinematics)."""
    return example_robot_data_root() / ROBOT_URDF_RELATIVE


def tip_frame_name(side: Side) -> str:
    """Returns the name of ``side``'s fingertip frame (added to the model)."""
    return f"hand_{side}_tip"


def palm_frame_name(side: Side) -> str:
    """Returns the name of ``side``'s palm grasp frame (added to the model)."""
    return f"hand_{side}_palm_grasp"


def frame_name(side: Side, frame: HandFrame) -> str:
    """Returns the model frame name of ``side``'s ``frame``."""
    return tip_frame_name(side) if frame == "tip" else palm_frame_name(side)


@dataclass
class ChainModel:
    """One arm's kinematic chain (torso + 7 joints) with its fingertip frame.

    Attributes:
        side: which arm.
        model: the 8-DoF Pinocchio model.
        data: its data buffer.
        joint_names: the model's joints in its q order.
        tip_frame_id: frame index of the fingertip.
        palm_frame_id: frame index of the palm grasp point.
        lower: lower joint limits in q order.
        upper: upper joint limits in q order.
        solver_cache: per-chain state an IK solver may keep between calls (e.g. pink's tasks).
    """

    side: Side
    model: pin.Model
    data: pin.Data
    joint_names: tuple[str, ...]
    tip_frame_id: int
    palm_frame_id: int
    lower: Vector
    upper: Vector
    solver_cache: dict[str, Any] = field(default_factory=dict)

    def frame_id(self, frame: HandFrame) -> int:
        """Returns the model frame index of the hand frame ``frame``."""
        return self.tip_frame_id if frame == "tip" else self.palm_frame_id

    def frame_pose(self, q: Vector, frame: HandFrame) -> pin.SE3:
        """Returns the pose of hand frame ``frame`` in the robot base frame for chain configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame_id(frame)].copy()

    def tip_pose(self, q: Vector) -> pin.SE3:
        """Returns the fingertip pose in the robot base frame for chain configuration ``q``."""
        return self.frame_pose(q, "tip")

    def palm_pose(self, q: Vector) -> pin.SE3:
        """Returns the palm grasp frame in the robot base frame (x axis: the palm normal) for ``q``."""
        return self.frame_pose(q, "palm")

    def frame_jacobian(self, q: Vector, frame: HandFrame) -> npt.NDArray[np.float64]:
        """Returns the 6 x 8 Jacobian (LOCAL_WORLD_ALIGNED) of ``frame`` at ``q``; kinematics are updated too."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        jacobian: npt.NDArray[np.float64] = pin.getFrameJacobian(
            self.model, self.data, self.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return jacobian

    def tip_jacobian(self, q: Vector) -> npt.NDArray[np.float64]:
        """Returns the 6 x 8 fingertip Jacobian (LOCAL_WORLD_ALIGNED) at ``q``; kinematics are updated too."""
        return self.frame_jacobian(q, "tip")


def _add_hand_frame(model: pin.Model, name: str, side: Side, offset: pin.SE3) -> int:
    parent = model.getFrameId(f"hand_{side}_grasping_frame")
    grasp = model.frames[parent]
    frame = pin.Frame(name, grasp.parentJoint, parent, grasp.placement * offset, pin.FrameType.OP_FRAME)
    return int(model.addFrame(frame))


def _add_hand_frames(model: pin.Model, side: Side) -> None:
    _add_hand_frame(model, tip_frame_name(side), side, pin.SE3(np.eye(3), np.array([FINGERTIP_OFFSET_M, 0.0, 0.0])))
    _add_hand_frame(model, palm_frame_name(side), side,
                    pin.SE3(np.array(PALM_ROTATION, dtype=np.float64), np.array(PALM_POINT_M, dtype=np.float64)))


def _reduced(full: pin.Model, keep: tuple[str, ...]) -> pin.Model:
    lock = [full.getJointId(name) for name in full.names[1:] if name not in keep]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


@dataclass
class RobotKinematics:
    """The 15-DoF model (torso + both arms) and the two 8-DoF chains built from one URDF.

    Attributes:
        model: reduced model with the torso lift and 14 arm joints.
        joint_names: its joints in q order (torso, left 1-7, right 1-7).
        chains: the per-side chain models.
    """

    model: pin.Model
    joint_names: tuple[str, ...]
    chains: dict[Side, ChainModel]

    @staticmethod
    def from_urdf(urdf_path: Path) -> RobotKinematics:
        """Builds the models from a (preprocessed or raw) TIAGo++ URDF file."""
        full = pin.buildModelFromUrdf(str(urdf_path))
        for side in SIDES:
            _add_hand_frames(full, side)
        keep_all = (TORSO_JOINT, *arm_joint_names("left"), *arm_joint_names("right"))
        model = _reduced(full, keep_all)
        chains: dict[Side, ChainModel] = {}
        for side in SIDES:
            chain = _reduced(full, chain_joint_names(side))
            names = tuple(chain.names[1:])
            chains[side] = ChainModel(side, chain, chain.createData(), names,
                                      int(chain.getFrameId(tip_frame_name(side))),
                                      int(chain.getFrameId(palm_frame_name(side))),
                                      np.array(chain.lowerPositionLimit, dtype=np.float64),
                                      np.array(chain.upperPositionLimit, dtype=np.float64))
        return RobotKinematics(model, tuple(model.names[1:]), chains)
