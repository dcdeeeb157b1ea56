"""The CAN backend: the robot interface over a CAN bus to the TRC's controller (python-can).

Each ``read`` sends ``DRIVE_CMD`` with the held command and a new sequence number and collects
the period's sensor frames tagged with it; a repeated request recovers lost frames. Every
request takes a sequence number of its own, the stop commanded after a timeout too, so the
controller never mistakes a new request for a repeat of one it answered; a host's first number
is drawn at random, and a relocation's period frames count only after its ``RESET_ACK``, so frames
a controller still tags with an earlier host's number do not make this host's reading. Bus
settings come from the arguments or from python-can's own configuration (``CAN_INTERFACE``,
``CAN_CHANNEL``, ``can.ini``). Unknown IDs and malformed frames are counted and ignored; a
python-can error surfaces as one ``CanBusError``; a controller that stays silent raises
``HardwareTimeout`` after a stop command, which the robot then holds until the next ``write``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import secrets
import time
from collections import Counter, deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import numpy as np

from hal.errors import CanBusError, HardwareTimeout, ProtocolError, SecondHost
from hal.protocol import Codec, Errors, PeriodAssembler
from hal.robot import Robot
from hal.spec import RobotSpec
from hal.types import STOP, Command, Pose, Reading

#: python-can's ``udp_multicast`` channel when none is configured: an IPv6 group of
#: interface-local scope (ff01::/16), which the kernel delivers to the processes of this machine
#: and never sends on a network (nor announces there), so two shells meet as on a ``vcan0``.
UDP_LOCAL_GROUP = "ff01::7472:6300"
SENT_KEPT = 32  # frames a host remembers sending, to tell its own echoes from another host's


def open_bus(
    interface: str | None = None, channel: str | None = None, bitrate: int | None = None, **kwargs: Any
) -> can.BusABC:
    """A python-can bus; settings left ``None`` come from python-can's configuration.

    ``udp_multicast`` (python-can's bus between processes, which needs ``msgpack``: the extra
    ``can-udp``) defaults to ``UDP_LOCAL_GROUP``; give a channel such as ``239.74.163.2`` to
    reach other machines.
    """
    given: dict[str, Any] = {
        k: v
        for k, v in (("interface", interface), ("channel", channel), ("bitrate", bitrate))
        if v is not None
    }
    try:
        config = dict(can.util.load_config(config={**given, **kwargs}))
        if config.get("interface") == "udp_multicast":
            if not config.get("channel"):
                config["channel"] = UDP_LOCAL_GROUP
            if importlib.util.find_spec("msgpack") is None:
                raise ImportError(
                    'udp_multicast needs msgpack (in trc\'s directory: pip install ".[can-udp]")'
                )
        return can.Bus(**config)
    except (can.CanError, OSError, ValueError, ImportError) as exc:
        raise CanBusError(f"cannot open the CAN bus {given or '(python-can configuration)'}: {exc}") from None


def describe_bus(bus: can.BusABC) -> str:
    """Where ``bus`` is, for messages: python-can's channel info, or a UDP group and port."""
    multicast = getattr(bus, "_multicast", None)  # python-can's udp_multicast keeps them there
    if multicast is not None and hasattr(multicast, "group"):
        return f"udp_multicast {multicast.group} port {multicast.port}"
    return str(bus.channel_info)


