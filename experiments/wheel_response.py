"""How the dynamic mode's wheel motors answer a command: the kinematic mode's model, measured.

Usage::

    python experiments/wheel_response.py --out runs/wheel_response

The dynamic simulator (the default physics, or ``--physics-hz`` / ``--solver-iterations``) drives
the robot in an empty arena through command sequences like a training run's: runs from a relocation at
the training speed with a new turn rate in [-pi/9, pi/9] each period, and now and then a stop. After
every physics step it records the body's forward speed and yaw rate and the wheels' rates. A
first-order lag with a gain (``hal.sim.kinematic.lag_value``) is fitted to each by least squares
(scipy) on what it moves in each control period, simulated along the whole sequence from the
commands alone; the fit is judged on other sequences (``--judge-seeds``) by the same measures:
the distance driven, the heading change and the wheel travel of each period, the model's
against the physics', beside an ideal response (no lag, gain 1).

Writes ``OUT/wheel_response.json`` (the fitted figures, the errors) and prints a table.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
from scipy.optimize import least_squares

from hal import Command, Pose, RobotSpec, SimConfig, World
from hal.sim import PhysicsMode, SimRobot
from hal.sim.kinematic import lag_integral, lag_value
from trc.experiment.atomic import write_text

SPEED_MPS = 0.3  # the training speed [m/s]
STOP_EVERY = 40  # a stop of two periods after every this many periods, on average [1]
TRIAL_PERIODS = (5, 60)  # the shortest and longest run from a relocation [periods]
#: An empty arena larger than any run from its middle
FIELD = World("field", "an empty field", (40.0, 40.0), Pose(20.0, 20.0, 0.0), (38.0, 38.0), 0.4, (), ())


def commands(seed: int, periods: int, limit: float) -> list[Command | None]:
    """A training-like command sequence: runs from a relocation (``None``: the robot carried to the
    arena's middle and let settle, as every trial starts) at the training speed with a turn rate
    drawn each period, now and then a stop of two periods."""
    rng = np.random.default_rng(seed)
    out: list[Command | None] = []
    while len(out) < periods:
        out.append(None)
        for _ in range(int(rng.integers(*TRIAL_PERIODS))):
            if rng.random() < 1 / STOP_EVERY:
                out += [Command(0.0, 0.0)] * 2
            out.append(Command(SPEED_MPS, float(rng.uniform(-limit, limit))))
    return out[:periods]


def record(config: SimConfig, sequence: list[Command | None], seed: int) -> dict[str, np.ndarray]:
    """Per physics step of the dynamic mode: the commanded v, omega, whether the period starts the
    robot from a stand, the body's forward speed [m/s] and yaw rate [rad/s], the wheels' rates
    [rad/s] (left, right)."""
    world = FIELD
    rng = np.random.default_rng(seed)
    rows = []
    with SimRobot(world, config=config) as robot:
        c, body, n = robot.client, robot.body_id, robot.substeps
        standing = True
        for command in sequence:
            if command is None:
                robot.reset(Pose(20.0, 20.0, float(rng.uniform(-math.pi, math.pi))))
                standing = True
                continue
            robot.write(command)
            start = standing and command.speed != 0.0
            for _ in range(n):
                p.stepSimulation(physicsClientId=c)
                lin, ang = p.getBaseVelocity(body, physicsClientId=c)
                theta = robot.true_pose().theta
                wheels = p.getJointStates(body, robot.wheel_joints, physicsClientId=c)
                v = lin[0] * math.cos(theta) + lin[1] * math.sin(theta)
                rows.append((command.speed, command.turn_rate, start, v, ang[2], wheels[0][1], wheels[1][1]))
            standing = command.speed == 0.0
    a = np.array(rows)
    return {
        "v_cmd": a[:, 0],
        "w_cmd": a[:, 1],
        "stand": a[:, 2] > 0.5,
        "v": a[:, 3],
        "w": a[:, 4],
        "left": a[:, 5],
        "right": a[:, 6],
    }


Model = dict[str, float]  # the kinematic mode's figures: SimConfig's fields of the wheel model


def period_kinds(data: dict[str, np.ndarray], n: int) -> np.ndarray:
    """Each control period's kind: "stand" (it starts the robot from a stand), "stop" (a stop
    command), "moving" (it goes on at the speed of a moving period)."""
    stand = data["stand"].reshape(-1, n)[:, 0]
    stop = data["v_cmd"].reshape(-1, n)[:, 0] == 0.0
    return np.where(stand, "stand", np.where(stop, "stop", "moving"))


def targets(data: dict[str, np.ndarray], model: Model) -> dict[str, np.ndarray]:
    """What each response follows in the model: the commanded v [m/s] and omega [rad/s] times their
    gains, and the wheels' rates [rad/s] that drive the body so, times the wheels' slip."""
    spec = RobotSpec.from_urdf()
    half_b, r = spec.wheel_base_m / 2, spec.wheel_radius_m
    v, w = model["speed_gain"] * data["v_cmd"], model["turn_gain"] * data["w_cmd"]
    slip = model["wheel_slip"] / r
    return {"v": v, "w": w, "left": slip * (v - w * half_b), "right": slip * (v + w * half_b)}


def lags(model: Model, name: str) -> tuple[float, float]:
    """The response ``name``'s time constant at a constant speed and where the speed changes [s],
    as ``hal.sim.kinematic`` applies them."""
    if name == "v":
        return model["speed_lag_s"], model["speed_lag_s"]
    if name == "w":  # the turn builds up as the body's speed does where that changes
        return model["turn_lag_s"], model["speed_lag_s"]
    return model["wheel_lag_s"], model["wheel_lag_s"]


def per_period(
    data: dict[str, np.ndarray],
    n: int,
    model: Model,
    period: float,
    names: tuple[str, ...] = ("v", "w", "left", "right"),
) -> dict[str, np.ndarray]:
    """What each control period moved, in the physics and in the model ``model``: distance [m],
    heading change [rad], left and right wheel travel [rad]; (2, periods) each, the physics' first."""
    dt = period / n
    kinds = period_kinds(data, n)
    out: dict[str, np.ndarray] = {}
    for name in names:
        measured = data[name].reshape(-1, n).sum(axis=1) * dt  # rectangle rule over the steps
        cmd = targets(data, model)[name].reshape(-1, n)[:, 0]
        tau, change = lags(model, name)
        moved = np.empty(len(cmd))
        x = 0.0
        for k, c in enumerate(cmd):
            if kinds[k] == "stand":  # at rest: after a relocation, or where a stop brought it to rest
                x = 0.0
            lag = tau if kinds[k] == "moving" else change
            moved[k] = lag_integral(x, c, lag, 0.0, period)
            x = lag_value(x, c, lag, period)
        out[name] = np.stack([measured, moved])
    return out


