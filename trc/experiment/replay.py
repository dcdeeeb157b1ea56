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
from hal.protocol import Codec, Errors, PeriodAssembler
from trc.method.estimator import PoseEstimator

RECENT = 128  # a period's sequence number counts as answered for this many later periods
OPEN_PERIODS = 8  # incomplete periods kept waiting for their missing frames
REQUESTS = ("DRIVE_CMD", "SIM_SEED", "RESET_REQ")  # the host's frames that carry its request's number

# python-can's readers of the text formats, by suffix; each line of these is one frame or a
# header, comment or event line, so a damaged line can be skipped alone
_TEXT_READERS: dict[str, Any] = {".asc": can.ASCReader, ".log": can.CanutilsLogReader}


def replay(
    messages: Iterable[can.Message], spec: RobotSpec | None = None, notes: list[str] | None = None
) -> list[dict[str, Any]]:
    """The estimated path of a recorded run: one record per control period.

    Relocations (``RESET_REQ``) restart the estimate at their pose; periods answered twice (a
    recovered loss) count once; frames that do not decode are skipped. Sequence numbers wrap
    at 256: a number counts as answered for the next ``RECENT`` periods only, so every period
    of a long log is replayed once.

    A log of the bus (python-can's ``can.logger``) holds every host connection of a run, its
    training and then its evaluation, each numbering its requests on from a start of its own (a
    retry repeats a number): a request that neither repeats the last number nor follows it ends
    what was answered under the numbers before, so a new connection's periods are never taken for
    repeats of the last one's; where it is a relocation (a host starts with one), it starts a new
    connection, which each record names (``connection``, from 1). A log in which the controller
    reports two hosts' requests interleaving (``STATUS`` errors bit 3) cannot be told apart: a
    ``ValueError``.

    A relocation whose frames are damaged is not joined onto the trial before it: where its first
    period never completes, the trial starts at the relocation's pose with its next period; where
    the request itself is lost but its ``RESET_ACK`` is there, the trial's pose is unknown and its
    periods are left out. Each such case adds a line to ``notes``.
    """
    spec = spec or RobotSpec.from_urdf()
    codec = Codec(spec)
    estimator = PoseEstimator(spec)
    resets: OrderedDict[int, Pose] = OrderedDict()  # relocations whose first period is to come
    assemblers: OrderedDict[int, PeriodAssembler] = OrderedDict()
    done: OrderedDict[int, None] = OrderedDict()  # the last RECENT answered, oldest first
    acks: set[int] = set()  # relocations answered whose request was not seen
    ticks = None
    last_request: int | None = None  # the number of the host's last request
    connection = 1
    trial = 0
    unknown = 0  # periods of a trial whose start is unknown, left out
    out: list[dict[str, Any]] = []
    notes = notes if notes is not None else []

    def note_unknown() -> None:
        nonlocal unknown
        if unknown:
            notes.append(
                f"trial {trial}: its relocation request is damaged, so its start is unknown: its "
                f"{unknown} periods are left out"
            )
            unknown = 0

    for msg in messages:
        try:
            decoded = codec.decode(msg)
        except ProtocolError:
            continue
        if decoded is None:
            continue
        name, sig = decoded
        seq = int(sig.get("seq", -1))
        if name in REQUESTS:
            if last_request is not None and seq not in (last_request, (last_request + 1) % 256):
                # numbered anew: what was answered before is no repeat of what comes now (a host's
                # lost request does this too, harmlessly: it never goes back to earlier numbers)
                done.clear()
                if name != "DRIVE_CMD":  # a relocation: a new host connection starts with one
                    connection += 1
                    resets.clear()
                    assemblers.clear()
                    acks.clear()
            last_request = seq
        if name == "STATUS" and int(sig.get("errors", 0)) & Errors.SECOND_HOST:
            raise ValueError(
                f"the controller reports the requests of two hosts interleaving (request {seq}, STATUS "
                "errors bit 3): their periods cannot be told apart, so the log is not replayed"
            )
        if name == "RESET_REQ":
            resets[seq] = Pose(float(sig["x"]), float(sig["y"]), float(sig["heading"]))
            while len(resets) > OPEN_PERIODS:
                resets.popitem(last=False)
            done.pop(seq, None)
            assemblers.pop(seq, None)
            acks.discard(seq)
            continue
        if name == "RESET_ACK":
            if seq not in resets and seq not in done:
                acks.add(seq)
                done.pop(seq, None)
                assemblers.pop(seq, None)
            continue
        if name not in codec.period_frames:
            continue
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
        late = next((r for r in resets if r != seq and _before(r, seq)), None)
        if seq in resets or late is not None:
            note_unknown()
            trial += 1
            if seq not in resets:
                assert late is not None
                notes.append(
                    f"trial {trial}: the first period of its relocation (request {late}) is damaged: "
                    "it starts a period late, at the relocation's pose"
                )
            estimator.reset(resets.pop(seq if seq in resets else late), reading)  # type: ignore[arg-type]
            for r in [r for r in resets if _before(r, seq)]:
                del resets[r]
        elif seq in acks or unknown:
            if seq in acks:
                note_unknown()
                trial += 1
                acks.discard(seq)
            unknown += 1
            continue
        elif trial == 0:
            continue  # no known start yet
        else:
            estimator.update(reading)
        out.append(
            {
                "connection": connection,
                "trial": trial,
                "stamp": reading.stamp,
                **estimator.pose.as_dict(),
                "bumped": reading.bumped,
            }
        )
    note_unknown()
    return out


def _before(a: int, b: int) -> bool:
    """Whether sequence number ``a`` came shortly before ``b`` (within ``RECENT``, modulo 256)."""
    return 0 < (b - a) % 256 <= RECENT


@dataclass
class LogFile:
    """A CAN log's frames, read robustly: ``skipped`` counts the lines that did not parse."""

    path: Path
    messages: list[can.Message] = field(default_factory=list)
    skipped: int = 0
    lines: int = 0  # lines of a text log

    def check(self, spec: RobotSpec | None = None) -> None:
        """A one-line ``ValueError`` where the log holds no frame of the TRC's protocol: random
        bytes under a log's name, or another bus's recording."""
        if not self.messages:
            what = f"in its {self.lines} lines" if self.lines else "in it"
            raise ValueError(f"{self.path}: no CAN frame could be read {what}: not a CAN log")
        codec = Codec(spec or RobotSpec.from_urdf())
        if not any(
            codec.by_id.get(m.arbitration_id) is not None and not m.is_extended_id for m in self.messages
        ):
            raise ValueError(
                f"{self.path}: none of its {len(self.messages)} frames is of the TRC controller's protocol "
                "(hal/trc.dbc): not a log of a trc run"
            )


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
        log.lines = len(lines)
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


def replay_file(
    path: str | Path, spec: RobotSpec | None = None, notes: list[str] | None = None
) -> list[dict[str, Any]]:
    """``replay`` of a python-can log file (.asc, .blf, candump .log); damaged lines skipped; a
    ``ValueError`` for a file that holds no frame of the protocol."""
    log = read_log(path)
    log.check(spec)
    try:
        return replay(log.messages, spec, notes)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
