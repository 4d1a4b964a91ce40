"""Pinocchio kinematics of TIAGo++'s torso and both 7-DoF arms, with a fingertip grasp frame per hand.

The reduced model keeps the torso lift and the 14 arm joints (``sim-stack.md`` section 2); each side also gets an
8-DoF chain model (torso + that arm), which is exact because the other arm does not move this arm's frames.
Joint order is Pinocchio's; everything outside this module addresses joints by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

Side = Literal["left", "right"]
SIDES: Final[tuple[Side, Side]] = ("left", "right")
TORSO_JOINT: Final[str] = "torso_lift_joint"
#: The locked, open Hey5 fingers reach 9.5 cm beyond ``hand_X_grasping_frame``: the TCP sits 0.10 m along its x.
FINGERTIP_OFFSET_M: Final[float] = 0.10

Vector = npt.NDArray[np.float64]


def arm_joint_names(side: Side) -> tuple[str, ...]:
    """Returns the seven arm joint names of ``side`` from shoulder to wrist."""
    return tuple(f"arm_{side}_{i}_joint" for i in range(1, 8))


def chain_joint_names(side: Side) -> tuple[str, ...]:
    """Returns the joints that move ``side``'s fingertip: the torso lift, then the seven arm joints."""
    return (TORSO_JOINT, *arm_joint_names(side))


def tip_frame_name(side: Side) -> str:
    """Returns the name of ``side``'s fingertip frame (added to the model)."""
    return f"hand_{side}_tip"


@dataclass
class ChainModel:
    """One arm's kinematic chain (torso + 7 joints) with its fingertip frame.

    Attributes:
        side: which arm.
        model: the 8-DoF Pinocchio model.
        data: its data buffer.
        joint_names: the model's joints in its q order.
        tip_frame_id: frame index of the fingertip.
        lower: lower joint limits in q order.
        upper: upper joint limits in q order.
        solver_cache: per-chain state an IK solver may keep between calls (e.g. pink's tasks).
    """

    side: Side
    model: pin.Model
    data: pin.Data
    joint_names: tuple[str, ...]
    tip_frame_id: int
    lower: Vector
    upper: Vector
    solver_cache: dict[str, Any] = field(default_factory=dict)

    def tip_pose(self, q: Vector) -> pin.SE3:
        """Returns the fingertip pose in the robot base frame for chain configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tip_frame_id].copy()

    def tip_jacobian(self, q: Vector) -> npt.NDArray[np.float64]:
        """Returns the 6 x 8 fingertip Jacobian (LOCAL_WORLD_ALIGNED) at ``q``; kinematics are updated too."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        jacobian: npt.NDArray[np.float64] = pin.getFrameJacobian(
            self.model, self.data, self.tip_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return jacobian


def _add_tip_frame(model: pin.Model, side: Side) -> int:
    grasp = model.frames[model.getFrameId(f"hand_{side}_grasping_frame")]
    offset = pin.SE3(np.eye(3), np.array([FINGERTIP_OFFSET_M, 0.0, 0.0]))
    frame = pin.Frame(tip_frame_name(side), grasp.parentJoint, model.getFrameId(f"hand_{side}_grasping_frame"),
                      grasp.placement * offset, pin.FrameType.OP_FRAME)
    return int(model.addFrame(frame))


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
            _add_tip_frame(full, side)
        keep_all = (TORSO_JOINT, *arm_joint_names("left"), *arm_joint_names("right"))
        model = _reduced(full, keep_all)
        chains: dict[Side, ChainModel] = {}
        for side in SIDES:
            chain = _reduced(full, chain_joint_names(side))
            names = tuple(chain.names[1:])
            chains[side] = ChainModel(side, chain, chain.createData(), names,
                                      int(chain.getFrameId(tip_frame_name(side))),
                                      np.array(chain.lowerPositionLimit, dtype=np.float64),
                                      np.array(chain.upperPositionLimit, dtype=np.float64))
        return RobotKinematics(model, tuple(model.names[1:]), chains)
