"""The cached ``probs`` of the class store give the bits of a fresh evaluation after every kind of change."""

from __future__ import annotations

import numpy as np

from architecture.classifier import ClassifierConfig
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore


def _fresh(store: PerceptualClassStore, x: np.ndarray) -> np.ndarray:
    n = store.n_classes
    raw = store.bank.prob_all(x)
    flags = np.array([store.has_points(c) for c in range(n)]), np.array([store.has_antipoints(c) for c in range(n)])
    return np.where(flags[0], np.where(flags[1], np.where(raw < 0.01, 0.0, raw), 1.0), 0.0)


def test_cached_probs_follow_every_change() -> None:
    rng = np.random.default_rng(5)
    store = PerceptualClassStore(ClassifierConfig(epochs=2), PerceptualClassConfig(), rng)
    x = rng.uniform(size=10)
    a = store.create()
    first = store.probs(x)
    assert store.probs(x.copy()) is first and not first.flags.writeable  # same point: the cached array
    assert list(first) == [0.0]
    store.add_point(a, x, True)  # flag: points -> prob 1
    assert list(store.probs(x)) == [1.0]
    b = store.create()  # a new class
    assert store.probs(x).shape == (2,)
    store.add_point(a, rng.uniform(size=10), False)  # flag: anti-points -> the network decides
    np.testing.assert_array_equal(store.probs(x), _fresh(store, x))
    for _ in range(30):  # samples that train (the bank's weights change) and samples that do not
        store.add_point(a, rng.uniform(size=10), bool(rng.uniform() < 0.5))
        store.add_point(b, rng.uniform(size=10), True)
        assert store.probs(x).tobytes() == _fresh(store, x).tobytes()
    other = rng.uniform(size=10)
    assert store.probs(other).tobytes() == _fresh(store, other).tobytes()
    store.bank.train(a, rng.uniform(size=(20, 10)), rng.uniform(size=20) < 0.5, rng)  # direct bank training
    assert store.probs(other).tobytes() == _fresh(store, other).tobytes()
