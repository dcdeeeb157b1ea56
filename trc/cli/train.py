"""``trc train``: the paper's experiment, with its Figures 5-7."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from hal import World, load_world
from trc.cli.arguments import add_json_argument, add_world_argument
from trc.cli.backends import add_backend_arguments, add_run_arguments, robot_factory, train_config_of
from trc.cli.output import fmt_efficiency, fmt_length, metres, print_json

DEFAULT_TRIALS = 50  # the paper's experiment


def register(sub: Any) -> None:
    parser = sub.add_parser("train", help="train the learner; trials.csv, checkpoint, Figures 5-7")
    add_world_argument(parser)
    parser.add_argument(
        "--trials",
        type=int,
        default=None,
        help=f"trials in all (default {DEFAULT_TRIALS}; with --resume, the run's own --trials)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    parser.add_argument("--out", type=Path, help="run directory (default runs/train)")
    parser.add_argument(
        "--resume",
        nargs="?",
        const=True,
        default=False,
        metavar="DIR",
        help="continue the run in --out (or in DIR, then without --out) from its checkpoint",
    )
    parser.add_argument(
        "--max-aborted",
        type=int,
        default=3,
        metavar="N",
        help="stop the run after N aborted trials in a row: the controller is gone (default 3)",
    )
    parser.add_argument("--gui", action="store_true", help="watch in PyBullet's GUI, in real time")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    add_backend_arguments(parser)
    add_run_arguments(parser, sim=False)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def figures(world: World, result: Any, runs: list[Any]) -> dict[str, str]:
    """Figures 5-7 of a finished run into ``DIR/figures``, from its greedy evaluation ``runs``."""
    from trc.experiment.run.figures import learning_figure, map_figure, starts_figure, trajectory_figure
    from trc.method.map.bias import MapBias

    out = result.out / "figures"
    home = runs[0]
    paths = {
        "trajectory": trajectory_figure(world, home.greedy, home.bias, out / "trajectory.png"),
        "learning": learning_figure(result.rows, out / "learning.png", f"{world.name}: network size and R"),
        "starts": starts_figure(world, [(ev.start, ev.greedy) for ev in runs], out / "starts.png"),
    }
    if isinstance(result.learner.bias, MapBias):  # the robot's own map, with the greedy runs on it
        trials = [ev.greedy for ev in runs]
        paths["map"] = map_figure(world, result.learner.bias, trials, out / "map.png")
    return {k: str(v) for k, v in paths.items()}


def run_dir(args: argparse.Namespace) -> Path:
    """The run directory: ``--resume DIR`` or ``--out DIR`` (both only when they agree)."""
    if isinstance(args.resume, str):
        out = Path(args.resume)
        if args.out is not None and args.out.resolve() != out.resolve():
            raise ValueError(
                f"train: --resume {args.resume} --out {args.out}: two run directories; "
                "give the one to continue once (--resume DIR, or --out DIR --resume)"
            )
        return out
    return args.out if args.out is not None else Path("runs/train")


def recorded_run(out: Path) -> Any:
    """What the checkpoint in ``out`` says of its run (a ``RunInfo``), or ``None`` where there is
    no run to read it from (a damaged one is refused by the resume itself)."""
    from trc.experiment.run import checkpoint
    from trc.experiment.run.info import RunInfo

    try:
        return RunInfo.from_meta(checkpoint.read_meta(out), out / checkpoint.META)
    except checkpoint.CheckpointError:
        return None


def run_learner(run: Any, default: Any) -> Any:
    """The learner's settings of the run ``run`` (``recorded_run``'s: its checkpoint's, a field it
    predates as it was then), or ``default`` where there are none to read."""
    from trc.method.learner.config import LearnerConfig

    try:
        return default if run.learner is None else LearnerConfig(**run.learner)
    except (TypeError, ValueError):
        return default  # a damaged run is refused by the resume itself


def run_trials(args: argparse.Namespace, out: Path, run: Any) -> int:
    """How many trials the run in ``out`` (``run``: what its checkpoint says, ``recorded_run``) is
    to have in all: ``--trials``; without it, a resumed run's own (a note where its checkpoint, of
    an older trc, does not record them), else 50."""
    if args.trials is not None or not args.resume:
        return DEFAULT_TRIALS if args.trials is None else int(args.trials)
    if run is None:
        return DEFAULT_TRIALS
    if run.trials is None:
        print(
            f"note: {out}: its checkpoint does not record the run's --trials: training on to "
            f"{DEFAULT_TRIALS} (--trials N chooses)",
            file=sys.stderr,
        )
        return DEFAULT_TRIALS
    return int(run.trials)


def run(args: argparse.Namespace) -> int:
    from trc.experiment.run.evaluation import evaluate, record
    from trc.experiment.run.files import prepare_run_dir
    from trc.experiment.run.lock import run_lock
    from trc.experiment.run.training import train

    world = load_world(args.world)
    where = run_dir(args)
    recorded = recorded_run(where) if args.resume else None  # what its checkpoint says, read once
    args.trials = run_trials(args, where, recorded)  # a resumed run goes on to its own length
    run_sim = recorded.sim if recorded is not None else None  # a resumed run's physics, unless asked
    cfg = train_config_of(args, run_sim, seed=args.seed, max_aborted=args.max_aborted)
    out = prepare_run_dir(where)
    if recorded is not None:  # a resumed run goes on with its own bias and physics
        if args.bias is None and args.map is None:  # (--map alone asks for the map bias with it)
            cfg = dataclasses.replace(cfg, bias=recorded.bias)
        if args.learner == "{}":  # and its own learner's settings, where --learner says none
            cfg = dataclasses.replace(cfg, learner=run_learner(recorded, cfg.learner))
    factory = robot_factory(args, gui=args.gui, sim=cfg.sim)
    with run_lock(out):  # held over the trials, the evaluation and the figures
        result = train(
            world, out, cfg, factory, resume=bool(args.resume), progress=None if args.json else sys.stderr
        )
        runs = evaluate(world, result.learner, factory, cfg, home_only=args.no_figures)
        figs = {} if args.no_figures else figures(world, result, runs)
    rows = result.rows
    ok = [r for r in rows if r.outcome == "goal"]
    greedy = record(runs[0].start, runs[0].pose, runs[0].greedy, world)
    bias = record(runs[0].start, runs[0].pose, runs[0].bias, world)
    summary = {
        "out": str(out),
        "trials": len(rows),
        "successes": len(ok),
        "first_success": ok[0].trial if ok else None,
        "neurons": rows[-1].neurons if rows else 0,
        "shortest_path_m": greedy["shortest_path_m"],
        "greedy": {
            k: greedy[k] for k in ("outcome", "path_length_m", "path_efficiency", "total_reinforcement")
        },
        "bias": {k: bias[k] for k in ("outcome", "path_length_m", "path_efficiency", "total_reinforcement")},
        "figures": figs,
    }
    if args.json:
        print_json(summary)
        return 0
    print(
        f"{len(ok)}/{len(rows)} trials reached the goal (first: {summary['first_success']}); "
        f"{summary['neurons']} neurons; results in {out}"
    )
    print(
        f"greedy from home: {greedy['outcome']}, {metres(greedy['path_length_m']).strip()}, efficiency "
        f"{fmt_efficiency(greedy['path_efficiency'])}; the bias alone: {bias['outcome']}, "
        f"{metres(bias['path_length_m']).strip()}, efficiency {fmt_efficiency(bias['path_efficiency'])}; "
        f"shortest path {fmt_length(summary['shortest_path_m'])}"
    )
    for name, path in figs.items():
        print(f"  {name}: {path}")
    return 0
