"""Grasp and put-down primitives shared by the skills: top power grasps (``docs/fidelity.md``).

A grasp brings the palm (``palm`` frame) above the fruit, from above at carry height where reachable, then down
to ``hover_height_m`` above the grasp pose and onto the fruit until the palm is ``grasp_gap_m`` off its surface,
and asks the driver to close the hand; the driver itself refuses unless the fruit lies in the power-grasp position
(:mod:`skills.hand`). The palm faces down, or pitched by up to 0.35 rad (fingers down, wrist up) where a flat palm's
wrist or forearm would touch a fixture next to the fruit. The held fruit then touches the palm, and carrying
moves the palm so that the fruit's centre lands where it should."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

from skills.base import SkillContext, SkillFailure, planar_distance
from skills.driver import Detection
from skills.geometry import find
from skills.hand import grasp_palm_position_m
from skills.ik import DOWN, square_to
from skills.kinematics import Side, Vector
from skills.motion import FINGER_TURNS_RAD, chain_q, lift, move_chain, outward, plan_palm, plan_pose_path, solve, turned
from skills.plan_memo import PlanMemo

#: Up in the robot base frame.
UP: Final[Vector] = np.array([0.0, 0.0, 1.0])
#: Pitches (rad) of the hand tried for a top grasp: 0 is palm straight down (see :func:`grasp_frames`).
GRASP_PITCHES_RAD: Final[tuple[float, ...]] = (0.0, 0.2, 0.35, 0.6, 0.9)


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


def grasp_frames(toward_m: Sequence[float]) -> list[tuple[Vector, Vector]]:
    """Palm (normal, fingers) pairs tried for a top power grasp of an object at ``toward_m``, in order.

    The fingers point away from the robot turned by each of :data:`skills.motion.FINGER_TURNS_RAD` about the
    vertical; for each pitch of :data:`GRASP_PITCHES_RAD` the fingers tilt down by it and the palm normal tilts
    from straight down towards the wrist, which raises the wrist and forearm clear of the fixtures next to the
    object (flat palms first).
    """
    base = outward(toward_m)
    frames = []
    for pitch in GRASP_PITCHES_RAD:
        c, s = float(np.cos(pitch)), float(np.sin(pitch))
        for angle in FINGER_TURNS_RAD:
            along = turned(base, angle)
            frames.append((-c * UP - s * along, c * along - s * UP))
    return frames


def grasp(context: SkillContext, side: Side, name: str) -> None:
    """Picks object ``name`` with a top power grasp of ``side``'s hand and lifts it to the carry height.

    Of :func:`grasp_frames`, the first whose hover pose (``hover_height_m`` above the grasp pose) and descent are
    reachable and clear is used; the descent ends ``grasp_gap_m`` off the object along the palm normal.

    Raises:
        SkillFailure: the hand is busy, the object is unreachable, a move fails, or the driver refuses the grasp.
    """
    driver = context.driver
    if driver.held_object(side) is not None:
        raise SkillFailure(f"the {side} hand already holds {driver.held_object(side)}")
    target = detection(context, name)
    fruits = tuple(d.name for d in context.driver.detect() if d.kind == "fruit")
    path = grasp_path(context, side, target, fruits)
    for q in path[:-1]:
        move_chain(context, side, q, check=False)  # every segment was checked when planned
    try:
        move_chain(context, side, path[-1], allowed=(name,), check=False)
    except SkillFailure:
        # A descent stopped short by the fruit itself (fingers on its rim) ends timed out; the hand closes
        # anyway and the driver's grasp check decides. Any other outcome fails the grasp.
        if not context.trajectory_log or context.trajectory_log[-1].status != "timed_out":
            lift(context, side, fruits)
            raise
    try:
        close_hand(context, side, name)
    except SkillFailure:
        lift(context, side, fruits)
        raise
    lift(context, side, fruits)


def grasp_path(context: SkillContext, side: Side, target: Detection, fruits: Sequence[str],
               fallback: bool = True) -> list[Vector]:
    """Plans (moves nothing) the first clear grasp path of :func:`grasp_frames`: from above at carry height (clear
    of the fixtures), else straight to the hover pose, whose lift back to carry height is clear of the fixtures
    too; every frame with the first IK solver, then (unless ``fallback`` is False) every frame with the fallback
    solver. The lift is not part of the returned path.

    The lift may brush the other ``fruits``: they are light and free to move, and a hand closed on one fruit lifts
    it out from among its neighbours (the approach and descent still keep clear of them).

    Raises:
        SkillFailure: no frame of :func:`grasp_frames` gives a reachable, clear path (the last reason is given).
    """
    motion = context.motion
    last = "no grasp pose"
    memo = PlanMemo()  # the fallback pass repeats the first pass's solves and checks up to each failure
    for use_fallback in (False, True) if fallback else (False,):
        for normal, fingers in grasp_frames(tuple(float(v) for v in target.position_m)):
            palm = grasp_palm_position_m(target, normal, motion.grasp_gap_m)
            hover = palm + UP * motion.hover_height_m
            above = np.array([hover[0], hover[1], max(hover[2], motion.carry_height_m)])
            descent = [(tuple(hover), ()), (tuple(palm), (target.name,))]
            raised = ((float(palm[0]), float(palm[1]), max(float(palm[2]), motion.carry_height_m)), tuple(fruits))
            for waypoints in ([(tuple(above), ()), *descent], descent):
                try:  # the lift after the grasp is planned too (then not moved: lift() does it), so it is clear
                    return plan_pose_path(context, side, [*waypoints, raised], normal, fingers,
                                          fallback=use_fallback, memo=memo)[:-1]
                except SkillFailure as failure:
                    last = str(failure)
        if context.fallback_solver is None:
            break
    raise SkillFailure(last)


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
    passes), so the fruit lands where asked whichever way the palm faces. The finger directions tried start from
    the hand's current one (projected square to ``axis``), so a carry does not turn the wrist unless it must: a
    turned wrist's straight joint path swings the hand through the other arm's space.

    Raises:
        SkillFailure: nothing is held, or the move is unreachable or collides.
    """
    held, offset = held_offset(context, side)
    chain = context.kinematics.chains[side]
    goal = np.asarray(centre_m, dtype=np.float64)
    touching = (*allowed, held.name)
    q = plan_palm(context, side, tuple(goal - axis * float(np.linalg.norm(offset))), touching, axis=axis,
                  fingers=square_to(chain.palm_pose(chain_q(context, side)).rotation[:, 1],
                                    axis / float(np.linalg.norm(axis)), 1e-3))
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
