"""Hand-made memories and trained perceptual classes for the architecture tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from architecture.classifier import ClassifierConfig
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore


def make_store(seed: int = 0) -> PerceptualClassStore:
    """A store with the reference classifier and rules."""
    return PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(), np.random.default_rng(seed))


def train_region(store: PerceptualClassStore, cid: int, inside: Callable[[np.ndarray], bool],
                 rng: np.random.Generator, samples: int = 400) -> None:
    """Feeds ``samples`` random percepts labelled by ``inside`` (the first sample is a positive one)."""
    first = None
    while first is None:
        x = rng.uniform(size=10)
        if inside(x):
            first = x
    store.add_point(cid, first, True)
    for _ in range(samples):
        x = rng.uniform(size=10)
        store.add_point(cid, x, inside(x))
