"""What the subcommands print: one JSON value (``--json``), or figures as text."""

from __future__ import annotations

import json
import sys
from typing import Any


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
