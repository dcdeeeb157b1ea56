"""Probes of the sweeps, executors, environment, CAN bus, replay and physics, as a user meets them.

    python experiments/probes_sweeps.py [--only WORD] [--no-ray]

The findings of the probes of issues 11-15 (each once a hang, a traceback, a silent wrong result
or a data loss; ``[found]``) and probes of what their fixes touch (``[new]``), each run as
``python -m trc ...`` or a few lines of Python in a subprocess, judged as ``experiments/probes.py``
judges (``ok``, ``traceback``, ``silent``, ``loss``, and ``hang`` for a process that outlived its
time). Prints one line per probe and the counts; exits 1 unless every probe is ok.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from probes import ENV, OPEN, PAPER, ROOT, crashed, python, refused, trc  # noqa: E402

Probe = Callable[[], tuple[str, str]]


def children(pid: int) -> set[int]:
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def popen(*args: object) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "trc", *map(str, args)],
        cwd=ROOT,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def ok_if(cond: bool, good: str, bad: str, kind: str = "silent") -> tuple[str, str]:
    return ("ok", good) if cond else (kind, bad)


class SweepProbes:
    def __init__(self, work: Path, ray: bool) -> None:
        self.work = work
        self.ray = ray
        self._n = 0

    def dir(self, name: str) -> Path:
        self._n += 1
        return self.work / f"{self._n:02d}_{name}"

    # -- signals ------------------------------------------------------------------------------------
    def interrupted(self, command: list[object], records: str, sig: signal.Signals) -> Probe:
        def probe() -> tuple[str, str]:
            out = self.dir(f"signal_{command[0]}")
            args = [*command, "--workers", 2, "--out", out, "--json"]
            proc = popen(*args)
            deadline = time.monotonic() + 120
            while not list((out / records).glob("seed_*.json")) and proc.poll() is None:
                if time.monotonic() > deadline:
                    proc.kill()
                    return "hang", "no record within 120 s"
                time.sleep(0.1)
            workers = children(proc.pid)
            sent = time.monotonic()
            proc.send_signal(sig)
            try:
                _, err = proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                return "hang", "still running 30 s after the signal"
            took = time.monotonic() - sent
            time.sleep(1.0)
            left = [w for w in workers if alive(w)]
            if "Traceback" in err:
                return "traceback", err.strip().splitlines()[-1]
            if took > 5 or left:
                return "hang", f"ended after {took:.1f} s, {len(left)} workers left"
            kept = len(list((out / records).glob("seed_*.json")))
            again = trc(*args)
            if again.returncode != 0:
                return "loss", again.stderr.strip()[-160:]
            run = json.loads(again.stdout)["jobs_run"]
            return ok_if(
                run == 6 - kept,
                f"ended in {took:.1f} s, {kept} records kept, rerun ran {run}",
                f"rerun ran {run}",
            )

        return probe

    def mock_ctrl_c(self) -> tuple[str, str]:
        proc = popen("mock-controller", "--interface", "virtual", "--seconds", 25)
        assert proc.stderr is not None
        line = proc.stderr.readline()
        while line and not line.startswith("mock controller on"):
            line = proc.stderr.readline()
        time.sleep(0.3)
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            return "hang", "alive 10 s after Ctrl-C"
        return ok_if(time.monotonic() - sent < 5, "ended at once", "slow", "hang")

    def train_sigterm(self) -> tuple[str, str]:
        out = self.dir("train_sigterm")
        proc = popen("train", "--world", OPEN, "--trials", 20, "--out", out, "--no-figures")
        csv = out / "trials.csv"
        deadline = time.monotonic() + 60
        while not (csv.exists() and len(csv.read_text().splitlines()) >= 3) and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            return "hang", "alive 30 s after SIGTERM"
        if proc.returncode != 143 or "terminated" not in err:
            return "silent", f"status {proc.returncode}: {err.strip()[-100:]}"
        again = trc("train", "--world", OPEN, "--trials", 20, "--out", out, "--no-figures", "--resume")
        reference = self.dir("train_reference")
        whole = trc("train", "--world", OPEN, "--trials", 20, "--out", reference, "--no-figures")
        same = (
            again.returncode == whole.returncode == 0
            and csv.read_bytes() == (reference / "trials.csv").read_bytes()
        )
        return ok_if(same, "status 143, resumed identically", "resume differs", "loss")

    # -- ray --------------------------------------------------------------------------------------------
    def bad_address(self, address: str, part: str) -> Probe:
        def probe() -> tuple[str, str]:
            started = time.monotonic()
            try:
                cp = trc(
                    "benchmark",
                    "--worlds",
                    OPEN,
                    "--seeds",
                    1,
                    "--trials",
                    1,
                    "--executor",
                    "ray",
                    "--address",
                    address,
                    "--out",
                    self.dir("address"),
                    timeout=60,
                )
            except subprocess.TimeoutExpired:
                return "hang", "still running after 60 s"
            verdict = refused(cp, part)
            took = time.monotonic() - started
            return verdict if took < 30 else ("hang", f"{took:.0f} s")

        return probe

    def ray_job_fails(self) -> tuple[str, str]:
        out = self.dir("ray_fail")
        base = ["benchmark", "--worlds", OPEN, "--seeds", 1, "--trials", 1, "--out", out]
        assert trc(*base).returncode == 0
        for record in (out / "records").rglob("*.json"):
            record.unlink()
        cp = trc(*base, "--learner", "paper", "--executor", "ray", timeout=180)
        verdict, detail = refused(cp, "learner:")
        if verdict == "ok" and ("\x1b[" in cp.stderr or "Unhandled error" in cp.stderr):
            return "traceback", "colour codes or Ray's report beside the error line"
        return verdict, detail

    # -- records and outputs ------------------------------------------------------------------------------
    def loop(self, command: str, flag: str) -> Probe:
        def probe() -> tuple[str, str]:
            loop = self.dir("loop")
            loop.parent.mkdir(parents=True, exist_ok=True)
            loop.symlink_to(loop)
            return refused(trc(command, flag, OPEN, "--out", loop), "--out: cannot be followed")

        return probe

    def bad_record(self, content: str) -> Probe:
        def probe() -> tuple[str, str]:
            out = self.dir("record")
            record = out / "records" / "bias" / "open" / "seed_0.json"
            record.parent.mkdir(parents=True)
            record.write_text(content)
            cp = trc(
                "compare", "--world", OPEN, "--methods", "bias", "--seeds", 1, "--trials", 1, "--out", out
            )
            return refused(cp, str(record))

        return probe

    def benchmark_trials(self) -> tuple[str, str]:
        out = self.dir("bench_trials")
        base = ["benchmark", "--worlds", OPEN, "--seeds", 1, "--workers", 1, "--out", out]
        assert trc(*base, "--trials", 3).returncode == 0
        return refused(trc(*base, "--trials", 2), "trials: the record has 3, this benchmark 2")

    def compare_world_changed(self) -> tuple[str, str]:
        out = self.dir("compare_world")
        world = out.parent / f"{out.name}.toml"
        world.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(OPEN, world)
        base = ["compare", "--world", world, "--methods", "bias", "--seeds", 1, "--trials", 2, "--out", out]
        assert trc(*base).returncode == 0
        world.write_text(OPEN.read_text().replace("position = [8.5, 5.5]", "position = [8.0, 6.0]"))
        return refused(trc(*base), "world_sha256: the record has")

    def reproduce_again(self) -> tuple[str, str]:
        out = self.dir("reproduce_again")
        base = [
            "reproduce",
            "--world",
            OPEN,
            "--seeds",
            2,
            "--trials",
            2,
            "--workers",
            1,
            "--out",
            out,
            "--json",
        ]
        first, second = trc(*base), trc(*base)
        if first.returncode or second.returncode:
            return "silent", (first.stderr + second.stderr).strip()[-120:]
        a, b = json.loads(first.stdout), json.loads(second.stdout)
        ran = (a.pop("jobs_run"), b.pop("jobs_run"))
        return ok_if(a == b and ran == (2, 0), "the records answer the rerun, the same table", f"ran {ran}")

    def reproduce_other(self, flag: str, value: object, part: str) -> Probe:
        def probe() -> tuple[str, str]:
            out = self.dir("reproduce_other")
            base = ["reproduce", "--world", OPEN, "--seeds", 1, "--trials", 2, "--workers", 1, "--out", out]
            assert trc(*base).returncode == 0
            return refused(trc(*base, flag, value), part)

        return probe

    def bench_other_physics(self) -> tuple[str, str]:
        out = self.dir("bench_physics")
        base = ["benchmark", "--worlds", OPEN, "--seeds", 1, "--trials", 1, "--workers", 1, "--out", out]
        assert trc(*base).returncode == 0
        return refused(trc(*base, "--physics-hz", 240), "settings: the record has")

    def compare_other_physics(self) -> tuple[str, str]:
        out = self.dir("compare_physics")
        base = ["compare", "--world", OPEN, "--methods", "bias", "--seeds", 1, "--trials", 1, "--out", out]
        assert trc(*base).returncode == 0
        return refused(trc(*base, "--physics-hz", 240), "sim: the record has")

    # -- CAN, replay ----------------------------------------------------------------------------------------
    def two_hosts(self) -> tuple[str, str]:
        code = f"""
