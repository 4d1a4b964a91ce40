"""The :class:`Skill` protocol, its typed :class:`SkillResult`, and the :class:`SkillContext` skills run in."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from skills.config import MotionConfig
from skills.driver import RobotDriver, TrajectoryResult
from skills.errors import SkillsError
from skills.ik import IkSettings, IkSolver, solve_dls
from skills.kinematics import RobotKinematics, Side, Vector


@dataclass(frozen=True)
class SkillResult:
    """Outcome of one skill.

    Attributes:
        success: the skill reached its goal.
        reason: why not (empty on success).
        sim_time_s: robot time the skill took.
        trajectories: the result of every trajectory the skill executed, in order (the last one of a failed
            skill says why it stopped when the failure was a motion's).
    """

    success: bool
    reason: str
    sim_time_s: float
    trajectories: tuple[TrajectoryResult, ...] = ()


@dataclass
class SkillContext:
    """Everything a skill uses: the body (only through :class:`RobotDriver`), kinematics and settings.

    Attributes:
        driver: the robot body.
        kinematics: Pinocchio chains of both arms.
        motion: motion settings.
        centre_spots_m: planar table-centre spot per side of the table (``left`` = +y), where place puts fruit.
        solver: IK solver tried first.
        fallback_solver: IK solver tried when the first one fails (None: no second try).
        ik_settings: IK tolerances.
        ready_q: each arm's parking configuration (torso + 7 joints), computed on first use.
        trajectory_log: results of the trajectories executed so far (skills report their share).
    """

    driver: RobotDriver
    kinematics: RobotKinematics
    motion: MotionConfig
    centre_spots_m: dict[Side, tuple[float, float]]
    solver: IkSolver = solve_dls
    fallback_solver: IkSolver | None = None
    ik_settings: IkSettings = field(default_factory=IkSettings)
    ready_q: dict[Side, Vector] = field(default_factory=dict)
    trajectory_log: list[TrajectoryResult] = field(default_factory=list)


class Skill(Protocol):
    """One of the eight task skills: runs on a context and never raises for physical failures."""

    @property
    def name(self) -> str:
        """The task policy this skill implements."""
        ...

    def run(self, context: SkillContext) -> SkillResult:
        """Executes the skill and reports its outcome with the robot time it took."""
        ...


class SkillFailure(SkillsError):
    """Raised inside a skill's steps to abort it; :func:`run_steps` turns it into a failed result."""


def timed(context: SkillContext, steps: Callable[[], None]) -> SkillResult:
    """Runs ``steps`` and wraps its outcome into a :class:`SkillResult`; a :class:`SkillFailure` becomes a failure."""
    start = context.driver.time_s()
    context.trajectory_log.clear()
    first = 0
    try:
        steps()
    except SkillFailure as failure:
        return SkillResult(False, str(failure), context.driver.time_s() - start, _taken(context, first))
    return SkillResult(True, "", context.driver.time_s() - start, _taken(context, first))


def _taken(context: SkillContext, first: int) -> tuple[TrajectoryResult, ...]:
    taken = tuple(context.trajectory_log[first:])
    del context.trajectory_log[first:]  # the log only buffers the running skill's results
    return taken


def planar_distance(a: Vector, b: Vector) -> float:
    """Distance between two points projected on the table plane."""
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))
