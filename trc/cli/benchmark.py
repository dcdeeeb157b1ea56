"""``trc benchmark``: the bias alone and the learner over a suite of worlds, K seeds each."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from trc.cli import (
    add_executor_arguments,
    add_json_argument,
    add_seed_arguments,
    check_seed_arguments,
    executor_of,
    output_directory,
    print_json,
)
from trc.cli.backends import add_run_arguments, train_config_of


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
        help="world files, or directories of them (e.g. suite, the shipped suite)",
    )
    add_seed_arguments(parser, 3, "per world")
    add_run_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("runs/benchmark"), help="output directory")
    add_executor_arguments(parser)
    add_json_argument(parser)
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
