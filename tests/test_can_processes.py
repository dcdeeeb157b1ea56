"""The mock controller in a process of its own, on python-can's ``udp_multicast`` bus.

The two shells of the README, in lockstep and in real time: the controller is started as
``python -m trc mock-controller`` and the host trains from another process. Each test takes a
UDP port of its own (python-can's ``CAN_CONFIG``), so runs side by side do not meet; the group
is ``hal.canbus.UDP_LOCAL_GROUP``, which never leaves this machine. Skipped where one frame
cannot go round that bus.
"""

from __future__ import annotations

import ast
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from hal import WORLDS_DIR, Command, HardwareTimeout, load_world
from hal.canbus import UDP_LOCAL_GROUP, CanRobot
from hal.protocol import Errors, State

ROOT = Path(__file__).resolve().parent.parent
PAPER = load_world(WORLDS_DIR / "paper.toml")

pytestmark = pytest.mark.slow


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as s:
        s.bind(("", 0))
        return int(s.getsockname()[1])


def multicast_unavailable(port: int) -> str | None:
    """Why one frame cannot go from one ``udp_multicast`` bus to another here, or ``None``."""
    try:
        import msgpack  # noqa: F401
    except ImportError:
        return 'python-can\'s udp_multicast needs msgpack (pip install -e ".[dev,can-udp]")'
    buses: list[can.BusABC] = []
    try:
        for _ in range(2):
            buses.append(can.Bus(interface="udp_multicast", channel=UDP_LOCAL_GROUP, port=port))
        buses[0].send(can.Message(arbitration_id=0x7AB, data=b"\x01", is_extended_id=False))
        deadline = time.monotonic() + 1.0
        while (left := deadline - time.monotonic()) > 0:
            msg = buses[1].recv(timeout=left)
            if msg is not None and msg.arbitration_id == 0x7AB:
                return None
        return f"no frame came round udp_multicast {UDP_LOCAL_GROUP} port {port} within 1 s"
    except (can.CanError, OSError) as exc:
        return f"udp_multicast {UDP_LOCAL_GROUP} port {port} cannot be opened: {exc}"
    finally:
        for bus in buses:
            bus.shutdown()


@pytest.fixture
def port() -> int:
    port = free_udp_port()
    reason = multicast_unavailable(port)
    if reason is not None:
        pytest.skip(reason)
    return port


def environment(port: int) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "CAN_CONFIG": json.dumps({"port": port})}


class Controller:
    """``trc mock-controller`` in a process of its own; stderr into a file."""

    def __init__(self, port: int, log: Path, *args: str) -> None:
        self.log = log
        self._err = log.open("w")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "trc", "mock-controller", "--world", str(PAPER.path)]
            + ["--interface", "udp_multicast", *args],
            cwd=ROOT,
            env=environment(port),
            stdout=subprocess.DEVNULL,
            stderr=self._err,
        )
        deadline = time.monotonic() + 30.0
        while "mock controller on" not in log.read_text():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.kill()
                raise AssertionError(f"the mock controller did not start: {log.read_text()}")
            time.sleep(0.05)

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=10)
        self._err.close()

    def stop(self) -> dict[str, int]:
        """Interrupt it as Ctrl-C would; what it served."""
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=10)
        self._err.close()
        served = [line for line in self.log.read_text().splitlines() if line.startswith("served: ")]
        assert served, self.log.read_text()
        counters: dict[str, int] = ast.literal_eval(served[-1].removeprefix("served: "))
        return counters


@pytest.fixture
def controllers(port: int, tmp_path: Path) -> Iterator[list[Controller]]:
    started: list[Controller] = []
    yield started
    for c in started:
        if c.proc.poll() is None:
            c.kill()


