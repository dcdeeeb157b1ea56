"""The run directory's files: ``trials.csv`` (one row per trial), ``trajectories/`` (each trial's
paths in a file of its own) and their checks when a run is resumed.

A trial's row is appended to ``trials.csv`` and flushed to disk, its paths written once, so
what a trial writes does not grow with the trials before it; the checkpoint
(``trc.experiment.run.checkpoint``) is written after both, so it never counts a trial they lack, and
a resumed run drops the rows and paths of a trial written before a kill that the checkpoint
lacks (``resumed_rows``, ``check_trajectories``). A run that kept all its paths in one
``trajectories.npz`` is refused with one line.
"""

from __future__ import annotations

import io
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trc.experiment.atomic import write_bytes
from trc.method.trainer import Outcome

CSV_HEADER = "trial,outcome,steps,total_reinforcement,neurons,bias_calls,path_length_m,final_error_m,contacts"
CSV, TRAJECTORIES = "trials.csv", "trajectories"  # the trials' table; the directory of their paths
ONE_FILE_TRAJECTORIES = "trajectories.npz"  # every trial's paths in one file: refused
RUN_FILES = (CSV, TRAJECTORIES, ONE_FILE_TRAJECTORIES)  # written only once the run's first checkpoint exists


@dataclass
class TrialRow:
    """One line of ``trials.csv``."""

    trial: int
    outcome: str
    steps: int
    total_reinforcement: float
    neurons: int
    bias_calls: int
    path_length_m: float | None  # along the true path [m]; empty in the CSV without the truth
    final_error_m: float | None  # estimated against true final position [m]; likewise
    # control periods that ended with the robot touching something but no bumper pressed (the
    # simulator's truth; None, written empty, where the backend has none)
    contacts: int | None = None

    def csv(self) -> str:
        return (
            f"{self.trial},{self.outcome},{self.steps},{self.total_reinforcement:.6f},{self.neurons},"
            f"{self.bias_calls},{_optional(self.path_length_m)},{_optional(self.final_error_m)},"
            f"{'' if self.contacts is None else self.contacts}"
        )

    @classmethod
    def parse(cls, line: str) -> TrialRow:
        f = line.split(",")
        if len(f) != 9:
            raise ValueError(f"expected 9 fields, got {len(f)} in {line!r}")
        return cls(
            int(f[0]),
            f[1],
            int(f[2]),
            float(f[3]),
            int(f[4]),
            int(f[5]),
            _parse_optional(f[6]),
            _parse_optional(f[7]),
            int(f[8]) if f[8] else None,
        )


def _optional(value: float | None) -> str:
    return "" if value is None else f"{value:.4f}"


def _parse_optional(field: str) -> float | None:
    return None if field == "" else float(field)


def read_rows(path: Path) -> list[TrialRow]:
    """The rows of a ``trials.csv``."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: damaged: not UTF-8 text ({exc.reason} at offset {exc.start})") from None
    return parse_rows(text, path)


def parse_rows(text: str, path: Path) -> list[TrialRow]:
    """The rows of the text of the ``trials.csv`` at ``path`` (for messages)."""
    lines = text.splitlines()
    if not lines or lines[0] != CSV_HEADER:
        raise ValueError(f"{path}: header: expected {CSV_HEADER!r}, got {lines[0] if lines else ''!r}")
    try:
        return [TrialRow.parse(line) for line in lines[1:] if line]
    except (IndexError, ValueError) as exc:
        raise ValueError(f"{path}: damaged row: {exc}") from None


def success(outcome: str) -> bool:
    return outcome == Outcome.GOAL.value


def first_success(rows: list[TrialRow]) -> int | None:
    """Trial of the first success, ``None`` if none."""
    return next((r.trial for r in rows if success(r.outcome)), None)


def trajectory_path(out: str | Path, trial: int) -> Path:
    """The file of trial ``trial``'s paths in run directory ``out``."""
    return Path(out) / TRAJECTORIES / f"trial_{trial:04d}.npz"


