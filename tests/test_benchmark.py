"""The benchmark: its aggregation on hand-made records, and a tiny run end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hal import WORLDS_DIR
from trc.experiment.benchmark import aggregate, benchmark, markdown, summarize
from trc.experiment.executor import LocalExecutor
from trc.experiment.training import TrainConfig
from trc.method.trainer import TrainerConfig


def rec(
    world: str, seed: int, bias: str, first: int | None, late: float, greedy: str, eff: float | None, **kw
):
    return {
        "world": world,
        "kind": "posts",
        "seed": seed,
        "shortest_m": 8.0,
        "bias_outcome": bias,
        "bias_efficiency": kw.get("bias_eff", 0.8 if bias == "goal" else None),
        "first_success": first,
        "success_last": late,
        "bias_calls_last": kw.get("calls", 0.0),
        "greedy_outcome": greedy,
        "greedy_efficiency": eff,
    }


RECORDS = [
    rec("a", 0, "goal", 2, 1.00, "goal", 0.90, bias_eff=0.80),
    rec("a", 1, "goal", 4, 0.85, "goal", 0.86, bias_eff=0.80),
    rec("b", 0, "goal", 1, 0.95, "goal", 0.70, bias_eff=0.60, calls=1.0),
    rec("b", 1, "goal", 3, 0.90, "collision", None, bias_eff=0.60),
    rec("c", 0, "collision", None, 0.0, "collision", None),
    rec("c", 1, "collision", 30, 0.95, "goal", 0.75),
]


def test_aggregation_splits_the_worlds_the_bias_reaches() -> None:
    s = summarize(RECORDS)
    assert s["bias_reaches_worlds"] == pytest.approx(2 / 3)
    reached, missed, every = s["bias_reached"], s["bias_missed"], s["all"]
    assert (reached["worlds"], reached["runs"], missed["worlds"], missed["runs"]) == (2, 4, 1, 2)
    assert reached["steady"] == pytest.approx(3 / 4)  # 1.00, 0.95, 0.90 >= 0.9; 0.85 not
    assert missed["steady"] == pytest.approx(1 / 2)
    assert reached["first_success"] == pytest.approx(2.5) and missed["first_success"] == 30
    assert missed["ever_reached"] == pytest.approx(0.5)
    assert reached["greedy_reached"] == pytest.approx(3 / 4)
    assert reached["greedy_efficiency"] == pytest.approx(0.86)  # median of 0.90, 0.86, 0.70
    assert reached["bias_efficiency"] == pytest.approx(0.70)  # median of 0.8, 0.8, 0.6, 0.6
    assert missed["bias_efficiency"] is None and missed["greedy_efficiency"] == pytest.approx(0.75)
    assert reached["bias_calls_last"] == pytest.approx(0.0)
    assert every["runs"] == 6 and every["steady"] == pytest.approx(4 / 6)
    assert aggregate([])["steady"] is None


def test_the_table_has_the_groups_and_a_row_per_world() -> None:
    text = markdown(summarize(RECORDS), RECORDS, "t")
    assert "reaches the goal from home in 0.67 of the worlds" in text
    assert "| runs with steady success (>= 90% over the last 20 trials) | 0.75 | 0.50 | 0.67 |" in text
    rows = [line for line in text.splitlines() if line.startswith("| a |") or line.startswith("| c |")]
    assert rows[0] == "| a | posts | 8.00 | goal | 0.80 | 3.00 | 1/2 | 0.93 | 0.00 | 2/2 | 0.88 |"
    assert rows[1].startswith("| c | posts | 8.00 | collision | - | 30 | 1/2 |")


def test_a_small_benchmark_runs_and_writes_its_files(tmp_path: Path) -> None:
    cfg = TrainConfig(trials=2, trainer=TrainerConfig(max_steps=30))
    worlds = [WORLDS_DIR / "open.toml", WORLDS_DIR / "suite" / "suite_00_posts.toml"]
    doc = benchmark(worlds, tmp_path, seeds=1, cfg=cfg, executor=LocalExecutor(1))
    assert [r["world"] for r in doc["records"]] == ["open", "suite_00_posts"]
    assert {r["kind"] for r in doc["records"]} == {"hand-made", "posts"}
    for r in doc["records"]:  # evaluated with the run's trainer: its 30 steps, not the default 300
        assert r["greedy_steps"] <= 30 and r["bias_steps"] <= 30
    open_world = doc["records"][0]  # 30 steps at 0.3 m/s are 4.5 m of the 7.6 m to the goal
    assert open_world["greedy_outcome"] == open_world["bias_outcome"] == "step_limit"
    saved = json.loads((tmp_path / "benchmark.json").read_text())
    assert saved["records"][0]["trials"] == 2 and saved["summary"] == doc["summary"]
    assert (tmp_path / "benchmark.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "runs" / "open" / "seed_0" / "trials.csv").exists()
    again = benchmark(worlds, tmp_path, seeds=1, cfg=cfg, executor=LocalExecutor(1))  # resumes: nothing new
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in again["records"]]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in doc["records"]]
