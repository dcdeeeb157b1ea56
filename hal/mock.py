"""A mock TRC controller: the PyBullet simulation answering on a CAN bus, as the robot would.

Hardware in the loop without the hardware. In lockstep mode one ``DRIVE_CMD`` with a new
sequence number advances the simulation by one control period and is answered with that
period's frames (deterministic, for tests and fast training); in real-time mode the controller
runs periods from its own clock, applying the latest command. Either way it stops the wheels
when no valid command has arrived for ``command_timeout_periods`` periods (the watchdog of
ODrive and VESC, ROS diff_drive_controller's ``cmd_vel_timeout``) and says so in ``STATUS``.

Usable from Python, in a thread (``with MockController(world, bus): ...``), with a host of its
own (``mock_robot(world)``: a ``CanRobot`` whose closing stops the controller), or as
``trc mock-controller``.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import Counter, deque
from pathlib import Path
from typing import Any

import can
import numpy as np

from hal.canbus import CanRobot, open_bus
from hal.errors import ProtocolError
from hal.noise import SensorNoise, check_seed
from hal.protocol import Codec, Errors, State
from hal.sim import SimConfig, SimRobot
from hal.spec import RobotSpec
from hal.types import STOP, Command, Pose, Reading
from hal.world import World, load_world

SECOND_HOST_WINDOW = 8  # the last requests the controller looks back over for a second host
SECOND_HOST_JUMPS = 3  # requests among them not numbered on from the one before: two hosts


class MockController:
    """The controller's side of the protocol, over a ``SimRobot``.

    Args:
        world: the world to simulate (a ``World`` or a path).
        bus: the bus to answer on (not shut down by the mock).
        lockstep: one period per new command, else real time.
        command_timeout_periods: the watchdog, in control periods.
        noise: the simulated robot's sensor errors; default none.
        noise_seed: seeds them until the host seeds a relocation (``SIM_SEED``).
        drop_rate: fraction of frames lost at random, both ways (a lossy bus, for tests).
        seed: seeds the frame losses.
    """

    def __init__(
        self,
        world: World | str | Path,
        bus: can.BusABC,
        *,
        spec: RobotSpec | None = None,
        lockstep: bool = True,
        noise: SensorNoise | None = None,
        noise_seed: int | None = None,
        sim_config: SimConfig | None = None,
        command_timeout_periods: float = 2.0,
        drop_rate: float = 0.0,
        seed: int = 0,
    ) -> None:
        check_seed(noise_seed, "MockController.noise_seed")
        self.world = world if isinstance(world, World) else load_world(world)
        self.sim = SimRobot(self.world, spec=spec, config=sim_config, noise=noise, seed=noise_seed)
        self.spec = self.sim.spec
        self.codec = Codec(self.spec)
        self.bus = bus
        self.lockstep = lockstep
        self.period_s = self.spec.control_period_s
        self.command_timeout_s = command_timeout_periods * self.period_s
        self.drop_rate = drop_rate
        self._drops = np.random.default_rng(seed)
        self.counters: Counter[str] = Counter()
        self.state = State.IDLE
        self.errors = Errors.NONE
        self._seq = -1  # last request answered
        self._jumps: deque[bool] = deque(maxlen=SECOND_HOST_WINDOW)  # requests not numbered on
        self._request: tuple[int, bytes] | None = None  # that request's frame: ID and payload
        self._answer: list[can.Message] = []
        self._pending_seed: tuple[int, int] | None = None  # (seq, seed) of the next RESET_REQ
        self._command = STOP
        self._command_seq = 0
        self._command_time = -float("inf")
        self._reading: Reading | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- bus ----------------------------------------------------------------------------------------
    def _lost(self) -> bool:
        return self.drop_rate > 0 and bool(self._drops.random() < self.drop_rate)

    def _send(self, frames: list[can.Message]) -> None:
        for frame in frames:
            if self._lost():
                self.counters["dropped_out"] += 1
                continue
            try:
                self.bus.send(frame)
                self.counters["sent"] += 1
            except can.CanError:
                self.counters["send_errors"] += 1

    def _answer_period(self, seq: int, reading: Reading, extra: list[can.Message] | None = None) -> None:
        self._reading = reading
        self._answer = [
            *(extra or []),
            *self.codec.period(seq, reading, self.state, self.errors, self.counters["bad_frames"]),
        ]
        self._seq = seq
        self._send(self._answer)

    # -- handling -------------------------------------------------------------------------------------
    def handle(self, frame: can.Message) -> None:
        """React to one frame from the host.

        Frames with a controller's IDs (ours, echoed by the bus, or another controller's) are
        counted as ``controller_frames`` and nothing else, before the simulated losses draw: the
        drop pattern of the host's frames does not depend on how the echoes fall between them.
        """
        if self.codec.sent_by_controller(frame):
            self.counters["controller_frames"] += 1
            return
        if self._lost():
            self.counters["dropped_in"] += 1
            return
        try:
            decoded = self.codec.decode(frame)
        except ProtocolError:
            decoded = None
        if decoded is None:
            self.counters["bad_frames"] += 1
            self.errors |= Errors.BAD_FRAME
            return
        name, sig = decoded
        self.counters[name] += 1
        if name == "HOST_HEARTBEAT":
            return
        seq = int(sig["seq"])
        if name == "SIM_SEED":
            # The seed belongs to the RESET_REQ of its seq; the seed of a reset already
            # answered (the host's retry) is not kept for a later one.
            answered = self._request is not None and self._request[0] == self.codec.id_of("RESET_REQ")
            if not (answered and seq == self._seq):
                self._pending_seed = (seq, int(sig["seed"]))
            return
        request = (frame.arbitration_id, bytes(frame.data))
        if seq == self._seq and request == self._request:
            # the host lost our answer and asks again: repeat it, do not act twice (a request
            # that only shares the seq, from a host started again, is a new one)
            self.errors |= Errors.REPEATED_SEQ
            self.counters["repeats"] += 1
            self._send(self._answer)
            return
        self._watch_numbering(name, seq)
        self._request = request
        if name == "RESET_REQ":
            pose = Pose(float(sig["x"]), float(sig["y"]), float(sig["heading"]))
            self._command, self._command_time = STOP, time.monotonic()
            self._command_seq = seq  # real time: the periods from here on answer this request
            seed = self._pending_seed[1] if self._pending_seed and self._pending_seed[0] == seq else None
            self._pending_seed = None
            reading = self.sim.reset(pose, seed=seed)
            self.state, self.errors = State.IDLE, Errors.NONE
            self._answer_period(seq, reading, [self.codec.reset_ack(seq)])
        elif name == "DRIVE_CMD":
            self._command = Command(float(sig["speed"]), float(sig["turn_rate"]))
            self._command_seq, self._command_time = seq, time.monotonic()
            if self.state == State.STOPPED:
                self.state, self.errors = State.DRIVING, self.errors & ~Errors.COMMAND_TIMEOUT
            if self.lockstep:
                self.state = State.DRIVING
                self._answer_period(seq, self.sim.step(self._command))

    def _watch_numbering(self, name: str, seq: int) -> None:
        """A host numbers its requests on, one by one (a repeat is a request again, a restarted host
        starts anew at a relocation): where, since the last relocation, ``SECOND_HOST_JUMPS`` of the
        last ``SECOND_HOST_WINDOW`` requests did not follow the one before, two hosts' requests
        interleave, and ``STATUS`` says so until the next relocation (``Errors.SECOND_HOST``)."""
        if name == "RESET_REQ":
            self._jumps.clear()
            return
        if self._seq >= 0:
            self._jumps.append(seq != (self._seq + 1) % 256)
        if sum(self._jumps) >= SECOND_HOST_JUMPS and not self.errors & Errors.SECOND_HOST:
            self.counters["second_host"] += 1
            self.errors |= Errors.SECOND_HOST

    def run_period(self) -> None:
        """One real-time control period: the watchdog, then the physics, then the frames."""
        if time.monotonic() - self._command_time > self.command_timeout_s:
            if self._command != STOP or self.state != State.STOPPED:
                self.counters["command_timeouts"] += 1
            self._command = STOP
            self.state = State.STOPPED
            self.errors |= Errors.COMMAND_TIMEOUT
        elif self.state != State.STOPPED:
            self.state = State.DRIVING
        self._answer_period(self._command_seq, self.sim.step(self._command))

    def poll(self) -> int:
        """Answer the frames that have arrived, without waiting: a lockstep controller served from
        its host's own thread (``mock_robot`` on python-can's virtual bus, whose frames arrive as
        they are sent); how many it handled."""
        handled = 0
        while True:
            try:
                frame = self.bus.recv(timeout=0.0)
            except can.CanError:
                self.counters["recv_errors"] += 1
                return handled
            if frame is None:
                return handled
            self.handle(frame)
            handled += 1

    def serve(self, stop: threading.Event | None = None, poll_s: float = 0.005) -> None:
        """Answer until ``stop`` is set."""
        stop = stop or self._stop
        next_period = time.monotonic() + self.period_s
        while not stop.is_set():
            wait = poll_s if self.lockstep else max(0.0, min(poll_s, next_period - time.monotonic()))
            try:
                frame = self.bus.recv(timeout=wait)
            except can.CanError:
                self.counters["recv_errors"] += 1
                frame = None
            if frame is not None:
                self.handle(frame)
            if not self.lockstep and time.monotonic() >= next_period:
                self.run_period()
                next_period += self.period_s

    # -- thread ---------------------------------------------------------------------------------------
    def start(self) -> MockController:
        self._stop.clear()
        self._thread = threading.Thread(target=self.serve, name="trc-mock-controller", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        with contextlib.suppress(Exception):
            self.sim.close()

    def __enter__(self) -> MockController:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def true_pose(self) -> Pose:
        """The simulator's truth (the test's view, not the host's)."""
        return self.sim.true_pose()


