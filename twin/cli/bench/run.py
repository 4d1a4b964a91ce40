"""Whole-system benchmarks of the mind on the discrete world (``emdb bench``): one iteration, one full run.

The perceptual-class micro-benchmarks live in :mod:`twin.cli.bench.mind`, the twin's in :mod:`twin.cli.bench.sim`
and the recorder's in :mod:`twin.cli.bench.recording`; :mod:`twin.cli.bench` runs them all.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass

import numpy as np

from architecture.agent import Agent
from architecture.bootstrap import build_memory
from architecture.config import builtin_condition
from architecture.perceptual_class import PerceptualClassStore
from architecture.run import RunConfig, run, run_rng
from twin.cli.bench.mind import Timing
from twin.env.factory import make_world
from twin.world.config import WorldConfig

#: Budgets of issue #14: one iteration without training, and the share of a run spent writing checkpoints.
ITERATION_BUDGET_MS = 0.5
CHECKPOINT_SHARE_BUDGET = 0.05


def _training_steps(store: PerceptualClassStore) -> int:
    return sum(store.bank.steps(slot) for slot in range(store.n_classes))


def bench_iteration(min_classes: int = 40, timed_iterations: int = 1000, seed: int = 0,
                    growth_iterations: int = 4000) -> Timing:
    """Times one full iteration of the cycle (perceive, activations, selection, execute, rewards, learning).

    A ``full``-condition agent on the discrete world learns for ``growth_iterations`` (into the classify stage);
    if its store then holds fewer than ``min_classes`` perceptual classes, trained filler classes (not linked to
    any node) are added so that every perception evaluates ``min_classes`` networks. Then ``timed_iterations``
    further iterations are timed, and only those in which no classifier trained count.
    """
    rng = run_rng(seed)
    config = RunConfig(condition=builtin_condition("full"), seed=seed)
    store = PerceptualClassStore(config.classifier, config.perceptual_class, rng)
    agent = Agent(config.condition, build_memory(config.condition), store, rng)
    world = make_world("discrete", WorldConfig(), rng)
    agent.start(world)
    while agent.iteration < growth_iterations:
        agent.step(world)
    learned = store.n_classes
    filler_rng = np.random.default_rng(seed + 1)
    while store.n_classes < min_classes:
        cid = store.create()
        store.add_point(cid, filler_rng.uniform(size=10), True)
        store.add_point(cid, filler_rng.uniform(size=10), False)
    times_ms: list[float] = []
    for _ in range(timed_iterations):
        trained_before = _training_steps(store)
        start = time.perf_counter()
        agent.step(world)
        elapsed_ms = (time.perf_counter() - start) * 1e3
        if _training_steps(store) == trained_before:
            times_ms.append(elapsed_ms)
    values = np.array(times_ms)
    return Timing(f"one iteration without training ({store.n_classes} classes: {learned} learned in "
                  f"{growth_iterations} iterations + filler; full condition)",
                  float(np.median(values)), float(np.percentile(values, 25)), float(np.percentile(values, 75)),
                  len(values), budget_ms=ITERATION_BUDGET_MS)


@dataclass(frozen=True)
class RunTiming:
    """Wall time of one whole run and its split: checkpoint writing, training calls, the rest."""

    condition: str
    trials: int
    iterations: int
    wall_s: float
    budget_s: float | None = None
    checkpoint_s: float = 0.0
    training_s: float = 0.0

    @property
    def checkpoint_share(self) -> float:
        """Share of the wall time spent writing checkpoints."""
        return self.checkpoint_s / self.wall_s if self.wall_s > 0 else 0.0

    def __str__(self) -> str:
        budget = "" if self.budget_s is None else (
            f" (budget {self.budget_s:g} s: " + ("ok" if self.wall_s <= self.budget_s else "OVER") + ")")
        share = self.checkpoint_share
        rest = self.wall_s - self.checkpoint_s - self.training_s
        return (f"{self.condition} run, {self.trials} trials ({self.iterations} iterations): "
                f"{self.wall_s:.1f} s wall{budget}; checkpoints {self.checkpoint_s:.2f} s = {100 * share:.1f} % "
                f"(budget {100 * CHECKPOINT_SHARE_BUDGET:g} %: "
                f"{'ok' if share <= CHECKPOINT_SHARE_BUDGET else 'OVER'}), training {self.training_s:.1f} s, "
                f"rest {rest:.1f} s")


def bench_run(condition: str = "baseline", trials: int = 750, seed: int = 0) -> RunTiming:
    """Times a whole run of ``condition`` on the discrete world into a temporary folder."""
    with tempfile.TemporaryDirectory() as folder:
        rng = run_rng(seed)
        config = RunConfig(condition=builtin_condition(condition), seed=seed, trials=trials, out_dir=folder)
        world = make_world("discrete", WorldConfig(), rng)
        start = time.perf_counter()
        result = run(config, world, rng=rng)
        wall_s = time.perf_counter() - start
    return RunTiming(condition, result.trials, result.iterations, wall_s,
                     budget_s=60.0 if condition == "baseline" and trials == 750 else None,
                     checkpoint_s=result.checkpoint_s, training_s=result.training_s)