def free_log_path(path: str | Path) -> Path:
    """``path``, or when a file is there already the first free ``NAME.1.SUFFIX``,
    ``NAME.2.SUFFIX``, ... beside it (the number goes before ``.asc``, ``.blf``, ``.log`` and a
    ``.gz`` after them), created empty so no other recording takes it: a log is never
    overwritten."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffixes = path.suffixes[-2:] if path.suffix.lower() == ".gz" else path.suffixes[-1:]
    ending = "".join(suffixes)
    stem = path.name[: len(path.name) - len(ending)] if ending else path.name
    for k in range(0, 10_000):
        candidate = path if k == 0 else path.with_name(f"{stem}.{k}{ending}")
        try:
            fd = os.open(candidate, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return candidate
    raise CanBusError(f"{path}: no free numbered name beside it for the CAN log")


class CanLog:
    """All traffic of a bus into a python-can log file (.asc, .blf or candump .log by suffix).

    An existing file is never overwritten: the log goes to the next free numbered name beside
    it (``free_log_path``), which ``path`` then holds.
    """

    def __init__(self, path: str | Path) -> None:
        self.requested = Path(path)
        self.path = free_log_path(path)
        self._logger = can.Logger(str(self.path))

    def __call__(self, msg: can.Message, sent: bool) -> None:
        if sent:
            msg = can.Message(
                timestamp=time.time(),
                arbitration_id=msg.arbitration_id,
                data=msg.data,
                is_extended_id=msg.is_extended_id,
                is_rx=False,
                channel=msg.channel,
            )
        self._logger.on_message_received(msg)

    def close(self) -> None:
        self._logger.stop()


class CanRobot(Robot):
    """The TRC robot behind its controller on a CAN bus.

    Args:
        spec: the robot; default ``RobotSpec.from_urdf()`` (the controller's robot).
        interface, channel, bitrate: python-can bus settings (``None``: its configuration).
        bus: an open bus to use instead (it is not shut down on close).
        timeout_s: how long a period's frames may take before ``HardwareTimeout``; default
            three control periods.
        retry_s: after this long without the full set, the request is sent again.
        log: a path for ``CanLog``.
        on_close: called after the robot is closed (e.g. to stop an in-process mock).
        first_seq: the sequence number of the first request (0-255); default one drawn at
            random, so a new host is unlikely to share the number a controller still tags its
            periods with for the last host.
        idle: called each time the host is about to wait for a frame (a controller served from
            this thread, ``hal.mock.mock_robot``).
    """

    def __init__(
        self,
        spec: RobotSpec | None = None,
        *,
        interface: str | None = None,
        channel: str | None = None,
        bitrate: int | None = None,
        bus: can.BusABC | None = None,
        timeout_s: float | None = None,
        retry_s: float = 0.2,
        log: str | Path | None = None,
        on_close: Callable[[], None] | None = None,
        first_seq: int | None = None,
        idle: Callable[[], object] | None = None,
        **bus_kwargs: Any,
    ) -> None:
        if first_seq is not None and (
            isinstance(first_seq, bool) or not isinstance(first_seq, int) or not 0 <= first_seq <= 255
        ):
            raise ValueError(f"CanRobot.first_seq: expected an integer in 0..255, got {first_seq!r}")
        super().__init__(spec or RobotSpec.from_urdf())
        self.codec = Codec(self.spec)
        self._own_bus = bus is None
        self.bus = bus if bus is not None else open_bus(interface, channel, bitrate, **bus_kwargs)
        self.timeout_s = timeout_s if timeout_s is not None else 3 * self.spec.control_period_s
        self.retry_s = retry_s
        self.counters: Counter[str] = Counter()
        self.controller_status: dict[str, Any] = {}
        try:
            self._log = CanLog(log) if log is not None else None
        except BaseException:
            if self._own_bus:
                self.bus.shutdown()
            raise
        # The number before the first request's. A controller in real time goes on tagging its
        # periods with the last host's number, so hosts that all started at one number would
        # meet the last host's frames under their own first one. The start comes from the OS's
        # entropy (``secrets``), not from a seeded generator, since no result depends on it:
        # the readings are the same whatever the numbers.
        start = secrets.randbelow(256) if first_seq is None else first_seq
        self._seq = (start - 1) % 256
        self._heartbeats = 0
        self._answered = False  # whether the controller answered the last request
        self._ticks: np.ndarray | None = None
        self._on_close = on_close
        self._idle = idle
        self._sent: deque[tuple[int, bytes]] = deque(maxlen=SENT_KEPT)  # the frames sent last
        self._first_sent: float | None = None  # when this host sent its first frame [s since the epoch]

    @property
    def log_path(self) -> Path | None:
        """The file this robot's traffic is recorded in (``None``: not recorded)."""
        return self._log.path if self._log is not None else None

    # -- traffic ------------------------------------------------------------------------------
    def _send(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
        except can.CanError as exc:
            raise CanBusError(f"CAN send failed on {describe_bus(self.bus)}: {exc}") from None
        self.counters["sent"] += 1
        self._sent.append((msg.arbitration_id, bytes(msg.data)))
        if self._first_sent is None:
            self._first_sent = time.time()
        if self._log is not None:
            self._log(msg, sent=True)

    def _recv(self, timeout: float) -> can.Message | None:
        """The next frame from the controller's side within ``timeout`` [s], or ``None``.

        Frames with a host's IDs that this host sent are counted and skipped: a bus such as
        python-can's ``udp_multicast`` echoes every frame to its sender. Any other is another
        host's, which ends the run (``SecondHost``): the controller's answers would be its too.
        """
        deadline = time.monotonic() + max(timeout, 0.0)
        while True:
            try:
                msg = None
                if self._idle is not None:  # frames waiting first; the controller's turn when none
                    msg = self.bus.recv(timeout=0.0)
                    if msg is None:
                        self._idle()
                if msg is None:
                    msg = self.bus.recv(timeout=max(deadline - time.monotonic(), 0.0))
            except can.CanError as exc:
                raise CanBusError(f"CAN receive failed on {describe_bus(self.bus)}: {exc}") from None
            if msg is None:
                return None
            self.counters["received"] += 1
            if self.codec.sent_by_host(msg):
                if (msg.arbitration_id, bytes(msg.data)) not in self._sent:
                    self._other_host(msg)
                self.counters["host_frames"] += 1
                continue
            if self._log is not None:
                self._log(msg, sent=False)
            return msg

    def _other_host(self, msg: can.Message) -> None:
        """A host's frame that this host did not send: a request of another host (a ``DRIVE_CMD``
        or ``RESET_REQ`` that decodes, sent since this host's first request) ends the run
        (``SecondHost``); anything else is counted (``other_host_frames``): a heartbeat, a frame
        that does not decode, a previous host's last words."""
        self.counters["other_host_frames"] += 1
        try:
            decoded = self.codec.decode(msg)
        except ProtocolError:
            return
        since = self._first_sent
        stale = since is None or (msg.timestamp and msg.timestamp < since)
        if decoded is None or decoded[0] not in ("DRIVE_CMD", "RESET_REQ") or stale:
            return
        self._command = STOP
        raise SecondHost(
            f"CAN: another host on {describe_bus(self.bus)}: its {decoded[0]} (request "
            f"{int(decoded[1]['seq'])}), which this host did not send; one controller answers one host"
        )

    def _request(self, frames: list[can.Message], want_ack: bool, timeout: float | None) -> Reading:
        """Send ``frames`` (tagged ``self._seq``) and wait for the answer; resend on silence."""
        seq = self._seq
        wait = timeout if timeout is not None else self.timeout_s
        # Frames waiting before the request is sent cannot answer it, whatever their number says
        # (a previous host's controller, or noise that decodes): taken in, counted, not used; for
        # at most the request's own wait, on a bus that never falls quiet.
        quiet_by = time.monotonic() + wait
        while time.monotonic() < quiet_by and self._recv(0.0) is not None:
            self.counters["stale"] += 1
        deadline = time.monotonic() + wait
        assembler = PeriodAssembler(self.codec, seq)
        acked = not want_ack
        for frame in frames:
            self._send(frame)
        next_retry = time.monotonic() + self.retry_s
        while True:
            now = time.monotonic()
            if now >= deadline:
                self.counters["timeouts"] += 1
                self._answered = False
                # The stop is a request of its own: with a fresh sequence number, or a
                # controller that did answer would take the next request for a repeat. It is
                # held too, so a read without a new command does not drive on.
                self._command = STOP
                with contextlib.suppress(CanBusError):
                    self._send(self.codec.drive(self._next_seq(), STOP))
                missing = [n for n in self.codec.period_frames if n not in assembler.frames]
                if not acked:
                    missing.insert(0, "RESET_ACK")
                expected = len(self.codec.period_frames) + int(want_ack)
                got = "none of it arrived" if len(missing) == expected else f"missing {', '.join(missing)}"
                raise HardwareTimeout(
                    f"CAN: no answer to request {seq} within {wait:.2f} s ({got}); stop commanded"
                )
            if now >= next_retry:
                self.counters["retries"] += 1
                for frame in frames:
                    self._send(frame)
                next_retry = now + self.retry_s
            msg = self._recv(min(deadline, next_retry) - now)
            if msg is None:
                continue
            try:
                decoded = self.codec.decode(msg)
            except ProtocolError:
                self.counters["malformed"] += 1
                continue
            if decoded is None:
                self.counters["unknown_id"] += 1
                continue
            name, signals = decoded
            if int(signals.get("seq", -1)) != seq:
                self.counters["stale"] += 1
                continue
            if name == "RESET_ACK":
                acked = True
            elif not acked:
                # The controller acknowledges a relocation before the period frames at the new
                # pose; frames with this number before it are of another host's request.
                self.counters["before_ack"] += 1
                continue
            else:
                assembler.add(name, signals)
            if acked and assembler.complete:
                self.controller_status = dict(assembler.status)
                if int(assembler.status.get("errors", 0)) & Errors.SECOND_HOST:
                    self._command = STOP
                    raise SecondHost(
                        f"CAN: the controller on {describe_bus(self.bus)} reports the requests of a second "
                        "host (STATUS errors bit 3); one controller answers one host"
                    )
                reading = assembler.reading(self._ticks)
                self._ticks = reading.encoder_ticks.copy()
                self._answered = True
                return reading

    def _await_answer(self, seq: int, wait: float) -> None:
        """Take in (and so log) the period frames answering request ``seq``, for at most ``wait``
        [s]: a request sent without waiting for its reading, as the stop on closing."""
        assembler = PeriodAssembler(self.codec, seq)
        deadline = time.monotonic() + wait
        while not assembler.complete and (left := deadline - time.monotonic()) > 0:
            msg = self._recv(left)
            if msg is None:
                return
            try:
                decoded = self.codec.decode(msg)
            except ProtocolError:
                continue
            if decoded is not None:
                assembler.add(*decoded)  # only the period frames tagged seq count

    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) % 256
        return self._seq

    # -- backend hooks ------------------------------------------------------------------------------
    def _reset(self, pose: Pose, seed: int | None) -> Reading:
        seq = self._next_seq()
        frames = []  # the controller stops the wheels itself to relocate
        if seed is not None:
            frames.append(self.codec.seed(seq, seed))
        frames.append(self.codec.reset(seq, pose))
        return self._request(frames, want_ack=True, timeout=None)

    def _write(self, command: Command) -> None:
        pass  # held, and sent with the next period's request

    def _read(self, timeout: float | None) -> Reading:
        seq = self._next_seq()
        self._heartbeats += 1
        frames = [self.codec.drive(seq, self.command), self.codec.heartbeat(self._heartbeats)]
        return self._request(frames, want_ack=False, timeout=timeout)

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            stop = self._next_seq()
            self._send(self.codec.drive(stop, STOP))
            if self._log is not None and self._answered:
                # the controller runs the stop as a period: its answer belongs in the log too
                self._await_answer(stop, self.spec.control_period_s + self.retry_s)
        if self._log is not None:
            self._log.close()
        if self._own_bus:
            with contextlib.suppress(Exception):
                self.bus.shutdown()
        if self._on_close is not None:
            self._on_close()
