"""What the trainer's reward prefers: R (eq. 14) of hand-made routes against the bias's path.

A route is a list of waypoints followed by pure pursuit (turn rate = the angle to the next
waypoint, clipped to the robot's limit) and then the goal; it runs on the simulated robot
through the same trial loop, estimator and trainer as the learner. If no route shorter than
the bias's path earns a better R, a learner that maximizes R has no reason to shorten it.

Usage::

    python experiments/routes.py --world experiments/worlds/paper.toml \\
        --route "4.0,2.5 5.8,2.6 6.4,3.1" --route "3.0,6.3 6.8,6.3"

Prints a Markdown table: the bias component's run first, then one row per route, with the
outcome, the path length, R and its two parts (f1: obstacles, f2: goal angle).
"""

from __future__ import annotations

import argparse

from hal import load_world
from trc.experiment.run.robots import sim_factory
from trc.experiment.routes import BiasTerms, Pursuit, parse_route
from trc.method.agent import Agent
from trc.method.controller import Trial


def row(name: str, trial: Trial, f2: float) -> str:
    r = trial.total_reinforcement
    cells = [round(v, 2) + 0.0 for v in (r, r - f2, f2)]  # + 0.0: no "-0.00"
    return (
        f"| {name} | {trial.outcome.value} | {trial.steps} | {trial.path_length_m:.2f} | "
        + " | ".join(f"{v:.2f}" for v in cells)
        + " |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="experiments/worlds/paper.toml")
    parser.add_argument("--route", action="append", default=[], help="waypoints 'x,y x,y ...' [m]")
    args = parser.parse_args()
    world = load_world(args.world)
    try:
        routes = [(text, parse_route(text)) for text in args.route]
    except ValueError as exc:
        parser.error(str(exc))
    lines = [
        f"# Routes on `{world.name}` from home",
        "",
        "| controller | outcome | steps | path [m] | R | f1 part | f2 part |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    with sim_factory()(world) as robot:
        agent = Agent(robot, world)
        bias = BiasTerms()
        lines.append(row("bias component", agent.run_trial(bias), bias.f2))
        for text, waypoints in routes:
            pursuit = Pursuit(waypoints, world)
            lines.append(row(f"pursuit via {text}", agent.run_trial(pursuit), pursuit.f2))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
