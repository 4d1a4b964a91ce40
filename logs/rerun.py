"""Re-execute a bag's recorded policy sequence on a fresh world and report where the outcomes differ.

The world is built by ``twin.env.factory.make_world`` from the recorded world config with a generator made from the
recorded seed, and driven as the agent drives it (``architecture/agent.py``): ``set_iteration(0)`` and a reset,
then per iteration ``set_iteration(k)`` and ``execute(policy)`` for task policies (intrinsic policies do not touch
the world), and a reset after each recorded trial end.

Limit: during the run the agent drew from the same generator as the world (policy selection, novelty), so a fresh
world draws different resets from the first reset after the agent's first draw on; the report shows each trial
whose start percept differs from the recorded one, and every policy whose success or percept differs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from architecture.world_api import WorldLike
from logs import topics
from logs.bagmeta import BagError
from logs.errors import check_int, check_number
from logs.reader import iter_messages, open_bag


@dataclass(frozen=True)
class RerunConfig:
    """What ``emdb replay --on WORLD`` re-executes.

    Attributes:
        bag: the bag folder.
        world: world to re-execute on (a ``twin.env.factory`` name).
        percept_tolerance: a percept differs when some channel differs by more than this.
        max_iterations: re-execute at most this many iterations (None: all).
    """

    bag: Path
    world: str = "twin"
    percept_tolerance: float = 1e-6
    max_iterations: int | None = None

    def __post_init__(self) -> None:
        check_number("rerun.percept_tolerance", self.percept_tolerance, 0, finite=False)
        check_int("rerun.max_iterations", self.max_iterations, 1, none_allowed=True)


@dataclass(frozen=True)
class OutcomeDifference:
    """One iteration whose re-executed outcome differs from the recorded one.

    Attributes:
        iteration: global iteration.
        trial: its trial.
        policy: the recorded policy.
        recorded_success: success in the bag.
        replayed_success: success on the fresh world.
        percept_error: largest absolute difference of the percept after the policy.
    """

    iteration: int
    trial: int
    policy: str
    recorded_success: bool
    replayed_success: bool
    percept_error: float


@dataclass(frozen=True)
class RerunReport:
    """Where a re-execution departed from the recording.

    Attributes:
        world: the world re-executed on.
        iterations: iterations compared.
        executed: task policies executed on the world.
        differences: iterations whose success or percept differed.
        diverged_trials: trials whose starting percept already differed (a different scene was drawn).
    """

    world: str
    iterations: int
    executed: int
    differences: tuple[OutcomeDifference, ...]
    diverged_trials: tuple[int, ...]

    def describe(self) -> str:
        """Returns the text ``emdb replay --on`` prints."""
        success = sum(d.recorded_success != d.replayed_success for d in self.differences)
        lines = [f"re-executed {self.executed} task policies of {self.iterations} recorded iterations on "
                 f"world {self.world!r}",
                 f"{len(self.differences)} iterations differ ({success} in success), "
                 f"{len(self.diverged_trials)} trials start from a different scene"]
        if self.diverged_trials:
            lines.append("trials starting differently: " + ", ".join(map(str, self.diverged_trials[:20]))
                         + (" ..." if len(self.diverged_trials) > 20 else ""))
        for diff in self.differences[:20]:
            lines.append(f"  iteration {diff.iteration} (trial {diff.trial}) {diff.policy}: success "
                         f"{diff.recorded_success} -> {diff.replayed_success}, percept error "
                         f"{diff.percept_error:.3g}")
        if len(self.differences) > 20:
            lines.append(f"  ... and {len(self.differences) - 20} more")
        return "\n".join(lines)


@dataclass
class _Step:
    iteration: int
    trial: int
    policy: str = ""
    success: bool = False
    before: Any = None
    after: Any = None


def _recorded_steps(bag: Path) -> tuple[list[_Step], set[int]]:
    steps: dict[int, _Step] = {}
    trial_end_iterations: set[int] = set()
    for message in iter_messages(bag, [topics.POLICY_TOPIC, topics.PERCEPT_TOPIC, topics.TRIAL_END_TOPIC]):
        msg = message.msg
        if message.topic == topics.TRIAL_END_TOPIC:
            trial_end_iterations.add(msg.iteration)
            continue
        step = steps.setdefault(msg.iteration, _Step(msg.iteration, msg.trial))
        if message.topic == topics.POLICY_TOPIC:
            step.policy, step.success = msg.policy, bool(msg.success)
        else:
            step.before, step.after = msg.before.copy(), msg.after.copy()
    ordered = [steps[k] for k in sorted(steps)]
    if not ordered:
        raise BagError(f"{bag}: no {topics.POLICY_TOPIC} messages to re-execute")
    return ordered, trial_end_iterations


def _world_config(config: dict[str, Any]) -> Any:
    from twin.world.config import WorldConfig

    data = config.get("world_config") or {}
    return WorldConfig.from_dict(data) if data else WorldConfig()


def _error(a: Any, b: Any) -> float:
    if a is None or b is None or len(a) != len(b):
        return float("inf")
    return float(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


#: Builds a world from its name, its config and the run's generator (``twin.env.factory.make_world``, handed in by
#: the CLI: ``logs`` does not import the world factory's layer).
WorldFactory = Callable[[str, Any, np.random.Generator], WorldLike]


def rerun_on_world(config: RerunConfig, make_world: WorldFactory) -> RerunReport:
    """Re-executes the recorded policies on a fresh ``config.world`` (built by ``make_world``) seeded as recorded.

    Raises:
        BagError: the bag cannot be read or records no policies.
        TwinError: ``make_world`` does not know the world name.
    """
    info = open_bag(config.bag)
    meta = info.metadata
    steps, trial_ends = _recorded_steps(config.bag)
    if config.max_iterations is not None:
        steps = steps[:config.max_iterations]
    world = make_world(config.world, _world_config(meta.config), np.random.default_rng(meta.seed))
    task_policies = set(meta.policy_names)
    differences: list[OutcomeDifference] = []
    diverged: list[int] = []
    executed = 0
    try:
        world.set_iteration(0)
        observation = world.reset()
        new_trial = True
        for step in steps:
            if new_trial and _error(observation.percept, step.before) > config.percept_tolerance:
                diverged.append(step.trial)
            new_trial = False
            world.set_iteration(step.iteration)
            success = step.success
            if step.policy in task_policies:
                observation = world.execute(step.policy)
                success = bool(observation.info.get("success", True))
                executed += 1
            error = _error(observation.percept, step.after)
            if success != step.success or error > config.percept_tolerance:
                differences.append(OutcomeDifference(step.iteration, step.trial, step.policy, step.success,
                                                     success, error))
            if step.iteration in trial_ends:
                observation = world.reset()
                new_trial = True
    finally:
        world.close()
    return RerunReport(config.world, len(steps), executed, tuple(differences), tuple(diverged))

