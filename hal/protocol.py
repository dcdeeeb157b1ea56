"""The TRC controller's CAN protocol: ``hal/trc.dbc``, encoded and decoded with cantools.

Classic CAN, 11-bit IDs, little-endian signals. Each control period the host sends
``DRIVE_CMD`` with a new sequence number (and ``HOST_HEARTBEAT``); the controller answers
with the period's sensor frames, all tagged with that number: ``SONAR_A``..``SONAR_E`` (three
ranges each), ``BUMPER_GYRO``, ``ENCODERS`` and, last, ``STATUS`` (also its heartbeat). A
relocation is ``SIM_SEED`` (mock only) and ``RESET_REQ``, answered by ``RESET_ACK`` and the
period frames at rest. A repeated sequence number asks for the last answer again; that is how
the host recovers lost frames. See ``hal/PROTOCOL.md`` for the frame table and the bus load.

Quantization: ranges 1 mm, yaw rate and turn rate 1e-4 rad/s, speed 1 mm/s, pose 1 mm and
1e-4 rad, time stamps 1 ms; encoder counts wrap at 24 bits and are unwrapped by the host.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum, IntFlag
from importlib import resources
from pathlib import Path
from typing import Any

import can
import cantools
import numpy as np

from hal.errors import ProtocolError
from hal.spec import RobotSpec
from hal.types import Command, Pose, Reading

DBC_PATH = Path(str(resources.files("hal") / "trc.dbc"))  # inside the package (importlib.resources)
SONARS_PER_FRAME = 3
ENCODER_BITS = 24
SONAR_FRAMES = ("SONAR_A", "SONAR_B", "SONAR_C", "SONAR_D", "SONAR_E")
PERIOD_FRAMES = (*SONAR_FRAMES, "BUMPER_GYRO", "ENCODERS", "STATUS")


class State(IntEnum):
    """Controller state (``STATUS.state``)."""

    BOOT = 0
    IDLE = 1
    DRIVING = 2
    STOPPED = 3  # the command timed out; wheels stopped
    FAULT = 4


class Errors(IntFlag):
    """Controller error flags (``STATUS.errors``)."""

    NONE = 0
    COMMAND_TIMEOUT = 1  # no valid command within the timeout; wheels stopped
    BAD_FRAME = 2  # a frame with an unknown ID or a malformed payload arrived
    REPEATED_SEQ = 4  # a request came again (the host lost an answer)
    SECOND_HOST = 8  # requests of two hosts interleave: the controller answers neither for sure


def wrap_ticks(ticks: int) -> int:
    """Cumulative ticks as the 24-bit signed ``ENCODERS`` signals carry them."""
    half = 1 << (ENCODER_BITS - 1)
    return ((int(ticks) + half) % (1 << ENCODER_BITS)) - half


def unwrap_ticks(previous: int, raw: int) -> int:
    """The cumulative count after ``previous`` given the wrapped ``raw`` (steps < 2^23)."""
    half = 1 << (ENCODER_BITS - 1)
    step = ((raw - wrap_ticks(previous) + half) % (1 << ENCODER_BITS)) - half
    return previous + step


_NUMBERS = (int, float)  # the value types a Layout packs itself (others, numpy's too, go to cantools)


class Layout:
    """One message's little-endian signals, packed and unpacked with integer arithmetic.

    The DBC (through cantools) stays the definition: each signal's start bit, length, sign,
    limits and its cantools conversion (scaling, rounding) are taken from the database's
    ``Message``, and a value is converted by that very conversion object, so the bytes and the
    decoded values are cantools' own (``tests/test_can.py`` checks them against
    ``Message.encode(..., strict=True)`` and ``Message.decode``). What it leaves out is cantools'
    per-call machinery, about ten times the cost of the arithmetic on a period's eight frames.
    A value out of its limits, a missing or unknown signal, or anything else cantools would
    refuse is handed to cantools, whose error is the one raised.
    """

    def __init__(self, message: Any) -> None:
        self.message = message
        self.length = int(message.length)
        fields = []
        for sig in message.signals:
            if sig.byte_order != "little_endian" or sig.is_multiplexer or sig.multiplexer_ids or sig.is_float:
                raise ProtocolError(f"{message.name}: {sig.name}: expected a little-endian integer signal")
            tol = abs(sig.conversion.scale) * 1e-6  # cantools' own tolerance on the limits
            lo = -math.inf if sig.minimum is None else sig.minimum - tol
            hi = math.inf if sig.maximum is None else sig.maximum + tol
            fields.append((sig.name, sig.start, sig.length, sig.is_signed, sig.conversion, lo, hi))
        self.fields = tuple(fields)
        self.names = frozenset(f[0] for f in fields)
        # per signal: name, start bit, the raw range, the bit mask, the conversion's two ways, limits
        self._packing = tuple(
            (
                name,
                start,
                -(1 << (length - 1)) if signed else 0,
                (1 << (length - 1)) - 1 if signed else (1 << length) - 1,
                (1 << length) - 1,
                conversion.numeric_scaled_to_raw,
                lo,
                hi,
            )
            for name, start, length, signed, conversion, lo, hi in fields
        )
        self._unpacking = tuple(
            (
                name,
                start,
                (1 << length) - 1,
                (1 << (length - 1)) if signed else 0,
                1 << length,
                conversion.raw_to_scaled,
            )
            for name, start, length, signed, conversion, _, _ in fields
        )

    def encode(self, values: dict[str, Any]) -> bytes:
        if values.keys() != self.names:
            return bytes(self.message.encode(values, strict=True))
        word = 0
        for name, start, low, high, mask, to_raw, lo, hi in self._packing:
            value = values[name]
            if value.__class__ not in _NUMBERS or not lo <= value <= hi:
                return bytes(self.message.encode(values, strict=True))
            raw = to_raw(value)
            if not low <= raw <= high:
                return bytes(self.message.encode(values, strict=True))
            word |= (raw & mask) << start
        return word.to_bytes(self.length, "little")

    def decode(self, data: bytes) -> dict[str, Any]:
        word = int.from_bytes(data[: self.length], "little")
        out = {}
        for name, start, mask, sign, span, to_scaled in self._unpacking:
            raw = (word >> start) & mask
            if sign and raw & sign:
                raw -= span
            out[name] = to_scaled(raw, False)
        return out


class Codec:
    """Encode and decode the protocol's frames for a robot ``spec`` (``Layout`` per message)."""

    def __init__(self, spec: RobotSpec, dbc: Path = DBC_PATH) -> None:
        self.spec = spec
        db = cantools.database.load_file(str(dbc))
        if not isinstance(db, cantools.database.can.Database):
            raise ProtocolError(f"{dbc}: expected a CAN database")
        self.db = db
        self.messages = {m.name: m for m in self.db.messages}
        self.by_id = {m.frame_id: m for m in self.db.messages}
        self.layouts = {m.name: Layout(m) for m in self.db.messages}
        frames = math.ceil(spec.n_sonars / SONARS_PER_FRAME)
        if frames > len(SONAR_FRAMES):
            raise ProtocolError(
                f"{dbc}: carries at most {len(SONAR_FRAMES) * SONARS_PER_FRAME} sonars, "
                f"the robot has {spec.n_sonars}"
            )
        self.sonar_frames = SONAR_FRAMES[:frames]
        self.period_frames = (*self.sonar_frames, "BUMPER_GYRO", "ENCODERS", "STATUS")
        # Who sends what, from the DBC's transmitters: a side ignores frames of its own kind
        # (its own, where the bus echoes them, as python-can's udp_multicast does).
        self.host_ids = frozenset(m.frame_id for m in self.db.messages if "HOST" in m.senders)
        self.controller_ids = frozenset(m.frame_id for m in self.db.messages if "CONTROLLER" in m.senders)

    def id_of(self, name: str) -> int:
        return int(self.messages[name].frame_id)

    def sent_by_host(self, frame: can.Message) -> bool:
        """Whether ``frame`` has the ID of a frame the host sends (``DRIVE_CMD``, ...)."""
        return not frame.is_extended_id and frame.arbitration_id in self.host_ids

    def sent_by_controller(self, frame: can.Message) -> bool:
        """Whether ``frame`` has the ID of a frame the controller sends (``SONAR_A``, ...)."""
        return not frame.is_extended_id and frame.arbitration_id in self.controller_ids

    def encode(self, name: str, values: dict[str, Any]) -> can.Message:
        """A frame ``name`` with the signal ``values`` (physical units); limits are checked."""
        msg = self.messages[name]
        try:
            data = self.layouts[name].encode(values)
        except (cantools.database.EncodeError, KeyError, ValueError, TypeError) as exc:
            raise ProtocolError(f"{name}: {exc}") from None
        return can.Message(arbitration_id=msg.frame_id, data=data, is_extended_id=False)

    def decode(self, frame: can.Message) -> tuple[str, dict[str, Any]] | None:
        """(name, signals) of ``frame``; ``None`` for an ID not in the protocol.

        Raises ``ProtocolError`` for a known ID whose payload does not decode.
        """
        if frame.is_extended_id or frame.is_error_frame or frame.is_remote_frame:
            return None
        msg = self.by_id.get(frame.arbitration_id)
        if msg is None:
            return None
        if len(frame.data) != msg.length:
            raise ProtocolError(f"{msg.name}: expected {msg.length} bytes, got {len(frame.data)}")
        return str(msg.name), self.layouts[msg.name].decode(bytes(frame.data))

    # -- host side ------------------------------------------------------------------------------
    def drive(self, seq: int, command: Command) -> can.Message:
        return self.encode("DRIVE_CMD", {"seq": seq, "speed": command.speed, "turn_rate": command.turn_rate})

    def reset(self, seq: int, pose: Pose) -> can.Message:
        heading = math.remainder(pose.theta, 2 * math.pi)
        heading = max(min(heading, 3.1415), -3.1415)  # +-pi on the 1e-4 rad grid, inside the signal
        return self.encode("RESET_REQ", {"seq": seq, "x": pose.x, "y": pose.y, "heading": heading})

    def seed(self, seq: int, seed: int) -> can.Message:
        return self.encode("SIM_SEED", {"seq": seq, "seed": seed % (1 << 32)})

    def heartbeat(self, counter: int, state: int = 0) -> can.Message:
        return self.encode("HOST_HEARTBEAT", {"counter": counter % 256, "state": state})

    # -- controller side ------------------------------------------------------------------------
    def period(
        self, seq: int, reading: Reading, state: State, errors: Errors, bad_frames: int
    ) -> list[can.Message]:
        """The frames of one control period, ``STATUS`` last."""
        frames = []
        r = reading.sonar_ranges.tolist()
        r += [self.spec.sonar_max_range_m] * (SONARS_PER_FRAME * len(self.sonar_frames) - len(r))
        for k, name in enumerate(self.sonar_frames):
            a, b, c = r[k * SONARS_PER_FRAME : (k + 1) * SONARS_PER_FRAME]
            frames.append(self.encode(name, {"seq": seq, "range_0": a, "range_1": b, "range_2": c}))
        bits = sum(1 << i for i, b in enumerate(reading.bumpers) if b)
        frames.append(self.encode("BUMPER_GYRO", {"seq": seq, "bumpers": bits, "gyro_z": reading.gyro_z}))
        left, right = (wrap_ticks(t) for t in reading.encoder_ticks.tolist())
        frames.append(self.encode("ENCODERS", {"seq": seq, "left": left, "right": right}))
        frames.append(
            self.encode(
                "STATUS",
                {
                    "seq": seq,
                    "state": int(state),
                    "errors": int(errors),
                    "bad_frames": bad_frames % 256,
                    "stamp_ms": int(round(reading.stamp * 1000)) % (1 << 32),
                },
            )
        )
        return frames

    def reset_ack(self, seq: int, result: int = 0) -> can.Message:
        return self.encode("RESET_ACK", {"seq": seq, "result": result})


