"""Arm motion primitives: IK to a hand-frame target, collision-checked joint moves timed within the limits, parking.

Every move is a straight joint-space line, collision-checked at :data:`PATH_SAMPLES`, timed by
:func:`skills.trajectory.straight_trajectory` (ruckig, within the URDF velocity and the acceleration limits) and
executed as one :class:`skills.driver.JointTrajectory`; its :class:`skills.driver.TrajectoryResult` is logged in
the context and a result other than ``reached`` aborts the skill. Every primitive raises
:class:`skills.base.SkillFailure` with a reason instead of moving into a collision or towards an unreachable
target; the skill turns it into a failed :class:`skills.base.SkillResult`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

from skills.base import SkillContext, SkillFailure
from skills.ik import DOWN, IkSolution, IkSolver, IkTarget
from skills.kinematics import HandFrame, Side, Vector, chain_joint_names
from skills.plan_memo import PlanMemo, solve_key
from skills.trajectory import straight_trajectory

#: Fractions of a joint path at which the collision check samples it.
PATH_SAMPLES: Final[tuple[float, ...]] = tuple(i / 12 for i in range(1, 13))
#: Parking palm position per arm (x, |y|, z): palm down, fingers forward, high above the table's front corner on
#: the arm's own side (the posture of a grasp; of a grid of candidates the one with the most clearance, 0.21 m).
READY_TIP_M: Final[tuple[float, float, float]] = (0.40, 0.25, 1.15)
READY_FINGERS: Final[tuple[float, float, float]] = (1.0, 0.0, 0.0)
READY_SEED: Final[tuple[float, ...]] = (0.35, 0.2, -0.6, -1.2, 1.8, 0.0, 0.0, 0.0)


def chain_q(context: SkillContext, side: Side) -> Vector:
    """Measured torso + arm configuration of ``side`` (the chain's q order)."""
    return context.driver.joint_state(chain_joint_names(side)).positions.copy()


def frame_position(context: SkillContext, side: Side, frame: HandFrame) -> Vector:
    """Position of ``side``'s hand frame ``frame`` computed from the measured joints."""
    chain = context.kinematics.chains[side]
    return np.asarray(chain.frame_pose(chain_q(context, side), frame).translation, dtype=np.float64)


def tip_position(context: SkillContext, side: Side) -> Vector:
    """Fingertip position of ``side`` computed from the measured joints."""
    return frame_position(context, side, "tip")


def palm_position(context: SkillContext, side: Side) -> Vector:
    """Palm grasp point of ``side`` computed from the measured joints."""
    return frame_position(context, side, "palm")


def outward(position_m: Sequence[float]) -> Vector:
    """The horizontal unit vector from the robot's base towards ``position_m`` (fingers pointing away)."""
    planar = np.array([float(position_m[0]), float(position_m[1]), 0.0])
    norm = float(np.linalg.norm(planar))
    return planar / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])


def solve(context: SkillContext, side: Side, position_m: Sequence[float], axis: Vector | None = DOWN,
          lock_torso: bool = False, seed: Vector | None = None, frame: HandFrame = "palm",
          fingers: Vector | None = None) -> Vector:
    """Returns the chain configuration that puts ``side``'s hand frame at ``position_m`` (its x axis on ``axis``).

    With ``fingers`` (the palm frame's y axis), the fully oriented target is tried first and the roll-free one
    after it.

    Raises:
        SkillFailure: the solver did not meet its tolerances (unreachable target).
    """
    if fingers is not None and axis is not None:
        try:
            return _solve(context, side, position_m, axis, lock_torso, seed, frame, fingers)
        except SkillFailure:
            pass
    return _solve(context, side, position_m, axis, lock_torso, seed, frame, None)


def _solve(context: SkillContext, side: Side, position_m: Sequence[float], axis: Vector | None, lock_torso: bool,
           seed: Vector | None, frame: HandFrame, fingers: Vector | None, use_fallback: bool = True,
           memo: PlanMemo | None = None) -> Vector:
    chain = context.kinematics.chains[side]
    start = chain_q(context, side) if seed is None else seed
    target = IkTarget(np.asarray(position_m, dtype=np.float64), axis, lock_torso, frame, fingers)

    def solved(solver: IkSolver) -> IkSolution:
        if memo is None:
            return solver(chain, start, target, context.ik_settings)
        return memo.solve(solve_key(solver, side, start, target),
                          lambda: solver(chain, start, target, context.ik_settings))

    solution = solved(context.solver)
    if not solution.success and use_fallback and context.fallback_solver is not None:
        fallback = solved(context.fallback_solver)
        solution = fallback if fallback.success else solution
    if not solution.success:
        where = ", ".join(f"{v:.3f}" for v in target.position_m)
        raise SkillFailure(f"IK failed for the {side} {frame} at ({where}): "
                           f"{solution.position_error_m * 1000:.0f} mm, {solution.axis_error_rad:.2f} rad off")
    return solution.q


