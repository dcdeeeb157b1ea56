"""``trc compare``: the bias alone, the learner with and without it, and deep-RL baselines, side by side."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hal.simconfig import PhysicsMode
from trc.cli.arguments import (
    add_executor_arguments,
    add_json_argument,
    add_map_argument,
    add_seed_arguments,
    add_worlds_argument,
    check_seed_arguments,
    executor_of,
    output_directory,
)
from trc.cli.backends import add_sim_arguments, sim_of
from trc.cli.output import print_json


def register(sub: Any) -> None:
    from trc.experiment.compare.methods import METHOD_NAMES

    parser = sub.add_parser(
        "compare",
        help="learning by biasing beside the bias alone, the learner without it, PPO, SAC, TD3 and "
        "residual SAC (on either bias); compare.md / .json / .png",
    )
    add_worlds_argument(parser, "--world", "world files, or directories of them")
    add_seed_arguments(parser, 3, "per world")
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
        metavar="F",
        help="the RL baselines train F times --trials episodes, once per F (default 1 20: the same "
        "budget and 20 times as many, reported as ppo, ppo-x20, ...); not with --until-success, whose "
        "one budget is --cap",
    )
    parser.add_argument(
        "--until-success",
        action="store_true",
        help="train each run until its first steady success (90 %% of 20 trials at the goal), "
        "--cap trials at most, instead of a fixed budget",
    )
    parser.add_argument(
        "--cap",
        type=int,
        help="the trials (episodes) of a run with --until-success at most, at least a steady success's "
        "window (default 100 x --trials)",
    )
    parser.add_argument(
        "--settings",
        choices=("tuned", "zoo", "sb3"),
        default="tuned",
        help="the RL baselines' hyperparameters: tuned (default; rl-zoo3's, then a search on "
        "development worlds), zoo (rl-zoo3's for MountainCarContinuous) or sb3 (SB3's defaults)",
    )
    parser.add_argument(
        "--ppo-envs", type=int, default=1, help="PPO's environments, each in a process of its own above 1"
    )
    parser.add_argument(
        "--torch-threads", type=int, default=1, help="torch's CPU threads per run (default 1)"
    )
    parser.add_argument("--out", type=Path, default=Path("runs/compare"), help="output directory")
    add_map_argument(parser)  # every method names its bias (``trc.experiment.compare.methods``)
    add_sim_arguments(parser, mode=PhysicsMode.KINEMATIC)  # the default judged in docs/physics.md
    add_executor_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


MOST_EPISODES = 100_000  # the most episodes one run of the comparison may be given (--cap's limit)


def run(args: argparse.Namespace) -> int:
    from trc.cli.worlds import world_files
    from trc.envs.steady import STEADY_WINDOW
    from trc.experiment.compare.comparison import compare
    from trc.experiment.compare.methods import RunOptions, methods
    from trc.experiment.compare.report import markdown
    from trc.method.map.biases import bias_config

    check_seed_arguments(args, "compare")
    if args.ppo_envs < 1 or args.torch_threads < 1:
        raise ValueError("compare: --ppo-envs and --torch-threads: expected integers >= 1")
    if args.cap is not None and not args.until_success:
        raise ValueError("compare: --cap: the cap of --until-success, given without it")
    if args.budget_factor is not None and args.until_success:
        raise ValueError(
            "compare: --budget-factor: runs until the first steady success have one budget for every "
            "method, --cap; give one or the other"
        )
    cap = args.cap if args.cap is not None else min(100 * args.trials, MOST_EPISODES)
    factor = max(args.budget_factor or [20])
    if not args.until_success and args.trials * factor > MOST_EPISODES:
        raise ValueError(
            f"compare: --trials x --budget-factor: expected at most {MOST_EPISODES:,} episodes a run, got "
            f"{args.trials} x {factor} = {args.trials * factor:,}"
        )
    if cap < max(args.trials, STEADY_WINDOW):
        raise ValueError(
            f"compare: --cap: expected at least --trials ({args.trials}) and at least {STEADY_WINDOW} "
            f"(a steady success's window), got {cap}"
        )
    # until the first steady success every method gets the same cap: one budget, no factors
    chosen = methods(args.methods, [1] if args.until_success else args.budget_factor or [1, 20])
    missing = {m.name: why for m in chosen if (why := m.missing()) is not None}
    if missing and len(missing) == len(chosen):
        raise ValueError(f"compare: {', '.join(missing)}: {next(iter(missing.values()))}")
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
            RunOptions(
                ppo_envs=args.ppo_envs,
                torch_threads=args.torch_threads,
                sim=sim_of(args),
                bias=bias_config("map", map_changes=args.map),
                settings=args.settings,
                until_steady=args.until_success,
                cap=cap,
            ),
            progress=None if args.json else sys.stderr,
            keep_runs=args.keep_runs,
        )
    for note in doc["notes"]:
        if note.startswith("skipped "):
            print(f"note: {note}", file=sys.stderr)
    if args.json:
        print_json(doc)
    else:
        names = [m.name for m in chosen]
        ours = doc["ratios_against"]
        print(markdown(doc["summary"], names, doc["title"], doc["notes"], doc["ratios"], ours=ours))
        print(f"wall time {doc['wall_s']:.0f} s; wrote {args.out / 'compare.md'}, compare.json, compare.png")
    return 0
