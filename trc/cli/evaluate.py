"""``trc evaluate``: greedy runs of a trained learner from home and every start."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from hal import load_world
from trc.cli.arguments import add_json_argument
from trc.cli.backends import add_backend_arguments, add_noise_arguments, noise_of, robot_factory, sim_of
from trc.cli.output import fmt_efficiency, fmt_length, metres, print_json


def register(sub: Any) -> None:
    parser = sub.add_parser("evaluate", help="greedy runs of a trained learner; outcome, path, R")
    parser.add_argument("dir", type=Path, help="a run directory of trc train")
    parser.add_argument("--world", help="world file (default: the run's)")
    add_backend_arguments(parser, from_run=True)
    add_noise_arguments(parser, from_run=True, seed_default="the run's")
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.experiment.run import checkpoint
    from trc.experiment.run.evaluation import evaluate, record
    from trc.experiment.run.info import RunInfo
    from trc.experiment.run.training import make_learner

    noise_of(args)  # --noise-seed checked before anything is read
    meta = checkpoint.read_meta(args.dir)
    where = Path(args.dir) / checkpoint.META
    info = RunInfo.from_meta(meta, where)
    world = load_world(args.world or info.world)
    if args.world is None and not world.matches_digest(info.world_sha256):
        raise ValueError(
            f"{where}: world: {info.world} has changed since the run (its task differs); "
            "pass --world FILE to evaluate in it anyway"
        )
    cfg = info.train_config()
    learner = make_learner(world, cfg)
    checkpoint.restore(args.dir, learner)
    if args.noise is None:  # the run's own sensor noise
        args.noise = info.noise
    if args.noise_seed is None:
        args.noise_seed = info.noise_seed
    sim = sim_of(args, info.sim)  # the run's physics, where not told otherwise
    args.physics, args.physics_default = sim.mode, sim.mode
    if not sim.kinematic:
        args.physics_hz, args.solver_iterations = sim.physics_hz, sim.solver_iterations
    run = dataclasses.replace(cfg, noise=args.noise, noise_seed=args.noise_seed, sim=sim)
    records = []
    for ev in evaluate(world, learner, robot_factory(args, sim=sim), run):
        rec = record(ev.start, ev.pose, ev.greedy, world)
        bias = record(ev.start, ev.pose, ev.bias, world)
        rec["bias_outcome"] = bias["outcome"]
        rec["bias_path_length_m"] = bias["path_length_m"]
        rec["bias_path_efficiency"] = bias["path_efficiency"]
        records.append(rec)
    if args.json:
        print_json(records)
        return 0
    for r in records:
        print(
            f"{r['start']:<7} {r['outcome']:<17} {r['steps']:4d} steps  {metres(r['path_length_m'])}  "
            f"efficiency {fmt_efficiency(r['path_efficiency'])}  R = {r['total_reinforcement']:8.2f}   "
            f"(bias alone: {r['bias_outcome']}, {metres(r['bias_path_length_m']).strip()}, "
            f"efficiency {fmt_efficiency(r['bias_path_efficiency'])}; "
            f"shortest {fmt_length(r['shortest_path_m'])})"
        )
    return 0
