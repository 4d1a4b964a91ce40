"""Peak joint velocity and effort of the eight skills on the twin against the URDF limits.

Velocities are finite differences of the measured positions over each physics step (the joint-state velocity
PyBullet reports for the torso was measured at about half the real rate); efforts are the applied motor torques.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.world.config import WorldConfig
from twin.world.task import Stage, iteration_for_stage

#: A policy sequence that meets every policy's precondition on most layouts (all eight policies): discard follows a
#: test, so the active scale allows it whichever hand picked.
SEQUENCE: tuple[str, ...] = ("ask_nicely", "pick_fruit", "change_hands", "place_fruit", "pick_fruit", "test_fruit",
                             "accept_fruit", "pick_fruit", "test_fruit", "discard_fruit", "pick_fruit",
                             "discard_fruit", "accept_fruit", "press_button")


@dataclass
class LimitsBench:
    """Per policy: executions (precondition held), successes, simulated seconds and peak ratios to the limits."""

    executed: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    succeeded: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    sim_s: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    velocity_ratio: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    effort_ratio: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    worst_joint: dict[str, str] = field(default_factory=dict)


def bench_limits(seeds: tuple[int, ...] = (0, 1, 2)) -> LimitsBench:
    """Runs :data:`SEQUENCE` on each seed's layout (classify stage) and records the peaks per policy."""
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(seeds[0]), TwinConfig(echo_speech=False))
    driver = world.driver
    names = driver.joint_names
    limits = driver.joint_limits(names)
    bench = LimitsBench()
    probe: dict[str, object] = {"q": None, "t": None, "policy": ""}
    peaks_v = np.zeros(len(names))
    peaks_e = np.zeros(len(names))

    def listen(time_s: float) -> None:
        state = driver.joint_state(names)
        if probe["q"] is not None and time_s > float(probe["t"]):  # type: ignore[arg-type]
            velocity = np.abs(state.positions - probe["q"]) / (time_s - float(probe["t"]))  # type: ignore[operator, arg-type]
            np.maximum(peaks_v, velocity, out=peaks_v)
        np.maximum(peaks_e, np.abs(state.efforts), out=peaks_e)
        probe["q"], probe["t"] = state.positions, time_s

    try:
        world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world.config))
        driver.add_step_listener(listen, 1.0 / world.twin_config.time_step_s)
        for seed in seeds:
            world.reset(seed)
            for policy in SEQUENCE:
                peaks_v[:] = 0.0
                peaks_e[:] = 0.0
                probe["q"] = None
                start = driver.time_s()
                observation = world.execute(policy)
                if world.last_skill is None:
                    continue  # a precondition failed: nothing moved
                bench.executed[policy] += 1
                bench.succeeded[policy] += int(bool(observation.info["success"]))
                bench.sim_s[policy].append(driver.time_s() - start)
                ratio_v, ratio_e = peaks_v / limits.velocity, peaks_e / limits.effort
                if ratio_v.max() > bench.velocity_ratio[policy]:
                    bench.velocity_ratio[policy] = float(ratio_v.max())
                    bench.worst_joint[policy] = names[int(np.argmax(ratio_v))]
                bench.effort_ratio[policy] = max(bench.effort_ratio[policy], float(ratio_e.max()))
    finally:
        world.close()
    return bench
