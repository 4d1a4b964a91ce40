"""Transcendental functions with the same bits on every CPU: ``exp`` and the logistic function.

numpy's ``exp`` is dispatched by CPU feature (its AVX-512 and AVX2 loops round otherwise than its baseline one), and
libm's ``exp`` has FMA variants picked at load time, so neither is used where a float decides a trajectory. The
functions here are written with IEEE 754 additions, multiplications, ``floor`` and ``ldexp`` only, each rounded on
its own (no fused multiply-add: CPython never fuses, and numba fuses only under ``fastmath``, which the project never
sets), so their results depend on the inputs alone.

The same source runs as Python (here) and compiled by numba inside the classifier kernel
(:mod:`architecture.classifier.kernel` compiles these functions, so this module loads no numba); both give the same
bits (``tests/architecture/test_exactmath.py``).

Method (``exp``): ``x = k ln2 + r`` with ``k = floor(x / ln2 + 1/2)`` and the Cody-Waite split of ``ln2`` (its high
part has trailing zero bits, so ``k * LN2_HI`` is exact for ``|k| < 2^11``), ``|r| <= 0.35``, then the Taylor
polynomial of degree 13 by Horner's rule (truncation below 5e-18 relative) and ``ldexp(p, k)``. Error: within two
units in the last place of the correctly rounded value over the float64 range (measured in the tests).
"""

from __future__ import annotations

import math
from typing import Final

LN2_HI: Final = 6.93147180369123816490e-01
LN2_LO: Final = 1.90821492927058770002e-10
INV_LN2: Final = 1.44269504088896338700e00
#: Above this ``exp`` overflows to ``inf``; below ``EXP_UNDERFLOW`` it is 0.
EXP_OVERFLOW: Final = 709.782712893384
EXP_UNDERFLOW: Final = -745.1332191019412
#: 1 / n! for n = 13 .. 0, highest degree first (Horner's order).
_TAYLOR: Final = tuple(1.0 / math.factorial(n) for n in range(13, -1, -1))


def exp(x: float) -> float:
    """``e ** x`` in float64 with the same bits on every CPU (see the module docstring); NaN stays NaN."""
    if x != x:
        return x
    if x > EXP_OVERFLOW:
        return math.inf
    if x < EXP_UNDERFLOW:
        return 0.0
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = _TAYLOR[0]
    for coefficient in _TAYLOR[1:]:  # Horner's rule, highest degree first
        p = p * r + coefficient
    return math.ldexp(p, int(k))


def logistic(z: float) -> float:
    """``1 / (1 + e^-z)`` in float64 without overflow, with the same bits on every CPU."""
    if z >= 0.0:
        return 1.0 / (1.0 + exp(-z))
    e = exp(z)
    return e / (1.0 + e)
