"""Arm motion primitives: IK to a fingertip target, collision-checked minimum-jerk joint moves, parking.

Every primitive raises :class:`skills.base.SkillFailure` with a reason instead of moving into a collision or
towards an unreachable target; the skill turns it into a failed :class:`skills.base.SkillResult`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np

from skills.base import SkillContext, SkillFailure
from skills.ik import DOWN, IkTarget
from skills.kinematics import Side, Vector, chain_joint_names

#: Fractions of a joint path at which the collision check samples it.
PATH_SAMPLES: Final[tuple[float, ...]] = (0.25, 0.5, 0.75, 1.0)
#: Parking fingertip position per arm (x, |y|, z): above the table's front corner on the arm's own side.
READY_TIP_M: Final[tuple[float, float, float]] = (0.30, 0.42, 0.95)
READY_SEED: Final[tuple[float, ...]] = (0.2, 0.2, -0.6, -1.2, 1.8, 0.0, 0.0, 0.0)


def minimum_jerk(fraction: float) -> float:
    """The minimum-jerk profile 10 s^3 - 15 s^4 + 6 s^5 on [0, 1]."""
    s = min(max(fraction, 0.0), 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)


def chain_q(context: SkillContext, side: Side) -> Vector:
    """Measured torso + arm configuration of ``side`` (the chain's q order)."""
    return context.driver.read_joints(chain_joint_names(side))


def tip_position(context: SkillContext, side: Side) -> Vector:
    """Fingertip position of ``side`` computed from the measured joints."""
    chain = context.kinematics.chains[side]
    return np.asarray(chain.tip_pose(chain_q(context, side)).translation, dtype=np.float64)


def solve(context: SkillContext, side: Side, position_m: Sequence[float], axis: Vector | None = DOWN,
          lock_torso: bool = False, seed: Vector | None = None) -> Vector:
    """Returns the chain configuration that puts ``side``'s fingertip at ``position_m`` (approach ``axis``).

    Raises:
        SkillFailure: the solver did not meet its tolerances (unreachable target).
    """
    chain = context.kinematics.chains[side]
    start = chain_q(context, side) if seed is None else seed
    target = IkTarget(np.asarray(position_m, dtype=np.float64), axis, lock_torso)
    solution = context.solver(chain, start, target, context.ik_settings)
    if not solution.success and context.fallback_solver is not None:
        fallback = context.fallback_solver(chain, start, target, context.ik_settings)
        solution = fallback if fallback.success else solution
    if not solution.success:
        where = ", ".join(f"{v:.3f}" for v in target.position_m)
        raise SkillFailure(f"IK failed for the {side} arm at ({where}): {solution.position_error_m * 1000:.0f} mm, "
                           f"{solution.axis_error_rad:.2f} rad off")
    return solution.q


def move_chain(context: SkillContext, side: Side, goal_q: Vector, allowed: Sequence[str] = (),
               check: bool = True) -> None:
    """Moves ``side``'s chain to ``goal_q`` along a minimum-jerk joint path after collision-checking it.

    Raises:
        SkillFailure: a sample of the path collides (nothing moves then).
    """
    driver, motion = context.driver, context.motion
    names = chain_joint_names(side)
    start = driver.read_joints(names)
    delta = np.asarray(goal_q, dtype=np.float64) - start
    if check:
        for fraction in PATH_SAMPLES:
            hit = driver.collision(names, start + delta * fraction, allowed)
            if hit:
                raise SkillFailure(f"{side} arm move rejected: {hit}")
    duration = max(motion.min_move_s, float(np.max(np.abs(delta[1:]))) / motion.joint_speed_rad_s,
                   abs(float(delta[0])) / motion.torso_speed_m_s)
    period = driver.control_period_s
    ticks = max(1, math.ceil(duration / period))
    for tick in range(1, ticks + 1):
        driver.command_joints(names, start + delta * minimum_jerk(tick / ticks))
        driver.advance(period)
    driver.advance(motion.settle_s)


def reach(context: SkillContext, side: Side, position_m: Sequence[float], allowed: Sequence[str] = (),
          axis: Vector | None = DOWN, lock_torso: bool = False) -> None:
    """Solves IK for ``position_m`` and moves there (collision-checked)."""
    move_chain(context, side, solve(context, side, position_m, axis, lock_torso), allowed)


def ready_configuration(context: SkillContext, side: Side) -> Vector:
    """``side``'s parking configuration (fingertip above the table's front corner), solved once and cached."""
    if side not in context.ready_q:
        x, y, z = READY_TIP_M
        position = (x, y if side == "left" else -y, z)
        context.ready_q[side] = solve(context, side, position, seed=np.array(READY_SEED))
    return context.ready_q[side]


def park(context: SkillContext, side: Side) -> None:
    """Raises ``side``'s fingertip to carry height, then moves the arm to its parking configuration."""
    lift(context, side)
    move_chain(context, side, ready_configuration(context, side))


#: Fallback fingertip heights below the carry height tried when the carry height is out of reach there.
LIFT_FALLBACKS_M: Final[tuple[float, ...]] = (0.0, 0.03, 0.06)


def lift(context: SkillContext, side: Side, allowed: Sequence[str] = ()) -> None:
    """Moves ``side``'s fingertip straight up to the carry height, or as close below it as is reachable.

    Raises:
        SkillFailure: no lift height is reachable.
    """
    tip = tip_position(context, side)
    last = ""
    for drop in LIFT_FALLBACKS_M:
        height = context.motion.carry_height_m - drop
        if tip[2] >= height - 0.01:
            return
        try:
            reach(context, side, (tip[0], tip[1], height), allowed)
            return
        except SkillFailure as failure:
            last = str(failure)
    raise SkillFailure(f"cannot lift the {side} hand: {last}")
