"""``trc reproduce``: the paper's experiment over K seeds, and a table beside the paper's figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hal import load_world
from trc.cli import (
    add_executor_arguments,
    add_json_argument,
    add_learner_argument,
    add_world_argument,
    executor_of,
    output_directory,
    print_json,
)
from trc.cli.backends import add_noise_arguments, add_sim_arguments, noise_of, sim_of


def register(sub: Any) -> None:
    parser = sub.add_parser("reproduce", help="train K seeds in parallel; reproduce.md / .json")
    add_world_argument(parser)
    parser.add_argument("--seeds", type=int, default=10, help="number of seeds (default 10)")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="seeds FIRST..FIRST+K-1, e.g. held-out ones (default 0)"
    )
    parser.add_argument("--trials", type=int, default=50, help="trials per seed (default 50)")
    parser.add_argument("--no-bias", action="store_true", help="zero prototypes instead of the bias")
    add_learner_argument(parser)
    add_noise_arguments(parser, seed_default="each run's seed")
    add_sim_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("runs/reproduce"), help="output directory")
    add_executor_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.experiment.reproduce import markdown, reproduce
    from trc.experiment.training import TrainConfig
    from trc.method.learner import learner_config

    if args.seeds < 1:
        raise ValueError(f"reproduce: --seeds: expected >= 1, got {args.seeds}")
    if args.first_seed < 0:
        raise ValueError(f"reproduce: --first-seed: expected >= 0, got {args.first_seed}")
    world = load_world(args.world)
    output_directory(args.out)
    cfg = TrainConfig(
        trials=args.trials,
        no_bias=args.no_bias,
        learner=learner_config(args.learner),
        noise=noise_of(args)[0],
        noise_seed=noise_of(args)[1],
        sim=sim_of(args),
    )
    with executor_of(args) as executor:
        summary = reproduce(
            world,
            args.out,
            args.seeds,
            cfg,
            workers=args.workers,
            first_seed=args.first_seed,
            executor=executor,
            keep_runs=args.keep_runs,
        )
    if args.json:
        print_json(summary)
    else:
        print(markdown(world, summary))
        print(f"wrote {args.out / 'reproduce.md'} and {args.out / 'reproduce.json'}")
    return 0
