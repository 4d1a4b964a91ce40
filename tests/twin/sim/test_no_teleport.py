"""No robot teleports: over every ``/joint_states`` step of a recorded twin run, resets and recoveries included,
every joint moves within its URDF velocity limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from logs.reader import iter_messages
from skills.wire.urdf_limits import urdf_joint_limits
from twin.cli.main import main
from twin.sim.scene import robot_description

pytestmark = pytest.mark.slow

TRIALS = 3
#: Largest allowed ratio of a joint's speed between two recorded states to its URDF velocity limit.
MAX_SPEED_RATIO = 1.0


def test_every_joint_states_step_of_a_run_stays_within_the_velocity_limits(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    assert main(["run", "--world", "twin", "--condition", "baseline", "--seed", "0", "--trials", str(TRIALS),
                 "--no-progress", "--out", str(tmp_path / "run"), "--bag", str(bag), "--camera-rate", "0"]) == 0
    states = [m.msg for m in iter_messages(bag, ["/joint_states"])]
    assert len(states) > 100
    names = list(states[0].name)
    limits = urdf_joint_limits(robot_description(), names).velocity
    times = np.array([s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in states])
    positions = np.array([s.position for s in states])
    steps = np.diff(times)
    assert np.all(steps > 0)
    ratio = np.abs(np.diff(positions, axis=0)) / steps[:, None] / limits[None, :]
    worst_step, worst_joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    assert ratio.max() <= MAX_SPEED_RATIO, (
        f"{names[worst_joint]} at {times[worst_step + 1]:.3f} s moved at {ratio.max():.2f} x its velocity limit")
