"""``emdb stats``: mean iterations per trial of run folders over a trial window, as the report computes it."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from architecture.run_files import TRIALS_FILE
from twin.errors import ConfigError, check_int
from twin.experiment.decline import decline_findings, decline_markdown
from twin.experiment.run_folder import load_run, read_trials
from twin.experiment.stats import trial_matrix, window_means


@dataclass(frozen=True)
class StatsConfig:
    """Arguments of ``emdb stats``.

    Attributes:
        runs: run folders (each with a ``trials.csv``).
        first_trial: first trial of the window (1-based).
        last_trial: last trial of the window (1-based, inclusive).
    """

    runs: tuple[Path, ...]
    first_trial: int = 651
    last_trial: int = 750

    def __post_init__(self) -> None:
        if not self.runs:
            raise ConfigError("stats.runs=(): name at least one run folder")
        check_int("stats.first_trial", self.first_trial, 1)
        check_int("stats.last_trial", self.last_trial, self.first_trial)
        for run in self.runs:
            if not (run / TRIALS_FILE).is_file():
                raise ConfigError(f"stats.runs: {str(run)!r} has no {TRIALS_FILE}")


def trial_stats(config: StatsConfig) -> dict[Path, float]:
    """Each run's mean iterations per trial over the window (NaN for a run that has not reached it)."""
    series = [read_trials(run / TRIALS_FILE)[0] for run in config.runs]
    means = window_means(trial_matrix(series, config.last_trial), config.first_trial, config.last_trial)
    return {run: float(mean) for run, mean in zip(config.runs, means, strict=True)}


def decline_text(runs: tuple[Path, ...]) -> str:
    """The report's top-down decline section for the given run folders (top-down ones, full ones to compare)."""
    loaded = [load_run(run) for run in runs]
    top_down = [decline_findings(run) for run in loaded if run.condition == "top-down"]
    full = [decline_findings(run) for run in loaded if run.condition == "full"]
    if not top_down:
        raise ConfigError("stats --decline: none of the run folders is a top-down run")
    return decline_markdown(top_down, full)


def _main(args: argparse.Namespace) -> int:
    if args.decline:
        StatsConfig(tuple(args.runs), args.first, args.last)
        print(decline_text(tuple(args.runs)))
        return 0
    config = StatsConfig(tuple(args.runs), args.first, args.last)
    means = trial_stats(config)
    for run, mean in means.items():
        print(f"{run}: {mean:.2f}")
    values = np.array(list(means.values()))
    spread = f" (sd over runs {np.nanstd(values, ddof=1):.2f})" if values.size > 1 else ""
    print(f"mean over {values.size} runs: {np.nanmean(values):.2f}{spread} for trials "
          f"{config.first_trial}-{config.last_trial}")
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``stats`` subcommand."""
    parser = subparsers.add_parser("stats", help="mean iterations per trial of run folders over a trial window",
                                   description="Prints each run's mean iterations per trial over trials "
                                               "--first..--last (1-based, inclusive) and the mean over runs.")
    parser.add_argument("runs", nargs="+", type=Path, help="run folders")
    parser.add_argument("--first", type=int, default=651, help="first trial of the window (default: %(default)s)")
    parser.add_argument("--last", type=int, default=750, help="last trial of the window (default: %(default)s)")
    parser.add_argument("--decline", action="store_true",
                        help="instead: why top-down only gets worse after trial ~350, from top-down run folders "
                             "(full ones are compared), as in the report")
    parser.set_defaults(func=_main)
