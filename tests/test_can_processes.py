"""The mock controller in a process of its own, on python-can's ``udp_multicast`` bus.

The two shells of the README, in lockstep and in real time: the controller is started as
``python -m trc mock-controller`` (``trc.experiment.mock_process.MockProcess``) and the host
trains from another process. Each test takes a group of its own (``local_group``, interface-local,
so it never leaves this machine) and a port it holds (``reserved_udp_port``), so runs side by side
do not meet. Skipped where one frame cannot go round that bus.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import can
import pytest

from hal import WORLDS_DIR, Command, HardwareTimeout, load_world
from hal.canbus import CanRobot
from hal.protocol import Errors, State
from trc.experiment.mock_process import MockProcess, local_group, reserved_udp_port, udp_environment

ROOT = Path(__file__).resolve().parent.parent
PAPER = load_world(WORLDS_DIR / "paper.toml")

pytestmark = pytest.mark.slow


def multicast_unavailable(bus: dict[str, Any]) -> str | None:
    """Why one frame cannot go from one ``udp_multicast`` bus to another here, or ``None``."""
    where = f"udp_multicast {bus['channel']} port {bus['port']}"
    try:
        import msgpack  # noqa: F401
    except ImportError:
        return 'python-can\'s udp_multicast needs msgpack (pip install -e ".[dev,can-udp]")'
    buses: list[can.BusABC] = []
    try:
        for _ in range(2):
            buses.append(can.Bus(**bus))
        buses[0].send(can.Message(arbitration_id=0x7AB, data=b"\x01", is_extended_id=False))
        deadline = time.monotonic() + 1.0
        while (left := deadline - time.monotonic()) > 0:
            msg = buses[1].recv(timeout=left)
            if msg is not None and msg.arbitration_id == 0x7AB:
                return None
        return f"no frame came round {where} within 1 s"
    except (can.CanError, OSError) as exc:
        return f"{where} cannot be opened: {exc}"
    finally:
        for b in buses:
            b.shutdown()


@pytest.fixture
def udp() -> Iterator[dict[str, Any]]:
    """This test's bus: a group of its own and a port it holds, as ``CanRobot(**udp)`` takes them."""
    with reserved_udp_port() as port:
        bus = {"interface": "udp_multicast", "channel": local_group(), "port": port}
        reason = multicast_unavailable(bus)
        if reason is not None:
            pytest.skip(reason)
        yield bus


@pytest.fixture
def controllers(udp: dict[str, Any], tmp_path: Path) -> Iterator[list[MockProcess]]:
    started: list[MockProcess] = []
    yield started
    for c in started:
        if c.running:
            c.kill()


def controller(udp: dict[str, Any], log: Path, *args: str) -> MockProcess:
    return MockProcess(PAPER.path, log, *args, group=udp["channel"], port=udp["port"])


