"""Ctrl-C and SIGTERM end a sweep and a mock controller at once: workers stopped, finished
records kept, a rerun resuming where it stopped."""

from __future__ import annotations

import json
import os
import signal
import contextlib
import io
import subprocess
import sys
import threading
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
        (["benchmark", "--worlds", OPEN, "--seeds", "10", "--trials", "3"], "records/open", signal.SIGINT),
        (["benchmark", "--worlds", OPEN, "--seeds", "10", "--trials", "3"], "records/open", signal.SIGTERM),
        (
            ["compare", "--world", OPEN, "--methods", "biasing", "--seeds", "10", "--trials", "4"],
            "records/biasing/open",
            signal.SIGINT,
        ),
        (
            ["compare", "--world", OPEN, "--methods", "biasing", "--seeds", "10", "--trials", "4"],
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
        if sig == signal.SIGTERM:  # as GNU timeout does: the process, then its group, while it stops
            time.sleep(0.02)
            for pid in (proc.pid, *workers):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, sig)
        proc.wait(timeout=10)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read() if proc.stderr else ""
    assert took < 5.0, took
    assert proc.returncode in ((130,) if sig == signal.SIGINT else (143, -signal.SIGTERM)), err
    assert err.strip().splitlines()[-1] in ("error: interrupted", "error: terminated (SIGTERM)"), err
    assert "Traceback" not in err, err
    wait_for(lambda: not any(alive(w) for w in workers), 5, "the workers to end")
    kept = sorted(p.name for p in (out / records).glob("seed_*.json"))
    assert 1 <= len(kept) < 6
    again = subprocess.run(
        [sys.executable, "-m", "trc", *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300
    )
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["jobs_run"] == int(command[command.index("--seeds") + 1]) - len(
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


class SignalsOnWrite(io.StringIO):
    """A stderr that sends this process a SIGTERM on its first write: a second SIGTERM arriving
    while the first one's message is printed."""

    def __init__(self) -> None:
        super().__init__()
        self.sent = False

    def write(self, text: str) -> int:
        if not self.sent:
            self.sent = True
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)  # the handler runs here
        return super().write(text)


def test_a_second_sigterm_while_the_first_stops_the_command_changes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are the main thread's")
    import trc.cli.sense
    from trc.cli import main

    cleaned = []

    def terminated(args: object) -> int:
        try:
            os.kill(os.getpid(), signal.SIGTERM)  # the first
            time.sleep(5)
        finally:  # the command stops (a sweep its workers): a second SIGTERM does not cut it short
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
            cleaned.append(True)
        return 0

    monkeypatch.setattr(trc.cli.sense, "run", terminated)
    err = SignalsOnWrite()
    monkeypatch.setattr(sys, "stderr", err)
    before = signal.getsignal(signal.SIGTERM)
    assert main(["sense"]) == 143
    assert cleaned == [True]
    assert err.sent and err.getvalue() == "error: terminated (SIGTERM)\n"
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_process_forked_before_its_own_handler_ends_on_sigterm_without_a_traceback() -> None:
    """A sweep's worker inherits trc's handler until its start sets its own: a SIGTERM to the
    group then (GNU ``timeout``) ends it as the default action would, not with a traceback."""
    code = """if True:
        import os, signal, time
        from trc.cli import _Terminate
        signal.signal(signal.SIGTERM, _Terminate())
        pid = os.fork()
        if pid == 0:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(2)
            os._exit(0)
        _, status = os.waitpid(pid, 0)
        print(os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM)
    """
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and done.stdout == "True\n", done.stdout + done.stderr
    assert "Traceback" not in done.stderr
