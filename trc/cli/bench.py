"""``trc bench``: speed figures of the parts, each against a baseline measured in one run."""

from __future__ import annotations

import argparse
from typing import Any

from hal import load_world
from trc.cli import add_json_argument, add_world_argument, print_json

TARGETS = ("sim", "bias", "estimator", "learner", "run", "can", "env", "ppo")


def register(sub: Any) -> None:
    parser = sub.add_parser("bench", help="benchmarks: " + ", ".join(TARGETS))
    parser.add_argument("target", choices=TARGETS, help="what to measure")
    add_world_argument(parser)
    parser.add_argument("--periods", type=int, default=100, help="control periods per round")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds, best kept")
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.experiment import bench

    if args.periods < 1 or args.rounds < 1:
        raise ValueError("bench: --periods and --rounds: expected positive integers")
    if args.target == "sim":
        out = bench.bench_sim(load_world(args.world), args.periods, args.rounds)
    elif args.target == "bias":
        out = bench.bench_bias(rounds=args.rounds)
    elif args.target == "estimator":
        out = bench.bench_estimator(rounds=args.rounds)
    elif args.target == "learner":
        out = bench.bench_learner(rounds=args.rounds)
    elif args.target == "run":
        out = bench.bench_run(load_world(args.world))
    elif args.target == "can":
        out = bench.bench_can(load_world(args.world), rounds=args.rounds)
    elif args.target == "env":
        out = bench.bench_env(load_world(args.world), rounds=args.rounds)
    else:
        out = bench.bench_ppo(load_world(args.world))
    if args.json:
        print_json(out)
        return 0
    for key, value in out.items():
        print(f"{key:<26} {value:.4g}" if isinstance(value, float) else f"{key:<26} {value}")
    return 0
