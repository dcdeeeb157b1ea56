"""Nothing lost, nothing silent: run directories, checkpoints, bad input and damaged files.

Each test reproduces one way a run's data could be lost or a wrong result pass unnoticed, and
checks that the program now refuses with one line (naming the file and the field) or keeps
every valid result.
"""

from __future__ import annotations

import io
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import can
import numpy as np
import pytest

from hal import WORLDS_DIR, Command, Pose, RobotSpec, load_world
from hal.protocol import Codec, Errors, State
from hal.types import Reading
from trc.cli import main
from trc.experiment.run import checkpoint
from trc.experiment.atomic import write_text
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.files import CSV, TRAJECTORIES, read_rows
from trc.experiment.run.training import make_learner, train
from trc.method.estimator import PoseEstimator
from trc.method.trainer import TrainerConfig

ROOT = Path(__file__).resolve().parent.parent
OPEN_PATH = WORLDS_DIR / "open.toml"
OPEN = load_world(OPEN_PATH)
SHORT = TrainConfig(trials=2, seed=3, trainer=TrainerConfig(max_steps=15))


def short_run(out: Path, cfg: TrainConfig = SHORT, resume: bool = False, world=OPEN):  # type: ignore[no-untyped-def]
    return train(world, out, cfg, sim_factory(), resume=resume)


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], *parts: str) -> str:
    """Run ``trc argv``: status 2 and a single line ``error: ...`` holding every part."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for part in parts:
        assert part in err, err
    return err


# -- checkpoints and run directories ---------------------------------------------------------------
def test_a_kill_between_the_checkpoints_renames_leaves_a_valid_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    whole = tmp_path / "whole"
    short_run(whole)
    out = tmp_path / "run"
    short_run(out, TrainConfig(trials=1, seed=3, trainer=SHORT.trainer))
    after_one = json.loads((out / checkpoint.META).read_text())
    real_replace = os.replace

    def dies_before_the_metadata(src, dst):  # type: ignore[no-untyped-def]
        if str(dst).endswith(checkpoint.META):
            raise KeyboardInterrupt  # the process ends between the network's rename and this one
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", dies_before_the_metadata)
    with pytest.raises(KeyboardInterrupt):
        short_run(out, resume=True)
    monkeypatch.setattr(os, "replace", real_replace)
    learner = make_learner(OPEN, SHORT)
    meta = checkpoint.restore(out, learner)  # the previous checkpoint, whole
    assert meta["trials_done"] == 1 and meta["npz_sha256"] == after_one["npz_sha256"]
    short_run(out, resume=True)
    assert (out / CSV).read_bytes() == (whole / CSV).read_bytes()
    assert checkpoint.npz_path(out).read_bytes() == checkpoint.npz_path(whole).read_bytes()
    assert len(list(out.glob("learner-*.npz"))) == 1  # the networks no longer named are gone


def test_resume_without_the_checkpoint_refuses_and_keeps_the_trials(tmp_path: Path) -> None:
    out = tmp_path / "run"
    short_run(out)
    (out / checkpoint.META).unlink()
    first = out / TRAJECTORIES / "trial_0001.npz"
    kept = (out / CSV).read_bytes(), first.read_bytes()
    with pytest.raises(ValueError, match=r"learner.json: missing, though trials.csv and trajectories hold"):
        short_run(out, TrainConfig(trials=3, seed=3, trainer=SHORT.trainer), resume=True)
    assert ((out / CSV).read_bytes(), first.read_bytes()) == kept


def test_a_second_writer_into_a_run_directory_fails_at_once(tmp_path: Path) -> None:
    from trc.experiment.run.lock import run_lock

    out = tmp_path / "run"
    out.mkdir()
    with run_lock(out):  # this process writes there: a trc train started meanwhile must not
        done = subprocess.run(
            [sys.executable, "-m", "trc", "train", "--world", str(OPEN_PATH), "--out", str(out)],
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert done.returncode == 2
    assert (
        done.stderr.splitlines()[-1] == f"error: {out}: another trc train is writing here (pid {os.getpid()})"
    )
    assert not (out / CSV).exists()


def test_can_log_never_overwrites_a_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "run.asc"
    log.write_text("the first run's recording\n")
    argv = ["drive", "--world", str(OPEN_PATH), "--backend", "can", "--mock", "--seconds", "1"]
    assert main([*argv, "--can-log", str(log), "--json"]) == 0
    assert log.read_text() == "the first run's recording\n"
    numbered = tmp_path / "run.1.asc"
    assert f"recording the CAN traffic in {numbered}" in capsys.readouterr().err
    from trc.experiment.replay import replay_file

    assert len(replay_file(numbered)) == 4  # home, two periods and the stop commanded on closing


def test_a_resume_without_trials_goes_on_to_the_run_s_own(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A `--trials 3` run stopped after 2 (as by a kill) resumes to 3, not to the default 50;
    `--trials` given on resuming sets the length anew; a checkpoint that does not record it (an
    older trc) goes on to 50 with a note."""
    import argparse

    from trc.cli.train import recorded_run as run_of, run_trials

    out = tmp_path / "run"
    train(OPEN, out, TrainConfig(trials=3, seed=1), sim_factory(), until=lambda rows: len(rows) >= 2)
    assert len(read_rows(out / CSV)) == 2
    assert json.loads((out / checkpoint.META).read_text())["trials"] == 3
    base = ["train", "--world", str(OPEN_PATH), "--seed", "1", "--no-figures"]
    assert main([*base, "--resume", str(out)]) == 0
    assert len(read_rows(out / CSV)) == 3
    assert main([*base, "--resume", str(out), "--trials", "4"]) == 0
    assert len(read_rows(out / CSV)) == 4 and json.loads((out / checkpoint.META).read_text())["trials"] == 4
    meta = json.loads((out / checkpoint.META).read_text())
    del meta["trials"]
    (out / checkpoint.META).write_text(json.dumps(meta))
    capsys.readouterr()
    assert run_trials(argparse.Namespace(trials=None, resume=str(out)), out, run_of(out)) == 50
    assert "does not record the run's --trials: training on to 50" in capsys.readouterr().err
    assert run_trials(argparse.Namespace(trials=None, resume=False), out, None) == 50


