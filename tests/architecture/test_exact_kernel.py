"""The compiled numpy kernel (:mod:`architecture.exact_kernel`) gives the numpy loop's bits, and its parts give
numpy's: ``exp``, the pairwise sum, the BLAS calls inside a training call."""

from __future__ import annotations

import numpy as np
import pytest

from architecture import exact_kernel
from architecture.classifier import ClassifierBank, ClassifierConfig, exact_kernel_agrees

pytestmark = pytest.mark.skipif(not exact_kernel.bind(), reason="numpy's bundled OpenBLAS is not present")


def _box(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = rng.uniform(size=(n, 10))
    y = np.all((x[:, :3] > 0.3) & (x[:, :3] < 0.7), axis=1) | (rng.uniform(size=n) < 0.2)
    return x, y


def _pair(config: ClassifierConfig, seed: int) -> tuple[list[ClassifierBank], list[np.random.Generator], int]:
    banks = [ClassifierBank(config, numpy_kernel="loop"), ClassifierBank(config)]
    rngs = [np.random.default_rng(seed), np.random.default_rng(seed)]
    slots = {bank.allocate(rng) for bank, rng in zip(banks, rngs, strict=True)}
    assert slots == {0}
    return banks, rngs, 0


@pytest.mark.parametrize("n", [2, 3, 49, 50, 51, 101, 137, 400])
def test_compiled_numpy_kernel_gives_the_loops_bits(n: int) -> None:
    """Three warm-started calls per window size, including epochs that end in a one-sample batch (51, 101)."""
    config = ClassifierConfig(epochs=6)
    banks, rngs, slot = _pair(config, n)
    assert exact_kernel_agrees(config.layer_sizes)
    data = np.random.default_rng(1000 + n)
    for _call in range(3):
        x, y = _box(data, n)
        for bank, rng in zip(banks, rngs, strict=True):
            assert bank.train(slot, x, y, rng) == config.epochs
        assert banks[0].slot_arrays(slot).tobytes() == banks[1].slot_arrays(slot).tobytes()
    assert banks[0].steps(slot) == banks[1].steps(slot) == 3 * config.epochs * -(-n // config.batch_size)
    assert banks[1].numpy_kernel_compiled is True and banks[0].numpy_kernel_compiled is False


def test_other_shapes_and_early_stopping_keep_the_bits() -> None:
    config = ClassifierConfig(layer_sizes=(10, 16, 8, 1), epochs=30, batch_size=7, early_stopping=True)
    banks, rngs, slot = _pair(config, 3)
    x, y = _box(np.random.default_rng(4), 64)
    epochs = [bank.train(slot, x, y, rng) for bank, rng in zip(banks, rngs, strict=True)]
    assert epochs[0] == epochs[1]
    assert banks[0].slot_arrays(slot).tobytes() == banks[1].slot_arrays(slot).tobytes()


def test_a_one_unit_hidden_layer_keeps_the_numpy_loop() -> None:
    assert not exact_kernel.supports((10, 1, 1))
    bank = ClassifierBank(ClassifierConfig(layer_sizes=(10, 1, 1), epochs=1))
    slot = bank.allocate(np.random.default_rng(0))
    x, y = _box(np.random.default_rng(1), 20)
    bank.train(slot, x, y, np.random.default_rng(2))
    assert bank.numpy_kernel_compiled is False


def test_exp_is_numpys_float32_exp() -> None:
    rng = np.random.default_rng(0)
    values = np.concatenate([rng.standard_normal(200_000) * 8, rng.uniform(-87, 88, 200_000),
                             [0.0, -0.0, 1e-30, -1e-30, 88.7, 88.72283935546875, 89.0, -87.3, -103.97208404541015625,
                              -104.0, np.inf, -np.inf]]).astype(np.float32)
    with np.errstate(over="ignore"):
        expected = np.exp(values)
    got = np.array([exact_kernel.exp_f32(v) for v in values[-12:]], dtype=np.float32)
    assert got.tobytes() == expected[-12:].tobytes()
    vectorised = _exp_all(values[:-12])
    assert vectorised.tobytes() == expected[:-12].tobytes()
    assert np.isnan(exact_kernel.exp_f32(np.float32(np.nan)))


def _exp_all(values: np.ndarray) -> np.ndarray:
    import numba

    @numba.njit
    def run(a: np.ndarray, out: np.ndarray) -> None:
        for i in range(a.shape[0]):
            out[i] = exact_kernel.exp_f32(a[i])

    out = np.empty_like(values)
    run(values, out)
    return out


@pytest.mark.parametrize("n", [1, 5, 8, 9, 50, 128, 129, 300, 1000])
def test_pairwise_sum_is_numpys_column_sum(n: int) -> None:
    column = np.random.default_rng(n).standard_normal((n, 1)).astype(np.float32)
    expected = np.add.reduce(column, axis=0)
    assert np.float32(exact_kernel.pairwise_sum_f32(column[:, 0].copy(), n)).tobytes() == expected.tobytes()


def test_relu_rows_is_numpys_maximum_on_special_values() -> None:
    special = np.array([np.nan, -0.0, 0.0, -np.inf, np.inf, 1e-45, -1e-45, 3.0, -3.0, 1e-38], dtype=np.float32)
    rng = np.random.default_rng(5)
    rows, width, stride = 7, special.size + 5, special.size + 6
    buffer = rng.normal(size=2 + rows * stride).astype(np.float32)
    for i in range(rows):
        buffer[2 + i * stride:2 + i * stride + special.size] = np.roll(special, i)
    expected = buffer.copy()
    for i in range(rows):
        start = 2 + i * stride
        expected[start:start + width] = np.maximum(expected[start:start + width], np.float32(0.0))
    exact_kernel._relu_rows(buffer, 2, rows, width, stride)
    assert np.array_equal(buffer.view(np.int32), expected.view(np.int32))
