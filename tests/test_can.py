"""The CAN protocol, backend and mock controller: codecs, fuzzing, equivalence, faults."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import can
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hal import STOP, WORLDS_DIR, Command, HardwareTimeout, Pose, RobotSpec, SensorNoise, load_world
from hal.canbus import CanRobot
from hal.errors import CanBusError, ProtocolError
from hal.mock import MockController
from hal.protocol import Codec, Errors, State, bus_load, unwrap_ticks, wrap_ticks
from hal.types import Reading
from tests.canfixtures import DroppingController, can_robot, virtual_channel

SPEC = RobotSpec.from_urdf()
CODEC = Codec(SPEC)
OPEN = load_world(WORLDS_DIR / "open.toml")
PAPER = load_world(WORLDS_DIR / "paper.toml")
FROM_1 = {"timeout_s": 0.5, "first_seq": 1}  # a host whose requests are numbered from 1

# (frame, signals) with the limits of each signal
CASES = [
    ("DRIVE_CMD", {"seq": 0, "speed": 0.0, "turn_rate": 0.0}),
    ("DRIVE_CMD", {"seq": 255, "speed": -32.768, "turn_rate": 3.2767}),
    ("DRIVE_CMD", {"seq": 7, "speed": 0.3, "turn_rate": -0.349}),
    ("HOST_HEARTBEAT", {"counter": 255, "state": 0}),
    ("RESET_REQ", {"seq": 1, "x": 32.767, "y": -32.768, "heading": -3.1415}),
    ("SIM_SEED", {"seq": 2, "seed": 4294967295}),
    ("RESET_ACK", {"seq": 3, "result": 0}),
    *[(f"SONAR_{c}", {"seq": 4, "range_0": 0.0, "range_1": 2.0, "range_2": 65.535}) for c in "ABCDE"],
    ("BUMPER_GYRO", {"seq": 5, "bumpers": 0b11111, "gyro_z": -3.2768}),
    ("ENCODERS", {"seq": 6, "left": -8388608, "right": 8388607}),
    ("STATUS", {"seq": 8, "state": 4, "errors": 7, "bad_frames": 255, "stamp_ms": 4294967295}),
]


@pytest.mark.parametrize(("name", "signals"), CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(CASES)])
def test_every_frame_round_trips(name: str, signals: dict) -> None:
    frame = CODEC.encode(name, signals)
    decoded_name, decoded = CODEC.decode(frame)
    assert decoded_name == name
    assert decoded == pytest.approx(signals, abs=1e-9)


def test_out_of_range_values_are_refused_with_the_signal_named() -> None:
    with pytest.raises(ProtocolError, match="DRIVE_CMD.*speed"):
        CODEC.encode("DRIVE_CMD", {"seq": 0, "speed": 40.0, "turn_rate": 0.0})
    with pytest.raises(ProtocolError, match="ENCODERS"):
        CODEC.encode("ENCODERS", {"seq": 0, "left": 1 << 23, "right": 0})


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_the_layouts_encode_and_decode_as_cantools_does(data: st.DataObject) -> None:
    """Every message's ``Layout`` gives cantools' bytes for values within the limits (strict
    encoding) and cantools' values for any payload; outside the limits, cantools' error."""
    msg = data.draw(st.sampled_from(CODEC.db.messages))
    layout = CODEC.layouts[msg.name]
    values = {}
    for sig in msg.signals:
        if sig.conversion.scale == 1:
            values[sig.name] = data.draw(st.integers(int(sig.minimum), int(sig.maximum)))
        else:
            values[sig.name] = data.draw(st.floats(sig.minimum, sig.maximum, allow_nan=False))
    assert layout.encode(values) == bytes(msg.encode(values, strict=True))
    payload = data.draw(st.binary(min_size=msg.length, max_size=msg.length))
    assert layout.decode(payload) == msg.decode(payload, decode_choices=False, scaling=True)
    bad = dict(values)
    sig = data.draw(st.sampled_from(msg.signals))
    bad[sig.name] = sig.maximum + max(1.0, abs(sig.maximum))
    with pytest.raises(Exception) as ours:
        layout.encode(bad)
    with pytest.raises(Exception) as theirs:
        msg.encode(bad, strict=True)
    assert (type(ours.value), str(ours.value)) == (type(theirs.value), str(theirs.value))


def test_short_payload_and_unknown_ids() -> None:
    with pytest.raises(ProtocolError, match="STATUS: expected 8 bytes, got 3"):
        CODEC.decode(can.Message(arbitration_id=0x220, data=b"abc", is_extended_id=False))
    assert CODEC.decode(can.Message(arbitration_id=0x7FF, data=b"", is_extended_id=False)) is None


def test_encoder_counts_wrap_and_unwrap() -> None:
    for start in (0, 8388000, -8388000, 10**9):
        for step in (0, 700, -700, 3_000_000):
            assert unwrap_ticks(start, wrap_ticks(start + step)) == start + step


def test_a_period_round_trips_to_the_same_reading() -> None:
    reading = Reading(
        12.5,
        np.round(np.linspace(0.05, 2.0, SPEC.n_sonars) / 0.001) * 0.001,
        np.array([True, False, True, False, True]),
        np.array([123456, -42], dtype=np.int64),
        round(0.1234 / 1e-4) * 1e-4,
    )
    frames = CODEC.period(9, reading, State.DRIVING, Errors.NONE, 0)
    assert [CODEC.decode(f)[0] for f in frames][-1] == "STATUS"
    from hal.protocol import PeriodAssembler

    asm = PeriodAssembler(CODEC, 9)
    for f in frames:
        asm.add(*CODEC.decode(f))
    assert asm.complete and asm.reading(np.array([123000, 0])).equals(reading)


def test_bus_load_under_ten_percent() -> None:
    for bitrate in (500_000, 1_000_000):
        assert bus_load(CODEC, bitrate, SPEC.control_period_s) < 0.10


def test_readings_over_can_equal_the_simulators() -> None:
    from hal.sim import SimRobot

    commands = [Command(0.3, 0.3 * math.sin(k)) for k in range(8)]
    with can_robot(OPEN) as over_can, SimRobot(OPEN) as sim:
        a = [over_can.reset(OPEN.home, seed=4)] + [over_can.step(c) for c in commands]
        b = [sim.reset(OPEN.home, seed=4)] + [sim.step(c) for c in commands]
    assert all(x.equals(y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize(
    ("mode", "sonar"), [("dynamic", "ideal"), ("kinematic", "ideal"), ("kinematic", "specular")]
)
def test_ten_training_trials_over_can_match_the_simulator(tmp_path: Path, mode: str, sonar: str) -> None:
    """Over CAN, with the mock controller simulating in either mode and with either sonar, the
    trials are the simulator's own: the same readings reach the host."""
    from hal import SimConfig
    from hal.simconfig import SonarModel
    from trc.cli.backends import sim_factory
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    sim = SimConfig(mode=mode, sonar=SonarModel(mode=sonar))  # type: ignore[arg-type]
    cfg = TrainConfig(trials=10, seed=2, sim=sim)
    train(PAPER, tmp_path / "sim", cfg, sim_factory(sim))
    train(PAPER, tmp_path / "can", cfg, lambda w: can_robot(w, sim_config=sim))
    sim_rows, can_rows = (
        read_rows(tmp_path / "sim" / "trials.csv"),
        read_rows(tmp_path / "can" / "trials.csv"),
    )
    assert [(r.outcome, r.steps, r.neurons, r.bias_calls) for r in sim_rows] == [
        (r.outcome, r.steps, r.neurons, r.bias_calls) for r in can_rows
    ]
    assert [r.total_reinforcement for r in sim_rows] == [r.total_reinforcement for r in can_rows]


