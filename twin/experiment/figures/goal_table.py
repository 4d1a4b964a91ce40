"""Tables II/III: one row per goal with its id, name, origin, fixed percept fields and label (markdown)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from twin.experiment.memory_analysis import GoalInfo


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def goal_table_markdown(goals: Sequence[GoalInfo], title: str) -> str:
    """A markdown table of ``goals``: id, name, origin, confidence, points, fixed fields, label.

    "fixed fields" is read from the goal's perceptual class (its stored positive points, or percepts the class
    accepts when it stores none — marked "sampled"); the label is chosen by rules from those fields.
    """
    lines = [
        f"### {title}",
        "",
        "| goal | name | origin | confidence | points | fixed percept fields (from its perceptual class) | label |",
        "|---|---|---|---|---|---|---|",
    ]
    for info in goals:
        if info.description is None:
            fields = "(no perceptual class)"
            points = "–"
        else:
            fields = info.description.fields_text()
            points = f"{info.description.point_count}{' sampled' if info.description.sampled else ''}"
        lines.append(f"| {info.gid} | {_cell(info.node.name)} | {_cell(info.origin)} | "
                     f"{info.node.confidence:.2f} | {points} | {_cell(fields)} | {_cell(info.label or '–')} |")
    return "\n".join(lines) + "\n"


def write_goal_table(goals: Sequence[GoalInfo], title: str, path: Path) -> Path:
    """Writes :func:`goal_table_markdown` to ``path`` and returns ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(goal_table_markdown(goals, title))
    return path
