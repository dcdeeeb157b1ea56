"""Where the runs of a sweep execute: local processes by default, or a Ray cluster.

An executor maps a picklable function over picklable jobs and returns the results in the jobs'
order, whatever order they finished in, so a table does not depend on which executor ran it.
``done(k, result)`` is called in this process as each job ``k`` finishes (in the order they
finish), for callers that write results as they come so that an interrupted sweep resumes.

``RayExecutor`` (the optional extra ``cluster``) sends every job to a Ray cluster: a local one
started on the spot, or one that ``ray start --head`` runs (``address="auto"``, or a Ray client
address ``ray://HOST:10001``). Every node needs trc installed; nothing else of this machine's
files: a job carries its world and its settings, and its record (and, where asked, its run
directory) comes back to the driver (``trc.experiment.sweep.placement``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from enum import StrEnum
from pathlib import Path
from typing import Any, TypeVar

from trc.experiment.progress import Progress

J = TypeVar("J")
R = TypeVar("R")

ROOT = Path(__file__).resolve().parents[3]  # the directory holding the trc and hal packages


class ExecutorKind(StrEnum):
    """Names of the executors (``--executor``)."""

    LOCAL = "local"
    RAY = "ray"


def _note(label: Callable[[Any], str] | None, job: Any) -> str:
    return label(job) if label is not None else ""


class Executor:
    """Runs ``fn`` on every job; results in the jobs' order. What every executor does around
    running the jobs is written once here (python-can's ``BusABC`` manner): the results in the
    jobs' order, ``done`` and the progress bar as each job ends, the first job's failure raised
    once the others have ended. Subclasses run the jobs (``_run``).

    ``shares_files``: whether the jobs run where the driver's files are (so a job may write its
    run directory where the driver names it; ``trc.experiment.sweep.placement``).
    """

    shares_files: bool

    def map(
        self,
        fn: Callable[[J], R],
        jobs: Sequence[J],
        progress: Progress | None = None,
        label: Callable[[J], str] | None = None,
        done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        out: list[Any] = [None] * len(jobs)

        def finished(k: int, result: R) -> None:
            out[k] = result
            if done is not None:
                done(k, result)
            if progress is not None:
                progress.update(_note(label, jobs[k]))

        failed = self._run(fn, jobs, finished)
        if failed is not None:
            raise failed
        return out

    def _run(
        self, fn: Callable[[J], R], jobs: Sequence[J], finished: Callable[[int, R], None]
    ) -> Exception | None:
        """Run ``fn`` on every job, calling ``finished(k, result)`` in this process as job ``k``
        ends; the first job's failure (or ``None``), once every job has ended."""
        raise NotImplementedError


class LocalExecutor(Executor):
    """Processes on this machine (``workers``: default the cores); one worker runs in-process."""

    shares_files = True

    def __init__(
        self,
        workers: int | None = None,
        initializer: Callable[..., object] | None = None,
        initargs: tuple[Any, ...] = (),
    ) -> None:
        workers = workers if workers is not None else (os.cpu_count() or 1)
        if workers < 1:
            raise ValueError(f"--workers: expected >= 1, got {workers}")
        self.workers = workers
        self.initializer, self.initargs = initializer, initargs  # run in each worker process first

    def _run(
        self, fn: Callable[[J], R], jobs: Sequence[J], finished: Callable[[int, R], None]
    ) -> Exception | None:
        if self.workers == 1 or len(jobs) <= 1:
            for k, job in enumerate(jobs):
                finished(k, fn(job))
            return None
        failed: Exception | None = None  # the first job that failed: raised once the others end
        pool_size = min(self.workers, len(jobs))
        pool = ProcessPoolExecutor(
            pool_size, initializer=_start_worker, initargs=(self.initializer, self.initargs)
        )
        try:
            with _sigterm_held():  # the workers start (are forked) here
                futures = {pool.submit(fn, job): k for k, job in enumerate(jobs)}
            for future in as_completed(futures):
                try:
                    result = future.result()
                except Exception as exc:  # the other jobs run on; what they give is kept
                    failed = failed or exc
                    continue
                finished(futures[future], result)
        except BaseException:  # Ctrl-C or SIGTERM (trc.cli): the queued jobs are not run, the running stopped
            _stop(pool)
            raise
        pool.shutdown(wait=True)
        return failed


@contextlib.contextmanager
def _sigterm_held() -> Iterator[None]:
    """A SIGTERM held back while the pool forks its workers, and given to this process's handler
    on leaving. Arriving during a fork, the handler (trc.cli's) would run in the fork's own hooks
    (logging's lock release), where the exception it raises is printed and dropped: the sweep
    would run on. Only the main thread handles signals; elsewhere nothing is held."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[int] = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: arrived.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if arrived:
            signal.raise_signal(signal.SIGTERM)


def _start_worker(initializer: Callable[..., object] | None, initargs: tuple[Any, ...]) -> None:
    """A worker process's start: Ctrl-C is the driver's to handle (it stops the workers), and
    SIGTERM ends a worker at once, whatever handler it inherited from the driver."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if initializer is not None:
        initializer(*initargs)


