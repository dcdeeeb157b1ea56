"""The argument groups the subcommands share (the world, a sweep's seeds and where its runs
execute, the learner, the bias, ``--json``) and their checks, each written once."""

from __future__ import annotations

import argparse
import contextlib
import os
from collections.abc import Iterator
from enum import StrEnum
from pathlib import Path
from typing import Any

from hal import DEFAULT_WORLD


def add_world_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--world",
        default=str(DEFAULT_WORLD),
        help="world file (TOML), or a shipped world's name: paper (default), open, shortcut, bias_trap, "
        "suite/suite_04_u_trap, ...",
    )


def add_worlds_argument(parser: argparse.ArgumentParser, flag: str, help: str) -> None:
    """``flag DIR|FILE ...``: world files, or directories of them (``trc.cli.worlds.world_files``)."""
    parser.add_argument(flag, nargs="+", type=Path, required=True, metavar="DIR|FILE", help=help)


def add_seed_arguments(parser: argparse.ArgumentParser, seeds: int, per: str) -> None:
    """``--seeds K`` (default ``seeds``), ``--first-seed N`` and ``--trials N`` of a sweep."""
    parser.add_argument("--seeds", type=int, default=seeds, help=f"seeds {per} (default {seeds})")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="seeds FIRST..FIRST+K-1, e.g. held-out ones (default 0)"
    )
    parser.add_argument("--trials", type=int, default=50, help="trials (episodes) per run (default 50)")


def check_seed_arguments(args: argparse.Namespace, command: str) -> None:
    """``--seeds`` at least 1 and ``--first-seed`` at least 0; a one-line ``ValueError`` otherwise."""
    if args.seeds < 1:
        raise ValueError(f"{command}: --seeds: expected >= 1, got {args.seeds}")
    if args.first_seed < 0:
        raise ValueError(f"{command}: --first-seed: expected >= 0, got {args.first_seed}")


def add_place_arguments(parser: argparse.ArgumentParser, help: str) -> None:
    """``--world`` and ``--pose X Y HEADING_DEG`` in it (``help``: the pose's)."""
    add_world_argument(parser)
    parser.add_argument("--pose", nargs=3, type=float, metavar=("X", "Y", "HEADING_DEG"), help=help)


def add_learner_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--learner",
        default="{}",
        metavar="JSON",
        help="a preset ('paper': the paper's search; 'detour': for worlds the bias cannot pass) "
        "or LearnerConfig fields changed from the defaults, "
        'e.g. \'{"exploration": "correlated"}\' or \'{"preset": "paper", "anneal": "success"}\'',
    )


def add_bias_argument(parser: argparse.ArgumentParser) -> None:
    """``--bias fuzzy|map`` (default map; a resumed run's own) and ``--map JSON``."""
    parser.add_argument(
        "--bias",
        choices=("fuzzy", "map"),
        default=None,
        help="the bias component: map (the default: the paper's fuzzy rules, their goal input from a "
        "path planned on the robot's own sonar map) or fuzzy (the paper's; with --learner paper, "
        "the paper's method); a resumed run keeps its own",
    )
    add_map_argument(parser)


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    """``--map JSON``: the map bias's settings changed from the defaults."""
    parser.add_argument(
        "--map",
        default=None,
        metavar="JSON",
        help="for a bias on the map: MapConfig fields changed from the defaults (docs/map.md), "
        'e.g. \'{"least_clearance_m": 0.3}\'',
    )


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--workers N``, ``--executor local|ray`` and ``--address ADDR``
    (``trc.experiment.sweep.executor.make_executor``)."""
    group = parser.add_argument_group("where the runs execute")
    group.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: cores)")
    group.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local: processes on this machine (default, --workers of them); ray: tasks on a Ray "
        'cluster (in trc\'s directory: pip install ".[cluster]")',
    )
    group.add_argument(
        "--address",
        metavar="ADDR",
        help="with --executor ray: 'auto' (the cluster 'ray start --head' runs here) or "
        "ray://HOST:10001; default: a Ray instance started on this machine for the run",
    )
    group.add_argument(
        "--keep-runs",
        action="store_true",
        help="with --executor ray: bring each run directory back into OUT with its record (default: "
        "it stays on the node that ran it, and the record's run_dir says where)",
    )


@contextlib.contextmanager
def executor_of(args: argparse.Namespace) -> Iterator[Any]:
    """The executor ``--executor``, ``--workers`` and ``--address`` ask for, left (a Ray cluster)
    or stopped (a Ray instance started for the run) at the end, however it ends."""
    from trc.experiment.sweep.executor import make_executor

    executor = make_executor(args.executor, args.workers, args.address)
    try:
        yield executor
    finally:
        shutdown = getattr(executor, "shutdown", None)
        if shutdown is not None:
            with contextlib.suppress(Exception):
                shutdown()


def output_directory(path: Path, option: str = "--out") -> Path:
    """``path`` as an output directory (it may not exist yet): a one-line ``ValueError`` where
    it is a file, or a symbolic link that loops or points at a file."""
    try:
        resolved = path.resolve(strict=False)
    except (RuntimeError, OSError) as exc:  # a loop of symbolic links: RuntimeError before Python 3.13
        raise ValueError(f"{path}: {option}: cannot be followed ({exc}); expected a directory") from None
    if path.is_symlink() and not path.exists():
        raise ValueError(f"{path}: {option}: a symbolic link to nothing ({resolved}); expected a directory")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{path}: {option}: expected a directory, got a file")
    return path


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON value on stdout")


def add_sweep_output(parser: argparse.ArgumentParser, out: str) -> None:
    """The end of a sweep's arguments: ``--out`` (default ``out``), where its runs execute
    (``add_executor_arguments``) and ``--json``."""
    parser.add_argument("--out", type=Path, default=Path(out), help="output directory")
    add_executor_arguments(parser)
    add_json_argument(parser)


def add_choice_argument(
    group: Any, flag: str, choices: type[StrEnum], default: StrEnum | None, help: str
) -> None:
    """``flag`` taking one of the string enum ``choices`` (``default``: one of them or ``None``)."""

    def choice(text: str) -> StrEnum:
        try:
            return choices(text)
        except ValueError:
            names = ", ".join(str(c) for c in choices)
            raise argparse.ArgumentTypeError(f"expected one of {names}, got {text!r}") from None

    choice.__name__ = choices.__name__
    group.add_argument(flag, type=choice, choices=list(choices), default=default, help=help)
