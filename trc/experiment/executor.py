"""Where the runs of a sweep execute: local processes by default, or a Ray cluster.

An executor maps a picklable function over picklable jobs and returns the results in the jobs'
order, whatever order they finished in, so a table does not depend on which executor ran it.
``done(k, result)`` is called in this process as each job ``k`` finishes (in the order they
finish), for callers that write results as they come so that an interrupted sweep resumes.

``RayExecutor`` (the optional extra ``cluster``) sends every job to a Ray cluster: a local one
started on the spot, or one that ``ray start --head`` runs (``address="auto"``, or a Ray client
address ``ray://HOST:10001``). Every node needs trc installed, and the world files and run
directories at the same paths as here (a shared filesystem, or the same checkout), since a job
reads its world and writes its run where it runs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol, TypeVar

from trc.experiment.progress import Progress

J = TypeVar("J")
R = TypeVar("R")

ROOT = Path(__file__).resolve().parents[2]  # the directory holding the trc and hal packages


class ExecutorKind(StrEnum):
    """Names of the executors (``--executor``)."""

    LOCAL = "local"
    RAY = "ray"


class Executor(Protocol):
    """Runs ``fn`` on every job; results in the jobs' order."""

    def map(
        self,
        fn: Callable[[Any], R],
        jobs: Sequence[Any],
        progress: Progress | None = None,
        label: Any = None,
        done: Callable[[int, R], None] | None = None,
    ) -> list[R]: ...


def _note(label: Callable[[Any], str] | None, job: Any) -> str:
    return label(job) if label is not None else ""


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
        done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        if self.workers == 1 or len(jobs) <= 1:
            results = []
            for k, job in enumerate(jobs):
                results.append(fn(job))
                if done is not None:
                    done(k, results[-1])
                if progress is not None:
                    progress.update(_note(label, job))
            return results
        out: list[Any] = [None] * len(jobs)
        failed: BaseException | None = None  # the first job that failed: raised once the others end
        with ProcessPoolExecutor(max_workers=min(self.workers, len(jobs))) as pool:
            futures = {pool.submit(fn, job): k for k, job in enumerate(jobs)}
            for future in as_completed(futures):
                k = futures[future]
                try:
                    out[k] = future.result()
                except Exception as exc:  # the other jobs run on; what they give is kept
                    failed = failed or exc
                    continue
                if done is not None:
                    done(k, out[k])
                if progress is not None:
                    progress.update(_note(label, jobs[k]))
        if failed is not None:
            raise failed
        return out


class RayExecutor:
    """Jobs as Ray tasks, one CPU each (``pip install -e ".[cluster]"``).

    Args:
        address: ``None`` starts a Ray instance on this machine (``num_cpus`` of them, default
            all); ``"auto"`` joins the cluster ``ray start`` runs here; ``"ray://HOST:10001"`` a
            remote one through Ray's client.
        num_cpus: CPUs of a local instance (ignored when joining a cluster).

    The workers' ``PYTHONPATH`` starts with the directory of this trc, so they import the same
    code as this process (on a node without it, the trc installed there).
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError(
                '--executor ray: expected Ray to be installed (pip install -e ".[cluster]")'
            ) from None
        self._ray = ray
        self.address = address
        if not ray.is_initialized():
            path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
            kwargs: dict[str, Any] = {
                "runtime_env": {"env_vars": {"PYTHONPATH": path}},
                "include_dashboard": False,
                "log_to_driver": True,
            }
            if address is None:
                kwargs["num_cpus"] = num_cpus
            ray.init(address=address, **kwargs)

    def map(
        self,
        fn: Callable[[J], R],
        jobs: Sequence[J],
        progress: Progress | None = None,
        label: Callable[[J], str] | None = None,
        done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        ray = self._ray
        task = ray.remote(num_cpus=1, max_retries=0)(fn)
        refs = [task.remote(job) for job in jobs]
        index = {ref: k for k, ref in enumerate(refs)}
        out: list[Any] = [None] * len(jobs)
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                k = index[ref]
                out[k] = ray.get(ref)
                if done is not None:
                    done(k, out[k])
                if progress is not None:
                    progress.update(_note(label, jobs[k]))
        return out

    def shutdown(self) -> None:
        """Leave the cluster (a local instance stops)."""
        self._ray.shutdown()


def make_executor(
    kind: str | ExecutorKind, workers: int | None = None, address: str | None = None
) -> Executor:
    """The executor ``--executor`` names: ``local`` (``workers`` processes) or ``ray`` (``address``)."""
    try:
        kind = ExecutorKind(kind)
    except ValueError:
        raise ValueError(f"--executor: expected one of {', '.join(ExecutorKind)}, got {kind!r}") from None
    if kind is ExecutorKind.RAY:
        return RayExecutor(address)
    if address is not None:
        raise ValueError("--address: expected only with --executor ray")
    return LocalExecutor(workers)
