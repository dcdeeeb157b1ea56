"""The records of a sweep: one JSON file per job under ``OUT/records``, written as each job ends.

A job whose record exists is not run again, so an interrupted sweep resumes. A record is reused
only for the same question: the same trials, the same world (its task's SHA-256) and the same
settings, each checked field by field; any other is refused with one line that names the file
and the field, since its figures would answer another question than the table's title says.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from trc.experiment.atomic import write_text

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
