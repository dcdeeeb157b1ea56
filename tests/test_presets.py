"""The learner's presets: the paper's method stays what its table was measured with, and the
options that are off by default change nothing while off."""

from __future__ import annotations

from pathlib import Path

import pytest

from hal import WORLDS_DIR, load_world
from trc.cli.backends import sim_factory
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.files import CSV
from trc.experiment.run.training import train
from trc.method.learner.config import LearnerConfig
from trc.method.learner.presets import PRESETS

DATA = Path(__file__).parent / "data"
WORLD = load_world(WORLDS_DIR / "paper.toml")


def test_the_paper_preset_drives_the_trials_of_its_table(tmp_path: Path) -> None:
    """``paper_preset_seed0.csv`` is seed 0's ``trials.csv`` in the run behind
    ``docs/reproduce/paper_preset/paper.md`` (``trc reproduce --seeds 10 --learner paper``):
    the preset, trained again, gives those 50 trials byte for byte, and so seed 0's row of the
    table (first success, neurons, success and R over trials 31-50)."""
    golden = (DATA / "paper_preset_seed0.csv").read_text().splitlines()
    trials = len(golden) - 1
    cfg = TrainConfig(trials=trials, seed=0, learner=LearnerConfig(**PRESETS["paper"]))
    train(WORLD, tmp_path / "run", cfg, sim_factory())
    assert (tmp_path / "run" / CSV).read_text().splitlines() == golden


@pytest.mark.parametrize(
    "neutral",
    [
        {"failure_utility": 0.0},
        {"consolidate": 0.0},
        {"sigma_inherit": 0.0},
        {"count_gain": 0.0, "count_cell_m": 0.5},
        {"hold_max_periods": 7},  # read only by exploration "held"
    ],
)
def test_an_option_at_its_neutral_value_changes_nothing(tmp_path: Path, neutral: dict[str, float]) -> None:
    cfg = TrainConfig(trials=3, seed=2, learner=LearnerConfig(**PRESETS["paper"]))
    other = TrainConfig(trials=3, seed=2, learner=LearnerConfig(**{**PRESETS["paper"], **neutral}))
    train(WORLD, tmp_path / "a", cfg, sim_factory())
    train(WORLD, tmp_path / "b", other, sim_factory())
    assert (tmp_path / "a" / CSV).read_bytes() == (tmp_path / "b" / CSV).read_bytes()
