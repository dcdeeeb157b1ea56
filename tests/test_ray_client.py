"""A sweep through Ray's client (``--address ray://HOST:PORT``), in a module of its own: no local
Ray instance of another test's (``tests/test_executor.py``'s ``local_ray``) is alive in this
process while it runs, so the driver joins the head through the client or fails."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from trc.cli import main


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_a_sweep_through_the_ray_client(tmp_path: Path) -> None:
    """``--address ray://HOST:PORT`` with what the extra ``cluster`` installs (``ray[client]``): a
    Ray head started here with its client server, a benchmark run through it from a driver that
    shares no files with it, its run directory sent back (``--keep-runs``)."""
    ray = pytest.importorskip("ray")
    pytest.importorskip("grpc")  # Ray's client; the extra installs ray[client]
    assert not ray.is_initialized()  # the driver joins the head through the client, no other cluster
    import signal
    import subprocess
    import tempfile
    import time

    workers = _free_port()
    gcs, client = _free_port(), _free_port()
    while gcs in range(workers, workers + 51) or client in range(workers, workers + 51) or gcs == client:
        gcs, client = _free_port(), _free_port()  # none of Ray's own ports among its workers'

    short = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # Ray's socket paths must stay short
    head = subprocess.Popen(
        [
            "ray",
            "start",
            "--head",
            "--block",
            f"--port={gcs}",
            f"--ray-client-server-port={client}",
            "--num-cpus=1",
            "--include-dashboard=false",
            f"--temp-dir={short}",
            f"--min-worker-port={workers}",
            f"--max-worker-port={workers + 50}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=(tmp_path / "head.log").open("w"),
        start_new_session=True,
    )
    try:
        out, argv = tmp_path / "b", ["benchmark", "--worlds", "open", "--seeds", "1", "--trials", "2"]
        argv += [
            "--executor",
            "ray",
            "--address",
            f"ray://127.0.0.1:{client}",
            "--keep-runs",
            "--out",
            str(out),
        ]
        deadline = time.monotonic() + 150
        while True:  # the head and its client server take some seconds to answer, more on a busy machine
            status = main(argv)
            if status == 0 or time.monotonic() > deadline:
                break
            time.sleep(2)
        assert status == 0
        assert (out / "runs" / "open" / "seed_0" / "trials.csv").exists()
        assert json.loads((out / "benchmark.json").read_text())["records"][0]["world"] == "open"
    finally:
        # the head and every process it started (GCS, raylet, client server, workers) are in its
        # process group; `ray start --block` outlives a SIGTERM for many seconds, and nothing of a
        # clean stop is under test
        os.killpg(head.pid, signal.SIGKILL)
        head.wait(30)
        shutil.rmtree(short, ignore_errors=True)