def test_resume_checks_the_worlds_content_and_the_settings(tmp_path: Path) -> None:
    world_file = tmp_path / "open.toml"
    shutil.copy(OPEN_PATH, world_file)
    out = tmp_path / "run"
    short_run(out, TrainConfig(trials=1, seed=3, trainer=SHORT.trainer), world=load_world(world_file))
    world_file.write_text(world_file.read_text().replace("position = [8.5, 5.5]", "position = [8.5, 4.5]"))
    with pytest.raises(ValueError, match=r"learner.json: world: .*open.toml is not the run's world"):
        short_run(out, resume=True, world=load_world(world_file))
    with pytest.raises(ValueError, match=r"learner.json: world: the run is in 'open'"):
        short_run(out, resume=True, world=load_world(WORLDS_DIR / "paper.toml"))
    shutil.copy(OPEN_PATH, world_file)  # the same content again: the run goes on
    described = world_file.read_text().replace('description = "', 'description = "Described anew. ')
    world_file.write_text(described.replace('name = "open"', 'name = "open, renamed"'))
    assert load_world(world_file).digest() == load_world(OPEN_PATH).digest()  # the same task
    other_trainer = TrainConfig(trials=2, seed=3, trainer=TrainerConfig(max_steps=16))
    with pytest.raises(
        ValueError, match=r"trainer: the run has \{max_steps: 15\}, resumed with \{max_steps: 16\}"
    ):
        short_run(out, other_trainer, resume=True, world=load_world(world_file))
    from trc.method.bias import BiasConfig

    other_bias = TrainConfig(trials=2, seed=3, trainer=SHORT.trainer, bias=BiasConfig(d_a=0.8, d_g=0.2))
    with pytest.raises(ValueError, match=r"bias: the run has \{d_a: 0.9, d_g: 0.1\}"):
        short_run(out, other_bias, resume=True, world=load_world(world_file))
    assert len(short_run(out, resume=True, world=load_world(world_file)).rows) == 2


def test_evaluate_uses_the_runs_trainer_and_works_from_another_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a").mkdir()
    shutil.copy(OPEN_PATH, tmp_path / "a" / "w.toml")
    monkeypatch.chdir(tmp_path / "a")
    short_run(
        Path("run"),
        TrainConfig(trials=1, seed=3, trainer=TrainerConfig(max_steps=12)),
        world=load_world("w.toml"),
    )
    monkeypatch.chdir(tmp_path)  # the run's world was given relative to a/
    assert main(["evaluate", "a/run", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["start"] for r in records] == ["home", "start0", "start1"]
    assert all(r["steps"] <= 12 for r in records)  # the run's step limit, not the default 300
    assert max(r["steps"] for r in records) == 12
    (tmp_path / "a" / "w.toml").write_text(OPEN_PATH.read_text().replace("radius = 0.4", "radius = 0.5"))
    one_line_error(capsys, ["evaluate", "a/run"], "learner.json: world:", "has changed since the run")


def test_a_shorter_trials_csv_or_a_negative_count_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    short_run(out)
    csv = out / CSV
    lines = csv.read_text().splitlines(keepends=True)
    csv.write_text("".join(lines[:-1]))  # trial 2 lost
    more = TrainConfig(trials=3, seed=3, trainer=SHORT.trainer)
    with pytest.raises(ValueError, match=r"trials.csv: holds 1 trials, the checkpoint 2: trials are missing"):
        short_run(out, more, resume=True)
    assert csv.read_text() == "".join(lines[:-1])
    csv.write_text("".join(lines))
    meta_path = out / checkpoint.META
    meta = json.loads(meta_path.read_text())
    meta_path.write_text(json.dumps({**meta, "trials_recorded": -1}))
    with pytest.raises(ValueError, match=r"learner.json: trials_recorded: expected an integer >= 0, got -1"):
        short_run(out, more, resume=True)
    meta_path.write_text(json.dumps({**meta, "trials_done": -2}))
    with pytest.raises(ValueError, match=r"learner.json: trials_done: expected an integer >= 0, got -2"):
        short_run(out, more, resume=True)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"seed": None}, "seed: missing"),
        ({"no_bias": None}, "no_bias: missing"),
        ({"world": None}, "world: missing"),
        ({"trials_recorded": None}, "trials_recorded: missing"),
        ({"seed": "0"}, "seed: expected an integer >= 0, got '0'"),
        ({"no_bias": 1}, "no_bias: expected true or false, got 1"),
        ({"world": 3}, "world: expected a string, got 3"),
        ({"trainer": {"max_steps": 0}}, "trainer: TrainerConfig.max_steps: expected >= 1, got 0"),
        ({"trials_done": 5}, "trials_done: expected at most trials_recorded (1), got 5"),
    ],
    ids=lambda v: str(v)[:30],
)
def test_damaged_metadata_is_one_line_for_resume_and_evaluate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict, message: str
) -> None:
    out = tmp_path / "run"
    short_run(out, TrainConfig(trials=1, seed=3, trainer=SHORT.trainer))
    meta_path = out / checkpoint.META
    meta = json.loads(meta_path.read_text())
    meta.update({k: v for k, v in change.items() if v is not None})
    for k in [k for k, v in change.items() if v is None]:
        del meta[k]
    meta_path.write_text(json.dumps(meta))
    one_line_error(capsys, ["evaluate", str(out)], f"{meta_path}: {message}")
    argv = ["train", "--world", str(OPEN_PATH), "--seed", "3", "--trials", "2", "--out", str(out)]
    one_line_error(capsys, [*argv, "--resume", "--no-figures"], f"{meta_path}: {message}")


