"""One writer per run directory: an advisory lock held while a training run writes there.

The lock is ``fcntl.flock`` on ``DIR/.trc-train.lock``, which holds the writer's process id; the
kernel releases it when the process ends, however it ends, so a killed run leaves no stale
lock. Within one process the lock is re-entrant (``trc train`` holds it over the trials and
the figures, ``train`` over the trials).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

LOCK = ".trc-train.lock"

_held: dict[Path, tuple[int, int]] = {}  # resolved directory -> (file descriptor, depth)


class RunLockedError(OSError):
    """Another process writes into the run directory."""


@contextlib.contextmanager
def run_lock(directory: str | Path) -> Iterator[None]:
    """Hold the run directory's lock; ``RunLockedError`` at once if another process holds it."""
    directory = Path(directory)
    key = directory.resolve()
    if key in _held:
        fd, depth = _held[key]
        _held[key] = (fd, depth + 1)
        try:
            yield
        finally:
            fd, depth = _held[key]
            _held[key] = (fd, depth - 1)
        return
    path = directory / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
        os.close(fd)
        raise RunLockedError(f"{directory}: another trc train is writing here (pid {holder})") from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _held[key] = (fd, 1)
    try:
        yield
    finally:
        del _held[key]
        os.close(fd)  # releases the lock; the file stays, empty locks are harmless