@dataclass
class PeriodAssembler:
    """Collects one period's frames (one sequence number) into a ``Reading``."""

    codec: Codec
    seq: int
    frames: dict[str, dict[str, Any]] = field(default_factory=dict)

    def add(self, name: str, signals: dict[str, Any]) -> None:
        if name in self.codec.period_frames and int(signals["seq"]) == self.seq:
            self.frames[name] = signals

    @property
    def complete(self) -> bool:
        return len(self.frames) == len(self.codec.period_frames)

    def reading(self, previous_ticks: np.ndarray | None) -> Reading:
        spec = self.codec.spec
        ranges = []
        for name in self.codec.sonar_frames:
            ranges += [self.frames[name][f"range_{i}"] for i in range(SONARS_PER_FRAME)]
        bits = int(self.frames["BUMPER_GYRO"]["bumpers"])
        raw = (int(self.frames["ENCODERS"]["left"]), int(self.frames["ENCODERS"]["right"]))
        if previous_ticks is None:
            ticks = np.array(raw, dtype=np.int64)
        else:
            ticks = np.array(
                [unwrap_ticks(int(p), r) for p, r in zip(previous_ticks, raw, strict=True)], dtype=np.int64
            )
        return Reading(
            stamp=int(self.frames["STATUS"]["stamp_ms"]) / 1000.0,
            sonar_ranges=np.array(ranges[: spec.n_sonars], dtype=np.float64),
            bumpers=np.array([bool(bits >> i & 1) for i in range(len(spec.bumpers))]),
            encoder_ticks=ticks,
            gyro_z=float(self.frames["BUMPER_GYRO"]["gyro_z"]),
        )

    @property
    def status(self) -> dict[str, Any]:
        return self.frames["STATUS"]


def frame_bits(dlc: int, worst_case: bool = False) -> int:
    """Bits on the wire of a classic CAN frame with an 11-bit ID and ``dlc`` data bytes.

    47 bits of overhead (SOF, ID, control, CRC, ACK, EOF, interframe space) plus the data;
    ``worst_case`` adds the most stuff bits the 34 + 8 dlc stuffed bits can need.
    """
    bits = 47 + 8 * dlc
    if worst_case:
        bits += (34 + 8 * dlc - 1) // 4
    return bits


def bus_load(codec: Codec, bitrate: int, period_s: float, worst_case: bool = True) -> float:
    """Fraction of the bus one control period's traffic takes at ``bitrate`` [bit/s]."""
    names = ["DRIVE_CMD", "HOST_HEARTBEAT", *codec.period_frames]
    bits = sum(frame_bits(codec.messages[n].length, worst_case) for n in names)
    return bits / period_s / bitrate


def frames_per_period(codec: Codec) -> int:
    """Frames on the bus in one control period, both directions."""
    return 2 + len(codec.period_frames)
