"""Inverse kinematics of one arm's hand frame: a damped-least-squares solver and a pin-pink QP solver.

Both are pure functions of a chain, a seed configuration and an :class:`IkTarget`, and both return an
:class:`IkSolution`; the task is the position of a hand frame (fingertip or palm) plus, optionally, its x axis
(roll about it is left free), inside joint limits. ``skills/bench_ik.py`` measures them on the same targets.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Final, Literal, Protocol

import numpy as np
import pinocchio as pin

from skills.kinematics import ChainModel, HandFrame, Vector

DOWN: Vector = np.array([0.0, 0.0, -1.0])


def square_to(direction: Vector, unit_axis: Vector, min_norm: float) -> Vector | None:
    """``direction`` with its component along ``unit_axis`` removed, as a unit vector (Gram-Schmidt).

    Returns None when the remainder is shorter than ``min_norm`` (``direction`` nearly along the axis).
    """
    square = np.asarray(direction, dtype=np.float64) - unit_axis * float(direction @ unit_axis)
    norm = float(np.linalg.norm(square))
    return square / norm if norm >= min_norm else None


@dataclass(frozen=True)
class IkTarget:
    """What a hand frame should reach (robot base frame).

    Attributes:
        position_m: position of the hand frame.
        approach_axis: unit vector the frame's x axis should point along (the fingertip's approach direction, the
            palm's normal); None = position only.
        lock_torso: keep the torso lift at its seed value (used when the other arm holds something).
        frame: which hand frame (``tip`` or ``palm``, see :mod:`skills.kinematics`).
        second_axis: unit vector the frame's y axis should point along too (fixes the roll: with ``palm``, the
            fingers' direction); None = roll free. Needs ``approach_axis``, orthogonal to it.
    """

    position_m: Vector
    approach_axis: Vector | None = None
    lock_torso: bool = False
    frame: HandFrame = "tip"
    second_axis: Vector | None = None


@dataclass(frozen=True)
class IkSolution:
    """Outcome of one IK solve.

    Attributes:
        success: the tolerances were met.
        q: the final chain configuration (also on failure: the best attempt).
        position_error_m: remaining fingertip position error.
        axis_error_rad: remaining approach-axis error (0 for position-only targets).
        iterations: solver iterations used over all attempts.
        solve_time_s: wall time of the solve.
    """

    success: bool
    q: Vector
    position_error_m: float
    axis_error_rad: float
    iterations: int
    solve_time_s: float


@dataclass(frozen=True)
class IkSettings:
    """Solver settings (``sim-stack.md`` section 2 values).

    Attributes:
        position_tolerance_m: position tolerance.
        axis_tolerance_rad: approach-axis tolerance.
        max_iterations: iterations per attempt.
        restarts: extra attempts from perturbed seeds after a failed one.
        damping: DLS damping lambda.
        pink_dt_s: pink's integration step per iteration.
        posture_cost: pink posture-task weight (towards the seed).
        torso_weight: DLS weight of the torso lift against the arm joints (< 1: the arm moves first; the torso is
            limited to 0.07 m/s, so every centimetre of lift costs 0.14 s).
    """

    position_tolerance_m: float = 1e-3
    axis_tolerance_rad: float = 0.02
    max_iterations: int = 200
    restarts: int = 3
    damping: float = 1e-3
    pink_dt_s: float = 0.5
    posture_cost: float = 1e-3
    torso_weight: float = 0.02


class IkSolver(Protocol):
    """An IK solver: chain, seed and target in, solution out (never raises for unreachable targets)."""

    def __call__(self, chain: ChainModel, seed: Vector, target: IkTarget,
                 settings: IkSettings = ...) -> IkSolution: ...


def _cross(a: Vector, b: Vector) -> Vector:
    """Cross product of two 3-vectors (``np.cross`` costs ~50 us a call in this loop; this ~2 us)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _errors(chain: ChainModel, q: Vector, target: IkTarget) -> tuple[Vector, Vector, pin.SE3]:
    pose = chain.frame_pose(q, target.frame)
    position_error = target.position_m - pose.translation
    if target.approach_axis is None:
        return position_error, np.zeros(3), pose
    rotation = pose.rotation
    axis_error = _cross(rotation[:, 0], target.approach_axis)
    if target.second_axis is None:
        return position_error, axis_error, pose
    return position_error, np.concatenate([axis_error, _cross(rotation[:, 1], target.second_axis)]), pose


def _norm(vector: Vector) -> float:
    """Euclidean norm of a 1-D vector, the same bits as ``np.linalg.norm`` (which is ``sqrt(x.dot(x))`` there)."""
    return math.sqrt(float(vector.dot(vector)))


def _axis_angle(axis_error: Vector) -> float:
    return max(float(np.arcsin(min(1.0, _norm(axis_error[start:start + 3]))))
               for start in range(0, len(axis_error), 3))


