"""Replaying a recorded CAN log through the estimator: a robot's run studied offline."""

from __future__ import annotations

import io
from collections import OrderedDict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from hal import Pose, ProtocolError, RobotSpec
from hal.protocol import Codec, PeriodAssembler
from trc.method.estimator import PoseEstimator

RECENT = 128  # a period's sequence number counts as answered for this many later periods
OPEN_PERIODS = 8  # incomplete periods kept waiting for their missing frames

# python-can's readers of the text formats, by suffix; each line of these is one frame or a
# header, comment or event line, so a damaged line can be skipped alone
_TEXT_READERS: dict[str, Any] = {".asc": can.ASCReader, ".log": can.CanutilsLogReader}


def replay(messages: Iterable[can.Message], spec: RobotSpec | None = None) -> list[dict[str, Any]]:
    """The estimated path of a recorded run: one record per control period.

    Relocations (``RESET_REQ``) restart the estimate at their pose; periods answered twice (a
    recovered loss) count once; frames that do not decode are skipped. Sequence numbers wrap
    at 256: a number counts as answered for the next ``RECENT`` periods only, so every period
    of a long log is replayed once.
    """
    spec = spec or RobotSpec.from_urdf()
    codec = Codec(spec)
    estimator = PoseEstimator(spec)
    resets: dict[int, Pose] = {}
    assemblers: OrderedDict[int, PeriodAssembler] = OrderedDict()
    done: OrderedDict[int, None] = OrderedDict()  # the last RECENT answered, oldest first
    ticks = None
    trial = 0
    out: list[dict[str, Any]] = []
    for msg in messages:
        try:
            decoded = codec.decode(msg)
        except ProtocolError:
            continue
        if decoded is None:
            continue
        name, sig = decoded
        if name == "RESET_REQ":
            seq = int(sig["seq"])
            resets[seq] = Pose(float(sig["x"]), float(sig["y"]), float(sig["heading"]))
            done.pop(seq, None)
            assemblers.pop(seq, None)
            continue
        if name not in codec.period_frames:
            continue
        seq = int(sig["seq"])
        if seq in done:
            continue
        if seq not in assemblers:
            assemblers[seq] = PeriodAssembler(codec, seq)
            while len(assemblers) > OPEN_PERIODS:  # a period that never completed
                assemblers.popitem(last=False)
        asm = assemblers[seq]
        asm.add(name, sig)
        if not asm.complete:
            continue
        reading = asm.reading(ticks)
        ticks = reading.encoder_ticks.copy()
        del assemblers[seq]
        done[seq] = None
        while len(done) > RECENT:
            done.popitem(last=False)
        if seq in resets:
            trial += 1
            estimator.reset(resets.pop(seq), reading)
        elif trial == 0:
            continue  # no known start yet
        else:
            estimator.update(reading)
        out.append(
            {"trial": trial, "stamp": reading.stamp, **estimator.pose.as_dict(), "bumped": reading.bumped}
        )
    return out


@dataclass
class LogFile:
    """A CAN log's frames, read robustly: ``skipped`` counts the lines that did not parse."""

    path: Path
    messages: list[can.Message] = field(default_factory=list)
    skipped: int = 0


def _parses(reader: Any, header: str, line: str) -> bool:
    try:
        list(reader(io.StringIO(header + line)))  # type: ignore[call-arg]
    except Exception:  # python-can's parsers raise ValueError, IndexError and more on bad lines
        return False
    return True


def read_log(path: str | Path) -> LogFile:
    """The frames of a python-can log file (.asc, .blf, candump .log).

    In the text formats every line is parsed on its own first, and one that python-can cannot
    read (a damaged hex byte, a cut line) is skipped and counted instead of ending the replay.
    A binary log (.blf) that cannot be read at all is a one-line ``ValueError``; one damaged
    part way keeps the frames before the damage and counts the rest as one skipped part.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such CAN log")
    if path.is_dir():
        raise ValueError(f"{path}: expected a CAN log file, got a directory")
    log = LogFile(path)
    reader = _TEXT_READERS.get(path.suffix.lower())
    if reader is not None:
        lines = path.read_bytes().decode("utf-8", errors="replace").splitlines(keepends=True)
        base = next((ln.split()[1] for ln in lines[:20] if ln.lower().startswith("base ")), "hex")
        header = (
            f"base {base} timestamps absolute\nno internal events logged\n" if reader is can.ASCReader else ""
        )
        good = []
        for line in lines:
            if _parses(reader, header, line if line.endswith("\n") else line + "\n"):
                good.append(line if line.endswith("\n") else line + "\n")
            else:
                log.skipped += 1
        log.messages = list(reader(io.StringIO("".join(good))))  # type: ignore[call-arg]
        return log
    try:
        messages: Iterator[can.Message] = iter(can.LogReader(str(path)))
    except ValueError as exc:
        if "unknown" in str(exc).lower() or "format" in str(exc).lower():
            raise ValueError(f"{path}: {exc}") from None
        raise ValueError(f"{path}: not a readable CAN log: {exc}") from None
    except Exception as exc:  # python-can's BLF reader raises struct.error, BLFParseError, ...
        raise ValueError(f"{path}: not a readable CAN log: {type(exc).__name__}: {exc}") from None
    try:
        for msg in messages:
            log.messages.append(msg)
    except Exception as exc:
        if not log.messages:
            raise ValueError(f"{path}: not a readable CAN log: {type(exc).__name__}: {exc}") from None
        log.skipped += 1  # the damaged rest of the file
    return log


def replay_file(path: str | Path, spec: RobotSpec | None = None) -> list[dict[str, Any]]:
    """``replay`` of a python-can log file (.asc, .blf, candump .log); damaged lines skipped."""
    return replay(read_log(path).messages, spec)
