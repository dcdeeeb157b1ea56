"""Ctrl-C and SIGTERM end a sweep and a mock controller at once: workers stopped, finished
records kept, a rerun resuming where it stopped."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hal import WORLDS_DIR

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
OPEN = str(WORLDS_DIR / "open.toml")


def children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux's /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie has ended; it waits only for its parent to read its status
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def start(args: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "trc", *args],
        cwd=ROOT,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(predicate, within_s: float, what: str) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + within_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.1)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize(
    ("command", "records", "sig"),
    [
        (["benchmark", "--worlds", OPEN, "--seeds", "6", "--trials", "3"], "records/open", signal.SIGINT),
        (["benchmark", "--worlds", OPEN, "--seeds", "6", "--trials", "3"], "records/open", signal.SIGTERM),
        (
            ["compare", "--world", OPEN, "--methods", "biasing", "--seeds", "6", "--trials", "4"],
            "records/biasing/open",
            signal.SIGINT,
        ),
        (
            ["compare", "--world", OPEN, "--methods", "biasing", "--seeds", "6", "--trials", "4"],
            "records/biasing/open",
            signal.SIGTERM,
        ),
    ],
    ids=["benchmark-ctrl-c", "benchmark-sigterm", "compare-ctrl-c", "compare-sigterm"],
)
def test_a_signal_ends_a_sweep_and_its_workers_within_5_s(
    tmp_path: Path, command: list[str], records: str, sig: signal.Signals
) -> None:
    out = tmp_path / "out"
    args = [*command, "--workers", "2", "--out", str(out), "--json"]
    proc = start(args)
    try:
        wait_for(
            lambda: len(list((out / records).glob("seed_*.json"))) >= 1 or proc.poll() is not None,
            120,
            "a record",
        )
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        workers = children(proc.pid)
        assert workers, "the sweep runs its jobs in worker processes"
        sent = time.monotonic()
        proc.send_signal(sig)
        proc.wait(timeout=10)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read() if proc.stderr else ""
    assert took < 5.0, took
    assert proc.returncode == (130 if sig == signal.SIGINT else 143), err
    assert err.strip().splitlines()[-1] in ("error: interrupted", "error: terminated (SIGTERM)")
    wait_for(lambda: not any(alive(w) for w in workers), 5, "the workers to end")
    kept = sorted(p.name for p in (out / records).glob("seed_*.json"))
    assert 1 <= len(kept) < 6
    again = subprocess.run(
        [sys.executable, "-m", "trc", *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300
    )
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["jobs_run"] == 6 - len(
        kept
    )  # the rerun resumes: the kept are not run again


@pytest.mark.parametrize("seconds", ["inf", "nan", "-5", "0"])
def test_mock_controller_refuses_a_time_that_is_no_time(seconds: str) -> None:
    cp = subprocess.run(
        [sys.executable, "-m", "trc", "mock-controller", "--interface", "virtual", "--seconds", seconds],
        cwd=ROOT,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert cp.returncode == 2 and cp.stderr.count("\n") == 1, cp.stderr
    assert "--seconds: expected a finite number of seconds > 0" in cp.stderr and "Traceback" not in cp.stderr


def test_ctrl_c_ends_a_mock_controller_before_its_time(tmp_path: Path) -> None:
    proc = start(["mock-controller", "--interface", "virtual", "--seconds", "25"])
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        while line and not line.startswith("mock controller on"):
            line = proc.stderr.readline()
        assert line.startswith("mock controller on"), line
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert took < 5.0 and proc.returncode in (0, 130)  # its summary, or "interrupted" if before serving
