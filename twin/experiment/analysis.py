"""Turns a folder of finished runs into the experiment's outputs (figures, goal tables, summary, report).

Everything here reads run folders (:mod:`twin.experiment.run_folder`) and calls the pure figure and report functions.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from architecture.numeric_provenance import started_counts
from twin.experiment.decline import decline_findings, decline_markdown
from twin.experiment.figures.activation_areas import (
    AreaSeries,
    StateLevel,
    activation_grid,
    level_shares,
    plot_activation_areas,
    span_of,
)
from twin.experiment.figures.fig4 import plot_iterations_per_trial
from twin.experiment.figures.goal_graph import plot_goal_graph
from twin.experiment.figures.goal_table import goal_table_markdown, write_goal_table
from twin.experiment.goal_description import (
    SCALE_STATE,
    ClassSource,
    DescriptionConfig,
    PerceptLandmarks,
    describe_class,
)
from twin.experiment.memory_analysis import (
    BOTTOM_UP,
    GoalInfo,
    describe_goals,
    goal_graph,
    node_counts,
    open_class_store,
)
from twin.experiment.report import (
    CONDITION_ORDER,
    PAPER_LEVELS,
    AnalysisConfig,
    Check,
    ConditionSummary,
    level_checks,
    render_report,
    summary_dict,
    write_summary_json,
)
from twin.experiment.run_folder import RunResult, iterations_per_trial, stage_ends, world_config
from twin.experiment.run_hashes import hashes_of_runs
from twin.experiment.stats import (
    TrialCurve,
    curve_over_seeds,
    median_seed_index,
    moving_average,
    spread,
    stable_trial,
    stage_boundary_trials,
    trial_matrix,
    window_means,
)
from twin.world.percept import PERCEPT_FIELDS, PERCEPT_SIZE

SUBGOAL_CONDITIONS: tuple[str, ...] = ("top-down", "full")
FIG4_FILE = "fig4_iterations_per_trial.png"
FIG7_FILE = "fig7_activation_areas.png"
SUMMARY_FILE = "summary.json"
REPORT_FILE = "report.md"
ClassLoader = Callable[[Path], ClassSource]


@dataclass(frozen=True)
class AnalysisOutputs:
    """What :func:`analyse` wrote.

    Attributes:
        fig4: path of Fig. 4.
        files: every file written, by short name.
        summaries: per-condition summaries.
        checks: the issue's checks.
    """

    fig4: Path
    files: dict[str, Path]
    summaries: dict[str, ConditionSummary]
    checks: list[Check]


def group_by_condition(runs: Sequence[RunResult]) -> dict[str, list[RunResult]]:
    """Runs grouped by condition (baseline, top-down, full first, others after), each sorted by seed."""
    names = [n for n in CONDITION_ORDER if any(r.condition == n for r in runs)]
    names += sorted({r.condition for r in runs} - set(names))
    return {name: sorted((r for r in runs if r.condition == name), key=lambda r: r.seed) for name in names}


def smoothed_curve(runs: Sequence[RunResult], trials: int, window: int) -> TrialCurve:
    """Mean and standard error over seeds of each seed's smoothed iterations-per-trial series."""
    matrix = trial_matrix([run.trial_iterations for run in runs], trials)
    return curve_over_seeds(moving_average(matrix, window))


def summarise_condition(name: str, runs: Sequence[RunResult], trials: int,
                        config: AnalysisConfig) -> ConditionSummary:
    """The final level, stable trial, representative seed and node counts of one condition."""
    matrix = trial_matrix([run.trial_iterations for run in runs], trials)
    finals = window_means(matrix, config.final_first_trial, min(config.final_last_trial, trials))
    final_values = [float(v) for v in finals if np.isfinite(v)]
    level = spread(final_values) if final_values else spread([float("nan")])
    smoothed = curve_over_seeds(moving_average(matrix, config.stable_window_trials)).mean
    counts: dict[str, list[float]] = {}
    for run in runs:
        if run.nodes:
            for key, value in node_counts(run).items():
                counts.setdefault(key, []).append(float(value))
    return ConditionSummary(
        condition=name,
        seeds=tuple(run.seed for run in runs),
        trials_per_seed=tuple(len(run.trial_iterations) for run in runs),
        final_level=level,
        stable_trial=stable_trial(smoothed, level.mean, config.stable_tolerance),
        representative_seed=runs[median_seed_index([float(v) for v in finals])].seed,
        node_counts={key: spread(values) for key, values in counts.items()},
        paper_level=PAPER_LEVELS.get(name),
    )


def _drive_of(info: GoalInfo) -> str:
    if info.node.drive:
        return info.node.drive
    return next((source for source in info.node.inbound if str(source).endswith("drive")), "")


