"""Sim-to-twin transfer: memories learned on the discrete world, continued on the PyBullet twin (and back).

Measures iterations per trial over the first ``--target-trials`` trials on the new world for:

- ``discrete-twin -> twin``: a full-condition memory of ``--source-trials`` trials on the discrete world with the
  twin's layout (``--layout twin``), continued on the twin;
- ``discrete-ref -> twin``: the same from the discrete world's reference layout (the paper's geometry);
- ``fresh twin``: a new memory on the twin (curriculum from stage 1);
- ``twin -> discrete-twin`` (back): the memory of the first arm after its twin trials, continued on the discrete
  world with the twin layout; ``discrete-twin -> discrete-twin``: the source memory continued on its own world (the
  cost of continuing at all); ``fresh discrete-twin``: the sources' own first trials.

Every run is an ordinary run folder under ``--out`` made by :func:`twin.experiment.runs.execute_run` (a transfer is
``RunSpec.memory``, which continues at the memory's stage and iteration count); a finished folder is skipped and an
interrupted one resumed, so the script can be re-run after Ctrl-C. Writes ``transfer.md`` and ``transfer.json``
to ``--out``. The ``emdb study`` framework (issue 10) was not on main when this was written, and its study files
do not chain one run's memory into another; this script is the transfer study until they do.

    .venv/bin/python benchmarks/transfer.py --seeds 0 1 2 --out runs/transfer --jobs 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

from architecture.run_files import DONE_FILE, MEMORY_DIR
from architecture.runtime import configure_process
from twin.experiment.run_folder import read_trials
from twin.experiment.runs import RunSpec, can_resume, execute_run

WALL_FILE = "wall_s.json"
ARMS = ("discrete-twin -> twin", "discrete-ref -> twin", "fresh twin", "twin -> discrete-twin",
        "discrete-twin -> discrete-twin", "fresh discrete-twin")
#: Target runs draw from other seeds than their sources (offsets keep every run's generator distinct).
TARGET_SEED_OFFSET = 100
BACK_SEED_OFFSET = 200


@dataclass(frozen=True)
class Planned:
    """One run of the study: its folder name, arm (None for a source), the run itself, and the run it starts from.

    Attributes:
        name: folder name under the study's output folder.
        arm: the measured arm this run belongs to ("" = a source run, measured only as ``fresh discrete-twin``).
        seed: the study seed (not the run's seed).
        spec: the run.
        after: name of the run whose ``memory/`` this one starts from ("" = a fresh memory).
    """

    name: str
    arm: str
    seed: int
    spec: RunSpec
    after: str = ""


def plan(seeds: Sequence[int], source_trials: int, target_trials: int, fresh_twin_seeds: Sequence[int],
         out: Path) -> list[list[Planned]]:
    """The study's runs in waves (a wave only needs memories of earlier waves)."""
    def spec(name: str, **fields: object) -> RunSpec:
        return RunSpec(condition="full", out=str(out / name), **fields)  # type: ignore[arg-type]

    sources, targets, back = [], [], []
    for s in seeds:
        t = s + TARGET_SEED_OFFSET
        sources += [Planned(f"discrete-twin_seed{s}", "", s, spec(f"discrete-twin_seed{s}", seed=s,
                                                                   trials=source_trials, layout="twin")),
                    Planned(f"discrete-ref_seed{s}", "", s, spec(f"discrete-ref_seed{s}", seed=s,
                                                                 trials=source_trials, layout="reference"))]
        targets += [Planned(f"twin-from-discrete-twin_seed{s}", ARMS[0], s,
                            spec(f"twin-from-discrete-twin_seed{s}", seed=t, trials=target_trials, world="twin"),
                            after=f"discrete-twin_seed{s}"),
                    Planned(f"twin-from-discrete-ref_seed{s}", ARMS[1], s,
                            spec(f"twin-from-discrete-ref_seed{s}", seed=t, trials=target_trials, world="twin"),
                            after=f"discrete-ref_seed{s}"),
                    Planned(f"discrete-twin-continued_seed{s}", ARMS[4], s,
                            spec(f"discrete-twin-continued_seed{s}", seed=t, trials=target_trials, layout="twin"),
                            after=f"discrete-twin_seed{s}")]
        back.append(Planned(f"discrete-twin-from-twin_seed{s}", ARMS[3], s,
                            spec(f"discrete-twin-from-twin_seed{s}", seed=s + BACK_SEED_OFFSET,
                                 trials=target_trials, layout="twin"),
                            after=f"twin-from-discrete-twin_seed{s}"))
    for s in fresh_twin_seeds:  # first: the longest runs (20 iterations per trial in stages 1-2)
        targets.insert(0, Planned(f"twin-fresh_seed{s}", ARMS[2], s,
                               spec(f"twin-fresh_seed{s}", seed=s + TARGET_SEED_OFFSET, trials=target_trials,
                                    world="twin")))
    return [sources, targets, back]


def _execute(planned: Planned, out: Path) -> float:
    """Runs (or resumes) ``planned``; returns its wall time in seconds (recorded in the folder)."""
    configure_process()
    folder = out / planned.name
    spec = planned.spec
    if planned.after:
        spec = replace(spec, memory=str(out / planned.after / MEMORY_DIR))
    if can_resume(folder):
        spec = replace(spec, resume=str(folder), memory="")
    start = time.perf_counter()
    execute_run(spec)
    wall_s = time.perf_counter() - start
    previous = json.loads((folder / WALL_FILE).read_text())["wall_s"] if (folder / WALL_FILE).is_file() else 0.0
    (folder / WALL_FILE).write_text(json.dumps({"wall_s": previous + wall_s}))
    return wall_s


def run_plan(waves: list[list[Planned]], out: Path, jobs: int, only: Sequence[str] = ()) -> None:
    """Runs every wave's runs not yet done (``jobs`` worker processes), printing one line per finished run.

    ``only`` restricts the runs to names starting with one of its prefixes (the others are left as they are).
    """
    for wave in waves:
        todo = [p for p in wave if not (out / p.name / DONE_FILE).is_file()
                and (not only or any(p.name.startswith(prefix) for prefix in only))]
        if not todo:
            continue
        if jobs <= 1:
            for planned in todo:
                print(f"{planned.name}: {_execute(planned, out):.0f} s", flush=True)
            continue
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=context) as pool:
            futures = {pool.submit(_execute, p, out): p for p in todo}
            for future, planned in futures.items():
                print(f"{planned.name}: {future.result():.0f} s", flush=True)


