"""Wiring a :class:`~logs.recorder.BagRecorder` to a run: as observer, and to the twin's physics frames."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from logs.recorder import BagRecorder, RecorderConfig


@runtime_checkable
class FrameSource(Protocol):
    """A world that reports physics frames (``twin.sim.embodied.EmbodiedWorld``, docs/contracts.md)."""

    def add_frame_listener(self, listener: Callable[[Any], None], rate_hz: float) -> None: ...


def attach_to_twin(recorder: BagRecorder, world: FrameSource) -> None:
    """Records ``world``'s frames at ``recorder.config.joint_rate_hz`` on the simulated clock, with the robot's URDF."""
    from twin.sim.scene import robot_description  # imports pybullet; only twin runs need it

    recorder.use_simulated_clock(robot_description())
    world.add_frame_listener(recorder.on_frame, recorder.config.joint_rate_hz)


def recorder_for(path: Path | str, world: object, config: RecorderConfig | None = None) -> BagRecorder:
    """Returns a recorder for a run on ``world``; a world with physics frames gets them recorded too."""
    recorder = BagRecorder(path, config)
    if isinstance(world, FrameSource):
        attach_to_twin(recorder, world)
    return recorder
