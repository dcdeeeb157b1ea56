"""trc as a package: a wheel built from this tree, installed into a fresh virtual environment,
runs the quick start from an empty directory, with everything it needs inside the package."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_a_wheel_runs_the_quick_start_from_an_empty_directory(tmp_path: Path) -> None:
    dist, venv, empty = tmp_path / "dist", tmp_path / "venv", tmp_path / "empty"
    empty.mkdir()
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(dist),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = dist.glob("trc-*.whl")
    # the dependencies as this machine has them; trc itself only from the wheel
    subprocess.run(
        [sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=120
    )
    python = venv / "bin" / "python"
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "--ignore-installed", "-q", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(venv / "bin" / "trc"), *args],
            cwd=empty,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )

    where = subprocess.run(
        [
            str(python),
            "-c",
            "import trc, hal; print(trc.__file__); print(hal.DEFAULT_URDF); print(hal.DEFAULT_WORLD)",
        ],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert all(Path(p).resolve().is_relative_to(venv.resolve()) for p in where), where  # not this checkout
    sense = run("sense", "--json")
    assert sense.returncode == 0, sense.stderr
    assert len(json.loads(sense.stdout)["sonars"]) == 15
    train = run("train", "--trials", "2", "--json")
    assert train.returncode == 0, train.stderr
    figures = json.loads(train.stdout)["figures"]
    assert sorted(figures) == ["learning", "starts", "trajectory"]
    assert all((empty / path).read_bytes()[:4] == b"\x89PNG" for path in figures.values())
    assert (empty / "runs" / "train" / "trials.csv").exists()
    suite = run("bias", "--world", "suite/suite_04_u_trap", "--json")  # a shipped world by its name
    assert suite.returncode == 0, suite.stderr
