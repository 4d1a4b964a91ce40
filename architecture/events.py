"""Run observers: what the runner reports after each step (``docs/contracts.md``, "Run observer").

Observers never change the run: the runner hands them copies, after the step is complete.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

#: Kinds of :class:`MemoryEvent`.
NODE_CREATED = "node_created"
LINK_CREATED = "link_created"
GOAL_LEARNED = "goal_learned"


@dataclass(frozen=True)
class RunStart:
    """Sent once when a run starts (or resumes)."""

    condition: str
    seed: int
    config: dict[str, Any]
    world: str
    policy_names: tuple[str, ...]
    percept_fields: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class IterationFacts:
    """What one iteration did: the one definition of the fields every per-iteration record shares.

    Attributes:
        iteration: global iteration number (1-based). trial: the trial it belongs to (0-based).
        iteration_in_trial: 1-based position inside the trial. stage: the curriculum stage during the action.
        policy: the policy actually run. success: the world reported that its precondition (or skill) held.
        percept_before: perception before the action. percept_after: after it (before any reset).
        sensors: reward sensors after the action. rewards: reward of every active goal and unlinked active drive.
        reason: why the world reported failure ("" on success and for intrinsic policies).
    """

    iteration: int
    trial: int
    iteration_in_trial: int
    stage: int
    policy: str
    success: bool
    percept_before: npt.NDArray[np.float64]
    percept_after: npt.NDArray[np.float64]
    sensors: dict[str, float]
    rewards: dict[str, float]
    reason: str = ""


@dataclass(frozen=True, kw_only=True)
class IterationRecord(IterationFacts):
    """One iteration as observers see it: its facts plus the activations after learning and the node counts."""

    goal_activations: dict[str, float]
    drive_activations: dict[str, float]
    policy_activations: dict[str, float]
    node_counts: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class TrialRecord:
    """One trial end (one row of ``trials.csv``): ``iterations`` is the number of iterations it took."""

    iteration: int
    trial: int
    iterations: int
    finished: bool


@dataclass(frozen=True)
class MemoryEvent:
    """A change of the long-term memory: a node created, a link created, a goal learned.

    For ``link_created``, ``node`` gained an inbound link from ``target``.
    """

    iteration: int
    kind: str
    node: str
    node_type: str
    target: str = ""
    origin: str = ""
    confidence: float = 0.0


class RunObserver(Protocol):
    """Receives copies of what happens in a run (bag recorders, progress bars)."""

    def on_run_start(self, start: RunStart) -> None: ...

    def on_iteration(self, record: IterationRecord) -> None: ...

    def on_trial_end(self, record: TrialRecord) -> None: ...

    def on_memory_event(self, event: MemoryEvent) -> None: ...

    def on_run_end(self) -> None: ...