def _fixes(info: GoalInfo, name: str, value: float) -> bool:
    if info.description is None:
        return False
    fixed = info.description.fixed_values()
    return name in fixed and abs(fixed[name] - value) < 1e-9


def find_mission_goal(goals: Sequence[GoalInfo], key: str) -> GoalInfo | None:
    """The first goal learned from a drive whose name contains ``key`` (``classify``, ``place``)."""
    return next((g for g in goals if key in _drive_of(g) and g.node.node_class == "learned_goal"), None)


def is_scale_goal(info: GoalInfo) -> bool:
    """A goal whose class fixes ``scale_active = 1`` (weighing scale activated, possibly with a verdict)."""
    return _fixes(info, "scale_active", 1.0)


def is_grasp_goal(info: GoalInfo) -> bool:
    """A goal labelled as a fruit grasped (left, right, any gripper or on the scale's side)."""
    return "grasped" in info.label


def bottom_up_links_from(goals: Sequence[GoalInfo], upstream: GoalInfo | None,
                         accept: Callable[[GoalInfo], bool]) -> list[GoalInfo]:
    """Goals that read a bottom-up link from ``upstream`` and satisfy ``accept``."""
    if upstream is None:
        return []
    return [g for g in goals if g.node.inbound.get(upstream.node.name) == BOTTOM_UP and accept(g)]


def link_checks(goals_by_seed: Mapping[int, Sequence[GoalInfo]], representative_seed: int | None) -> list[Check]:
    """The graph checks of the issue on the full condition: bottom-up links classification → scale goal and
    placing → grasp goal, passed when present in the representative run (seed counts in the detail)."""
    specs = (
        ("bottom-up link: classification goal -> scale-activation goal", "classify", is_scale_goal),
        ("bottom-up link: placing goal -> grasp goal", "place", is_grasp_goal),
    )
    checks: list[Check] = []
    for name, key, accept in specs:
        present: dict[int, list[str]] = {}
        for seed, goals in goals_by_seed.items():
            found = bottom_up_links_from(goals, find_mission_goal(goals, key), accept)
            present[seed] = [f"{g.gid} ({g.label})" for g in found]
        if representative_seed is None or representative_seed not in present:
            checks.append(Check(name, None, "no full-condition memory"))
            continue
        seeds_with = sum(1 for targets in present.values() if targets)
        detail = (f"seed {representative_seed}: {', '.join(present[representative_seed]) or 'none'}; "
                  f"present in {seeds_with}/{len(present)} seeds")
        checks.append(Check(name, bool(present[representative_seed]), detail))
    return checks


def load_sources(runs: Sequence[RunResult], loader: ClassLoader) -> dict[int, ClassSource | None]:
    """Each run's perceptual classes keyed by seed (None when the run saved none)."""
    return {run.seed: loader(run.memory_dir) if run.memory_dir.is_dir() else None for run in runs}


def _pick_pnode(run: RunResult, policy: str, prefer_goal: str) -> str:
    candidates = [n for n in run.nodes_of_type("pnode") if n.policy == policy and n.class_id >= 0]
    if not candidates:
        return ""
    preferred = [n for n in candidates if n.goal == prefer_goal]
    return max(preferred or candidates, key=lambda n: n.points).name


def _positive_points(source: ClassSource, class_id: int) -> np.ndarray:
    return np.asarray(source.positive_points(class_id), dtype=np.float64).reshape(-1, PERCEPT_SIZE)


