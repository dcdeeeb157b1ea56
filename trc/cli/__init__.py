"""The ``trc`` command line: one console script, one module per subcommand.

Each subcommand module has ``register(subparsers)`` and a ``run(args) -> int`` behind it; the
work itself is a plain function the tests call too. Errors print one line ``error: ...`` and
exit with status 2; ``--debug`` (before or after the subcommand) shows the traceback instead.
An error no check foresaw prints ``error: internal error: ...`` (and exits with status 3): that
is a defect of trc, and ``--debug`` shows where it happened.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from hal import DEFAULT_WORLD, HalError

SUBCOMMANDS = (
    "sense",
    "drive",
    "show",
    "bias",
    "train",
    "evaluate",
    "reproduce",
    "benchmark",
    "compare",
    "mock-controller",
    "replay",
    "bench",
    "worlds",
)


def add_world_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--world",
        default=str(DEFAULT_WORLD),
        help="world file (TOML), or a shipped world's name: paper (default), open, shortcut, bias_trap, "
        "suite/suite_04_u_trap, ...",
    )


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


def add_pose_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """``--pose X Y HEADING_DEG``."""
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
    parser.add_argument(
        "--bias",
        choices=("fuzzy", "map"),
        default=None,
        help="the bias component: fuzzy (the paper's, default; a resumed run's own) or map (its goal "
        "input from a path planned on the robot's own sonar map)",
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
        'cluster (pip install -e ".[cluster]")',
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


def metres(value: float | None) -> str:
    """A length [m] in 8 columns, or a dash where the robot has no truth to measure it (over CAN)."""
    return f"{'-':>6}  " if value is None else f"{value:6.2f} m"


def print_json(value: Any) -> None:
    """``value`` as strict JSON (a NaN or infinity is an error, not an invalid ``NaN`` token)."""
    json.dump(value, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def fmt_efficiency(value: float | None) -> str:
    """A path efficiency for text output: ``-`` where the run did not reach the goal."""
    return "-" if value is None else f"{value:.2f}"


def fmt_length(value: float | None) -> str:
    """A path length [m] for text output: ``none`` where no path exists."""
    return "none" if value is None else f"{value:.2f} m"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trc", description="Learning by Biasing on a simulated or real TRC mobile robot."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"trc.cli.{name.replace('-', '_')}").register(sub)
    for command in sub.choices.values():  # --debug after the subcommand too; SUPPRESS keeps the first
        command.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks on errors"
        )
    return parser


class Terminated(BaseException):
    """SIGTERM arrived: the command stops as on Ctrl-C (a sweep ends its workers), status 143."""


def _terminate(signum: int, frame: Any) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("error: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except (HalError, ValueError, OSError) as exc:
        if args.debug:
            raise
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"error: internal error: {type(exc).__name__}: {_one_line(exc)} (--debug shows the traceback)",
            file=sys.stderr,
        )
        return 3
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
