"""The records of a sweep: one JSON file per job under ``OUT/records``, written as each job ends.

A job whose record exists is not run again, so an interrupted sweep resumes. A record is reused
only for the same question: the same trials, the same world (its task's SHA-256) and the same
settings, each checked field by field; any other is refused with one line that names the file
and the field, since its figures would answer another question than the table's title says.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol, TypeVar

from trc.experiment.atomic import write_text
from trc.experiment.progress import Progress
from trc.experiment.sweep.placement import RunPlace, unpack

RECORDS = "records"  # the directory of a sweep's records, under its output directory


def write_record(path: Path, record: Mapping[str, Any]) -> Path:
    """``record`` as strict JSON at ``path``, atomically."""
    return write_text(path, json.dumps(record, indent=1, allow_nan=False) + "\n")


def read_record(path: Path, fmt: int) -> dict[str, Any]:
    """The record at ``path``: a JSON object of format ``fmt``; a one-line ``ValueError`` naming
    the file otherwise."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: damaged: {exc}; remove it to run its job again") from None
    if not isinstance(record, dict):
        raise ValueError(
            f"{path}: expected a JSON object (a record), got {type(record).__name__}; remove it to run "
            "its job again"
        )
    if record.get("format") != fmt:
        raise ValueError(f"{path}: format: expected {fmt}, got {record.get('format')!r}")
    return record


def check_record(path: Path, record: Mapping[str, Any], expected: Mapping[str, Any], what: str) -> None:
    """Refuse a record that answers another question: a ``ValueError`` naming the first field of
    ``expected`` whose value in ``record`` differs (``what`` names the sweep, e.g. "this
    benchmark")."""
    for key, want in expected.items():
        if key not in record:
            raise ValueError(f"{path}: {key}: missing; remove the record to run its job again")
        have = _plain(record[key])
        if have != _plain(want):
            raise ValueError(
                f"{path}: {key}: the record has {_short(have)}, {what} {_short(_plain(want))}; choose "
                "another --out, or remove the record to run its job again"
            )


def _plain(value: Any) -> Any:
    """``value`` as JSON reads it back (tuples as lists)."""
    return json.loads(json.dumps(value))


def _short(value: Any, limit: int = 160) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class PlacedJob(Protocol):
    """A sweep's job: it knows where its run directory goes."""

    @property
    def place(self) -> RunPlace: ...


J = TypeVar("J", bound=PlacedJob)
Result = tuple[dict[str, Any], bytes | None]  # a job's record, and its run directory where it comes back


def run_recorded(
    executor: Any,
    fn: Callable[[J], Result],
    jobs: Sequence[J],
    paths: Sequence[Path],
    expected: Callable[[J], Mapping[str, Any]],
    fmt: int,
    what: str,
    progress: Progress | None = None,
    label: Callable[[J], str] | None = None,
) -> tuple[list[dict[str, Any]], int]:
    """Run the jobs of a sweep whose records are missing: each job's record at ``paths[k]``; a
    record there already is checked (``check_record`` with ``expected(job)``) and kept. Each
    record is written as its job ends, its run directory unpacked where it came back
    (``RunPlace.pack``). The records in the jobs' order, and how many jobs ran."""
    found: dict[int, dict[str, Any]] = {}
    for k, (job, path) in enumerate(zip(jobs, paths, strict=True)):
        if path.exists():
            record = read_record(path, fmt)
            check_record(path, record, expected(job), what)
            found[k] = record
    todo = [k for k in range(len(jobs)) if k not in found]
    if progress is not None:
        for k in found:
            progress.update(f"{label(jobs[k]) if label else ''} (recorded)")

    def keep(i: int, result: Result) -> None:
        record, archive = result
        k = todo[i]
        if archive is not None:
            unpack(archive, jobs[k].place.path)
        write_record(paths[k], record)
        found[k] = record

    executor.map(fn, [jobs[k] for k in todo], progress, label=label, done=keep)
    return [found[k] for k in range(len(jobs))], len(todo)
