"""The experiment's numbers: per-condition summaries, the issue's checks, ``summary.json`` and ``report.md``.

Definitions (also written into the report):

* final level: per seed, the mean iterations per trial over trials ``final_first_trial``..``final_last_trial``
  (1-based, inclusive; 651-750 by default = the last 100 of 750); the condition's level is the mean over seeds,
  its spread the sample std (ddof=1) and min-max over seeds.
* stable trial: on the mean curve smoothed over ``stable_window_trials`` (per-seed centred moving average,
  then mean over seeds), the first trial t such that every trial from t to the last analysed trial lies within
  ``stable_tolerance`` × level of the level.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from twin.errors import ConfigError, check_int, check_number
from twin.experiment.stats import Spread

#: The experiment's conditions, in report order.
CONDITION_ORDER: tuple[str, ...] = ("baseline", "top-down", "full")
#: The paper's final levels of iterations per trial (Section V, Fig. 4).
PAPER_LEVELS: Mapping[str, float] = {"baseline": 4.0, "top-down": 11.0, "full": 5.0}


@dataclass(frozen=True)
class AnalysisConfig:
    """Choices of the analysis and the issue's pass thresholds.

    Attributes:
        smoothing_window_trials: centred moving average over this many trials for Fig. 4.
        stable_window_trials: centred moving average over this many trials for the stable trial (wider than
            Fig. 4's, so that trial-to-trial noise of a few iterations does not leave the 10 % band).
        final_first_trial: first trial of the final window (1-based, inclusive).
        final_last_trial: last trial of the final window (1-based, inclusive).
        stable_tolerance: relative band around the final level for the stable trial.
        full_max: the full condition's final level must be at most this.
        baseline_max: the baseline's final level must be at most this.
        topdown_over_full_min: top-down's final level must be at least this multiple of full's.
        activation_threshold: Fig. 7 shows grid points where a class's activation exceeds this.
        grid_points: grid points per axis of Fig. 7 (scale distance, scale angle, scale state).
    """

    smoothing_window_trials: int = 10
    stable_window_trials: int = 50
    final_first_trial: int = 651
    final_last_trial: int = 750
    stable_tolerance: float = 0.10
    full_max: float = 6.0
    baseline_max: float = 5.0
    topdown_over_full_min: float = 1.6
    activation_threshold: float = 0.5
    grid_points: int = 21

    def __post_init__(self) -> None:
        for name in ("smoothing_window_trials", "stable_window_trials", "final_first_trial", "final_last_trial",
                     "grid_points"):
            check_int(f"analysis.{name}", getattr(self, name), 1)
        if self.final_first_trial > self.final_last_trial:
            raise ConfigError(f"analysis.final_first_trial={self.final_first_trial!r} must not exceed "
                              f"analysis.final_last_trial={self.final_last_trial!r}")
        for name in ("stable_tolerance", "full_max", "baseline_max", "topdown_over_full_min",
                     "activation_threshold"):
            check_number(f"analysis.{name}", getattr(self, name), 0)


@dataclass(frozen=True)
class ConditionSummary:
    """What the report states about one condition.

    Attributes:
        condition: its name.
        seeds: the seeds analysed.
        trials_per_seed: trials each seed completed (in ``seeds`` order).
        final_level: final-window iterations per trial over seeds.
        stable_trial: first trial from which the smoothed mean stays within the tolerance (None: never).
        representative_seed: the median-performing seed (lower middle of the sorted final levels).
        node_counts: per count name (goals, pnodes, ...), its spread over seeds.
        paper_level: the paper's value, if it gives one.
    """

    condition: str
    seeds: tuple[int, ...]
    trials_per_seed: tuple[int, ...]
    final_level: Spread
    stable_trial: int | None
    representative_seed: int
    node_counts: dict[str, Spread] = field(default_factory=dict)
    paper_level: float | None = None


@dataclass(frozen=True)
class Check:
    """One of the issue's required results, computed from the data.

    Attributes:
        name: what is checked.
        passed: True / False, or None when the data needed is missing.
        detail: the numbers behind it.
    """

    name: str
    passed: bool | None
    detail: str


def level_checks(summaries: Mapping[str, ConditionSummary], config: AnalysisConfig) -> list[Check]:
    """The checks on final levels: full ≤ full_max, baseline ≤ baseline_max, top-down ≥ ratio × full."""
    checks: list[Check] = []
    for name, limit in (("full", config.full_max), ("baseline", config.baseline_max)):
        summary = summaries.get(name)
        if summary is None:
            checks.append(Check(f"{name} <= {limit:g} iterations per trial", None, f"no {name} runs"))
        else:
            level = summary.final_level.mean
            checks.append(Check(f"{name} <= {limit:g} iterations per trial", level <= limit,
                                f"{name} = {level:.2f}"))
    full, top_down = summaries.get("full"), summaries.get("top-down")
    ratio_name = f"top-down >= {config.topdown_over_full_min:g} x full"
    if full is None or top_down is None:
        checks.append(Check(ratio_name, None, "needs both top-down and full runs"))
    else:
        ratio = top_down.final_level.mean / full.final_level.mean if full.final_level.mean > 0 else math.inf
        checks.append(Check(ratio_name, ratio >= config.topdown_over_full_min,
                            f"top-down / full = {top_down.final_level.mean:.2f} / {full.final_level.mean:.2f} "
                            f"= {ratio:.2f}"))
    return checks


def _spread_dict(value: Spread) -> dict[str, Any]:
    return asdict(value)


def summary_dict(summaries: Mapping[str, ConditionSummary], checks: Sequence[Check], config: AnalysisConfig,
                 extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The content of ``summary.json``: definitions, per-condition numbers, paper values and checks."""
    conditions: dict[str, Any] = {}
    for name, summary in summaries.items():
        conditions[name] = {
            "seeds": list(summary.seeds),
            "trials_per_seed": list(summary.trials_per_seed),
            "final_iterations_per_trial": _spread_dict(summary.final_level),
            "stable_trial": summary.stable_trial,
            "representative_seed": summary.representative_seed,
            "node_counts": {key: _spread_dict(value) for key, value in summary.node_counts.items()},
            "paper_iterations_per_trial": summary.paper_level,
        }
    return {
        "definitions": {
            "final_window_trials": [config.final_first_trial, config.final_last_trial],
            "final_level": "per seed mean iterations per trial over the final window (1-based, inclusive); "
                           "mean, sample std (ddof=1), min and max over seeds",
            "stable_trial": f"first trial t such that the mean curve, smoothed over {config.stable_window_trials} "
                            f"trials, stays within {config.stable_tolerance:g} x final level of the final level "
                            "for every trial from t on",
            "smoothing": f"centred moving average over {config.smoothing_window_trials} trials per seed, "
                         "window shrinking at the ends, then mean over seeds",
            "band": "standard error of the mean over seeds (sample std ddof=1 / sqrt(seeds))",
            "representative_seed": "the seed whose final level is the lower middle of the sorted final levels",
        },
        "conditions": conditions,
        "checks": [asdict(check) for check in checks],
        **(dict(extra) if extra else {}),
    }


def write_summary_json(path: Path, data: Mapping[str, Any]) -> Path:
    """Writes ``data`` as indented JSON (NaN written as null) and returns ``path``."""
    def clean(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {key: clean(item) for key, item in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(item) for item in value]
        return value

    path.write_text(json.dumps(clean(data), indent=2) + "\n")
    return path


def _fmt(value: float | None, digits: int = 2) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def results_table(summaries: Mapping[str, ConditionSummary], config: AnalysisConfig) -> str:
    """Markdown table: per condition the final level (mean, std, min-max), paper value, stable trial."""
    lines = [
        f"| condition | seeds | iterations/trial, trials {config.final_first_trial}–{config.final_last_trial} "
        "(mean) | std over seeds | min–max over seeds | paper | stable from trial |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, summary in summaries.items():
        level = summary.final_level
        paper = f"≈ {summary.paper_level:g}" if summary.paper_level is not None else "–"
        stable = str(summary.stable_trial) if summary.stable_trial is not None else "never"
        lines.append(f"| {name} | {len(summary.seeds)} | {_fmt(level.mean)} | {_fmt(level.std)} | "
                     f"{_fmt(level.minimum)}–{_fmt(level.maximum)} | {paper} | {stable} |")
    return "\n".join(lines)


def node_count_table(summaries: Mapping[str, ConditionSummary]) -> str:
    """Markdown table of node counts per condition: mean over seeds (min–max)."""
    keys = sorted({key for summary in summaries.values() for key in summary.node_counts})
    lines = ["| condition | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for name, summary in summaries.items():
        cells = []
        for key in keys:
            value = summary.node_counts.get(key)
            cells.append("–" if value is None else
                         f"{value.mean:.1f} ({value.minimum:.0f}–{value.maximum:.0f})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def checks_table(checks: Sequence[Check]) -> str:
    """Markdown table of the checks with PASS / FAIL / n/a."""
    lines = ["| check | result | data |", "|---|---|---|"]
    for check in checks:
        result = "n/a" if check.passed is None else ("PASS" if check.passed else "FAIL")
        lines.append(f"| {check.name} | {result} | {check.detail} |")
    return "\n".join(lines)


def render_report(summaries: Mapping[str, ConditionSummary], checks: Sequence[Check], config: AnalysisConfig,
                  sections: Sequence[tuple[str, str]] = ()) -> str:
    """The text of ``report.md``: results, definitions, node counts, checks, then ``sections`` (title, body)."""
    parts = [
        "# Reproduction of the paper's experiment",
        "",
        "![Fig. 4](fig4_iterations_per_trial.png)",
        "",
        f"Fig. 4: iterations per trial, mean over seeds; band = ±1 standard error over seeds; each seed's curve "
        f"is smoothed with a centred moving average of {config.smoothing_window_trials} trials before averaging. "
        "Dotted lines: ends of the curriculum stages (computed from the run config).",
        "",
        "## Iterations per trial",
        "",
        results_table(summaries, config),
        "",
        f"Final level: per seed, the mean over trials {config.final_first_trial}–{config.final_last_trial} "
        "(1-based, inclusive); mean, sample standard deviation (ddof = 1) and range over seeds. "
        f"Stable from trial: the first trial t such that the mean curve, smoothed over "
        f"{config.stable_window_trials} trials, stays within "
        f"{config.stable_tolerance * 100:g} % of the final level for every trial from t to the last analysed "
        "trial. Paper values are read from its text (baseline ≈ 4, full ≈ 5, top-down ≈ 11).",
        "",
        "## Node counts (final memory; mean over seeds, min–max)",
        "",
        node_count_table(summaries),
        "",
        "## Checks of the issue",
        "",
        checks_table(checks),
        "",
    ]
    for title, body in sections:
        parts.extend([f"## {title}", "", body.rstrip(), ""])
    return "\n".join(parts)
