"""Replaying a recorded CAN log through the estimator: a robot's run studied offline."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import can

from hal import Pose, ProtocolError, RobotSpec
from hal.protocol import Codec, PeriodAssembler
from trc.method.estimator import PoseEstimator


def replay(messages: Iterable[can.Message], spec: RobotSpec | None = None) -> list[dict[str, Any]]:
    """The estimated path of a recorded run: one record per control period.

    Relocations (``RESET_REQ``) restart the estimate at their pose; periods answered twice (a
    recovered loss) count once; frames that do not decode are skipped.
    """
    spec = spec or RobotSpec.from_urdf()
    codec = Codec(spec)
    estimator = PoseEstimator(spec)
    resets: dict[int, Pose] = {}
    assemblers: dict[int, PeriodAssembler] = {}
    done: set[int] = set()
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
            done.discard(seq)
            assemblers.pop(seq, None)
            continue
        if name not in codec.period_frames:
            continue
        seq = int(sig["seq"])
        if seq in done:
            continue
        asm = assemblers.setdefault(seq, PeriodAssembler(codec, seq))
        asm.add(name, sig)
        if not asm.complete:
            continue
        reading = asm.reading(ticks)
        ticks = reading.encoder_ticks.copy()
        del assemblers[seq]
        done.add(seq)
        if len(done) > 128:  # sequence numbers wrap at 256
            done.discard(min(done, key=lambda s: (s - seq) % 256))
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


def replay_file(path: str | Path, spec: RobotSpec | None = None) -> list[dict[str, Any]]:
    """``replay`` of a python-can log file (.asc, .blf, candump .log)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such CAN log")
    return replay(can.LogReader(str(path)), spec)
