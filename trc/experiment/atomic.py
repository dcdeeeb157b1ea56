"""Atomic writes: a temporary file beside the target, then a rename, so nothing is half-written.

The temporary file is flushed to disk before the rename, and the directory after it, so that a
power cut keeps either the old file or the new one under the name, never an empty one or none;
a write that need not outlast a power cut (``durable=False``) is the rename alone, which a killed
process still leaves whole.
It is created with the mode a plain ``open`` gives (0666 less the umask, which the kernel
applies as it creates the file; ``tempfile.mkstemp`` creates 0600), so a result file is readable
by whoever could read the directory, and the umask is never read nor changed (changing it to
read it would race with other threads, the in-process mock controller's among them).
Temporary files are named ``.NAME.*`` beside ``NAME``; a process killed between creating and
renaming one leaves it behind, and ``remove_leftovers`` removes such files for the names it is
given.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from collections.abc import Iterable, Iterator
from pathlib import Path


def _create_beside(path: Path) -> Path:
    """A new empty file ``.NAME.XXXXXXXX.SUFFIX`` beside ``path``, mode 0666 less the umask."""
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}{path.suffix}")
        with contextlib.suppress(FileExistsError):  # a name taken: draw another
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
    raise FileExistsError(f"{path.parent}: no free temporary name beside {path.name}")


def fsync_directory(directory: Path) -> None:
    """Flush ``directory``'s entries to disk (a rename in it), where the system lets a directory
    be opened and synced: POSIX does, Windows does not, and some file systems refuse the sync."""
    if os.name != "posix":
        return
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # not readable by this process: the rename stands, unsynced
        return
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EBADF):
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path, durable: bool = True) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path`` in one rename (with
    ``durable``, flushed to disk before it, and the directory after it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_beside(path)
    try:
        yield tmp
        if durable:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
        if durable:
            fsync_directory(path.parent)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str | Path, text: str, durable: bool = True) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path, durable) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path, durable) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def remove_leftovers(directory: str | Path, names: Iterable[str]) -> list[Path]:
    """Remove the temporary files ``atomic_path`` left in ``directory`` for the file ``names``
    (globs allowed) when its process was killed; the paths removed."""
    directory = Path(directory)
    removed = []
    for name in names:
        for tmp in directory.glob(f".{name}.*"):
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
                removed.append(tmp)
    return removed
