"""trc compare: the aggregation on hand-made records, and a tiny comparison end to end."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import types
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hal import WORLDS_DIR
from hal.simconfig import PhysicsMode
from trc.cli import main
from trc.experiment.compare.comparison import compare
from trc.experiment.compare.figure import held_curves, success_curve
from trc.experiment.compare.methods import RunOptions, SB3Method, method_named, methods
from trc.experiment.compare.report import markdown
from trc.experiment.compare.summary import not_made, ratios, summarize
from trc.experiment.stats import bootstrap_iqm, iqm, median_is_bound, ratio_interval, rliable_iqm
from trc.experiment.sweep.executor import LocalExecutor


def rec(method: str, world: str, seed: int, first: int | None, late: float, eff: float | None) -> dict:
    return {
        "method": method,
        "world": world,
        "seed": seed,
        "trials": 50,
        "budget": 50,
        "first_success": first,
        "success_last": late,
        "greedy_outcome": "goal" if eff is not None else "collision",
        "greedy_efficiency": eff,
        "steps": 1000 + seed,
        "wall_s": 10.0,
        "successes": [0, 1] * 25,
    }


RECORDS = [
    rec("biasing", "a", 0, 2, 1.00, 0.90),
    rec("biasing", "a", 1, 4, 0.90, 0.80),
    rec("biasing", "a", 2, 9, 0.70, None),
    rec("biasing", "b", 0, 1, 0.50, 0.60),
    rec("biasing", "b", 1, 3, 0.60, 0.70),
    rec("biasing", "b", 2, None, 0.00, None),
    rec("ppo", "a", 0, None, 0.0, None),
]


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert iqm([10, 0, 1, 2, 3]) == pytest.approx(2.0)  # 5 values: 1 cut off each end
    assert iqm([3.0]) == 3.0


def test_the_bootstrap_interval_is_seeded_and_holds_the_point() -> None:
    groups = [[1.0, 0.9, 0.7], [0.5, 0.6, 0.0]]
    point, lo, hi = bootstrap_iqm(groups, reps=500, seed=3)
    assert point == pytest.approx(iqm([1.0, 0.9, 0.7, 0.5, 0.6, 0.0]))
    assert lo <= point <= hi and lo < hi
    assert bootstrap_iqm(groups, reps=500, seed=3) == (point, lo, hi)
    assert bootstrap_iqm([[0.4, 0.4], [0.4]], reps=100) == pytest.approx((0.4, 0.4, 0.4))


def test_rliable_agrees_on_the_point_where_installed() -> None:
    pytest.importorskip("rliable")
    groups = [[1.0, 0.9, 0.7], [0.5, 0.6, 0.0]]
    est = rliable_iqm(groups, reps=500)
    assert est is not None
    assert est[0] == pytest.approx(bootstrap_iqm(groups)[0])
    assert est[1] <= est[0] <= est[2]
    assert rliable_iqm([[1.0, 0.5], [0.2]]) is None  # unequal runs per world: the numpy bootstrap


@settings(deadline=None)  # the first example imports rliable and scipy
@given(
    st.integers(1, 12).flatmap(
        lambda n: st.lists(
            st.lists(st.sampled_from([0.0, 0.1, 0.5, 0.9, 1.0]) | st.floats(0.0, 1e4), min_size=n, max_size=n),
            min_size=1,
            max_size=5,
        )
    )
)
def test_the_bootstraps_statistics_are_rliable_s_and_numpy_s_to_the_last_bit(rows: list[list[float]]) -> None:
    """What rliable's bootstrap calls on every resample: the IQM as rliable takes it and the
    ratio of the medians as numpy takes them, equal to the last bit (ties, few runs, even and odd)."""
    from trc.experiment.stats import median_ratio

    x = np.array(rows, dtype=float).T  # runs x worlds
    pair = np.column_stack([x[:, 0], x[:, -1] + 1.0])
    assert median_ratio(pair) == float(np.median(pair[:, 0]) / np.median(pair[:, 1]))
    if importlib.util.find_spec("rliable") is not None:
        from rliable import metrics

        assert iqm(x) == float(metrics.aggregate_iqm(x))


def test_rliable_intervals_repeat_whatever_numpys_global_state() -> None:
    # rliable resamples with np.random.choice; the call seeds numpy's global generator for itself
    pytest.importorskip("rliable")
    groups = [[0.85, 0.65, 0.75, 0.1, 0.3], [0.0, 0.65, 0.70, 0.95, 0.2]]
    found = []
    for outer in (1, 2):
        np.random.seed(outer)  # noqa: NPY002 (the global state rliable draws from)
        before = np.random.get_state()[1].copy()  # noqa: NPY002
        ratio = ratio_interval([9.0, 30.0, 4.0], [1.0, 3.0, 2.0], reps=200)
        found.append((rliable_iqm(groups, reps=200), ratio))
        assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002 (left as it was)
    assert found[0] == found[1]


def test_summary_per_world_and_aggregate() -> None:
    s = summarize(RECORDS)
    a = s["biasing"]["worlds"]["a"]
    assert a["first_success"] == 4 and a["first_success_iqr"] == pytest.approx((3.0, 6.5))
    assert a["never"] == 0 and a["success_last"] == pytest.approx(2.6 / 3)
    assert a["greedy_reached"] == 2 and a["greedy_efficiency"] == pytest.approx(0.85)
    b = s["biasing"]["worlds"]["b"]
    assert b["never"] == 1 and b["first_success"] == pytest.approx(2.0)
    agg = s["biasing"]
    assert agg["runs"] == 6 and agg["ever_reached"] == 5
    assert agg["success_last"]["iqm"] == pytest.approx(iqm([1.0, 0.9, 0.7, 0.5, 0.6, 0.0]))
    assert agg["greedy_score"]["iqm"] == pytest.approx(iqm([0.9, 0.8, 0.0, 0.6, 0.7, 0.0]))
    assert s["ppo"]["ever_reached"] == 0 and s["ppo"]["success_last"]["iqm"] == 0.0
    text = markdown(s, ["biasing", "ppo"], "t", found_ratios=ratios(RECORDS), missing=not_made(RECORDS))
    # ppo has a record of world a seed 0 only: its other cells are named as not made
    assert not_made(RECORDS) == {"ppo": {"a": [1, 2], "b": [0, 1, 2]}}
    assert "- ppo: a (seeds 1, 2); b (seeds 0, 1, 2)" in text and "- biasing:" not in text
    assert "Not made" not in markdown(s, ["biasing", "ppo"], "t", missing=not_made(RECORDS[:6]))
    assert (
        "| a | biasing | paper | 50 | 4.0 [3.0, 6.5] (0/3) | - (3/3) | - / - | - / - | - / - | - | - | 0.87 "
        "| 2/3 | 0.85 | 1001 | 10 |" in text
    )  # these records keep no trial's outcome: no costs
    assert "| a | ppo | paper | 50 | - (1/1) | - (1/1) | - / - | - / - | - / - | - | - | 0.00 | 0/1 | - |" in text
    # ppo never reached the goal in its 50 trials: at least 50 / 4 = 12.5 times ours
    assert "| ppo | a | >= 12.5 [" in text


def test_ratios_of_trials_to_success_with_their_interval() -> None:
    mk = rec
    records = [mk("biasing", "w", k, f, 1.0, 0.9) for k, f in enumerate([2, 3, 4])]
    records += [mk("sac", "w", k, f, 1.0, 0.9) for k, f in enumerate([100, 200, 300])]
    found = ratios(records)["sac"]["w"]["first_success"]
    assert found["ratio"] == pytest.approx(200 / 3) and found["theirs_cut"] == 0
    assert found["low"] <= found["ratio"] <= found["high"] and found["method"] in ("rliable", "numpy")
    assert ratio_interval([100.0, 200.0, 300.0], [2.0, 3.0, 4.0]) == ratio_interval(
        [100.0, 200.0, 300.0], [2.0, 3.0, 4.0]
    )
    assert ratio_interval([], [1.0])["ratio"] is None
    steady = [{**r, "successes": [1] * 30} for r in records]  # steady from trial 20 on, all of them
    assert ratios(steady)["sac"]["w"]["steady_at"]["ratio"] == pytest.approx(1.0)


def test_a_median_beyond_the_reach_of_cut_runs_is_exact() -> None:
    # a cut run (counted at its budget, its true figure at least that) moves the median only
    # where it is a middle one
    assert not median_is_bound([5.0, 7.0, 50.0], [False, False, True])
    assert median_is_bound([5.0, 50.0, 50.0], [False, True, True])
    assert median_is_bound([5.0, 7.0, 50.0, 50.0], [False, False, True, True])  # even: 7 and a cut
    assert not median_is_bound([5.0, 7.0, 7.0, 50.0], [False, False, False, True])
    assert median_is_bound([7.0, 7.0, 9.0], [True, False, False])  # a cut 7 sorts after a run's 7
    assert median_is_bound([50.0, 60.0, 70.0], [True, False, False])  # a smaller budget, cut: >= 50
    assert not median_is_bound([], [])
    with pytest.raises(ValueError, match="2 values but 1 flags"):
        median_is_bound([1.0, 2.0], [True])


def test_ratio_signs_follow_whose_median_is_a_bound() -> None:
    ours = [rec("biasing", "w", k, f, 1.0, 0.9) for k, f in enumerate([1, 1, None])]  # median 1, exact
    exact = [rec("sac", "w", k, f, 1.0, 0.9) for k, f in enumerate([20, None, 17])]  # median 20
    bound = [rec("td3", "w", k, f, 1.0, 0.9) for k, f in enumerate([None, None, 17])]  # median >= 50
    found = ratios(ours + exact + bound)
    e, b = found["sac"]["w"]["first_success"], found["td3"]["w"]["first_success"]
    assert e["ratio"] == pytest.approx(20.0) and e["theirs_cut"] == 1 and not e["theirs_bound"]
    assert b["ratio"] == pytest.approx(50.0) and b["theirs_bound"] and not b["ours_bound"]
    text = markdown(summarize(ours + exact + bound), ["biasing", "sac", "td3"], "t", found_ratios=found)
    assert "| sac | w | 20.0 [" in text and "| td3 | w | >= 50.0 [" in text
    # our median run cut: the ratio an upper bound; both: its sense unknown
    cut_ours = [rec("biasing", "w", k, f, 1.0, 0.9) for k, f in enumerate([2, None, None])]
    both = cut_ours + exact + bound
    text = markdown(summarize(both), ["biasing"], "t", found_ratios=ratios(both))
    assert "| sac | w | <= 0.4 [" in text and "| td3 | w | ?1.0 [" in text


def test_success_curve_is_a_running_window() -> None:
    c = success_curve([1, 0, 0, 1, 1], window=2)
    assert c.tolist() == [1.0, 0.5, 0.0, 0.5, 1.0]


def test_methods_by_name_and_bad_input() -> None:
    names = [m.name for m in methods(["bias", "ppo", "sac", "residual-sac"], [1, 20])]
    assert names == ["bias", "ppo", "ppo-x20", "sac", "sac-x20", "residual-sac", "residual-sac-x20"]
    chosen = ["bias", "bias-map", "biasing", "biasing-map", "residual-sac", "residual-sac-map"]
    maps = {m.name: m.bias for m in methods(chosen, [1, 20])}
    assert maps == {
        "bias": "fuzzy",
        "bias-map": "map",
        "biasing": "fuzzy",
        "biasing-map": "map",
        "residual-sac": "fuzzy",
        "residual-sac-x20": "fuzzy",
        "residual-sac-map": "map",
        "residual-sac-map-x20": "map",
    }
    named = method_named("residual-sac-map-x20")
    assert isinstance(named, SB3Method) and (named.residual, named.bias, named.factor) == (True, "map", 20)
    with pytest.raises(ValueError, match="--methods: dqn: expected one of"):
        methods(["dqn"])
    with pytest.raises(ValueError, match="--budget-factor: expected integers >= 1"):
        methods(["ppo"], [0])


def test_a_tiny_comparison_writes_its_files_and_resumes(tmp_path: Path) -> None:
    """In the kinematic mode, as ``trc compare`` runs by default; a record of other physics is
    refused."""
    world = WORLDS_DIR / "open.toml"
    chosen = methods(["bias", "learner-no-bias", "biasing", "ppo", "sac"], [1])
    kinematic = RunOptions(sim=dataclasses.replace(RunOptions().sim, mode=PhysicsMode.KINEMATIC))

    def run(path: Path = world, trials: int = 2, options: RunOptions = kinematic) -> dict:
        executor = LocalExecutor(1)
        return compare([path], tmp_path, seeds=1, trials=trials, chosen=chosen, executor=executor, options=options)

    doc = run()
    have_sb3 = importlib.util.find_spec("stable_baselines3") is not None
    expected = {"bias", "learner-no-bias", "biasing"} | ({"ppo", "sac"} if have_sb3 else set())
    assert {r["method"] for r in doc["records"]} == expected
    if not have_sb3:
        assert any(n.startswith("skipped ppo: stable_baselines3") for n in doc["notes"])
    for r in doc["records"]:
        assert r["world"] == "open" and r["seed"] == 0 and r["episodes"] == 2 and len(r["successes"]) == 2
        assert r["steps"] > 0 and r["shortest_m"] is not None and sum(r["outcomes"].values()) == 2
        assert (tmp_path / "records" / r["method"] / "open" / "seed_0.json").exists()
    bias = next(r for r in doc["records"] if r["method"] == "bias")
    assert bias["first_success"] == 1 and bias["greedy_outcome"] == "goal"
    text = (tmp_path / "compare.md").read_text()
    assert "| open | biasing | paper | 2 |" in text
    assert f"- physics: {kinematic.sim.describe()} (hal.simconfig), every method and record" in text
    assert json.loads((tmp_path / "compare.json").read_text())["records"] == doc["records"]
    assert {x["method"] for x in doc["runs"]} == expected  # what each run paid
    assert (tmp_path / "compare.png").read_bytes()[:4] == b"\x89PNG"
    again = run()
    assert again["jobs_run"] == 0 and again["records"] == doc["records"]
    with pytest.raises(ValueError, match="trials: the record has 2, this comparison 3"):
        run(trials=3)
    assert kinematic.sim.physics() != RunOptions().sim.physics()
    with pytest.raises(ValueError, match=r"sim: the record has \{'mode': 'kinematic'"):
        run(options=RunOptions())
    twin = tmp_path / "elsewhere" / "open.toml"  # the same task in another file: the same world
    twin.parent.mkdir()
    twin.write_text(world.read_text().replace("[goal]", "[goal]\n# a comment", 1))
    assert run(twin)["jobs_run"] == 0
    moved = twin.read_text().replace("position = [8.5, 5.5]", "position = [8.5, 5.0]", 1)
    assert moved != twin.read_text()
    twin.write_text(moved)  # the goal moved: the records answer another question
    with pytest.raises(ValueError, match=r"world_sha256: the record has '[0-9a-f]+', this comparison '"):
        run(twin)


def test_is_steady_after_each_episode_first_holds_at_first_steady() -> None:
    from trc.envs.steady import first_steady, is_steady

    for script in ([0] * 7 + [1] * 40, [1, 0] * 5 + [1] * 30, [0, 1] * 30, [1] * 19):
        first = next((n for n in range(1, len(script) + 1) if is_steady(script[:n])), None)
        assert first == first_steady(script)
    assert first_steady([0] * 7 + [1] * 40) == 25 and first_steady([0, 1] * 30) is None


@pytest.mark.parametrize(("script", "stop"), [([0] * 7 + [1] * 40, 25), ([0, 1] * 20, 30)])
def test_the_bias_alone_until_steady_stops_at_its_steady_success_or_the_cap(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, script: list[int], stop: int
) -> None:
    # 7 collisions, then goals: 18 of trials 6-25 reach it, steady at 25; alternating: never, the cap
    from trc.method.agent import Agent
    from trc.method.trainer import Outcome

    trials = iter(script + [1])  # the last one: the run from home

    def scripted(self: Agent, controller: object, start: object = None, seed: object = None) -> object:
        outcome = Outcome.GOAL if next(trials) else Outcome.COLLISION
        return types.SimpleNamespace(outcome=outcome, steps=10, path_length_m=12.0, total_reinforcement=-1.0)

    monkeypatch.setattr(Agent, "run_trial", scripted)
    until = RunOptions(until_steady=True, cap=30)
    doc = compare([WORLDS_DIR / "open.toml"], tmp_path, 1, 2, methods(["bias"]), 0, LocalExecutor(1), until)
    (r,) = doc["records"]
    assert r["until_steady"] and r["budget"] == 30 and r["episodes"] == stop
    assert len(r["successes"]) == stop == sum(r["outcomes"].values())
    assert r["steady_at"] == (25 if stop == 25 else None)
    assert "until the first steady success, 30 trials at most" in (tmp_path / "compare.md").read_text()


def test_a_run_stopped_at_its_steady_success_is_held_in_the_figure() -> None:
    short, long = {"successes": [1, 1]}, {"successes": [0, 1, 1, 1]}
    held = held_curves([short, long], until_steady=True)
    assert held.shape == (2, 4) and held[0].tolist() == [1.0] * 4
    assert held_curves([short, long], until_steady=False).shape == (2, 2)  # one budget: the shortest


def test_world_names_are_safe_directory_names(tmp_path: Path) -> None:
    text = (WORLDS_DIR / "open.toml").read_text().replace('name = "open"', 'name = "../x"', 1)
    world = tmp_path / "w.toml"
    world.write_text(text)
    out = tmp_path / "out"
    with pytest.raises(ValueError, match="w.toml: given twice; expected each world file once"):
        compare([world, world], out, seeds=1, trials=1, chosen=methods(["bias"]))
    doc = compare([world], out, seeds=1, trials=1, chosen=methods(["bias"]), executor=LocalExecutor(1))
    assert doc["records"][0]["world"] == "../x"
    assert (out / "records" / "bias" / ".._x" / "seed_0.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "w.toml"]
    again = compare([world], out, seeds=1, trials=1, chosen=methods(["bias"]), executor=LocalExecutor(1))
    assert again["jobs_run"] == 0


def test_cli_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    world = str(WORLDS_DIR / "open.toml")
    assert main(["compare", "--world", world, "--methods", "dqn", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().startswith("error: --methods: dqn: expected one of")
    assert main(["compare", "--world", world, "--address", "auto", "--out", str(tmp_path)]) == 2
    assert "error: --address: expected only with --executor ray" in capsys.readouterr().err


def test_the_figure_draws_every_method_in_each_world_it_ran(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One panel per world; in it a line per method that ran there, the mean of its seeds' success
    curves; the legend counts each method's runs and worlds."""
    import trc.experiment.run.figures
    from trc.experiment.compare.figure import figure

    records = [*RECORDS[:6], {**RECORDS[6], "successes": [0] * 50}]
    drawn = {}
    save = trc.experiment.run.figures.save_figure

    def keep(fig, path):
        drawn["fig"] = fig
        return save(fig, path)

    monkeypatch.setattr(trc.experiment.run.figures, "save_figure", keep)
    figure(records, ["biasing", "ppo"], tmp_path / "f.png", "t")
    assert (tmp_path / "f.png").stat().st_size > 1000
    fig = drawn["fig"]
    panels = {ax.get_title(): ax for ax in fig.axes if ax.get_visible() and ax.get_title()}
    assert set(panels) == {"a", "b"}
    assert len(panels["a"].get_lines()) == 2 and len(panels["b"].get_lines()) == 1
    biasing_a, ppo_a = panels["a"].get_lines()
    mean = np.mean([success_curve(r["successes"]) for r in records[:3]], axis=0)
    assert np.allclose(biasing_a.get_ydata(), mean) and np.all(ppo_a.get_ydata() == 0.0)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["biasing (6 runs, 2 worlds)", "ppo (1 runs, 1 world)"]


