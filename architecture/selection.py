"""Policy selection: softmax over the active candidate policies (``reference-architecture.md`` section 5.3)."""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Mapping, Sequence
from itertools import accumulate

import numpy as np

from architecture.exactmath import exp


def softmax_cumulative(values: Sequence[float], temperature: float) -> list[float]:
    """The cumulative softmax probabilities of ``values / temperature`` that ``Generator.choice`` searches.

    On Python floats, in a fixed order, with the same bits on every CPU: the scaled values, their maximum
    subtracted, :func:`architecture.exactmath.exp` of each (not numpy's CPU-dispatched ``exp``), the weights summed
    left to right, each weight divided by that sum, the quotients summed in order (``cumsum``) and divided by the
    last sum, as ``Generator.choice(p=...)`` normalises them.
    """
    scaled = [value / temperature for value in values]
    top = max(scaled)
    weights = [exp(value - top) for value in scaled]
    total = 0.0
    for weight in weights:
        total += weight
    cumulative = list(accumulate(weight / total for weight in weights))
    last = cumulative[-1]
    return [value / last for value in cumulative]


def softmax_choice(candidates: Sequence[str], activations: Mapping[str, float], temperature: float,
                   rng: np.random.Generator) -> str:
    """Draws one of ``candidates`` with probability softmax(activation / temperature), using ``rng``.

    The draw is numpy's ``rng.choice(len(candidates), p=weights)`` written out: the cumulative sum of the
    probabilities divided by its last value (:func:`softmax_cumulative`), one ``rng.random()``, the first index
    whose cumulative value exceeds it (``searchsorted`` on the right, here ``bisect_right``). That is the same
    arithmetic and the same single draw, so the same choices, without the argument checks that were three
    quarters of the call (``tests/architecture/test_selection.py``). Activations are finite.
    """
    cumulative = softmax_cumulative([activations[c] for c in candidates], temperature)
    return candidates[bisect_right(cumulative, rng.random())]


def argmax_choice(candidates: Sequence[str], activations: Mapping[str, float]) -> str:
    """The candidate with the highest activation (the first in order on a tie); draws nothing."""
    return max(candidates, key=lambda c: activations[c])


def select_policy(policies: Sequence[str], activations: Mapping[str, float], to_test: Sequence[str],
                  threshold: float, temperature: float, rng: np.random.Generator, choice: str = "softmax") -> str:
    """Picks a policy among those above ``threshold`` that are still in ``to_test``.

    ``choice`` is ``softmax`` (:func:`softmax_choice`) or ``argmax`` (:func:`argmax_choice`). With no candidate
    (never in the experiments: novelty is always active), a uniform choice from ``to_test``.
    """
    allowed = set(to_test)
    candidates = [p for p in policies if activations[p] > threshold and p in allowed]
    if not candidates:
        pool = [p for p in policies if p in allowed] or list(policies)
        return pool[int(rng.integers(len(pool)))]
    if choice == "argmax":
        return argmax_choice(candidates, activations)
    return softmax_choice(candidates, activations, temperature, rng)
