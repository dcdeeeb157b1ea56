"""Every shipped URDF and world loads and steps without a PyBullet warning (menagerie style)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from hal import DEFAULT_URDF, WORLDS_DIR, Command, RobotSpec
from hal.sim import SimRobot

URDFS = sorted(DEFAULT_URDF.parent.glob("*.urdf"))
WORLDS = sorted(WORLDS_DIR.glob("*.toml"))


def run_quietly(capfd: pytest.CaptureFixture[str], urdf: Path, world: Path) -> tuple[str, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with SimRobot(world, spec=RobotSpec.from_urdf(urdf)) as robot:
            for command in (Command(0.3, 0.0), Command(0.3, 0.3), Command(-0.2, -0.3)):
                for _ in range(4):
                    robot.step(command)
    out, err = capfd.readouterr()
    return out + err, [str(w.message) for w in caught]


@pytest.mark.parametrize("world", WORLDS, ids=lambda p: p.stem)
@pytest.mark.parametrize("urdf", URDFS, ids=lambda p: p.stem)
def test_loads_and_steps_without_warnings(capfd: pytest.CaptureFixture[str], urdf: Path, world: Path) -> None:
    output, caught = run_quietly(capfd, urdf, world)
    assert "warning" not in output.lower(), output
    assert caught == []


def test_the_check_sees_a_missing_inertia(capfd: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = DEFAULT_URDF.read_text()
    start = text.index("<inertial>", text.index('<link name="front_caster">'))
    end = text.index("</inertial>", start) + len("</inertial>")
    bad = tmp_path / "no_inertia.urdf"
    bad.write_text(text[:start] + text[end:])
    output, caught = run_quietly(capfd, bad, WORLDS[0])
    assert caught or "warning" in output.lower()
