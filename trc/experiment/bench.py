"""Benchmarks behind ``trc bench``: each returns a dict of figures measured in one run.

Ratios are measured within one run, alternating the two sides in rounds and keeping each
side's best round, since the machines are shared and noisy.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from hal import Command, Reading, SimConfig, World
from trc.method.bias import BiasConfig


def _rounds(rounds: int, *runs: Callable[[], float]) -> list[list[float]]:
    """Alternate the runs ``rounds`` times: each round's time of each run [s]."""
    return [[run() for run in runs] for _ in range(rounds)]


def _best_of(rounds: int, *runs: Callable[[], float]) -> list[float]:
    """Alternate the runs ``rounds`` times; each run's shortest time [s]."""
    return [min(col) for col in zip(*_rounds(rounds, *runs), strict=True)]


def _ratio(times: list[list[float]], first: int, other: int) -> float:
    """The median over the rounds of run ``first``'s time over run ``other``'s in the same round:
    a machine that speeds up or slows down over the rounds moves both alike."""
    return float(np.median([t[first] / t[other] for t in times]))


def bench_sim(
    world: World, periods: int = 100, rounds: int = 3, sim: SimConfig | None = None
) -> dict[str, Any]:
    """Control periods per second of the sim backend against a bare PyBullet loop.

    The bare loop does what a period must do at the least, nothing else (no contacts, joint
    states, quantization or reading): in the dynamic mode the same physics steps and the same
    ray batch, in the kinematic mode the base put at a pose and the same ray batch. Both drive
    the same command from home.
    """
    from hal.sim import SimRobot

    command = Command(0.3, math.pi / 18)
    with SimRobot(world, config=sim) as robot:
        client, body = robot.client, robot.body_id

        def backend() -> float:
            robot.reset(world.home)
            robot.write(command)
            t0 = time.perf_counter()
            for _ in range(periods):
                robot.read()
            return time.perf_counter() - t0

        def bare() -> float:
            robot.reset(world.home)
            robot.write(command)
            ray_from, ray_to, n = robot.ray_from, robot.ray_to, robot.substeps
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
            t0 = time.perf_counter()
            for _ in range(periods):
                if n:
                    for _ in range(n):
                        p.stepSimulation(physicsClientId=client)
                else:
                    p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=client)
                p.rayTestBatch(
                    ray_from, ray_to, parentObjectUniqueId=body, parentLinkIndex=-1, physicsClientId=client
                )
            return time.perf_counter() - t0

        t_backend, t_bare = _best_of(rounds, backend, bare)
        return {
            "world": world.name,
            "periods": periods,
            "physics": robot.config.describe(),
            "physics_hz": None if robot.config.kinematic else robot.config.physics_hz,
            "physics_steps_per_period": robot.substeps,
            "rays_per_period": len(robot.ray_from),
            "backend_periods_per_s": periods / t_backend,
            "bare_periods_per_s": periods / t_bare,
            "ratio": t_bare / t_backend,
        }


def _per_call_us(fn: Callable[[], object], calls: int, rounds: int) -> float:
    best = math.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, time.perf_counter() - t0)
    return best / calls * 1e6


