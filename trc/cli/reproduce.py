"""``trc reproduce``: the paper's experiment over K seeds (with the default bias, the map bias;
``--bias fuzzy --learner paper``: the paper's method), and a table beside the paper's figures."""

from __future__ import annotations

import argparse
from typing import Any

from hal import load_world
from trc.cli.arguments import (
    add_seed_arguments,
    add_sweep_output,
    add_world_argument,
    check_seed_arguments,
    executor_of,
    output_directory,
)
from trc.cli.backends import add_run_arguments, train_config_of
from trc.cli.output import print_json


def register(sub: Any) -> None:
    parser = sub.add_parser("reproduce", help="train K seeds in parallel; reproduce.md / .json")
    add_world_argument(parser)
    add_seed_arguments(parser, 10, "in all")
    add_run_arguments(parser, "each run's seed")
    add_sweep_output(parser, "runs/reproduce")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.experiment.sweep.reproduce import markdown, reproduce

    check_seed_arguments(args, "reproduce")
    world = load_world(args.world)
    output_directory(args.out)
    cfg = train_config_of(args)
    with executor_of(args) as executor:
        summary = reproduce(
            world,
            args.out,
            args.seeds,
            cfg,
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
