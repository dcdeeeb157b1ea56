"""World names as directory names: the run directories of ``trc benchmark`` and ``trc compare``.

A world's ``name`` is free text in its file, so it is not used as a path as it stands: a name
such as ``../x`` would write outside the output directory, and an empty one would put the runs
of a world beside those of all worlds. ``dir_name`` keeps letters, digits, ``_``, ``.`` and
``-`` and replaces every other character by ``_``; ``run_names`` checks the worlds of one
benchmark or comparison: each file given once, and no two worlds with the same directory name.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from hal import World

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]")


def safe(name: str) -> str:
    """``name`` with every character but letters, digits, ``_``, ``.`` and ``-`` replaced by ``_``."""
    return _UNSAFE.sub("_", name)


def dir_name(world: World) -> str:
    """``world.name`` as one directory name (``safe``); ``ValueError`` where that would be empty,
    ``.`` or ``..``."""
    name = safe(world.name)
    if name in ("", ".", ".."):
        raise ValueError(
            f"{world.path}: name: expected a name that can name a run directory (letters, digits, "
            f"_ . -), got {world.name!r}"
        )
    return name


def run_names(worlds: Sequence[World]) -> list[str]:
    """The directory name of each world; ``ValueError`` for a file given twice or two worlds
    whose names give the same directory."""
    given: dict[Path, str] = {}
    taken: dict[str, World] = {}
    names = []
    for w in worlds:
        resolved = Path(w.path).resolve()
        if resolved in given:
            also = "" if given[resolved] == w.path else f" (also as {given[resolved]})"
            raise ValueError(f"{w.path}: given twice{also}; expected each world file once")
        given[resolved] = w.path
        name = dir_name(w)
        if name in taken:
            other = taken[name]
            if other.name == w.name:
                raise ValueError(
                    f"{w.path}: name: {w.name!r} is also the name of {other.path}; expected unique names"
                )
            raise ValueError(
                f"{w.path}: name: {w.name!r} gives the run directory {name!r}, as {other.path}'s "
                f"{other.name!r} does; expected names that differ in letters, digits, _ . -"
            )
        taken[name] = w
        names.append(name)
    return names