import threading, can
from hal import SecondHost, load_world
from hal.canbus import CanRobot
from hal.mock import MockController
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.training import train
world = load_world({str(OPEN)!r})
bus = can.Bus(interface="virtual", channel="two-hosts")
out = {{}}
def host(name):
    try:
        train(world, {str(self.work)!r} + "/host_" + name, TrainConfig(trials=3), lambda w: CanRobot(interface="virtual", channel="two-hosts"))
        out[name] = "finished"
    except SecondHost as exc:
        out[name] = "SecondHost"
with MockController(world, bus):
    ts = [threading.Thread(target=host, args=(n,)) for n in "ab"]
    [t.start() for t in ts]; [t.join(60) for t in ts]
bus.shutdown()
print(sorted(out.values()))
"""
        cp = python(code)
        if crashed(cp):
            return "traceback", cp.stderr.strip().splitlines()[-1]
        return ok_if(
            "['SecondHost', 'SecondHost']" in cp.stdout,
            "both hosts stop: another host on the bus",
            cp.stdout.strip(),
        )

    def replay_relocation(self) -> tuple[str, str]:
        out = self.dir("replay")
        log = out / "run.asc"
        cp = trc("drive", "--world", OPEN, "--seconds", 1, "--backend", "can", "--mock", "--can-log", log)
        if cp.returncode:
            return "silent", cp.stderr.strip()[-100:]
        assert (
            trc(
                "drive",
                "--world",
                OPEN,
                "--pose",
                3,
                3,
                0,
                "--seconds",
                1,
                "--backend",
                "can",
                "--mock",
                "--can-log",
                out / "second.asc",
            ).returncode
            == 0
        )
        first = log.read_text().splitlines(keepends=True)
        second = (out / "second.asc").read_text().splitlines(keepends=True)
        frames = [ln for ln in second if " Rx " in ln or " Tx " in ln]
        joined = out / "joined.asc"
        joined.write_text("".join(first[:-1] + frames + first[-1:]))
        lines = joined.read_text().splitlines(keepends=True)
        ack = next(
            i for i, ln in enumerate(lines) if " 180 " in ln and i > len(first)
        )  # the second RESET_ACK
        fields = lines[ack - 1].split()  # the second relocation's request, just before its answer
        at = fields.index("d") + 2
        fields[at] = "zz"
        lines[ack - 1] = "   " + " ".join(fields) + "\n"
        joined.write_text("".join(lines))
        cp = trc("replay", joined, "--json")
        if cp.returncode:
            return ("traceback" if crashed(cp) else "silent"), cp.stderr.strip()[-120:]
        path = json.loads(cp.stdout)
        trials = sorted({p["trial"] for p in path})
        noted = "its start is unknown" in cp.stderr or "starts a period late" in cp.stderr
        return ok_if(
            noted and max(p["x"] for p in path) < 10.0,
            f"trials {trials}, the damage noted",
            cp.stderr.strip()[-160:],
        )

    def replay_random(self) -> tuple[str, str]:
        log = self.dir("random") / "x.asc"
        log.parent.mkdir(parents=True)
        log.write_bytes(os.urandom(5000))
        return refused(trc("replay", log), "not a CAN log")

    # -- the environment, poses ------------------------------------------------------------------------------
    def env(self, options: str, part: str) -> Probe:
        def probe() -> tuple[str, str]:
            code = f"""
