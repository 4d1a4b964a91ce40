"""Benchmarks of bag recording (called by ``emdb bench``): overhead on runs and bag size per simulated minute.

The recorder's own time is measured directly (every observer and frame-listener call is timed), so the
overhead does not depend on run-to-run noise of the machine: ``overhead = recorder time / time of the run without
the recorder``. On the twin the real-time factor drops by ``1 - 1 / (1 + overhead)`` (target <= 25 %).
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from logs.recorder import BagRecorder, RecorderConfig


@dataclass(frozen=True)
class RecordingBench:
    """What recording cost on one run.

    Attributes:
        name: the benchmark.
        run_wall_s: wall time of the whole run, recorder included.
        recorder_wall_s: wall time spent inside the recorder.
        sim_s: bag time covered (simulated seconds on the twin, synthetic seconds on the discrete world).
        bag_bytes: size of the storage files.
        messages: messages written.
        timed_run: False when no run was timed (``run_wall_s`` is the recorder's time alone).
    """

    name: str
    run_wall_s: float
    recorder_wall_s: float
    sim_s: float
    bag_bytes: int
    messages: int
    timed_run: bool = True

    @property
    def overhead(self) -> float:
        """Recorder time relative to the run without it."""
        return self.recorder_wall_s / max(1e-12, self.run_wall_s - self.recorder_wall_s)

    @property
    def rtf_drop(self) -> float:
        """Fraction by which the real-time factor drops when recording (target <= 0.25 on the twin)."""
        return 1.0 - 1.0 / (1.0 + self.overhead)

    @property
    def mb_per_sim_minute(self) -> float:
        """Bag megabytes (1e6 bytes) per minute of bag time."""
        return self.bag_bytes / 1e6 / max(1e-12, self.sim_s / 60.0)

    def __str__(self) -> str:
        cost = (f"run {self.run_wall_s:.2f} s, recorder {self.recorder_wall_s:.3f} s (overhead "
                f"{100 * self.overhead:.1f} %, RTF drop {100 * self.rtf_drop:.1f} %)" if self.timed_run
                else f"recorder {self.recorder_wall_s:.3f} s")
        return (f"{self.name}: {cost}, "
                f"{self.messages} messages, {self.bag_bytes / 1e6:.3f} MB over {self.sim_s:.1f} s of bag time "
                f"= {self.mb_per_sim_minute:.3f} MB per simulated minute")


class _Timed:
    """Wraps a recorder and adds up the wall time of every call into it."""

    def __init__(self, recorder: BagRecorder) -> None:
        self.recorder = recorder
        self.elapsed_s = 0.0

    @contextmanager
    def _timing(self) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.elapsed_s += time.perf_counter() - start

    def on_run_start(self, start: Any) -> None:
        with self._timing():
            self.recorder.on_run_start(start)

    def on_iteration(self, record: Any) -> None:
        with self._timing():
            self.recorder.on_iteration(record)

    def on_trial_end(self, record: Any) -> None:
        with self._timing():
            self.recorder.on_trial_end(record)

    def on_memory_event(self, event: Any) -> None:
        with self._timing():
            self.recorder.on_memory_event(event)

    def on_run_end(self) -> None:
        with self._timing():
            self.recorder.on_run_end()

    def on_frame(self, frame: Any) -> None:
        with self._timing():
            self.recorder.on_frame(frame)

    def on_camera_step(self, camera: Any, time_s: float) -> None:
        """Renders, encodes and records one head-camera image (all of it timed: it is a cost of recording)."""
        with self._timing():
            self.recorder.on_image(camera.capture(time_s))


def _bag_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.suffix in {".mcap", ".db3"})


def _sim_s(path: Path) -> float:
    from logs.reader import open_bag

    return open_bag(path).duration_s


def bench_discrete_recording(trials: int = 100, seed: int = 0, storage: str = "mcap") -> RecordingBench:
    """Runs the architecture on the discrete world for ``trials`` trials with a recorder and times the recorder."""
    from architecture.run import RunConfig, run, run_rng
    from twin.env.factory import make_world
    from twin.world.config import WorldConfig

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        config = RunConfig(seed=seed, trials=trials, out_dir=str(folder / "run"),
                           world_config=WorldConfig().to_dict())
        rng = run_rng(seed)
        world = make_world("discrete", WorldConfig(), rng)
        timed = _Timed(BagRecorder(folder / "bag", RecorderConfig(storage=storage)))
        start = time.perf_counter()
        run(config, world, [timed], rng=rng)
        wall = time.perf_counter() - start
        world.close()
        return RecordingBench(f"discrete run, {trials} trials, {storage}", wall, timed.elapsed_s,
                              _sim_s(folder / "bag"), _bag_bytes(folder / "bag"),
                              timed.recorder.message_count)


def bench_twin_recording(trials: int = 2, seed: int = 0, world_name: str = "twin",
                         config: RecorderConfig | None = None) -> RecordingBench:
    """Runs the architecture on the PyBullet twin with a recorder attached to its frames; times the recorder."""
    from architecture.run import RunConfig, run, run_rng
    from logs.attach import FrameSource, attach_to_twin
    from twin.env.factory import make_world
    from twin.sim.camera import HeadCamera
    from twin.sim.embodied import EmbodiedWorld
    from twin.sim.robot_model import prepared_robot_urdf
    from twin.world.config import WorldConfig

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        run_config = RunConfig(seed=seed, trials=trials, out_dir=str(folder / "run"),
                               world=world_name, world_config=WorldConfig().to_dict())
        rng = run_rng(seed)
        world = make_world(world_name, WorldConfig(), rng)
        if not isinstance(world, FrameSource) or not isinstance(world, EmbodiedWorld):
            raise TypeError(f"world {world_name!r} reports no physics frames")
        recorder = BagRecorder(folder / "bag", config)
        timed = _Timed(recorder)
        attach_to_twin(recorder, world, timed.on_frame, camera=False)
        if recorder.config.camera_rate_hz > 0:
            head = HeadCamera(world.scene, prepared_robot_urdf().read_text(encoding="utf-8"))
            world.driver.add_step_listener(lambda time_s: timed.on_camera_step(head, time_s),
                                           recorder.config.camera_rate_hz)
        start = time.perf_counter()
        run(run_config, world, [timed], rng=rng)
        wall = time.perf_counter() - start
        world.close()
        return RecordingBench(f"twin run, {trials} trials, {recorder.config.storage}, "
                              f"{recorder.config.joint_rate_hz:g} Hz frames, camera "
                              f"{recorder.config.camera_rate_hz:g} Hz", wall, timed.elapsed_s,
                              _sim_s(folder / "bag"), _bag_bytes(folder / "bag"), recorder.message_count)


def bench_frame_recording(seconds: float = 60.0, rate_hz: float = 30.0, fruits: int = 3,
                          storage: str = "mcap") -> RecordingBench:
    """Records ``seconds`` of synthetic smooth twin frames (the real robot's joints and links) without physics.

    The frame has the twin's 17 joints and one pose per robot link, fixture and fruit; ``run_wall_s`` is the
    recorder time alone, so :attr:`RecordingBench.overhead` is not meaningful here: divide ``recorder_wall_s`` by
    the twin's own wall time for the same simulated time.
    """
    from architecture.events import RunStart
    from twin.sim import scene as twin_scene
    from twin.sim.bullet import pb
    from twin.sim.config import TwinConfig

    scene = twin_scene.build_scene(TwinConfig())
    try:
        joints = tuple(name for name, index in scene.joint_index.items()
                       if pb.getJointInfo(scene.robot, index, physicsClientId=scene.client)[2] != pb.JOINT_FIXED)
        links = tuple(pb.getJointInfo(scene.robot, i, physicsClientId=scene.client)[12].decode()
                      for i in range(pb.getNumJoints(scene.robot, physicsClientId=scene.client)))
    finally:
        pb.disconnect(physicsClientId=scene.client)
    bodies = (*links, *scene.fixtures, *(f"fruit_{i}" for i in range(fruits)))
    frame_count = int(math.floor(seconds * rate_hz))
    rng = np.random.default_rng(0)
    phases = rng.uniform(0, 2 * np.pi, size=(len(bodies), 3))

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bag"
        recorder = BagRecorder(path, RecorderConfig(storage=storage, joint_rate_hz=rate_hz))
        recorder.use_simulated_clock(twin_scene.robot_description())
        recorder.on_run_start(RunStart("bench", 0, {}, "twin", (), ()))
        frames = []
        for k in range(frame_count):
            t = k / rate_hz
            positions = 0.5 * np.sin(0.7 * t + np.arange(len(joints)))
            xyz = 0.5 * np.sin(0.3 * t + phases)
            poses = {name: (xyz[i], np.array([0.0, 0.0, math.sin(t / 4), math.cos(t / 4)]))
                     for i, name in enumerate(bodies)}
            frames.append(twin_scene.SceneFrame(t, joints, positions, poses))
        start = time.perf_counter()
        for frame in frames:
            recorder.on_frame(frame)
        recorder.on_run_end()
        elapsed = time.perf_counter() - start
        return RecordingBench(f"synthetic twin frames, {len(joints)} joints + {len(bodies)} poses at "
                              f"{rate_hz:g} Hz, {storage}", elapsed, elapsed, frame_count / rate_hz,
                              _bag_bytes(path), recorder.message_count, timed_run=False)
