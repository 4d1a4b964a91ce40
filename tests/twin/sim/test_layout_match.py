"""The discrete world on the twin layout gives the PyBullet twin's percept distribution (slow: physics).

Tolerances, per percept field in normalised units (0.01 of a distance field is 1.7 cm, of an angle 0.028 rad):
over 200 resets, 1-Wasserstein distance and |mean difference| at most 0.005; over every percept of 12 scripted
classification trials (about 60 percepts each world), at most 0.02. The resets are drawn from the same seeds, so
what remains is the physics (fruit settling, a start grasp lifting the fruit) and, in the trials, where a fruit
comes to rest on the scale, a basket or the centre spot, and the skills the twin's body cannot always do and the
discrete world always does (``docs/fidelity.md``, "Twin skill failures"): a pick no top power grasp reaches
clear, a hand-over whose arms would touch. Each such failure can add a percept to a trial. Measured with body v2:
55 percepts in each world, at most 0.012 (``fruit_angle``); the earlier fingertip grasps, which attached at any
distance, gave 0.02.
"""

from __future__ import annotations

import numpy as np
import pytest

from twin.env.factory import make_world
from twin.experiment.world_match import compare_fields, reset_percepts, scripted_percepts
from twin.world.config import WorldConfig

pytestmark = pytest.mark.slow

TWIN = WorldConfig(layout_name="twin")
RESET_TOLERANCE = 0.005
TRIAL_TOLERANCE = 0.02


@pytest.fixture(scope="module")
def worlds():  # type: ignore[no-untyped-def]
    discrete = make_world("discrete", TWIN, np.random.default_rng(0))
    twin = make_world("twin", TWIN, np.random.default_rng(0))
    yield discrete, twin
    twin.close()


def test_reset_percepts_match_the_twin(worlds) -> None:  # type: ignore[no-untyped-def]
    discrete, twin = worlds
    for match in compare_fields(reset_percepts(discrete, TWIN, range(200)), reset_percepts(twin, TWIN, range(200))):
        assert match.wasserstein <= RESET_TOLERANCE, match
        assert match.mean_difference <= RESET_TOLERANCE, match


def test_scripted_trial_percepts_match_the_twin(worlds) -> None:  # type: ignore[no-untyped-def]
    discrete, twin = worlds
    seeds = range(1000, 1012)
    a, b = scripted_percepts(discrete, TWIN, seeds), scripted_percepts(twin, TWIN, seeds)
    assert len(a) >= 36 and len(b) >= 36
    for match in compare_fields(a, b):
        assert match.wasserstein <= TRIAL_TOLERANCE, match
        assert match.mean_difference <= TRIAL_TOLERANCE, match
