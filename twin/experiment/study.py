"""Studies: base conditions and variants of them (dotted-path config overrides) × seeds, run through the executor.

A study file (TOML, see ``configs/studies/``)::

    name = "ablations"
    description = "what the study asks"
    seeds = 10                      # seeds 0..9 (or a list of seeds)
    trials = 750
    final_trials = [651, 750]       # the window of the final level (1-based, inclusive)
    bases = ["baseline", "top-down", "full"]   # condition names or condition TOML files (relative to the study)

    [[variants]]                    # one variant: one base with a set of overrides
    base = "full"
    name = "full+no-depth-limit"    # optional; default: <base>+<leaf>=<value>...
    set = { "internal_effectance.max_depth" = -1 }

    [[grid]]                        # one variant per base per combination of the listed values
    bases = ["full"]
    values = { "learning.attenuation" = [0.5, 0.9] }

An override path names a field of the condition (``learning.attenuation``, ``internal_effectance.max_depth``;
``-1`` means "no limit" there, as in condition files) or of the perceptual classes
(``perceptual_class.containment_threshold``). :func:`load_study` builds every variant's configs, so an unknown
field or a bad value is a one-line :class:`StudyError` before anything runs.

Runs are planned seed by seed (every variant's seed 0 first, then seed 1, ...), so a study stopped early has
complete seeds for every variant. Each run's folder is ``<out>/runs/<variant>_seed<N>``; a folder that holds
``DONE`` is skipped, an interrupted one resumes, and a folder made with a different config is refused.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import re
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from architecture.classifier.config import ENGINE
from architecture.config import ConditionConfig, condition_from_toml
from architecture.errors import ArchitectureError
from architecture.perceptual_class import PerceptualClassConfig
from architecture.run_files import CONFIG_FILE
from twin.env.factory import WORLD_NAMES
from twin.errors import TwinError
from twin.experiment.executor import ExecutorConfig, ExecutorProgress, run_tasks
from twin.experiment.inference import Interval, WelchTest, mean_interval, welch_test
from twin.experiment.run_folder import is_done, read_trials
from twin.experiment.run_hashes import hashes_of_runs
from twin.experiment.runs import resolve_condition, run_one

RUNS_SUBDIR = "runs"
#: Override paths starting with this name address the perceptual classes' rules; all others the condition.
PERCEPTUAL_CLASS_ROOT = "perceptual_class"
STUDY_KEYS = ("name", "description", "seeds", "trials", "final_trials", "bases", "variants", "grid", "world")


class StudyError(TwinError, ValueError):
    """A study file is malformed, names an unknown field or sets a bad value; or a run folder does not match."""


@dataclass(frozen=True)
class Variant:
    """One configuration of a study: a base condition with overrides.

    Attributes:
        name: the variant's name (also its run folders' prefix); a base's name is the base itself.
        base: the base condition's name (equal to ``name`` for a base).
        overrides: the dotted-path overrides as given (empty for a base).
        condition: the resulting condition (named ``name``).
        perceptual_class: the resulting rules of the perceptual classes.
    """

    name: str
    base: str
    overrides: tuple[tuple[str, Any], ...]
    condition: ConditionConfig
    perceptual_class: PerceptualClassConfig

    @property
    def is_base(self) -> bool:
        """True for a base condition (no overrides)."""
        return not self.overrides


@dataclass(frozen=True)
class Study:
    """A parsed, validated study.

    Attributes:
        name: study name. description: what it asks. source: the study file.
        seeds: the seeds of every variant. trials: trials per run. final_trials: the final-level window.
        world: the world of every run. variants: bases first, then the variants in file order.
    """

    name: str
    description: str
    source: Path
    seeds: tuple[int, ...]
    trials: int
    final_trials: tuple[int, int]
    world: str
    variants: tuple[Variant, ...]

    def variant(self, name: str) -> Variant:
        """The variant called ``name``."""
        for variant in self.variants:
            if variant.name == name:
                return variant
        raise KeyError(name)


@dataclass(frozen=True)
class StudyRun:
    """One run of a study (what a worker gets).

    Attributes:
        variant: the variant's name. seed: run seed. trials: trial target. run_dir: its run folder.
        world: world name. condition: the variant's condition. perceptual_class: its class rules.
    """

    variant: str
    seed: int
    trials: int
    run_dir: Path
    world: str
    condition: ConditionConfig
    perceptual_class: PerceptualClassConfig


def execute_study_run(run: StudyRun) -> None:
    """Runs (or resumes) one study run into its folder; called in a worker."""
    run_one(run.condition, run.seed, run.trials, run.run_dir, run.world, run.perceptual_class)


# ------------------------------------------------------------------------------------------------ parsing
def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "-".join(_value_text(v) for v in value)
    return str(value)


def default_variant_name(base: str, overrides: Sequence[tuple[str, Any]]) -> str:
    """``<base>+<leaf>=<value>+...``: the name of a variant given no name (``-1`` of max_depth reads ``none``)."""
    parts = []
    for path, value in overrides:
        leaf = path.rsplit(".", 1)[-1]
        text = "none" if leaf == "max_depth" and value == -1 else _value_text(value)
        parts.append(f"{leaf}={text}")
    return "+".join([base, *parts])


def _check_name(name: str, where: str) -> None:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._=+-]*", name):
        raise StudyError(f"{where}={name!r}: expected letters, digits and . _ = + - (it names run folders)")


def _set_path(document: dict[str, Any], path: str, value: Any, root_name: str) -> None:
    """Sets ``path`` (dotted, relative to ``document``) to ``value``; the field must exist and not be a table."""
    keys = path.split(".")
    node: Any = document
    for depth, key in enumerate(keys):
        if not isinstance(node, dict):
            raise StudyError(f"override {path!r}: {'.'.join(keys[:depth])} is a value, not a table")
        if key not in node:
            where = ".".join(keys[:depth]) or root_name
            raise StudyError(f"override {path!r}: unknown field {key!r} of {where}; allowed: "
                             f"{', '.join(sorted(node))}")
        if depth == len(keys) - 1:
            if isinstance(node[key], dict):
                raise StudyError(f"override {path!r}: is a table; name one of its fields "
                                 f"({', '.join(sorted(node[key]))})")
            if isinstance(node[key], list) and node[key] and isinstance(node[key][0], dict):
                raise StudyError(f"override {path!r}: a list of tables cannot be overridden")
            node[key] = list(value) if isinstance(value, list | tuple) else value
        else:
            node = node[key]


def apply_overrides(base: ConditionConfig, overrides: Sequence[tuple[str, Any]], name: str
                    ) -> tuple[ConditionConfig, PerceptualClassConfig]:
    """The condition and class rules of ``base`` with ``overrides`` applied, validated, the condition renamed.

    Raises:
        StudyError: an unknown path or a value the configs refuse (the message names the variant).
    """
    condition = base.to_dict()
    condition["name"] = name
    classes = dataclasses.asdict(PerceptualClassConfig())
    for path, value in overrides:
        if not isinstance(path, str) or not path:
            raise StudyError(f"variant {name!r}: override path {path!r} is not a dotted field name")
        head, _, rest = path.partition(".")
        if head == PERCEPTUAL_CLASS_ROOT:
            if not rest:
                raise StudyError(f"override {path!r}: name a field of {PERCEPTUAL_CLASS_ROOT}")
            _set_path(classes, rest, value, PERCEPTUAL_CLASS_ROOT)
        else:
            if head == "name":
                raise StudyError(f"override {path!r}: the name is the variant's (set 'name' of the variant)")
            _set_path(condition, path, value, "condition")
    try:
        return condition_from_toml(copy.deepcopy(condition)), PerceptualClassConfig(**classes)
    except (ArchitectureError, TypeError, ValueError) as error:
        raise StudyError(f"variant {name!r}: {error}") from None


def _seeds(value: Any) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise StudyError(f"seeds={value!r}: expected a count >= 1 or a list of seeds >= 0")
        return tuple(range(value))
    if isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                                 for v in value):
        if len(set(value)) != len(value):
            raise StudyError(f"seeds={value!r}: a seed is listed twice")
        return tuple(value)
    raise StudyError(f"seeds={value!r}: expected a count >= 1 or a list of seeds >= 0")


def _int(data: Mapping[str, Any], key: str, default: int, low: int) -> int:
    value = data.get(key, default)
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise StudyError(f"{key}={value!r}: expected an integer >= {low}")
    return value


def _overrides(table: Any, where: str) -> tuple[tuple[str, Any], ...]:
    if not isinstance(table, dict) or not table:
        raise StudyError(f"{where}: expected a table of dotted field paths and values, got {table!r}")
    return tuple(table.items())


def _base_condition(name: str, study_dir: Path) -> ConditionConfig:
    path = Path(name)
    candidate = path if path.is_absolute() else study_dir / path
    try:
        return resolve_condition(str(candidate) if candidate.is_file() else name)
    except (TwinError, ArchitectureError) as error:
        raise StudyError(f"bases: {error}") from None


def parse_study(data: Mapping[str, Any], source: Path, trials: int | None = None,
                seeds: Sequence[int] | None = None) -> Study:
    """Validates a study document and builds every variant (``trials``/``seeds`` override the file's).

    Raises:
        StudyError: the first problem, in one line.
    """
    unknown = sorted(set(data) - set(STUDY_KEYS))
    if unknown:
        raise StudyError(f"{source.name}: unknown keys {unknown}; allowed: {', '.join(STUDY_KEYS)}")
    name = data.get("name", source.stem)
    _check_name(name, "name")
    run_trials = trials if trials is not None else _int(data, "trials", 750, 1)
    if run_trials < 1:
        raise StudyError(f"trials={run_trials!r}: expected an integer >= 1")
    study_seeds = tuple(seeds) if seeds is not None else _seeds(data.get("seeds", 10))
    window = data.get("final_trials", [651, 750])
    if (not isinstance(window, list) or len(window) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in window)
            or not 1 <= window[0] <= window[1]):
        raise StudyError(f"final_trials={window!r}: expected [first, last] with 1 <= first <= last")
    first, last = int(window[0]), int(window[1])
    if trials is not None and last > run_trials:  # a shortened study: the same-length window at its end
        first, last = max(1, run_trials - (last - first)), run_trials
    if last > run_trials:
        raise StudyError(f"final_trials={window!r}: ends after the last trial ({run_trials})")
    world = data.get("world", "discrete")
    if world not in WORLD_NAMES:
        raise StudyError(f"world={world!r}: unknown; allowed: {', '.join(WORLD_NAMES)}")
    bases = data.get("bases")
    if not isinstance(bases, list) or not bases or not all(isinstance(b, str) for b in bases):
        raise StudyError(f"bases={bases!r}: expected a non-empty list of condition names or files")
    study_dir = source.parent
    base_configs: dict[str, ConditionConfig] = {}
    variants: list[Variant] = []
    for base in bases:
        condition = _base_condition(base, study_dir)
        _check_name(condition.name, "bases")
        if condition.name in base_configs:
            raise StudyError(f"bases: {condition.name!r} is listed twice")
        base_configs[condition.name] = condition
        variants.append(Variant(condition.name, condition.name, (), condition, PerceptualClassConfig()))

    def base_of(value: Any, where: str) -> ConditionConfig:
        if value not in base_configs:
            raise StudyError(f"{where}: base {value!r} is not one of bases ({', '.join(base_configs)})")
        return base_configs[value]

    planned: list[tuple[str, str | None, tuple[tuple[str, Any], ...]]] = []
    for index, entry in enumerate(data.get("variants", [])):
        where = f"variants[{index}]"
        if not isinstance(entry, dict) or set(entry) - {"base", "name", "set"}:
            raise StudyError(f"{where}: expected a table with base, set and an optional name")
        base_of(entry.get("base"), where)
        planned.append((entry["base"], entry.get("name"), _overrides(entry.get("set"), f"{where}.set")))
    for index, entry in enumerate(data.get("grid", [])):
        where = f"grid[{index}]"
        if not isinstance(entry, dict) or set(entry) - {"bases", "values"}:
            raise StudyError(f"{where}: expected a table with bases and values")
        grid_bases = entry.get("bases")
        if not isinstance(grid_bases, list) or not grid_bases:
            raise StudyError(f"{where}.bases={grid_bases!r}: expected a non-empty list of bases")
        values = entry.get("values")
        if not isinstance(values, dict) or not values:
            raise StudyError(f"{where}.values: expected a table of dotted field paths and lists of values")
        for path, options in values.items():
            if not isinstance(options, list) or not options:
                raise StudyError(f"{where}.values.{path}={options!r}: expected a non-empty list of values")
        for base in grid_bases:
            base_of(base, where)
            for combination in itertools.product(*values.values()):
                planned.append((base, None, tuple(zip(values, combination, strict=True))))
    names = set(base_configs)
    for base, given, overrides in planned:
        variant_name = given if given is not None else default_variant_name(base, overrides)
        _check_name(variant_name, "variant name")
        if variant_name in names:
            raise StudyError(f"variant {variant_name!r} is defined twice (or clashes with a base)")
        names.add(variant_name)
        condition, classes = apply_overrides(base_configs[base], overrides, variant_name)
        variants.append(Variant(variant_name, base, overrides, condition, classes))
    description = data.get("description", "")
    if not isinstance(description, str):
        raise StudyError(f"description={description!r}: expected a string")
    return Study(name, description, source, study_seeds, run_trials, (first, last), world, tuple(variants))


def load_study(path: str | Path, trials: int | None = None, seeds: Sequence[int] | None = None) -> Study:
    """Reads and validates a study file (a path, or the name of a study shipped in ``configs/studies/``).

    Raises:
        StudyError: no such file, not TOML, or any problem :func:`parse_study` finds.
    """
    source = Path(path)
    if not source.is_file():
        shipped = SHIPPED_STUDIES / f"{path}.toml"
        if shipped.is_file():
            source = shipped
        else:
            raise StudyError(f"study={str(path)!r}: no such file (shipped studies: {', '.join(shipped_studies())})")
    try:
        data = tomllib.loads(source.read_text())
    except tomllib.TOMLDecodeError as error:
        raise StudyError(f"study={str(source)!r}: not valid TOML ({error})") from None
    except UnicodeDecodeError as error:
        raise StudyError(f"study={str(source)!r}: not a text file (byte {error.start} is not UTF-8); give a "
                         "study TOML file") from None
    except OSError as error:
        raise StudyError(f"study={str(source)!r}: cannot be read ({error.strerror})") from None
    return parse_study(data, source, trials, seeds)


#: The studies shipped with the project.
SHIPPED_STUDIES = Path(__file__).resolve().parents[2] / "configs" / "studies"


def shipped_studies() -> list[str]:
    """Names of the study files in ``configs/studies/``."""
    return sorted(p.stem for p in SHIPPED_STUDIES.glob("*.toml")) if SHIPPED_STUDIES.is_dir() else []


# ----------------------------------------------------------------------------------------------- planning
def plan_study(study: Study, out_dir: Path) -> list[StudyRun]:
    """Every run of ``study`` seed by seed (all variants' first seed, then the second, ...)."""
    runs_dir = out_dir / RUNS_SUBDIR
    return [StudyRun(v.name, seed, study.trials, runs_dir / f"{v.name}_seed{seed}", study.world, v.condition,
                     v.perceptual_class)
            for seed in study.seeds for v in study.variants]


def _normalised(run: StudyRun) -> dict[str, Any]:
    return {"architecture": run.condition.to_dict(), "perceptual_class": dataclasses.asdict(run.perceptual_class),
            "seed": run.seed, "world": run.world}


def check_run_folders(runs: Sequence[StudyRun]) -> None:
    """Refuses run folders that were made with another config (a changed study file, a reused ``--out``).

    The trial target may differ (a longer target extends nothing: the runner keeps the folder's own).

    Raises:
        StudyError: naming the first mismatching folder.
    """
    for run in runs:
        path = run.run_dir / CONFIG_FILE
        if not path.is_file():
            continue
        saved = json.loads(path.read_text())
        try:
            found = {"architecture": ConditionConfig.from_dict(saved["architecture"]).to_dict(),
                     "perceptual_class": dataclasses.asdict(PerceptualClassConfig.from_dict(saved["perceptual_class"])),
                     "seed": int(saved["seed"]), "world": saved.get("world", "discrete")}
        except (KeyError, TypeError, ArchitectureError) as error:
            raise StudyError(f"{run.run_dir}: unreadable {CONFIG_FILE} ({error})") from None
        found["architecture"]["name"] = run.condition.name
        if json.loads(json.dumps(found)) != json.loads(json.dumps(_normalised(run))):
            raise StudyError(f"{run.run_dir}: made with another config than variant {run.variant!r} of this "
                             "study; use another --out or remove the folder")
        if int(saved["trials"]) != run.trials:
            raise StudyError(f"{run.run_dir}: has a trial target of {saved['trials']}, the study {run.trials}; "
                             "use another --out")


# ------------------------------------------------------------------------------------------------ results
@dataclass(frozen=True)
class VariantResult:
    """The final levels of one variant and its comparison with its base.

    Attributes:
        variant: the variant. finals: per completed seed, the mean iterations per trial of the final window.
        seeds: the completed seeds (same order). interval: mean, sd and 95 % t interval of ``finals``.
        test: Welch's test of variant minus base (None for a base, or with fewer than two seeds on a side).
        curves: per completed seed, iterations per trial (index 0 = trial 1).
    """

    variant: Variant
    finals: tuple[float, ...]
    seeds: tuple[int, ...]
    interval: Interval | None
    test: WelchTest | None
    curves: tuple[tuple[float, ...], ...]


def collect_results(study: Study, runs: Sequence[StudyRun]) -> list[VariantResult]:
    """Reads every completed run's ``trials.csv`` and summarises each variant (results come from the folders)."""
    first, last = study.final_trials
    per_variant: dict[str, list[tuple[int, float, tuple[float, ...]]]] = {v.name: [] for v in study.variants}
    for run in runs:
        if not is_done(run.run_dir):
            continue
        iterations, _ = read_trials(run.run_dir / "trials.csv")
        block = iterations[first - 1:last]
        if len(block) == 0:
            continue
        per_variant[run.variant].append((run.seed, float(block.mean()), tuple(float(v) for v in iterations)))
    finals = {name: [f for _, f, _ in rows] for name, rows in per_variant.items()}
    results = []
    for variant in study.variants:
        rows = per_variant[variant.name]
        values = finals[variant.name]
        interval = mean_interval(values) if values else None
        test = None
        base_values = finals[variant.base]
        if not variant.is_base and len(values) >= 2 and len(base_values) >= 2:
            test = welch_test(values, base_values)
        results.append(VariantResult(variant, tuple(values), tuple(s for s, _, _ in rows), interval, test,
                                     tuple(c for _, _, c in rows)))
    return results


def _fmt(value: float | None, digits: int = 2) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _p_text(test: WelchTest | None) -> str:
    if test is None or math.isnan(test.p_value):
        return "–"
    return "< 0.001" if test.p_value < 0.001 else f"{test.p_value:.3f}"


def overrides_text(variant: Variant) -> str:
    """The variant's overrides as ``path = value`` (``base`` for a base)."""
    if variant.is_base:
        return "(base)"
    return ", ".join(f"`{path} = {json.dumps(value)}`" for path, value in variant.overrides)


def results_table(results: Sequence[VariantResult], study: Study) -> str:
    """The markdown table: seeds, mean, sd, 95 % interval, difference from the base and Welch's p."""
    first, last = study.final_trials
    lines = [f"| variant | overrides | seeds | mean iterations per trial (trials {first}–{last}) | sd | 95 % CI | "
             "Δ vs base | p (Welch) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for result in results:
        interval = result.interval
        mean = _fmt(interval.mean if interval else None)
        sd = _fmt(interval.sd if interval and interval.n > 1 else None)
        ci = "–" if interval is None or math.isnan(interval.low) else f"{interval.low:.2f}–{interval.high:.2f}"
        delta = "–" if result.test is None else f"{result.test.difference:+.2f}"
        lines.append(f"| {result.variant.name} | {overrides_text(result.variant)} | {len(result.finals)} | {mean} | "
                     f"{sd} | {ci} | {delta} | {_p_text(result.test)} |")
    return "\n".join(lines)


def results_dict(results: Sequence[VariantResult], study: Study) -> dict[str, Any]:
    """Plain values of the results (``study.json``)."""
    def clean(value: float | None) -> float | None:
        return None if value is None or math.isnan(value) else value

    rows = []
    for result in results:
        interval, test = result.interval, result.test
        rows.append({"variant": result.variant.name, "base": result.variant.base,
                     "overrides": {path: value for path, value in result.variant.overrides},
                     "seeds": list(result.seeds), "final_per_seed": list(result.finals),
                     "mean": clean(interval.mean) if interval else None, "sd": clean(interval.sd) if interval else None,
                     "ci95": [clean(interval.low), clean(interval.high)] if interval else None,
                     "difference_vs_base": clean(test.difference) if test else None,
                     "welch_t": clean(test.t) if test else None, "welch_df": clean(test.df) if test else None,
                     "p_value": clean(test.p_value) if test else None})
    return {"study": study.name, "trials": study.trials, "final_trials": list(study.final_trials),
            "seeds": list(study.seeds), "world": study.world, "variants": rows, "engine": ENGINE}


@dataclass(frozen=True)
class StudyOutcome:
    """What a study produced.

    Attributes:
        results: one per variant. files: the written outputs by kind. completed_runs / planned_runs: counts.
        failures: failed runs with their error. running_s: wall time spent running.
    """

    results: list[VariantResult]
    files: dict[str, Path]
    completed_runs: int
    planned_runs: int
    failures: list[tuple[StudyRun, str]]
    running_s: float


def render_study_md(study: Study, results: Sequence[VariantResult], files: Mapping[str, Path], completed: int,
                    planned: int, running_s: float, backend: str) -> str:
    """The study's report: what it is, the table, the figures, and which runs are missing."""
    first, last = study.final_trials
    missing = planned - completed
    lines = [f"# Study `{study.name}`", ""]
    if study.description:
        lines += [study.description.strip(), ""]
    lines += [f"{len(study.variants)} variants × {len(study.seeds)} seeds (seeds {', '.join(map(str, study.seeds))}),"
              f" {study.trials} trials per run on the {study.world} world; {completed} of {planned} runs complete"
              + (f" (**{missing} missing**: the table uses the completed seeds only; run the same command again "
                 "to finish them)" if missing else "") + ".",
              f"Final level = mean iterations per trial over trials {first}–{last} of each run; the table gives mean, "
              "sample sd and the 95 % Student-t interval over seeds, the difference of the variant's mean from its "
              "base's and the two-sided p value of Welch's t test (no correction for the number of comparisons).",
              "", results_table(results, study), "",
              f"![curves]({files['curves'].name})", "",
              f"![final levels]({files['finals'].name})", "",
              f"This run of the study: {running_s:.0f} s of running on the {backend} backend (runs already done "
              "are not counted). Per-seed values are in `study.json`, the run folders under `runs/`.", ""]
    return "\n".join(lines)


def summarise_study(study: Study, out_dir: Path, runs: Sequence[StudyRun], running_s: float = 0.0,
                    backend: str = "local") -> tuple[list[VariantResult], dict[str, Path]]:
    """Writes ``study.json``, ``study.md`` and the two figures from the run folders; returns the results."""
    from twin.experiment.figures.study_figures import plot_final_levels, plot_study_curves

    results = collect_results(study, runs)
    files = {"curves": out_dir / "study_curves.png", "finals": out_dir / "study_final_levels.png",
             "json": out_dir / "study.json", "report": out_dir / "study.md"}
    plot_study_curves(results, study.final_trials, files["curves"])
    plot_final_levels(results, study.final_trials, files["finals"])
    values = {**results_dict(results, study),
              "run_files_sha256": hashes_of_runs([run.run_dir for run in runs if is_done(run.run_dir)])}
    files["json"].write_text(json.dumps(values, indent=1) + "\n")
    completed = sum(1 for run in runs if is_done(run.run_dir))
    files["report"].write_text(render_study_md(study, results, files, completed, len(runs), running_s, backend))
    return results, files


def run_study(study: Study, out_dir: Path, executor: ExecutorConfig,
              progress: ExecutorProgress | None = None, only: Sequence[str] = ()) -> StudyOutcome:
    """Runs every missing run of ``study`` into ``out_dir/runs`` and writes the table, figures and ``study.md``.

    Args:
        study: the study. out_dir: its output folder. executor: where the runs execute.
        progress: called with (runs done, runs in all, trials done, trials in all).
        only: run only these variants now (all when empty); the outputs still cover every completed run.

    Raises:
        StudyError: a run folder was made with another config, or ``only`` names an unknown variant.
    """
    runs = plan_study(study, out_dir)
    check_run_folders(runs)
    names = {v.name for v in study.variants}
    for name in only:
        if name not in names:
            raise StudyError(f"only={name!r}: not a variant of {study.name}; variants: {', '.join(sorted(names))}")
    to_run = [run for run in runs if not only or run.variant in only]
    (out_dir / RUNS_SUBDIR).mkdir(parents=True, exist_ok=True)
    (out_dir / "study.toml").write_text(study.source.read_text())
    started = time.perf_counter()
    failures = run_tasks(to_run, execute_study_run, executor, progress)
    running_s = time.perf_counter() - started
    results, files = summarise_study(study, out_dir, runs, running_s, executor.backend)
    completed = sum(1 for run in runs if is_done(run.run_dir))
    return StudyOutcome(results, files, completed, len(runs), failures, running_s)