def _converged(position_error: Vector, axis_error: Vector, settings: IkSettings,
               position_norm_m: float | None = None) -> bool:
    position_norm = _norm(position_error) if position_norm_m is None else position_norm_m
    return position_norm < settings.position_tolerance_m and _axis_angle(axis_error) < settings.axis_tolerance_rad


def _seeds(chain: ChainModel, seed: Vector, target: IkTarget, settings: IkSettings) -> list[Vector]:
    generator = np.random.default_rng(0)  # local and fixed: restarts are deterministic and leave the run's RNG alone
    seeds = [np.clip(seed, chain.lower, chain.upper)]
    for _ in range(settings.restarts):
        noise = generator.uniform(-0.6, 0.6, size=seed.shape)
        if target.lock_torso:
            noise[0] = 0.0
        seeds.append(np.clip(seed + noise, chain.lower, chain.upper))
    return seeds


#: An attempt (DLS or pink) stops early when its error has not shrunk by this factor over
#: :data:`STALL_ITERATIONS` iterations (``docs/fidelity.md``, "IK attempts that stall").
STALL_FACTOR: Final[float] = 0.99
STALL_ITERATIONS: Final[int] = 25


def _stalled(history: list[float], position_error: Vector, axis_error: Vector,
             position_norm_m: float | None = None) -> bool:
    """Appends this iteration's error size (position m + axis sines) to ``history`` and says whether the attempt
    stalled: the size is above :data:`STALL_FACTOR` times the size :data:`STALL_ITERATIONS` iterations ago."""
    size = (_norm(position_error) if position_norm_m is None else position_norm_m) + _norm(axis_error)
    history.append(size)
    return len(history) > STALL_ITERATIONS and size > STALL_FACTOR * history[-1 - STALL_ITERATIONS]