def test_lockstep_training_across_processes_equals_the_simulator(
    udp: dict[str, Any], tmp_path: Path, controllers: list[MockProcess]
) -> None:
    from trc.cli.backends import sim_factory
    from trc.experiment.run.evaluation import evaluate
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    controllers.append(controller(udp, tmp_path / "controller.log", "--lockstep"))
    host = subprocess.run(
        [sys.executable, "-m", "trc", "train", "--world", str(PAPER.path), "--trials", "3", "--seed", "0"]
        + ["--bias", "fuzzy", "--out", str(tmp_path / "can"), "--no-figures", "--json"]  # TrainConfig's
        + ["--backend", "can", "--interface", "udp_multicast"],
        cwd=ROOT,
        env=udp_environment(udp["channel"], udp["port"]),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert host.returncode == 0, host.stderr
    assert json.loads(host.stdout)["trials"] == 3
    served = controllers[0].stop()
    sim = train(PAPER, tmp_path / "sim", TrainConfig(trials=3, seed=0), sim_factory())
    can_rows, sim_rows = (
        read_rows(tmp_path / "can" / "trials.csv"),
        read_rows(tmp_path / "sim" / "trials.csv"),
    )
    assert [(r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in can_rows] == [
        (r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in sim_rows
    ]
    assert all(r.path_length_m is None for r in can_rows)
    # the bus hands the controller its own frames back; it skipped them
    assert served["controller_frames"] >= 8 * sum(r.steps for r in can_rows)
    assert served["DRIVE_CMD"] >= sum(r.steps for r in can_rows)
    # The requests the host made: each trial's relocation and periods and the training robot's
    # closing stop, then the greedy run and the bias's from home (trc train's evaluation, the
    # simulator's own steps) and that robot's stop. The controller answered a request twice
    # only when the host asked twice (a retry, after 0.2 s without the whole answer).
    (home,) = evaluate(PAPER, sim.learner, sim_factory(), TrainConfig(trials=3, seed=0), home_only=True)
    requests = sum(r.steps + 1 for r in can_rows) + 1 + (home.greedy.steps + 1) + (home.bias.steps + 1) + 1
    received = served["DRIVE_CMD"] + served["RESET_REQ"]
    assert received >= requests and served.get("repeats", 0) <= received - requests


class KillsTheController(CanRobot):
    """A host that kills the controller's process just before its read number ``at``."""

    def __init__(self, controller: MockProcess, at: int, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.controller, self.at, self.reads = controller, at, 0

    def _read(self, timeout: float | None):  # type: ignore[no-untyped-def]
        self.reads += 1
        if self.reads == self.at:
            self.controller.kill()
        return super()._read(timeout)


def test_real_time_across_processes_watchdog_timeout_and_resume(
    udp: dict[str, Any], tmp_path: Path, controllers: list[MockProcess]
) -> None:
    from trc.experiment.run import checkpoint
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import ControllerLost, make_learner, train
    from trc.method.trainer import TrainerConfig

    controllers.append(controller(udp, tmp_path / "controller1.log"))

    # the controller's watchdog, seen from the host: one command, then silence until two periods
    # in a row report the wheels stopped with the same encoder counts (within 5 s: the watchdog
    # acts after 1 s; the stopped wheels of the simulation creep by a tick now and then, so not
    # every two stopped periods agree, while a driving period moves them by hundreds)
    with CanRobot(**udp) as robot:
        start = robot.reset(PAPER.home)
        moving = robot.step(Command(0.3, 0.0))
        periods: list[tuple[int, int, tuple[int, int]]] = []  # state, errors, ticks of each period
        ticks: tuple[int, int] | None = None
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not (
            len(periods) >= 2
            and periods[-1][0] == periods[-2][0] == State.STOPPED
            and periods[-1][2] == periods[-2][2]
        ):
            msg = robot.bus.recv(timeout=0.1)
            decoded = robot.codec.decode(msg) if msg is not None else None
            if decoded and decoded[0] == "ENCODERS":
                ticks = (decoded[1]["left"], decoded[1]["right"])
            elif decoded and decoded[0] == "STATUS" and ticks is not None:
                periods.append((decoded[1]["state"], decoded[1]["errors"], ticks))
                ticks = None
    assert (moving.encoder_ticks - start.encoder_ticks).min() > 100
    assert periods[-1][0] == State.STOPPED and periods[-1][1] & Errors.COMMAND_TIMEOUT, periods
    assert periods[-2][0] == State.STOPPED and periods[-1][2] == periods[-2][2]  # the wheels stand

    # training; the controller's process dies in trial 2 (trial 1 is a reset and 6 reads)
    cfg = TrainConfig(trials=4, seed=0, trainer=TrainerConfig(max_steps=6), max_aborted=2)
    out = tmp_path / "run"
    hosts: list[CanRobot] = []

    def killing(world):  # type: ignore[no-untyped-def]
        hosts.append(KillsTheController(controllers[0], at=9, **udp))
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
    controllers.append(controller(udp, tmp_path / "controller2.log"))
    result = train(PAPER, out, cfg, lambda w: CanRobot(**udp), resume=True)
    rows = read_rows(out / "trials.csv")
    assert [r.trial for r in rows] == [1, 2, 3, 4] and rows[3].outcome != "aborted"
    assert result.learner.trial == 2
    served = controllers[1].stop()
    assert served["RESET_REQ"] >= 1 and served["DRIVE_CMD"] >= rows[3].steps


def test_a_host_alone_on_udp_multicast_times_out(udp: dict[str, Any]) -> None:
    with CanRobot(**udp, timeout_s=0.4) as robot:
        with pytest.raises(HardwareTimeout, match="none of it arrived"):
            robot.step(Command(0.3, 0.0))
        assert robot.counters["host_frames"] >= 2  # its own frames came back, and were skipped


def test_bench_can_measures_the_three_sides(udp: dict[str, Any]) -> None:
    import math

    from trc.experiment.bench import bench_can

    out = bench_can(load_world(WORLDS_DIR / "open.toml"), trials=1, rounds=1)
    assert out["control_periods"] > 0 and "udp" not in out
    assert out["same_periods"] is True  # the three sides trained the same periods
    rates = {side: out[f"{side}_periods_per_s"] for side in ("sim", "can", "udp")}
    assert all(math.isfinite(r) and r > 0 for r in rates.values()), rates
    assert out["ratio"] == pytest.approx(rates["can"] / rates["sim"], rel=1e-12)
    assert out["udp_ratio"] == pytest.approx(rates["udp"] / rates["sim"], rel=1e-12)
    assert out["udp_vs_virtual_ratio"] == pytest.approx(rates["udp"] / rates["can"], rel=1e-12)
