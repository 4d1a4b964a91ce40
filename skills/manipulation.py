"""Grasp and put-down primitives shared by the skills: palm-down power grasps (``docs/fidelity.md``).

A grasp brings the palm (``palm`` frame, normal pointing down) over the fruit, descends until the palm is
``grasp_gap_m`` above the fruit's top and asks the driver to close the hand; the driver itself refuses unless the
fruit lies in the power-grasp position (:mod:`skills.hand`). The held fruit then touches the palm, and carrying
moves the palm so that the fruit's centre lands where it should.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.base import SkillContext, SkillFailure, planar_distance
from skills.driver import Detection
from skills.geometry import find
from skills.ik import DOWN
from skills.kinematics import Side
from skills.motion import chain_q, lift, move_chain, plan_palm, plan_palm_pair, solve


def detection(context: SkillContext, name: str) -> Detection:
    """The current detection of ``name``.

    Raises:
        SkillFailure: perception does not see it.
    """
    found = find(context.driver.detect(), name)
    if found is None:
        raise SkillFailure(f"{name} is not detected")
    return found


def close_hand(context: SkillContext, side: Side, name: str) -> None:
    """Asks the driver to close ``side``'s hand on ``name``.

    Raises:
        SkillFailure: the driver refused (too far, hand busy, not graspable, disconnected), with its message.
    """
    result = context.driver.attach(side, name)
    if not result.ok:
        raise SkillFailure(f"the {side} hand could not hold {name}: {result.status}: {result.message}")


def grasp(context: SkillContext, side: Side, name: str) -> None:
    """Picks object ``name`` with a palm-down power grasp of ``side``'s hand and lifts it to the carry height.

    Raises:
        SkillFailure: the hand is busy, the object is unreachable, a move fails, or the driver refuses the grasp.
    """
    driver, motion = context.driver, context.motion
    if driver.held_object(side) is not None:
        raise SkillFailure(f"the {side} hand already holds {driver.held_object(side)}")
    target = detection(context, name)
    x, y = float(target.position_m[0]), float(target.position_m[1])
    top = target.top_z_m
    pre_q, grasp_q = plan_palm_pair(context, side, (x, y, top + motion.hover_height_m),
                                    then_m=(x, y, top + motion.grasp_gap_m), then_allowed=(name,))
    assert grasp_q is not None
    move_chain(context, side, pre_q)
    move_chain(context, side, grasp_q, allowed=(name,), check=False)  # the descent checked with the hover pose
    try:
        close_hand(context, side, name)
    except SkillFailure:
        lift(context, side)
        raise
    lift(context, side)


def held_offset(context: SkillContext, side: Side) -> tuple[Detection, np.ndarray]:
    """The object in ``side``'s hand and its centre expressed in the palm frame (constant while held).

    Raises:
        SkillFailure: nothing is held.
    """
    name = context.driver.held_object(side)
    if name is None:
        raise SkillFailure(f"the {side} hand holds nothing")
    held = detection(context, name)
    chain = context.kinematics.chains[side]
    pose = chain.palm_pose(chain_q(context, side))
    return held, pose.rotation.T @ (held.position_m - pose.translation)


def carry_to(context: SkillContext, side: Side, centre_m: tuple[float, float, float],
             allowed: Sequence[str] = (), axis: np.ndarray = DOWN) -> None:
    """Moves ``side``'s hand (palm normal along ``axis``) so that the held object's centre lands on ``centre_m``.

    The palm target is corrected by the object's offset in the palm frame at the solved orientation (two IK
    passes), so the fruit lands where asked whichever way the palm faces.

    Raises:
        SkillFailure: nothing is held, or the move is unreachable or collides.
    """
    held, offset = held_offset(context, side)
    chain = context.kinematics.chains[side]
    goal = np.asarray(centre_m, dtype=np.float64)
    touching = (*allowed, held.name)
    q = plan_palm(context, side, tuple(goal - axis * float(np.linalg.norm(offset))), touching, axis=axis)
    fingers = chain.palm_pose(q).rotation[:, 1]
    for _ in range(2):
        rotation = chain.palm_pose(q).rotation
        q = solve(context, side, goal - rotation @ offset, axis=axis, seed=q, fingers=fingers)
    move_chain(context, side, q, touching)


def put_down(context: SkillContext, side: Side, xy_m: tuple[float, float], bottom_z_m: float,
             allowed: Sequence[str] = ()) -> str:
    """Carries the fruit in ``side``'s hand over ``xy_m``, lowers its bottom to ``bottom_z_m``, releases, lifts.

    Returns:
        The name of the released object.

    Raises:
        SkillFailure: nothing is held, or a move is unreachable or collides.
    """
    driver, motion = context.driver, context.motion
    held, offset = held_offset(context, side)
    lift(context, side)
    centre_z = bottom_z_m + held.height_m / 2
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
