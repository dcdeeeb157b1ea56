"""The bias component alone in the shipped worlds (the paper's Figure 3 and its remark)."""

from __future__ import annotations

import math

import pytest

from hal import WORLDS_DIR, load_world
from trc.cli.backends import sim_factory
from trc.cli.bias import bias_runs
from trc.experiment.routes import Pursuit, parse_route
from trc.method.agent import Agent
from trc.method.trainer import Outcome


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


def test_shortcut_world_has_a_shorter_route_that_the_reward_prefers() -> None:
    world = load_world(WORLDS_DIR / "shortcut.toml")
    _, runs = bias_runs(world)
    ((_, bias),) = runs
    with sim_factory()(world) as robot:
        route = Agent(robot, world).run_trial(Pursuit(parse_route("3.8,2.4 5.9,2.4"), world))
    assert bias.outcome is Outcome.GOAL and route.outcome is Outcome.GOAL
    assert route.path_length_m < bias.path_length_m - 0.9
    assert route.total_reinforcement > bias.total_reinforcement + 5.0


def test_a_route_is_parsed_or_refused_in_one_line() -> None:
    assert parse_route("1,2 3.5,4") == [(1.0, 2.0), (3.5, 4.0)]
    with pytest.raises(ValueError, match="route '1,2 3': expected waypoints as 'x,y x,y ...'"):
        parse_route("1,2 3")