def activation_figure(run: RunResult, goals: Sequence[GoalInfo], source: ClassSource, config: AnalysisConfig,
                      path: Path) -> str:
    """Draws Fig. 7 for ``run`` and returns a paragraph saying which nodes and which grid were used.

    The goal is the scale-activation goal fed by the classification goal through a bottom-up link if there is
    one, else the first goal whose class fixes scale_active = 1 without fixing the verdict; the P-nodes are
    those of accept_fruit and discard_fruit serving the classification goal (else the ones with most points).
    The distance/angle grid spans the range of scale distance and angle over the stored positive points of the
    goal and the P-nodes (where the scale has been perceived); the state axis runs over [0, 1] with the verdict
    levels of the world config added and drawn as planes. The other percept fields sit at the median of the
    goal's positive points, with the fruit on the scale.
    """
    classify = find_mission_goal(goals, "classify")
    linked = bottom_up_links_from(goals, classify, is_scale_goal)
    plain = [g for g in goals if is_scale_goal(g) and g.description is not None
             and SCALE_STATE not in g.description.fixed_values()]
    candidates = linked or plain or [g for g in goals if is_scale_goal(g)]
    if not candidates:
        return "No goal fixing scale_active = 1 was found, so Fig. 7 was not drawn."
    goal = candidates[0]
    landmarks = PerceptLandmarks.from_world(world_config(run.config))
    rng = np.random.default_rng(run.seed)
    pnodes: list[tuple[str, str, str]] = []
    for policy in ("discard_fruit", "accept_fruit"):
        name = _pick_pnode(run, policy, classify.node.name if classify else "")
        if name:
            label = describe_class(source, run.nodes[name].class_id, landmarks, rng).label or policy
            pnodes.append((policy, name, label))
    goal_points = _positive_points(source, goal.node.class_id)
    stored = [goal_points] + [_positive_points(source, run.nodes[name].class_id) for _, name, _ in pnodes]
    if not any(len(points) for points in stored):
        return f"Goal {goal.gid} and its P-nodes store no positive points, so Fig. 7 was not drawn."
    distance_span = span_of(stored, "scale_distance")
    angle_span = span_of(stored, "scale_angle")
    base = np.median(goal_points, axis=0) if len(goal_points) else np.median(np.concatenate(stored), axis=0)
    base[PERCEPT_FIELDS.index("scale_active")] = 1.0
    levels = (StateLevel("good", landmarks.scale_state_valid), StateLevel("bad", landmarks.scale_state_invalid))
    states = np.union1d(np.linspace(0.0, 1.0, config.grid_points), [level.value for level in levels])
    percepts, coords = activation_grid(base, np.linspace(*distance_span, config.grid_points),
                                       np.linspace(*angle_span, config.grid_points), states,
                                       fruit_follows_scale=True)
    series = [AreaSeries(f"goal {goal.gid}: {goal.label}", source.prob_batch(goal.node.class_id, percepts))]
    used = [f"goal {goal.gid} `{goal.node.name}` ({goal.label})"]
    for policy, name, label in pnodes:
        series.append(AreaSeries(f"P-node of {policy}: {label}",
                                 source.prob_batch(run.nodes[name].class_id, percepts)))
        used.append(f"P-node `{name}` ({policy}, {label})")
    plot_activation_areas(coords, series, config.activation_threshold, levels,
                          f"Activation areas (> {config.activation_threshold:g}), {run.condition} seed {run.seed}",
                          path)
    shares = [(item.label, level_shares(coords, item.activations, levels, config.activation_threshold))
              for item in series]
    share_text = "; ".join(
        f"{label}: " + ", ".join(f"{key} {100.0 * value:.0f} %" for key, value in per.items() if np.isfinite(value))
        for label, per in shares)
    fixed = ", ".join(f"{f} = {base[PERCEPT_FIELDS.index(f)]:.2f}" for f in PERCEPT_FIELDS
                      if f not in ("scale_distance", "scale_angle", "scale_state", "fruit_distance", "fruit_angle"))
    return (f"![Fig. 7]({path.name})\n\nFig. 7 ({run.condition}, seed {run.seed}): {'; '.join(used)}. Grid: "
            f"{config.grid_points} × {config.grid_points} points over scale distance "
            f"[{distance_span[0]:.3f}, {distance_span[1]:.3f}] × scale angle [{angle_span[0]:.3f}, "
            f"{angle_span[1]:.3f}] (normalised; the range of the stored positive points of the goal and the "
            f"P-nodes, i.e. where the scale was perceived), times {len(states)} scale states: {config.grid_points} "
            f"in [0, 1] plus the verdict levels good = {landmarks.scale_state_valid:g} and bad = "
            f"{landmarks.scale_state_invalid:g} (the grey planes). Fruit distance and angle equal the scale's "
            f"(fruit on the scale); other fields at the median of the goal's positive points: {fixed}. Points "
            f"shown where the activation exceeds {config.activation_threshold:g}: solid on the verdict planes (the "
            f"states the robot perceives with the scale on), faint between them (network extrapolation). Share of "
            f"active grid points per plane and between them: {share_text}.")


def fit_final_window(config: AnalysisConfig, trials: int) -> AnalysisConfig:
    """``config`` with its final window moved to end at trial ``trials`` when the runs are shorter than it
    (same width, clipped at trial 1); unchanged otherwise."""
    if trials >= config.final_last_trial:
        return config
    width = config.final_last_trial - config.final_first_trial + 1
    return dataclasses.replace(config, final_first_trial=max(1, trials - width + 1), final_last_trial=trials)


def decline_section(grouped: Mapping[str, Sequence[RunResult]]) -> str:
    """The report's section on the top-down decline (:mod:`twin.experiment.decline`), from the run folders."""
    top_down = [decline_findings(run) for run in grouped["top-down"]]
    full = [decline_findings(run) for run in grouped.get("full", ())]
    return ("Read from the run folders (`iterations.csv`: the goals active before each action are the ones "
            "rewarded; `events.jsonl`: when each goal was created and learned; `memory.json`: final P-node "
            "success rates). \"Active before/after\": share of iterations with the scale-activation goal "
            "(`effect_scale_active`, the paper's G11) active, from trial 151 to the block before it is learned and "
            "from the block after.\n\n" + decline_markdown(top_down, full))