def played(method: str, seed: int, letters: str, steps: int = 10, budget: int | None = None) -> dict:
    """A record whose trials ended as ``letters`` say (``OUTCOME_LETTERS``), each ``steps`` long."""
    from trc.envs.steady import first_steady

    successes = [int(c == "g") for c in letters]
    first = next((k + 1 for k, v in enumerate(successes) if v), None)
    return {
        **rec(method, "w", seed, first, 1.0, 0.9),
        "budget": budget or len(letters),
        "successes": successes,
        "steady_at": first_steady(successes),
        "episode_outcomes": letters,
        "episode_steps": [steps] * len(letters),
    }


def test_what_a_robot_pays_counted_to_the_first_and_the_steady_success() -> None:
    """Collisions (c), virtual collisions (v) and hours on the robot, through the trial of the first
    success and the trial that made the first steady success, and over the run; a run that never
    got there over its whole run, marked as cut."""
    from trc.experiment.compare.summary import costs

    letters = "ccvg" + "g" * 19 + "cg"  # the first success at trial 4, 18 of 20 at the goal by trial 21
    r = played("biasing", 0, letters, steps=60)
    c = costs(r)
    assert c is not None and not c["first_cut"] and not c["steady_cut"]
    assert c["to_first"] == {"collisions": 2, "virtual": 1, "robot_h": pytest.approx(4 * 60 * 0.5 / 3600)}
    steady = r["steady_at"]
    assert steady == 21  # trials 2-21: 18 of 20 at the goal, the first window of 90 %
    assert c["to_steady"]["collisions"] == 2 and c["to_steady"]["robot_h"] == pytest.approx(21 * 30 / 3600)
    assert c["run"] == {"collisions": 3, "virtual": 1, "robot_h": pytest.approx(25 * 30 / 3600)}
    never = costs(played("ppo", 0, "cccsvc"))
    assert never is not None and never["first_cut"] and never["steady_cut"]
    assert (
        never["to_first"]
        == never["to_steady"]
        == never["run"]
        == {
            "collisions": 4,
            "virtual": 1,
            "robot_h": pytest.approx(6 * 10 * 0.5 / 3600),
        }
    )
    assert costs(rec("ppo", "w", 0, None, 0.0, None)) is None  # a record that keeps no trial
    # per run, in compare.json's "runs" and the page's last table; a record without trials left out
    from trc.experiment.compare.summary import run_costs

    records = [r, played("ppo", 0, "c" * 30, budget=30), rec("sac", "w", 0, None, 0.0, None)]
    runs = run_costs(records)
    found = [(x["method"], x["first_success"], x["steady_at"]) for x in runs]
    assert found == [("biasing", 4, 21), ("ppo", None, None)]
    assert runs[0]["to_first"] == c["to_first"] and runs[1]["run"]["collisions"] == 30
    page = markdown(summarize(records[:2]), ["biasing", "ppo"], "t", runs=runs).splitlines()
    assert page[-2:] == [
        "| biasing | w | 0 | 4 | 21 | 2 / 2 / 3 | 1 / 1 / 1 | 0.033 / 0.175 / 0.208 |",
        "| ppo | w | 0 | never | never | 30 / 30 / 30 | 0 / 0 / 0 | 0.042 / 0.042 / 0.042 |",
    ]


