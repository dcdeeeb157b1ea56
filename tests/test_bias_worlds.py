"""The bias component alone in the shipped worlds (the paper's Figure 3 and its remark), and past
obstacles on the straight line to the goal."""

from __future__ import annotations

import math

import pytest

from hal import WORLDS_DIR, Obstacle, Pose, World, load_world
from trc.cli.backends import sim_factory
from trc.cli.bias import bias_runs
from trc.experiment.run.evaluation import bias_trial
from trc.experiment.routes import Pursuit, parse_route
from trc.method.agent import Agent
from trc.method.bias import BiasConfig
from trc.method.trainer import Outcome


def home_run(name: str):
    world = load_world(WORLDS_DIR / f"{name}.toml")
    _, runs, _ = bias_runs(world)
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
    _, runs, _ = bias_runs(world)
    ((_, bias),) = runs
    with sim_factory()(world) as robot:
        route = Agent(robot, world).run_trial(Pursuit(parse_route("3.8,2.4 5.9,2.4"), world))
    assert bias.outcome is Outcome.GOAL and route.outcome is Outcome.GOAL
    # the world's description: the bias 9.6 m and R = -17.6, the route 1.2 m shorter and R = -13.1
    assert route.path_length_m < bias.path_length_m - 1.0
    assert route.total_reinforcement > bias.total_reinforcement + 4.0


def test_a_route_is_parsed_or_refused_in_one_line() -> None:
    assert parse_route("1,2 3.5,4") == [(1.0, 2.0), (3.5, 4.0)]
    with pytest.raises(ValueError, match="route '1,2 3': expected waypoints as 'x,y x,y ...'"):
        parse_route("1,2 3")


def on_the_line(shape: str, size: float, x: float) -> World:
    """Home (1, 4) facing the goal (9, 4); one post of radius ``size`` or one wall 0.2 m thick and
    ``size`` long across the line, centred on it at ``x`` [m]."""
    if shape == "cylinder":
        obstacle = Obstacle("cylinder", (x, 4.0), radius=size)
    else:
        obstacle = Obstacle("box", (x, 4.0), size=(0.2, size))
    return World("line", "", (10.0, 8.0), Pose(1.0, 4.0, 0.0), (9.0, 4.0), 0.4, (obstacle,), ())


def bias_home_run(world: World, cfg: BiasConfig | None = None):
    with sim_factory()(world) as robot:
        return bias_trial(Agent(robot, world), world.home, cfg or BiasConfig())


@pytest.mark.parametrize(
    ("shape", "size", "x"),
    [
        ("cylinder", 0.15, 4.5),
        ("cylinder", 0.5, 3.0),
        ("cylinder", 0.8, 6.0),
        ("box", 1.0, 3.0),
        ("box", 2.0, 4.5),
        # 3 m wide, 3 m before the goal: passed at 120 and at 240 Hz, and with sensor noise on
        # 5 seeds at each; at 6.0 (2.6 m before the goal) the bias is at the edge of a virtual
        # collision, reached at 240 Hz without noise but not with noise on 2 of 6 seeds
        ("box", 3.0, 5.5),
    ],
)
def test_the_bias_passes_an_obstacle_centred_on_the_straight_line(shape: str, size: float, x: float) -> None:
    trial = bias_home_run(on_the_line(shape, size, x))
    assert trial.outcome is Outcome.GOAL
    assert trial.contacts == 0  # without a collision: no contact, not even one no bumper saw


def test_the_plain_centroid_drives_into_a_post_on_the_straight_line() -> None:
    trial = bias_home_run(on_the_line("cylinder", 0.3, 4.5), BiasConfig(tie_break="centroid"))
    assert trial.outcome is Outcome.COLLISION
