"""Cross-check: scripted skill sequences give the same semantic outcome on the twin and the discrete world.

Both worlds start from the same semantic situation (fruit side, scale side, size), with generators seeded alike so
the scale's verdict draw agrees; after every policy the hands, the scale's state and the reward sensors match.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import pytest

from tests.helpers import Situation, arrange_discrete, arrange_twin, discrete_world, twin_world
from twin.sim.embodied import EmbodiedWorld
from twin.world.base import Observation
from twin.world.discrete import DiscreteEventWorld
from twin.world.percept import PERCEPT_FIELDS
from twin.world.task import SCALE_INVALID, SCALE_VALID, Stage

F = {name: i for i, name in enumerate(PERCEPT_FIELDS)}


@pytest.fixture(scope="module")
def twin() -> Iterator[EmbodiedWorld]:
    made = twin_world()
    yield made
    made.close()


def _semantics(observation: Observation) -> dict[str, object]:
    percept = observation.percept
    return {
        "success": bool(observation.info["success"]),
        "left": percept[F["fruit_in_left_hand"]], "right": percept[F["fruit_in_right_hand"]],
        "scale_active": percept[F["scale_active"]], "scale_state": percept[F["scale_state"]],
        "fruit_side": float(np.sign(percept[F["fruit_angle"]] - 0.5)),
        "sensors": {k: round(v, 6) for k, v in observation.sensors.items()},
    }


def _prepare(twin: EmbodiedWorld, situation: Situation, seed: int,
             stage: Stage = Stage.CLASSIFY) -> DiscreteEventWorld:
    reference = discrete_world(stage)
    from twin.world.task import iteration_for_stage

    twin.set_iteration(iteration_for_stage(stage, twin.config))
    arrange_discrete(reference, situation)
    arrange_twin(twin, situation)
    reference.rng = np.random.default_rng(seed)
    twin.rng = np.random.default_rng(seed)
    return reference


def _run_both(twin: EmbodiedWorld, reference: DiscreteEventWorld, policies: Sequence[str]) -> list[dict[str, object]]:
    outcomes = []
    for policy in policies:
        expected = _semantics(reference.execute(policy))
        got = _semantics(twin.execute(policy))
        assert got == expected, (policy, got, expected, twin.last_skill)
        outcomes.append(got)
    return outcomes


def _sort_by_verdict(twin: EmbodiedWorld, reference: DiscreteEventWorld) -> str:
    assert twin.task.scale_active and reference.task.scale_active
    assert twin.task.scale_state == reference.task.scale_state
    return "accept_fruit" if twin.task.scale_state == SCALE_VALID else "discard_fruit"


@pytest.mark.parametrize(("side", "seed", "verdict"), [
    ("right", 0, SCALE_VALID),
    ("left", 2, SCALE_INVALID),
    ("left", 1, SCALE_VALID),
    ("right", 3, SCALE_INVALID),
])
def test_classify_a_fruit_on_the_scale_side(twin: EmbodiedWorld, side: str, seed: int, verdict: int) -> None:
    reference = _prepare(twin, Situation(side, side), seed)  # type: ignore[arg-type]
    _run_both(twin, reference, ["pick_fruit", "test_fruit"])
    assert twin.task.scale_state == verdict
    outcomes = _run_both(twin, reference, [_sort_by_verdict(twin, reference)])
    assert outcomes[-1]["sensors"] == {"place": 1.0, "classify": 1.0, "progress": 1.0}


def test_wrong_sort_gives_no_reward(twin: EmbodiedWorld) -> None:
    reference = _prepare(twin, Situation("right", "right"), 0)  # seed 0: valid
    outcomes = _run_both(twin, reference, ["pick_fruit", "test_fruit", "discard_fruit"])
    assert outcomes[-1]["sensors"]["classify"] == 0.0  # type: ignore[index]
    assert outcomes[-1]["scale_active"] == 0.0


def test_hand_over_then_classify(twin: EmbodiedWorld) -> None:
    reference = _prepare(twin, Situation("left", "right", size_m=0.06), 0)
    outcomes = _run_both(twin, reference, ["pick_fruit", "change_hands", "test_fruit"])
    assert outcomes[1]["right"] == 1.0 and outcomes[1]["fruit_side"] == 1.0  # now in the right hand, right side
    _run_both(twin, reference, [_sort_by_verdict(twin, reference)])


def test_big_fruit_is_placed_and_repicked(twin: EmbodiedWorld) -> None:
    reference = _prepare(twin, Situation("right", "left", size_m=0.095), 2)
    outcomes = _run_both(twin, reference, ["pick_fruit", "change_hands", "place_fruit", "pick_fruit", "test_fruit"])
    assert not outcomes[1]["success"]  # too big to hand over
    assert outcomes[3]["left"] == 1.0  # re-picked by the other arm
    _run_both(twin, reference, [_sort_by_verdict(twin, reference)])


def test_failing_preconditions_are_no_ops_on_both(twin: EmbodiedWorld) -> None:
    reference = _prepare(twin, Situation("right", "left"), 0)
    outcomes = _run_both(twin, reference, ["test_fruit", "place_fruit", "change_hands", "ask_nicely",
                                           "pick_fruit", "pick_fruit", "accept_fruit", "test_fruit"])
    assert [o["success"] for o in outcomes] == [False, False, False, False, True, False, False, False]


def test_place_stage_rewards_a_fruit_on_the_centre_spot(twin: EmbodiedWorld) -> None:
    reference = _prepare(twin, Situation("left", "left"), 0, stage=Stage.PLACE)
    outcomes = _run_both(twin, reference, ["pick_fruit", "place_fruit"])
    assert outcomes[0]["sensors"]["place"] == 0.0  # type: ignore[index]
    assert outcomes[1]["sensors"]["place"] == 1.0  # type: ignore[index]
