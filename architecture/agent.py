"""The e-MDB cycle: one iteration in the reference order (``reference-architecture.md`` section 5, steps 1-13).

perceive -> activations -> softmax selection -> execute (novelty runs its queued policy; intrinsic policies only
change the memory but use up the iteration) -> perceive -> rewards of the goals active before the action and
of unlinked active drives -> points/anti-points -> at most one node creation -> trial end -> no-change filter.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from architecture.activation import ActivationPlan, compute_activations
from architecture.bootstrap import EFFECTANCE_NAMES, EXTERNAL_NAMES, NOVELTY_NAMES, PROSPECTION_NAMES
from architecture.config import ConditionConfig
from architecture.drives import Drive, ExponentialDrive
from architecture.effectance import TOP_DOWN, ExternalEffectance, InternalEffectance, make_external, make_internal
from architecture.events import GOAL_LEARNED, LINK_CREATED, NODE_CREATED, IterationFacts, MemoryEvent
from architecture.goals import Goal, LearnedSpaceGoal, RewardContext
from architecture.learning import Sample, add_policy_points, create_nodes
from architecture.memory import LongTermMemory
from architecture.nodes import EFFECTANCE, EXTERNAL_EFFECT, NOVELTY, PROSPECTION, TASK, Need, PNode, Policy
from architecture.novelty import NoveltyQueue
from architecture.prospection import BOTTOM_UP, Prospection
from architecture.selection import select_policy
from architecture.store_api import ClassStore
from architecture.world_api import ObservationLike, WorldLike

Percept = npt.NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class StepResult(IterationFacts):
    """What one iteration did, as the runner needs it (it turns it into records and files).

    Attributes:
        selected: the policy chosen by the softmax (``policy`` is the one run: novelty reports the task policy).
        activations: the snapshot taken before the action.
        samples: points and anti-points added in step 9.
        events: memory events of the iteration.
        trial_ended: a trial ended at this iteration. finished: it ended on the terminal mission.
    """

    selected: str
    activations: dict[str, float]
    samples: list[Sample] = field(default_factory=list)
    events: list[MemoryEvent] = field(default_factory=list)
    trial_ended: bool = False
    finished: bool = False


class Agent:
    """The mind: long-term memory, perceptual classes, motivations and the loop counters.

    Args:
        condition: the experimental condition.
        memory: the long-term memory (from :func:`architecture.bootstrap.build_memory` or a checkpoint).
        store: the perceptual classes.
        rng: the run's single generator (selection, novelty shuffles; the world and store share it).
    """

    def __init__(self, condition: ConditionConfig, memory: LongTermMemory, store: ClassStore,
                 rng: np.random.Generator) -> None:
        self.condition = condition
        self.memory = memory
        self.store = store
        self.rng = rng
        learning = condition.learning
        self.threshold = learning.activity_threshold
        excluded = set(condition.novelty.exclude) | {NOVELTY_NAMES[1]}
        self.novelty = NoveltyQueue(tuple(p for p in condition.task_policies if p not in excluded))
        self.external: ExternalEffectance | None = make_external(condition)
        self.internal: InternalEffectance | None = make_internal(condition)
        self.prospection = Prospection(condition.prospection) if condition.prospection.enabled else None
        self._activation_plan: ActivationPlan | None = None
        self.iteration = 0
        self.trial = 0
        self.iteration_in_trial = 0
        self.goals_from_drives = 0
        self.perception: Percept = np.zeros(len(condition.percept_fields))
        self.sensors: dict[str, float] = {}
        self.policies_to_test: list[str] = self.policy_names()
        self.learned_goals: list[str] = []

    # ------------------------------------------------------------------ helpers
    def policy_names(self) -> list[str]:
        """All policies in memory order (task policies first)."""
        return [p.name for p in self.memory.of_type(Policy)]

    def _changed(self, a: Percept, b: Percept) -> bool:
        """Whether any component of the percepts differs by more than the change tolerance (Python floats: the
        same IEEE subtraction and comparison as numpy's, without its per-call cost on a 10-value vector)."""
        tolerance = self.condition.learning.change_tolerance
        return any(abs(x - y) > tolerance for x, y in zip(a.tolist(), b.tolist(), strict=True))

    def _observe_sensors(self, observation: ObservationLike, *, initial: bool = False) -> None:
        """Feeds the reward sensors to the mission drives; a changed evaluation sets the goals' drive flags."""
        self.perception = np.array(observation.percept, dtype=np.float64)
        self.sensors = {k: float(v) for k, v in observation.sensors.items()}
        for drive in self.memory.of_type(ExponentialDrive):
            change = drive.observe(self.sensors[drive.sensor], initial=initial)
            if change:
                for goal in self.memory.of_type(Goal):
                    if drive.name in goal.inbound:
                        goal.on_drive_change(change < 0)

    def _refresh_intrinsic_drives(self) -> None:
        evaluations = {}
        if self.internal is not None:
            evaluations[f"{EFFECTANCE_NAMES[0]}_drive"] = self.internal.evaluation(self.memory)
        if self.external is not None:
            evaluations[f"{EXTERNAL_NAMES[0]}_drive"] = self.external.evaluation
        if self.prospection is not None:
            evaluations[f"{PROSPECTION_NAMES[0]}_drive"] = self.prospection.evaluation
        for name, value in evaluations.items():
            self.memory.get(name, Drive).evaluation = value

    def activations(self, x: Percept) -> dict[str, float]:
        """The activation snapshot at perception ``x`` (intrinsic drives refreshed first)."""
        self._refresh_intrinsic_drives()
        plan = self._activation_plan
        if plan is None or not plan.current(self.memory):
            plan = self._activation_plan = ActivationPlan.of(self.memory)
        return compute_activations(self.memory, self.store.probs(x), self.condition.learning, plan)

    def world_finished(self) -> bool:
        """True when a terminal mission's drive is satisfied."""
        for need in self.memory.of_type(Need):
            if need.terminal:
                drive = self.memory.get(need.drive, ExponentialDrive)
                if drive.satisfied:
                    return True
        return False

    # ------------------------------------------------------------------ the cycle
    def start(self, world: WorldLike) -> None:
        """Setup: the initial reset (not a trial) and the first perception, at the agent's iteration count (0, or
        the count a transferred memory continues from)."""
        world.set_iteration(self.iteration)
        self._observe_sensors(world.reset(), initial=True)

    def _execute(self, world: WorldLike, policy: Policy, events: list[MemoryEvent]) -> tuple[str, bool, str]:
        """Runs ``policy``; returns the name actually run, the world's success flag and its failure reason."""
        if policy.role in (TASK, NOVELTY):
            name = policy.name if policy.role == TASK else self.novelty.next_policy(self.rng)
            observation = world.execute(name)
            self._observe_sensors(observation)
            return name, bool(observation.info.get("success", True)), str(observation.info.get("reason", ""))
        if policy.role == EFFECTANCE and self.internal is not None:
            subgoal = self.internal.run_policy(self.memory)
            if subgoal is not None:
                events.append(MemoryEvent(self.iteration, NODE_CREATED, subgoal.name, "goal", origin=TOP_DOWN))
                for upstream in subgoal.inbound:
                    events.append(MemoryEvent(self.iteration, LINK_CREATED, subgoal.name, "goal", target=upstream,
                                              origin=TOP_DOWN))
        elif policy.role == EXTERNAL_EFFECT and self.external is not None:
            for goal in self.external.run_policy(self.memory, self.store):
                events.append(MemoryEvent(self.iteration, NODE_CREATED, goal.name, "goal", origin=goal.origin))
        elif policy.role == PROSPECTION and self.prospection is not None:
            for downstream, upstream in self.prospection.run_policy(self.memory, self.store):
                events.append(MemoryEvent(self.iteration, LINK_CREATED, downstream, "goal", target=upstream,
                                          origin=BOTTOM_UP))
        return policy.name, True, ""

    def _rewards(self, old_act: dict[str, float], old_x: Percept, new_x: Percept) -> dict[str, float]:
        """Step 7: rewards of goals active before the action (creation order), then of unlinked active drives."""
        threshold = self.threshold
        ctx = RewardContext(old_x=old_x, new_x=new_x, changed=self._changed(old_x, new_x),
                            new_probs=self.store.probs(new_x), old_activations=old_act,
                            pnodes={p.name: p for p in self.memory.of_type(PNode)}, store=self.store,
                            learning=self.condition.learning)
        rewards: dict[str, float] = {}
        for goal in self.memory.of_type(Goal):
            if old_act.get(goal.name, 0.0) > threshold:
                rewards[goal.name] = goal.reward(ctx)
        linked = self.memory.linked_drives()
        for drive in self.memory.of_type(Drive):
            if drive.name not in linked and old_act.get(drive.name, 0.0) > threshold:
                rewards[drive.name] = drive.reward
        return rewards

    def _learned_events(self) -> list[MemoryEvent]:
        events = []
        for goal in self.memory.of_type(LearnedSpaceGoal):
            if goal.learned and goal.name not in self.learned_goals:
                self.learned_goals.append(goal.name)
                events.append(MemoryEvent(self.iteration, GOAL_LEARNED, goal.name, "goal", origin=goal.origin,
                                          confidence=goal.confidence))
        return events

    def step(self, world: WorldLike) -> StepResult:
        """Runs one iteration (steps 1-13) and returns what happened."""
        self.iteration += 1
        world.set_iteration(self.iteration)                                          # 1
        stage = int(world.stage)
        old_act = self.activations(self.perception)                                  # 2
        policies = self.policy_names()
        learning = self.condition.learning
        selected = select_policy(policies, old_act, self.policies_to_test, self.threshold,   # 3
                                 learning.softmax_temperature, self.rng, learning.policy_choice)
        events: list[MemoryEvent] = []
        old_x = self.perception
        ran, success, reason = self._execute(world, self.memory.get(selected, Policy), events)  # 4-5
        new_x = self.perception
        rewards = self._rewards(old_act, old_x, new_x)                                # 6-7
        reported = dict(rewards)
        if self.external is not None:                                                # 8
            self.external.observe_episode(old_x, new_x)
        samples = add_policy_points(self.memory, self.store, ran, old_act, rewards, old_x, self.threshold)  # 9
        if not any(s.positive for s in samples):                                     # 10
            created = create_nodes(self.memory, self.store, ran, rewards, old_x, new_x, self.condition,
                                   self.goals_from_drives)
            for node in created:
                if isinstance(node, LearnedSpaceGoal) and node.drive:
                    self.goals_from_drives += 1
                node_type = "goal" if isinstance(node, Goal) else ("pnode" if isinstance(node, PNode) else "cnode")
                events.append(MemoryEvent(self.iteration, NODE_CREATED, node.name, node_type, origin=node.origin))
        events.extend(self._learned_events())
        if self.prospection is not None:
            self.prospection.update(self.memory, self.store)
        self.iteration_in_trial += 1                                                 # 11
        finished = self.world_finished()
        trial_ended = self.iteration_in_trial >= self.condition.learning.iterations_per_trial or finished
        result = StepResult(iteration=self.iteration, trial=self.trial, iteration_in_trial=self.iteration_in_trial,
                            stage=stage, policy=ran, selected=selected, success=success, percept_before=old_x,
                            percept_after=new_x, sensors=dict(self.sensors), rewards=reported, activations=old_act,
                            samples=samples, events=events, reason=reason, trial_ended=trial_ended,
                            finished=trial_ended and finished)
        if trial_ended:
            self.trial += 1
            self.iteration_in_trial = 0
            self._observe_sensors(world.reset())
        if self.condition.learning.no_change_filter:                                 # 12
            if self._changed(old_x, self.perception):
                self.policies_to_test = policies
            elif ran in self.policies_to_test:
                self.policies_to_test = [p for p in self.policies_to_test if p != ran]
        return result

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, Any]:
        """Loop counters, perception, sensors, selection and motivation state (memory and store are separate)."""
        return {
            "iteration": self.iteration, "trial": self.trial, "iteration_in_trial": self.iteration_in_trial,
            "goals_from_drives": self.goals_from_drives, "perception": self.perception.tolist(),
            "sensors": dict(self.sensors), "policies_to_test": list(self.policies_to_test),
            "learned_goals": list(self.learned_goals), "novelty": self.novelty.state_dict(),
            "external": None if self.external is None else self.external.state_dict(),
            "internal": None if self.internal is None else self.internal.state_dict(),
            "prospection": None if self.prospection is None else self.prospection.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores :meth:`state_dict`."""
        self.iteration, self.trial = int(state["iteration"]), int(state["trial"])
        self.iteration_in_trial = int(state["iteration_in_trial"])
        self.goals_from_drives = int(state["goals_from_drives"])
        self.perception = np.array(state["perception"], dtype=np.float64)
        self.sensors = {k: float(v) for k, v in state["sensors"].items()}
        self.policies_to_test = list(state["policies_to_test"])
        self.learned_goals = list(state["learned_goals"])
        self.novelty.load_state_dict(state["novelty"])
        for part, key in ((self.external, "external"), (self.internal, "internal"),
                          (self.prospection, "prospection")):
            if part is not None and state.get(key) is not None:
                part.load_state_dict(state[key])

