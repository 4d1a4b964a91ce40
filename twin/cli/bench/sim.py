"""Benchmarks of the twin (called by ``emdb bench --twin``): skill speed, IK solvers, classification trials.

Every function builds its own headless world from a seed and returns plain numbers; nothing is asserted here.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from skills.geometry import side_of
from skills.ik import DOWN, IkSettings, IkSolution, IkSolver, IkTarget, solve_dls, solve_pink
from skills.kinematics import ChainModel, Side, Vector, chain_joint_names
from skills.motion import ready_configuration
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.world.config import WorldConfig
from twin.world.scripted import ScriptedClassifier
from twin.world.task import Stage, iteration_for_stage

DEFAULT_IK_SETTINGS = IkSettings()


def _quiet_world(seed: int, ik_solver: str = "dls") -> EmbodiedWorld:
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(seed), TwinConfig(echo_speech=False,
                                                                                  ik_solver=ik_solver))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world.config))
    return world


def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0}
    array = np.asarray(values)
    return {"n": int(array.size), "median": float(np.median(array)), "p95": float(np.percentile(array, 95)),
            "max": float(array.max()), "mean": float(array.mean())}


@dataclass
class ClassificationBench:
    """Scripted classification trials on the twin.

    Attributes:
        trials: trials run.
        classified: trials that ended with a correct classification.
        trial_wall_s: wall time per trial (reset included).
        real_time_factor: simulated seconds / wall seconds over all skills and resets.
        skill_wall_s: wall time per skill execution, by policy.
        skill_sim_s: simulated time per skill execution, by policy.
        skill_success: successes / executions, by policy.
        failures: failure reasons with counts.
    """

    trials: int = 0
    classified: int = 0
    trial_wall_s: list[float] = field(default_factory=list)
    real_time_factor: float = 0.0
    skill_wall_s: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    skill_sim_s: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    skill_success: dict[str, list[int]] = field(default_factory=lambda: defaultdict(lambda: [0, 0]))
    failures: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    ik_solve_ms: list[float] = field(default_factory=list)

    @property
    def skill_real_time_factor(self) -> float:
        """Simulated / wall seconds over skill executions only (resets excluded)."""
        wall = sum(sum(v) for v in self.skill_wall_s.values())
        return sum(sum(v) for v in self.skill_sim_s.values()) / wall if wall > 0 else 0.0

    def summary(self) -> dict[str, Any]:
        """Medians and rates as plain values."""
        return {
            "trials": self.trials, "classified": self.classified, "real_time_factor": self.real_time_factor,
            "skill_real_time_factor": self.skill_real_time_factor,
            "trial_wall_s": _stats(self.trial_wall_s),
            "skills": {name: {"wall_s": _stats(self.skill_wall_s[name]), "sim_s": _stats(self.skill_sim_s[name]),
                              "success": f"{ok}/{n}"} for name, (ok, n) in sorted(self.skill_success.items())},
            "ik_solve_ms": _stats(self.ik_solve_ms),
            "failures": dict(sorted(self.failures.items(), key=lambda item: -item[1])),
        }


def bench_classification(trials: int = 20, seed: int = 0, max_steps: int = 20,
                         ik_solver: str = "dls") -> ClassificationBench:
    """Runs ``trials`` trials of :class:`twin.world.scripted.ScriptedClassifier` on the twin in the classify stage."""
    world = _quiet_world(seed, ik_solver)
    agent = ScriptedClassifier()
    bench = ClassificationBench()
    def timed(solver: IkSolver) -> IkSolver:
        def timed_solver(chain: ChainModel, seed: Vector, target: IkTarget,
                         settings: IkSettings = DEFAULT_IK_SETTINGS) -> IkSolution:
            solution = solver(chain, seed, target, settings)
            bench.ik_solve_ms.append(solution.solve_time_s * 1000.0)
            return solution
        return timed_solver

    context = world.context
    context.solver = timed(context.solver)
    if context.fallback_solver is not None:
        context.fallback_solver = timed(context.fallback_solver)
    total_wall = 0.0
    total_sim = 0.0
    try:
        for _ in range(trials):
            start_wall, start_sim = time.perf_counter(), world.driver.time_s()
            observation = world.reset()
            agent.reset()
            for _ in range(max_steps):
                policy = agent.act(observation)
                wall = time.perf_counter()
                sim = world.driver.time_s()
                observation = world.execute(policy)
                bench.skill_wall_s[policy].append(time.perf_counter() - wall)
                bench.skill_sim_s[policy].append(world.driver.time_s() - sim)
                counts = bench.skill_success[policy]
                counts[1] += 1
                if observation.info["success"]:
                    counts[0] += 1
                else:
                    bench.failures[f"{policy}: {observation.info['reason'][:70]}"] += 1
                if observation.sensors["classify"] >= 1.0:
                    bench.classified += 1
                    break
            bench.trials += 1
            trial_wall = time.perf_counter() - start_wall
            bench.trial_wall_s.append(trial_wall)
            total_wall += trial_wall
            total_sim += world.driver.time_s() - start_sim
    finally:
        world.close()
    bench.real_time_factor = total_sim / total_wall if total_wall > 0 else 0.0
    return bench


@dataclass(frozen=True)
class IkBench:
    """IK solvers on one shared target set.

    Attributes:
        solver: solver name.
        targets: number of targets.
        success_rate: fraction solved within tolerance.
        solve_ms: solve-time statistics (all targets), milliseconds.
        table_collisions: solved targets whose configuration hits the table or a fixture (collision check).
    """

    solver: str
    targets: int
    success_rate: float
    solve_ms: dict[str, float]
    table_collisions: int

    def as_dict(self) -> dict[str, Any]:
        """The fields as plain values."""
        return asdict(self)


def ik_targets(count: int, seed: int) -> list[tuple[Side, np.ndarray]]:
    """Top-down fingertip targets over the twin's work areas (collection, scale, centre, baskets): (side, xyz)."""
    generator = np.random.default_rng(seed)
    layout = TwinConfig().layout
    targets: list[tuple[Side, np.ndarray]] = []
    for _ in range(count):
        distance = generator.uniform(0.40, layout.collection_distance_m[1])
        angle = generator.uniform(-1.2, 1.2)
        xy = (distance * np.cos(angle), distance * np.sin(angle))
        z = generator.uniform(layout.table_height_m + 0.04, 0.93)
        targets.append((side_of(float(xy[1])), np.array([xy[0], xy[1], z])))
    return targets


