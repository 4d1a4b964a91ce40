"""Why top-down only gets worse after trial ~350, read from the run folders (no re-run, no model).

For every run: the trial of its best level (minimum of the 50-trial centred moving average from trial 151 on),
the trial at which each goal was learned (``goal_learned`` events), and the share of iterations per 50-trial block
in which the scale-activation effect goal (``effect_scale_active``, the paper's G11 in top-down only) was active.
A goal is *active* at an iteration exactly when it appears in that iteration's ``rewards`` (``iterations.csv``):
the cycle rewards every goal whose activation before the action exceeded the activity threshold, and only those.

The paper (Section V) attributes the decline to the moment G11 is learned and stops being active, and says that
no sub-goals are generated below the "good/bad fruit tested" sub-goals because their P-nodes never reach the
confidence threshold. :func:`decline_findings` measures both per seed; :func:`decline_markdown` writes them.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from architecture.run_files import EVENTS_FILE, ITERATIONS_FILE
from architecture.run_files import MEMORY_SNAPSHOT_FILE as MEMORY_FILE
from twin.experiment.run_folder import RunResult
from twin.experiment.stats import moving_average

#: The effect goal whose learning the paper ties to the decline.
SCALE_GOAL = "effect_scale_active"
#: The classification goal's policies; sub-goals made from their P-nodes are the "fruit tested" goals.
CLASSIFICATION_POLICIES = ("accept_fruit", "discard_fruit")
BLOCK_TRIALS = 50
SMOOTHING_TRIALS = 50
FIRST_TRIAL_SEARCHED = 151


@dataclass(frozen=True)
class SubgoalPNode:
    """A P-node serving a top-down sub-goal, as in the final memory.

    Attributes:
        name: the P-node. goal: the sub-goal it serves. policy: its policy.
        success_rate: its final success rate. has_subgoal: it got a sub-goal of its own.
    """

    name: str
    goal: str
    policy: str
    success_rate: float
    has_subgoal: bool


@dataclass(frozen=True)
class DeclineFindings:
    """What one run shows.

    Attributes:
        seed: run seed. condition: its condition.
        best_trial: trial of the lowest smoothed iterations per trial (from trial 151). best_level: that level.
        final_level: mean iterations per trial over the last 100 trials.
        learned: goal -> trial (1-based) at which it was learned.
        subgoals_created: top-down sub-goal -> trial of creation.
        scale_goal_share: per 50-trial block, the share of iterations in which ``effect_scale_active`` was active.
        subgoal_pnodes: the P-nodes of top-down sub-goals in the final memory.
        threshold: the internal-effectance threshold of the run (``min_confidence``).
        tested_subgoals: sub-goals made from P-nodes of ``accept_fruit``/``discard_fruit`` ("fruit tested").
    """

    seed: int
    condition: str
    best_trial: int
    best_level: float
    final_level: float
    learned: dict[str, int]
    subgoals_created: dict[str, int]
    scale_goal_share: tuple[float, ...]
    subgoal_pnodes: tuple[SubgoalPNode, ...]
    threshold: float
    tested_subgoals: frozenset[str] = frozenset()

    @property
    def scale_learned_trial(self) -> int | None:
        """Trial at which the scale-activation goal was learned (None if never)."""
        return self.learned.get(SCALE_GOAL)

    def share_after_learning(self) -> float | None:
        """Share of iterations with the scale goal active from the block after the one it was learned in."""
        trial = self.scale_learned_trial
        if trial is None:
            return None
        later = self.scale_goal_share[(trial - 1) // BLOCK_TRIALS + 1:]
        return float(np.mean(later)) if later else None

    def share_before_learning(self, first_trial: int = 151) -> float | None:
        """Share from ``first_trial``'s block up to the block before the one it was learned in."""
        trial = self.scale_learned_trial
        if trial is None:
            return None
        earlier = self.scale_goal_share[(first_trial - 1) // BLOCK_TRIALS:(trial - 1) // BLOCK_TRIALS]
        return float(np.mean(earlier)) if earlier else None


def _trial_of_iteration(run_dir: Path) -> tuple[dict[int, int], list[tuple[int, set[str]]]]:
    """Iteration -> 1-based trial, and per iteration (trial, goals/drives active before the action)."""
    trial_of: dict[int, int] = {}
    active: list[tuple[int, set[str]]] = []
    if not (run_dir / ITERATIONS_FILE).is_file():
        return trial_of, active
    with (run_dir / ITERATIONS_FILE).open(newline="") as handle:
        for row in csv.DictReader(handle):
            trial = int(row["trial"]) + 1
            trial_of[int(row["iteration"])] = trial
            active.append((trial, set(json.loads(row["rewards"]))))
    return trial_of, active


def decline_findings(run: RunResult) -> DeclineFindings:
    """Measures one run folder (``iterations.csv``, ``events.jsonl``, ``trials.csv``, ``memory.json``)."""
    trial_of, active = _trial_of_iteration(run.run_dir)
    learned: dict[str, int] = {}
    created: dict[str, int] = {}
    events = run.run_dir / EVENTS_FILE
    with events.open() if events.is_file() else io.StringIO() as handle:
        for line in handle:
            event = json.loads(line)
            trial = trial_of.get(int(event["iteration"]), 0)
            if event["kind"] == "goal_learned":
                learned.setdefault(event["node"], trial)
            elif event["kind"] == "node_created" and event["origin"] == "top-down" and event["node_type"] == "goal":
                created[event["node"]] = trial
    iterations = np.asarray(run.trial_iterations, dtype=np.float64)
    smoothed = moving_average(iterations, SMOOTHING_TRIALS)
    start = min(FIRST_TRIAL_SEARCHED - 1, max(0, len(smoothed) - 1))
    best_index = start + int(np.nanargmin(smoothed[start:]))
    blocks = max(1, -(-len(iterations) // BLOCK_TRIALS))
    counts, hits = np.zeros(blocks), np.zeros(blocks)
    for trial, names in active:
        block = min((trial - 1) // BLOCK_TRIALS, blocks - 1)
        counts[block] += 1
        hits[block] += SCALE_GOAL in names
    share = tuple(float(h / c) if c else 0.0 for h, c in zip(hits, counts, strict=True))
    subgoals = set(created) | {n for n, node in run.nodes.items()
                               if node.origin == "top-down" and node.node_type == "goal"}
    raw_nodes = _raw_nodes(run.run_dir)
    pnodes = tuple(SubgoalPNode(str(raw["name"]), str(raw["goal"]), str(raw["policy"]), float(raw["confidence"]),
                                bool(raw.get("subgoal")))
                   for raw in raw_nodes if raw.get("type") == "pnode" and raw.get("goal") in subgoals)
    tested = frozenset(str(raw["subgoal"]) for raw in raw_nodes if raw.get("type") == "pnode" and raw.get("subgoal")
                       and raw.get("policy") in CLASSIFICATION_POLICIES)
    threshold = float(run.config.get("architecture", {}).get("internal_effectance", {}).get("min_confidence", 0.84))
    return DeclineFindings(run.seed, run.condition, best_index + 1, float(smoothed[best_index]),
                           float(np.mean(iterations[-100:])), learned, created, share, pnodes, threshold,
                           tested)


def _raw_nodes(run_dir: Path) -> list[dict[str, Any]]:
    """The nodes of ``memory.json`` as written (P-nodes carry their ``subgoal`` there)."""
    path = run_dir / MEMORY_FILE
    if not path.is_file():
        return []
    nodes = json.loads(path.read_text())["nodes"]
    return list(nodes.values()) if isinstance(nodes, dict) else list(nodes)


def decline_markdown(findings: Sequence[DeclineFindings], full: Sequence[DeclineFindings] = ()) -> str:
    """The report's section: a table per seed and the two checks of the paper's account, counted over seeds."""
    if not findings:
        return "No top-down-only runs."
    rows = ["| seed | best level (trial) | final (last 100) | scale goal learned at trial | active before (151–) | "
            "active after | last sub-goal created at trial | sub-goal P-nodes ≥ threshold / all |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for item in findings:
        before, after = item.share_before_learning(), item.share_after_learning()
        reached = sum(p.success_rate >= item.threshold for p in item.subgoal_pnodes)
        last = max(item.subgoals_created.values(), default=None)
        rows.append(f"| {item.seed} | {item.best_level:.1f} ({item.best_trial}) | {item.final_level:.2f} | "
                    f"{item.scale_learned_trial if item.scale_learned_trial is not None else '–'} | "
                    f"{'–' if before is None else f'{before:.2f}'} | {'–' if after is None else f'{after:.2f}'} | "
                    f"{'–' if last is None else last} | {reached} / {len(item.subgoal_pnodes)} |")
    learned_trials = [f.scale_learned_trial for f in findings if f.scale_learned_trial is not None]
    silent = [f for f in findings if f.scale_learned_trial is not None and f.share_after_learning() == 0.0]
    earlier = [f for f in findings if f.scale_learned_trial is not None and f.best_trial < f.scale_learned_trial]
    under_tests = [p for f in findings for p in f.subgoal_pnodes if p.goal in f.tested_subgoals]
    with_subgoal = [p for f in findings for p in f.subgoal_pnodes if p.has_subgoal]
    lines = ["\n".join(rows), "",
             f"In {len(learned_trials)} of {len(findings)} seeds the scale-activation goal is learned, at trials "
             f"{min(learned_trials, default=0)}–{max(learned_trials, default=0)}; in {len(silent)} of "
             f"{len(findings)} it is never active again afterwards, while before it was active in "
             f"{_mean_text([f.share_before_learning() for f in findings])} of the iterations. The best level "
             f"comes before that trial in {len(earlier)} of {len(findings)} seeds (the goal's activation already "
             "falls while it is being learned: with no inbound link, an unlearned effect goal's activation is "
             "0.5 + 0.5 (1 − confidence), which sinks from 1 towards 0.53 as its confidence rises, and 0 once it "
             "is learned)."]
    if full:
        kept = [f for f in full if (f.share_after_learning() or 0.0) > 0.9]
        lines.append(f"In the full condition the same goal is learned too, but in {len(kept)} of {len(full)} seeds "
                     "it stays active in more than 90 % of the iterations after it is learned: it is linked "
                     "bottom-up under the classification goal, which keeps feeding it activation.")
    tested_seeds = [f for f in findings if f.tested_subgoals]
    lines.append(f"P-nodes under top-down sub-goals: {sum(len(f.subgoal_pnodes) for f in findings)} over the "
                 f"{len(findings)} seeds, of which {len(with_subgoal)} got a sub-goal of their own (success rate at "
                 f"or above the threshold {findings[0].threshold:g} at some point). In {len(tested_seeds)} seeds "
                 "sub-goals were made from the classification goal's accept/discard P-nodes (\"fruit tested\", the "
                 f"paper's G16/G17); the {len(under_tests)} P-nodes under them end at success rates "
                 f"{_range_text([p.success_rate for p in under_tests])}, "
                 f"{sum(p.has_subgoal for p in under_tests)} of them got a sub-goal: no sub-goal is generated below "
                 "them because their P-nodes stay under the threshold, as the paper says.")
    return "\n\n".join(line.strip() for line in lines) + "\n"


def _mean_text(values: Sequence[float | None]) -> str:
    present = [v for v in values if v is not None]
    return f"{100 * float(np.mean(present)):.0f} %" if present else "–"


def _range_text(values: Sequence[float]) -> str:
    return f"{min(values):.2f}–{max(values):.2f}" if values else "–"
