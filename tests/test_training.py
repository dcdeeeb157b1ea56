"""Training runs: determinism, resume equals uninterrupted, checkpoints refused when damaged."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from hal import WORLDS_DIR, NoiseLevel, load_world
from trc.experiment.run import checkpoint
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.files import CSV, CSV_HEADER, TRAJECTORIES, load_trajectories, read_rows
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.training import make_learner, train
from trc.method.learner.config import LearnerConfig
from trc.method.trainer import TrainerConfig

WORLD = load_world(WORLDS_DIR / "paper.toml")
SHORT = TrainConfig(trials=4, seed=5, trainer=TrainerConfig(max_steps=40))


def run(out: Path, cfg: TrainConfig = SHORT, resume: bool = False):
    return train(WORLD, out, cfg, sim_factory(), resume=resume)


def test_writes_the_csv_and_the_checkpoint(tmp_path: Path) -> None:
    result = run(tmp_path / "a")
    lines = (tmp_path / "a" / CSV).read_text().splitlines()
    assert lines[0] == CSV_HEADER and len(lines) == 5
    rows = read_rows(tmp_path / "a" / CSV)
    assert [r.trial for r in rows] == [1, 2, 3, 4]
    # 40 steps at 0.3 m/s are 6 m, less than the 7.6 m from home to the goal's edge: no goal; a
    # trial cut off at the step limit is one of 40 steps, and only that one
    assert all(r.outcome != "goal" and (r.outcome == "step_limit") == (r.steps == 40) for r in rows)
    assert rows[0].bias_calls == rows[0].neurons > 0  # every first-trial neuron asked the bias
    meta = json.loads((tmp_path / "a" / checkpoint.META).read_text())
    assert meta["format_version"] == checkpoint.FORMAT_VERSION and meta["seed"] == 5
    assert meta["trials_recorded"] == 4 and meta["neurons"] == result.learner.net.size
    paths = load_trajectories(tmp_path / "a", 4)
    assert paths["true_0004"].shape[1] == 3 and paths["estimated_0001"].shape == paths["true_0001"].shape
    assert sorted(p.name for p in (tmp_path / "a" / TRAJECTORIES).iterdir()) == [
        f"trial_{n:04d}.npz" for n in range(1, 5)
    ]


def test_same_seed_gives_a_byte_identical_csv(tmp_path: Path) -> None:
    run(tmp_path / "a")
    run(tmp_path / "b")
    assert (tmp_path / "a" / CSV).read_bytes() == (tmp_path / "b" / CSV).read_bytes()
    run(tmp_path / "c", TrainConfig(trials=4, seed=6, trainer=SHORT.trainer))
    a, c = read_rows(tmp_path / "a" / CSV), read_rows(tmp_path / "c" / CSV)
    assert [r.total_reinforcement for r in a] != [r.total_reinforcement for r in c]


def test_resume_equals_uninterrupted(tmp_path: Path) -> None:
    run(tmp_path / "whole")
    run(tmp_path / "split", TrainConfig(trials=2, seed=5, trainer=SHORT.trainer))
    run(tmp_path / "split", resume=True)
    assert (tmp_path / "whole" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    whole, split = checkpoint.npz_path(tmp_path / "whole"), checkpoint.npz_path(tmp_path / "split")
    assert whole.name == split.name and whole.read_bytes() == split.read_bytes()


def test_resume_equals_uninterrupted_with_success_annealing(tmp_path: Path) -> None:
    world = load_world(WORLDS_DIR / "open.toml")  # the goal is reached, so neurons are cooled
    learner = LearnerConfig(anneal="success", exploration="correlated")
    cfg = TrainConfig(trials=3, seed=2, learner=learner)
    whole = train(world, tmp_path / "whole", cfg, sim_factory())
    assert whole.learner.net.goal_trials[: whole.learner.net.size].any()
    train(world, tmp_path / "split", TrainConfig(trials=1, seed=2, learner=learner), sim_factory())
    split = train(world, tmp_path / "split", cfg, sim_factory(), resume=True)
    assert (tmp_path / "whole" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    assert checkpoint.npz_path(tmp_path / "whole").read_bytes() == (
        checkpoint.npz_path(tmp_path / "split").read_bytes()
    )
    assert split.learner.cfg == learner


def test_resume_equals_uninterrupted_with_goal_annealing(tmp_path: Path) -> None:
    world = load_world(WORLDS_DIR / "open.toml")
    learner = LearnerConfig(anneal="goal")
    cfg = TrainConfig(trials=3, seed=2, learner=learner)
    whole = train(world, tmp_path / "whole", cfg, sim_factory())
    assert whole.learner.goals == sum(r.outcome == "goal" for r in whole.rows) > 0
    train(world, tmp_path / "split", TrainConfig(trials=1, seed=2, learner=learner), sim_factory())
    split = train(world, tmp_path / "split", cfg, sim_factory(), resume=True)
    assert (tmp_path / "whole" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    assert split.learner.goals == whole.learner.goals


def test_refuses_to_overwrite_or_resume_another_run(tmp_path: Path) -> None:
    run(tmp_path / "a", TrainConfig(trials=1, seed=5, trainer=SHORT.trainer))
    with pytest.raises(ValueError, match="holds a run already"):
        run(tmp_path / "a")
    with pytest.raises(ValueError, match="seed: the run has 5, resumed with 7"):
        run(tmp_path / "a", TrainConfig(trials=2, seed=7, trainer=SHORT.trainer), resume=True)


def test_damaged_or_other_version_checkpoints_are_refused(tmp_path: Path) -> None:
    run(tmp_path / "a", TrainConfig(trials=1, seed=5, trainer=SHORT.trainer))
    learner = make_learner(WORLD, SHORT)
    meta_path = tmp_path / "a" / checkpoint.META
    meta = json.loads(meta_path.read_text())
    checkpoint.restore(tmp_path / "a", learner)
    assert learner.net.size == meta["neurons"] and learner.trial == 1

    npz = checkpoint.npz_path(tmp_path / "a")
    good = npz.read_bytes()
    npz.write_bytes(good[:-10])
    with pytest.raises(checkpoint.CheckpointError, match="checksum differs"):
        checkpoint.restore(tmp_path / "a", learner)
    npz.write_bytes(good)
    meta_path.write_text(json.dumps({**meta, "format_version": 99}))
    with pytest.raises(checkpoint.CheckpointError, match="format_version: expected 3, got 99"):
        checkpoint.restore(tmp_path / "a", learner)
    meta_path.write_text("{not json")
    with pytest.raises(checkpoint.CheckpointError, match="damaged"):
        checkpoint.restore(tmp_path / "a", learner)
    with pytest.raises(checkpoint.CheckpointError, match="no checkpoint here"):
        checkpoint.restore(tmp_path / "nothing", learner)


def test_no_bias_uses_zero_prototypes(tmp_path: Path) -> None:
    result = run(tmp_path / "a", TrainConfig(trials=1, seed=5, no_bias=True, trainer=SHORT.trainer))
    net = result.learner.net
    # 40 periods at 0.3 m/s cover 6 m, the goal is 7.6 m from home: the trial cannot reach it, so
    # no trajectory replaced a prototype and every one is the zero the network was made with
    assert read_rows(tmp_path / "a" / CSV)[0].outcome != "goal" and net.size > 0
    assert not net.prototypes[: net.size].any()
    biased = run(tmp_path / "b", TrainConfig(trials=1, seed=5, trainer=SHORT.trainer)).learner.net
    assert biased.prototypes[: biased.size].any()  # the same trial with the bias has its actions


def test_rows_without_the_truth_round_trip_and_are_drawn(tmp_path: Path) -> None:
    from trc.experiment.run.figures import learning_figure
    from trc.experiment.run.files import TrialRow

    blind = TrialRow(1, "goal", 10, -1.5, 5, 3, None, None, None)  # over CAN: no truth
    assert blind.csv() == "1,goal,10,-1.500000,5,3,,,"
    seen = TrialRow(2, "collision", 12, -4.25, 7, 0, 3.5, 0.0123, 2)
    assert [TrialRow.parse(r.csv()) for r in (blind, seen)] == [blind, seen]
    (tmp_path / CSV).write_text("\n".join([CSV_HEADER, blind.csv(), seen.csv()]) + "\n")
    assert read_rows(tmp_path / CSV) == [blind, seen]
    (tmp_path / "bad.csv").write_text("\n".join([CSV_HEADER, "1,goal,10,-1.5,5,3,,"]) + "\n")
    with pytest.raises(ValueError, match="bad.csv: damaged row: expected 9 fields, got 8"):
        read_rows(tmp_path / "bad.csv")
    assert learning_figure([blind, seen], tmp_path / "learning.png").read_bytes()[:4] == b"\x89PNG"


NOISY = dataclasses.replace(SHORT, trials=3, noise=NoiseLevel.REALISTIC)


def noisy_run(out: Path, cfg: TrainConfig = NOISY, resume: bool = False):
    return train(WORLD, out, cfg, sim_factory(noise=cfg.noise, seed=cfg.sensor_seed), resume=resume)


def test_noisy_training_is_seeded_and_resumes_exactly(tmp_path: Path) -> None:
    noisy_run(tmp_path / "a")
    noisy_run(tmp_path / "b")
    assert (tmp_path / "a" / CSV).read_bytes() == (tmp_path / "b" / CSV).read_bytes()
    noisy_run(tmp_path / "split", dataclasses.replace(NOISY, trials=2))
    noisy_run(tmp_path / "split", resume=True)
    assert (tmp_path / "a" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    whole, split = checkpoint.npz_path(tmp_path / "a"), checkpoint.npz_path(tmp_path / "split")
    assert whole.read_bytes() == split.read_bytes()
    noisy_run(tmp_path / "other", dataclasses.replace(NOISY, noise_seed=6))  # the learner's seed is still 5
    a, other = read_rows(tmp_path / "a" / CSV), read_rows(tmp_path / "other" / CSV)
    assert [r.final_error_m for r in a] != [r.final_error_m for r in other]
    meta = json.loads((tmp_path / "a" / checkpoint.META).read_text())
    assert (meta["noise"], meta["noise_seed"]) == ("realistic", 5)


def test_noise_changes_the_trials_and_the_estimate(tmp_path: Path) -> None:
    noisy_run(tmp_path / "noisy")
    noisy_run(tmp_path / "clean", dataclasses.replace(NOISY, noise=NoiseLevel.NONE))
    noisy, clean = read_rows(tmp_path / "noisy" / CSV), read_rows(tmp_path / "clean" / CSV)
    assert [r.total_reinforcement for r in noisy] != [r.total_reinforcement for r in clean]
    noisy_errors = [r.final_error_m for r in noisy]
    assert all(e is not None and e > 0.0 for e in noisy_errors)
    # dead reckoning drifts with the sensors' errors; a collision's wheel slip drifts it in both
    # runs alike, so the trials compared are those that ended without one
    noisy_free = [r.final_error_m for r in noisy if r.outcome != "collision"]
    clean_free = [r.final_error_m for r in clean if r.outcome != "collision"]
    assert noisy_free and clean_free
    assert max(noisy_free) > 2 * max(clean_free)  # type: ignore[type-var]


def test_a_run_is_not_resumed_with_other_noise(tmp_path: Path) -> None:
    noisy_run(tmp_path / "a", dataclasses.replace(NOISY, trials=1))
    with pytest.raises(ValueError, match="noise: the run has 'realistic', resumed with 'none'"):
        noisy_run(tmp_path / "a", dataclasses.replace(NOISY, noise=NoiseLevel.NONE), resume=True)
    with pytest.raises(ValueError, match="noise_seed: the run has 5, resumed with 8"):
        noisy_run(tmp_path / "a", dataclasses.replace(NOISY, noise_seed=8), resume=True)


def test_resume_equals_uninterrupted_with_failure_counts(tmp_path: Path) -> None:
    learner = LearnerConfig(count_gain=0.3, anneal="after_goal")
    cfg = TrainConfig(trials=3, seed=5, learner=learner, trainer=SHORT.trainer)
    whole = run(tmp_path / "whole", cfg)
    assert whole.learner.fail_counts.sum() > 0  # 40 periods cannot reach the goal: every trial failed
    run(tmp_path / "split", dataclasses.replace(cfg, trials=1))
    split = run(tmp_path / "split", cfg, resume=True)
    assert (tmp_path / "whole" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    assert np.array_equal(split.learner.fail_counts, whole.learner.fail_counts)


def test_resume_equals_uninterrupted_after_the_first_goal(tmp_path: Path) -> None:
    """``anneal = "after_goal"`` counts T(n) from the first goal: a resume after it keeps the
    trial it came in, and the search continues as it would have."""
    cfg = TrainConfig(trials=4, seed=3, learner=LearnerConfig(anneal="after_goal"))  # goal in trial 1
    whole = run(tmp_path / "whole", cfg)
    assert whole.learner.first_goal is not None and whole.learner.first_goal < 3
    run(tmp_path / "split", dataclasses.replace(cfg, trials=3))
    split = run(tmp_path / "split", cfg, resume=True)
    assert (tmp_path / "whole" / CSV).read_bytes() == (tmp_path / "split" / CSV).read_bytes()
    assert split.learner.first_goal == whole.learner.first_goal


def test_a_relocation_without_an_answer_records_no_bias_calls(tmp_path: Path) -> None:
    """Trial 2's relocation is not answered: its row has no steps and no bias calls of its own
    (not trial 1's), and the network as trial 1 left it."""
    from hal import HardwareTimeout
    from hal.sim import SimRobot

    class LosesTheSecondRelocation(SimRobot):
        resets = 0

        def _reset(self, pose, seed):  # type: ignore[no-untyped-def]
            self.resets += 1
            if self.resets == 2:
                raise HardwareTimeout("no answer to the relocation")
            return super()._reset(pose, seed)

    cfg = TrainConfig(trials=3, seed=5, trainer=TrainerConfig(max_steps=10))
    train(WORLD, tmp_path / "run", cfg, LosesTheSecondRelocation)
    first, second, third = read_rows(tmp_path / "run" / CSV)
    assert first.outcome != "aborted" and first.bias_calls > 0
    assert (second.outcome, second.steps, second.bias_calls) == ("aborted", 0, 0)
    assert second.neurons == first.neurons and third.outcome != "aborted"


def test_a_restored_learner_searches_as_its_checkpoint_says(tmp_path: Path) -> None:
    """Restoring into a learner made with other settings (as trc evaluate does) brings the search
    of eq. 6 that the checkpoint's settings name, not only the settings."""
    from trc.method.learner.search import CorrelatedSearch

    learner_cfg = LearnerConfig(exploration="correlated", rho=0.8)
    run(tmp_path / "run", TrainConfig(trials=1, seed=5, learner=learner_cfg, trainer=SHORT.trainer))
    learner = make_learner(WORLD, TrainConfig())
    assert not isinstance(learner.search, CorrelatedSearch)
    checkpoint.restore(tmp_path / "run", learner)
    assert learner.cfg == learner_cfg
    assert isinstance(learner.search, CorrelatedSearch) and learner.search.rho == 0.8


# -- what a trial writes, and the physics a run records ---------------------------------------------
def test_a_trial_appends_its_row_and_writes_only_its_own_paths(tmp_path: Path) -> None:
    """Nothing a trial writes grows with the trials before it: the table is appended to (the same
    file, one line longer), the earlier trials' path files are left as they were."""
    out = tmp_path / "run"
    run(out, TrainConfig(trials=2, seed=5, trainer=SHORT.trainer))
    csv_before = (out / CSV).stat()
    first = (out / TRAJECTORIES / "trial_0001.npz").stat()
    run(out, resume=True)
    csv_after = (out / CSV).stat()
    assert csv_after.st_ino == csv_before.st_ino and len(read_rows(out / CSV)) == 4
    again = (out / TRAJECTORIES / "trial_0001.npz").stat()
    assert (again.st_ino, again.st_mtime_ns) == (first.st_ino, first.st_mtime_ns)


def test_resume_drops_a_trial_the_checkpoint_lacks_and_a_torn_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A kill after trial 3's row and paths were written but before its checkpoint: the resumed
    run drops them and runs trial 3 again, as if it had never been; likewise a row torn in the
    middle of its line after them."""
    run(tmp_path / "whole")
    out = tmp_path / "run"
    real_write = checkpoint.write

    def killed_at_trial_3(directory, encoded, durable=True):  # type: ignore[no-untyped-def]
        if json.loads(encoded.meta)["trials_recorded"] == 3:
            raise KeyboardInterrupt
        return real_write(directory, encoded, durable)

    monkeypatch.setattr(checkpoint, "write", killed_at_trial_3)
    with pytest.raises(KeyboardInterrupt):
        run(out)
    monkeypatch.setattr(checkpoint, "write", real_write)
    assert len(read_rows(out / CSV)) == 3 and (out / TRAJECTORIES / "trial_0003.npz").exists()
    with open(out / CSV, "a", encoding="utf-8") as fh:
        fh.write("4,goal,12,-3.5")  # and a row torn by the kill
    run(out, resume=True)
    assert (out / CSV).read_bytes() == (tmp_path / "whole" / CSV).read_bytes()
    names = sorted(p.name for p in (out / TRAJECTORIES).iterdir())
    assert names == [f"trial_{n:04d}.npz" for n in range(1, 5)]
    whole, resumed = load_trajectories(tmp_path / "whole", 4), load_trajectories(out, 4)
    assert all(np.array_equal(whole[k], resumed[k]) for k in whole)


def test_a_run_with_one_trajectories_file_is_refused_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / "run"
    run(out, TrainConfig(trials=2, seed=5, trainer=SHORT.trainer))
    arrays = load_trajectories(out, 2)
    np.savez_compressed(out / "trajectories.npz", **arrays)  # every trial's paths in one file
    for path in (out / TRAJECTORIES).iterdir():
        path.unlink()
    (out / TRAJECTORIES).rmdir()
    with pytest.raises(
        ValueError, match=r"trajectories.npz: every trial's paths in one file, which this trc"
    ):
        run(out, resume=True)
    assert (out / "trajectories.npz").exists() and not (out / TRAJECTORIES).exists()


def test_the_run_records_its_physics_and_is_not_resumed_with_other(tmp_path: Path) -> None:
    from hal import SimConfig
    from trc.experiment.run.info import UNRECORDED_SIM, RunInfo

    sim = SimConfig(physics_hz=120.0, solver_iterations=20)
    cfg = TrainConfig(trials=1, seed=5, trainer=SHORT.trainer, sim=sim)
    out = tmp_path / "run"
    train(WORLD, out, cfg, sim_factory(sim))
    meta = json.loads((out / checkpoint.META).read_text())
    assert meta["sim"]["physics_hz"] == 120.0 and meta["sim"]["solver_iterations"] == 20
    assert RunInfo.from_meta(meta, out).sim == sim
    other = dataclasses.replace(cfg, trials=2, sim=SimConfig(physics_hz=240.0, solver_iterations=20))
    with pytest.raises(ValueError, match=r"learner.json: sim: the run has \{physics_hz: 120.0\}"):
        train(WORLD, out, other, sim_factory(other.sim), resume=True)
    del meta["sim"]  # a run recorded before its physics was: 240 Hz, 50 iterations, as trc ran then
    assert (
        RunInfo.from_meta(meta, out).sim
        == UNRECORDED_SIM
        == SimConfig(physics_hz=240.0, solver_iterations=50)
    )
    meta["sim"] = {**sim.physics(), "physics_hz": -1}
    with pytest.raises(
        checkpoint.CheckpointError, match="sim: SimConfig.physics_hz: expected a finite number"
    ):
        RunInfo.from_meta(meta, out)
