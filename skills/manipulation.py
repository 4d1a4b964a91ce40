"""Grasp and put-down primitives shared by the skills (top-down constraint grasps, ``sim-stack.md`` section 3)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.base import SkillContext, SkillFailure, planar_distance
from skills.driver import Detection
from skills.geometry import find
from skills.kinematics import Side
from skills.motion import chain_q, lift, move_chain, solve, tip_position


def detection(context: SkillContext, name: str) -> Detection:
    """The current detection of ``name``.

    Raises:
        SkillFailure: perception does not see it.
    """
    found = find(context.driver.detect(), name)
    if found is None:
        raise SkillFailure(f"{name} is not detected")
    return found


def grasp(context: SkillContext, side: Side, name: str) -> None:
    """Picks object ``name`` top-down with ``side``'s hand and lifts it to the carry height.

    Raises:
        SkillFailure: the hand is busy, the object is unreachable, or the fingertip ends too far from its top.
    """
    driver, motion = context.driver, context.motion
    if driver.held_object(side) is not None:
        raise SkillFailure(f"the {side} hand already holds {driver.held_object(side)}")
    target = detection(context, name)
    x, y = float(target.position_m[0]), float(target.position_m[1])
    top = target.top_z_m
    hover = (x, y, top + motion.hover_height_m)
    pre_q = solve(context, side, hover)
    grasp_q = solve(context, side, (x, y, top + motion.grasp_gap_m), seed=pre_q)
    move_chain(context, side, pre_q)
    move_chain(context, side, grasp_q, allowed=(name,), check=False)  # short straight descent onto the object
    tip = tip_position(context, side)
    gap = float(np.linalg.norm(tip - np.array([x, y, detection(context, name).top_z_m])))
    if gap > motion.attach_distance_m:
        lift(context, side)
        raise SkillFailure(f"the {side} fingertip stopped {gap * 1000:.0f} mm from {name}")
    if not driver.attach(side, name):
        raise SkillFailure(f"the {side} hand could not hold {name}")
    lift(context, side)


def held_offset(context: SkillContext, side: Side) -> tuple[Detection, np.ndarray]:
    """The object in ``side``'s hand and its centre expressed in the fingertip frame (constant while held).

    Raises:
        SkillFailure: nothing is held.
    """
    name = context.driver.held_object(side)
    if name is None:
        raise SkillFailure(f"the {side} hand holds nothing")
    held = detection(context, name)
    chain = context.kinematics.chains[side]
    pose = chain.tip_pose(chain_q(context, side))
    return held, pose.rotation.T @ (held.position_m - pose.translation)


def carry_to(context: SkillContext, side: Side, centre_m: tuple[float, float, float],
             allowed: Sequence[str] = ()) -> None:
    """Moves ``side``'s hand (top-down) so that the held object's centre lands on ``centre_m``.

    The fingertip target is corrected by the object's offset in the fingertip frame at the solved orientation
    (two IK passes), so side grasps from a hand-over are carried as exactly as top-down ones.

    Raises:
        SkillFailure: nothing is held, or the move is unreachable or collides.
    """
    held, offset = held_offset(context, side)
    chain = context.kinematics.chains[side]
    goal = np.asarray(centre_m, dtype=np.float64)
    q = solve(context, side, goal - np.array([0.0, 0.0, float(np.linalg.norm(offset))]))
    for _ in range(2):
        rotation = chain.tip_pose(q).rotation
        q = solve(context, side, goal - rotation @ offset, seed=q)
    move_chain(context, side, q, (*allowed, held.name))


def put_down(context: SkillContext, side: Side, xy_m: tuple[float, float], surface_z_m: float,
             allowed: Sequence[str] = ()) -> str:
    """Carries the fruit in ``side``'s hand over ``xy_m``, lowers it onto ``surface_z_m``, releases and lifts.

    Returns:
        The name of the released object.

    Raises:
        SkillFailure: nothing is held, or a move is unreachable or collides.
    """
    driver, motion = context.driver, context.motion
    held, offset = held_offset(context, side)
    lift(context, side)
    centre_z = surface_z_m + motion.release_height_m + held.height_m / 2
    carry_z = max(centre_z, motion.carry_height_m - float(np.linalg.norm(offset)))
    carry_to(context, side, (xy_m[0], xy_m[1], carry_z), allowed)
    carry_to(context, side, (xy_m[0], xy_m[1], centre_z), allowed)
    driver.release(side)
    driver.advance(motion.release_wait_s)
    lift(context, side, (*allowed, held.name))
    return held.name


def at_place(context: SkillContext, name: str, xy_m: tuple[float, float], tolerance_m: float) -> bool:
    """True when object ``name`` rests within ``tolerance_m`` (planar) of ``xy_m``."""
    found = find(context.driver.detect(), name)
    return found is not None and planar_distance(found.position_m, np.array(xy_m)) <= tolerance_m
