"""Study files: validation before anything runs, variant names and plan order, refusal of foreign run folders."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from twin.experiment.study import Study, StudyError, check_run_folders, load_study, parse_study, plan_study


def parse(text: str, tmp_path: Path) -> Study:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return load_study(path)


@pytest.mark.parametrize(("body", "message"), [
    ('[[variants]]\nbase = "full"\nset = { "learning.atenuation" = 0.5 }', "unknown field 'atenuation' of learning"),
    ('[[variants]]\nbase = "full"\nset = { "learning.attenuation" = 1.5 }', "learning.attenuation=1.5"),
    ('[[variants]]\nbase = "full"\nset = { "learning" = 1 }', "is a table"),
    ('[[variants]]\nbase = "nope"\nset = { "learning.attenuation" = 0.5 }', "base 'nope' is not one of bases"),
    ('[[variants]]\nbase = "full"\nset = { "learning.policy_choice" = "best" }', "expected one of softmax, argmax"),
    ('[[variants]]\nbase = "full"\nset = { "perceptual_class.containment_threshold" = 0 }', "must be > 0"),
    ('[[grid]]\nbases = ["full"]\nvalues = { "learning.attenuation" = [] }', "non-empty list"),
    ('colour = 1', "unknown keys ['colour']"),
])
def test_bad_studies_fail_in_one_line(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(StudyError) as error:
        parse(f'bases = ["full"]\nseeds = 2\ntrials = 30\nfinal_trials = [21, 30]\n{body}\n', tmp_path)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_shipped_ablations_plan_seed_by_seed(tmp_path: Path) -> None:
    study = load_study("ablations")
    names = [v.name for v in study.variants]
    assert names[:3] == ["baseline", "top-down", "full"] and len(names) == 15
    full = study.variant("full+no-depth-limit")
    assert full.condition.internal_effectance.max_depth is None and full.condition.name == "full+no-depth-limit"
    assert study.variant("top-down+depth-limit").condition.internal_effectance.max_depth == 1
    assert study.variant("full+containment_threshold=0.85").perceptual_class.containment_threshold == 0.85
    runs = plan_study(study, tmp_path)
    assert len(runs) == 150 and [r.seed for r in runs[:15]] == [0] * 15 and runs[15].seed == 1
    assert runs[0].run_dir == tmp_path / "runs" / "baseline_seed0"


def test_a_folder_made_with_another_config_is_refused(tmp_path: Path) -> None:
    text = 'bases = ["full"]\nseeds = 1\ntrials = 30\nfinal_trials = [21, 30]\n'
    study = parse_study(tomllib.loads(text), tmp_path / "s.toml")
    run = plan_study(study, tmp_path)[0]
    run.run_dir.mkdir(parents=True)
    other = load_study("ablations").variant("full+attenuation=0.5").condition.to_dict()
    (run.run_dir / "config.json").write_text(json.dumps(
        {"architecture": other, "perceptual_class": {}, "seed": 0, "world": "discrete", "trials": 30}))
    with pytest.raises(StudyError, match="made with another config"):
        check_run_folders([run])
