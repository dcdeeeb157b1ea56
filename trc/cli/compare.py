"""``trc compare``: the bias alone, the learner with and without it, and deep-RL baselines, side by side."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from trc.cli import add_executor_arguments, add_json_argument, executor_of, output_directory, print_json
from trc.cli.backends import add_sim_arguments, sim_of


def register(sub: Any) -> None:
    from trc.experiment.compare import METHOD_NAMES

    parser = sub.add_parser(
        "compare",
        help="learning by biasing beside the bias alone, the learner without it, PPO, SAC and residual "
        "SAC; compare.md / .json / .png",
    )
    parser.add_argument(
        "--world",
        nargs="+",
        type=Path,
        required=True,
        metavar="DIR|FILE",
        help="world files, or directories of them",
    )
    parser.add_argument("--seeds", type=int, default=3, help="seeds per world and method (default 3)")
    parser.add_argument("--first-seed", type=int, default=0, help="seeds FIRST..FIRST+K-1 (default 0)")
    parser.add_argument("--trials", type=int, default=50, help="trials (episodes) per run (default 50)")
    parser.add_argument(
        "--methods",
        nargs="+",
        default=list(METHOD_NAMES),
        metavar="NAME",
        help=f"the methods (default all): {', '.join(METHOD_NAMES)}",
    )
    parser.add_argument(
        "--budget-factor",
        nargs="+",
        type=int,
        default=[1, 20],
        metavar="F",
        help="PPO and SAC train F times --trials episodes, once per F (default 1 20: the same budget "
        "and 20 times as many, reported as ppo, ppo-x20, ...)",
    )
    parser.add_argument(
        "--ppo-envs", type=int, default=1, help="PPO's environments, each in a process of its own above 1"
    )
    parser.add_argument(
        "--torch-threads", type=int, default=1, help="torch's CPU threads per run (default 1)"
    )
    parser.add_argument("--out", type=Path, default=Path("runs/compare"), help="output directory")
    add_sim_arguments(parser)
    add_executor_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.cli.worlds import world_files
    from trc.experiment.compare import RunOptions, compare, markdown, methods

    if args.first_seed < 0:
        raise ValueError(f"compare: --first-seed: expected >= 0, got {args.first_seed}")
    if args.ppo_envs < 1 or args.torch_threads < 1:
        raise ValueError("compare: --ppo-envs and --torch-threads: expected integers >= 1")
    chosen = methods(args.methods, args.budget_factor)
    files = world_files(args.world)
    output_directory(args.out)
    with executor_of(args) as executor:
        doc = compare(
            files,
            args.out,
            args.seeds,
            args.trials,
            chosen,
            args.first_seed,
            executor,
            RunOptions(ppo_envs=args.ppo_envs, torch_threads=args.torch_threads, sim=sim_of(args)),
            progress=None if args.json else sys.stderr,
            keep_runs=args.keep_runs,
        )
    for note in doc["notes"]:
        if note.startswith("skipped "):
            print(f"note: {note}", file=sys.stderr)
    if args.json:
        print_json(doc)
    else:
        print(markdown(doc["summary"], [m.name for m in chosen], doc["title"], doc["notes"]))
        print(f"wall time {doc['wall_s']:.0f} s; wrote {args.out / 'compare.md'}, compare.json, compare.png")
    return 0