def bench_bias(calls: int = 20000, rounds: int = 5) -> dict[str, Any]:
    """Cost of one bias decision (one situation), and per situation in a batch of 1000."""
    import numpy as np

    from trc.method.bias import bias_turn_rate

    rng = np.random.default_rng(0)
    depths = rng.uniform(0.0, 2.0, size=(1000, 5))
    theta = rng.uniform(-math.pi, math.pi, size=1000)
    one, th = depths[0], float(theta[0])
    single = _per_call_us(lambda: bias_turn_rate(one, th), calls, rounds)
    batch = _per_call_us(lambda: bias_turn_rate(depths, theta), max(1, calls // 100), rounds) / 1000
    return {"decision_us": single, "batched_per_situation_us": batch, "target_us": 20.0}


def bench_estimator(calls: int = 5000, rounds: int = 5) -> dict[str, Any]:
    """Cost of one EKF update (predict from encoders, correct with the gyro)."""
    import numpy as np

    from hal import Pose, RobotSpec
    from trc.method.estimator import PoseEstimator
    from trc.method.odometry import Odometry

    spec = RobotSpec.from_urdf()
    readings = [
        Reading(
            0.5 * k,
            np.full(spec.n_sonars, 2.0),
            np.zeros(len(spec.bumpers), dtype=bool),
            np.array([650 * k, 700 * k], dtype=np.int64),
            0.1,
        )
        for k in range(calls + 1)
    ]
    est = PoseEstimator(spec)
    odo = Odometry(spec, Pose(0.0, 0.0, 0.0), readings[0])

    def timed(update: Callable[[Reading], object], reset: Callable[[], None]) -> float:
        best = math.inf
        for _ in range(rounds):
            reset()
            t0 = time.perf_counter()
            for reading in readings[1:]:
                update(reading)
            best = min(best, time.perf_counter() - t0)
        return best / calls * 1e6

    results: dict[str, Any] = {
        "ekf_update_us": timed(est.update, lambda: est.reset(Pose(0.0, 0.0, 0.0), readings[0])),
        "odometry_update_us": timed(odo.update, lambda: None),
    }
    results["target_us"] = 100.0
    return results


def bench_learner(
    sizes: tuple[int, ...] = (100, 1000, 5000), steps: int = 2000, rounds: int = 3
) -> dict[str, Any]:
    """Cost of one learner step (act, then the TD update of eqs. 8-13) by network size."""
    from types import SimpleNamespace

    import numpy as np

    from hal import Pose
    from trc.method.learner.config import LearnerConfig
    from trc.method.learner.learner import Learner
    from trc.method.learner.network import Network
    from trc.method.trainer import Outcome

    out: dict[str, Any] = {}
    for n in sizes:
        rng = np.random.default_rng(n)
        cfg = LearnerConfig()
        learner = Learner(cfg, (10.0, 8.0), bias=lambda o: 0.0, trainer_terms=lambda o: -0.1, rng=rng)
        learner.net = Network()
        # n situations as neurons' centres; the steps revisit them, so every one is known
        places = [
            SimpleNamespace(
                depths=rng.uniform(0.0, 2.0, size=5),
                pose=Pose(rng.uniform(0.0, 10.0), rng.uniform(0.0, 8.0), rng.uniform(-math.pi, math.pi)),
                theta=0.1,
                bumped=False,
            )
            for _ in range(n)
        ]
        for place in places:
            learner.net.add(learner.situation_of(place), 0.0, -0.5)  # type: ignore[arg-type]
        obs = [places[k] for k in rng.integers(0, n, size=steps + 1)]

        def one_round(learner: Learner = learner, obs: list[Any] = obs) -> float:
            learner.begin(obs[0])
            t0 = time.perf_counter()
            for o in obs[1:]:
                learner.act(o)
                learner.feedback(-0.2, o, Outcome.RUNNING)
            return time.perf_counter() - t0

        best = min(one_round() for _ in range(rounds))
        out[f"step_us_{n}_neurons"] = best / steps * 1e6
        out[f"neurons_added_{n}"] = learner.net.size - n
    out["target_us_1000"] = 15.0
    return out


def bench_run(
    world: World,
    trials: int = 50,
    seed: int = 0,
    sim: SimConfig | None = None,
    bias: BiasConfig | None = None,
) -> dict[str, Any]:
    """A whole training run (its files in a temporary directory): wall time and the physics'
    share of it; ``bias``: the bias's settings (default the paper's)."""
    import tempfile

    from hal.sim import SimRobot
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.training import train

    robots: list[SimRobot] = []

    def factory(w: World) -> SimRobot:
        robots.append(SimRobot(w, config=sim))
        return robots[-1]

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        cfg = TrainConfig(trials=trials, seed=seed, sim=sim or SimConfig(), bias=bias or BiasConfig())
        result = train(world, tmp, cfg, factory)
        wall = time.perf_counter() - t0
    physics = sum(r.physics_seconds for r in robots)
    periods = sum(r.steps for r in result.rows)
    return {
        "world": world.name,
        "physics": (sim or SimConfig()).describe(),
        "physics_hz": None if (sim or SimConfig()).kinematic else (sim or SimConfig()).physics_hz,
        "trials": trials,
        "control_periods": periods,
        "wall_s": wall,
        "physics_s": physics,
        "physics_share": physics / wall,
        # a 50-trial run on paper.toml: 1.7 s of trials in the kinematic mode (3,300 periods at
        # 2,000 a second), a minute in the dynamic one
        "target_wall_s": 1.7 if (sim or SimConfig()).kinematic else 60.0,
    }


def _rss_mb() -> float:
    """This process's resident memory now [MB] (Linux; nan elsewhere)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return math.nan


def bench_trials(
    world: World, trials: int = 1000, window: int = 50, seed: int = 0, sim: SimConfig | None = None
) -> dict[str, Any]:
    """Cost per trial as a run grows: a ``trials``-trial training run written to a run directory
    as ``trc train`` writes it; the wall time per trial over the first and the last ``window``
    trials (their ratio: 1 where what a trial costs does not grow with the trials before it),
    the resident memory after the first and the last window, the peak, and the size of the
    checkpoint and of the run directory at the end."""
    import resource
    import tempfile

    from trc.experiment.run import checkpoint
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import TrialRow
    from trc.experiment.run.robots import sim_factory
    from trc.experiment.run.training import train

    if trials < 2 * window:
        raise ValueError(f"bench trials: expected at least 2 windows ({2 * window}) of trials, got {trials}")
    config = sim or SimConfig()
    stamps: list[float] = []
    rss: dict[int, float] = {}

    def tick(row: TrialRow) -> None:
        stamps.append(time.perf_counter())
        if row.trial in (window, trials):
            rss[row.trial] = _rss_mb()

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        result = train(
            world, tmp, TrainConfig(trials=trials, seed=seed, sim=config), sim_factory(config), on_trial=tick
        )
        wall = time.perf_counter() - start
        meta = Path(tmp) / checkpoint.META
        checkpoint_bytes = meta.stat().st_size + checkpoint.npz_path(tmp).stat().st_size
        run_bytes = sum(p.stat().st_size for p in Path(tmp).rglob("*") if p.is_file())
    times = np.diff([start, *stamps])
    first, last = times[:window], times[-window:]
    steps = [r.steps for r in result.rows]
    return {
        "world": world.name,
        "physics": config.describe(),
        "physics_hz": None if config.kinematic else config.physics_hz,
        "trials": trials,
        "wall_s": wall,
        "first_window_s_per_trial": float(first.mean()),
        "last_window_s_per_trial": float(last.mean()),
        "last_over_first": float(last.mean() / first.mean()),
        "first_window_steps_per_trial": float(np.mean(steps[:window])),
        "last_window_steps_per_trial": float(np.mean(steps[-window:])),
        "first_window_ms_per_step": float(first.sum() / sum(steps[:window]) * 1e3),
        "last_window_ms_per_step": float(last.sum() / sum(steps[-window:]) * 1e3),
        "neurons": result.rows[-1].neurons,
        "rss_mb_after_first_window": rss.get(window, math.nan),
        "rss_mb_at_end": rss.get(trials, math.nan),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "checkpoint_kb": checkpoint_bytes / 1024,
        "run_directory_kb": run_bytes / 1024,
        "target_last_over_first": 1.2,
    }


def bench_env(
    world: World, episodes: int = 3, rounds: int = 3, sim: SimConfig | None = None
) -> dict[str, Any]:
    """Steps per second of ``trc/GoalReaching-v0`` (through ``gymnasium.make``) against the trial
    loop (``Agent.run_trial``) on the same world, in one run.

    Both drive the bias component's turn rates from home, so both take the same steps; each side
    has a simulator of its own, and the rounds alternate between them.
    """
    import gymnasium

    import trc.envs  # noqa: F401  (registers the environment)
    from hal.sim import SimRobot
    from trc.method.agent import Agent
    from trc.method.bias import bias_turn_rate
    from trc.method.controller import BiasController

    config = sim or SimConfig()
    env = gymnasium.make("trc/GoalReaching-v0", world=world, robot_options={"config": config})
    goal_env = env.unwrapped
    assert isinstance(goal_env, trc.envs.GoalReachingEnv)
    limit = goal_env.turn_rate_limit
    steps = {"env": 0, "loop": 0}
    with SimRobot(world, config=config) as robot:
        agent = Agent(robot, world)

        def loop() -> float:
            t0 = time.perf_counter()
            for k in range(episodes):
                steps["loop"] += agent.run_trial(BiasController(), seed=k).steps
            return time.perf_counter() - t0

        def gym_env() -> float:
            t0 = time.perf_counter()
            for k in range(episodes):
                env.reset(seed=k)
                done = False
                while not done:
                    obs = goal_env.observation
                    action = np.array([bias_turn_rate(obs.depths, obs.theta) / limit])
                    _, _, terminated, truncated, _ = env.step(action)
                    steps["env"] += 1
                    done = terminated or truncated
            return time.perf_counter() - t0

        try:
            t_loop, t_env = _best_of(rounds, loop, gym_env)
        finally:
            env.close()
    per_episode = steps["loop"] // (episodes * rounds)
    return {
        "world": world.name,
        "physics": (sim or SimConfig()).describe(),
        "episodes_per_round": episodes,
        "steps_per_episode": per_episode,
        "same_steps": steps["env"] == steps["loop"],
        "env_steps_per_s": episodes * per_episode / t_env,
        "loop_steps_per_s": episodes * per_episode / t_loop,
        "ratio": t_loop / t_env,
        "target_ratio": 0.9,
    }


def bench_rl(
    world: World, steps: int = 2048, sim: SimConfig | None = None, settings: str = "tuned"
) -> dict[str, Any]:
    """The RL baselines' training speed [environment steps / s] with the settings named: PPO with
    one environment and with two, each in a process of its own (``SubprocVecEnv``: the second uses
    both cores of a 2-core machine), SAC and TD3."""
    from trc.baselines.sb3 import steps_per_second

    one, one_share = steps_per_second(world, "ppo", steps, n_envs=1, sim=sim, settings=settings)
    two, _ = steps_per_second(world, "ppo", steps, n_envs=2, sim=sim, settings=settings)
    sac, sac_share = steps_per_second(world, "sac", steps // 4, n_envs=1, sim=sim, settings=settings)
    td3, td3_share = steps_per_second(world, "td3", steps // 4, n_envs=1, sim=sim, settings=settings)
    return {
        "world": world.name,
        "physics": (sim or SimConfig()).describe(),
        "settings": settings,
        "ppo_steps_per_s_1_env": one,
        "ppo_steps_per_s_2_envs": two,
        "speedup_2_envs": two / one,
        "sac_steps_per_s": sac,
        "td3_steps_per_s": td3,
        # the environment's share of the wall time (the simulator, the estimator, the reward)
        "ppo_env_share": one_share,
        "sac_env_share": sac_share,
        "td3_env_share": td3_share,
    }


def bench_map(
    world: World, trials: int = 50, rounds: int = 3, sim: SimConfig | None = None
) -> dict[str, Any]:
    """The bias on the robot's own map: one map update from a reading, one search of the plan
    (Dijkstra over the whole grid), the check of a plan against a changed map and one waypoint,
    each timed on the map a bias-alone trial in ``world`` left; and a ``trials``-trial training
    run with the map bias against one with the paper's bias, alternated ``rounds`` times."""
    from hal.sim import SimRobot
    from trc.method.agent import Agent
    from trc.method.controller import BiasController
    from trc.method.map.bias import MapBias
    from trc.method.map.biases import bias_config
    from trc.method.map.planner import Plan, cell_costs, outdated

    cfg = bias_config("map")
    with SimRobot(world, config=sim) as robot:
        agent = Agent(robot, world)
        bias = agent.make_bias(cfg)
        assert isinstance(bias, MapBias)
        readings: list[tuple[Any, Any]] = []
        controller = BiasController(cfg, bias)
        agent.run_trial(controller, seed=0)
        episode = agent.begin(seed=1)
        while episode.obs is not None and not episode.outcome.terminal and len(readings) < 40:
            obs = episode.obs
            assert obs.reading is not None
            readings.append((obs.pose, obs.reading))
            agent.advance(episode, controller.act(obs))
    grid, plan = bias.grid, bias.plan()
    saved = grid.logodds.copy()

    def updates() -> None:
        for pose, reading in readings:
            grid.update(pose, reading.sonar_ranges, reading.bumpers)

    update_us = _per_call_us(updates, 5, rounds) / len(readings)
    grid.load(saved)
    cost = cell_costs(grid.occupied(), cfg.map or bias.map_cfg)
    search_ms = _per_call_us(lambda: Plan(grid.geometry, bias.goal, cost, bias._graph), 5, rounds) / 1000.0
    start = (world.home.x, world.home.y)
    check_us = _per_call_us(lambda: outdated(plan, cost, start, 0.5), 50, rounds)
    waypoint_us = _per_call_us(lambda: plan.waypoint(start, bias.map_cfg.lookahead_m), 500, rounds)

    def run(name: str) -> Callable[[], float]:
        def timed() -> float:
            t0 = time.perf_counter()
            bench_run(world, trials=trials, sim=sim, bias=bias_config(name))
            return time.perf_counter() - t0

        return timed

    per_round = _rounds(rounds, run("fuzzy"), run("map"))
    fuzzy_s, map_s = (min(col) for col in zip(*per_round, strict=True))
    return {
        "world": world.name,
        "physics": (sim or SimConfig()).describe(),
        "cells": int(grid.logodds.size),
        "map_update_us": update_us,
        "plan_search_ms": search_ms,
        "plan_check_us": check_us,
        "waypoint_us": waypoint_us,
        "run_s_fuzzy": fuzzy_s,
        "run_s_map": map_s,
        "map_over_fuzzy": _ratio(per_round, 1, 0),
        "target_ratio": 1.25,
    }


def bench_can(
    world: World,
    trials: int = 5,
    rounds: int = 5,
    seed: int = 0,
    udp: bool = True,
    sim: SimConfig | None = None,
) -> dict[str, Any]:
    """Lockstep training over CAN against the sim backend, in one run.

    Three sides train the same ``trials`` trials from the same seed (so the same control
    periods, which ``same_periods`` confirms): the simulator; python-can's virtual bus with the
    mock controller in this process (served in the host's thread, ``hal.mock.mock_robot``); and,
    with ``udp``, python-can's ``udp_multicast`` bus with the mock controller in a process of its
    own (``trc mock-controller --lockstep``, started once, before the timing, on a group and a
    port of its own). The figures are control periods per second (each side's best round) and
    the sim's time over each CAN side's, the median over the rounds of the ratio within a round.
    """
    import itertools
    import tempfile

    from hal import RobotSpec
    from hal.canbus import CanRobot
    from hal.mock import mock_robot
    from hal.protocol import Codec, bus_load, frames_per_period
    from hal.sim import SimRobot
    from trc.experiment.mock_process import MockProcess, local_group, reserved_udp_port
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.robots import sim_flags
    from trc.experiment.run.training import train

    config = sim or SimConfig()
    cfg = TrainConfig(trials=trials, seed=seed, sim=config)
    names = itertools.count()
    periods: dict[str, set[int]] = {}  # each side's control periods, over its rounds

    def over_can(w: World) -> CanRobot:
        return mock_robot(w, "virtual", f"bench-can-{next(names)}", sim_config=config)

    def timed(side: str, factory: Callable[[World], Any]) -> Callable[[], float]:
        def run() -> float:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                result = train(world, tmp, cfg, factory)
                elapsed = time.perf_counter() - t0
            periods.setdefault(side, set()).add(sum(r.steps for r in result.rows))
            return elapsed

        return run

    spec = RobotSpec.from_urdf()
    codec = Codec(spec)
    out: dict[str, Any] = {"world": world.name, "trials": trials}
    sides = [timed("sim", lambda w: SimRobot(w, config=config)), timed("can", over_can)]
    with contextlib.ExitStack() as stack:
        if udp:
            try:
                port = stack.enter_context(reserved_udp_port())
                log = Path(stack.enter_context(tempfile.TemporaryDirectory())) / "controller.log"
                controller = stack.enter_context(
                    MockProcess(
                        world.path,
                        log,
                        "--lockstep",
                        *sim_flags(config),
                        group=local_group(),
                        port=port,
                    )
                )
            except (RuntimeError, OSError) as exc:
                out["udp"] = f"not measured: {exc}"
            else:
                sides.append(timed("udp", lambda w: CanRobot(**controller.bus)))
        per_round = _rounds(rounds, *sides)
    times = [min(col) for col in zip(*per_round, strict=True)]
    (n,) = periods["sim"]
    t_sim, t_can = times[:2]
    out |= {
        "control_periods": n,
        "same_periods": all(p == {n} for p in periods.values()),
        "rounds": rounds,
        "sim_periods_per_s": n / t_sim,
        "can_periods_per_s": n / t_can,
        "ratio": _ratio(per_round, 0, 1),
    }
    if len(times) == 3:
        out |= {
            "udp_periods_per_s": n / times[2],
            "udp_ratio": _ratio(per_round, 0, 2),
            "udp_vs_virtual_ratio": _ratio(per_round, 1, 2),
        }
    return out | {
        "frames_per_period": frames_per_period(codec),
        "bus_load_500k": bus_load(codec, 500_000, spec.control_period_s),
        "bus_load_1M": bus_load(codec, 1_000_000, spec.control_period_s),
        "target_ratio": 0.9,
    }
