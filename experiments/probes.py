"""Probes of bad input, damaged files and interruptions, each run as a user would run ``trc``.

    python experiments/probes.py [--only WORD]

Every probe runs ``python -m trc ...`` in a subprocess (from this repository) and is judged:
``ok``; ``traceback`` (a Python traceback or an "internal error" without ``--debug``);
``silent`` (a wrong result or an accepted mistake, without an error); ``loss`` (a file that held
results was changed or removed, or a run could not be continued). Prints one line per probe and
the counts; exits 1 unless every probe is ok.
"""

from __future__ import annotations

import argparse
import hashlib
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

ROOT = Path(__file__).resolve().parent.parent
WORLDS = ROOT / "experiments" / "worlds"
OPEN, PAPER = WORLDS / "open.toml", WORLDS / "paper.toml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def trc(
    *args: object, cwd: Path = ROOT, umask: int | None = None, timeout: float = 240
) -> subprocess.CompletedProcess:
    def set_umask() -> None:
        if umask is not None:
            os.umask(umask)

    return subprocess.run(
        [sys.executable, "-m", "trc", *map(str, args)],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=set_umask,
    )


def python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=240
    )


def digest(*paths: Path) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.read_bytes() if p.exists() else b"<missing>")
    return h.hexdigest()


def crashed(cp: subprocess.CompletedProcess) -> bool:
    return "Traceback" in cp.stderr or "internal error" in cp.stderr


def refused(cp: subprocess.CompletedProcess, *parts: str) -> tuple[str, str]:
    """A refusal: status 2, one line ``error: ...`` holding ``parts``."""
    last = cp.stderr.strip().splitlines()[-1] if cp.stderr.strip() else ""
    if crashed(cp):
        return "traceback", last
    errors = [ln for ln in cp.stderr.splitlines() if ln.startswith("error:")]
    if cp.returncode == 2 and len(errors) == 1 and all(p in errors[0] for p in parts):
        return "ok", errors[0]
    if cp.returncode == 0:
        return "silent", f"accepted: {last or cp.stdout.strip()[-120:]}"
    return "silent", f"status {cp.returncode}: {last}"


def train(out: Path, *extra: object, world: Path = OPEN, trials: int = 2) -> subprocess.CompletedProcess:
    return trc("train", "--world", world, "--trials", trials, "--out", out, "--no-figures", *extra)


