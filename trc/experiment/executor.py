"""Where the runs of a sweep execute: local processes by default.

An executor maps a picklable function over picklable jobs and returns the results in the jobs'
order, whatever order they finished in, so a table does not depend on which executor ran it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Protocol, TypeVar

from trc.experiment.progress import Progress

J = TypeVar("J")
R = TypeVar("R")


class Executor(Protocol):
    """Runs ``fn`` on every job; results in the jobs' order."""

    def map(
        self, fn: Callable[[Any], R], jobs: Sequence[Any], progress: Progress | None = None, label: Any = None
    ) -> list[R]: ...


class LocalExecutor:
    """Processes on this machine (``workers``: default the cores); one worker runs in-process."""

    def __init__(self, workers: int | None = None) -> None:
        workers = workers if workers is not None else (os.cpu_count() or 1)
        if workers < 1:
            raise ValueError(f"--workers: expected >= 1, got {workers}")
        self.workers = workers

    def map(
        self,
        fn: Callable[[J], R],
        jobs: Sequence[J],
        progress: Progress | None = None,
        label: Callable[[J], str] | None = None,
    ) -> list[R]:
        def note(job: J) -> str:
            return label(job) if label is not None else ""

        if self.workers == 1 or len(jobs) <= 1:
            results = []
            for job in jobs:
                results.append(fn(job))
                if progress is not None:
                    progress.update(note(job))
            return results
        out: list[Any] = [None] * len(jobs)
        with ProcessPoolExecutor(max_workers=min(self.workers, len(jobs))) as pool:
            futures = {pool.submit(fn, job): k for k, job in enumerate(jobs)}
            for future in as_completed(futures):
                k = futures[future]
                out[k] = future.result()
                if progress is not None:
                    progress.update(note(jobs[k]))
        return out
