"""The reproduction table's figures, computed from trial rows."""

from __future__ import annotations

import pytest

from hal import WORLDS_DIR, load_world
from trc.experiment.run.seed import SeedResult
from trc.experiment.sweep.reproduce import bias_quiet_after, learner_changes, markdown, r_spread, success_rate, summarize
from trc.experiment.run.files import first_success
from trc.experiment.run.files import TrialRow
from trc.experiment.stats import late
from trc.method.learner.config import LearnerConfig
from trc.method.learner.presets import learner_config


def rows(outcomes: list[str], calls: list[int], rs: list[float] | None = None) -> list[TrialRow]:
    rs = rs or [-1.0] * len(outcomes)
    return [
        TrialRow(i + 1, o, 10, r, 5 + i, c, 3.0, 0.01)
        for i, (o, c, r) in enumerate(zip(outcomes, calls, rs, strict=True))
    ]


def test_first_success_and_bias_quiet() -> None:
    rr = rows(["collision", "collision", "goal", "goal", "collision"], [9, 4, 2, 1, 0])
    assert first_success(rr) == 3
    assert bias_quiet_after(rr) == 3  # trial 3 still called it twice; from trial 4 on at most once
    assert first_success(rows(["collision"], [3])) is None
    assert bias_quiet_after(rows(["goal", "goal"], [1, 0])) == 0


def test_window_figures() -> None:
    outcomes = ["goal"] * 30 + ["goal", "collision"] * 10
    rs = [-5.0] * 30 + [v for k in range(10) for v in (-1.0 - k * 0.1, -9.0)]
    rr = rows(outcomes, [0] * 50, rs)
    assert success_rate(late(rr)) == pytest.approx(0.5) and success_rate(rr) == pytest.approx(0.8)
    assert r_spread(late(rr)) == pytest.approx(0.9) and r_spread(rr) == pytest.approx(4.0)
    assert r_spread(rows(["goal"], [0])) is None


def test_summary_medians() -> None:
    a = SeedResult(0, rows(["collision", "goal"], [5, 0]), "goal", 9.0, -3.0, "goal", 11.0, 8.0)
    b = SeedResult(1, rows(["goal", "goal"], [5, 3]), "collision", 2.0, -4.0, "goal", 11.0, 8.0)
    s = summarize([a, b])
    assert s["first_success"] == pytest.approx(1.5)
    assert s["greedy_reached"] == 1 and s["greedy_path_m"] == 9.0 and s["greedy_shorter_than_bias"] == 1
    # seed 0: 1; seed 1: calls 3 > 1 at its last trial, 2: never quiet within its run, so the median
    # of 1 and (at least) 2 is only a lower bound
    assert s["bias_quiet_after"] == {"median": 1.5, "bound": True, "cut": 1, "runs": 2}
    assert s["first_success_all"] == {"median": 1.5, "bound": False, "cut": 0, "runs": 2}
    # efficiency = shortest / driven, for runs that reached the goal only
    assert s["greedy_efficiency"] == pytest.approx(8.0 / 9.0)
    assert s["bias_efficiency"] == pytest.approx(8.0 / 11.0)
    assert [m["greedy_efficiency"] for m in s["per_seed"]] == [pytest.approx(8.0 / 9.0), None]
    crashed = SeedResult(2, rows(["goal"], [0]), "goal", 3.0, -3.0, "collision", 3.2)  # bias crashed early
    s = summarize([a, b, crashed])
    assert s["greedy_shorter_than_bias"] == 1 and s["bias_path_m"] == 11.0 and s["bias_reached"] == 2


def test_summary_without_the_truth() -> None:
    blind = [TrialRow(1, "goal", 10, -1.0, 5, 0, None, None)]  # a run over CAN
    a = SeedResult(0, blind, "goal", None, -3.0, "goal", None)
    s = summarize([a])
    assert s["greedy_reached"] == 1 and s["greedy_path_m"] is None and s["greedy_shorter_than_bias"] == 0
    assert "| greedy path from home [m] (reached on 1/1 seeds), efficiency | -, - |" in markdown(
        load_world(WORLDS_DIR / "open.toml"), {**s, "learner_changes": {}}
    )