def fit(sequences: list[dict[str, np.ndarray]], n: int, period: float) -> tuple[Model, dict[str, float]]:
    """The wheel model that fits best what each control period of the ``sequences`` moves, by
    least squares (scipy): the gains and the time constants at a constant speed by the periods
    that go on at the speed of the one before, the speed's time constant by those that start from
    a stand or stop, the wheels' time constant last (their rates follow the body's); and the RMS
    of each fit's per-period error."""
    kinds = np.concatenate([period_kinds(d, n) for d in sequences])
    model: Model = {
        "speed_lag_s": 0.03,
        "speed_gain": 1.0,
        "turn_lag_s": 0.005,
        "turn_gain": 1.0,
        "wheel_lag_s": 0.005,
        "wheel_slip": 1.0,
    }
    rms: dict[str, float] = {}

    def solve(fields: tuple[str, ...], names: tuple[str, ...], moving: bool) -> None:
        def errors(q: np.ndarray) -> np.ndarray:
            trial = model | dict(zip(fields, (float(v) for v in q), strict=True))
            e = []
            for name in names:
                e += [np.diff(per_period(d, n, trial, period, (name,))[name], axis=0)[0] for d in sequences]
            keep = np.concatenate([kinds] * len(names))
            return np.concatenate(e)[(keep == "moving") if moving else (keep != "moving")]

        low = [0.0 if f.endswith("_s") else 0.5 for f in fields]
        high = [0.5 if f.endswith("_s") else 1.5 for f in fields]
        result = least_squares(errors, x0=[model[f] for f in fields], bounds=(low, high))
        model.update(zip(fields, (float(v) for v in result.x), strict=True))
        rms[" ".join(fields)] = float(np.sqrt(np.mean(result.fun**2)))

    solve(("speed_gain",), ("v",), moving=True)
    solve(("speed_lag_s",), ("v",), moving=False)
    solve(("turn_lag_s", "turn_gain"), ("w",), moving=True)
    solve(("wheel_lag_s", "wheel_slip"), ("left", "right"), moving=True)
    return model, rms


