"""The compiled evaluation of all classifiers (:mod:`architecture.exact_inference`) gives numpy's bits."""

from __future__ import annotations

import numpy as np
import pytest

from architecture import exact_inference, exact_kernel
from architecture.classifier import ClassifierBank, ClassifierConfig

pytestmark = pytest.mark.skipif(not exact_kernel.bind(), reason="numpy's bundled OpenBLAS is not present")


def _banks(config: ClassifierConfig, n: int, seed: int) -> tuple[ClassifierBank, ClassifierBank]:
    rng = np.random.default_rng(seed)
    numpy_bank, compiled_bank = ClassifierBank(config, numpy_kernel="loop"), ClassifierBank(config,
                                                                                             numpy_kernel="compiled")
    rows = []
    for _ in range(n):
        numpy_bank.allocate(rng)
        row = numpy_bank.slot_arrays(numpy_bank.n - 1)
        row[0] += np.asarray(rng.normal(0.0, 0.4, size=int(row.shape[1])), dtype=np.float32)
        rows.append(row)
    for bank in (numpy_bank, compiled_bank):
        bank.load_arrays(rows, [0] * n, n)
    return numpy_bank, compiled_bank


@pytest.mark.parametrize(("layer_sizes", "n"), [((10, 128, 64, 32, 1), 1), ((10, 128, 64, 32, 1), 45),
                                                ((4, 3, 2, 1), 7), ((10, 16, 1), 5)])
def test_compiled_logits_are_numpys_bits(layer_sizes: tuple[int, ...], n: int) -> None:
    numpy_bank, compiled_bank = _banks(ClassifierConfig(layer_sizes=layer_sizes), n, seed=n)
    rng = np.random.default_rng(11)
    points = rng.uniform(-1.0, 2.0, (300, layer_sizes[0]))
    points[:5] = np.array([0.0, np.inf, -np.inf, 1e-40, -0.0])[:, None]  # extremes: overflowing, denormal inputs
    with np.errstate(invalid="ignore", over="ignore"):
        for x in points:
            expected = numpy_bank.logits_all(x)
            got = compiled_bank.logits_all(x)
            assert got.dtype == np.float32 and got.shape == (n,)
            assert got.tobytes() == expected.tobytes()


def test_the_bank_uses_the_compiled_path_when_it_agrees() -> None:
    assert exact_inference.agrees((10, 128, 64, 32, 1))
    bank = ClassifierBank()
    bank.allocate(np.random.default_rng(0))
    bank.logits_all(np.zeros(10))
    assert bank.inference_compiled
    assert ClassifierBank(numpy_kernel="loop").inference_compiled is False
