"""Where a sweep's run directory is written: beside the driver, or on the node that ran the job.

A job of ``trc reproduce``, ``trc benchmark`` or ``trc compare`` carries its world (the validated
``World``, not a path to read) and its settings, and returns its record to the driver, which
writes the tables. Its run directory (``trials.csv``, the checkpoint, the trajectories) is
written where the driver asked (``RunPlace.path``) when the worker shares the driver's files
(local processes). On a cluster it is written on the node that ran the job, in a directory of
the node's own named after ``path``, so that a job run there again resumes it; with ``keep`` it
comes back with the result as a compressed archive, which the driver unpacks at ``path``;
without, it stays on the node and the record's ``run_dir`` says where.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import shutil
import socket
import tarfile
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

NODE_RUNS = "trc-runs"  # the directory under a node's temporary directory that holds its runs


@dataclass(frozen=True)
class RunPlace:
    """Where one job's run directory goes."""

    path: str  # the run directory as the driver names it (absolute)
    shared: bool = True  # the worker sees the driver's files: it writes at ``path`` itself
    keep: bool = True  # not shared: send the run directory back with the result
    start: bytes | None = None  # not shared: the run directory the driver has there, to go on from

    @classmethod
    def at(cls, path: Path, shared: bool, keep: bool) -> RunPlace:
        """The place of the run directory ``path``; where the worker does not share the driver's
        files and the driver has a run there already, it goes with the job (``start``), so the
        job resumes it, or refuses it, as it would here."""
        path = path.resolve()
        start = None
        if not shared and (path / "learner.json").exists():
            start = _pack(path)
        return cls(str(path), shared, keep, start)

    def node_path(self) -> Path:
        """The run directory on a node that does not share the driver's files."""
        key = hashlib.sha256(self.path.encode()).hexdigest()[:16]
        return Path(tempfile.gettempdir()) / NODE_RUNS / f"{Path(self.path).name}-{key}"

    @contextlib.contextmanager
    def directory(self) -> Iterator[Path]:
        """The directory the job trains in, for the length of the job (on a node, with the
        driver's run there where it sent one)."""
        if self.shared:
            yield Path(self.path)
            return
        node = self.node_path()
        if self.start is not None:
            unpack(self.start, node)
        yield node

    def where(self, directory: Path) -> dict[str, Any]:
        """The record's ``run_dir``: the host and the path the run directory is on."""
        if self.shared or self.keep:
            return {"host": "driver", "path": self.path}
        return {"host": socket.gethostname(), "path": str(directory)}

    def pack(self, directory: Path) -> bytes | None:
        """The run directory as a ``.tar.gz`` to send back (``None`` where it stays put); the
        node's copy is removed once packed."""
        if self.shared or not self.keep:
            return None
        archive = _pack(directory)
        shutil.rmtree(directory, ignore_errors=True)
        return archive


def _pack(directory: Path) -> bytes:
    """The files of ``directory`` as a ``.tar.gz`` (temporary and lock files left out)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for path in sorted(directory.rglob("*")):
            if path.is_file() and not path.name.startswith("."):
                tar.add(path, arcname=str(path.relative_to(directory)), recursive=False)
    return buf.getvalue()


def unpack(archive: bytes, path: str | Path) -> Path:
    """Put a run directory that came back as ``archive`` at ``path``, replacing what was there:
    unpacked beside it first, then renamed into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
            tar.extractall(tmp, filter="data")
        if path.exists():
            old = path.with_name(f".{path.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path


def relative_run_dirs(records: list[dict[str, Any]], base: Path) -> list[dict[str, Any]]:
    """The records as a table's JSON keeps them: a run directory on the driver below ``base``
    (the working directory, a checkout) named relative to it, so that the file means the same on
    another machine; any other left as it is."""
    root = base.resolve()
    out = []
    for r in records:
        where = r.get("run_dir")
        if isinstance(where, dict) and where.get("host") == "driver":
            path = Path(str(where.get("path", "")))
            if path.is_absolute() and path.is_relative_to(root):
                r = {**r, "run_dir": {**where, "path": path.relative_to(root).as_posix()}}
        out.append(r)
    return out
