"""Progress of long jobs: a tqdm bar on a terminal, plain lines in a log."""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import Self, TextIO

from tqdm import tqdm


class Progress:
    """A bar over ``total`` steps: tqdm where ``stream`` is a terminal, else one line per step.

    ``stream=None`` writes nothing (for tests and ``--json``).
    """

    def __init__(self, total: int, desc: str, stream: TextIO | None = sys.stderr) -> None:
        self.total, self.desc, self.stream = total, desc, stream
        self.done = 0
        self._start = time.monotonic()
        self._bar: tqdm | None = None
        if stream is not None and stream.isatty():
            self._bar = tqdm(total=total, desc=desc, file=stream, dynamic_ncols=True, leave=True)

    def step(self, note: str = "") -> None:
        """One step done; ``note`` says what it was."""
        self.done += 1
        if self._bar is not None:
            self._bar.set_postfix_str(note, refresh=False)
            self._bar.update(1)
        elif self.stream is not None:
            elapsed = time.monotonic() - self._start
            self.stream.write(
                f"{self.desc} {self.done}/{self.total} ({elapsed:.0f} s){': ' + note if note else ''}\n"
            )
            self.stream.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