def _iterations(folder: Path) -> list[float]:
    return [float(v) for v in read_trials(folder / "trials.csv")[0]]


def summarise(waves: list[list[Planned]], out: Path, target_trials: int) -> dict[str, object]:
    """Per arm: iterations per trial over the first ``target_trials`` trials, per seed and over seeds.

    A target run that is not finished is reported apart (``partial``: trials measured and their mean), never
    mixed into an arm's mean. The sources also give ``fresh ... trials 151-250``: a fresh run's first trials after
    its curriculum reaches the classify stage (iteration 3000 = trial 150), a fairer yardstick than its first 100.
    """
    per_arm: dict[str, dict[int, float]] = {arm: {} for arm in ARMS}
    later: dict[str, dict[int, float]] = {"fresh discrete-twin, trials 151-250": {},
                                          "fresh discrete-ref, trials 151-250": {}}
    walls: dict[str, float] = {}
    sources: dict[str, float] = {}
    partial: dict[str, dict[str, float]] = {}
    for wave in waves:
        for planned in wave:
            folder = out / planned.name
            if (folder / WALL_FILE).is_file() and (folder / DONE_FILE).is_file():
                walls[planned.name] = float(json.loads((folder / WALL_FILE).read_text())["wall_s"])
            if not (folder / DONE_FILE).is_file():
                if planned.arm and (folder / "trials.csv").is_file() and _iterations(folder):
                    done = _iterations(folder)
                    partial[planned.name] = {"trials": len(done), "mean": statistics.fmean(done)}
                continue
            iterations = _iterations(folder)
            if planned.arm:
                per_arm[planned.arm][planned.seed] = statistics.fmean(iterations[:target_trials])
                continue
            sources[planned.name] = statistics.fmean(iterations[-100:])
            kind = "twin" if planned.name.startswith("discrete-twin_") else "ref"
            if kind == "twin":
                per_arm[ARMS[5]][planned.seed] = statistics.fmean(iterations[:target_trials])
            if len(iterations) >= 250:
                later[f"fresh discrete-{kind}, trials 151-250"][planned.seed] = statistics.fmean(iterations[150:250])
    rows = {}
    for arm, values in {**per_arm, **later}.items():
        if values:
            seeds = sorted(values)
            numbers = [values[s] for s in seeds]
            rows[arm] = {"seeds": seeds, "per_seed": numbers, "mean": statistics.fmean(numbers),
                         "sd": statistics.stdev(numbers) if len(numbers) > 1 else 0.0}
    return {"target_trials": target_trials, "arms": rows, "partial": partial, "sources_last_100": sources,
            "wall_s": walls}