class MockedRobot(CanRobot):
    """A ``CanRobot`` whose controller is ``mock``, in a thread of this process (``mock_robot``)."""

    mock: MockController


def mock_robot(
    world: World | str | Path,
    interface: str = "virtual",
    channel: str | None = None,
    bitrate: int | None = None,
    *,
    controller: type[MockController] = MockController,
    robot_kwargs: dict[str, Any] | None = None,
    **mock_kwargs: Any,
) -> MockedRobot:
    """A host and its mock controller on a bus (``interface``, ``channel``, ``bitrate``, as
    ``open_bus`` takes them): the ``controller`` (``mock_kwargs`` to it) answers, and closing the
    robot (``robot_kwargs`` to ``CanRobot``) stops it and shuts its bus. Where either cannot be
    made, nothing is left running.

    A lockstep controller on python-can's virtual bus answers in the host's own thread, each time
    the host waits for frames (``MockController.poll``, the host's ``idle``): the same frames on
    the same bus, without two threads handing the interpreter to each other twice a period. Any
    other (real time, or a bus whose frames take time to arrive) answers in a thread of its own.
    """
    inline = interface == "virtual" and mock_kwargs.get("lockstep", True)
    mock_bus = open_bus(interface, channel, bitrate)
    try:
        mock = controller(world, mock_bus, **mock_kwargs)
        if not inline:
            mock.start()
    except BaseException:
        mock_bus.shutdown()
        raise

    def stop() -> None:
        try:
            mock.stop()
        finally:
            mock_bus.shutdown()

    try:
        robot = MockedRobot(
            interface=interface,
            channel=channel,
            bitrate=bitrate,
            on_close=stop,
            idle=mock.poll if inline else None,
            **(robot_kwargs or {}),
        )
    except BaseException:
        stop()
        raise
    robot.mock = mock
    return robot
