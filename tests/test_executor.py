"""The executors: results in the jobs' order, and the same tables from local processes and Ray."""

from __future__ import annotations

import os
import shutil
import signal
import threading
import time
from pathlib import Path

import pytest

from hal import WORLDS_DIR
from trc.cli import main
from trc.experiment.sweep.benchmark import benchmark, markdown
from trc.experiment.sweep.executor import ROOT, LocalExecutor, make_executor
from trc.experiment.run.config import TrainConfig
from trc.method.trainer import TrainerConfig


def slow_square(job: tuple[int, float]) -> int:
    k, pause = job
    time.sleep(pause)
    return k * k


def test_local_results_come_in_the_jobs_order() -> None:
    finished: list[int] = []
    jobs = [(1, 0.3), (2, 0.0), (3, 0.1)]  # the first finishes last
    out = LocalExecutor(2).map(slow_square, jobs, done=lambda k, r: finished.append(k))
    assert out == [1, 4, 9] and sorted(finished) == [0, 1, 2] and finished[-1] == 0


def test_a_sigterm_while_the_workers_are_forked_is_held_back_till_after() -> None:
    """Its handler would run in the fork's own hooks, where what it raises is dropped."""
    from trc.experiment.sweep.executor import _sigterm_held

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are the main thread's")
    got: list[int] = []

    def handler(signum: int, frame: object) -> None:
        got.append(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with _sigterm_held():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
            assert got == []
        time.sleep(0.05)
        assert got == [signal.SIGTERM] and signal.getsignal(signal.SIGTERM) is handler
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_an_interrupted_map_ends_its_workers_and_the_pool_s_manager_thread(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Ctrl-C while the jobs run: the workers end, and so does the thread that manages them, so
    that the interpreter's exit finds its pipes closed (else a race ends it in EBADF). The
    thread is made slow to close them, as on a loaded machine."""
    from concurrent.futures import process

    close = process._ExecutorManagerThread.join_executor_internals

    def slow_close(self: object) -> None:
        time.sleep(0.5)
        close(self)  # type: ignore[arg-type]

    monkeypatch.setattr(process._ExecutorManagerThread, "join_executor_internals", slow_close)

    def interrupt(k: int, result: int) -> None:
        raise KeyboardInterrupt

    before = set(threading.enumerate())
    jobs = [(1, 0.0), (2, 30.0), (3, 30.0)]  # the first finishes, the second is still running
    with pytest.raises(KeyboardInterrupt):
        LocalExecutor(2).map(slow_square, jobs, done=interrupt)
    left = [t for t in set(threading.enumerate()) - before if t.is_alive()]
    assert left == [], left


def square_or_fail(job: tuple[int, float]) -> int:
    if job[0] == 2:
        raise RuntimeError("job 2 failed")
    return slow_square(job)


def test_a_failed_job_keeps_the_others_results() -> None:
    finished: list[int] = []
    jobs = [(1, 0.2), (2, 0.0), (3, 0.2), (4, 0.0)]  # job 2 fails first
    with pytest.raises(RuntimeError, match="job 2 failed"):
        LocalExecutor(2).map(square_or_fail, jobs, done=lambda k, r: finished.append(k))
    assert sorted(finished) == [0, 2, 3]  # every other job ran and was handed over


def test_make_executor_refuses_bad_names() -> None:
    with pytest.raises(ValueError, match="--executor: expected one of local, ray, got 'slurm'"):
        make_executor("slurm")


def strip(doc: dict) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in ("wall_s", "path", "run_dir")} for r in doc["records"]]


class Vanishing:
    """An executor that deletes the world files before its jobs run, in workers whose working
    directory is an empty one of their own, and that does not share the driver's files: what a
    cluster's node is to the driver."""

    shares_files = False

    def __init__(self, executor: object, files: list[Path]) -> None:
        self.executor, self.files = executor, files

    def map(self, fn, jobs, progress=None, label=None, done=None):  # type: ignore[no-untyped-def]
        for f in self.files:
            f.unlink()
        return self.executor.map(fn, jobs, progress, label, done)  # type: ignore[attr-defined]


def _cwd(job: int) -> str:
    return os.getcwd()


def test_jobs_carry_their_world_and_send_back_their_records_and_runs(tmp_path: Path) -> None:
    """The jobs run in workers whose working directory holds no world file and no checkout, the
    world files gone: the records are the same as those of jobs run beside the driver, and with
    ``keep_runs`` so are the run directories; without, they stay where the worker wrote them and
    the records say where."""
    cfg = TrainConfig(trials=2, trainer=TrainerConfig(max_steps=25))
    local = benchmark(
        [WORLDS_DIR / "open.toml"], tmp_path / "local", seeds=2, cfg=cfg, executor=LocalExecutor(1)
    )
    empty = tmp_path / "node"
    empty.mkdir()
    for keep in (True, False):
        world = tmp_path / f"w{keep}" / "open.toml"
        world.parent.mkdir()
        world.write_bytes((WORLDS_DIR / "open.toml").read_bytes())
        workers = LocalExecutor(2, initializer=os.chdir, initargs=(str(empty),))
        assert workers.map(_cwd, [0, 1]) == [str(empty)] * 2
        out = tmp_path / f"out{keep}"
        doc = benchmark([world], out, seeds=2, cfg=cfg, executor=Vanishing(workers, [world]), keep_runs=keep)
        assert not world.exists() and list(empty.iterdir()) == []
        assert strip(doc) == strip(local)
        csv = out / "runs" / "open" / "seed_1" / "trials.csv"
        if keep:
            assert (
                csv.read_bytes()
                == (tmp_path / "local" / "runs" / "open" / "seed_1" / "trials.csv").read_bytes()
            )
            assert doc["records"][1]["run_dir"] == {"host": "driver", "path": str(csv.parent.resolve())}
        else:
            assert not csv.exists()
            there = Path(doc["records"][1]["run_dir"]["path"])
            assert (there / "trials.csv").read_bytes() == (
                tmp_path / "local" / "runs" / "open" / "seed_1" / "trials.csv"
            ).read_bytes()
            for r in doc["records"]:
                shutil.rmtree(r["run_dir"]["path"])


@pytest.fixture(scope="module")
def local_ray():  # type: ignore[no-untyped-def]
    """One local Ray instance (two CPUs) for the tests of a worker that runs any here: every
    ``RayExecutor`` made while it runs joins it, as a program's does once Ray is initialized."""
    pytest.importorskip("ray")
    from trc.experiment.sweep.executor import RayExecutor

    executor = RayExecutor(num_cpus=2)
    assert executor.started
    yield executor
    executor.shutdown()


def test_local_and_ray_give_the_same_tables(tmp_path: Path, local_ray) -> None:  # type: ignore[no-untyped-def]
    import ray

    cfg = TrainConfig(trials=2, trainer=TrainerConfig(max_steps=25))
    worlds = [WORLDS_DIR / "open.toml"]
    local = benchmark(worlds, tmp_path / "local", seeds=2, cfg=cfg, executor=LocalExecutor(1))
    where = ray.get(ray.remote(lambda: __import__("trc").__file__).remote())
    assert Path(where).resolve().is_relative_to(ROOT)  # the workers run this tree's trc
    on_ray = benchmark(worlds, tmp_path / "ray", seeds=2, cfg=cfg, executor=local_ray, keep_runs=True)
    assert [r["seed"] for r in on_ray["records"]] == [0, 1]
    assert strip(on_ray) == strip(local)
    assert markdown(on_ray["summary"], on_ray["records"], "t") == markdown(
        local["summary"], local["records"], "t"
    )
    assert (tmp_path / "ray" / "runs" / "open" / "seed_1" / "trials.csv").read_bytes() == (
        tmp_path / "local" / "runs" / "open" / "seed_1" / "trials.csv"
    ).read_bytes()


def fails_on_two(job: int) -> int:
    if job == 2:
        raise ValueError(f"job {job}: expected a job that works")
    return job


def test_a_ray_job_s_failure_is_its_own_error_and_a_bad_address_one_line_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], local_ray
) -> None:  # type: ignore[no-untyped-def]
    """A job that fails on Ray raises its own error in the driver (not Ray's report of it, with
    colour codes and a remote traceback), after the other jobs ran; through ``trc`` that is one
    line. An address where no cluster listens is one line within seconds (Ray itself retries it
    for minutes), though this process has joined another cluster already; one that answers but
    is not the cluster joined is refused."""
    import socket

    import ray

    from trc.experiment.sweep.executor import RayExecutor

    done: list[int] = []
    with pytest.raises(ValueError) as failed:
        local_ray.map(fails_on_two, [1, 2, 3], done=lambda k, r: done.append(k))
    assert str(failed.value) == "job 2: expected a job that works" and sorted(done) == [0, 2]
    # a benchmark into runs of other learner settings: the job's refusal, one line
    cfg = ["--worlds", str(WORLDS_DIR / "open.toml"), "--seeds", "1", "--trials", "1"]
    assert main(["benchmark", *cfg, "--out", str(tmp_path / "b")]) == 0
    for record in (tmp_path / "b" / "records").rglob("*.json"):
        record.unlink()  # only the run directory is left to refuse the other settings
    capsys.readouterr()
    argv = ["benchmark", *cfg, "--learner", "paper", "--executor", "ray", "--out", str(tmp_path / "b")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "learner:" in errors[0] and "\x1b[" not in err, err
    assert not RayExecutor().started  # the command joined the running instance and left it running
    joined = ray.get_runtime_context().gcs_address
    assert not RayExecutor(address=joined).started  # its own address: the same cluster
    with socket.socket() as other:  # something answers there, but not the cluster this process joined
        other.bind(("127.0.0.1", 0))
        other.listen()
        port = other.getsockname()[1]
        with pytest.raises(ValueError, match=f"--address 127.0.0.1:{port}: this process has joined another"):
            RayExecutor(address=f"127.0.0.1:{port}")
    started = time.monotonic()
    assert (
        main(
            ["benchmark", *cfg, "--executor", "ray", "--address", "127.0.0.1:1", "--out", str(tmp_path / "c")]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert time.monotonic() - started < 30
    assert err.count("\n") == 1 and err.startswith("error: --address 127.0.0.1:1: no Ray cluster answers"), (
        err
    )


def test_a_table_names_run_directories_below_the_checkout_relative_to_it(tmp_path: Path) -> None:
    from trc.experiment.sweep.placement import relative_run_dirs

    records = [
        {"run_dir": {"host": "driver", "path": str(tmp_path / "runs" / "open" / "seed_0")}},
        {"run_dir": {"host": "node-7", "path": str(tmp_path / "x")}},  # another host's: as it is
        {"run_dir": {"host": "driver", "path": "/elsewhere/seed_1"}},
        {"world": "open"},
    ]
    out = relative_run_dirs(records, tmp_path)
    assert [r.get("run_dir", {}).get("path") for r in out] == [
        "runs/open/seed_0",
        str(tmp_path / "x"),
        "/elsewhere/seed_1",
        None,
    ]
    assert records[0]["run_dir"]["path"] == str(tmp_path / "runs" / "open" / "seed_0")  # not changed in place
