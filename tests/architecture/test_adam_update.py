"""The compiled Adam update gives the numpy kernel's bits (architecture.adam_update)."""

from __future__ import annotations

import math

import numpy as np

from architecture.adam_update import adam_update


def _numpy_adam(p: np.ndarray, m: np.ndarray, v: np.ndarray, g: np.ndarray, step: int) -> None:
    tmp = np.empty_like(p)
    np.subtract(g, m, out=tmp)
    tmp *= np.float32(1.0 - 0.9)
    m += tmp
    v *= np.float32(0.999)
    np.multiply(g, g, out=tmp)
    tmp *= np.float32(1.0 - 0.999)
    v += tmp
    np.sqrt(v, out=tmp)
    tmp /= np.float32(math.sqrt(1.0 - 0.999 ** step))
    tmp += np.float32(1e-7)
    np.divide(m, tmp, out=tmp)
    tmp *= np.float32(1e-3 / (1.0 - 0.9 ** step))
    p -= tmp


def test_adam_update_equals_the_numpy_formula_bit_for_bit() -> None:
    rng = np.random.default_rng(0)
    n = 11_777  # the 10-128-64-32-1 network's parameter count
    start = rng.standard_normal(n).astype(np.float32)
    a = (start.copy(), np.zeros(n, np.float32), np.zeros(n, np.float32))
    b = (start.copy(), np.zeros(n, np.float32), np.zeros(n, np.float32))
    for step in range(1, 601):
        scale = 10.0 ** rng.uniform(-30, 2)  # down to denormal squares
        g = (rng.standard_normal(n) * scale).astype(np.float32)
        g[rng.random(n) < 0.1] = 0.0  # dead ReLU units give exact zeros
        _numpy_adam(a[0], a[1], a[2], g, step)
        adam_update(b[0], b[1], b[2], g, np.float32(1.0 - 0.9), np.float32(0.999), np.float32(1.0 - 0.999),
                    np.float32(math.sqrt(1.0 - 0.999 ** step)), np.float32(1e-7),
                    np.float32(1e-3 / (1.0 - 0.9 ** step)))
    for left, right in zip(a, b, strict=True):
        assert np.array_equal(left.view(np.uint32), right.view(np.uint32))
    assert not np.array_equal(a[0], start)  # the rows did move
