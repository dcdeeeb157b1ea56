"""``trc bench``: speed figures of the parts, each against a baseline measured in one run."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from hal import load_world
from trc.cli.arguments import add_json_argument, add_world_argument
from trc.cli.backends import add_sim_arguments, sim_of
from trc.cli.output import print_json


def _rounds(args: argparse.Namespace) -> dict[str, int]:
    """``rounds=`` where ``--rounds`` is given, else nothing: each benchmark's own default."""
    return {} if args.rounds is None else {"rounds": args.rounds}


def _sim(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_sim(load_world(args.world), args.periods, sim=sim_of(args), **_rounds(args))


def _bias(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_bias(**_rounds(args))


def _estimator(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_estimator(**_rounds(args))


def _learner(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_learner(rounds=args.rounds or 3)


def _run(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_run(load_world(args.world), sim=sim_of(args))


def _trials(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    trials = 1000 if args.trials is None else args.trials
    return bench.bench_trials(load_world(args.world), trials=trials, sim=sim_of(args))


def _can(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_can(load_world(args.world), sim=sim_of(args), rounds=args.rounds or 5)


def _env(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_env(load_world(args.world), sim=sim_of(args), **_rounds(args))


def _rl(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    return bench.bench_rl(load_world(args.world), sim=sim_of(args))


def _map(args: argparse.Namespace) -> dict[str, Any]:
    from trc.experiment import bench

    trials = 50 if args.trials is None else args.trials
    return bench.bench_map(load_world(args.world), trials=trials, sim=sim_of(args), **_rounds(args))


#: What ``trc bench TARGET`` measures, each a function of the parsed arguments.
TARGETS: dict[str, Callable[[argparse.Namespace], dict[str, Any]]] = {
    "sim": _sim,
    "bias": _bias,
    "estimator": _estimator,
    "learner": _learner,
    "run": _run,
    "trials": _trials,
    "can": _can,
    "env": _env,
    "rl": _rl,
    "map": _map,
}


def register(sub: Any) -> None:
    parser = sub.add_parser("bench", help="benchmarks: " + ", ".join(TARGETS))
    parser.add_argument("target", choices=list(TARGETS), help="what to measure")
    add_world_argument(parser)
    parser.add_argument("--periods", type=int, default=100, help="control periods per round")
    parser.add_argument(
        "--rounds", type=int, help="alternating rounds, best kept (default: each benchmark's own)"
    )
    parser.add_argument(
        "--trials",
        type=int,
        help="trials of the run 'trials' measures (default 1000), of the runs 'map' compares (default 50)",
    )
    add_sim_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.periods < 1 or (args.rounds is not None and args.rounds < 1):
        raise ValueError("bench: --periods and --rounds: expected positive integers")
    out = TARGETS[args.target](args)
    if args.json:
        print_json(out)
        return 0
    for key, value in out.items():
        print(f"{key:<26} {value:.4g}" if isinstance(value, float) else f"{key:<26} {value}")
    return 0
