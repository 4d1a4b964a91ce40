"""The softmax draw: the written-out choice gives numpy's ``Generator.choice`` draws and leaves the same state."""

from __future__ import annotations

import numpy as np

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
            weights = np.exp(scaled - scaled.max())
            expected = names[int(numpys.choice(size, p=weights / weights.sum()))]
            assert softmax_choice(names, activations, temperature, ours) == expected
        assert ours.bit_generator.state == numpys.bit_generator.state


def test_softmax_cumulative_is_the_array_code_bit_for_bit() -> None:
    cases = np.random.default_rng(11)
    for case in range(3000):
        size = int(cases.integers(1, 70))
        values = cases.uniform(0.0, 1.0, size) * float(cases.choice([1.0, 1e-3, 50.0]))
        if case % 5 == 0:
            values[: size // 2] = values[-1]  # ties
        temperature = float(cases.choice([0.02, 0.3, 1.0, 5.0]))
        scaled = values / temperature
        weights = np.exp(scaled - scaled.max())
        expected = np.cumsum(weights / weights.sum())
        expected /= expected[-1]
        ours = np.array(softmax_cumulative(values.tolist(), temperature))
        assert ours.tobytes() == expected.tobytes(), (size, temperature)
