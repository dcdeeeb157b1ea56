"""``trc benchmark``: the bias alone and the learner over a suite of worlds, K seeds each."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from trc.cli import (
    add_executor_arguments,
    add_json_argument,
    add_learner_argument,
    executor_of,
    output_directory,
    print_json,
)
from trc.cli.backends import add_noise_arguments, add_sim_arguments, noise_of, sim_of


def register(sub: Any) -> None:
    parser = sub.add_parser(
        "benchmark", help="the bias alone and the learner on many worlds; benchmark.md / .json / .png"
    )
    parser.add_argument(
        "--worlds",
        nargs="+",
        type=Path,
        required=True,
        metavar="DIR|FILE",
        help="world files, or directories of them (e.g. experiments/worlds/suite)",
    )
    parser.add_argument("--seeds", type=int, default=3, help="seeds per world (default 3)")
    parser.add_argument("--first-seed", type=int, default=0, help="seeds FIRST..FIRST+K-1 (default 0)")
    parser.add_argument("--trials", type=int, default=50, help="trials per run (default 50)")
    parser.add_argument("--no-bias", action="store_true", help="zero prototypes instead of the bias")
    add_learner_argument(parser)
    add_noise_arguments(parser)
    add_sim_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("runs/benchmark"), help="output directory")
    add_executor_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.cli.worlds import world_files
    from trc.experiment.benchmark import benchmark, markdown
    from trc.experiment.progress import Progress
    from trc.experiment.training import TrainConfig
    from trc.method.learner import learner_config

    if args.seeds < 1:
        raise ValueError(f"benchmark: --seeds: expected >= 1, got {args.seeds}")
    if args.first_seed < 0:
        raise ValueError(f"benchmark: --first-seed: expected >= 0, got {args.first_seed}")
    output_directory(args.out)
    files = world_files(args.worlds)
    noise, noise_seed = noise_of(args)
    cfg = TrainConfig(
        trials=args.trials,
        no_bias=args.no_bias,
        learner=learner_config(args.learner),
        noise=noise,
        noise_seed=noise_seed,
        sim=sim_of(args),
    )
    progress = (
        None if args.json else Progress(len(files) * args.seeds, "run", desc="benchmark", stream=sys.stderr)
    )
    try:
        with executor_of(args) as executor:
            doc = benchmark(
                files,
                args.out,
                args.seeds,
                cfg,
                args.first_seed,
                executor,
                progress,
                keep_runs=args.keep_runs,
            )
    finally:
        if progress is not None:
            progress.close()
    if args.json:
        print_json(doc)
    else:
        print(markdown(doc["summary"], doc["records"], doc["title"]))
        print(
            f"wall time {doc['wall_s']:.0f} s; wrote {args.out / 'benchmark.md'}, "
            "benchmark.json, benchmark.png"
        )
    return 0