import gymnasium, numpy as np
import trc.envs
from hal import Pose
env = gymnasium.make("trc/GoalReaching-v0", world={str(PAPER)!r})
try:
    env.reset(options={options})
    print("accepted")
except ValueError as exc:
    print("refused:", exc)
"""
            cp = python(code)
            if crashed(cp):
                return "traceback", cp.stderr.strip().splitlines()[-1]
            return ok_if(
                cp.stdout.startswith("refused") and part in cp.stdout,
                cp.stdout.strip()[:140],
                cp.stdout.strip()[:140],
            )

        return probe

    def env_accepts(self, options: str) -> tuple[str, str]:
        code = f"""
import gymnasium, numpy as np
import trc.envs
env = gymnasium.make("trc/GoalReaching-v0", world={str(PAPER)!r})
env.reset(options={options})
print("accepted")
"""
        cp = python(code)
        return ok_if(cp.stdout.strip() == "accepted", "accepted", (cp.stderr or cp.stdout).strip()[-120:])

    def pose(self, command: str, pose: list[object], part: str, *extra: object) -> Probe:
        return lambda: refused(trc(command, "--world", PAPER, "--pose", *pose, *extra), part)

    # -- the learner, physics, benches -------------------------------------------------------------------------
    def learner(self, text: str, part: str) -> Probe:
        return lambda: refused(
            trc("train", "--world", OPEN, "--trials", 1, "--out", self.dir("learner"), "--learner", text),
            part,
        )

    def physics(self, *args: object, part: str) -> Probe:
        return lambda: refused(
            trc("train", "--world", OPEN, "--trials", 1, "--out", self.dir("physics"), *args), part
        )

    def resume_other_physics(self) -> tuple[str, str]:
        out = self.dir("resume_physics")
        assert trc("train", "--world", OPEN, "--trials", 1, "--out", out, "--no-figures").returncode == 0
        cp = trc(
            "train",
            "--world",
            OPEN,
            "--trials",
            2,
            "--out",
            out,
            "--no-figures",
            "--resume",
            "--physics-hz",
            240,
        )
        return refused(cp, "sim: the run has")

    def evaluate_run_physics(self) -> tuple[str, str]:
        out = self.dir("evaluate_physics")
        assert (
            trc(
                "train",
                "--world",
                OPEN,
                "--trials",
                2,
                "--out",
                out,
                "--no-figures",
                "--physics-hz",
                240,
                "--solver-iterations",
                50,
            ).returncode
            == 0
        )
        own = trc("evaluate", out, "--json")
        told = trc("evaluate", out, "--json", "--physics-hz", 240, "--solver-iterations", 50)
        return ok_if(
            own.returncode == told.returncode == 0 and own.stdout == told.stdout,
            "evaluate takes the run's 240 Hz",
            "evaluate ran other physics",
        )

    def legacy_trajectories(self) -> tuple[str, str]:
        out = self.dir("legacy")
        assert trc("train", "--world", OPEN, "--trials", 2, "--out", out, "--no-figures").returncode == 0
        code = f"""
