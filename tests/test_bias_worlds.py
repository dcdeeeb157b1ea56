"""The bias component alone in the shipped worlds (the paper's Figure 3 and its remark)."""

from __future__ import annotations

import math

from hal import WORLDS_DIR, load_world
from trc.cli.bias import bias_runs
from trc.trainer import Outcome


def home_run(name: str):
    world = load_world(WORLDS_DIR / f"{name}.toml")
    _, runs = bias_runs(world)
    ((_, trial),) = runs
    straight = math.dist((world.home.x, world.home.y), world.goal) - world.goal_radius
    return trial, straight


def test_paper_world_reached_on_a_visibly_non_optimal_path() -> None:
    trial, straight = home_run("paper")
    assert trial.outcome is Outcome.GOAL
    assert trial.path_length_m > 1.2 * straight


def test_open_world_reached_directly() -> None:
    trial, straight = home_run("open")
    assert trial.outcome is Outcome.GOAL
    assert trial.path_length_m < 1.05 * straight


def test_bias_trap_is_not_reached() -> None:
    trial, _ = home_run("bias_trap")
    assert trial.outcome is not Outcome.GOAL
