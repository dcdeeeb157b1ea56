"""Progress over a known number of units (trials of a run, runs of a benchmark).

On a terminal, tqdm's bar with a status after it; when the stream is a file or a pipe, one
plain line per unit, so logs hold no carriage returns::

    with Progress(total=50, unit="trial", desc="paper") as bar:
        for n in range(50):
            ...
            bar.update(f"goal  R = -25.3")
"""

from __future__ import annotations

import sys
from typing import Self, TextIO

from tqdm import tqdm


class Progress:
    """A progress report over ``total`` units, ``initial`` of them done already.

    Args:
        total: units in all.
        unit: what one unit is called ("trial", "run").
        desc: what is being done, before the bar or at the start of each line.
        initial: units already done (a resumed run), shown as done.
        stream: where to write; default ``sys.stderr``.
    """

    def __init__(
        self, total: int, unit: str, desc: str = "", initial: int = 0, stream: TextIO | None = None
    ) -> None:
        self.total, self.unit, self.desc = total, unit, desc
        self.done = initial
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self._bar: tqdm | None = None
        if isatty is not None and isatty():
            self._bar = tqdm(
                total=total,
                initial=initial,
                unit=unit,
                desc=desc or None,
                file=self.stream,
                dynamic_ncols=True,
                leave=True,
            )

    def update(self, status: str = "", n: int = 1) -> None:
        """``n`` more units done; ``status`` tells how the last one went."""
        self.done += n
        if self._bar is not None:
            self._bar.set_postfix_str(status, refresh=False)
            self._bar.update(n)
            return
        width = len(str(self.total))
        head = f"{self.desc}: " if self.desc else ""
        self.stream.write(f"{head}{self.unit} {self.done:>{width}}/{self.total}  {status}".rstrip() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
