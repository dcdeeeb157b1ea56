"""The ``trc`` command line: one console script, one module per subcommand.

Each subcommand module has ``register(subparsers)`` and a ``run(args) -> int`` behind it; the
work itself is a plain function the tests call too. Errors print one line ``error: ...`` and
exit with status 2; ``--debug`` (before or after the subcommand) shows the traceback instead.
An error no check foresaw prints ``error: internal error: ...`` (and exits with status 3): that
is a defect of trc, and ``--debug`` shows where it happened. The argument groups the subcommands
share are in ``arguments``, what they print in ``output``; choosing the robot in ``backends``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from hal import HalError
from trc.cli.limits import check_amounts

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


class _Terminate:
    """The SIGTERM handler of one command: it raises ``Terminated``, except while a ``Terminated``
    unwinds already. A second SIGTERM (GNU ``timeout`` signals the process, then its group)
    arrives while the first one's stops the command: raised again, it would cut short the
    stopping of a sweep's workers, or the message, and end in a traceback; the command is
    stopping, so it is let pass. Once the command has ended (``armed`` false), none raises. A
    process forked from this one before it set a handler of its own ends as SIGTERM's default
    would have it, without a traceback."""

    def __init__(self) -> None:
        self.armed = True
        self.pid = os.getpid()

    def __call__(self, signum: int, frame: Any) -> None:
        if os.getpid() != self.pid:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if self.armed and not _stopping():
            raise Terminated


def _stopping() -> bool:
    """Whether a ``Terminated`` is being handled (an ``except`` or ``finally`` it runs, or an
    exception raised while it does)."""
    exc, seen = sys.exc_info()[1], 0
    while exc is not None and seen < 100:
        if isinstance(exc, Terminated):
            return True
        exc, seen = exc.__context__, seen + 1
    return False


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    terminate = _Terminate()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, terminate)
    try:
        try:
            return _run(args)
        finally:
            terminate.armed = False  # a SIGTERM from here on no longer interrupts
    except Terminated:  # raised anywhere up to there, in the reporting of an error too
        print("error: terminated (SIGTERM)", file=sys.stderr)
        return 143
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    """The subcommand, its errors reported as one line (``--debug``: raised)."""
    try:
        check_amounts(args)
        return int(args.func(args))
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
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


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
