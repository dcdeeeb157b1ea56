"""``trc mock-controller`` in a process of its own, on python-can's ``udp_multicast`` bus.

The two shells of the README as one object, for ``trc bench can`` and the tests: the controller
is started as ``python -m trc mock-controller --interface udp_multicast`` on a group and a port
of the caller's, and ``MockProcess`` returns once it answers (once it prints its banner).
``local_group`` draws an interface-local group and ``reserved_udp_port`` holds a port, so runs
side by side on one machine do not meet: every socket on a port receives the multicast frames of
every group joined on it, so a group of their own is not enough.
"""

from __future__ import annotations

import ast
import contextlib
import importlib.util
import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def local_group() -> str:
    """An IPv6 multicast group of interface-local scope, ``ff01::7472:XXXX``, the last 16 bits
    drawn at random (from the OS, by ``secrets``: which group is no part of any result)."""
    return f"ff01::7472:{secrets.randbelow(1 << 16):x}"


@contextlib.contextmanager
def reserved_udp_port() -> Iterator[int]:
    """A UDP port that no socket held when it was chosen, kept bound until the block ends.

    The port is bound without sharing (so it is not one another socket holds) and then marked
    shareable, so ``udp_multicast``'s sockets, which share theirs, bind it beside this one while
    nothing else is handed it meanwhile. This socket never reads; it only holds the port.
    """
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as holder:
        holder.bind(("", 0))
        holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        yield int(holder.getsockname()[1])


def udp_environment(group: str, port: int) -> dict[str, str]:
    """The environment of a ``trc`` process on ``group`` and ``port`` (python-can's
    ``CAN_CONFIG``), with this repository importable."""
    return {**os.environ, "PYTHONPATH": str(ROOT), "CAN_CONFIG": json.dumps({"channel": group, "port": port})}


class MockProcess:
    """``trc mock-controller --world WORLD --interface udp_multicast ARGS`` on ``group`` and
    ``port``, its stderr in ``log``; the constructor returns once it answers.

    A ``RuntimeError`` says why it did not start (no ``msgpack``, the process ended, no banner
    within ``start_timeout_s``). As a context manager, it is stopped at the end of the block.
    """

    def __init__(
        self,
        world: str | Path,
        log: Path,
        *args: str,
        group: str,
        port: int,
        start_timeout_s: float = 30.0,
    ) -> None:
        if importlib.util.find_spec("msgpack") is None:
            raise RuntimeError('udp_multicast needs msgpack (in trc\'s directory: pip install ".[can-udp]")')
        self.group, self.port, self.log = group, port, log
        self._err = log.open("w")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "trc", "mock-controller", "--world", str(world)]
            + ["--interface", "udp_multicast", *args],
            cwd=ROOT,
            env=udp_environment(group, port),
            stdout=subprocess.DEVNULL,
            stderr=self._err,
        )
        deadline = time.monotonic() + start_timeout_s
        while "mock controller on" not in log.read_text():  # printed once its simulator is loaded
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.kill()
                raise RuntimeError(f"the mock controller did not start: {' '.join(log.read_text().split())}")
            time.sleep(0.05)

    @property
    def bus(self) -> dict[str, Any]:
        """The bus settings of a host that talks to it (``CanRobot(**bus)``)."""
        return {"interface": "udp_multicast", "channel": self.group, "port": self.port}

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    def kill(self) -> None:
        """End it at once (a controller that dies)."""
        self.proc.kill()
        self.proc.wait(timeout=10)
        self._err.close()

    def stop(self) -> dict[str, int]:
        """Interrupt it as Ctrl-C would; the counters it printed of what it served."""
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.kill()
            raise RuntimeError("the mock controller did not stop within 10 s of an interrupt") from None
        self._err.close()
        served = [line for line in self.log.read_text().splitlines() if line.startswith("served: ")]
        if not served:
            raise RuntimeError(f"the mock controller ended without its counters: {self.log.read_text()}")
        counters: dict[str, int] = ast.literal_eval(served[-1].removeprefix("served: "))
        return counters

    def __enter__(self) -> MockProcess:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self.running:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._err.close()