def test_lockstep_training_across_processes_equals_the_simulator(
    port: int, tmp_path: Path, controllers: list[Controller]
) -> None:
    from trc.cli.backends import sim_factory
    from trc.experiment.training import TrainConfig, read_rows, train

    controllers.append(Controller(port, tmp_path / "controller.log", "--lockstep"))
    host = subprocess.run(
        [sys.executable, "-m", "trc", "train", "--world", str(PAPER.path), "--trials", "3", "--seed", "0"]
        + ["--out", str(tmp_path / "can"), "--no-figures", "--json"]
        + ["--backend", "can", "--interface", "udp_multicast"],
        cwd=ROOT,
        env=environment(port),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert host.returncode == 0, host.stderr
    assert json.loads(host.stdout)["trials"] == 3
    served = controllers[0].stop()
    train(PAPER, tmp_path / "sim", TrainConfig(trials=3, seed=0), sim_factory())
    can_rows, sim_rows = (
        read_rows(tmp_path / "can" / "trials.csv"),
        read_rows(tmp_path / "sim" / "trials.csv"),
    )
    assert [(r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in can_rows] == [
        (r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in sim_rows
    ]
    assert all(r.path_length_m is None for r in can_rows)
    # the bus hands the controller its own frames back; it skipped them, and was never asked twice
    assert served["controller_frames"] >= 8 * sum(r.steps for r in can_rows)
    assert served.get("repeats", 0) == 0 and served["DRIVE_CMD"] >= sum(r.steps for r in can_rows)


class KillsTheController(CanRobot):
    """A host that kills the controller's process just before its read number ``at``."""

    def __init__(self, controller: Controller, at: int, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.controller, self.at, self.reads = controller, at, 0

    def _read(self, timeout: float | None):  # type: ignore[no-untyped-def]
        self.reads += 1
        if self.reads == self.at:
            self.controller.kill()
        return super()._read(timeout)


def test_real_time_across_processes_watchdog_timeout_and_resume(
    port: int, tmp_path: Path, controllers: list[Controller]
) -> None:
    from trc.experiment import checkpoint
    from trc.experiment.training import ControllerLost, TrainConfig, make_learner, read_rows, train
    from trc.method.trainer import TrainerConfig

    bus = {"interface": "udp_multicast", "channel": UDP_LOCAL_GROUP, "port": port}
    controllers.append(Controller(port, tmp_path / "controller1.log"))
    period = 0.5

    # the controller's watchdog, seen from the host: one command, then silence
    with CanRobot(**bus) as robot:  # type: ignore[arg-type]
        start = robot.reset(PAPER.home)
        moving = robot.step(Command(0.3, 0.0))
        statuses, ticks = [], []
        deadline = time.monotonic() + 2.5 * period + 1.0
        while time.monotonic() < deadline:
            msg = robot.bus.recv(timeout=0.1)
            decoded = robot.codec.decode(msg) if msg is not None else None
            if decoded and decoded[0] == "STATUS":
                statuses.append(decoded[1])
            elif decoded and decoded[0] == "ENCODERS":
                ticks.append((decoded[1]["left"], decoded[1]["right"]))
    assert (moving.encoder_ticks - start.encoder_ticks).min() > 100
    assert statuses[-1]["state"] == State.STOPPED and statuses[-1]["errors"] & Errors.COMMAND_TIMEOUT
    assert ticks[-1] == ticks[-2]  # the wheels stand

    # training; the controller's process dies in trial 2 (trial 1 is a reset and 6 reads)
    cfg = TrainConfig(trials=4, seed=0, trainer=TrainerConfig(max_steps=6), max_aborted=2)
    out = tmp_path / "run"
    hosts: list[CanRobot] = []

    def killing(world):  # type: ignore[no-untyped-def]
        hosts.append(KillsTheController(controllers[0], at=9, **bus))
        return hosts[-1]

    with pytest.raises(ControllerLost, match="trials 2-3 aborted in a row"):
        train(PAPER, out, cfg, killing)
    assert hosts[0].counters["timeouts"] == 2  # trial 2's third move, trial 3's reset
    rows = read_rows(out / "trials.csv")
    assert [r.outcome for r in rows] == [rows[0].outcome, "aborted", "aborted"]
    assert rows[0].outcome != "aborted" and rows[0].steps >= 1 and rows[1].steps == 2
    assert (rows[2].steps, rows[2].bias_calls) == (0, 0)  # trial 3's relocation was not answered
    learner = make_learner(PAPER, cfg)
    assert checkpoint.restore(out, learner)["trials_recorded"] == 3
    assert learner.trial == 1 and learner.net.size == rows[0].neurons  # trial 1 kept, 2-3 taught nothing

    # a new controller; the run resumes and finishes
    controllers.append(Controller(port, tmp_path / "controller2.log"))
    result = train(PAPER, out, cfg, lambda w: CanRobot(**bus), resume=True)  # type: ignore[arg-type]
    rows = read_rows(out / "trials.csv")
    assert [r.trial for r in rows] == [1, 2, 3, 4] and rows[3].outcome != "aborted"
    assert result.learner.trial == 2
    served = controllers[1].stop()
    assert served["RESET_REQ"] >= 1 and served["DRIVE_CMD"] >= rows[3].steps


def test_a_host_alone_on_udp_multicast_times_out(port: int) -> None:
    with CanRobot(interface="udp_multicast", channel=UDP_LOCAL_GROUP, port=port, timeout_s=0.4) as robot:
        with pytest.raises(HardwareTimeout, match="none of it arrived"):
            robot.step(Command(0.3, 0.0))
        assert robot.counters["host_frames"] >= 2  # its own frames came back, and were skipped


def test_bench_can_measures_the_three_sides(port: int) -> None:
    from trc.experiment.bench import bench_can

    out = bench_can(load_world(WORLDS_DIR / "open.toml"), trials=1, rounds=1)
    assert out["control_periods"] > 0 and "udp" not in out
    assert out["udp_periods_per_s"] > 0 and out["udp_ratio"] > 0 and out["udp_vs_virtual_ratio"] > 0
