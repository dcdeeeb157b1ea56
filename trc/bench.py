"""Benchmarks behind ``trc bench``: each returns a dict of figures measured in one run.

Ratios are measured within one run, alternating the two sides in rounds and keeping each
side's best round, since the machines are shared and noisy.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import pybullet as p

from hal import Command, World


def _best_of(rounds: int, *runs: Callable[[], float]) -> list[float]:
    """Alternate the runs ``rounds`` times; each run's shortest time [s]."""
    best = [math.inf] * len(runs)
    for _ in range(rounds):
        for i, run in enumerate(runs):
            best[i] = min(best[i], run())
    return best


def bench_sim(world: World, periods: int = 100, rounds: int = 3) -> dict[str, Any]:
    """Control periods per second of the sim backend against a bare PyBullet loop.

    The bare loop does the same physics steps and the same ray batch per period, nothing else
    (no contacts, joint states, quantization or reading); both drive the same command from home.
    """
    from hal.sim import SimRobot

    command = Command(0.3, math.pi / 18)
    with SimRobot(world) as robot:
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
            t0 = time.perf_counter()
            for _ in range(periods):
                for _ in range(n):
                    p.stepSimulation(physicsClientId=client)
                p.rayTestBatch(
                    ray_from, ray_to, parentObjectUniqueId=body, parentLinkIndex=-1, physicsClientId=client
                )
            return time.perf_counter() - t0

        t_backend, t_bare = _best_of(rounds, backend, bare)
        return {
            "world": world.name,
            "periods": periods,
            "physics_steps_per_period": robot.substeps,
            "rays_per_period": len(robot.ray_from),
            "backend_periods_per_s": periods / t_backend,
            "bare_periods_per_s": periods / t_bare,
            "ratio": t_bare / t_backend,
        }
