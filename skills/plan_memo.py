"""A memo of the pure calls of one plan: IK solves and path collision checks while nothing moves.

A grasp plan tries every grasp frame with the first IK solver, then again with the fallback solver after it
(:func:`skills.manipulation.grasp_path`); its second pass repeats the first pass's solves and path checks up to
each first-solver failure. Both are meant to be pure functions of their inputs while the plan moves nothing (the
solvers of :mod:`skills.ik` are deterministic, a path check poses the robot and restores it), so within one plan a
repeated call returns the recorded result without the second computation. Measured: a twin run with the memo
parts from one without it (seed 0, trial 194), so some solve still depends on what ran before it
(``docs/body.md``, "Hidden state in planning").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

from skills.ik import IkSolution, IkSolver, IkTarget
from skills.kinematics import Side, Vector

SolveKey = tuple[object, ...]
PathKey = tuple[Side, bytes, bytes, tuple[str, ...]]
_K = TypeVar("_K")
_V = TypeVar("_V")


def _bytes(vector: Vector | None) -> bytes | None:
    return None if vector is None else vector.tobytes()


def solve_key(solver: IkSolver, side: Side, start: Vector, target: IkTarget) -> SolveKey:
    """The memo key of one IK solve: the solver, the arm, the start configuration's bits and the target's."""
    return (solver, side, start.tobytes(), target.position_m.tobytes(), _bytes(target.approach_axis),
            target.lock_torso, target.frame, _bytes(target.second_axis))


@dataclass
class PlanMemo:
    """Recorded results of one plan's IK solves and path checks (valid only while nothing moves).

    Attributes:
        solutions: IK solutions by :func:`solve_key`.
        paths: first collision ("" = clear) by arm, start bits, goal bits and allowed objects.
    """

    solutions: dict[SolveKey, IkSolution] = field(default_factory=dict)
    paths: dict[PathKey, str] = field(default_factory=dict)

    def solve(self, key: SolveKey, compute: Callable[[], IkSolution]) -> IkSolution:
        """The recorded solution for ``key``, or ``compute()`` recorded."""
        return _recalled(self.solutions, key, compute)

    def path(self, side: Side, start: Vector, goal: Vector, allowed: Sequence[str],
             compute: Callable[[], str]) -> str:
        """The recorded first collision of the path from ``start`` to ``goal``, or ``compute()`` recorded."""
        return _recalled(self.paths, (side, start.tobytes(), goal.tobytes(), tuple(allowed)), compute)


def _recalled(table: dict[_K, _V], key: _K, compute: Callable[[], _V]) -> _V:
    if key not in table:
        table[key] = compute()
    return table[key]