# -- faults -------------------------------------------------------------------------------------
def test_watchdog_stops_the_wheels_when_commands_stop() -> None:
    """diff_drive_controller's test: one command, then 3 s of silence."""
    channel = virtual_channel()
    host, ctrl = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    codec = CODEC
    try:
        with MockController(OPEN, ctrl, lockstep=False) as mock:
            start = mock.true_pose()
            host.send(codec.drive(1, Command(0.3, 0.0)))
            time.sleep(3.0)
            end = mock.true_pose()
            travelled = math.hypot(end.x - start.x, end.y - start.y)
            assert travelled < 0.3 * (mock.command_timeout_s + mock.period_s)
            assert travelled > 0.1  # it did drive on the one command
            assert mock.state is State.STOPPED and mock.errors & Errors.COMMAND_TIMEOUT
            statuses = []
            while (msg := host.recv(timeout=0.0)) is not None:
                decoded = codec.decode(msg)
                if decoded and decoded[0] == "STATUS":
                    statuses.append(decoded[1])
            assert statuses[-1]["state"] == State.STOPPED and statuses[-1]["errors"] & Errors.COMMAND_TIMEOUT
    finally:
        host.shutdown()
        ctrl.shutdown()


def test_silent_controller_raises_hardware_timeout_within_the_timeout() -> None:
    with CanRobot(interface="virtual", channel=virtual_channel(), timeout_s=0.6) as robot:
        t0 = time.monotonic()
        with pytest.raises(HardwareTimeout, match="no answer.*stop commanded"):
            robot.step(Command(0.3, 0.0))
        assert time.monotonic() - t0 < 0.6 + 0.2
        assert robot.counters["timeouts"] == 1 and robot.counters["retries"] >= 1


def test_training_goes_on_when_ten_percent_of_frames_are_lost(tmp_path: Path) -> None:
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    robots: list[CanRobot] = []

    def lossy(world):
        # an answer of the inline controller is there at once: a retry after 20 ms, not 0.2 s
        robots.append(can_robot(world, drop_rate=0.10, seed=1, robot_kwargs={"retry_s": 0.02}))
        return robots[-1]

    result = train(PAPER, tmp_path / "lossy", TrainConfig(trials=3, seed=2), lossy)
    rows = read_rows(tmp_path / "lossy" / "trials.csv")
    assert len(rows) == 3 and result.learner.net.size > 0
    mock = robots[0].mock
    assert mock.counters["dropped_out"] + mock.counters["dropped_in"] > 0
    assert robots[0].counters["retries"] > 0 and mock.counters["repeats"] > 0


def test_aborted_trial_is_recorded_and_teaches_nothing(tmp_path: Path) -> None:
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    def dead(world):
        return CanRobot(interface="virtual", channel=virtual_channel(), timeout_s=0.3)

    result = train(PAPER, tmp_path / "dead", TrainConfig(trials=2, seed=2), dead)
    rows = read_rows(tmp_path / "dead" / "trials.csv")
    assert [r.outcome for r in rows] == ["aborted", "aborted"]
    assert [(r.steps, r.bias_calls, r.neurons) for r in rows] == [(0, 0, 0)] * 2
    assert result.learner.net.size == 0 and result.learner.trial == 0


