"""``emdb study FILE``: every variant × seed of a study, then its table, figures and ``study.md``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from architecture.interrupts import exit_code, ignore_stop_signals, signum_of
from twin.cli.failures import interrupted_line
from twin.cli.progress import Progress
from twin.experiment.executor import ExecutorConfig, describe_runs
from twin.experiment.study import StudyOutcome, load_study, plan_study, run_study, shipped_studies


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--jobs`` and ``--ray [ADDRESS]``, shared by the commands that run many runs."""
    parser.add_argument("--jobs", type=int, default=None,
                        help="runs at the same time (local processes, or the CPUs of a local Ray; default: cores)")
    parser.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                        help="run on Ray: alone, start a local Ray instance (dashboard off, loopback only); with "
                             "an ADDRESS, join that cluster (needs pip install 'emdb-twin[ray]')")


def executor_from_args(args: argparse.Namespace) -> ExecutorConfig:
    """The executor config of ``--jobs`` and ``--ray``."""
    return ExecutorConfig(jobs=args.jobs, ray_address=args.ray)


def _out_dir(args: argparse.Namespace, name: str) -> Path:
    return Path(args.out) if args.out else Path("runs") / "studies" / name


def study_command(args: argparse.Namespace, progress: bool = True) -> StudyOutcome:
    """Loads (and so validates) the study, then runs it with a progress display of trials over all runs."""
    study = load_study(args.file, trials=args.trials, seeds=range(args.seeds) if args.seeds else None)
    out = _out_dir(args, study.name)
    executor = executor_from_args(args)
    with Progress(f"study {study.name}", enabled=progress) as display:
        return run_study(study, out, executor,
                         progress=lambda runs, all_runs, trials, all_trials: display.update(trials, all_trials),
                         only=tuple(args.only))


def _main(args: argparse.Namespace) -> int:
    try:
        outcome = study_command(args)
    except KeyboardInterrupt as stop:
        ignore_stop_signals()
        study = load_study(args.file, trials=args.trials, seeds=range(args.seeds) if args.seeds else None)
        runs = plan_study(study, _out_dir(args, study.name))
        state = describe_runs([run.run_dir for run in runs])
        print(f"emdb study: {interrupted_line(signum_of(stop), state)}", file=sys.stderr)
        return exit_code(signum_of(stop))
    print(f"{outcome.completed_runs} of {outcome.planned_runs} runs complete; running took "
          f"{outcome.running_s:.1f} s")
    for run, error in outcome.failures:
        print(f"  FAILED {run.run_dir.name}: {error.splitlines()[0]}")
    print(f"Report: {outcome.files['report']}")
    return 0 if not outcome.failures and outcome.completed_runs == outcome.planned_runs else 1


def register(subparsers: Any) -> None:
    """Adds the ``study`` subcommand."""
    parser = subparsers.add_parser(
        "study", help="run a study (base conditions and config variants x seeds) and write its table and figures",
        description="Runs every variant x seed of a study file (runs already DONE are skipped, interrupted ones "
                    "resumed), then writes study.md, study.json, study_curves.png and study_final_levels.png. "
                    f"Shipped studies: {', '.join(shipped_studies()) or 'none'}.")
    parser.add_argument("file", help="a study TOML file, or the name of a shipped study (configs/studies/)")
    parser.add_argument("--out", default="", help="output folder (default: runs/studies/<study name>)")
    parser.add_argument("--trials", type=int, default=None, help="trials per run (default: the study's)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (default: the study's)")
    parser.add_argument("--only", nargs="+", default=[], metavar="VARIANT",
                        help="run only these variants now (the outputs still cover every completed run)")
    add_executor_arguments(parser)
    parser.set_defaults(func=_main)
