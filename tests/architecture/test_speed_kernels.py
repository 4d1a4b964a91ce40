"""The fast paths give the same bits as the plain ones: the numpy kernel's fused training loop against one
``train_step`` per mini-batch, and the cached ``probs`` against a fresh evaluation after every kind of change.
(The compiled kernel is checked within float32 tolerance in ``test_compiled_kernel.py``.)"""

from __future__ import annotations

import numpy as np
import pytest

from architecture.classifier import ClassifierBank, ClassifierConfig
from architecture.numeric_provenance import numpy_blas_core
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore


def _box(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = rng.uniform(size=(n, 10))
    y = np.all((x[:, :3] > 0.3) & (x[:, :3] < 0.7), axis=1) | (rng.uniform(size=n) < 0.2)
    return x, y


@pytest.mark.parametrize("n", [1, 37, 130, 400])
def test_fused_training_equals_one_train_step_per_batch_bitwise(n: int) -> None:
    """The numpy kernel's fused loop (``training_kernel="numpy"``) gives the bits of one step per batch on
    OpenBLAS's SkylakeX kernel (AVX-512 CPUs, pinned by :mod:`architecture.runtime`), on which the documented
    reproductions ran; elsewhere the same values to float32 rounding."""
    cfg = ClassifierConfig(epochs=4)
    fused = ClassifierBank(cfg, training_kernel="numpy", numpy_kernel="loop")
    plain = ClassifierBank(cfg, training_kernel="numpy")
    rng = np.random.default_rng(n)
    data_rng = np.random.default_rng(100 + n)
    state = rng.bit_generator.state
    slot = fused.allocate(rng)
    replay = np.random.default_rng()
    replay.bit_generator.state = state
    assert plain.allocate(replay) == slot
    x, y = _box(data_rng, n)
    for _call in range(2):  # the second call is warm-started
        state = rng.bit_generator.state
        assert fused.train(slot, x, y, rng) == cfg.epochs
        replay.bit_generator.state = state
        order = np.argsort(replay.random((cfg.epochs, n)), axis=1)
        n_pos = int(y.sum())
        w_pos = n / (2.0 * n_pos) if n_pos else 1.0
        w_neg = n / (2.0 * (n - n_pos)) if n - n_pos else 1.0
        weight = np.where(y, np.float32(w_pos), np.float32(w_neg)).astype(np.float32)
        for epoch in range(cfg.epochs):
            for start in range(0, n, cfg.batch_size):
                idx = order[epoch, start:start + cfg.batch_size]
                plain.train_step(slot, x[idx], y[idx], weight[idx])
    assert fused.steps(slot) == plain.steps(slot) == 2 * cfg.epochs * -(-n // cfg.batch_size)
    if numpy_blas_core().lower() == "skylakex" or n == 1:
        assert fused.slot_arrays(slot).tobytes() == plain.slot_arrays(slot).tobytes()
    else:  # other OpenBLAS kernels split the sums of the bias-fused products: the same to float32 rounding
        np.testing.assert_allclose(fused.slot_arrays(slot), plain.slot_arrays(slot), rtol=2e-3, atol=2e-5)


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