def bench_ik(count: int = 300, seed: int = 0) -> list[IkBench]:
    """Solves the same targets with DLS and pin-pink from the parking pose and collision-checks the solutions."""
    world = _quiet_world(seed)
    results = []
    try:
        context = world.context
        targets = ik_targets(count, seed)
        for name, solver in (("dls", solve_dls), ("pink", solve_pink)):
            times, solved, collisions = [], 0, 0
            for side, position in targets:
                chain = context.kinematics.chains[side]
                solution = solver(chain, ready_configuration(context, side), IkTarget(position, DOWN),
                                  context.ik_settings)
                times.append(solution.solve_time_s * 1000.0)
                if solution.success:
                    solved += 1
                    if world.driver.check_collision(chain_joint_names(side), solution.q):
                        collisions += 1
            results.append(IkBench(name, count, solved / count, _stats(times), collisions))
    finally:
        world.close()
    return results


def run_twin_benchmarks(trials: int = 20, ik_target_count: int = 300, seed: int = 0) -> dict[str, Any]:
    """All twin benchmarks as one JSON-friendly dict (the entry point for ``emdb bench --twin``).

    Keys: ``ik`` (DLS vs pin-pink on shared targets), ``classification`` (scripted trials with the default solver:
    trial wall time, real-time factor, wall and simulated time per skill, IK solve time inside skills).
    """
    return {"ik": [result.as_dict() for result in bench_ik(ik_target_count, seed)],
            "classification": bench_classification(trials, seed).summary()}