def test_the_headline_medians_count_a_run_that_never_got_there_at_its_budget() -> None:
    """The aggregate's first success over all runs counts a run that never got there at its budget
    and is a lower bound where such runs reach the middle; beside it the median of those that got
    there, as before; and the costs' medians likewise."""
    records = [
        played("biasing", 0, "g" * 30),
        played("biasing", 1, "cg" + "g" * 28),
        played("ppo", 0, "c" * 40 + "g" + "g" * 59, budget=100),
        played("ppo", 1, "c" * 100),
        played("ppo", 2, "c" * 100),
    ]
    s = summarize(records)
    ppo = s["ppo"]
    assert ppo["first_success"] == 41.0  # of the one that got there: a never-run cannot lower it
    assert ppo["first_success_all"] == {"median": 100.0, "bound": True, "cut": 2, "runs": 3}
    assert ppo["collisions_to_steady"]["median"] == 100.0 and ppo["collisions_to_steady"]["bound"]
    assert s["biasing"]["first_success_all"] == {"median": 1.5, "bound": False, "cut": 0, "runs": 2}
    assert s["biasing"]["world_names"] == ["w"]
    found = ratios(records)["ppo"]["w"]
    # collisions to the first success: theirs 40, 100, 100 (two cut) over ours 0 and 1, each
    # counted as at least one: median 100 over median 1
    assert (
        found["collisions_to_first"]["ratio"] == pytest.approx(100.0)
        and found["collisions_to_first"]["theirs_bound"]
    )
    hours = found["robot_h_to_first"]
    assert hours["ratio"] == pytest.approx(100 / 1.5) and hours["theirs_bound"] and not hours["ours_bound"]
    text = markdown(s, ["biasing", "ppo"], "t", found_ratios=ratios(records))
    assert "| ppo | 1 (w) | 3 | 1/3 | >= 100.0 | 41.0 |" in text
    # virtual collisions per world: ours 2 before the first success of one run and 2 in all
    virtual = [played("biasing", 0, "vvg" + "g" * 27), played("biasing", 1, "g" * 30)]
    w = summarize(virtual)["biasing"]["worlds"]["w"]
    assert w["virtual_to_first"] == {"median": 1.0, "bound": False, "cut": 0, "runs": 2}
    assert w["virtual_to_steady"]["median"] == 1.0 and w["virtual_run"] == 1.0
    assert "| 1.0 / 1.0 |" in markdown(summarize(virtual), ["biasing"], "t")
    # and over the method's runs, and in the ratios (none counted as one): theirs 40, 40, 100
    # virtual collisions before the first success (one cut) over ours 2 and 0; the steady success at
    # trial 58 (18 of the 20 trials 39-58)
    assert summarize(virtual)["biasing"]["virtual_to_first"]["median"] == 1.0
    theirs = [played("ppo", k, "v" * 40 + "g" * 60, budget=100) for k in range(2)]
    theirs.append(played("ppo", 2, "v" * 100, budget=100))
    v = ratios(virtual + theirs)["ppo"]["w"]["virtual_to_first"]
    assert v["ratio"] == pytest.approx(40.0 / 1.5) and v["theirs_cut"] == 1 and not v["theirs_bound"]
    agg = markdown(summarize(virtual + theirs), ["biasing", "ppo"], "t", found_ratios=ratios(virtual + theirs))
    assert "| ppo | 1 (w) | 3 | 2/3 | 41.0 | 41.0 | 58.0 | 0.0 / 0.0 | 40.0 / 40.0 |" in agg


