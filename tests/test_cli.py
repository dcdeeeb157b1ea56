"""The command line, as scripts use it: ``--json`` objects on stdout, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hal import WORLDS_DIR, SimConfig
from trc.cli import main

OPEN = str(WORLDS_DIR / "open.toml")


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> object:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_sense_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "sense", "--world", OPEN, "--pose", "1.5", "4", "180")
    assert set(out) == {"sonars", "regions", "bumpers", "collision"}
    assert len(out["sonars"]) == 15 and set(out["sonars"][0]) == {"name", "region", "range_m"}
    assert list(out["regions"]) == ["right_corner", "right", "front", "left", "left_corner"]
    assert out["regions"]["front"] == pytest.approx(1.2, abs=0.02)
    assert out["collision"] is False and not any(out["bumpers"].values())


def test_drive_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(
        capsys, "drive", "--world", OPEN, "--pose", "1", "2", "0", "--turn-rate", "0", "--seconds", "5"
    )
    assert set(out) >= {"truth", "odometry", "collided", "time_s"}
    assert out["truth"]["x"] == pytest.approx(2.5, abs=0.05)
    assert out["odometry"]["x"] == pytest.approx(out["truth"]["x"], abs=0.03)
    assert out["time_s"] == pytest.approx(5.0) and out["collided"] is False


def test_drive_into_a_wall_reports_collision(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "drive", "--world", OPEN, "--pose", "1", "4", "180", "--seconds", "4")
    assert out["collided"] is True


def test_default_world_is_paper(capsys: pytest.CaptureFixture[str]) -> None:
    """Without --world, the readings are paper.toml's: 1.4 m before its box, with its lower
    cylinder ahead on the left, the robot sees both; in open.toml's empty arena, nothing."""
    pose = ("--pose", "3.6", "4.0", "30")
    default = run_json(capsys, "sense", *pose)
    paper = run_json(capsys, "sense", *pose, "--world", str(WORLDS_DIR / "paper.toml"))
    other = run_json(capsys, "sense", *pose, "--world", OPEN)
    assert default == paper and default != other
    assert min(default["regions"].values()) < 2.0 == min(other["regions"].values())
    assert default["collision"] is False


