"""The benchmark: its aggregation on hand-made records, and a tiny run end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hal import WORLDS_DIR
from trc.experiment.sweep.benchmark import aggregate, benchmark, bias_reaches, figure, markdown, summarize
from trc.experiment.sweep.executor import LocalExecutor
from trc.experiment.run.config import TrainConfig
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
    assert rows[0] == "| a | posts | 8.00 | goal 2/2 | 0.80 | 3.0 | 1/2 | 0.93 | 0.00 | 2/2 | 0.88 |"
    assert rows[1].startswith("| c | posts | 8.00 | goal 0/2 | - | 30.0 | 1/2 |")


def test_each_column_has_one_format() -> None:
    """Counts as integers, medians of trial numbers (which may end in .5) with one decimal."""
    text = markdown(summarize(RECORDS), RECORDS, "t")
    assert "| worlds | 2 | 1 | 3 |" in text and "| runs (worlds x seeds) | 4 | 2 | 6 |" in text
    assert "| trial of first success (median of the runs that reached it) | 2.5 | 30.0 | 3.0 |" in text
    rows = [line.split(" | ")[5] for line in text.splitlines() if line.startswith(("| a |", "| b |"))]
    assert rows == ["3.0", "2.0"]  # medians 3 and 2 of worlds a and b, beside c's 30.0


def test_the_late_window_is_the_runs_own_when_shorter() -> None:
    short = [{**r, "trials": 10} for r in RECORDS]
    text = markdown(summarize(short), short, "t")
    assert "over the last 10 trials" in text and "| success last 10 | bias calls last 10 |" in text
    assert "last 20" not in text
    assert "over the last 20 trials" in markdown(summarize(RECORDS), RECORDS, "t")


def test_a_world_is_grouped_by_the_bias_on_most_of_its_seeds() -> None:
    """With sensor noise the bias may reach the goal on some seeds of a world and not on others:
    the world is one the bias reaches when it does on at least half of its seeds, and all its runs
    go into that group."""
    records = [
        rec("d", 0, "goal", 2, 1.0, "goal", 0.9),
        rec("d", 1, "collision", 3, 1.0, "goal", 0.9),
        rec("d", 2, "goal", 4, 1.0, "goal", 0.9),
        rec("e", 0, "collision", None, 0.0, "collision", None),
        rec("e", 1, "goal", 5, 0.5, "goal", 0.8),
        rec("e", 2, "collision", None, 0.0, "collision", None),
        rec("f", 0, "goal", 1, 1.0, "goal", 0.95),
        rec("f", 1, "collision", 1, 1.0, "goal", 0.95),
    ]
    assert bias_reaches(records) == {"d", "f"}  # 2/3 and 1/2 of the seeds; e only 1/3
    s = summarize(records)
    assert s["bias_reaches_worlds"] == pytest.approx(2 / 3)
    assert (s["bias_reached"]["worlds"], s["bias_reached"]["runs"]) == (2, 5)
    assert (s["bias_missed"]["worlds"], s["bias_missed"]["runs"]) == (1, 3)
    assert s["bias_missed"]["bias_efficiency"] == pytest.approx(0.8)  # e's seed 1, where it reached
    text = markdown(s, records, "t")
    assert "(2 of 3)" in text and "at least half of its seeds" in text
    rows = {
        line.split(" | ")[0][2:]: line.split(" | ")[3]
        for line in text.splitlines()
        if line[:4] in ("| d ", "| e ", "| f ")
    }
    assert rows == {"d": "goal 2/3", "e": "goal 1/3", "f": "goal 1/2"}


def test_the_figure_marks_the_bias_per_seed(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    from trc.experiment.run import figures as plotting

    kept = []
    monkey = pytest.MonkeyPatch()
    monkey.setattr(plotting, "save_figure", lambda fig, out: kept.append(fig) or out)
    try:
        figure(RECORDS, tmp_path / "f.png", "t")
    finally:
        monkey.undo()
    fig = kept[0]
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "bias alone did not reach the goal (at 0)" in labels
    assert "learner did not reach the goal (at 0)" in labels
    marks = [line for line in ax.lines if line.get_xdata().size and line.get_color() == "0.45"]
    assert len(marks) == len(RECORDS)  # one per seed, not one per world
    drawn = sorted(
        (round(float(m.get_xdata()[0]), 2), float(m.get_ydata()[0]), m.get_marker())
        for m in ax.lines
        if m.get_xdata().size
    )
    index = {"a": 0, "b": 1, "c": 2}
    expected = []
    for r in RECORDS:
        i, b, g = index[r["world"]], r["bias_efficiency"], r["greedy_efficiency"]
        expected.append((round(i - 0.15, 2), b if b is not None else 0.0, "s" if b is not None else "x"))
        expected.append((round(i + 0.15, 2), g if g is not None else 0.0, "o" if g is not None else "x"))
    assert drawn == sorted(expected)  # every seed's mark where its record says, failures at 0
    # the legend lies outside the axes: it hides none of the marks (the crosses at 0 in the corner)
    fig.canvas.draw()
    legend, axes = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert not legend.overlaps(axes), (legend, axes)
    plt.close(fig)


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
    csv = tmp_path / "runs" / "open" / "seed_0" / "trials.csv"
    assert csv.exists()
    before = (csv.read_bytes(), csv.stat().st_mtime_ns)
    again = benchmark(worlds, tmp_path, seeds=1, cfg=cfg, executor=LocalExecutor(1))  # resumes: nothing new
    assert (csv.read_bytes(), csv.stat().st_mtime_ns) == before  # no trial run again
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in again["records"]]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in doc["records"]]


def _renamed(tmp_path: Path, name: str, file: str = "w.toml") -> Path:
    text = (WORLDS_DIR / "open.toml").read_text().replace('name = "open"', f"name = {json.dumps(name)}", 1)
    path = tmp_path / file
    path.write_text(text)
    return path


def test_world_names_are_checked_before_they_name_run_directories(tmp_path: Path) -> None:
    open_toml = WORLDS_DIR / "open.toml"
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=r"open.toml: given twice; expected each world file once"):
        benchmark([open_toml, open_toml], out, seeds=1)
    with pytest.raises(ValueError, match=r"given twice \(also as "):
        benchmark([open_toml, WORLDS_DIR / ".." / "worlds" / "open.toml"], out, seeds=1)
    twin = _renamed(tmp_path, "open")
    with pytest.raises(
        ValueError, match=r"w.toml: name: 'open' is also the name of .*open.toml; expected unique"
    ):
        benchmark([open_toml, twin], out, seeds=1)
    for bad in ("", ".", ".."):
        with pytest.raises(ValueError, match=r"w.toml: name: expected a name that can name a run directory"):
            benchmark([_renamed(tmp_path, bad)], out, seeds=1)
    with pytest.raises(ValueError, match=r"gives the run directory 'a_b'"):
        benchmark([_renamed(tmp_path, "a b", "1.toml"), _renamed(tmp_path, "a/b", "2.toml")], out, seeds=1)
    assert not out.exists()
    cfg = TrainConfig(trials=1, trainer=TrainerConfig(max_steps=5))
    doc = benchmark([_renamed(tmp_path, "../x")], out, seeds=1, cfg=cfg, executor=LocalExecutor(1))
    assert doc["records"][0]["world"] == "../x"
    assert (out / "runs" / ".._x" / "seed_0" / "trials.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["1.toml", "2.toml", "out", "w.toml"]


def test_the_progress_counts_every_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from trc.cli import main

    worlds = [str(WORLDS_DIR / "open.toml"), str(_renamed(tmp_path, "open_2"))]
    args = ["benchmark", "--worlds", *worlds, "--seeds", "2", "--trials", "1", "--workers", "1"]
    assert main([*args, "--out", str(tmp_path / "out")]) == 0
    lines = capsys.readouterr().err.splitlines()
    runs = [line for line in lines if line.startswith("benchmark: run")]
    assert [line.split()[2] for line in runs] == ["1/4", "2/4", "3/4", "4/4"]
    assert main([*args[:3], worlds[0], *args[3:], "--out", str(tmp_path / "out2")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "open.toml: given twice" in err


def test_the_first_success_over_all_runs_counts_a_never_run_at_its_trials() -> None:
    """Beside the median of the runs that got there, the median over every run: a run that never
    reached the goal counted at its trials, a lower bound where such runs reach the middle."""
    from trc.experiment.sweep.benchmark import aggregate

    runs = [{**rec("w", k, "goal", f, 1.0, "goal", 0.9), "trials": 50} for k, f in enumerate([2, None, None])]
    agg = aggregate(runs)
    assert agg["first_success"] == 2.0  # of the one that got there
    assert agg["first_success_all"] == {"median": 50.0, "bound": True, "cut": 2, "runs": 3}
    agg = aggregate([{**r, "first_success": 3} for r in runs[:2]] + runs[2:])
    assert agg["first_success_all"] == {"median": 3.0, "bound": False, "cut": 1, "runs": 3}