def test_a_lost_period_times_out_and_the_next_request_is_answered_afresh() -> None:
    """Every answer to one request lost on a live controller: a timeout, then a normal link."""
    period = SPEC.control_period_s
    with can_robot(OPEN, controller=DroppingController, drop={4}, robot_kwargs=FROM_1) as robot:
        robot.reset(OPEN.home)  # request 1
        robot.step(Command(0.3, 0.0))
        good = robot.step(Command(0.3, 0.0))  # request 3
        with pytest.raises(HardwareTimeout, match="no answer to request 4"):
            robot.step(Command(0.3, 0.0))
        assert robot.mock.counters["answers_lost"] >= 2  # the answer and its repeats
        # the controller ran request 4's period and the stop's; this is the period after them
        after = robot.step(Command(0.3, 0.0))
        assert after.stamp == pytest.approx(good.stamp + 3 * period, abs=1e-9)
        start = robot.reset(Pose(2.0, 2.0, 0.0))
        moved = robot.step(Command(0.3, 0.0))
        assert moved.stamp == pytest.approx(start.stamp + period, abs=1e-9)
        assert (moved.encoder_ticks - start.encoder_ticks).min() > 500
    assert robot.counters["timeouts"] == 1


def test_the_stop_after_a_timeout_is_held_by_the_next_read() -> None:
    """A read after a timeout, with no command written since, sends speed 0, not the last one."""
    drive = CODEC.id_of("DRIVE_CMD")
    with can_robot(OPEN, controller=DroppingController, drop={3}, robot_kwargs=FROM_1) as robot:
        spy = can.Bus(interface="virtual", channel=robot.channel_name)
        try:
            robot.reset(OPEN.home)  # request 1
            robot.step(Command(0.3, 0.1))  # request 2
            with pytest.raises(HardwareTimeout, match="no answer to request 3"):
                robot.step(Command(0.3, 0.1))  # request 3; the stop is request 4
            assert robot.command == STOP
            robot.read()  # request 5
            sent = [
                CODEC.decode(m)[1] for m in iter(lambda: spy.recv(0.0), None) if m.arbitration_id == drive
            ]
        finally:
            spy.shutdown()
    assert [(s["seq"], s["speed"], s["turn_rate"]) for s in sent][-2:] == [(4, 0.0, 0.0), (5, 0.0, 0.0)]


