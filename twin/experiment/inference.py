"""Inference over seeds: Student-t intervals and Welch's two-sample test, in plain numpy/math (no scipy).

The t distribution's CDF is the regularised incomplete beta function, evaluated with its continued fraction
(modified Lentz); quantiles are found by bisection on the CDF. Accurate to about 1e-10, far below what 10 seeds
can resolve.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

_EPS = 1e-15
_TINY = 1e-300


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the regularised incomplete beta function (Lentz's method)."""
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > _TINY else _TINY)
    h = d
    for m in range(1, 500):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > _TINY else _TINY)
        c = 1.0 + aa / c
        c = c if abs(c) > _TINY else _TINY
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > _TINY else _TINY)
        c = 1.0 + aa / c
        c = c if abs(c) > _TINY else _TINY
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < _EPS:
            break
    return h


def incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b) for a, b > 0 and 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _beta_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _beta_fraction(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with ``df`` > 0 degrees of freedom."""
    tail = 0.5 * incomplete_beta(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile (0 < p < 1) of Student's t with ``df`` degrees of freedom."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p={p!r}: must lie strictly between 0 and 1")
    low, high = -1e3, 1e3
    for _ in range(200):
        middle = 0.5 * (low + high)
        if t_cdf(middle, df) < p:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


@dataclass(frozen=True)
class Interval:
    """A mean over seeds with its spread and a two-sided t interval.

    Attributes:
        n: seeds. mean: their mean. sd: sample standard deviation (ddof=1; 0 for one seed).
        low, high: the ``level`` confidence interval of the mean (NaN for one seed).
        level: the interval's confidence (0.95).
    """

    n: int
    mean: float
    sd: float
    low: float
    high: float
    level: float


def mean_interval(values: Sequence[float], level: float = 0.95) -> Interval:
    """Mean, sd and the t interval ``mean ± t_{(1+level)/2, n-1} sd / sqrt(n)`` of ``values``.

    Raises:
        ValueError: no values.
    """
    array = np.asarray(values, dtype=np.float64)
    if array.size == 0:
        raise ValueError("interval of no values")
    mean = float(np.mean(array))
    if array.size == 1:
        return Interval(1, mean, 0.0, math.nan, math.nan, level)
    sd = float(np.std(array, ddof=1))
    half = t_quantile(0.5 + level / 2.0, array.size - 1) * sd / math.sqrt(array.size)
    return Interval(int(array.size), mean, sd, mean - half, mean + half, level)


@dataclass(frozen=True)
class WelchTest:
    """Welch's two-sample t test of ``mean(a) - mean(b)``.

    Attributes:
        difference: mean(a) - mean(b). t: the statistic. df: Welch-Satterthwaite degrees of freedom.
        p_value: two-sided p value (NaN when either sample has fewer than 2 values or both have no spread).
    """

    difference: float
    t: float
    df: float
    p_value: float


def welch_test(a: Sequence[float], b: Sequence[float]) -> WelchTest:
    """Welch's unequal-variance t test of two samples (two-sided)."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.size == 0 or y.size == 0:
        raise ValueError("a test needs values in both samples")
    difference = float(np.mean(x) - np.mean(y))
    if x.size < 2 or y.size < 2:
        return WelchTest(difference, math.nan, math.nan, math.nan)
    vx, vy = float(np.var(x, ddof=1)) / x.size, float(np.var(y, ddof=1)) / y.size
    if vx + vy == 0.0:
        return WelchTest(difference, math.nan, math.nan, math.nan if difference == 0.0 else 0.0)
    t = difference / math.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1))
    p_value = 2.0 * (1.0 - t_cdf(abs(t), df))
    return WelchTest(difference, t, df, max(0.0, min(1.0, p_value)))
