"""The engine's exp and logistic: the same bits in Python and compiled, close to libm, exact edge cases."""

from __future__ import annotations

import math

import numpy as np

from architecture import exactmath
from architecture.classifier import kernel, sigmoid


def _inputs() -> np.ndarray:
    rng = np.random.default_rng(3)
    return np.concatenate([rng.uniform(-50, 50, 4000), rng.uniform(-745, 709.7, 4000), rng.standard_normal(4000),
                           [0.0, -0.0, 1e-300, -1e-300, 709.78, -745.13, 0.5 * math.log(2.0)]])


def test_python_and_compiled_exp_give_the_same_bits_within_two_ulp_of_libm() -> None:
    worst = 0.0
    for x in _inputs().tolist():
        ours = exactmath.exp(x)
        assert ours == kernel.exp(x) and math.copysign(1.0, ours) == 1.0
        reference = math.exp(x)
        if reference > 1e-290:  # well inside the normal range (denormals may be flushed in this process)
            worst = max(worst, abs(ours - reference) / math.ulp(reference))
    assert worst <= 2.0


def test_exp_edge_cases() -> None:
    assert exactmath.exp(0.0) == 1.0 and exactmath.exp(710.0) == math.inf and exactmath.exp(-746.0) == 0.0
    assert math.isnan(exactmath.exp(math.nan)) and exactmath.exp(-math.inf) == 0.0
    assert exactmath.exp(math.inf) == math.inf


def test_logistic_is_symmetric_and_the_array_form_has_its_bits() -> None:
    xs = _inputs()[:3000]
    ours = sigmoid(xs.astype(np.float32))
    expected = [exactmath.logistic(float(np.float32(x))) for x in xs]
    assert ours.tobytes() == np.array(expected).tobytes()
    for x in xs[:200].tolist():
        assert abs(exactmath.logistic(x) + exactmath.logistic(-x) - 1.0) < 1e-15
    assert exactmath.logistic(800.0) == 1.0 and exactmath.logistic(-800.0) == 0.0
