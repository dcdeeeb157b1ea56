"""``trc train``: the paper's experiment, with its Figures 5-7."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hal import World, load_world
from trc.cli import add_json_argument, add_learner_argument, add_world_argument, print_json
from trc.cli.backends import add_backend_arguments, robot_factory


def register(sub: Any) -> None:
    parser = sub.add_parser("train", help="train the learner; trials.csv, checkpoint, Figures 5-7")
    add_world_argument(parser)
    parser.add_argument("--trials", type=int, default=50, help="trials in all (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    parser.add_argument("--out", type=Path, help="run directory (default runs/train)")
    parser.add_argument(
        "--no-bias", action="store_true", help="zero prototypes instead of the bias component"
    )
    parser.add_argument(
        "--resume",
        nargs="?",
        const=True,
        default=False,
        metavar="DIR",
        help="continue the run in --out (or in DIR, then without --out) from its checkpoint",
    )
    add_learner_argument(parser)
    parser.add_argument("--gui", action="store_true", help="watch in PyBullet's GUI, in real time")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    add_backend_arguments(parser)
    add_json_argument(parser)
    parser.set_defaults(func=run)


def figures(world: World, result: Any, factory: Any, cfg: Any) -> dict[str, str]:
    """Figures 5-7 of a finished run into ``DIR/figures`` (``cfg``: the run's ``TrainConfig``)."""
    from trc.experiment.figures import learning_figure, starts_figure, trajectory_figure
    from trc.experiment.training import evaluate

    runs = evaluate(world, result.learner, factory, cfg.trainer, cfg.bias)
    out = result.out / "figures"
    _, greedy_home, bias_home = runs[0]
    paths = {
        "trajectory": trajectory_figure(world, greedy_home, bias_home, out / "trajectory.png"),
        "learning": learning_figure(result.rows, out / "learning.png", f"{world.name}: network size and R"),
        "starts": starts_figure(world, [(n, g) for n, g, _ in runs], out / "starts.png"),
    }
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


def run(args: argparse.Namespace) -> int:
    from trc.experiment.runlock import run_lock
    from trc.experiment.training import TrainConfig, prepare_run_dir, train
    from trc.method.learner import learner_config

    world = load_world(args.world)
    cfg = TrainConfig(
        trials=args.trials, seed=args.seed, no_bias=args.no_bias, learner=learner_config(args.learner)
    )
    out = prepare_run_dir(run_dir(args))
    factory = robot_factory(args, gui=args.gui)
    with run_lock(out):  # held over the trials and the figures
        result = train(
            world, out, cfg, factory, resume=bool(args.resume), progress=None if args.json else sys.stderr
        )
        figs = {} if args.no_figures else figures(world, result, factory, cfg)
    rows = result.rows
    ok = [r for r in rows if r.outcome == "goal"]
    summary = {
        "out": str(out),
        "trials": len(rows),
        "successes": len(ok),
        "first_success": ok[0].trial if ok else None,
        "neurons": rows[-1].neurons if rows else 0,
        "figures": figs,
    }
    if args.json:
        print_json(summary)
        return 0
    print(
        f"{len(ok)}/{len(rows)} trials reached the goal (first: {summary['first_success']}); "
        f"{summary['neurons']} neurons; results in {out}"
    )
    for name, path in figs.items():
        print(f"  {name}: {path}")
    return 0
