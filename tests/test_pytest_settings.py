"""The suite's own pytest settings: a worker per core by default (pytest-xdist), and a plain run in
one process with ``-p no:xdist`` or ``-n 0``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ONE_TEST = "tests/test_layers.py::test_the_method_knows_nothing_of_the_worlds_yardsticks"


def pytest_run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTEST_ADDOPTS", "PYTEST_XDIST_WORKER")}
    env["PYTEST_XDIST_AUTO_NUM_WORKERS"] = "1"  # what "auto" means here: one worker, not every core
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *args, ONE_TEST],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_a_run_without_xdist_runs_the_tests_in_one_process() -> None:
    run = pytest_run("-p", "no:xdist")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 passed" in run.stdout and "worker" not in run.stdout


def test_the_suite_runs_on_workers_unless_told_otherwise() -> None:
    pytest.importorskip("xdist")
    default = pytest_run()
    assert default.returncode == 0, default.stdout + default.stderr
    assert "1 worker [1 item]" in default.stdout  # -n auto
    one = pytest_run("-n", "0")
    assert one.returncode == 0, one.stdout + one.stderr
    assert "1 passed" in one.stdout and "worker" not in one.stdout
