"""``trc bias``: drive with the bias component alone (the map bias by default; ``--bias fuzzy``
the paper's, its Figure 3)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hal import Pose, SimConfig, World, load_world
from trc.cli.arguments import add_bias_argument, add_json_argument, add_world_argument
from trc.cli.backends import add_sim_arguments, sim_of
from trc.cli.output import fmt_efficiency, fmt_length, metres, print_json
from trc.method.bias import BiasConfig


def register(sub: Any) -> None:
    parser = sub.add_parser("bias", help="drive with the bias component alone; outcome, path, R")
    add_world_argument(parser)
    parser.add_argument("--trials", type=int, default=1, help="runs from each start (default 1)")
    parser.add_argument("--starts", action="store_true", help="also from every start of the world")
    parser.add_argument("--out", type=Path, help="directory for bias.png (and map.png with the map bias)")
    add_bias_argument(parser)
    add_sim_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def bias_runs(
    world: World,
    trials: int = 1,
    starts: bool = False,
    sim: SimConfig | None = None,
    bias: BiasConfig | None = None,
) -> tuple[list[dict[str, Any]], list[Any], Any]:
    """Bias-only trials from home (and the starts) in the simulation ``sim``: records, the trials
    themselves, and the bias that drove them (a bias on the map keeps its map from trial to
    trial, in the order they ran: from home first, then from each start)."""
    from hal.sim import SimRobot
    from trc.experiment.run.evaluation import record
    from trc.method.agent import Agent
    from trc.method.controller import BiasController

    if trials < 1:
        raise ValueError(f"bias: --trials: expected >= 1, got {trials}")
    cfg = bias or BiasConfig()
    poses: list[tuple[str, Pose]] = [("home", world.home)]
    if starts:
        poses += [(f"start{i}", s) for i, s in enumerate(world.starts)]
    records, runs = [], []
    with SimRobot(world, config=sim) as robot:
        agent = Agent(robot, world)
        controller = BiasController(cfg, agent.make_bias(cfg))
        for name, pose in poses:
            for k in range(trials):
                trial = agent.run_trial(controller, pose, seed=k)
                runs.append((name, trial))
                records.append({"trial": k + 1, **record(name, pose, trial, world)})
    return records, runs, controller.bias


def plot_bias(world: World, runs: list[Any], out: Path) -> Path:
    from trc.experiment.run.figures import save_figure
    from trc.worlds.drawing import draw_path, draw_robot, draw_shortest, world_axes

    fig, ax = world_axes(world, f"{world.name}: the bias component alone")
    for name, trial in runs:
        draw_path(ax, trial.path, lw=1.5, label=f"{name}: {trial.outcome.value}")
    draw_shortest(ax, world, world.home)
    draw_robot(ax, world.home)
    ax.legend(loc="lower right", fontsize=7)
    return save_figure(fig, out / "bias.png")


def run(args: argparse.Namespace) -> int:
    from trc.method.map.bias import MapBias
    from trc.method.map.biases import DEFAULT_BIAS_NAME, bias_config

    world = load_world(args.world)
    cfg = bias_config(args.bias or DEFAULT_BIAS_NAME, map_changes=args.map)
    records, runs, bias = bias_runs(world, args.trials, args.starts, sim_of(args), cfg)
    if args.out:
        paths = [plot_bias(world, runs, args.out)]
        if isinstance(bias, MapBias):
            from trc.experiment.run.figures import map_figure

            paths.append(map_figure(world, bias, [t for _, t in runs], args.out / "map.png"))
        if not args.json:
            for path in paths:
                print(f"wrote {path}")
    if args.json:
        print_json(records)
        return 0
    for rec in records:
        print(
            f"{rec['start']:<7} #{rec['trial']}: {rec['outcome']:<17} {rec['steps']:4d} steps  "
            f"{metres(rec['path_length_m'])}  efficiency {fmt_efficiency(rec['path_efficiency'])}  "
            f"R = {rec['total_reinforcement']:8.2f}  (shortest {fmt_length(rec['shortest_path_m'])})"
        )
    return 0
