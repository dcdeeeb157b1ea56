"""What fits in this machine's memory: the arrays a world asks for, estimated before they are made.

A map bias's grid and its plans, a learner's search field and failure counts, the shortest
path's visibility graph all grow with the world (its arena's area, its obstacles' corners
squared). Each estimates its peak from figures known before allocating (cells, lattice points,
vertex pairs) at the bytes per unit measured on this code (the docs' pages say how), and
``check_fits`` refuses with one line what would not fit in the memory of this machine (its
physical memory, or less where a cgroup or ``ulimit -v`` allows less), where numpy would fail
with ``MemoryError`` after seconds and gigabytes, or the kernel end the process.
"""

from __future__ import annotations

import contextlib
import math
import os
import resource
from pathlib import Path


class TooBig(ValueError):
    """What a world asks for does not fit in this machine's memory; callers that know the world's
    file put its name in front (``ValueError``: one line ``error: ...`` at the command line)."""


def memory_limit() -> int | None:
    """The bytes of memory this process may have: the machine's physical memory, or less where
    a cgroup (v2 ``memory.max``, v1 ``memory.limit_in_bytes``) or ``RLIMIT_AS`` allows less;
    ``None`` where none of them is known."""
    limits: list[int] = []
    with contextlib.suppress(ValueError, OSError, AttributeError):
        limits.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        with contextlib.suppress(ValueError, OSError):
            limits.append(int(Path(path).read_text().strip()))  # "max": no limit, skipped
    with contextlib.suppress(ValueError, OSError):
        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            limits.append(soft)
    limits = [n for n in limits if n > 0]
    return min(limits) if limits else None


def size(n_bytes: float) -> str:
    """``n_bytes`` in words: 2.7 GB, 931 TB (decimal units)."""
    for unit, scale in (("EB", 1e18), ("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes / 1e3:.3g} kB"


def check_fits(need_bytes: float, what: str) -> None:
    """A one-line ``TooBig`` where ``need_bytes`` (an estimate of a peak) exceed what this
    process may have (``memory_limit``); ``what`` says what needs it, with its figures."""
    limit = memory_limit()
    if limit is not None and not need_bytes <= limit:  # NaN and inf do not fit either
        need = f"about {size(need_bytes)}" if math.isfinite(need_bytes) else "beyond counting"
        raise TooBig(f"{what}: {need}, more than the {size(limit)} of memory here")
