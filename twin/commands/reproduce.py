"""``emdb reproduce``: the paper's experiment (3 conditions × N seeds), Fig. 4-7, goal tables and the report."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from twin.report import CONDITION_ORDER, AnalysisConfig
from twin.reproduce import ReproduceConfig, reproduce


def config_from_args(args: argparse.Namespace) -> ReproduceConfig:
    """Converts the parsed arguments into a :class:`ReproduceConfig`."""
    analysis = dataclasses.replace(AnalysisConfig(), smoothing_window_trials=args.smoothing)
    return ReproduceConfig(out_dir=Path(args.out), seeds=args.seeds, jobs=args.jobs, trials=args.trials,
                           conditions=tuple(args.conditions), show=args.show, analysis=analysis)


def _main(args: argparse.Namespace) -> int:
    reproduce(config_from_args(args))
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``reproduce`` subcommand."""
    defaults = ReproduceConfig()
    parser = subparsers.add_parser(
        "reproduce", help="run the paper's experiment and write Fig. 4-7, goal tables, summary and report",
        description="Runs every condition x seed as a one-thread process (runs already DONE are skipped, "
                    "interrupted ones resumed), then writes fig4_iterations_per_trial.png, goal graphs, goal "
                    "tables, the activation-area figure, summary.json and report.md into --out.")
    parser.add_argument("--out", default=str(defaults.out_dir), help="output folder (default: %(default)s)")
    parser.add_argument("--seeds", type=int, default=defaults.seeds, help="seeds per condition (default: 10)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: the core count)")
    parser.add_argument("--trials", type=int, default=defaults.trials, help="trials per run (default: 750)")
    parser.add_argument("--conditions", nargs="+", choices=CONDITION_ORDER, default=list(defaults.conditions),
                        help="conditions to run (default: all three)")
    parser.add_argument("--smoothing", type=int, default=defaults.analysis.smoothing_window_trials,
                        help="Fig. 4 centred moving-average window in trials (default: %(default)s)")
    parser.add_argument("--no-show", dest="show", action="store_false",
                        help="do not open Fig. 4 at the end (it is never opened without a display)")
    parser.set_defaults(func=_main)