def kinematic_periods(config: SimConfig, sequence: list[Command | None], seed: int) -> dict[str, np.ndarray]:
    """The kinematic mode itself driven through ``sequence`` (relocations as ``record`` makes them):
    per period, the distance [m], the heading change [rad] and the wheels' encoder travel [rad]."""
    world = FIELD
    rng = np.random.default_rng(seed)
    rows = []
    with SimRobot(world, config=config) as robot:
        rad_per_tick = 2 * math.pi / robot.spec.ticks_per_rev
        reading = robot.reset(world.home)
        for command in sequence:
            if command is None:
                reading = robot.reset(Pose(20.0, 20.0, float(rng.uniform(-math.pi, math.pi))))
                continue
            before, ticks = robot.true_pose(), reading.encoder_ticks
            reading = robot.step(command)
            after = robot.true_pose()
            d = math.hypot(after.x - before.x, after.y - before.y)
            heading = (after.theta - before.theta + math.pi) % (2 * math.pi) - math.pi
            left, right = (reading.encoder_ticks - ticks) * rad_per_tick
            rows.append((math.copysign(d, command.speed) if command.speed else d, heading, left, right))
    a = np.array(rows)
    return {"v": a[:, 0], "w": a[:, 1], "left": a[:, 2], "right": a[:, 3]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--physics-hz", type=float, default=SimConfig().physics_hz)
    parser.add_argument("--solver-iterations", type=int, default=SimConfig().solver_iterations)
    parser.add_argument("--periods", type=int, default=200, help="control periods of each sequence")
    parser.add_argument("--fit-seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--judge-seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", type=Path, default=Path("runs/wheel_response"))
    args = parser.parse_args(argv)
    config = SimConfig(physics_hz=args.physics_hz, solver_iterations=args.solver_iterations)
    spec_limit = math.pi / 9
    period = 0.5
    n = config.substeps(period)

    def data_of(seeds: list[int]) -> list[dict[str, np.ndarray]]:
        return [record(config, commands(s, args.periods, spec_limit), s) for s in seeds]

    fitted = data_of(args.fit_seeds)
    model, rms = fit(fitted, n, period)
    report: dict[str, Any] = {
        "physics": config.describe(),
        "fit_seeds": args.fit_seeds,
        "model": model,
        "rms": rms,
        "judge_seeds": args.judge_seeds,
        "errors": {},
    }
    judged = data_of(args.judge_seeds)
    kinds = np.concatenate([period_kinds(d, n) for d in judged])
    kinematic = SimConfig(mode=PhysicsMode.KINEMATIC, **{k: round(v, 4) for k, v in model.items()})
    driven = [
        kinematic_periods(kinematic, commands(s, args.periods, spec_limit), s) for s in args.judge_seeds
    ]
    ideal: Model = {k: 0.0 if k.endswith("_s") else 1.0 for k in model}  # no lag, no gain, no slip
    for label, m in (("the kinematic mode", None), ("ideal", ideal)):
        if m is None:  # the mode itself, with the fitted figures rounded as the defaults are
            moved = {
                k: np.stack(
                    [
                        np.concatenate([per_period(d, n, model, period, (k,))[k][0] for d in judged]),
                        np.concatenate([q[k] for q in driven]),
                    ]
                )
                for k in ("v", "w", "left", "right")
            }
        else:
            parts = [per_period(d, n, m, period) for d in judged]
            moved = {k: np.concatenate([q[k] for q in parts], axis=1) for k in parts[0]}
        report["errors"][label] = {
            f"{name} {kind}": {
                "periods": int((kinds == kind).sum()),
                "median_abs": float(np.median(np.abs(a[1] - a[0])[kinds == kind])),
                "max_abs": float(np.max(np.abs(a[1] - a[0])[kinds == kind])),
                "sum_measured": float(a[0][kinds == kind].sum()),
                "sum_model": float(a[1][kinds == kind].sum()),
            }
            for name, a in moved.items()
            for kind in ("moving", "stand", "stop")
        }
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "wheel_response.json", json.dumps(report, indent=2) + "\n")
    print(f"physics {report['physics']}; fitted on seeds {args.fit_seeds}, judged on {args.judge_seeds}")
    print("| figure | fitted |")
    print("| --- | --- |")
    for name, value in model.items():
        print(f"| {name} | {value:.4f} |")
    print(f"RMS of the fits: {', '.join(f'{k} {v:.2e}' for k, v in rms.items())}")
    print("\n| per period | periods | model | median abs error | max abs error | total, physics / model |")
    print("| --- | --- | --- | --- | --- | --- |")
    for label, errors in report["errors"].items():
        for name, e in errors.items():
            print(
                f"| {name} | {e['periods']} | {label} | {e['median_abs']:.2e} | {e['max_abs']:.2e} | "
                f"{e['sum_measured']:.3f} / {e['sum_model']:.3f} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
