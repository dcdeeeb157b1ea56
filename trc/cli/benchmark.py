"""``trc benchmark``: the bias alone and the learner over a suite of worlds, K seeds each."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from hal.simconfig import PhysicsMode
from trc.cli.arguments import (
    add_seed_arguments,
    add_sweep_output,
    add_worlds_argument,
    check_seed_arguments,
    executor_of,
    output_directory,
)
from trc.cli.backends import add_run_arguments, train_config_of
from trc.cli.output import print_json


def register(sub: Any) -> None:
    parser = sub.add_parser(
        "benchmark", help="the bias alone and the learner on many worlds; benchmark.md / .json / .png"
    )
    add_worlds_argument(
        parser, "--worlds", "world files, or directories of them (e.g. suite, the shipped suite)"
    )
    add_seed_arguments(parser, 3, "per world")
    add_run_arguments(parser, mode=PhysicsMode.KINEMATIC)  # the default judged in docs/physics.md
    add_sweep_output(parser, "runs/benchmark")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.cli.worlds import world_files
    from trc.experiment.progress import Progress
    from trc.experiment.sweep.benchmark import benchmark, markdown

    check_seed_arguments(args, "benchmark")
    output_directory(args.out)
    files = world_files(args.worlds)
    cfg = train_config_of(args)
    progress = (
        None if args.json else Progress(len(files) * args.seeds, "run", desc="benchmark", stream=sys.stderr)
    )
    try:
        with executor_of(args) as executor:
            doc = benchmark(
                files,
                args.out,
                seeds=args.seeds,
                cfg=cfg,
                first_seed=args.first_seed,
                executor=executor,
                progress=progress,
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