def _stop(pool: ProcessPoolExecutor, grace_s: float = 2.0) -> None:
    """Drop ``pool``'s queued jobs and end its workers: SIGTERM, then SIGKILL after ``grace_s``;
    then wait (up to ``grace_s``) for the pool's manager thread to close its pipes. Left running,
    it could close its wake-up pipe while the interpreter's exit hook writes to it (CPython 3.11
    takes no lock there), and the exit would end in ``OSError: [Errno 9] Bad file descriptor``."""
    processes = list(getattr(pool, "_processes", {}).values())  # the executor keeps no public list
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.terminate()
    deadline = time.monotonic() + grace_s
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
    if manager is not None:
        with contextlib.suppress(RuntimeError):  # made but not yet started: nothing to wait for
            manager.join(grace_s)


class RayExecutor(Executor):
    """Jobs as Ray tasks, one CPU each (in trc's directory: ``pip install ".[cluster]"``).

    Args:
        address: ``None`` starts a Ray instance on this machine (``num_cpus`` of them, default
            all); ``"auto"`` joins the cluster ``ray start`` runs here; ``"ray://HOST:10001"`` a
            remote one through Ray's client.
        num_cpus: CPUs of a local instance (ignored when joining a cluster).

    Where this process has initialized Ray already, the executor joins that cluster (and leaves
    it running on ``shutdown``); an address given then must be that cluster's (``HOST:PORT`` of
    its GCS), else it is refused in one line.

    The workers' ``PYTHONPATH`` starts with the directory of this trc, so they import the same
    code as this process (on a node without it, the trc installed there).
    """

    shares_files = False  # a job's node may be another machine: run directories come back to the driver

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError(
                '--executor ray: expected Ray to be installed (in trc\'s directory: pip install ".[cluster]")'
            ) from None
        self._ray = ray
        self.address = address
        if address not in (None, "auto", "local"):
            probe_address(address)  # one that does not answer is an error, joined to another or not
        self.started = not ray.is_initialized()  # this executor joined (or started) the cluster
        if not self.started and address not in (None, "auto", "local"):
            joined = _joined_address(ray)
            if address != joined:
                raise ValueError(
                    f"--address {address}: this process has joined another Ray cluster already "
                    f"({joined or 'its address unknown'}); give that address, or none"
                )
        if self.started:
            path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
            kwargs: dict[str, Any] = {
                "runtime_env": {"env_vars": {"PYTHONPATH": path}},
                "include_dashboard": False,
                "log_to_driver": True,
            }
            if address is None:
                kwargs["num_cpus"] = num_cpus
            # a job cancelled on Ctrl-C is not an error to report, nor a result left unread
            os.environ.setdefault("RAY_IGNORE_UNHANDLED_ERRORS", "1")
            try:
                ray.init(address=address, **kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                raise ValueError(f"--address {address}: cannot join the Ray cluster: {first}") from None

    def _run(
        self, fn: Callable[[J], R], jobs: Sequence[J], finished: Callable[[int, R], None]
    ) -> Exception | None:
        ray = self._ray
        task = ray.remote(num_cpus=1, max_retries=0)(fn)
        refs = [task.remote(job) for job in jobs]
        index = {ref: k for k, ref in enumerate(refs)}
        failed: Exception | None = None  # the first job that failed: raised once the others end
        pending = list(refs)
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayTaskError as exc:  # the job's own error, not Ray's report of it
                        cause = getattr(exc, "cause", None)
                        failed = failed or (cause if isinstance(cause, Exception) else _plain_error(exc))
                        continue
                    except ray.exceptions.RayError as exc:  # a worker died, a node was lost, ...
                        failed = failed or _plain_error(exc)
                        continue
                    finished(index[ref], result)
        except BaseException:  # Ctrl-C or SIGTERM (trc.cli): the jobs not yet finished are cancelled
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise
        return failed

    def shutdown(self) -> None:
        """Leave the cluster this executor joined (a local instance it started stops); one that
        was joined before it is left as it was."""
        if self.started:
            self._ray.shutdown()


def _joined_address(ray: Any) -> str | None:
    """The GCS address (``HOST:PORT``) of the Ray cluster this process has joined, if Ray says."""
    try:
        return str(ray.get_runtime_context().gcs_address)
    except Exception:  # a client connection, or a Ray that does not tell
        return None


def _plain_error(exc: BaseException) -> RuntimeError:
    """A Ray error as one plain line: its first line, without the terminal's colour codes."""
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc)).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    return RuntimeError(f"a Ray job failed: {first}")


def probe_address(address: str, timeout_s: float = 5.0) -> None:
    """Check that something listens at a Ray address (``HOST:PORT`` or ``ray://HOST:PORT``)
    before Ray is asked to join it, since Ray retries an address nothing answers for minutes; a
    one-line ``ValueError`` otherwise."""
    import socket
    from urllib.parse import urlsplit

    text = address if "://" in address else f"ray://{address}"
    try:
        parts = urlsplit(text)
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if parts.scheme != "ray" or not host or port is None:
        raise ValueError(f"--address: expected 'auto', HOST:PORT or ray://HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ValueError(f"--address {address}: no Ray cluster answers at {host}:{port} ({reason})") from None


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
