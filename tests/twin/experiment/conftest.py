"""Real short runs shared by the tests of this folder: one reproduction of the three conditions, made once."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from twin.experiment.report import AnalysisConfig
from twin.experiment.reproduce import ReproduceConfig, ReproduceOutcome, reproduce

#: Trials of the short runs: seed 0 of the full condition makes its first bottom-up link near trial 45 and its
#: first top-down sub-goal near trial 22 (both well inside), top-down only its first sub-goal near trial 22.
SHORT_TRIALS = 60


@dataclass(frozen=True)
class ShortReproduction:
    """The output folder of the shared reproduction and what it returned."""

    out_dir: Path
    outcome: ReproduceOutcome

    def run_dir(self, condition: str) -> Path:
        return self.out_dir / "runs" / f"{condition}_seed0"


@pytest.fixture(scope="session")
def short_reproduction(tmp_path_factory: pytest.TempPathFactory) -> ShortReproduction:
    """``reproduce`` of baseline, top-down and full, seed 0, 60 trials each, in two real worker processes."""
    out = tmp_path_factory.mktemp("short_reproduction")
    config = ReproduceConfig(out_dir=out, seeds=1, jobs=2, trials=SHORT_TRIALS,
                             analysis=AnalysisConfig(final_first_trial=41, final_last_trial=SHORT_TRIALS))
    return ShortReproduction(out, reproduce(config))
