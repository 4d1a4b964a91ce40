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
    summary = replay_bag(ReplayConfig(path, speed=2.0), sleep=requested.append)
    assert summary.frames_applied == FRAMES and summary.frames_rendered == 0
    # the last frame is due at 1.95 s / 2; the fake sleep never waits, so the last request is nearly all of it
    assert max(requested) == pytest.approx((FRAMES - 1) * PERIOD_S / 2.0, abs=0.5)
    assert requested == sorted(requested)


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