#: Finger directions tried for a palm-down target, as rotations (rad) about the vertical of the outward direction.
FINGER_TURNS_RAD: Final[tuple[float, ...]] = (0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.6, -2.6, 3.14)


def turned(direction: Vector, angle_rad: float) -> Vector:
    """``direction`` rotated by ``angle_rad`` about the vertical."""
    c, s = float(np.cos(angle_rad)), float(np.sin(angle_rad))
    return np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1], direction[2]])


def path_collision(context: SkillContext, side: Side, start: Vector, goal: Vector, allowed: Sequence[str],
                   memo: PlanMemo | None = None) -> str:
    """The first collision along the straight joint line from ``start`` to ``goal`` at :data:`PATH_SAMPLES`, or ""
    (from ``memo`` when it has checked this path)."""
    if memo is not None:
        return memo.path(side, start, goal, allowed, lambda: path_collision(context, side, start, goal, allowed))
    names = chain_joint_names(side)
    for fraction in PATH_SAMPLES:
        hit = context.driver.check_collision(names, start + (goal - start) * fraction, allowed)
        if hit:
            return hit
    return ""


def plan_palm(context: SkillContext, side: Side, position_m: Sequence[float], allowed: Sequence[str] = (),
              axis: Vector = DOWN, lock_torso: bool = False, fingers: Vector | None = None) -> Vector:
    """A palm configuration at ``position_m`` whose straight path from the measured joints is collision-free.

    Tries the fingers along ``fingers`` (default: pointing away from the robot) turned by each of
    :data:`FINGER_TURNS_RAD`, then with the roll free; returns the first solution whose path is clear.

    Raises:
        SkillFailure: no candidate is reachable and clear (the last reason is given).
    """
    return plan_palm_pair(context, side, position_m, allowed, axis, lock_torso, fingers)[0]


def plan_palm_pair(context: SkillContext, side: Side, position_m: Sequence[float], allowed: Sequence[str] = (),
                   axis: Vector = DOWN, lock_torso: bool = False, fingers: Vector | None = None,
                   then_m: Sequence[float] | None = None,
                   then_allowed: Sequence[str] = ()) -> tuple[Vector, Vector | None]:
    """Like :func:`plan_palm`, and with ``then_m`` also a second configuration there (same finger direction)
    whose straight path from the first is clear of everything but ``then_allowed`` (a descent onto an object).

    Raises:
        SkillFailure: no candidate pair is reachable and clear (the last reason is given).
    """
    base = outward(position_m) if fingers is None else fingers
    last = "no candidate"
    candidates: list[Vector | None] = [turned(base, angle) for angle in FINGER_TURNS_RAD]
    candidates.append(None)
    for candidate in candidates:
        try:
            waypoints = [(position_m, allowed)] if then_m is None else [(position_m, allowed), (then_m, then_allowed)]
            path = plan_pose_path(context, side, waypoints, axis, candidate, lock_torso)
            return path[0], (path[1] if then_m is not None else None)
        except SkillFailure as failure:
            last = str(failure)
    raise SkillFailure(last)


def plan_pose_path(context: SkillContext, side: Side, waypoints: Sequence[tuple[Sequence[float], Sequence[str]]],
                   axis: Vector, fingers: Vector | None, lock_torso: bool = False,
                   fallback: bool = True, memo: PlanMemo | None = None) -> list[Vector]:
    """Configurations putting the palm on each waypoint's position in turn (normal ``axis``; fingers along
    ``fingers`` at the first, then kept), each reached on a straight joint path from the one before (the first
    from the measured joints) that is clear of everything but that waypoint's allowed objects. Without
    ``fallback`` only the context's first IK solver is tried (a quick screen of many candidates). With ``memo``,
    solves and path checks it has recorded are not repeated (see :mod:`skills.plan_memo`).

    Raises:
        SkillFailure: a pose is unreachable or a path collides.
    """
    previous = chain_q(context, side)
    chain = context.kinematics.chains[side]
    path: list[Vector] = []
    for index, (position_m, allowed) in enumerate(waypoints):
        seed = None if index == 0 else previous
        along = fingers if index == 0 else chain.palm_pose(previous).rotation[:, 1]
        q = _solve(context, side, position_m, axis, lock_torso, seed, "palm", along, fallback, memo)
        hit = path_collision(context, side, previous, q, allowed, memo)
        if hit:
            raise SkillFailure(f"{side} arm {'move' if index == 0 else 'descent'} rejected: {hit}")
        path.append(q)
        previous = q
    return path


