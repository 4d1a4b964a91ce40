"""The initial long-term memory of a condition (``reference-architecture.md`` section 4).

Missions: need ``<name>_mission`` + exponential drive ``<name>_drive`` (goals come later, from the drive's first
reward). Intrinsic needs: need, drive, goal (motive for novelty, dummy otherwise), an always-active P-node, a
C-node and the intrinsic policy. Task policies start without C-nodes.
"""

from __future__ import annotations

from architecture.config import ConditionConfig
from architecture.drives import Drive, ExponentialDrive
from architecture.goals import Goal, MotiveGoal
from architecture.memory import LongTermMemory
from architecture.nodes import (
    EFFECTANCE,
    EXTERNAL_EFFECT,
    NOVELTY,
    PROSPECTION,
    TASK,
    CNode,
    DummyPNode,
    Need,
    Policy,
    WorldModel,
)

MISSION = "mission"
INTRINSIC = "intrinsic"
CREATED = "created"

#: (need name, policy name, role) of each intrinsic motivation.
NOVELTY_NAMES = ("novelty", "novelty_policy", NOVELTY)
EFFECTANCE_NAMES = ("effectance", "effectance_policy", EFFECTANCE)
EXTERNAL_NAMES = ("external_effects", "external_effect_policy", EXTERNAL_EFFECT)
PROSPECTION_NAMES = ("prospection", "prospection_policy", PROSPECTION)


def _add_intrinsic(memory: LongTermMemory, names: tuple[str, str, str], weight: float, world_model: str) -> None:
    need, policy, role = names
    drive = f"{need}_drive"
    goal = f"{need}_goal"
    memory.add(Need(need, origin=INTRINSIC, weight=weight, drive=drive))
    memory.add(Drive(drive, origin=INTRINSIC, inbound={need: CREATED}, evaluation=1.0 if role == NOVELTY else 0.0))
    goal_class = MotiveGoal if role == NOVELTY else Goal
    memory.add(goal_class(goal, origin=INTRINSIC, inbound={drive: CREATED}))
    memory.add(DummyPNode(f"{need}_pnode", origin=INTRINSIC))
    memory.add(CNode(f"{need}_cnode", origin=INTRINSIC, inbound={world_model: CREATED, f"{need}_pnode": CREATED,
                                                                 goal: CREATED},
                     goal=goal, pnode=f"{need}_pnode", policy=policy))
    memory.add(Policy(policy, origin=INTRINSIC, inbound={f"{need}_cnode": CREATED}, role=role))


def build_memory(condition: ConditionConfig) -> LongTermMemory:
    """Returns the memory a run of ``condition`` starts from."""
    memory = LongTermMemory()
    wm = condition.learning.world_model
    memory.add(WorldModel(wm, origin=INTRINSIC))
    for mission in condition.missions:
        need, drive = f"{mission.name}_mission", f"{mission.name}_drive"
        memory.add(Need(need, origin=MISSION, weight=mission.weight, terminal=mission.terminal, drive=drive))
        memory.add(ExponentialDrive(drive, origin=MISSION, inbound={need: CREATED}, sensor=mission.sensor,
                                    min_eval=mission.min_eval, rate=mission.rate))
    for name in condition.task_policies:
        memory.add(Policy(name, origin=MISSION, role=TASK))
    _add_intrinsic(memory, NOVELTY_NAMES, condition.novelty.weight, wm)
    if condition.internal_effectance.enabled:
        _add_intrinsic(memory, EFFECTANCE_NAMES, condition.internal_effectance.weight, wm)
    if condition.external_effectance.enabled:
        _add_intrinsic(memory, EXTERNAL_NAMES, condition.external_effectance.weight, wm)
    if condition.prospection.enabled:
        _add_intrinsic(memory, PROSPECTION_NAMES, condition.prospection.weight, wm)
    return memory