def analyse(runs: Sequence[RunResult], out_dir: Path, trials: int, config: AnalysisConfig | None = None,
            loader: ClassLoader = open_class_store,
            description: DescriptionConfig | None = None) -> AnalysisOutputs:
    """Writes Fig. 4, the goal graphs and tables, Fig. 7, ``summary.json`` and ``report.md`` into ``out_dir``.

    Args:
        runs: the runs to analyse (any conditions and seeds; at least one).
        out_dir: output folder.
        trials: trials shown and analysed per run.
        config: analysis choices and check thresholds (defaults: :class:`AnalysisConfig`).
        loader: opens a run's perceptual classes from its memory folder.
        description: how fixed fields are read from a class (defaults: :class:`DescriptionConfig`).
    """
    config = fit_final_window(config if config is not None else AnalysisConfig(), trials)
    description = description if description is not None else DescriptionConfig()
    if not runs:
        raise ValueError("analyse: no runs to analyse")
    out_dir.mkdir(parents=True, exist_ok=True)
    grouped = group_by_condition(runs)
    files: dict[str, Path] = {}
    curves = {name: smoothed_curve(group, trials, config.smoothing_window_trials) for name, group in grouped.items()}
    first = runs[0].config
    boundaries = stage_boundary_trials(stage_ends(first), iterations_per_trial(first))
    fig4 = plot_iterations_per_trial(curves, boundaries, config.smoothing_window_trials, out_dir / FIG4_FILE,
                                     seeds={name: len(group) for name, group in grouped.items()},
                                     paper_levels={k: v for k, v in PAPER_LEVELS.items() if k in grouped})
    files["fig4"] = fig4
    summaries = {name: summarise_condition(name, group, trials, config) for name, group in grouped.items()}
    sections: list[tuple[str, str]] = []
    full_goals: dict[int, list[GoalInfo]] = {}
    for name in (n for n in SUBGOAL_CONDITIONS if n in grouped):
        representative = summaries[name].representative_seed
        seeds = [r for r in grouped[name] if r.nodes] if name == "full" else \
            [r for r in grouped[name] if r.seed == representative and r.nodes]
        sources = load_sources(seeds, loader)
        for run in seeds:
            landmarks = PerceptLandmarks.from_world(world_config(run.config))
            goals = describe_goals(run, sources[run.seed], landmarks, description)
            if name == "full":
                full_goals[run.seed] = goals
            if run.seed != representative:
                continue
            title = f"Goals of the {name} condition (seed {run.seed}, the median-performing seed)"
            files[f"goals_{name}"] = write_goal_table(goals, title, out_dir / f"goals_{name}.md")
            nodes, edges = goal_graph(run, goals)
            files[f"goal_graph_{name}"] = plot_goal_graph(nodes, edges, f"Goal graph, {name} condition, seed "
                                                          f"{run.seed} (median-performing seed)",
                                                          out_dir / f"goal_graph_{name}.png")
            body = (f"![goal graph](goal_graph_{name}.png)\n\nGoal graph of seed {run.seed}, the median-performing "
                    f"seed of {name} (mission boxes on top; effect goals light blue, top-down sub-goals red, "
                    "goals learned from a drive green; blue arrows = bottom-up links; shaded bands = depth "
                    "(links from a mission), split into sub-rows so links between goals of one depth point "
                    "down; goals no mission reaches in the bottom band; intrinsic goals are only in the "
                    "table).\n\n"
                    + goal_table_markdown(goals, title))
            sections.append((f"Goal graph and goals: {name}", body))
            source = sources[run.seed]
            if name == "full" and source is not None:
                files["fig7"] = out_dir / FIG7_FILE
                sections.append(("Activation areas (Fig. 7)",
                                 activation_figure(run, goals, source, config, out_dir / FIG7_FILE)))
    if "top-down" in grouped:
        sections.append(("Why top-down only gets worse after trial ~350", decline_section(grouped)))
    checks = level_checks(summaries, config)
    checks += link_checks(full_goals, summaries["full"].representative_seed if "full" in summaries else None)
    extra = {"trials_analysed": trials, "stage_boundary_trials": list(boundaries),
             "engines": started_counts([run.run_dir for run in runs], "engine"),
             "cpus": started_counts([run.run_dir for run in runs], "cpu"),
             "run_files_sha256": hashes_of_runs([run.run_dir for run in runs])}
    files["summary"] = write_summary_json(out_dir / SUMMARY_FILE, summary_dict(summaries, checks, config, extra))
    files["report"] = out_dir / REPORT_FILE
    files["report"].write_text(render_report(summaries, checks, config, sections))
    return AnalysisOutputs(fig4=fig4, files=files, summaries=summaries, checks=checks)
