"""The head camera renders from the URDF's optical frame with the intrinsics its CameraInfo states."""

from __future__ import annotations

import numpy as np
import pytest

from twin.errors import ConfigError
from twin.sim.bullet import pb
from twin.sim.camera import HeadCamera, HeadCameraConfig
from twin.sim.config import TwinConfig
from twin.sim.robot_model import prepared_robot_urdf
from twin.sim.scene import build_scene

pytestmark = pytest.mark.slow


def test_a_projected_scene_point_lands_on_its_pixel() -> None:
    scene = build_scene(TwinConfig())
    try:
        urdf = prepared_robot_urdf().read_text(encoding="utf-8")
        camera = HeadCamera(scene, urdf, HeadCameraConfig(width_px=160, height_px=120))
        forward = camera.pose()
        assert forward[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-6)  # head at 0: optical z looks ahead
        pb.resetJointState(scene.robot, scene.joint_index["head_2_joint"], -0.8, physicsClientId=scene.client)
        pose = camera.pose()
        assert pose[2, 2] < -0.5  # tilted down
        image = camera.render_rgb()
        assert image.shape == (120, 160, 3) and image.std() > 10
        # the button cap's top centre, projected with the pinhole model of CameraInfo
        (bx, by), top_z = scene.fixture_xy_m["button"], scene.button_top_z_m
        point = np.linalg.inv(pose) @ np.array([bx, by, top_z - 0.002, 1.0])
        config = camera.config
        u = config.focal_px * point[0] / point[2] + config.width_px / 2
        v = config.focal_px * point[1] / point[2] + config.height_px / 2
        assert 0 <= u < config.width_px and 0 <= v < config.height_px
        r, g, b = image[int(v), int(u)].astype(int)
        assert r > 120 and r > 2 * g and r > 2 * b, (u, v, (r, g, b))  # the red cap
    finally:
        pb.disconnect(physicsClientId=scene.client)


def test_camera_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="camera.width_px"):
        HeadCameraConfig(width_px=4)
    with pytest.raises(ConfigError, match="camera.far_m"):
        HeadCameraConfig(near_m=1.0, far_m=0.5)
