"""Kinematic replay of a twin bag in the PyBullet scene built by ``twin.sim.scene``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from architecture.events import TrialRecord
from logs.bagmeta import BagError
from logs.errors import LogsConfigError
from logs.reader import open_bag
from logs.recorder import BagRecorder
from logs.replay import ReplayConfig, _frames, _KinematicScene, replay_bag
from tests.helpers import STAND_IN_URDF, Frame, run_start
from twin.cli.main import main
from twin.sim.bullet import pb

FRAMES = 40
PERIOD_S = 1.0 / 20.0


def _joint_names() -> tuple[str, ...]:
    scene = _KinematicScene(gui=False)
    try:
        s = scene.scene
        return tuple(name for name, index in s.joint_index.items()
                     if pb.getJointInfo(s.robot, index, physicsClientId=s.client)[2] != pb.JOINT_FIXED)
    finally:
        scene.close()


def _frame(names: tuple[str, ...], k: int) -> Frame:
    angle = 0.8 * math.sin(k / FRAMES * math.pi)
    poses = {"scale": (np.array([0.5, -0.25, 0.75]), np.array([0.0, 0.0, 0.0, 1.0]))}
    if k < FRAMES // 2:  # the fruit disappears half-way (it went into a basket and the trial reset)
        poses["fruit_0"] = (np.array([0.6, 0.1 + 0.005 * k, 0.80]), np.array([0.0, 0.0, 0.0, 1.0]))
    return Frame(time_s=k * PERIOD_S, joint_names=names, joint_positions=np.full(len(names), angle), poses=poses)


@pytest.fixture(scope="module")
def twin_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, tuple[str, ...]]:
    path = tmp_path_factory.mktemp("replay") / "bag"
    names = _joint_names()
    recorder = BagRecorder(path)
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    for k in range(FRAMES):
        recorder.on_frame(_frame(names, k))
    recorder.on_run_end()
    return path, names


def test_applying_a_frame_poses_robot_fixtures_and_fruits(twin_bag: tuple[Path, tuple[str, ...]]) -> None:
    path, names = twin_bag
    frames = list(_frames(open_bag(path)))
    assert len(frames) == FRAMES
    scene = _KinematicScene(gui=False)
    try:
        s = scene.scene
        scene.apply(frames[10])
        expected = _frame(names, 10)
        for name in names[:5]:
            got = pb.getJointState(s.robot, s.joint_index[name], physicsClientId=s.client)[0]
            assert got == pytest.approx(expected.joint_positions[0])
        scale_xyz = pb.getBasePositionAndOrientation(s.fixtures["scale"], physicsClientId=s.client)[0]
        np.testing.assert_allclose(scale_xyz, expected.poses["scale"][0], atol=1e-9)
        fruit_body = scene._fruit_bodies["fruit_0"][0]
        fruit_xyz = pb.getBasePositionAndOrientation(fruit_body, physicsClientId=s.client)[0]
        np.testing.assert_allclose(fruit_xyz, expected.poses["fruit_0"][0], atol=1e-9)
        scene.apply(frames[-1])  # fruit absent from /tf: parked out of view
        assert pb.getBasePositionAndOrientation(fruit_body, physicsClientId=s.client)[0][2] < -5
    finally:
        scene.close()


def test_frames_and_gif_are_rendered_headless(twin_bag: tuple[Path, tuple[str, ...]], tmp_path: Path) -> None:
    path, _ = twin_bag
    code = main(["replay", str(path), "--frames", str(tmp_path / "frames"), "--video", str(tmp_path / "r.gif"),
                 "--fps", "5"])
    assert code == 0
    pngs = sorted((tmp_path / "frames").glob("frame_*.png"))
    # 40 frames at 20 Hz = 1.95 s of bag time; 5 rendered frames per second -> stamps 0, .2, ..., 1.8
    assert len(pngs) == 10
    first, middle = (np.asarray(Image.open(p)) for p in (pngs[0], pngs[5]))
    assert first.shape == (360, 480, 3)
    assert np.abs(first.astype(int) - middle.astype(int)).sum() > 0  # the arms moved
    with Image.open(tmp_path / "r.gif") as gif:
        assert getattr(gif, "n_frames", 1) == 10


def test_paced_replay_follows_the_recorded_timing(twin_bag: tuple[Path, tuple[str, ...]]) -> None:
    path, _ = twin_bag
    requested: list[float] = []
    summary = replay_bag(ReplayConfig(path, speed=2.0), sleep=requested.append, clock=lambda: 0.0)
    assert summary.frames_applied == FRAMES and summary.frames_rendered == 0
    # the fake clock never advances, so each frame asks to wait until its own stamp / 2 (the first is due now)
    assert requested == pytest.approx([k * PERIOD_S / 2.0 for k in range(1, FRAMES)])
    [file] = path.glob("*.mcap")  # one file of the bag replays the same
    assert replay_bag(ReplayConfig(file, speed=1000.0), sleep=lambda _: None).frames_applied == FRAMES


def test_discrete_bag_cannot_be_replayed_and_bad_options_are_refused(tmp_path: Path) -> None:
    recorder = BagRecorder(tmp_path / "bag")
    recorder.on_run_start(run_start())
    recorder.on_trial_end(TrialRecord(1, 1, 1, True))
    recorder.on_run_end()
    with pytest.raises(BagError, match="no /joint_states to replay"):
        replay_bag(ReplayConfig(tmp_path / "bag"))
    with pytest.raises(LogsConfigError, match="replay.speed=0"):
        ReplayConfig(tmp_path / "bag", speed=0)
    with pytest.raises(LogsConfigError, match="only animated GIF"):
        ReplayConfig(tmp_path / "bag", video=tmp_path / "x.mp4")


def test_a_foreign_bag_with_tiago_joint_states_replays(tmp_path: Path) -> None:
    """A bag this package did not write (no run metadata; extra joints a real TIAGo++ has) still replays."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState, Header, Time = (store.types[t] for t in (  # noqa: N806
        "sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    names = ["wheel_left_joint", "arm_left_2_joint", "head_2_joint"]
    with Writer(tmp_path / "robot", version=8) as writer:
        conn = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for k in range(5):
            msg = JointState(header=Header(stamp=Time(sec=k, nanosec=0), frame_id=""), name=names,
                             position=np.array([3.0, 0.1 * k, -0.2]), velocity=np.zeros(3), effort=np.zeros(3))
            writer.write(conn, k * 10**9, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
    with pytest.raises(BagError, match="not an e-MDB bag"):
        open_bag(tmp_path / "robot")
    summary = replay_bag(ReplayConfig(tmp_path / "robot", speed=1000.0), sleep=lambda _: None)
    assert summary.frames_applied == 5 and summary.bag_duration_s == pytest.approx(4.0)


def test_replayed_fruits_take_their_recorded_shape_and_size(tmp_path: Path) -> None:
    from logs.attach import twin_scene_model
    from twin.sim.config import TwinConfig
    from twin.sim.scene import fruit_spec

    class _World:
        twin_config = TwinConfig()

    banana = fruit_spec("cylinder", 0.062, 900.0)
    recorder = BagRecorder(tmp_path / "bag")
    recorder.use_simulated_clock(STAND_IN_URDF, twin_scene_model(_World()))
    recorder.on_run_start(run_start("twin"))
    for k in range(3):
        poses = {"fruit_0": (np.array([0.6, 0.1, 0.8]), np.array([0.0, 0.0, 0.0, 1.0]))}
        recorder.on_frame(Frame(time_s=k * PERIOD_S, joint_names=(), joint_positions=np.zeros(0), poses=poses,
                                fruits={"fruit_0": (5, banana)}))
    recorder.on_run_end()
    scene = _KinematicScene(gui=False)
    try:
        for frame in _frames(open_bag(tmp_path / "bag")):
            scene.apply(frame)
        body, spec = scene._fruit_bodies["fruit_0"]
        assert spec.shape == "cylinder" and spec.size_m == pytest.approx(0.062)
        [visual] = pb.getVisualShapeData(body, physicsClientId=scene.scene.client)
        assert visual[2] == pb.GEOM_CYLINDER
        assert visual[3][0] == pytest.approx(banana.height_m) and visual[3][1] == pytest.approx(0.031)
    finally:
        scene.close()