def test_a_damaged_trajectories_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert (
        main(
            ["train", "--world", str(OPEN_PATH), "--trials", "1", "--out", str(out), "--no-figures", "--json"]
        )
        == 0
    )
    capsys.readouterr()
    first = out / TRAJECTORIES / "trial_0001.npz"
    first.write_bytes(first.read_bytes()[:100])
    argv = [
        "train",
        "--world",
        str(OPEN_PATH),
        "--trials",
        "2",
        "--out",
        str(out),
        "--resume",
        "--no-figures",
    ]
    one_line_error(capsys, argv, "trial_0001.npz: damaged")


def test_out_naming_a_file_fails_before_any_trial(tmp_path: Path) -> None:
    target = tmp_path / "results.txt"
    target.write_text("keep me\n")

    def no_robot(world):  # type: ignore[no-untyped-def]
        raise AssertionError("a trial was started")

    with pytest.raises(ValueError, match=r"results.txt: expected a run directory, got a file"):
        train(OPEN, target, SHORT, no_robot)
    assert target.read_text() == "keep me\n"


def test_resume_in_a_directory_without_a_run_says_so_and_starts_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mistyped"
    argv = ["train", "--world", str(OPEN_PATH), "--trials", "1", "--seed", "3", "--no-figures", "--json"]
    assert main([*argv, "--resume", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == f"note: {out} holds no run yet: starting one\n"
    assert json.loads(captured.out)["trials"] == 1 and len(read_rows(out / CSV)) == 1
    assert main([*argv, "--resume", str(out)]) == 0  # a run now: resumed, without a note
    assert capsys.readouterr().err == ""


def test_resume_dir_with_another_out_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["train", "--world", str(OPEN_PATH), "--resume", str(tmp_path / "a"), "--out", str(tmp_path / "b")]
    one_line_error(capsys, argv, "--resume", "two run directories")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_result_files_get_the_umasks_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        assert write_text(tmp_path / "a.txt", "x").stat().st_mode & 0o777 == 0o644
        os.umask(0o002)
        assert write_text(tmp_path / "b.txt", "x").stat().st_mode & 0o777 == 0o664
    finally:
        os.umask(old)


def test_atomic_writes_neither_read_nor_change_the_umask(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Setting the umask to read it would race with other threads (an in-process mock
    controller's); the kernel applies it as the temporary file is created."""
    old = os.umask(0o027)
    try:

        def no_umask(mask: int) -> int:
            raise AssertionError("an atomic write changed the umask")

        monkeypatch.setattr(os, "umask", no_umask)
        assert write_text(tmp_path / "a.txt", "x").stat().st_mode & 0o777 == 0o640
        monkeypatch.undo()
    finally:
        os.umask(old)


def test_atomic_writes_sync_the_file_then_the_rename(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The data reaches the disk before the rename and the directory entry after it, so a power
    cut leaves the old file or the new one under the name."""
    import stat

    events: list[str] = []
    fsync, replace = os.fsync, os.replace

    def recorded_fsync(fd: int) -> None:
        events.append("fsync directory" if stat.S_ISDIR(os.fstat(fd).st_mode) else "fsync file")
        fsync(fd)

    def recorded_replace(src: str, dst: str) -> None:
        events.append("replace")
        replace(src, dst)

    monkeypatch.setattr(os, "fsync", recorded_fsync)
    monkeypatch.setattr(os, "replace", recorded_replace)
    write_text(tmp_path / "a.txt", "x")
    assert events == ["fsync file", "replace", "fsync directory"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    events.clear()
    write_text(tmp_path / "b.txt", "y", durable=False)  # what need not outlast a power cut: a rename
    assert events == ["replace"] and (tmp_path / "b.txt").read_text() == "y"


def test_a_trc_train_run_reaches_the_disk_and_a_sweep_s_job_only_its_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``train`` flushes every file of a run to disk; a sweep's job (``run_seed``), whose durable
    result is the sweep's record, writes its run by renames alone: the same files."""
    from trc.experiment.run.seed import run_seed

    calls: list[int] = []
    fsync = os.fsync

    def counted(fd: int) -> None:
        calls.append(fd)
        fsync(fd)

    monkeypatch.setattr(os, "fsync", counted)
    cfg = TrainConfig(trials=2, seed=3, trainer=SHORT.trainer)
    short_run(tmp_path / "train", cfg)
    assert len(calls) >= 2 * 5  # each trial's row, paths and checkpoint, with their directories
    calls.clear()
    run_seed(OPEN, tmp_path / "sweep", cfg)
    assert calls == []
    names = sorted(p.relative_to(tmp_path / "train") for p in (tmp_path / "train").rglob("*"))
    assert names == sorted(p.relative_to(tmp_path / "sweep") for p in (tmp_path / "sweep").rglob("*"))
    assert (tmp_path / "train" / "trials.csv").read_bytes() == (tmp_path / "sweep" / "trials.csv").read_bytes()


def test_debug_after_the_subcommand_shows_the_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = ")
    with pytest.raises(ValueError, match="not valid TOML"):
        main(["sense", "--world", str(bad), "--debug"])
    with pytest.raises(ValueError, match="not valid TOML"):
        main(["--debug", "sense", "--world", str(bad)])


# -- the learner's settings -------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"backup": "no"}', "LearnerConfig.backup: expected true or false, got 'no'"),
        ('{"gamma": true}', "LearnerConfig.gamma: expected a finite number, got True"),
        ('{"max_turn_rate_rps": 0}', "LearnerConfig.max_turn_rate_rps: expected > 0, got 0"),
        ('{"max_turn_rate_rps": -0.3}', "LearnerConfig.max_turn_rate_rps: expected > 0, got -0.3"),
        ('{"sigma_width": Infinity}', "LearnerConfig.sigma_width: expected a finite number, got inf"),
        ('{"field_length_m": 1e400}', "LearnerConfig.field_length_m: expected a finite number, got inf"),
        ('{"f_slope": -3}', "LearnerConfig.f_slope: expected >= 0 (f falls as the utility rises), got -3"),
        ('{"f_slope": NaN}', "LearnerConfig.f_slope: expected a finite number, got nan"),
        ('{"t0": Infinity}', "LearnerConfig.t0: expected a finite number, got inf"),
        ('{"rho": "0.5"}', "LearnerConfig.rho: expected a finite number, got '0.5'"),
        ('{"preset": ["paper"]}', "preset: expected one of paper, detour, got ['paper']"),
    ],
)
def test_bad_learner_settings_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    err = one_line_error(capsys, ["train", "--learner", text, "--out", str(tmp_path / "run")], message)
    assert err == f"error: --learner: {message}\n"
    assert not (tmp_path / "run").exists()  # refused before anything was written


@pytest.mark.parametrize("seed", [-1, True, 1.5, "3"])
def test_a_bad_noise_seed_is_refused_by_the_config_and_the_mock(seed: object) -> None:
    from hal.mock import MockController

    with pytest.raises(ValueError, match=r"^TrainConfig\.noise_seed: expected an integer >= 0, got "):
        TrainConfig(noise_seed=seed)  # type: ignore[arg-type]
    bus = can.Bus(interface="virtual", channel=f"bad-noise-seed-{os.getpid()}")
    try:
        with pytest.raises(ValueError, match=r"^MockController\.noise_seed: expected an integer >= 0, got "):
            MockController(OPEN, bus, noise_seed=seed)  # type: ignore[arg-type]
    finally:
        bus.shutdown()


@pytest.mark.parametrize("command", ["train", "mock-controller", "evaluate"])
def test_a_negative_noise_seed_is_one_line_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    argv = {
        "train": ["train", "--out", str(tmp_path / "run")],
        "mock-controller": ["mock-controller", "--interface", "virtual", "--seconds", "1"],
        "evaluate": ["evaluate", str(tmp_path / "trained")],
    }[command]
    if command == "evaluate":
        short_run(tmp_path / "trained", TrainConfig(trials=1, seed=3, trainer=SHORT.trainer))
    err = one_line_error(capsys, [*argv, "--noise", "realistic", "--noise-seed", "-1"])
    assert err == "error: --noise-seed: expected an integer >= 0, got -1\n"
    assert not (tmp_path / "run").exists()  # no run directory that could never be resumed


# -- world files and poses ----------------------------------------------------------------------------
def test_a_heading_of_360_deg_is_the_heading_of_0_deg(tmp_path: Path) -> None:
    text = OPEN_PATH.read_text()
    turned = tmp_path / "turned.toml"
    turned.write_text(text.replace("pose = [1.0, 2.0, 0.0]", "pose = [1.0, 2.0, 360.0]"))
    assert load_world(turned).home == OPEN.home and load_world(turned).digest() == OPEN.digest()
    huge = tmp_path / "huge.toml"
    huge.write_text(text.replace("pose = [1.0, 2.0, 0.0]", "pose = [1.0, 2.0, 1e300]"))
    heading = load_world(huge).home.theta
    assert -math.pi <= heading < math.pi and heading == math.radians((1e300 + 180.0) % 360.0 - 180.0)


def test_a_world_file_that_is_not_utf8_names_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(OPEN_PATH.read_bytes().replace(b'"open"', b'"\xf6pen"'))
    one_line_error(capsys, ["sense", "--world", str(bad)], "latin1.toml: expected UTF-8 text, got byte 0xf6")


def test_a_world_file_that_goes_on_is_refused_not_read_to_the_end(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``/dev/zero`` was read until memory ran out; a file of more than the limit is refused,
    naming it; a world through a pipe (``<(...)``) is read as a file is."""
    from hal.world import MAX_WORLD_BYTES

    if Path("/dev/zero").exists():
        one_line_error(capsys, ["sense", "--world", "/dev/zero"], "/dev/zero: expected a world file of at most")
    long = tmp_path / "long.toml"
    long.write_text(OPEN_PATH.read_text() + "#" * MAX_WORLD_BYTES)
    one_line_error(capsys, ["sense", "--world", str(long)], f"{long}: expected a world file of at most 4,000,000 bytes")
    read, write = os.pipe()
    os.write(write, OPEN_PATH.read_bytes())
    os.close(write)
    try:
        assert load_world(f"/dev/fd/{read}").digest() == OPEN.digest()
    finally:
        os.close(read)


def world_text(arena: tuple[float, float], boxes: int = 0) -> str:
    """A world of ``arena`` [m], home at (1, 1), the goal 4 m ahead, and ``boxes`` small boxes in
    rows 3 m apart."""
    lines = ['name = "made"', f"[arena]\nsize = [{arena[0]}, {arena[1]}]", "[home]\npose = [1.0, 1.0, 0.0]"]
    lines.append("[goal]\nposition = [5.0, 1.0]\nradius = 0.4")
    for k in range(boxes):
        x, y = 4.0 + 3.0 * (k % 10), 4.0 + 3.0 * (k // 10)
        lines.append(f'[[obstacles]]\nshape = "box"\ncenter = [{x}, {y}]\nsize = [0.6, 0.6]\nyaw = 20.0')
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("argv", "what"),
    [
        (["train", "--bias", "map"], "arena 100000 x 100000 m: the map bias's grid would have 1e+12 cells of 0.1 m"),
        (["train", "--bias", "fuzzy"], "arena 100000 x 100000 m: the learner's failure counts over 1e+10 cells of 1 m"),
        (["bias", "--bias", "map"], "arena 100000 x 100000 m: the map bias's grid would have 1e+12 cells"),
    ],
    ids=["map", "learner", "bias-alone"],
)
def test_an_arena_too_big_for_the_memory_is_one_line_before_anything_is_made(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], what: str
) -> None:
    """A 100 km arena: the map's cells, the learner's counts, known before a byte of them is
    made, and refused at once (they asked for 931 GiB and 74.5 GiB)."""
    world = tmp_path / "huge.toml"
    world.write_text(world_text((100_000.0, 100_000.0)))
    out = [] if argv[0] == "bias" else ["--trials", "1", "--no-figures", "--out", str(tmp_path / "run")]
    err = one_line_error(capsys, [*argv, "--world", str(world), *out], f"{world}: {what}", "of memory here")
    assert "TB, more than the" in err
    assert not (tmp_path / "run" / "trials.csv").exists()


def test_a_visibility_graph_too_big_for_the_memory_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The shortest path's graph grows with the square of the obstacles' corners (1,000 boxes
    asked for some 30 GB): its size, known before it is made, refused where it cannot fit (here a
    machine of 10 MB)."""
    from trc.method import memory

    world = tmp_path / "boxes.toml"
    world.write_text(world_text((40.0, 40.0), boxes=30))
    monkeypatch.setattr(memory, "memory_limit", lambda: 10_000_000)
    one_line_error(
        capsys,
        ["worlds", "describe", str(world)],
        f"{world}: the shortest path's visibility graph would test",
        "pairs of the 1080 corners of the grown obstacles",
        "more than the 10 MB of memory here",
    )


def test_the_memory_a_process_may_have_is_the_least_of_its_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    import resource

    from trc.method import memory

    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert memory.memory_limit() is not None and memory.memory_limit() <= physical  # type: ignore[operator]
    monkeypatch.setattr(resource, "getrlimit", lambda which: (123_000_000, resource.RLIM_INFINITY))
    assert memory.memory_limit() == 123_000_000  # ulimit -v
    memory.check_fits(100e6, "fits")
    with pytest.raises(memory.TooBig, match="^too much: about 124 MB, more than the 123 MB of memory here$"):
        memory.check_fits(124e6, "too much")
    with pytest.raises(memory.TooBig):
        memory.check_fits(math.nan, "unknown")


@pytest.mark.parametrize(
    "pose",
    [["20", "4", "0"], ["-1", "4", "0"], ["nan", "4", "0"], ["1", "inf", "0"], ["1", "4", "nan"]],
)
@pytest.mark.parametrize("command", ["sense", "drive"])
def test_a_pose_outside_the_arena_or_nan_is_one_line(
    capsys: pytest.CaptureFixture[str], command: str, pose: list[str]
) -> None:
    one_line_error(capsys, [command, "--world", str(OPEN_PATH), "--pose", *pose], "--pose: expected")


# -- CAN logs -----------------------------------------------------------------------------------------------
SPEC = RobotSpec.from_urdf()
CODEC = Codec(SPEC)


def write_asc(log: Path, messages: list[can.Message]) -> None:
    """``messages`` as python-can's ASC log at ``log``, 10 ms apart."""
    writer = can.ASCWriter(str(log))
    for k, msg in enumerate(messages):
        msg.timestamp = 1000.0 + 0.01 * k
        writer.on_message_received(msg)
    writer.stop()


def recorded_run(periods: int) -> tuple[list[can.Message], list[Reading]]:
    """The frames a controller sends for a relocation and ``periods`` periods of driving
    (sequence numbers wrapping at 256), with every tenth period answered twice."""
    readings = []
    for k in range(periods + 1):
        readings.append(
            Reading(
                0.5 * k,
                np.full(SPEC.n_sonars, 2.0),
                np.zeros(len(SPEC.bumpers), dtype=bool),
                np.array([600 * k, 640 * k], dtype=np.int64),
                round(0.02 / 1e-4) * 1e-4,
            )
        )
    messages = [CODEC.reset(1, Pose(1.0, 2.0, 0.0))]
    for k, reading in enumerate(readings):
        seq = (1 + k) % 256
        frames = CODEC.period(seq, reading, State.DRIVING, Errors.NONE, 0)
        messages += frames + (frames if k % 10 == 5 else [])
        if k < periods:
            messages.append(CODEC.drive((seq + 1) % 256, Command(0.3, 0.0)))
    return messages, readings


def test_replay_keeps_every_period_of_a_log_past_the_sequence_wrap() -> None:
    from trc.experiment.replay import replay

    messages, readings = recorded_run(600)
    path = replay(messages, SPEC)
    assert len(path) == 601 and {p["trial"] for p in path} == {1}
    est = PoseEstimator(SPEC)
    est.reset(Pose(1.0, 2.0, 0.0), readings[0])
    for reading in readings[1:]:
        est.update(reading)
    assert path[-1]["x"] == pytest.approx(est.pose.x, abs=1e-9)
    assert path[-1]["y"] == pytest.approx(est.pose.y, abs=1e-9)


def test_replay_skips_a_damaged_line_of_an_asc_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    messages, _ = recorded_run(20)
    log = tmp_path / "run.asc"
    write_asc(log, messages)
    lines = log.read_text().splitlines(keepends=True)
    frame = next(i for i, line in enumerate(lines) if " Rx " in line and i > len(lines) // 2)
    fields = lines[frame].split()
    data_at = fields.index("d") + 2
    fields[data_at] = "zz"  # one damaged byte: the line cannot be read, the period is incomplete
    lines[frame] = "   " + " ".join(fields) + "\n"
    log.write_text("".join(lines))
    assert main(["replay", str(log), "--json"]) == 0
    captured = capsys.readouterr()
    assert len(json.loads(captured.out)) == 20  # 21 periods less the damaged one
    assert captured.err == f"note: {log}: 1 damaged lines skipped\n"


def two_trials(damage: str) -> tuple[list[can.Message], list[str]]:
    """A log of two trials of 5 periods each, the second's relocation damaged as ``damage`` says:
    ``"none"``, ``"period"`` (a frame of its first period lost) or ``"request"`` (its request
    lost, its RESET_ACK there); and the notes the replay gives."""
    from trc.experiment.replay import replay

    messages: list[can.Message] = []
    seq = 0
    for trial, start in enumerate((Pose(1.0, 2.0, 0.0), Pose(3.0, 5.0, 1.0))):
        seq += 1
        request = CODEC.reset(seq, start)
        at_rest = CODEC.period(
            seq,
            Reading(
                0.0,
                np.full(SPEC.n_sonars, 2.0),
                np.zeros(len(SPEC.bumpers), dtype=bool),
                np.array([0, 0]),
                0.0,
            ),
            State.IDLE,
            Errors.NONE,
            0,
        )
        if trial == 1 and damage == "period":
            at_rest = at_rest[1:]
        messages += (
            ([] if trial == 1 and damage == "request" else [request]) + [CODEC.reset_ack(seq)] + at_rest
        )
        for k in range(1, 6):
            seq += 1
            ticks = np.array([600 * k, 640 * k])
            reading = Reading(
                0.5 * k, np.full(SPEC.n_sonars, 2.0), np.zeros(len(SPEC.bumpers), dtype=bool), ticks, 0.02
            )
            messages += [
                CODEC.drive(seq, Command(0.3, 0.0)),
                *CODEC.period(seq, reading, State.DRIVING, Errors.NONE, 0),
            ]
    notes: list[str] = []
    path = replay(messages, SPEC, notes)
    return path, notes  # type: ignore[return-value]


def test_a_damaged_relocation_is_not_joined_onto_the_trial_before() -> None:
    """The second trial starts where its relocation put the robot, not where the first ended:
    with its first period damaged it starts a period late at the relocation's pose; with its
    request lost its start is unknown, and its periods are left out; a note says which."""
    whole, notes = two_trials("none")
    assert notes == [] and [p["trial"] for p in whole] == [1] * 6 + [2] * 6
    late, notes = two_trials("period")
    assert [p["trial"] for p in late] == [1] * 6 + [2] * 5
    second = [p for p in late if p["trial"] == 2]
    assert second[0]["x"] == pytest.approx(3.0) and second[0]["y"] == pytest.approx(
        5.0
    )  # the relocation's pose
    assert notes == [
        "trial 2: the first period of its relocation (request 7) is damaged: it starts a period late, "
        "at the relocation's pose"
    ]
    unknown, notes = two_trials("request")
    assert [p["trial"] for p in unknown] == [1] * 6  # trial 2 is not joined onto trial 1
    assert notes == [
        "trial 2: its relocation request is damaged, so its start is unknown: its 6 periods are left out"
    ]
    assert max(p["x"] for p in unknown) < 3.0  # nothing of the second trial's driving added to the first


def test_a_log_of_two_hosts_at_once_is_refused_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Where the controller reports two hosts' requests interleaving, their periods cannot be told
    apart: the replay refuses the log rather than merge them."""
    messages, readings = recorded_run(6)
    messages += CODEC.period(8, readings[-1], State.DRIVING, Errors.SECOND_HOST, 0)
    log = tmp_path / "two.asc"
    write_asc(log, messages)
    one_line_error(
        capsys, ["replay", str(log)], f"{log}: the controller reports the requests of two hosts", "request 8"
    )


def test_random_bytes_named_as_a_log_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(1)
    log = tmp_path / "run.asc"
    log.write_bytes(rng.bytes(4000))
    one_line_error(capsys, ["replay", str(log)], f"{log}: no CAN frame could be read", "not a CAN log")
    other = tmp_path / "other.asc"  # a real log of another bus: frames, none of the protocol
    writer = can.ASCWriter(str(other))
    for k in range(5):
        writer.on_message_received(
            can.Message(timestamp=k, arbitration_id=0x7E0, data=b"\x02\x01\x00", is_extended_id=False)
        )
    writer.stop()
    one_line_error(capsys, ["replay", str(other)], "none of its 5 frames is of the TRC controller's protocol")


@pytest.mark.parametrize("content", [b"", b"\x00garbage" * 40], ids=["empty", "garbage"])
def test_an_unreadable_blf_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes
) -> None:
    log = tmp_path / "run.blf"
    log.write_bytes(content)
    one_line_error(capsys, ["replay", str(log)], f"{log}: not a readable CAN log")


# -- reproduce --------------------------------------------------------------------------------------------
def test_reproduce_writes_strict_json(tmp_path: Path) -> None:
    from trc.experiment.sweep.reproduce import reproduce

    reproduce(
        OPEN, tmp_path, seeds=1, cfg=TrainConfig(trials=1, trainer=TrainerConfig(max_steps=10)), workers=1
    )

    def no_constants(name: str) -> None:
        raise AssertionError(f"reproduce.json holds {name}, which is not JSON")

    summary = json.loads((tmp_path / "reproduce.json").read_text(), parse_constant=no_constants)
    # one trial of 10 steps: its late window is that trial, no goal, no spread of R (not NaN)
    assert summary["late_window"] == [1, 1] and summary["success_late"] == 0.0
    assert summary["r_spread_late"] is None and summary["per_seed"][0]["r_spread_late"] is None
    with pytest.raises(ValueError, match=r"expected a directory for the runs and the table, got a file"):
        reproduce(OPEN, tmp_path / "reproduce.json", seeds=1, cfg=TrainConfig(trials=1), workers=1)


# -- progress ---------------------------------------------------------------------------------------------
class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_a_bar_on_a_terminal_and_plain_lines_in_a_file(tmp_path: Path) -> None:
    from trc.experiment.progress import Progress

    log = io.StringIO()
    train(OPEN, tmp_path / "run", SHORT, sim_factory(), progress=log)
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 2
    assert lines[0].startswith("open: trial 1/2  ") and "R = " in lines[0] and "neurons" in lines[0]
    screen = Terminal()
    with Progress(4, "run", desc="bench", initial=1, stream=screen) as bar:
        bar.update("first")
        bar.update("second")
    shown = screen.getvalue()
    assert "\r" in shown and "bench" in shown and "3/4" in shown and "second" in shown


def test_rows_parse_back(tmp_path: Path) -> None:
    out = tmp_path / "run"
    short_run(out)
    rows = read_rows(out / CSV)
    assert [r.csv() for r in rows] == (out / CSV).read_text().splitlines()[1:]
    assert all(isinstance(r.contacts, int) for r in rows)  # the simulator knows its contacts


# -- contacts the bumpers do not see ---------------------------------------------------------------------
class TurnRight:
    """Turns right at the limit: along a wall on its left the robot's tail swings into it."""

    def begin(self, obs) -> None:  # type: ignore[no-untyped-def]
        pass

    def act(self, obs) -> float:  # type: ignore[no-untyped-def]
        return -math.pi / 9

    def feedback(self, r, obs, outcome) -> None:  # type: ignore[no-untyped-def]
        pass

    def end(self, trial) -> None:  # type: ignore[no-untyped-def]
        pass


def test_a_side_contact_without_a_bumper_is_recorded_in_the_trial() -> None:
    from hal.sim import SimRobot
    from trc.method.agent import Agent

    with SimRobot(OPEN) as robot:
        agent = Agent(robot, OPEN)
        # the left side 25 mm from the upper wall: turning right, the left rear corner touches it
        scrape = agent.run_trial(TurnRight(), Pose(3.0, OPEN.arena[1] - 0.325, 0.0))
        clear = agent.run_trial(TurnRight(), Pose(3.0, OPEN.arena[1] - 0.5, 0.0))
    assert scrape.outcome.value != "collision" and scrape.contacts is not None and scrape.contacts > 0
    assert clear.contacts == 0 and clear.outcome == scrape.outcome


def test_contacts_are_empty_in_trials_csv_where_the_backend_has_no_truth(tmp_path: Path) -> None:
    from tests.canfixtures import can_robot

    train(
        OPEN, tmp_path / "can", TrainConfig(trials=1, seed=3, trainer=SHORT.trainer), lambda w: can_robot(w)
    )
    line = (tmp_path / "can" / CSV).read_text().splitlines()[1]
    assert line.endswith(",") and read_rows(tmp_path / "can" / CSV)[0].contacts is None


# -- the findings of the sweeps' probes: each a one-line refusal, nothing run on a wrong question --------
def test_a_start_inside_an_obstacle_is_refused_by_drive(capsys: pytest.CaptureFixture[str]) -> None:
    paper = str(WORLDS_DIR / "paper.toml")
    one_line_error(
        capsys,
        ["drive", "--world", paper, "--pose", "5", "4.4", "0"],
        "--pose: expected the robot",
        "obstacles[0]",
    )


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('{"depth_scale_m": 1e-300}', "depth_scale_m: expected 0.01 to 1000 m"),
        ('{"field_length_m": 1e-300}', "field_length_m: expected 0.1 to 100 m"),
        (
            '{"hold_max_periods": 100000000000000000000000}',
            "hold_max_periods: expected an integer from 1 to 10000",
        ),
        ('{"count_cell_m": 1e-9}', "count_cell_m: expected 0.05 to 100 m"),
    ],
)
def test_a_learner_value_no_learner_can_use_is_one_line_naming_its_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    argv = [
        "train",
        "--world",
        str(OPEN_PATH),
        "--trials",
        "1",
        "--out",
        str(tmp_path / "r"),
        "--learner",
        text,
    ]
    one_line_error(capsys, argv, field)
    assert not (tmp_path / "r" / "trials.csv").exists()


def test_a_benchmark_of_other_trials_into_an_out_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A benchmark of 2 trials into an OUT whose runs have 3: its records refuse it; where only the
    run directories are left, they do; the table is never titled with one count and made of another."""
    base = [
        "benchmark",
        "--worlds",
        str(OPEN_PATH),
        "--seeds",
        "1",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "b"),
    ]
    assert main([*base, "--trials", "3", "--json"]) == 0
    capsys.readouterr()
    one_line_error(capsys, [*base, "--trials", "2"], "trials: the record has 3, this benchmark 2")
    for record in (tmp_path / "b" / "records").rglob("*.json"):
        record.unlink()
    one_line_error(capsys, [*base, "--trials", "2"], "holds a run of 3 trials, this one is of 2")


@pytest.mark.parametrize("content", ["[]", "null", '{"format": 1}', '"a record"'])
def test_a_compare_record_that_is_no_record_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str
) -> None:
    record = tmp_path / "c" / "records" / "bias" / "open" / "seed_0.json"
    record.parent.mkdir(parents=True)
    record.write_text(content)
    argv = [
        "compare",
        "--world",
        str(OPEN_PATH),
        "--methods",
        "bias",
        "--seeds",
        "1",
        "--trials",
        "1",
        "--out",
        str(tmp_path / "c"),
    ]
    err = one_line_error(capsys, argv, str(record))
    assert "remove" in err or "format" in err


@pytest.mark.parametrize("command", ["benchmark", "compare", "reproduce"])
def test_an_out_that_is_a_symbolic_link_loop_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    worlds = {"benchmark": "--worlds", "compare": "--world", "reproduce": "--world"}[command]
    one_line_error(capsys, [command, worlds, str(OPEN_PATH), "--out", str(loop)], "--out: cannot be followed")


def test_generate_does_not_replace_a_users_index(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "index.md").write_text("# my notes\n")
    one_line_error(
        capsys,
        ["worlds", "generate", "--count", "2", "--out", str(notes)],
        "index.md: exists and is not the index",
    )
    assert (notes / "index.md").read_text() == "# my notes\n" and not list(notes.glob("suite_*.toml"))
    assert main(["worlds", "generate", "--count", "2", "--out", str(notes), "--force"]) == 0
    assert (notes / "index.md").read_text().startswith("# Generated worlds")
    assert main(["worlds", "generate", "--count", "2", "--out", str(notes)]) == 0  # its own index: replaced


def test_the_library_evaluates_a_run_as_trc_evaluate_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``evaluate`` takes the run's settings (noise seed, trainer, bias): a library user gets the
    evaluation ``trc evaluate`` gives, here of a noisy run with its own noise seed."""
    from trc.experiment.run.evaluation import evaluate, record
    from trc.experiment.run.info import RunInfo

    out = tmp_path / "run"
    argv = [
        "train",
        "--world",
        str(OPEN_PATH),
        "--trials",
        "2",
        "--seed",
        "4",
        "--noise",
        "realistic",
        "--noise-seed",
        "9",
    ]
    assert main([*argv, "--out", str(out), "--no-figures", "--json"]) == 0
    capsys.readouterr()
    assert main(["evaluate", str(out), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    info = RunInfo.from_meta(checkpoint.read_meta(out), out)
    cfg = info.train_config()
    learner = make_learner(OPEN, cfg)
    checkpoint.restore(out, learner)
    runs = evaluate(OPEN, learner, sim_factory(cfg.sim, cfg.noise, cfg.sensor_seed), cfg)
    assert [record(ev.start, ev.pose, ev.greedy, OPEN)["total_reinforcement"] for ev in runs] == [
        r["total_reinforcement"] for r in cli
    ]