def _dls_attempt(chain: ChainModel, q: Vector, target: IkTarget, settings: IkSettings) -> tuple[Vector, int]:
    columns = slice(1, None) if target.lock_torso else slice(0, None)
    n_columns = chain.model.nq - (1 if target.lock_torso else 0)
    weights = np.ones(n_columns)
    if not target.lock_torso:
        weights[0] = settings.torso_weight
    n_rows = 3 if target.approach_axis is None else 6 if target.second_axis is None else 9
    damping = settings.damping * np.eye(n_rows)
    rows = np.empty((n_rows, n_columns))
    error = np.empty(n_rows)
    history: list[float] = []
    for iteration in range(1, settings.max_iterations + 1):
        position_error, axis_error, pose = _errors(chain, q, target)
        position_norm = _norm(position_error)
        if _converged(position_error, axis_error, settings, position_norm):
            return q, iteration
        if _stalled(history, position_error, axis_error, position_norm):
            return q, iteration  # stalled: a restart or another candidate is the better use of the time
        jacobian = chain.frame_jacobian(q, target.frame)[:, columns]
        rows[:3] = jacobian[:3]
        error[:3] = position_error
        if n_rows > 3:
            angular = jacobian[3:]
            rotation = pose.rotation
            for block in range(1, n_rows // 3):
                axis = rotation[:, block - 1]
                rows[3 * block:3 * block + 3] = angular - axis[:, None] * (axis @ angular)  # (I - a a^T) J: roll free
            error[3:] = axis_error
        weighted = rows * weights
        step = weights * (weighted.T @ np.linalg.solve(weighted @ weighted.T + damping, error))
        q = q.copy()
        q[columns] += step
        np.clip(q, chain.lower, chain.upper, out=q)
    return q, settings.max_iterations


def _finish(chain: ChainModel, q: Vector, target: IkTarget, settings: IkSettings, iterations: int,
            start: float) -> IkSolution:
    position_error, axis_error, _ = _errors(chain, q, target)
    return IkSolution(_converged(position_error, axis_error, settings), q,
                      float(np.linalg.norm(position_error)), _axis_angle(axis_error), iterations,
                      time.perf_counter() - start)


def _solve_with_restarts(attempt: AttemptFn, chain: ChainModel, seed: Vector, target: IkTarget,
                         settings: IkSettings) -> IkSolution:
    start = time.perf_counter()
    total = 0
    best: IkSolution | None = None
    for initial in _seeds(chain, seed, target, settings):
        q, used = attempt(chain, initial, target, settings)
        total += used
        solution = _finish(chain, q, target, settings, total, start)
        if solution.success:
            return solution
        if best is None or solution.position_error_m < best.position_error_m:
            best = solution
    assert best is not None
    return IkSolution(False, best.q, best.position_error_m, best.axis_error_rad, total, time.perf_counter() - start)


class AttemptFn(Protocol):
    def __call__(self, chain: ChainModel, q: Vector, target: IkTarget,
                 settings: IkSettings) -> tuple[Vector, int]: ...


def solve_dls(chain: ChainModel, seed: Vector, target: IkTarget, settings: IkSettings = IkSettings()) -> IkSolution:
    """Weighted damped least squares ``dq = W J^T (J W^2 J^T + lambda I)^-1 e`` with joint clipping and restarts.

    ``W`` is 1 for the arm joints and ``settings.torso_weight`` for the torso. The approach-axis rows are projected
    orthogonal to the current axis, so roll about it stays free.
    """
    return _solve_with_restarts(_dls_attempt, chain, seed, target, settings)


@dataclass
class _PinkTasks:
    """pink's tasks and limits for one chain (built once per chain and reused)."""

    frame: object
    posture: object
    limits: list[object] = field(default_factory=list)


def _pink_tasks(chain: ChainModel, settings: IkSettings, hand_frame: HandFrame) -> _PinkTasks:
    from pink.limits import ConfigurationLimit
    from pink.tasks import FrameTask, PostureTask

    key = f"pink_{hand_frame}"
    tasks = chain.solver_cache.get(key)
    if not isinstance(tasks, _PinkTasks):
        frame = FrameTask(chain.model.frames[chain.frame_id(hand_frame)].name, position_cost=1.0,
                          orientation_cost=[0.0, 1.0, 1.0])  # local axes: roll about the approach (x) is free
        tasks = _PinkTasks(frame, PostureTask(cost=settings.posture_cost), [ConfigurationLimit(chain.model)])
        chain.solver_cache[key] = tasks
    return tasks


def _rotation_with_x(axis: Vector, current: pin.SE3) -> Vector:
    x = axis / np.linalg.norm(axis)
    y = square_to(current.rotation[:, 1], x, 1e-6)
    if y is None:
        y = np.cross(x, np.array([1.0, 0.0, 0.0]))
        y = y / np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def _pink_attempt(chain: ChainModel, q: Vector, target: IkTarget, settings: IkSettings) -> tuple[Vector, int]:
    import pink

    tasks = _pink_tasks(chain, settings, target.frame)
    configuration = pink.Configuration(chain.model, chain.data, q.copy())
    current = chain.frame_pose(q, target.frame)
    rotation = current.rotation if target.approach_axis is None else _rotation_with_x(target.approach_axis, current)
    if target.approach_axis is not None and target.second_axis is not None:
        x = target.approach_axis / np.linalg.norm(target.approach_axis)
        y = target.second_axis / np.linalg.norm(target.second_axis)
        rotation = np.column_stack([x, y, np.cross(x, y)])
    frame_task = tasks.frame
    frame_task.set_orientation_cost([0.0, 0.0, 0.0] if target.approach_axis is None  # type: ignore[attr-defined]
                                    else [0.0, 1.0, 1.0] if target.second_axis is None else [1.0, 1.0, 1.0])
    frame_task.set_target(pin.SE3(rotation, np.asarray(target.position_m, dtype=np.float64)))  # type: ignore[attr-defined]
    tasks.posture.set_target(q.copy())  # type: ignore[attr-defined]
    history: list[float] = []
    for iteration in range(1, settings.max_iterations + 1):
        position_error, axis_error, _ = _errors(chain, configuration.q, target)
        position_norm = _norm(position_error)
        if _converged(position_error, axis_error, settings, position_norm) or _stalled(
                history, position_error, axis_error, position_norm):
            return np.array(configuration.q), iteration
        velocity = pink.solve_ik(configuration, [frame_task, tasks.posture], settings.pink_dt_s, solver="daqp",
                                 limits=tasks.limits, safety_break=False)
        configuration.integrate_inplace(velocity, settings.pink_dt_s)
    return np.array(configuration.q), settings.max_iterations


def solve_pink(chain: ChainModel, seed: Vector, target: IkTarget, settings: IkSettings = IkSettings()) -> IkSolution:
    """pin-pink differential IK: frame task on the fingertip (roll free), posture task, configuration limits (daqp).

    Targets with a locked torso go to :func:`solve_dls`: zeroing pink's torso velocity after the QP leaves the
    arm short of the target (measured: no locked-torso hand-over pose converged), while DLS simply drops the
    torso column.
    """
    if target.lock_torso:
        return solve_dls(chain, seed, target, settings)
    return _solve_with_restarts(_pink_attempt, chain, seed, target, settings)


IkSolverName = Literal["dls", "pink"]


def ik_solver(name: IkSolverName) -> IkSolver:
    """Returns the solver called ``name`` (an explicit registry, no name lookup on attributes)."""
    solvers: dict[str, IkSolver] = {"dls": solve_dls, "pink": solve_pink}
    return solvers[name]