def test_show_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "w.png"
    assert main(["show", "--world", OPEN, "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(["show", "--world", OPEN, "--out", str(tmp_path / "s.png"), "--sonar", "specular"]) == 2
    err = capsys.readouterr().err  # the rays as cast do not depend on the sonar: one line says where
    assert err.startswith("error: --sonar: trc show draws the rays as cast") and "trc sense --out" in err
    assert err.count("\n") == 1 and not (tmp_path / "s.png").exists()


def test_show_shortest_draws_every_grown_obstacle(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Walls from the arena's edge merge with the outside of the free space; their grown outlines
    are drawn all the same. A pose with no path says so, on stdout and in the legend."""
    from hal import load_world
    from trc.experiment.run import figures as plotting

    drawn = []
    monkeypatch.setattr(plotting, "save_figure", lambda fig, out: drawn.append(fig) or Path(out))
    world = str(WORLDS_DIR / "suite" / "suite_02_wall_gap.toml")  # two walls, each from an edge
    assert main(["show", "--world", world, "--shortest", "--out", str(tmp_path / "a.png")]) == 0
    assert "no collision-free path" not in capsys.readouterr().out
    ax = drawn[0].axes[0]
    dotted = [p for p in ax.patches if p.get_linestyle() == ":"]
    assert len(dotted) == 1 + len(load_world(world).obstacles)  # the shrunk arena and each grown wall
    assert ax.get_title() == "suite_02_wall_gap: robot at home, sonar cones as cast"
    argv = [
        "show",
        "--world",
        world,
        "--shortest",
        "--pose",
        "0.3",
        "4",
        "90",
        "--out",
        str(tmp_path / "b.png"),
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1:] == ["no collision-free path from (0.3, 4) to the goal: none drawn"]
    ax = drawn[1].axes[0]
    assert "robot at home" not in ax.get_title() and "(0.3 m, 4 m, 90 deg)" in ax.get_title()
    assert "no collision-free path to the goal from here" in [
        t.get_text() for t in ax.get_legend().get_texts()
    ]


def test_bench_sim_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "bench", "sim", "--periods", "3", "--rounds", "1")
    assert (
        out["physics_steps_per_period"] == round(0.5 * SimConfig().physics_hz)
        and out["rays_per_period"] == 75
    )
    assert out["backend_periods_per_s"] > 0 and out["bare_periods_per_s"] > 0
    assert out["ratio"] == pytest.approx(out["backend_periods_per_s"] / out["bare_periods_per_s"], rel=1e-12)


def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text((WORLDS_DIR / "open.toml").read_text().replace("size = [10.0, 8.0]", "size = [1.0]"))
    assert main(["sense", "--world", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: bad.toml: arena.size: expected 2 positive numbers") and err.count("\n") == 1


def test_train_then_evaluate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    summary = run_json(capsys, "train", "--world", OPEN, "--trials", "2", "--out", str(out))
    assert summary["trials"] == 2 and (out / "trials.csv").exists()
    for name in ("trajectory", "learning", "starts"):
        assert Path(summary["figures"][name]).read_bytes()[:4] == b"\x89PNG"
    records = run_json(capsys, "evaluate", str(out))
    assert [r["start"] for r in records] == ["home", "start0", "start1"]
    assert {"outcome", "steps", "path_length_m", "total_reinforcement"} <= set(records[0])


def test_train_with_a_learner_variant_and_resume(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    variant = '{"exploration": "correlated", "anneal": "success"}'
    base = ["train", "--world", OPEN, "--out", str(out), "--no-figures", "--learner", variant]
    run_json(capsys, *base, "--trials", "1")
    meta = json.loads((out / "learner.json").read_text())
    assert meta["learner"]["exploration"] == "correlated" and meta["learner"]["anneal"] == "success"
    assert run_json(capsys, *base, "--trials", "2", "--resume")["trials"] == 2
    # without --learner the run goes on with its own; with another, it is refused in one line
    again = ["train", "--world", OPEN, "--out", str(out), "--no-figures", "--trials", "3", "--resume"]
    assert run_json(capsys, *again)["trials"] == 3
    assert json.loads((out / "learner.json").read_text())["learner"]["exploration"] == "correlated"
    assert main([*again[:-2], "4", "--resume", "--learner", '{"exploration": "field"}']) == 2
    err = capsys.readouterr().err
    assert "learner.json: learner: the run has" in err and err.count("\n") == 1
    assert main(["train", "--learner", '{"rho": 1.5}', "--out", str(tmp_path / "other")]) == 2
    err = capsys.readouterr().err
    assert err == "error: --learner: LearnerConfig.rho: expected in [0, 1), got 1.5\n"
    paper = tmp_path / "paper"
    run_json(
        capsys,
        "train",
        "--world",
        OPEN,
        "--out",
        str(paper),
        "--no-figures",
        "--learner",
        "paper",
        "--trials",
        "1",
    )
    meta = json.loads((paper / "learner.json").read_text())["learner"]
    assert meta["exploration"] == "step" and meta["depth_scale_m"] == 2.0 and meta["beta_r"] == 0.05


def test_train_and_evaluate_with_noise(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    base = ["train", "--world", OPEN, "--out", str(out), "--no-figures", "--noise", "realistic"]
    run_json(capsys, *base, "--noise-seed", "9", "--trials", "1")
    meta = json.loads((out / "learner.json").read_text())
    assert (meta["noise"], meta["noise_seed"]) == ("realistic", 9)
    assert main([*base, "--trials", "2", "--resume"]) == 2  # the noise seed would be the run's seed, 0
    err = capsys.readouterr().err
    assert err.endswith("learner.json: noise_seed: the run has 9, resumed with 0\n") and err.count("\n") == 1
    own = run_json(capsys, "evaluate", str(out))  # the run's noise by default
    assert own == run_json(capsys, "evaluate", str(out), "--noise", "realistic", "--noise-seed", "9")
    clean = run_json(capsys, "evaluate", str(out), "--noise", "none")
    assert [r["total_reinforcement"] for r in own] != [r["total_reinforcement"] for r in clean]


def test_the_command_line_imports_no_heavy_library_until_a_command_needs_it() -> None:
    """Building the parser (every command's --help, every error in the arguments) imports neither
    the EKF's filterpy (and scipy.stats with it), nor PyBullet, torch, shapely or matplotlib: each
    is imported by the command that uses it, when it runs."""
    import subprocess
    import sys

    code = (
        "import sys; from trc.cli import build_parser; build_parser(); "
        "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))"
    )
    loaded = set(
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout.split()
    )
    assert "trc" in loaded
    assert not loaded & {
        "filterpy",
        "scipy",
        "pybullet",
        "torch",
        "shapely",
        "matplotlib",
        "networkx",
        "gymnasium",
    }


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["train", "--trials", "1000000000"],
            "--trials: expected an integer from 1 to 100,000 (trials), got 1000000000",
        ),
        (
            ["worlds", "generate", "--count", "5000", "--out", "x"],
            "--count: expected an integer from 1 to 1,000",
        ),
        (
            ["drive", "--seconds", "1e9"],
            "--seconds: expected a finite number of seconds > 0 and at most 604,800, got 1000000000.0",
        ),
        (["bench", "sim", "--periods", "0"], "--periods: expected an integer from 1 to 1,000,000"),
        (
            ["benchmark", "--worlds", "suite", "--seeds", "5000"],
            "--seeds: expected an integer from 1 to 1,000",
        ),
        (
            ["compare", "--world", "paper", "--budget-factor", "1", "5000"],
            "--budget-factor: expected an integer",
        ),
        (["reproduce", "--workers", "0"], "--workers: expected an integer from 1 to 1,024"),
    ],
)
def test_an_amount_of_work_beyond_the_limits_is_one_line_at_once(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)  # nothing is written anywhere
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []
