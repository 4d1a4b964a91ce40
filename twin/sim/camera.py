"""The TIAGo++ head camera rendered headless (PyBullet's software TinyRenderer) at its optical frame.

The pose is the URDF's ``xtion_rgb_optical_frame`` (z forward, x right, y down) computed from the robot's joint
states through :class:`twin.sim.tftree.TfTree`, the same tree ``/tf`` and ``/tf_static`` carry, so the image and its
``CameraInfo`` sit exactly where a ROS 2 viewer puts the frame. The intrinsics are an undistorted pinhole with
square pixels and the principal point at the image centre.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from typing import Final

import numpy as np
import numpy.typing as npt

from twin.errors import ConfigError, check_int, check_number
from twin.sim.bullet import pb
from twin.sim.scene import Scene
from twin.sim.tftree import Matrix, TfTree, pose_matrix

OPTICAL_FRAME: Final[str] = "xtion_rgb_optical_frame"


@dataclass(frozen=True)
class HeadCameraConfig:
    """The head camera's image.

    Attributes:
        width_px: image width.
        height_px: image height.
        vertical_fov_deg: vertical field of view (the Xtion's RGB camera has about 45 degrees).
        near_m: near clipping distance.
        far_m: far clipping distance.
        jpeg_quality: JPEG quality 1-95 of the recorded images.
        frame_id: the URDF link of the optical frame.
    """

    width_px: int = 320
    height_px: int = 240
    vertical_fov_deg: float = 45.0
    near_m: float = 0.05
    far_m: float = 6.0
    jpeg_quality: int = 80
    frame_id: str = field(default=OPTICAL_FRAME)

    def __post_init__(self) -> None:
        check_int("camera.width_px", self.width_px, 16, 4096)
        check_int("camera.height_px", self.height_px, 16, 4096)
        check_number("camera.vertical_fov_deg", self.vertical_fov_deg, 1.0, 170.0)
        check_number("camera.near_m", self.near_m, 0.0, low_open=True)
        check_number("camera.far_m", self.far_m, self.near_m, low_open=True)
        check_int("camera.jpeg_quality", self.jpeg_quality, 1, 95)

    @property
    def focal_px(self) -> float:
        """Focal length in pixels (same for x and y)."""
        return (self.height_px / 2.0) / math.tan(math.radians(self.vertical_fov_deg) / 2.0)


@dataclass(frozen=True)
class CameraImage:
    """One rendered head-camera image: simulated time, optical frame, JPEG bytes and the camera it came from."""

    time_s: float
    frame_id: str
    jpeg: bytes
    camera: HeadCameraConfig


class HeadCamera:
    """Renders the head camera of a built scene.

    Args:
        scene: the scene with the robot.
        robot_urdf: the URDF text the robot was loaded from (for the optical frame's place in the tree).
        config: image size, field of view and JPEG quality.

    Raises:
        ConfigError: the URDF has no link ``config.frame_id``.
    """

    def __init__(self, scene: Scene, robot_urdf: str, config: HeadCameraConfig | None = None) -> None:
        self.scene = scene
        self.config = config or HeadCameraConfig()
        self.tree = TfTree.from_urdf(robot_urdf)
        if self.config.frame_id not in {j.child for j in self.tree.joints}:
            raise ConfigError(f"camera.frame_id={self.config.frame_id!r}: no such link in the robot's URDF")
        self._projection = pb.computeProjectionMatrixFOV(
            self.config.vertical_fov_deg, self.config.width_px / self.config.height_px, self.config.near_m,
            self.config.far_m, physicsClientId=scene.client)

    def pose(self) -> Matrix:
        """Returns the optical frame's 4x4 pose in ``world`` now."""
        names = list(self.scene.joint_index)
        states = pb.getJointStates(self.scene.robot, [self.scene.joint_index[n] for n in names],
                                   physicsClientId=self.scene.client)
        base_p, base_q = pb.getBasePositionAndOrientation(self.scene.robot, physicsClientId=self.scene.client)
        positions = {name: float(state[0]) for name, state in zip(names, states, strict=True)}
        return self.tree.link_poses(positions, pose_matrix(base_p, base_q))[self.config.frame_id]

    def render_rgb(self) -> npt.NDArray[np.uint8]:
        """Renders the current view; returns an (height, width, 3) uint8 image."""
        pose = self.pose()
        eye = pose[:3, 3]
        target = eye + pose[:3, 2]
        up = -pose[:3, 1]
        view = pb.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist(), physicsClientId=self.scene.client)
        width, height = self.config.width_px, self.config.height_px
        _, _, rgba, _, _ = pb.getCameraImage(width, height, view, self._projection, renderer=pb.ER_TINY_RENDERER,
                                             physicsClientId=self.scene.client)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def capture(self, time_s: float) -> CameraImage:
        """Renders the current view and returns it JPEG-encoded, stamped ``time_s``."""
        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(self.render_rgb()).save(buffer, format="JPEG", quality=self.config.jpeg_quality)
        return CameraImage(time_s, self.config.frame_id, buffer.getvalue(), self.config)
