"""``trc replay``: a recorded run's sensor frames through the estimator; the estimated path."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from trc.cli.arguments import add_json_argument
from trc.cli.output import print_json


def register(sub: Any) -> None:
    parser = sub.add_parser("replay", help="estimate the path of a recorded CAN log (--can-log)")
    parser.add_argument("file", type=Path, help="a CAN log: .asc, .blf or candump .log")
    add_json_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from trc.experiment.replay import read_log, replay

    log = read_log(args.file)
    log.check()
    if log.skipped:
        print(f"note: {args.file}: {log.skipped} damaged lines skipped", file=sys.stderr)
    notes: list[str] = []
    try:
        path = replay(log.messages, notes=notes)
    except ValueError as exc:
        raise ValueError(f"{args.file}: {exc}") from None
    for note in notes:
        print(f"note: {args.file}: {note}", file=sys.stderr)
    if args.json:
        print_json(path)
        return 0
    for p in path:
        print(
            f"trial {p['trial']:3d}  t = {p['stamp']:8.2f} s  x = {p['x']:6.3f} m  y = {p['y']:6.3f} m  "
            f"heading {p['heading_deg']:7.1f} deg{'  bumped' if p['bumped'] else ''}"
        )
    connections = len({p["connection"] for p in path})
    print(
        f"{len(path)} control periods in {len({p['trial'] for p in path})} trials"
        + (f", of {connections} host connections" if connections > 1 else "")
    )
    return 0
