"""The softmax draw: the written-out choice gives numpy's ``Generator.choice`` draws and leaves the same state."""

from __future__ import annotations

import numpy as np

from architecture import exactmath
from architecture.selection import softmax_choice, softmax_cumulative


def test_softmax_choice_draws_what_generator_choice_draws() -> None:
    cases = np.random.default_rng(7)
    for case in range(400):
        size = int(cases.integers(1, 12))
        names = [f"p{i}" for i in range(size)]
        values = cases.uniform(0.0, 1.0, size)
        if case % 4 == 0:
            values[: size // 2] = values[-1]  # ties
        activations = dict(zip(names, values.tolist(), strict=True))
        temperature = float(cases.choice([0.02, 0.3, 1.0, 5.0]))
        ours, numpys = np.random.default_rng(case), np.random.default_rng(case)
        for _ in range(20):
            scaled = values / temperature
            weights = np.array([exactmath.exp(v) for v in (scaled - scaled.max()).tolist()])
            expected = names[int(numpys.choice(size, p=weights / weights.sum()))]
            assert softmax_choice(names, activations, temperature, ours) == expected
        assert ours.bit_generator.state == numpys.bit_generator.state


def _cumulative_by_definition(values: list[float], temperature: float) -> list[float]:
    scaled = [v / temperature for v in values]
    weights = [exactmath.exp(v - max(scaled)) for v in scaled]
    total = 0.0
    for weight in weights:
        total = total + weight
    running, cumulative = 0.0, []
    for weight in weights:
        running = running + weight / total
        cumulative.append(running)
    return [value / cumulative[-1] for value in cumulative]


def test_softmax_cumulative_follows_its_definition_bit_for_bit() -> None:
    """Scaled values, the maximum subtracted, the engine's exp, a left-to-right sum (no pairwise or compensated
    sum, no numpy ``exp``), the normalised running sum divided by its last value."""
    cases = np.random.default_rng(11)
    for case in range(3000):
        size = int(cases.integers(1, 70))
        values = cases.uniform(0.0, 1.0, size) * float(cases.choice([1.0, 1e-3, 50.0]))
        if case % 5 == 0:
            values[: size // 2] = values[-1]  # ties
        temperature = float(cases.choice([0.02, 0.3, 1.0, 5.0]))
        ours = np.array(softmax_cumulative(values.tolist(), temperature))
        expected = np.array(_cumulative_by_definition(values.tolist(), temperature))
        assert ours.tobytes() == expected.tobytes(), (size, temperature)