def test_the_table_names_a_learner_variant() -> None:
    assert learner_changes(LearnerConfig()) == {}
    changes = learner_changes(LearnerConfig(exploration="correlated", t_decay=0.7))
    assert changes == {"t_decay": 0.7, "exploration": "correlated"}
    a = SeedResult(0, rows(["collision", "goal"], [5, 0]), "goal", 9.0, -3.0, "goal", 11.0, 8.0)
    s = {**summarize([a]), "learner_changes": changes, "no_bias": True}
    title = markdown(load_world(WORLDS_DIR / "open.toml"), s).splitlines()[0]
    assert title == (
        "# Reproduction on `open` (1 seeds, medians) with `--no-bias`, "
        """with `--learner '{"t_decay": 0.7, "exploration": "correlated"}'`"""
    )
    s["learner_changes"], s["no_bias"] = learner_changes(learner_config("paper")), False
    title = markdown(load_world(WORLDS_DIR / "open.toml"), s).splitlines()[0]
    assert title == "# Reproduction on `open` (1 seeds, medians), with `--learner paper`"
    s["bias"] = "fuzzy"  # a summary names its bias (one made before it did, nothing)
    title = markdown(load_world(WORLDS_DIR / "open.toml"), s).splitlines()[0]
    assert title == "# Reproduction on `open` (1 seeds, medians) with `--bias fuzzy`, with `--learner paper`"
    s["bias"], s["map_changes"] = "map", {"corridor_m": 0.45}  # and the map's settings changed
    title = markdown(load_world(WORLDS_DIR / "open.toml"), s).splitlines()[0]
    assert title.startswith("# Reproduction on `open` (1 seeds, medians) with `--bias map` with `--map '{\"corridor_m\": 0.45}'`")


def test_the_table_names_held_out_seeds() -> None:
    world = load_world(WORLDS_DIR / "open.toml")
    runs = [SeedResult(k, rows(["goal"], [0]), "goal", 9.0, -3.0, "goal", 11.0, 8.0) for k in (30, 31)]
    assert (
        markdown(world, summarize(runs)).splitlines()[0]
        == "# Reproduction on `open` (2 seeds, 30-31, medians)"
    )
    runs = [SeedResult(k, rows(["goal"], [0]), "goal", 9.0, -3.0, "goal", 11.0, 8.0) for k in (0, 1)]
    assert markdown(world, summarize(runs)).splitlines()[0] == "# Reproduction on `open` (2 seeds, medians)"


def test_reproduce_runs_the_seeds_it_is_given(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from trc.experiment.sweep.reproduce import reproduce
    from trc.experiment.run.config import TrainConfig
    from trc.experiment.run.files import read_rows

    world = load_world(WORLDS_DIR / "open.toml")
    s = reproduce(world, tmp_path, seeds=1, cfg=TrainConfig(trials=1), workers=1, first_seed=7)
    assert [m["seed"] for m in s["per_seed"]] == [7]
    assert len(read_rows(tmp_path / "seed_7" / "trials.csv")) == 1
    assert not (tmp_path / "seed_0").exists()


def test_the_evaluation_uses_the_runs_trainer(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The greedy run and the bias's from home end where the run's trials end: after 20 steps
    (3 m of the 7.6 m to the goal), not the default 300."""
    from trc.experiment.run.seed import run_seed
    from trc.experiment.run.config import TrainConfig
    from trc.method.trainer import TrainerConfig

    cfg = TrainConfig(trials=1, trainer=TrainerConfig(max_steps=20))
    run = run_seed(WORLDS_DIR / "open.toml", tmp_path, cfg)
    assert run.rows[0].steps <= 20 and run.greedy_steps == run.bias_steps == 20
    assert run.greedy_outcome == run.bias_outcome == "step_limit"
    assert run.greedy_efficiency is None and run.shortest_m is not None