class Probes:
    def __init__(self, work: Path) -> None:
        self.work = work
        self.results: list[tuple[str, str, str]] = []
        self._n = 0
        ref = self.dir("reference")
        assert train(ref, trials=3).returncode == 0
        self.reference = (ref / "trials.csv").read_bytes()
        self._long: bytes | None = None

    def long_reference(self) -> bytes:
        """trials.csv of an undisturbed 20-trial run (long enough to be interrupted)."""
        if self._long is None:
            ref = self.dir("reference_20")
            assert train(ref, trials=20).returncode == 0
            self._long = (ref / "trials.csv").read_bytes()
        return self._long

    def dir(self, name: str) -> Path:
        self._n += 1
        return self.work / f"{self._n:02d}_{name}"

    def run_run(self, name: str, trials: int = 2, world: Path = OPEN) -> Path:
        out = self.dir(name)
        cp = train(out, world=world, trials=trials)
        assert cp.returncode == 0, cp.stderr
        return out

    # -- data lost -------------------------------------------------------------------------------------
    def kill_between_renames(self) -> tuple[str, str]:
        out = self.dir("kill_renames")
        code = f"""
import os, signal, sys
real = os.replace
count = {{"n": 0}}
def replace(src, dst):
    if str(dst).endswith("learner.json"):
        count["n"] += 1
        if count["n"] == 3:  # the checkpoint after trial 2: the network renamed, then killed
            os.kill(os.getpid(), signal.SIGKILL)
    real(src, dst)
os.replace = replace
from trc.cli import main
sys.exit(main(["train", "--world", {str(OPEN)!r}, "--trials", "3", "--out", {str(out)!r}, "--no-figures"]))
"""
        killed = python(code)
        if killed.returncode != -signal.SIGKILL:
            return "silent", f"the probe did not die at the rename: {killed.returncode}"
        cp = train(out, "--resume", trials=3)
        if cp.returncode != 0:
            return "loss", f"resume refused: {cp.stderr.strip().splitlines()[-1:]}"
        same = (out / "trials.csv").read_bytes() == self.reference
        return ("ok", "resumed to the uninterrupted trials.csv") if same else ("silent", "trials.csv differs")

    def resume_without_checkpoint(self) -> tuple[str, str]:
        out = self.run_run("no_meta")
        (out / "learner.json").unlink()
        kept = digest(out / "trials.csv", *sorted((out / "trajectories").glob("*.npz")))
        verdict = refused(train(out, "--resume", trials=3), "learner.json: missing")
        if digest(out / "trials.csv", *sorted((out / "trajectories").glob("*.npz"))) != kept:
            return "loss", "trials.csv or a trajectory overwritten"
        return verdict

    def two_writers(self) -> tuple[str, str]:
        reference = self.long_reference()
        out = self.dir("two_writers")
        cmd = [sys.executable, "-m", "trc", "train", "--world", str(OPEN), "--trials", "20"]
        cmd += ["--out", str(out), "--no-figures"]
        pipes = {"cwd": ROOT, "env": ENV, "stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
        procs = [subprocess.Popen(cmd, **pipes)]  # type: ignore[call-overload]
        time.sleep(2.5)  # the first one is writing its trials
        procs.append(subprocess.Popen(cmd, **pipes))  # type: ignore[call-overload]
        outs = [p.communicate(timeout=240) for p in procs]
        codes = [p.returncode for p in procs]
        if sorted(codes) != [0, 2]:
            return "loss", f"exit codes {codes}: both wrote"
        err = outs[codes.index(2)][1]
        if "another trc train is writing here (pid" not in err:
            return "silent", err.strip()[-120:]
        if (out / "trials.csv").read_bytes() != reference:
            return "loss", "the winner's trials.csv differs from an undisturbed run"
        return "ok", [ln for ln in err.splitlines() if ln.startswith("error:")][0]

    def can_log_kept(self) -> tuple[str, str]:
        out = self.dir("can_log")
        out.mkdir()
        log = out / "run.asc"
        cp = trc("drive", "--world", OPEN, "--backend", "can", "--mock", "--seconds", "1", "--can-log", log)
        first = digest(log)
        trc("drive", "--world", OPEN, "--backend", "can", "--mock", "--seconds", "2", "--can-log", log)
        if cp.returncode != 0 or digest(log) != first:
            return "loss", "the first recording was overwritten"
        if not (out / "run.1.asc").exists():
            return "silent", "the second recording went nowhere"
        return "ok", "second recording in run.1.asc, the first kept"

    def ctrl_c(self) -> tuple[str, str]:
        reference = self.long_reference()
        out = self.dir("ctrl_c")
        cmd = [sys.executable, "-m", "trc", "train", "--world", str(OPEN), "--trials", "20"]
        cmd += ["--out", str(out), "--no-figures"]
        proc = subprocess.Popen(
            cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        csv = out / "trials.csv"
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and proc.poll() is None:  # interrupt it after trial 2
            if csv.exists() and len(csv.read_text().splitlines()) >= 3:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        if crashed(subprocess.CompletedProcess(cmd, proc.returncode, "", err)):
            return "traceback", err.strip().splitlines()[-1]
        if proc.returncode != 130:
            return "silent", f"not interrupted: status {proc.returncode}"
        cp = train(out, "--resume", trials=20)
        if cp.returncode != 0:
            return "loss", cp.stderr.strip()[-120:]
        same = (out / "trials.csv").read_bytes() == reference
        return ("ok", "interrupted (status 130), resumed identically") if same else ("silent", "differs")

    # -- silent wrong results -------------------------------------------------------------------------
    def edited_world(self) -> tuple[str, str]:
        world = self.work / "edited.toml"
        shutil.copy(OPEN, world)
        out = self.run_run("edited_world", world=world)
        world.write_text(OPEN.read_text().replace("radius = 0.4", "radius = 0.6"))
        return refused(train(out, "--resume", world=world, trials=3), "world:", "its task differs")

    def same_name_other_world(self) -> tuple[str, str]:
        out = self.run_run("same_name")
        other = self.work / "other" / "open.toml"
        other.parent.mkdir(exist_ok=True)
        other.write_text(OPEN.read_text().replace("position = [8.5, 5.5]", "position = [8.0, 6.0]"))
        return refused(train(out, "--resume", world=other, trials=3), "world:")

    def default_world_forgotten(self) -> tuple[str, str]:
        out = self.run_run("forgotten")
        cp = trc("train", "--trials", 3, "--out", out, "--resume", "--no-figures")
        return refused(cp, "world: the run is in 'open'")

    def other_trainer(self) -> tuple[str, str]:
        out = self.run_run("trainer")
        meta = json.loads((out / "learner.json").read_text())
        meta["trainer"]["max_steps"] = 40
        (out / "learner.json").write_text(json.dumps(meta))
        return refused(train(out, "--resume", trials=3), "trainer: the run has {max_steps: 40}")

    def evaluate_uses_runs_trainer(self) -> tuple[str, str]:
        out = self.dir("evaluate_trainer")
        code = f"""
from hal import load_world
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.training import train
from trc.method.trainer import TrainerConfig
train(load_world({str(OPEN)!r}), {str(out)!r}, TrainConfig(trials=1, trainer=TrainerConfig(max_steps=12)), sim_factory())
"""
        assert python(code).returncode == 0
        cp = trc("evaluate", out, "--json")
        if cp.returncode != 0:
            return ("traceback" if crashed(cp) else "silent"), cp.stderr.strip()[-120:]
        steps = [r["steps"] for r in json.loads(cp.stdout)]
        return ("ok", f"greedy steps {steps} <= 12") if max(steps) <= 12 else ("silent", f"steps {steps}")

    def shorter_csv(self) -> tuple[str, str]:
        out = self.run_run("shorter")
        csv = out / "trials.csv"
        csv.write_text("".join(csv.read_text().splitlines(keepends=True)[:-1]))
        kept = digest(csv)
        verdict = refused(train(out, "--resume", trials=3), "trials are missing")
        return ("loss", "trials.csv rewritten") if digest(csv) != kept else verdict

    def negative_count(self) -> tuple[str, str]:
        out = self.run_run("negative")
        meta = json.loads((out / "learner.json").read_text())
        (out / "learner.json").write_text(json.dumps({**meta, "trials_recorded": -1}))
        return refused(train(out, "--resume", trials=3), "trials_recorded: expected an integer >= 0")

    def replay_long_log(self) -> tuple[str, str]:
        out = self.dir("replay_long")
        log = self.work / "ten_trials.asc"
        cp = trc(
            "train",
            "--world",
            OPEN,
            "--trials",
            10,
            "--out",
            out,
            "--no-figures",
            "--backend",
            "can",
            "--mock",
            "--can-log",
            log,
        )
        assert cp.returncode == 0, cp.stderr
        lines = (out / "trials.csv").read_text().splitlines()[1:]
        periods = sum(int(line.split(",")[2]) + 1 for line in lines)
        rp = trc("replay", log, "--json")
        if rp.returncode != 0:
            return ("traceback" if crashed(rp) else "silent"), rp.stderr.strip()[-120:]
        got = len(json.loads(rp.stdout))
        return (
            ("ok", f"{got} of {periods} periods")
            if got == periods
            else ("silent", f"{got} of {periods} periods")
        )

    def replay_bad_line(self) -> tuple[str, str]:
        log = self.work / "ten_trials.asc"
        bad = self.work / "bad_line.asc"
        lines = log.read_text().splitlines(keepends=True)
        k = next(i for i, ln in enumerate(lines) if " Rx " in ln and i > len(lines) // 2)
        fields = lines[k].split()
        fields[fields.index("d") + 2] = "zz"
        lines[k] = "   " + " ".join(fields) + "\n"
        bad.write_text("".join(lines))
        whole = len(json.loads(trc("replay", log, "--json").stdout))
        cp = trc("replay", bad, "--json")
        if cp.returncode != 0:
            return ("traceback" if crashed(cp) else "silent"), cp.stderr.strip()[-120:]
        got = len(json.loads(cp.stdout))
        ok = got == whole - 1 and "1 damaged lines skipped" in cp.stderr
        return ("ok" if ok else "silent"), f"{got} of {whole} periods; {cp.stderr.strip()}"

    def learner_value(self, text: str, part: str) -> Callable[[], tuple[str, str]]:
        def probe() -> tuple[str, str]:
            return refused(train(self.dir("learner"), "--learner", text, trials=1), part)

        return probe

    def world_mistake(self, old: str, new: str, part: str) -> Callable[[], tuple[str, str]]:
        def probe() -> tuple[str, str]:
            world = self.work / "mistake.toml"
            assert old in PAPER.read_text(), old
            world.write_text(PAPER.read_text().replace(old, new, 1))
            return refused(trc("sense", "--world", world), part)

        return probe

    def heading_360(self) -> tuple[str, str]:
        world = self.work / "turned.toml"
        world.write_text(OPEN.read_text().replace("pose = [1.0, 2.0, 0.0]", "pose = [1.0, 2.0, 360.0]"))
        out = self.dir("heading_360")
        cp = train(out, world=world, trials=3)
        if cp.returncode != 0:
            return "silent", cp.stderr.strip()[-120:]
        same = (out / "trials.csv").read_bytes() == self.reference
        return ("ok", "the same trials as 0 deg") if same else ("silent", "trains differently from 0 deg")

    def heading_huge(self) -> tuple[str, str]:
        world = self.work / "huge.toml"
        world.write_text(OPEN.read_text().replace("pose = [1.0, 2.0, 0.0]", "pose = [1.0, 2.0, 1e300]"))
        cp = trc("sense", "--world", world, "--json")
        if crashed(cp):
            return "traceback", cp.stderr.strip().splitlines()[-1]
        return ("ok", "wrapped") if cp.returncode in (0, 2) else ("silent", cp.stderr[-120:])

    def pose(self, command: str, *pose: str) -> Callable[[], tuple[str, str]]:
        def probe() -> tuple[str, str]:
            return refused(trc(command, "--world", OPEN, "--pose", *pose), "--pose: expected")

        return probe

    def reproduce_json(self) -> tuple[str, str]:
        out = self.dir("reproduce")
        cp = trc("reproduce", "--world", OPEN, "--seeds", 1, "--trials", 1, "--workers", 1, "--out", out)
        if cp.returncode != 0:
            return ("traceback" if crashed(cp) else "silent"), cp.stderr.strip()[-120:]

        def constant(name: str) -> None:
            raise ValueError(name)

        try:
            json.loads((out / "reproduce.json").read_text(), parse_constant=constant)
        except ValueError as exc:
            return "silent", f"reproduce.json holds {exc}"
        return "ok", "strict JSON"

    def umask_mode(self) -> tuple[str, str]:
        out = self.dir("umask")
        cp = trc("train", "--world", OPEN, "--trials", 1, "--out", out, "--no-figures", umask=0o002)
        modes = {p.name: oct(p.stat().st_mode & 0o777) for p in out.iterdir() if not p.name.startswith(".")}
        ok = cp.returncode == 0 and set(modes.values()) <= {"0o664", "0o775"}
        return ("ok" if ok else "silent"), f"{modes}"

    def evaluate_elsewhere(self) -> tuple[str, str]:
        home = self.dir("relative")
        home.mkdir()
        shutil.copy(OPEN, home / "w.toml")
        assert (
            trc(
                "train", "--world", "w.toml", "--trials", 1, "--out", "run", "--no-figures", cwd=home
            ).returncode
            == 0
        )
        cp = trc("evaluate", home / "run", "--json", cwd=self.work)
        if cp.returncode != 0:
            return ("traceback" if crashed(cp) else "silent"), cp.stderr.strip()[-120:]
        return "ok", "evaluated from another directory"

    def out_is_file(self) -> tuple[str, str]:
        target = self.work / "a_file.txt"
        target.write_text("keep\n")
        t0 = time.monotonic()
        verdict = refused(train(target, trials=1), "expected a run directory, got a file")
        if target.read_text() != "keep\n":
            return "loss", "the file was changed"
        return verdict[0], f"{verdict[1]} ({time.monotonic() - t0:.1f} s)"

    def resume_and_out(self) -> tuple[str, str]:
        a, b = self.dir("resume_a"), self.dir("out_b")
        return refused(trc("train", "--world", OPEN, "--resume", a, "--out", b), "two run directories")

    # -- tracebacks ------------------------------------------------------------------------------------
    def damaged_trajectories(self) -> tuple[str, str]:
        out = self.run_run("damaged_npz")
        (out / "trajectories" / "trial_0002.npz").write_bytes(b"not a zip")  # a trial's own file
        return refused(train(out, "--resume", trials=3), "trial_0002.npz: damaged")

    def meta_field(
        self, key: str, value: object = None, resume: bool = False
    ) -> Callable[[], tuple[str, str]]:
        def probe() -> tuple[str, str]:
            out = self.run_run("meta")
            meta = json.loads((out / "learner.json").read_text())
            if value is None:
                del meta[key]
            else:
                meta[key] = value
            (out / "learner.json").write_text(json.dumps(meta))
            cp = train(out, "--resume", trials=3) if resume else trc("evaluate", out)
            return refused(cp, f"learner.json: {key}:")

        return probe

    def blf(self, content: bytes) -> Callable[[], tuple[str, str]]:
        def probe() -> tuple[str, str]:
            log = self.work / "bad.blf"
            log.write_bytes(content)
            return refused(trc("replay", log), "not a readable CAN log")

        return probe

    def not_utf8(self) -> tuple[str, str]:
        world = self.work / "latin1.toml"
        world.write_bytes(OPEN.read_bytes().replace(b'"open"', b'"\xf6pen"'))
        return refused(trc("sense", "--world", world), "latin1.toml: expected UTF-8 text")

    def debug_after(self) -> tuple[str, str]:
        world = self.work / "broken.toml"
        world.write_text("name = ")
        cp = trc("sense", "--world", world, "--debug")
        if cp.returncode != 0 and "Traceback" in cp.stderr and "WorldError" in cp.stderr:
            return "ok", "traceback shown with --debug after the subcommand"
        return "silent", cp.stderr.strip()[-120:]

    def all(self) -> list[tuple[str, str, Callable[[], tuple[str, str]]]]:
        lv, wm = self.learner_value, self.world_mistake
        return [
            ("data", "kill between the checkpoint's renames", self.kill_between_renames),
            ("data", "--resume with learner.json missing", self.resume_without_checkpoint),
            ("data", "two trc train into one --out", self.two_writers),
            ("data", "--can-log onto an existing log", self.can_log_kept),
            ("data", "Ctrl-C during trc train, then --resume", self.ctrl_c),
            ("wrong", "resume with the world file edited", self.edited_world),
            ("wrong", "resume with another world of the same name", self.same_name_other_world),
            ("wrong", "resume with --world forgotten", self.default_world_forgotten),
            ("wrong", "resume with other trainer settings", self.other_trainer),
            ("wrong", "evaluate with the run's trainer", self.evaluate_uses_runs_trainer),
            ("wrong", "trials.csv shorter than the checkpoint", self.shorter_csv),
            ("wrong", "negative trial count", self.negative_count),
            ("wrong", "replay of a 10-trial log", self.replay_long_log),
            ("wrong", "replay with one bad hex line", self.replay_bad_line),
            ("wrong", 'learner {"backup": "no"}', lv('{"backup": "no"}', "backup: expected true or false")),
            ("wrong", 'learner {"gamma": true}', lv('{"gamma": true}', "gamma: expected a finite number")),
            (
                "wrong",
                "learner turn-rate limit 0",
                lv('{"max_turn_rate_rps": 0}', "max_turn_rate_rps: expected > 0"),
            ),
            (
                "wrong",
                "learner turn-rate limit -1",
                lv('{"max_turn_rate_rps": -1}', "max_turn_rate_rps: expected > 0"),
            ),
            (
                "wrong",
                "learner infinite Σ",
                lv('{"sigma_width": Infinity}', "sigma_width: expected a finite"),
            ),
            (
                "wrong",
                "learner infinite field width",
                lv('{"field_length_m": 1e999}', "field_length_m: expected"),
            ),
            ("wrong", "learner negative slope", lv('{"f_slope": -2}', "f_slope: expected >= 0")),
            ("wrong", "learner NaN slope", lv('{"f_slope": NaN}', "f_slope: expected a finite number")),
            ("wrong", "learner infinite T(0)", lv('{"t0": Infinity}', "t0: expected a finite number")),
            (
                "wrong",
                "world: home inside the goal",
                wm(
                    "pose = [1.0, 4.0, 0.0]",
                    "pose = [8.9, 4.0, 0.0]",
                    "home.pose: expected a start outside the goal",
                ),
            ),
            (
                "wrong",
                "world: goal radius over the arena",
                wm("radius = 0.4", "radius = 12.0", "goal.radius: expected less than"),
            ),
            (
                "wrong",
                "world: obstacle outside the arena",
                wm(
                    "center = [5.0, 4.4]",
                    "center = [25.0, 4.4]",
                    "obstacles[0]: expected an obstacle reaching into the arena",
                ),
            ),
            ("wrong", "world: heading 360 deg trains as 0 deg", self.heading_360),
            ("wrong", "world: heading 1e300 deg", self.heading_huge),
            ("wrong", "sense --pose outside the arena", self.pose("sense", "20", "4", "0")),
            ("wrong", "sense --pose NaN", self.pose("sense", "nan", "4", "0")),
            ("wrong", "drive --pose outside the arena", self.pose("drive", "1", "-3", "0")),
            ("wrong", "drive --pose NaN heading", self.pose("drive", "1", "4", "nan")),
            ("wrong", "reproduce.json is JSON", self.reproduce_json),
            ("wrong", "result files follow the umask", self.umask_mode),
            ("wrong", "evaluate from another directory, relative --world", self.evaluate_elsewhere),
            ("wrong", "--out naming a file", self.out_is_file),
            ("wrong", "--resume DIR --out X", self.resume_and_out),
            ("trace", "a damaged trajectory of a trial", self.damaged_trajectories),
            *(
                ("trace", f"evaluate: learner.json without {k}", self.meta_field(k))
                for k in ("seed", "no_bias", "world", "trials_recorded")
            ),
            ("trace", "resume: learner.json without seed", self.meta_field("seed", resume=True)),
            ("trace", "evaluate: seed a string", self.meta_field("seed", "zero")),
            ("trace", "resume: no_bias a number", self.meta_field("no_bias", 1, resume=True)),
            ("trace", "evaluate: trainer a list", self.meta_field("trainer", [1, 2])),
            ("trace", "empty .blf", self.blf(b"")),
            ("trace", "garbage .blf", self.blf(b"\x13garbage" * 50)),
            ("trace", "non-UTF-8 world file", self.not_utf8),
            ("trace", "trc sense --debug (after the subcommand)", self.debug_after),
        ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="run the probes whose description holds this")
    parser.add_argument("--work", type=Path, help="directory for the probes' files (default: temporary)")
    args = parser.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="trc-probes-"))
    work.mkdir(parents=True, exist_ok=True)
    probes = Probes(work)
    counts: Counter[str] = Counter()
    for kind, name, probe in probes.all():
        if args.only and args.only not in name:
            continue
        try:
            verdict, detail = probe()
        except Exception as exc:  # the probe itself failed: count it as a defect to look at
            verdict, detail = "silent", f"probe failed: {type(exc).__name__}: {exc}"
        counts[verdict] += 1
        print(f"{verdict:<9} [{kind}] {name}: {detail}", flush=True)
    total = sum(counts.values())
    print(
        f"{total} probes: {counts['ok']} ok, {counts['traceback']} tracebacks, "
        f"{counts['silent']} silent wrong results, {counts['loss']} data losses"
    )
    return 0 if counts["ok"] == total else 1


if __name__ == "__main__":
    sys.exit(main())