def write_report(summary: dict[str, object], out: Path) -> str:
    """Writes ``transfer.json`` and ``transfer.md``; returns the markdown."""
    (out / "transfer.json").write_text(json.dumps(summary, indent=1))
    trials = summary["target_trials"]
    arms = summary["arms"]
    assert isinstance(arms, dict)
    lines = [f"| arm | iterations per trial, first {trials} trials (mean ± sd over seeds) | per seed |",
             "| --- | --- | --- |"]
    for arm, row in arms.items():
        per_seed = ", ".join(f"{s}: {v:.2f}" for s, v in zip(row["seeds"], row["per_seed"], strict=True))
        lines.append(f"| {arm} | {row['mean']:.2f} ± {row['sd']:.2f} | {per_seed} |")
    partial = summary["partial"]
    assert isinstance(partial, dict)
    if partial:
        lines += ["", "Not finished (reported apart, not in the means above):", ""]
        lines += [f"- {name}: {row['trials']} trials measured, {row['mean']:.2f} iterations per trial"
                  for name, row in sorted(partial.items())]
    sources = summary["sources_last_100"]
    walls = summary["wall_s"]
    assert isinstance(sources, dict) and isinstance(walls, dict)
    lines += ["", "| run | last 100 trials | wall time |", "| --- | --- | --- |"]
    for name in sorted(set(walls) | set(sources)):
        last = f"{sources[name]:.2f}" if name in sources else ""
        wall = f"{walls[name]:.0f} s" if name in walls else "not timed"
        lines.append(f"| {name} | {last} | {wall} |")
    text = "\n".join(lines) + "\n"
    (out / "transfer.md").write_text(text)
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Parses the arguments, runs what is not done yet and writes the report."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="study seeds (default: 0 1 2)")
    parser.add_argument("--fresh-twin-seeds", type=int, nargs="*", default=None,
                        help="seeds of the fresh twin runs (default: --seeds; each is ~20 iterations per trial)")
    parser.add_argument("--source-trials", type=int, default=750, help="trials of the discrete memories")
    parser.add_argument("--target-trials", type=int, default=100, help="trials on the new world")
    parser.add_argument("--out", default="runs/transfer", help="study folder (default: %(default)s)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default: %(default)s)")
    parser.add_argument("--report-only", action="store_true", help="only summarise the runs already done")
    parser.add_argument("--only", nargs="*", default=(), metavar="PREFIX",
                        help="run only the runs whose folder name starts with one of these prefixes")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fresh = args.seeds if args.fresh_twin_seeds is None else args.fresh_twin_seeds
    waves = plan(args.seeds, args.source_trials, args.target_trials, fresh, out)
    if not args.report_only:
        run_plan(waves, out, args.jobs, args.only)
    print(write_report(summarise(waves, out, args.target_trials), out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
