"""What a checkpoint says of its run (``RunInfo``), written beside it (``run_meta``), and the
checks that refuse to resume a run in another world or with other settings, one line each."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hal import NoiseLevel, SimConfig, World
from hal.world import recorded_path
from trc.experiment.run import checkpoint
from trc.experiment.run.config import TrainConfig
from trc.method.bias import BiasConfig
from trc.method.learner.config import UNRECORDED_LEARNER, LearnerConfig
from trc.method.trainer import TrainerConfig

#: The physics of a run whose checkpoint names none (format 3 without "sim"): 240 Hz, 50 iterations.
UNRECORDED_SIM = SimConfig(physics_hz=240.0, solver_iterations=50)


def run_meta(world: World, cfg: TrainConfig, rows: int) -> dict[str, Any]:
    return {
        "world": recorded_path(world.path),
        "world_name": world.name,
        "world_sha256": world.digest(),
        "seed": cfg.seed,
        "no_bias": cfg.no_bias,
        "trials_recorded": rows,
        "trials": cfg.trials,  # the run's length, that a resume without --trials goes on to
        "trainer": dataclasses.asdict(cfg.trainer),
        "bias": dataclasses.asdict(cfg.bias),
        "noise": cfg.noise.value,
        "noise_seed": cfg.sensor_seed,
        "sim": cfg.sim.physics(),
    }


@dataclass(frozen=True)
class RunInfo:
    """What a checkpoint's metadata says of its run, checked field by field."""

    world: str  # the world file's absolute path
    world_name: str
    world_sha256: str  # ``World.digest()`` of the run's world (``World.matches_digest`` checks it)
    seed: int
    no_bias: bool
    trials_recorded: int  # rows of trials.csv the checkpoint covers
    trials_done: int  # trials the learner learned from (the aborted ones not)
    trainer: TrainerConfig
    bias: BiasConfig
    noise: NoiseLevel
    noise_seed: int
    sim: SimConfig = (
        UNRECORDED_SIM  # the physics of the simulated robot (``UNRECORDED_SIM`` where unrecorded)
    )
    trials: int | None = None  # the run's length (``--trials``); ``None`` where unrecorded
    # the learner's settings as recorded, a field the run predates as it was then (``None``: the
    # metadata holds none; ``checkpoint.restore`` refuses such a run)
    learner: dict[str, Any] | None = None

    @classmethod
    def from_meta(cls, meta: dict[str, Any], where: str | Path) -> RunInfo:
        """From ``checkpoint.read_meta``'s dict; a ``CheckpointError`` naming the field otherwise."""
        req = checkpoint.require
        trainer_fields, bias_fields = req(meta, "trainer", "dict", where), req(meta, "bias", "dict", where)
        try:
            trainer = TrainerConfig(**trainer_fields)
        except (TypeError, ValueError) as exc:
            raise checkpoint.CheckpointError(f"{where}: trainer: {exc}") from None
        if isinstance(bias_fields.get("map"), dict):  # registers MapConfig, which reads it, where needed
            import trc.method.map.bias  # noqa: F401
        try:
            bias = BiasConfig(**bias_fields)
        except (TypeError, ValueError) as exc:
            raise checkpoint.CheckpointError(f"{where}: bias: {exc}") from None
        try:
            noise = NoiseLevel(req(meta, "noise", "str", where))
        except ValueError:
            raise checkpoint.CheckpointError(
                f"{where}: noise: expected one of {', '.join(NoiseLevel)}, got {meta['noise']!r}"
            ) from None
        sim = UNRECORDED_SIM
        if "sim" in meta:
            try:
                sim = SimConfig(**req(meta, "sim", "dict", where))
            except (TypeError, ValueError) as exc:
                raise checkpoint.CheckpointError(f"{where}: sim: {exc}") from None
        recorded = meta.get("learner")
        info = cls(
            world=req(meta, "world", "str", where),
            world_name=req(meta, "world_name", "str", where),
            world_sha256=req(meta, "world_sha256", "str", where),
            seed=req(meta, "seed", "int", where),
            no_bias=req(meta, "no_bias", "bool", where),
            trials_recorded=req(meta, "trials_recorded", "int", where),
            trials_done=req(meta, "trials_done", "int", where),
            trainer=trainer,
            bias=bias,
            noise=noise,
            noise_seed=req(meta, "noise_seed", "int", where),
            sim=sim,
            trials=req(meta, "trials", "int", where) if "trials" in meta else None,
            learner={**UNRECORDED_LEARNER, **recorded} if isinstance(recorded, dict) else None,
        )
        if info.trials is not None and info.trials < 1:
            raise checkpoint.CheckpointError(f"{where}: trials: expected an integer >= 1, got {info.trials}")
        if info.trials_done > info.trials_recorded:
            raise checkpoint.CheckpointError(
                f"{where}: trials_done: expected at most trials_recorded ({info.trials_recorded}), "
                f"got {info.trials_done}"
            )
        return info

    def train_config(self, trials: int = 1, learner: LearnerConfig | None = None) -> TrainConfig:
        """A ``TrainConfig`` with the run's seed, bias setting, trainer and bias."""
        return TrainConfig(
            trials=max(trials, 1),
            seed=self.seed,
            no_bias=self.no_bias,
            learner=learner or LearnerConfig(),
            trainer=self.trainer,
            bias=self.bias,
            noise=self.noise,
            noise_seed=self.noise_seed,
            sim=self.sim,
        )


def _plain(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples as lists), for comparisons with metadata."""
    return json.loads(json.dumps(value))


def _differences(have: dict[str, Any], want: dict[str, Any]) -> str:
    keys = sorted(set(have) | set(want))
    changed = [k for k in keys if have.get(k) != want.get(k)]
    a = ", ".join(f"{k}: {have.get(k)!r}" for k in changed)
    b = ", ".join(f"{k}: {want.get(k)!r}" for k in changed)
    return f"the run has {{{a}}}, resumed with {{{b}}}"


def check_same_run(
    meta_path: Path, run: RunInfo, world: World, cfg: TrainConfig
) -> None:
    """Refuse to resume a run in another world or with other settings (one line each)."""
    for key, have, want in (
        ("seed", run.seed, cfg.seed),
        ("no_bias", run.no_bias, cfg.no_bias),
        ("noise", run.noise.value, cfg.noise.value),
        ("noise_seed", run.noise_seed, cfg.sensor_seed),
    ):
        if have != want:
            raise ValueError(f"{meta_path}: {key}: the run has {have!r}, resumed with {want!r}")
    if not world.matches_digest(run.world_sha256):
        what = (
            f"the run is in {run.world_name!r} ({run.world}), resumed in {world.name!r} ({world.path})"
            if run.world_name != world.name
            else f"{world.path} is not the run's world {run.world}: its task differs (an edited "
            "arena, home, goal, obstacle or start, or another file with the same name)"
        )
        raise ValueError(f"{meta_path}: world: {what}")
    for key, have_dict, want_dict in (
        ("learner", run.learner or UNRECORDED_LEARNER, dataclasses.asdict(cfg.learner)),
        ("trainer", dataclasses.asdict(run.trainer), dataclasses.asdict(cfg.trainer)),
        ("bias", dataclasses.asdict(run.bias), dataclasses.asdict(cfg.bias)),
        ("sim", run.sim.physics(), cfg.sim.physics()),
    ):
        have, want = _plain(have_dict), _plain(want_dict)
        if have != want:
            raise ValueError(f"{meta_path}: {key}: {_differences(have, want)}")
