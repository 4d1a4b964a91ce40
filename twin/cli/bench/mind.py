"""Speed benchmarks of the perceptual classes (called by ``emdb bench``; budgets from ``perceptual-class-speed.md``).

Each function builds its own store from a fixed seed, runs warm-ups, times ``repeats`` calls with
``time.perf_counter`` and returns a :class:`Timing` (median and quartiles in milliseconds).

Budgets: evaluating 40 classes on one point well under 1 ms (one iteration's evaluation), a full warm-started
50-epoch training call on 400 points <= ``TRAIN_CALL_BUDGET_MS`` median (issue #14: 20 ms), a containment test
in both directions on 2 x 4096 points <= 10 ms.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from architecture.classifier import ClassifierConfig
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore

#: Median budget of one warm-started training call, 400 points x 50 epochs (issue #14).
TRAIN_CALL_BUDGET_MS = 20.0


@dataclass(frozen=True)
class Timing:
    """Wall-clock statistics of one benchmark.

    Attributes:
        name: what was timed.
        median_ms: median time per call.
        q1_ms: first quartile.
        q3_ms: third quartile.
        repeats: timed calls.
        budget_ms: the target for the median (``None`` if there is none).
    """

    name: str
    median_ms: float
    q1_ms: float
    q3_ms: float
    repeats: int
    budget_ms: float | None = None

    @property
    def within_budget(self) -> bool:
        """Whether the median meets the budget (True without a budget)."""
        return self.budget_ms is None or self.median_ms <= self.budget_ms

    def __str__(self) -> str:
        budget = "" if self.budget_ms is None else f" (budget {self.budget_ms:g} ms: " + \
            ("ok" if self.within_budget else "OVER") + ")"
        return (f"{self.name}: median {self.median_ms:.3f} ms, IQR {self.q1_ms:.3f}-{self.q3_ms:.3f} ms, "
                f"n={self.repeats}{budget}")


def _time(name: str, call: Callable[[], object], repeats: int, warmups: int, budget_ms: float | None) -> Timing:
    for _ in range(warmups):
        call()
    times_ms = np.empty(repeats)
    for index in range(repeats):
        start = time.perf_counter()
        call()
        times_ms[index] = (time.perf_counter() - start) * 1e3
    q1, median, q3 = np.percentile(times_ms, [25, 50, 75])
    return Timing(name, float(median), float(q1), float(q3), repeats, budget_ms)


def _box_stream(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points in [0,1]^10, half drawn inside a 3-D box; labels = inside the box."""
    points = rng.random((n, 10))
    inside = rng.random(n) < 0.5
    points[inside, :3] = rng.uniform(0.3, 0.7, (int(inside.sum()), 3))
    labels = np.all((points[:, :3] >= 0.3) & (points[:, :3] <= 0.7), axis=1)
    return points, labels


def bench_eval_one_point(n_classes: int = 40, repeats: int = 2000, seed: int = 0) -> Timing:
    """``store.probs`` of ``n_classes`` classes (all with points and anti-points) on one point."""
    rng = np.random.default_rng(seed)
    store = PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(), rng)
    for _ in range(n_classes):
        cid = store.create()
        store.add_point(cid, np.full(10, 0.5), True)
        store.add_point(cid, rng.random(10), False)
    queries = rng.random((repeats + 100, 10))
    cursor = iter(range(repeats + 100))
    return _time(f"probs on one point, {n_classes} classes", lambda: store.probs(queries[next(cursor)]),
                 repeats, 100, 1.0)


def bench_train_call(n_points: int = 400, repeats: int = 25, seed: int = 0) -> Timing:
    """One full training call (``epochs`` epochs, batch 50) on ``n_points``, warm-started after 3 warm-ups, with
    the fixed-order engine (:mod:`architecture.classifier.kernel`)."""
    rng = np.random.default_rng(seed)
    store = PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(), rng)
    cid = store.create()
    points, labels = _box_stream(rng, n_points)
    bank = store.bank
    return _time(f"training call, {n_points} points, {bank.config.epochs} epochs",
                 lambda: bank.train(cid, points, labels, rng), repeats, 3, TRAIN_CALL_BUDGET_MS)


def bench_containment(n_points: int = 4096, repeats: int = 50, seed: int = 0) -> Timing:
    """``contains`` in both directions between two trained classes holding ``n_points`` positives each."""
    rng = np.random.default_rng(seed)
    config = PerceptualClassConfig()
    store = PerceptualClassStore(ClassifierConfig(), config, rng)
    ids = [store.create(), store.create()]
    state = store.state_dict()
    for cid in ids:
        points, labels = _box_stream(rng, 400)
        store.bank.train(cid, points, labels, rng)
        positives = rng.uniform(0.3, 0.7, (n_points, 10))
        state["points"][cid] = np.vstack([positives, points[~labels]])
        state["labels"][cid] = np.concatenate([np.ones(n_points, dtype=bool), np.zeros(int((~labels).sum()), bool)])
    state["bank"] = store.bank.state_dict()
    state["has_points"][:] = True
    state["has_antipoints"][:] = True
    store.load_state_dict(state)
    return _time(f"containment both ways, 2 x {n_points} points",
                 lambda: (store.contains(ids[0], ids[1]), store.contains(ids[1], ids[0])), repeats, 3, 10.0)


def run_classifier_benchmarks() -> list[Timing]:
    """All three classifier benchmarks with their default sizes."""
    return [bench_eval_one_point(), bench_train_call(), bench_containment()]