def test_training_goes_on_after_a_lost_period_with_a_normal_trial(tmp_path: Path) -> None:
    from trc.cli.backends import sim_factory
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    def lossy(world):  # request 6 is the fifth move of trial 1 (request 1 is its reset)
        return can_robot(world, controller=DroppingController, drop={6}, robot_kwargs=FROM_1)

    train(PAPER, tmp_path / "lost", TrainConfig(trials=3, seed=2), lossy)
    train(PAPER, tmp_path / "clean", TrainConfig(trials=2, seed=2), sim_factory())
    lost, clean = read_rows(tmp_path / "lost" / "trials.csv"), read_rows(tmp_path / "clean" / "trials.csv")
    assert (lost[0].outcome, lost[0].steps) == ("aborted", 4)
    # the aborted trial taught nothing, so the next ones are the clean run's first two
    assert [(r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in lost[1:]] == [
        (r.outcome, r.steps, r.total_reinforcement, r.neurons, r.bias_calls) for r in clean
    ]


def test_a_retried_seeded_reset_leaves_no_seed_for_a_later_reset() -> None:
    noise = SensorNoise.realistic()
    there = Pose(2.0, 2.0, 0.0)
    with can_robot(
        OPEN, controller=DroppingController, drop={1}, once=True, noise=noise, robot_kwargs=FROM_1
    ) as robot:
        robot.reset(OPEN.home, seed=7)  # the first answer is lost; the retry is answered
        assert robot.counters["retries"] >= 1 and robot.mock.counters["repeats"] >= 1
        robot.step(Command(0.3, 0.0))
        later = robot.reset(there)  # unseeded: the noise generator goes on
    with can_robot(OPEN, noise=noise) as reference:
        reference.reset(OPEN.home)
        seeded = reference.reset(there, seed=7)  # what a seed 7 left pending would give
        again = reference.reset(there, seed=7)
    assert np.array_equal(again.sonar_ranges, seeded.sonar_ranges) and again.gyro_z == seeded.gyro_z
    assert not (np.array_equal(later.sonar_ranges, seeded.sonar_ranges) and later.gyro_z == seeded.gyro_z)


def test_no_controller_stops_the_run_with_one_line_keeping_what_was_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from trc.cli import main
    from trc.experiment.run import checkpoint
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import make_learner
    from trc.method.map.biases import BIASES

    out = tmp_path / "run"
    base = ["train", "--world", str(PAPER.path), "--seed", "2", "--out", str(out), "--no-figures", "--json"]
    assert main([*base, "--trials", "2"]) == 0  # in the simulator
    capsys.readouterr()
    csv, npz = (out / "trials.csv").read_bytes(), checkpoint.npz_path(out).read_bytes()
    dead = ["--backend", "can", "--interface", "virtual", "--channel", virtual_channel()]
    assert main([*base, "--trials", "10", "--resume", "--max-aborted", "2", *dead]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith(
        "error: the controller is lost: trials 3-4 aborted in a row (last: CAN: no answer"
    )
    assert "(none of it arrived); stop commanded" in captured.err and "--resume" in captured.err
    assert (out / "trials.csv").read_bytes().startswith(csv)  # trials 1-2 as they were
    rows = read_rows(out / "trials.csv")
    assert len(rows) == 4 and [r.outcome for r in rows[2:]] == ["aborted", "aborted"]
    assert [(r.steps, r.bias_calls, r.neurons) for r in rows[2:]] == [(0, 0, rows[1].neurons)] * 2
    assert (rows[2].path_length_m, rows[2].final_error_m) == (None, None)  # no truth over CAN
    assert checkpoint.npz_path(out).read_bytes() == npz  # the aborted trials taught nothing
    learner = make_learner(PAPER, TrainConfig(seed=2, bias=BIASES["map"]))  # ``trc train``'s bias
    meta = checkpoint.restore(out, learner)
    assert meta["trials_recorded"] == 4 and learner.trial == 2
    # resumed with the controller still gone: the aborted trials before count, so one more stops it
    assert main([*base, "--trials", "10", "--resume", "--max-aborted", "2", *dead]) == 2
    assert capsys.readouterr().err.startswith("error: the controller is lost: trials 3-5 aborted in a row")
    assert [r.outcome for r in read_rows(out / "trials.csv")[2:]] == ["aborted"] * 3
    assert checkpoint.npz_path(out).read_bytes() == npz


def test_truth_columns_are_empty_over_can(tmp_path: Path) -> None:
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    out = tmp_path / "can"
    train(PAPER, out, TrainConfig(trials=1, seed=2), lambda w: can_robot(w))
    line = (out / "trials.csv").read_text().splitlines()[1]
    assert line.endswith(",,") and not line.startswith("1,aborted")
    row = read_rows(out / "trials.csv")[0]
    assert row.steps > 0 and (row.path_length_m, row.final_error_m) == (None, None)
    with np.load(out / "trajectories" / "trial_0001.npz") as paths:
        assert paths.files == ["estimated"] and paths["estimated"].shape == (row.steps + 1, 3)


def test_a_trial_aborted_part_way_is_recorded_and_teaches_nothing(tmp_path: Path) -> None:
    """The controller stops answering five periods into trial 2: the trial is recorded as
    aborted, and the learner is left exactly as trial 1 left it (the same network and search
    generator as a run of trial 1 alone), though it had learned from those five periods."""
    from trc.cli.backends import sim_factory
    from trc.experiment.run import checkpoint
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train
    from trc.method.trainer import TrainerConfig

    trainer = TrainerConfig(max_steps=20)

    class FallsSilent(MockController):
        """Answers until trial 2 is five periods under way, then is gone."""

        seen = {"RESET_REQ": 0, "DRIVE_CMD": 0}

        def handle(self, frame: can.Message) -> None:
            seen = self.seen
            name = CODEC.by_id[frame.arbitration_id].name if frame.arbitration_id in CODEC.by_id else ""
            if name in seen:
                seen[name] += 1 if name == "RESET_REQ" or seen["RESET_REQ"] >= 2 else 0
            if seen["RESET_REQ"] >= 2 and seen["DRIVE_CMD"] > 5:
                return  # the controller is gone
            super().handle(frame)

    def falls_silent(world):
        return can_robot(world, controller=FallsSilent, robot_kwargs={"timeout_s": 0.3})

    result = train(PAPER, tmp_path / "can", TrainConfig(trials=2, seed=2, trainer=trainer), falls_silent)
    first, second = read_rows(tmp_path / "can" / "trials.csv")
    assert first.outcome != "aborted" and second.outcome == "aborted" and second.steps == 5
    train(PAPER, tmp_path / "one", TrainConfig(trials=1, seed=2, trainer=trainer), sim_factory())
    one = checkpoint.read_meta(tmp_path / "one")
    two = checkpoint.read_meta(tmp_path / "can")
    assert (
        checkpoint.npz_path(tmp_path / "can").read_bytes()
        == checkpoint.npz_path(tmp_path / "one").read_bytes()
    )
    assert two["rng_state"] == one["rng_state"] and two["trials_done"] == one["trials_done"] == 1
    assert result.learner.trial == 1 and second.neurons == first.neurons == result.learner.net.size


def test_a_host_that_cannot_be_made_leaves_no_mock_controller_running(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from can.interfaces import virtual

    from trc.cli import main

    def running() -> int:
        return sum(t.name == "trc-mock-controller" for t in threading.enumerate())

    blocked = tmp_path / "a-file"
    blocked.write_text("")
    before, channel = running(), virtual_channel()
    with pytest.raises(OSError):
        can_robot(OPEN, channel=channel, robot_kwargs={"log": blocked / "run.asc"})
    assert running() == before and channel not in virtual.channels  # stopped, its bus shut down
    drive = ["drive", "--world", str(OPEN.path), "--backend", "can", "--mock", "--channel", channel]
    assert main([*drive, "--can-log", str(blocked / "run.asc"), "--seconds", "1"]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert running() == before and channel not in virtual.channels


def test_garbage_burst_is_ignored_and_counted() -> None:
    rng = np.random.default_rng(0)
    with can_robot(OPEN) as robot:
        robot.reset(OPEN.home)
        junk = can.Bus(interface="virtual", channel=robot.channel_name)
        try:
            for _ in range(200):
                # unknown IDs, the controller's IDs, a host's heartbeat: none a request of another
                # host (a DRIVE_CMD or RESET_REQ that decodes is one: SecondHost, tested below)
                ident = int(rng.choice([0x101, 0x200, 0x220, 0x7FF, 0x123]))
                junk.send(
                    can.Message(
                        arbitration_id=ident, data=rng.bytes(int(rng.integers(0, 9))), is_extended_id=False
                    )
                )
            reading = robot.step(Command(0.3, 0.0))
        finally:
            junk.shutdown()
        assert reading.encoder_ticks.shape == (2,)
        ignored = sum(robot.counters[k] for k in IGNORED)
        assert ignored > 0 and robot.mock.counters["bad_frames"] > 0


def test_frames_waiting_before_a_request_are_not_its_answer() -> None:
    # A whole period tagged with the next request's number, on the bus before that request is
    # sent (a previous host's controller, or noise that decodes): its near sonars and its STATUS
    # saying "second host" are not the answer.
    with can_robot(OPEN, robot_kwargs={"first_seq": 20}) as robot:
        robot.reset(OPEN.home)  # request 20; the step below is request 21
        fake = Reading(
            0.0,
            np.full(SPEC.n_sonars, 0.05),
            np.ones(len(SPEC.bumpers), dtype=bool),
            np.array([0, 0], dtype=np.int64),
            0.0,
        )
        junk = can.Bus(interface="virtual", channel=robot.channel_name)
        try:
            for frame in CODEC.period(21, fake, State.DRIVING, Errors.SECOND_HOST, 0):
                junk.send(frame)
            reading = robot.step(Command(0.3, 0.0))
        finally:
            junk.shutdown()
        assert not reading.bumpers.any() and reading.sonar_ranges.min() > 0.05
        assert robot.counters["stale"] >= len(CODEC.period_frames)
        assert not robot.controller_status["errors"] & Errors.SECOND_HOST


def test_a_second_host_s_request_waiting_before_a_request_ends_the_run() -> None:
    from hal import SecondHost

    with can_robot(OPEN, robot_kwargs={"first_seq": 20}) as robot:
        robot.reset(OPEN.home)
        other = can.Bus(interface="virtual", channel=robot.channel_name)
        try:
            other.send(CODEC.drive(40, Command(0.2, 0.0)))
            with pytest.raises(SecondHost, match="another host"):
                robot.step(Command(0.3, 0.0))
        finally:
            other.shutdown()


class BabblingBus(can.BusABC):
    """A bus on which a node sends the same frame without end: one is always waiting."""

    def __init__(self) -> None:
        self.channel_info = "babbling"
        self.frame = CODEC.encode("STATUS", {"seq": 99, "state": 1, "errors": 0, "bad_frames": 0, "stamp_ms": 0})
        super().__init__(channel="babbling")

    def send(self, msg, timeout=None):
        pass

    def _recv_internal(self, timeout):
        return self.frame, False


def test_a_bus_that_never_falls_quiet_times_the_request_out() -> None:
    robot = CanRobot(bus=BabblingBus(), timeout_s=0.1, retry_s=0.05, first_seq=0)
    try:
        started = time.monotonic()
        with pytest.raises(HardwareTimeout, match="no answer to request 0 within 0.10 s"):
            robot.step(Command(0.3, 0.0))
        assert time.monotonic() - started < 5.0 and robot.counters["stale"] > 0
    finally:
        robot.bus.shutdown()


def test_can_errors_surface_as_one_error(tmp_path: Path) -> None:
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    class BrokenBus(can.BusABC):
        def __init__(self, fail_after: int) -> None:
            self.left = fail_after
            self.channel_info = "broken"
            super().__init__(channel="broken")

        def send(self, msg, timeout=None):
            raise can.CanOperationError("bus off")

        def _recv_internal(self, timeout):
            return None, False

    with pytest.raises(CanBusError, match="CAN send failed on broken: bus off"):
        CanRobot(bus=BrokenBus(0)).step(Command(0.3, 0.0))

    out = tmp_path / "run"
    train(PAPER, out, TrainConfig(trials=1, seed=2), lambda w: can_robot(w))
    from trc.experiment.run.checkpoint import npz_path

    before = (out / "trials.csv").read_bytes(), npz_path(out).read_bytes()
    with pytest.raises(CanBusError):
        train(PAPER, out, TrainConfig(trials=2, seed=2), lambda w: CanRobot(bus=BrokenBus(0)), resume=True)
    assert ((out / "trials.csv").read_bytes(), npz_path(out).read_bytes()) == before
    assert len(read_rows(out / "trials.csv")) == 1


@settings(max_examples=150, deadline=None)
@given(frames=st.lists(st.tuples(st.integers(0, 0x7FF), st.binary(max_size=8)), min_size=1, max_size=20))
def test_fuzzed_frames_never_crash_the_controller(
    fuzz_mock: MockController, frames: list[tuple[int, bytes]]
) -> None:
    mock = fuzz_mock
    counted = ("bad_frames", "controller_frames", *CODEC.messages)  # every frame lands in one
    before = sum(mock.counters[n] for n in counted)
    for ident, data in frames:
        mock.handle(can.Message(arbitration_id=ident, data=data, is_extended_id=False))
    after = sum(mock.counters[n] for n in counted)
    assert after >= before + len(frames)


@settings(max_examples=100, deadline=None)
@given(frames=st.lists(st.tuples(st.integers(0, 0x7FF), st.binary(max_size=8)), min_size=1, max_size=20))
def test_fuzzed_frames_never_crash_the_host(fuzz_host: CanRobot, frames: list[tuple[int, bytes]]) -> None:
    """Random frames are ignored and counted, or taken as answers where they decode as one; where
    one decodes as another host's request, the step ends with ``SecondHost``, a bus error of its
    own, never a crash."""
    from hal import SecondHost

    robot = fuzz_host
    before = sum(robot.counters[k] for k in IGNORED)
    seq = (robot._seq + 1) % 256  # the request this step sends
    robot.bus.arrive_after_next_send(
        [can.Message(arbitration_id=ident, data=data, is_extended_id=False) for ident, data in frames]
    )
    if any(_requests(i, d) for i, d in frames):
        with pytest.raises(SecondHost, match="another host"):
            robot.step(Command(0.3, 0.0), timeout=0.05)
        return
    with pytest.raises(HardwareTimeout):
        robot.step(Command(0.3, 0.0), timeout=0.05)
    after = sum(robot.counters[k] for k in IGNORED)
    assert after == before + len(frames) - sum(1 for i, d in frames if _answers(i, d, seq))


def test_echoed_frames_neither_draw_the_losses_nor_count_as_requests() -> None:
    """The same host frames, alone and with the controller's own frames echoed between them,
    meet the same simulated losses; the echoes are counted only as controller frames."""
    host = [CODEC.heartbeat(k) for k in range(40)]
    echo = CODEC.encode("STATUS", {"seq": 0, "state": 1, "errors": 0, "bad_frames": 0, "stamp_ms": 0})
    mocks = [MockController(OPEN, InjectBus(), drop_rate=0.5, seed=3) for _ in range(2)]
    try:
        for frame in host:
            mocks[0].handle(frame)
            mocks[1].handle(echo)
            mocks[1].handle(frame)
        alone, echoed = (m.counters for m in mocks)
        assert 0 < alone["dropped_in"] < len(host)
        assert (echoed["dropped_in"], echoed["HOST_HEARTBEAT"]) == (
            alone["dropped_in"],
            alone["HOST_HEARTBEAT"],
        )
        assert echoed["controller_frames"] == len(host) and echoed["STATUS"] == 0
    finally:
        for m in mocks:
            m.stop()
            m.bus.shutdown()


IGNORED = (
    "malformed",
    "unknown_id",
    "stale",
    "before_ack",
    "host_frames",
)  # the host's counters of frames it skips


def _requests(ident: int, data: bytes) -> bool:
    """A random frame that decodes as a host's request (another host's: this one did not send it)."""
    try:
        decoded = CODEC.decode(can.Message(arbitration_id=ident, data=data, is_extended_id=False))
    except ProtocolError:
        return False
    return decoded is not None and decoded[0] in ("DRIVE_CMD", "RESET_REQ")


def _answers(ident: int, data: bytes, seq: int) -> bool:
    """A random frame that decodes as an answer to request ``seq`` is taken, not counted as junk."""
    try:
        decoded = CODEC.decode(can.Message(arbitration_id=ident, data=data, is_extended_id=False))
    except ProtocolError:
        return False
    return decoded is not None and int(decoded[1].get("seq", -1)) == seq


class InjectBus(can.BusABC):
    """A bus that swallows what is sent and hands out injected frames once something has been
    sent after their injection: they arrive while the host waits for an answer."""

    def __init__(self) -> None:
        self.inject: list[can.Message] = []
        self.released = False
        self.channel_info = "inject"
        super().__init__(channel="inject")

    def arrive_after_next_send(self, frames: list[can.Message]) -> None:
        self.inject[:] = frames
        self.released = False

    def send(self, msg, timeout=None):
        self.released = True

    def _recv_internal(self, timeout):
        if self.inject and self.released:
            return self.inject.pop(0), False
        return None, False


@pytest.fixture(scope="module")
def fuzz_host() -> Iterator[CanRobot]:
    """One host for the fuzzed examples (a fixture, not a module global: a parallel run may leave
    the module and come back to it)."""
    robot = CanRobot(bus=InjectBus(), retry_s=1.0)
    yield robot
    robot.close()
    robot.bus.shutdown()


@pytest.fixture(scope="module")
def fuzz_mock() -> Iterator[MockController]:
    mock = MockController(OPEN, InjectBus())
    yield mock
    mock.stop()
    mock.bus.shutdown()


def test_sim_trained_network_goes_on_training_over_can(tmp_path: Path) -> None:
    from trc.cli.backends import sim_factory
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    out = tmp_path / "run"
    first = train(PAPER, out, TrainConfig(trials=2, seed=3), sim_factory())
    size = first.learner.net.size
    resumed = train(PAPER, out, TrainConfig(trials=3, seed=3), lambda w: can_robot(w), resume=True)
    assert [r.trial for r in read_rows(out / "trials.csv")] == [1, 2, 3]
    assert resumed.learner.net.size >= size and resumed.learner.trial == 3


@pytest.mark.parametrize("suffix", [".asc", ".log", ".blf"])
def test_logged_run_replays_to_the_live_estimate(tmp_path: Path, suffix: str) -> None:
    from trc.experiment.replay import replay_file
    from trc.method.estimator import PoseEstimator

    log = tmp_path / f"run{suffix}"
    with can_robot(OPEN, robot_kwargs={"log": log}) as robot:
        est = PoseEstimator(robot.spec)
        est.reset(OPEN.home, robot.reset(OPEN.home))
        for k in range(6):
            est.update(robot.step(Command(0.3, 0.05 * k)))
    path = replay_file(log)
    assert len(path) == 8 and {p["trial"] for p in path} == {1}  # and the stop commanded on closing
    assert path[6]["x"] == pytest.approx(est.pose.x, abs=1e-9)
    assert path[6]["y"] == pytest.approx(est.pose.y, abs=1e-9)


def test_a_log_of_the_bus_keeps_two_host_connections_apart(tmp_path: Path) -> None:
    """python-can's logger on the bus of one controller records every host connection of a run (its
    training, then its evaluation), each numbering its requests from its own start: the second's
    numbers, answered by the first a moment ago, are its own periods, not repeats."""
    from trc.experiment.replay import replay_file
    from trc.method.estimator import PoseEstimator

    channel, log = virtual_channel(), tmp_path / "bus.asc"
    listener, mock_bus = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    logger = can.Logger(str(log))
    notifier = can.Notifier(listener, [logger])
    ends = []
    try:
        with MockController(OPEN, mock_bus):
            for first_seq, turn in ((10, 0.1), (12, -0.2)):  # the second's numbers are the first's
                with CanRobot(interface="virtual", channel=channel, first_seq=first_seq) as robot:
                    est = PoseEstimator(robot.spec)
                    est.reset(OPEN.home, robot.reset(OPEN.home))
                    for _ in range(6):
                        est.update(robot.step(Command(0.3, turn)))
                    ends.append(est.pose)
            time.sleep(0.2)  # the logger's thread has written the last answer
    finally:
        notifier.stop()
        logger.stop()
        listener.shutdown()
        mock_bus.shutdown()
    path = replay_file(log)
    # each: the relocation, 6 periods and the one of the stop it commands on closing
    assert [p["trial"] for p in path] == [1] * 8 + [2] * 8
    assert [p["connection"] for p in path] == [1] * 8 + [2] * 8
    for trial, end in zip((1, 2), ends, strict=True):
        last = [p for p in path if p["trial"] == trial][6]
        assert (last["x"], last["y"]) == (pytest.approx(end.x, abs=1e-9), pytest.approx(end.y, abs=1e-9))


def test_a_log_holds_the_answer_to_the_stop_a_closing_host_commands(tmp_path: Path) -> None:
    log = tmp_path / "run.asc"
    with can_robot(OPEN, robot_kwargs={"log": log}) as robot:
        robot.reset(OPEN.home)
        robot.step(Command(0.3, 0.0))
    from trc.experiment.replay import read_log

    frames = [d for d in (CODEC.decode(m) for m in read_log(log).messages) if d is not None]
    stop = max(i for i, (name, _) in enumerate(frames) if name == "DRIVE_CMD")
    assert frames[stop][1]["speed"] == 0.0 and frames[stop][1]["turn_rate"] == 0.0
    answer = [name for name, sig in frames[stop + 1 :] if sig["seq"] == frames[stop][1]["seq"]]
    assert sorted(answer) == sorted(CODEC.period_frames)  # all 8 of the period that runs the stop


def wait_for_banner(
    capsys: pytest.CaptureFixture[str], server: threading.Thread, within_s: float = 30.0
) -> str:
    """What ``trc mock-controller`` (in ``server``) wrote on stderr up to its banner, which it
    prints once its simulator is loaded and its ``--seconds`` start running."""
    err, deadline = "", time.monotonic() + within_s
    while "mock controller on" not in err:
        assert server.is_alive() and time.monotonic() < deadline, f"no banner: {err!r}"
        time.sleep(0.02)
        err += capsys.readouterr().err
    return err


def test_mock_controller_command_serves_a_host(capsys: pytest.CaptureFixture[str]) -> None:
    from trc.cli import main

    channel = virtual_channel()
    args = [
        "mock-controller",
        "--world",
        str(WORLDS_DIR / "open.toml"),
        "--interface",
        "virtual",
        "--channel",
        channel,
        "--lockstep",
        "--seconds",
        "2",
    ]
    server = threading.Thread(target=main, args=(args,))
    server.start()
    try:
        err = wait_for_banner(capsys, server)
        with CanRobot(interface="virtual", channel=channel) as robot:
            start = robot.reset(OPEN.home)
            moved = robot.step(Command(0.3, 0.0))
        assert (moved.encoder_ticks - start.encoder_ticks).min() > 500
    finally:
        server.join(timeout=5)
    assert "mock controller on" in err + capsys.readouterr().err


def test_noisy_training_over_can_matches_the_noisy_simulator(tmp_path: Path) -> None:
    from hal import NoiseLevel
    from trc.cli.backends import sim_factory
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows
    from trc.experiment.run.training import train

    cfg = TrainConfig(trials=2, seed=2, noise=NoiseLevel.REALISTIC)
    train(PAPER, tmp_path / "sim", cfg, sim_factory(noise=cfg.noise))
    train(PAPER, tmp_path / "can", cfg, lambda w: can_robot(w, noise=SensorNoise.realistic()))
    sim_rows, can_rows = (read_rows(tmp_path / d / "trials.csv") for d in ("sim", "can"))
    assert [(r.outcome, r.steps, r.total_reinforcement, r.neurons) for r in sim_rows] == [
        (r.outcome, r.steps, r.total_reinforcement, r.neurons) for r in can_rows
    ]


def test_mock_controller_command_takes_the_noise(capsys: pytest.CaptureFixture[str]) -> None:
    from hal.sim import SimRobot
    from trc.cli import main

    channel = virtual_channel()
    args = ["mock-controller", "--world", str(OPEN.path), "--interface", "virtual", "--channel", channel]
    server = threading.Thread(
        target=main, args=([*args, "--lockstep", "--noise", "realistic", "--seconds", "2"],)
    )
    server.start()
    try:
        err = wait_for_banner(capsys, server)
        with CanRobot(interface="virtual", channel=channel) as robot:
            still = robot.reset(OPEN.home, seed=3)
    finally:
        server.join(timeout=5)
    with SimRobot(OPEN, noise=SensorNoise.realistic()) as sim:
        expected = sim.reset(OPEN.home, seed=3)
    assert still.gyro_z == expected.gyro_z != 0.0  # a still gyro reads its bias and noise
    assert np.array_equal(still.sonar_ranges, expected.sonar_ranges)
    assert "noise realistic" in err + capsys.readouterr().err


def test_a_new_host_is_not_taken_for_a_repeat_of_the_last() -> None:
    """A host whose first request has the number of the last host's last one: the controller's
    answer to that one (the closing stop's period frames, which reach the new host's bus since it
    is open already) does not make the new host's relocation, which waits for its RESET_ACK."""
    from hal.sim import SimRobot

    there = Pose(2.0, 1.0, -math.pi / 2)  # facing the wall 1 m away: no reading of home's
    channel = virtual_channel()
    mock_bus = can.Bus(interface="virtual", channel=channel)
    try:
        with MockController(OPEN, mock_bus):
            first = CanRobot(interface="virtual", channel=channel, first_seq=0)
            second = CanRobot(interface="virtual", channel=channel, timeout_s=0.5, first_seq=1)
            with second:
                with first:
                    first.reset(OPEN.home)  # request 0; its closing stop is request 1
                start = second.reset(there)  # request 1 again
                moved = second.step(Command(0.3, 0.0))
            assert second.counters["before_ack"] == len(CODEC.period_frames)  # the stop's answer
            assert (moved.encoder_ticks - start.encoder_ticks).min() > 500
    finally:
        mock_bus.shutdown()
    with SimRobot(OPEN) as sim:
        sim.reset(OPEN.home)
        expected = sim.reset(there)
    assert np.array_equal(start.sonar_ranges, expected.sonar_ranges) and start.gyro_z == expected.gyro_z


def test_hosts_start_their_numbers_at_random_unless_told() -> None:
    firsts = set()
    for _ in range(20):
        with CanRobot(bus=InjectBus()) as robot:
            firsts.add((robot._seq + 1) % 256)
    assert len(firsts) > 1  # 20 equal draws of 256 would be a 1 in 256^19 chance
    with CanRobot(bus=InjectBus(), first_seq=255) as robot:
        assert robot._seq == 254
    for bad in (256, -1, True, 1.0):
        with pytest.raises(ValueError, match=r"CanRobot.first_seq: expected an integer in 0..255, got "):
            CanRobot(bus=InjectBus(), first_seq=bad)  # type: ignore[arg-type]


def test_two_hosts_on_one_controller_end_their_runs_with_one_line(tmp_path: Path) -> None:
    """Two hosts training on one bus against one controller: each sees the other's requests (on
    any bus every node gets every frame) and stops with ``SecondHost``, a one-line bus error that
    keeps what was written; neither exits with trials the other's commands shaped."""
    from hal import SecondHost
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.training import train

    channel = virtual_channel()
    mock_bus = can.Bus(interface="virtual", channel=channel)
    results: dict[str, BaseException | None] = {}

    def host(name: str) -> None:
        try:
            train(
                OPEN,
                tmp_path / name,
                TrainConfig(trials=3, seed=0),
                lambda w: CanRobot(interface="virtual", channel=channel),
            )
            results[name] = None
        except BaseException as exc:  # noqa: BLE001  (what each host ends with is the test's subject)
            results[name] = exc

    try:
        with MockController(OPEN, mock_bus):
            threads = [threading.Thread(target=host, args=(n,)) for n in ("a", "b")]
            for t in threads:
                t.start()
            for t in threads:
                t.join(timeout=60)
    finally:
        mock_bus.shutdown()
    assert set(results) == {"a", "b"}
    assert all(isinstance(e, SecondHost) for e in results.values()), results
    assert all("another host on" in str(e) or "second host" in str(e) for e in results.values())


def test_a_controller_tells_its_host_of_a_second_host() -> None:
    """Where a host does not see the other's frames (a bus that does not hand them to it), the
    controller does: requests numbered not on from the one before, three of eight, set
    ``STATUS.errors`` bit 3 until the next relocation, and the host stops with ``SecondHost``."""
    from hal import SecondHost

    channel = virtual_channel()
    mock_bus = can.Bus(interface="virtual", channel=channel)
    try:
        with MockController(OPEN, mock_bus) as mock:
            with CanRobot(interface="virtual", channel=channel, first_seq=10, timeout_s=1.0) as robot:
                robot.reset(OPEN.home)  # request 10
                robot.step(Command(0.3, 0.0))  # 11
                assert not mock.errors & Errors.SECOND_HOST
                for seq in (100, 120, 150):  # another host's requests, as the controller gets them
                    mock.handle(CODEC.drive(seq, Command(0.3, 0.0)))
                assert mock.errors & Errors.SECOND_HOST and mock.counters["second_host"] == 1
                robot._seq = 150  # the next request follows the last the controller saw: no repeat
                with pytest.raises(SecondHost, match="reports the requests of a second host"):
                    robot.step(Command(0.3, 0.0))
                robot.reset(OPEN.home)  # a relocation starts the numbering anew
                assert not mock.errors & Errors.SECOND_HOST
                robot.step(Command(0.3, 0.0))
    finally:
        mock_bus.shutdown()


def test_frames_of_a_host_gone_before_this_one_spoke_are_not_a_second_host() -> None:
    """A host's requests on the bus from before this host's first request (a host that has just
    closed) are counted, not taken for a second host; a heartbeat or a frame that does not decode
    neither."""
    channel = virtual_channel()
    mock_bus = can.Bus(interface="virtual", channel=channel)
    try:
        with MockController(OPEN, mock_bus):
            late = CanRobot(interface="virtual", channel=channel, timeout_s=1.0)
            with CanRobot(interface="virtual", channel=channel, timeout_s=1.0) as early:
                early.reset(OPEN.home)
            with late:
                late.reset(OPEN.home)
                other = can.Bus(interface="virtual", channel=channel)
                try:
                    other.send(CODEC.heartbeat(3))
                    other.send(
                        can.Message(
                            arbitration_id=CODEC.id_of("DRIVE_CMD"), data=b"\x01", is_extended_id=False
                        )
                    )
                finally:
                    other.shutdown()
                late.step(Command(0.3, 0.0))
                assert late.counters["other_host_frames"] >= 4  # early's, the heartbeat, the short frame
    finally:
        mock_bus.shutdown()