def test_the_ratios_are_the_medians_quotient_and_the_numpy_bootstrap_runs_for_unequal_sides() -> None:
    """The ratio is median(theirs) / median(ours) exactly; with unequal numbers of seeds the
    interval comes from the numpy bootstrap even where rliable is installed, seeded, holding the
    point, and wider for the sparser side."""
    est = ratio_interval([100.0, 200.0, 300.0, 400.0], [2.0, 3.0, 4.0])
    assert est["ratio"] == pytest.approx(250.0 / 3.0) and est["method"] == "numpy"
    assert est == ratio_interval([100.0, 200.0, 300.0, 400.0], [2.0, 3.0, 4.0])  # seeded
    assert est["low"] < est["ratio"] < est["high"]
    # by hand: the bootstrap medians of theirs lie in [100, 400], of ours in [2, 4]
    assert 25.0 <= est["low"] and est["high"] <= 200.0


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (
            ["--until-success", "--cap", "300", "--budget-factor", "20"],
            "compare: --budget-factor: runs until the",
        ),
        (["--until-success", "--cap", "5"], "compare: --cap: expected at least --trials (2) and at least 20"),
        (["--cap", "300"], "compare: --cap: the cap of --until-success, given without it"),
        (
            ["--trials", "200", "--budget-factor", "1000"],
            "compare: --trials x --budget-factor: expected at most 100,000 episodes a run, got 200 x 1000 = 200,000",
        ),
    ],
)
def test_flags_that_contradict_each_other_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], message: str
) -> None:
    argv = [
        "compare",
        "--world",
        str(WORLDS_DIR / "open.toml"),
        "--trials",
        "2",
        "--out",
        str(tmp_path / "c"),
    ]
    assert main([*argv, *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert not (tmp_path / "c").exists()


def test_only_methods_that_cannot_run_here_is_an_error_not_empty_tables(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util

    from trc.baselines import sb3

    with monkeypatch.context() as m:  # what it says where neither is installed
        m.setattr(importlib.util, "find_spec", lambda name, *a: None)
        reason = sb3.available()
    assert reason == 'stable_baselines3 and torch not installed (in trc\'s directory: pip install ".[baselines]")'
    monkeypatch.setattr(sb3, "available", lambda: reason)
    argv = [
        "compare",
        "--world",
        str(WORLDS_DIR / "open.toml"),
        "--methods",
        "ppo",
        "sac",
        "--out",
        str(tmp_path / "c"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == f"error: compare: ppo, ppo-x20, sac, sac-x20: {reason}\n"
    assert not (tmp_path / "c").exists()


def test_a_median_leaves_out_none_and_nan_wherever_they_stand() -> None:
    from trc.experiment.stats import median

    nan = float("nan")
    for values in ([1.0, nan, 3.0], [nan, 1.0, 3.0], [1.0, 3.0, nan], [None, 3.0, nan, 1.0]):
        assert median(values) == 2.0
    assert median([nan, None]) is None


def test_a_comparison_resumed_after_the_tuned_figures_changed_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A baseline's record keeps a digest of the hyperparameters its settings' name stood for; when
    the tuned figures change, the records are refused rather than mixed with runs of the new."""
    pytest.importorskip("stable_baselines3")
    from trc.baselines import hyperparams

    world = WORLDS_DIR / "open.toml"
    chosen = methods(["sac"], [1])
    doc = compare([world], tmp_path, seeds=1, trials=2, chosen=chosen, executor=LocalExecutor(1))
    (record,) = doc["records"]
    assert len(record["hyperparameters"]) == 16
    assert compare([world], tmp_path, seeds=1, trials=2, chosen=chosen, executor=LocalExecutor(1))["jobs_run"] == 0
    changed = {**hyperparams.TUNED_CHANGES["sac"], "gamma": 0.5 + hyperparams.TUNED_CHANGES["sac"]["gamma"] / 2}
    monkeypatch.setitem(hyperparams.TUNED_CHANGES, "sac", changed)
    with pytest.raises(ValueError, match="hyperparameters: the record has '[0-9a-f]{16}', this comparison '"):
        compare([world], tmp_path, seeds=1, trials=2, chosen=chosen, executor=LocalExecutor(1))


def test_a_map_method_s_records_keep_its_settings_and_a_baseline_names_the_paper_s_bias(tmp_path: Path) -> None:
    """A record keeps its bias's whole settings: a comparison with other map settings (``--map``),
    or a record made before they were kept (the map's defaults were others then), is refused; an
    RL baseline uses no bias and its records name the paper's, as they always did."""
    from trc.experiment.compare.methods import bias_of
    from trc.method.bias import BiasConfig
    from trc.method.map.biases import BIASES, bias_config

    assert bias_of(SB3Method("ppo"), RunOptions(bias=BIASES["map"])) == BiasConfig()
    assert bias_of(SB3Method("sac", residual=True, bias="fuzzy"), RunOptions(bias=BIASES["map"])) == BiasConfig()
    wide = bias_config("map", map_changes='{"corridor_m": 0.45}')  # residual SAC on the map: the comparison's map
    assert bias_of(SB3Method("sac", residual=True, bias="map"), RunOptions(bias=wide)) == wide
    world = WORLDS_DIR / "open.toml"
    chosen = methods(["bias-map"], [1])
    doc = compare([world], tmp_path, seeds=1, trials=1, chosen=chosen, executor=LocalExecutor(1))
    (record,) = doc["records"]
    assert record["bias"] == "map" and record["bias_settings"]["map"]["corridor_m"] == 0.3
    wider = RunOptions(bias=bias_config("map", map_changes='{"corridor_m": 0.45}'))
    with pytest.raises(ValueError, match="bias_settings: the record has"):
        compare([world], tmp_path, seeds=1, trials=1, chosen=chosen, executor=LocalExecutor(1), options=wider)
    (path,) = tmp_path.glob("records/bias-map/*/seed_0.json")
    kept = json.loads(path.read_text())
    del kept["bias_settings"]  # the record as one made before the settings were kept
    path.write_text(json.dumps(kept))
    with pytest.raises(ValueError, match="bias_settings: the record has 'unrecorded'"):
        compare([world], tmp_path, seeds=1, trials=1, chosen=chosen, executor=LocalExecutor(1))


def test_the_ratios_are_taken_against_the_map_bias_s_learner_where_it_ran() -> None:
    """Against ``biasing-map`` (the defaults) where the comparison has it, else against
    ``biasing`` (the paper's bias); the page names which."""
    from trc.experiment.compare.summary import ours_of

    assert ours_of(r["method"] for r in RECORDS) == "biasing"
    mapped = [{**r, "method": "biasing-map"} for r in RECORDS if r["method"] == "biasing"]
    both = RECORDS + mapped
    assert ours_of(r["method"] for r in both) == "biasing-map"
    found = ratios(both)
    assert "biasing-map" not in found and set(found) == {"biasing", "ppo"}
    assert found["biasing"]["a"]["first_success"]["ratio"] == pytest.approx(1.0)  # the same runs
    assert ratios(both, "biasing")["ppo"] == ratios(RECORDS)["ppo"]
    text = markdown(summarize(both), ["biasing-map", "biasing", "ppo"], "t", found_ratios=found)
    assert "Theirs / biasing-map's, per world" in text
    assert "Theirs / biasing's, per world" in markdown(summarize(RECORDS), ["biasing"], "t", found_ratios=ratios(RECORDS))