def encode_trajectory(estimated: np.ndarray, true: np.ndarray | None) -> bytes:
    """A trial's paths, ``estimated`` and (where the robot has a truth) ``true``, each
    ``(steps + 1, 3)`` x [m], y [m], theta [rad], as their file's bytes."""
    arrays = {"estimated": estimated} if true is None else {"estimated": estimated, "true": true}
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def load_trajectories(out: str | Path, trials: int) -> dict[str, np.ndarray]:
    """The paths of trials 1..``trials`` of the run in ``out``: ``estimated_0001``, ``true_0001``
    (where the robot had a truth), ..."""
    paths: dict[str, np.ndarray] = {}
    for n in range(1, trials + 1):
        path = trajectory_path(out, n)
        if not path.exists():
            raise ValueError(f"{path}: missing, though the checkpoint counts {trials} trials")
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path}: damaged: not a zip archive (.npz)")
        try:
            with np.load(path) as data:
                if "estimated" not in data.files:
                    raise ValueError(f"{path}: estimated: missing")
                paths[f"estimated_{n:04d}"] = np.array(data["estimated"])
                if "true" in data.files:
                    paths[f"true_{n:04d}"] = np.array(data["true"])
        except ValueError as exc:
            if str(exc).startswith(str(path)):
                raise
            raise ValueError(f"{path}: damaged: {exc}") from None
        except Exception as exc:  # numpy and zipfile raise many kinds on a damaged archive
            raise ValueError(f"{path}: damaged: {type(exc).__name__}: {exc}") from None
    return paths


def check_trajectories(out: Path, trials: int) -> None:
    """Refuse a run whose trajectory files of trials 1..``trials`` are missing or damaged; remove
    the files of later trials (written before a kill, for trials the checkpoint lacks)."""
    if (out / ONE_FILE_TRAJECTORIES).exists() and not (out / TRAJECTORIES).exists():
        raise ValueError(
            f"{out / ONE_FILE_TRAJECTORIES}: every trial's paths in one file, which this trc does not "
            "read (it keeps a file per trial in trajectories/); train the run afresh"
        )
    load_trajectories(out, trials)
    directory = out / TRAJECTORIES
    for path in directory.glob("trial_*.npz"):
        number = path.stem.removeprefix("trial_")
        if number.isdigit() and int(number) > trials:
            path.unlink(missing_ok=True)


def append_row(path: Path, row: TrialRow, durable: bool = True) -> None:
    """Add ``row`` to the ``trials.csv`` at ``path`` (created with its header), with ``durable``
    on disk before this returns: a trial's cost does not grow with the trials before it."""
    new = not path.exists()
    with open(path, "a", encoding="utf-8") as fh:
        if new:
            fh.write(CSV_HEADER + "\n")
        fh.write(row.csv() + "\n")
        fh.flush()
        if durable:
            os.fsync(fh.fileno())


def resumed_rows(path: Path, n: int) -> list[TrialRow]:
    """The checkpoint's trials from ``trials.csv``; refused when the file has fewer. Lines after
    them (a trial written before a kill that the checkpoint lacks, or its torn end) are dropped
    from the file."""
    data = path.read_bytes() if path.exists() else b""
    lines = data.split(b"\n")
    head = b"".join(line + b"\n" for line in lines[: n + 1]) if len(lines) > n + 1 else data
    try:
        rows = parse_rows(head.decode("utf-8"), path) if data else []
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: damaged: not UTF-8 text ({exc.reason} at offset {exc.start})") from None
    if len(rows) < n:
        raise ValueError(
            f"{path}: holds {len(rows)} trials, the checkpoint {n}: trials are missing, so the run "
            "cannot be resumed"
        )
    for k, row in enumerate(rows, 1):
        if row.trial != k:
            raise ValueError(f"{path}: row {k}: expected trial {k}, got {row.trial}")
    if head != data:
        write_bytes(path, head)
    return rows


def trailing_aborted(rows: list[TrialRow]) -> int:
    """How many of the last ``rows`` in a row are aborted trials."""
    n = 0
    for row in reversed(rows):
        if row.outcome != Outcome.ABORTED.value:
            break
        n += 1
    return n


def prepare_run_dir(out: str | Path) -> Path:
    """``out`` as a run directory: created if missing, refused if it is a file."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: expected a run directory, got a file")
    out.mkdir(parents=True, exist_ok=True)
    return out
