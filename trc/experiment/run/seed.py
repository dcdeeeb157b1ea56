"""One seed's run, as the sweeps and the comparison run it: training in the simulator (resumed
where its directory holds one), then the learner greedily and the bias alone from home, against
the shortest path (``run_seed``, ``SeedResult``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hal import World, load_world
from trc.envs.steady import STEADY_WINDOW, is_steady
from trc.experiment.run.config import TrainConfig
from trc.experiment.run.evaluation import evaluate
from trc.experiment.run.files import TrialRow, success
from trc.experiment.run.robots import sim_factory
from trc.experiment.run.training import train
from trc.worlds.planning import path_efficiency, shortest_path


@dataclass
class SeedResult:
    """One seed's run: its trials' rows, and its greedy run and the bias's from home."""

    seed: int
    rows: list[TrialRow]
    greedy_outcome: str
    greedy_path_m: float | None  # None where the robot has no truth
    greedy_r: float
    bias_outcome: str
    bias_path_m: float | None
    shortest_m: float | None = None  # the shortest path from home [m]; None where there is none
    greedy_steps: int | None = None  # steps of the greedy run from home
    bias_steps: int | None = None  # steps of the bias's run from home

    @property
    def greedy_efficiency(self) -> float | None:
        """Shortest / driven length of the greedy run from home where it reached the goal."""
        return path_efficiency(self.shortest_m, self.greedy_path_m, reached=success(self.greedy_outcome))

    @property
    def bias_efficiency(self) -> float | None:
        """Shortest / driven length of the bias's run from home where it reached the goal."""
        return path_efficiency(self.shortest_m, self.bias_path_m, reached=success(self.bias_outcome))

    def as_record(self) -> dict[str, Any]:
        """The result as plain data (``from_record`` reads it back)."""
        out = dataclasses.asdict(self)
        out["rows"] = [dataclasses.asdict(r) for r in self.rows]
        return out

    @classmethod
    def from_record(cls, data: dict[str, Any]) -> SeedResult:
        return cls(**{**data, "rows": [TrialRow(**r) for r in data["rows"]]})


def run_seed(
    world: World | str | Path, out: str | Path, cfg: TrainConfig, until_steady: bool = False
) -> SeedResult:
    """Train, then evaluate from home: one seed's training run in the simulator (resumed where
    ``out`` holds one), then the learner greedily and the bias alone from home, both with the
    run's trainer and bias settings (``cfg.trainer``, ``cfg.bias``), against the shortest path.
    ``until_steady``: the run stops at its first steady success (``trc.envs.steady.first_steady``),
    ``cfg.trials`` its cap.

    The one run of ``reproduce``, ``trc benchmark`` and ``trc compare``'s learners.
    """
    world = world if isinstance(world, World) else load_world(world)
    factory = sim_factory(cfg.sim, cfg.noise, cfg.sensor_seed)

    def steady(rows: list[Any]) -> bool:
        return is_steady([int(success(r.outcome)) for r in rows[-STEADY_WINDOW:]])

    resumed = Path(out, "learner.json").exists()
    # the sweep's record is the job's durable result; its run is written without flushes to disk
    result = train(
        world, out, cfg, factory, resume=resumed, until=steady if until_steady else None, durable=False
    )
    if until_steady and len(result.rows) > cfg.trials:
        raise ValueError(
            f"{out}: holds a run of {len(result.rows)} trials, more than this one's cap of {cfg.trials}; "
            "choose another --out"
        )
    if not until_steady and len(result.rows) != cfg.trials:  # a longer run's directory: not these figures
        raise ValueError(
            f"{out}: holds a run of {len(result.rows)} trials, this one is of {cfg.trials}; choose "
            "another --out"
        )
    home = evaluate(world, result.learner, factory, cfg, home_only=True)[0]
    shortest = shortest_path(world, home.pose).length_m
    return SeedResult(
        cfg.seed,
        result.rows,
        home.greedy.outcome.value,
        home.greedy.path_length_m,
        home.greedy.total_reinforcement,
        home.bias.outcome.value,
        home.bias.path_length_m,
        shortest if math.isfinite(shortest) else None,
        home.greedy.steps,
        home.bias.steps,
    )
