"""The executors: results in the jobs' order, and the same tables from local processes and Ray."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from hal import WORLDS_DIR
from trc.experiment.benchmark import benchmark, markdown
from trc.experiment.executor import ROOT, LocalExecutor, make_executor
from trc.experiment.training import TrainConfig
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
    return [{k: v for k, v in r.items() if k not in ("wall_s", "path")} for r in doc["records"]]


def test_local_and_ray_give_the_same_tables(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    from trc.experiment.executor import RayExecutor

    cfg = TrainConfig(trials=2, trainer=TrainerConfig(max_steps=25))
    worlds = [WORLDS_DIR / "open.toml"]
    local = benchmark(worlds, tmp_path / "local", seeds=2, cfg=cfg, executor=LocalExecutor(1))
    executor = RayExecutor(num_cpus=2)
    try:
        where = ray.get(ray.remote(lambda: __import__("trc").__file__).remote())
        assert Path(where).resolve().is_relative_to(ROOT)  # the workers run this tree's trc
        on_ray = benchmark(worlds, tmp_path / "ray", seeds=2, cfg=cfg, executor=executor)
    finally:
        executor.shutdown()
    assert [r["seed"] for r in on_ray["records"]] == [0, 1]
    assert strip(on_ray) == strip(local)
    assert markdown(on_ray["summary"], on_ray["records"], "t") == markdown(
        local["summary"], local["records"], "t"
    )
    assert (tmp_path / "ray" / "runs" / "open" / "seed_1" / "trials.csv").read_bytes() == (
        tmp_path / "local" / "runs" / "open" / "seed_1" / "trials.csv"
    ).read_bytes()
