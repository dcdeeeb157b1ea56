"""Kill ``trc train`` with SIGKILL at random moments, resume it each time, and compare the end
with an uninterrupted run: ``trials.csv`` byte for byte, the network, and the trajectories.

    python experiments/kill_resume.py --kills 20 --trials 80

Every attempt runs the same command line (``trc train ... --resume``, which starts a run in an
empty directory), as a user would after a crash or a power cut. Prints one line per attempt and
a summary; exits 1 if the resumed run differs from the uninterrupted one.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from trc.experiment.run.files import load_trajectories

ROOT = Path(__file__).resolve().parent.parent


def command(world: Path, trials: int, seed: int, out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "trc",
        "train",
        "--world",
        str(world),
        "--trials",
        str(trials),
        "--seed",
        str(seed),
        "--out",
        str(out),
        "--resume",
        "--no-figures",
    ]


def rows(out: Path) -> int:
    csv = out / "trials.csv"
    return max(len(csv.read_text().splitlines()) - 1, 0) if csv.exists() else 0


def run(
    world: Path, trials: int, seed: int, kills: int, low: float, high: float, rng_seed: int, work: Path
) -> int:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    reference, killed = work / "reference", work / "killed"
    t0 = time.monotonic()
    subprocess.run(
        command(world, trials, seed, reference), cwd=ROOT, env=env, check=True, capture_output=True
    )
    print(f"uninterrupted run: {rows(reference)} trials in {time.monotonic() - t0:.1f} s")
    rng = np.random.default_rng(rng_seed)
    done_kills, attempts, mid_trial = 0, 0, 0
    while True:
        attempts += 1
        before = rows(killed)
        proc = subprocess.Popen(
            command(world, trials, seed, killed),
            cwd=ROOT,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        delay = float(rng.uniform(low, high)) if done_kills < kills else 600.0
        try:
            _, err = proc.communicate(timeout=delay)
        except subprocess.TimeoutExpired:
            proc.kill()  # SIGKILL
            proc.wait()
            done_kills += 1
            after = rows(killed)
            mid_trial += after > 0
            print(
                f"attempt {attempts}: killed after {delay:.2f} s with {after} trials written (was {before})"
            )
            continue
        if proc.returncode != 0:
            print(f"attempt {attempts}: exit {proc.returncode}: {err.strip().splitlines()[-1:]}")
            print("FAIL: a resume was refused")
            return 1
        print(f"attempt {attempts}: finished, {rows(killed)} trials")
        break
    same_csv = (killed / "trials.csv").read_bytes() == (reference / "trials.csv").read_bytes()
    npz = (
        sorted(p.name for p in killed.glob("learner-*.npz")),
        sorted(p.name for p in reference.glob("learner-*.npz")),
    )
    same_net = npz[0] == npz[1] and all(
        (killed / a).read_bytes() == (reference / b).read_bytes() for a, b in zip(*npz, strict=True)
    )
    trials = rows(reference)
    a, b = load_trajectories(killed, trials), load_trajectories(reference, trials)
    extra = sorted(p.name for p in (killed / "trajectories").iterdir()) != sorted(
        p.name for p in (reference / "trajectories").iterdir()
    )
    same_paths = not extra and a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    leftovers = [
        p.name
        for p in [*killed.iterdir(), *(killed / "trajectories").iterdir()]
        if p.name.startswith(".") and p.name != ".trc-train.lock"
    ]
    print(
        f"{done_kills} kills ({mid_trial} after the first trial was written), {attempts} attempts; "
        f"trials.csv byte-identical: {same_csv}; network identical: {same_net}; trajectories identical: "
        f"{same_paths}; temporary files left: {len(leftovers)}"
    )
    return 0 if same_csv and same_net and same_paths else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--world", type=Path, default=ROOT / "experiments" / "worlds" / "open.toml")
    parser.add_argument("--trials", type=int, default=80)
    parser.add_argument("--seed", type=int, default=0, help="the training run's seed")
    parser.add_argument("--kills", type=int, default=20, help="SIGKILLs before the run may finish")
    parser.add_argument("--low", type=float, default=1.5, help="shortest time to a kill [s]")
    parser.add_argument("--high", type=float, default=4.0, help="longest time to a kill [s]")
    parser.add_argument("--rng-seed", type=int, default=1, help="seed of the kill times")
    parser.add_argument("--work", type=Path, help="directory for the two runs (default: a temporary one)")
    args = parser.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="trc-kill-"))
    return run(args.world, args.trials, args.seed, args.kills, args.low, args.high, args.rng_seed, work)


if __name__ == "__main__":
    sys.exit(main())
