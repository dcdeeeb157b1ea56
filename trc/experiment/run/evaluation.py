"""Greedy runs of a trained learner and runs of the bias alone, from home and every start, with
the settings of the run that trained it; a run's figures for reports."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hal import Pose, Robot, World
from trc.experiment.run.config import TrainConfig, evaluation_seed
from trc.method.agent import Agent
from trc.method.bias import DEFAULT_BIAS, BiasConfig
from trc.method.controller import BiasController, Trial
from trc.method.learner.learner import Learner
from trc.method.trainer import Outcome


def greedy_trial(agent: Agent, learner: Learner, start: Pose, seed: int | None = None) -> Trial:
    """A deterministic run (sigma = 0, no learning) of ``learner`` from ``start`` (``seed``: the
    robot's noise). The learner's map, where its bias keeps one, is as it was before the run:
    each greedy run starts from the map the training left."""
    saved = None if learner.bias_map is None else learner.bias_map.copy()
    learner.greedy = True
    try:
        return agent.run_trial(learner, start, seed=seed)
    finally:
        learner.greedy = False
        if saved is not None:
            learner.bias_map = saved


def bias_trial(
    agent: Agent,
    start: Pose,
    cfg: BiasConfig = DEFAULT_BIAS,
    seed: int | None = None,
    bias_map: npt.NDArray[np.float64] | None = None,
) -> Trial:
    """A run of the bias component alone from ``start`` (``seed``: the robot's noise); a bias on
    the map starts from ``bias_map`` (a learner's, ``Learner.bias_map``) where given, else from an
    empty map."""
    bias = agent.make_bias(cfg)
    grid = getattr(bias, "grid", None)  # a bias on the robot's own map (trc.method.map.bias.MapBias)
    if bias_map is not None and grid is not None:
        grid.load(bias_map)
    return agent.run_trial(BiasController(cfg, bias), start, seed=seed)


def starts_of(world: World) -> list[tuple[str, Pose]]:
    return [("home", world.home), *((f"start{i}", s) for i, s in enumerate(world.starts))]


def record(name: str, start: Pose, trial: Trial, world: World) -> dict[str, Any]:
    """A run's figures for reports, with the shortest path from its start and its efficiency."""
    from trc.worlds.planning import path_efficiency, shortest_path  # shapely, networkx: once trained

    shortest = shortest_path(world, start).length_m
    efficiency = path_efficiency(shortest, trial.path_length_m, reached=trial.outcome is Outcome.GOAL)
    return {
        "start": name,
        "outcome": trial.outcome.value,
        "steps": trial.steps,
        "path_length_m": None if trial.path_length_m is None else round(trial.path_length_m, 4),
        "total_reinforcement": round(trial.total_reinforcement, 4),
        "shortest_path_m": round(shortest, 4) if math.isfinite(shortest) else None,
        "path_efficiency": None if efficiency is None else round(efficiency, 4),
    }


@dataclass(frozen=True)
class Evaluation:
    """A greedy run of the learner and a run of the bias alone from one start."""

    start: str  # "home", "start0", ...
    pose: Pose
    greedy: Trial
    bias: Trial


def evaluate(
    world: World,
    learner: Learner,
    robot_factory: Callable[[World], Robot],
    run: TrainConfig,
    *,
    home_only: bool = False,
) -> list[Evaluation]:
    """Greedy runs of ``learner`` and runs of the bias alone, from home (and every start), with
    the settings of the run that trained it (``run``: its trainer, for the rewards and the trial
    ends, and its bias; ``RunInfo.train_config`` gives them for a run on disk).

    Both runs from one start meet the same sensor errors, seeded from (the run's noise seed,
    start); ``robot_factory`` makes the robot (the run's physics and noise are the caller's to
    give it, ``trc.experiment.run.robots.sim_factory``).
    """
    noise_seed, trainer, bias = run.sensor_seed, run.trainer, run.bias
    starts = starts_of(world)[:1] if home_only else starts_of(world)
    with robot_factory(world) as robot:
        agent = Agent(robot, world, trainer=trainer)
        runs = []
        for k, (name, pose) in enumerate(starts):
            seed = evaluation_seed(noise_seed, k)
            greedy = greedy_trial(agent, learner, pose, seed)
            alone = bias_trial(agent, pose, bias, seed=seed, bias_map=learner.bias_map)
            runs.append(Evaluation(name, pose, greedy, alone))
        return runs