import numpy as np
from pathlib import Path
from trc.experiment.run.files import load_trajectories
out = Path({str(out)!r})
np.savez_compressed(out / "trajectories.npz", **load_trajectories(out, 2))
for p in (out / "trajectories").iterdir(): p.unlink()
(out / "trajectories").rmdir()
"""
        assert python(code).returncode == 0
        cp = trc("train", "--world", OPEN, "--trials", 3, "--out", out, "--no-figures", "--resume")
        files = (
            sorted(p.name for p in (out / "trajectories").iterdir())
            if (out / "trajectories").exists()
            else []
        )
        return ok_if(
            cp.returncode == 0 and len(files) == 3,
            "a run of one trajectories.npz resumes",
            cp.stderr.strip()[-100:],
            "loss",
        )

    def damaged_trial_file(self) -> tuple[str, str]:
        out = self.dir("damaged_trial")
        assert trc("train", "--world", OPEN, "--trials", 2, "--out", out, "--no-figures").returncode == 0
        first = out / "trajectories" / "trial_0001.npz"
        first.write_bytes(first.read_bytes()[:50])
        return refused(
            trc("train", "--world", OPEN, "--trials", 3, "--out", out, "--no-figures", "--resume"),
            "trial_0001.npz: damaged",
        )

    def stray_trial_file(self) -> tuple[str, str]:
        out = self.dir("stray")
        assert trc("train", "--world", OPEN, "--trials", 2, "--out", out, "--no-figures").returncode == 0
        shutil.copy(out / "trajectories" / "trial_0002.npz", out / "trajectories" / "trial_0007.npz")
        cp = trc("train", "--world", OPEN, "--trials", 3, "--out", out, "--no-figures", "--resume")
        files = sorted(p.name for p in (out / "trajectories").iterdir())
        return ok_if(
            cp.returncode == 0 and files == ["trial_0001.npz", "trial_0002.npz", "trial_0003.npz"],
            "a later trial's file the checkpoint lacks is removed",
            str(files),
        )

    def bench(self, *args: object, part: str) -> Probe:
        return lambda: refused(trc("bench", *args), part)

    def generate_own_index(self) -> tuple[str, str]:
        out = self.dir("generate")
        first = trc("worlds", "generate", "--count", 2, "--out", out)
        second = trc("worlds", "generate", "--count", 2, "--seed", 1, "--out", out, "--force")
        third = trc("worlds", "generate", "--count", 2, "--seed", 1, "--out", out)
        return ok_if(
            first.returncode == second.returncode == third.returncode == 0,
            "its own index is replaced, the suite's other files with --force",
            third.stderr.strip()[-100:],
        )

    def all(self) -> list[tuple[str, str, Probe]]:
        probes: list[tuple[str, str, Probe]] = [
            # the findings: hangs
            (
                "found",
                "Ctrl-C of benchmark --workers 2",
                self.interrupted(
                    ["benchmark", "--worlds", OPEN, "--seeds", 6, "--trials", 3],
                    "records/open",
                    signal.SIGINT,
                ),
            ),
            (
                "found",
                "Ctrl-C of compare --methods biasing --seeds 6",
                self.interrupted(
                    ["compare", "--world", OPEN, "--methods", "biasing", "--seeds", 6, "--trials", 4],
                    "records/biasing/open",
                    signal.SIGINT,
                ),
            ),
            (
                "found",
                "kill -TERM of benchmark",
                self.interrupted(
                    ["benchmark", "--worlds", OPEN, "--seeds", 6, "--trials", 3],
                    "records/open",
                    signal.SIGTERM,
                ),
            ),
            ("found", "Ctrl-C of mock-controller --seconds 25", self.mock_ctrl_c),
            # tracebacks
            ("found", "benchmark --out a symlink loop", self.loop("benchmark", "--worlds")),
            ("found", "compare --out a symlink loop", self.loop("compare", "--world")),
            ("found", "compare record []", self.bad_record("[]")),
            ("found", "compare record null", self.bad_record("null")),
            ("found", 'compare record {"format": 1}', self.bad_record('{"format": 1}')),
            (
                "found",
                "mock-controller --seconds inf",
                lambda: refused(
                    trc("mock-controller", "--interface", "virtual", "--seconds", "inf"), "--seconds"
                ),
            ),
            # silent wrong results
            ("found", "benchmark --trials 2 into 3-trial runs", self.benchmark_trials),
            ("found", "compare after the goal moved", self.compare_world_changed),
            ("found", "two CAN hosts on one controller", self.two_hosts),
            ("found", "replay: a damaged relocation request", self.replay_relocation),
            ("found", "replay: random bytes as .asc", self.replay_random),
            (
                "found",
                "env.reset start inside the box",
                self.env('{"start": [5.0, 4.4, 0]}', "clear of obstacles"),
            ),
            ("found", "drive --pose inside the box", self.pose("drive", [5, 4.4, 0], "clear of obstacles")),
            (
                "found",
                "env.reset a Pose at (100, 100)",
                self.env('{"start": Pose(100.0, 100.0, 0.0)}', "got a Pose"),
            ),
            (
                "found",
                "env.reset robot_seed 1.7",
                self.env('{"robot_seed": 1.7}', "robot_seed: expected an integer"),
            ),
            (
                "found",
                "mock-controller --seconds nan",
                lambda: refused(
                    trc("mock-controller", "--interface", "virtual", "--seconds", "nan"), "--seconds"
                ),
            ),
            (
                "found",
                "mock-controller --seconds -5",
                lambda: refused(
                    trc("mock-controller", "--interface", "virtual", "--seconds", "-5"), "--seconds"
                ),
            ),
            (
                "found",
                "--learner depth_scale_m 1e-300",
                self.learner('{"depth_scale_m": 1e-300}', "depth_scale_m:"),
            ),
            (
                "found",
                "--learner field_length_m 1e-300",
                self.learner('{"field_length_m": 1e-300}', "field_length_m:"),
            ),
            (
                "found",
                "--learner hold_max_periods 1e23",
                self.learner('{"hold_max_periods": 100000000000000000000000}', "hold_max_periods:"),
            ),
            # data loss
            ("found", "worlds generate over a user's index.md", lambda: self._index()),
            # new: what the fixes touch
            ("new", "train SIGTERM, then resume", self.train_sigterm),
            (
                "new",
                "SIGTERM of reproduce --workers 2",
                self.interrupted(
                    ["reproduce", "--world", OPEN, "--seeds", 6, "--trials", 3], "records", signal.SIGTERM
                ),
            ),
            ("new", "reproduce run twice: records answer", self.reproduce_again),
            (
                "new",
                "reproduce --trials 3 into 2-trial records",
                self.reproduce_other("--trials", 3, "trials: the record has 2"),
            ),
            (
                "new",
                "reproduce --noise realistic into noiseless records",
                self.reproduce_other("--noise", "realistic", "settings: the record has"),
            ),
            ("new", "benchmark --physics-hz 240 into 120 Hz records", self.bench_other_physics),
            ("new", "compare --physics-hz 240 into 120 Hz records", self.compare_other_physics),
            (
                "new",
                "train --physics-hz 100.3 (not whole steps)",
                self.physics("--physics-hz", 100.3, part="--physics-hz:"),
            ),
            ("new", "train --physics-hz 0", self.physics("--physics-hz", 0, part="--physics-hz:")),
            ("new", "train --physics-hz nan", self.physics("--physics-hz", "nan", part="--physics-hz:")),
            (
                "new",
                "train --solver-iterations 0",
                self.physics("--solver-iterations", 0, part="--solver-iterations:"),
            ),
            ("new", "resume with another --physics-hz", self.resume_other_physics),
            ("new", "evaluate takes the run's physics", self.evaluate_run_physics),
            ("new", "resume a run of one trajectories.npz", self.legacy_trajectories),
            ("new", "a damaged trajectories/trial_0001.npz", self.damaged_trial_file),
            ("new", "a stray trajectory of a later trial", self.stray_trial_file),
            (
                "new",
                "bench trials --trials 10",
                self.bench("trials", "--trials", 10, part="at least 2 windows"),
            ),
            ("new", "bench can --rounds 0", self.bench("can", "--rounds", 0, part="--rounds")),
            (
                "new",
                "mock-controller --physics-hz 7",
                lambda: refused(
                    trc("mock-controller", "--interface", "virtual", "--physics-hz", 7), "--physics-hz:"
                ),
            ),
            ("new", "drive --pose inside the goal", self.pose("drive", [9.0, 4.1, 0], "outside the goal")),
            ("new", "sense --pose inside the box", self.pose("sense", [5.0, 4.0, 0], "clear of obstacles")),
            (
                "new",
                "show --pose inside the box",
                self.pose("show", [5.0, 4.0, 0], "clear of obstacles", "--out", str(self.work / "x.png")),
            ),
            (
                "new",
                "env.reset start [x, y]",
                self.env('{"start": [1.0, 2.0]}', "expected [x, y, heading_deg]"),
            ),
            ("new", "env.reset robot_seed True", self.env('{"robot_seed": True}', "robot_seed")),
            (
                "new",
                "env.reset robot_seed np.int64(3)",
                lambda: self.env_accepts('{"robot_seed": np.int64(3)}'),
            ),
            ("new", "--learner exploration 'ou'", self.learner('{"exploration": "ou"}', "exploration:")),
            ("new", "--learner count_cell_m 1e-9", self.learner('{"count_cell_m": 1e-9}', "count_cell_m:")),
            ("new", "worlds generate over its own index", self.generate_own_index),
            ("new", "--address nonsense", self.bad_address("no-such-host.invalid:xyz", "--address")),
        ]
        if self.ray:
            probes += [
                (
                    "found",
                    "--executor ray --address 127.0.0.1:1",
                    self.bad_address("127.0.0.1:1", "no Ray cluster answers"),
                ),
                ("found", "a job that fails on Ray", self.ray_job_fails),
                (
                    "new",
                    "--address ray://127.0.0.1:1",
                    self.bad_address("ray://127.0.0.1:1", "no Ray cluster answers"),
                ),
            ]
        return probes

    def _index(self) -> tuple[str, str]:
        notes = self.dir("notes")
        notes.mkdir(parents=True)
        (notes / "index.md").write_text("# mine\n")
        verdict = refused(
            trc("worlds", "generate", "--count", 2, "--out", notes), "index.md: exists and is not the index"
        )
        kept = (notes / "index.md").read_text() == "# mine\n"
        return verdict if kept else ("loss", "index.md replaced")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="run the probes whose description holds this")
    parser.add_argument("--no-ray", action="store_true", help="leave out the probes that start Ray")
    parser.add_argument("--work", type=Path, help="directory for the probes' files (default: temporary)")
    args = parser.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="trc-probes-"))
    work.mkdir(parents=True, exist_ok=True)
    probes = SweepProbes(work, ray=not args.no_ray)
    counts: Counter[str] = Counter()
    kinds: Counter[str] = Counter()
    for kind, name, probe in probes.all():
        if args.only and args.only not in name:
            continue
        try:
            verdict, detail = probe()
        except Exception as exc:  # the probe itself failed: counted as a defect to look at
            verdict, detail = "silent", f"probe failed: {type(exc).__name__}: {exc}"
        counts[verdict] += 1
        kinds[f"{kind} {verdict}"] += 1
        print(f"{verdict:<9} [{kind}] {name}: {detail}", flush=True)
    total = sum(counts.values())
    print(
        f"{total} probes ({kinds['found ok'] + sum(v for k, v in kinds.items() if k.startswith('found ') and k != 'found ok')} "
        f"findings, the rest new): {counts['ok']} ok, {counts['traceback']} tracebacks, {counts['silent']} silent "
        f"wrong results, {counts['hang']} hangs, {counts['loss']} data losses"
    )
    return 0 if counts["ok"] == total else 1


if __name__ == "__main__":
    sys.exit(main())