def move_chain(context: SkillContext, side: Side, goal_q: Vector, allowed: Sequence[str] = (),
               check: bool = True) -> None:
    """Moves ``side``'s chain to ``goal_q`` along a straight joint line timed within the limits.

    Args:
        context: the skill context.
        side: the arm.
        goal_q: chain configuration (torso + 7 arm joints).
        allowed: objects the arm may touch on the way (checked paths and the driver's contact monitor).
        check: collision-check samples of the path first.

    Raises:
        SkillFailure: a sample of the path collides (nothing moves then), or the trajectory did not reach its goal
            (refused at a limit, collision, timeout, cancelled, disconnected); the result is in the context's log.
    """
    driver = context.driver
    names = chain_joint_names(side)
    start = chain_q(context, side)
    goal = np.asarray(goal_q, dtype=np.float64)
    if check:
        hit = path_collision(context, side, start, goal, allowed)
        if hit:
            raise SkillFailure(f"{side} arm move rejected: {hit}")
    trajectory = straight_trajectory(names, start, goal, driver.joint_limits(names), context.motion)
    result = driver.execute(trajectory, allowed_contacts=allowed)
    context.trajectory_log.append(result)
    if not result.ok:
        raise SkillFailure(f"{side} arm move {result.status}: {result.message}")


def reach(context: SkillContext, side: Side, position_m: Sequence[float], allowed: Sequence[str] = (),
          axis: Vector | None = DOWN, lock_torso: bool = False, frame: HandFrame = "palm") -> None:
    """Solves IK for ``side``'s ``frame`` at ``position_m`` and moves there (collision-checked)."""
    move_chain(context, side, solve(context, side, position_m, axis, lock_torso, frame=frame), allowed)


def ready_configuration(context: SkillContext, side: Side) -> Vector:
    """``side``'s parking configuration (fingertip above the table's front corner), solved once and cached."""
    if side not in context.ready_q:
        x, y, z = READY_TIP_M
        position = (x, y if side == "left" else -y, z)
        context.ready_q[side] = solve(context, side, position, seed=np.array(READY_SEED),
                                      fingers=np.array(READY_FINGERS))
    return context.ready_q[side]


def park(context: SkillContext, side: Side) -> None:
    """Raises ``side``'s palm to carry height, then moves the arm to its parking configuration."""
    lift(context, side)
    move_chain(context, side, ready_configuration(context, side))


#: Fallback fingertip heights below the carry height tried when the carry height is out of reach there.
LIFT_FALLBACKS_M: Final[tuple[float, ...]] = (0.0, 0.03, 0.06)


def lift(context: SkillContext, side: Side, allowed: Sequence[str] = ()) -> None:
    """Moves ``side``'s palm straight up to the carry height, or as close below it as is reachable.

    The hand keeps its orientation (palm normal and fingers as measured) where it can, so a pitched grasp does
    not swing the held fruit into its neighbours; otherwise the palm turns down (:func:`plan_palm`'s candidates).

    Raises:
        SkillFailure: no lift height is reachable.
    """
    pose = context.kinematics.chains[side].palm_pose(chain_q(context, side))
    tip = np.asarray(pose.translation, dtype=np.float64)
    normal, fingers = pose.rotation[:, 0].copy(), pose.rotation[:, 1].copy()
    last = ""
    for drop in LIFT_FALLBACKS_M:
        height = context.motion.carry_height_m - drop
        if tip[2] >= height - 0.01:
            return
        target = (float(tip[0]), float(tip[1]), height)
        try:
            move_chain(context, side, plan_pose_path(context, side, [(target, allowed)], normal, fingers)[0],
                       allowed)
            return
        except SkillFailure:
            pass
        try:
            move_chain(context, side, plan_palm(context, side, target, allowed), allowed)
            return
        except SkillFailure as failure:
            last = str(failure)
    raise SkillFailure(f"cannot lift the {side} hand: {last}")
