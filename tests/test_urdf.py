"""The URDF: up to date with its generator, and the spec read from it."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

from hal import DEFAULT_URDF, REGIONS, Command, RobotSpec, SpecError

GENERATOR = Path(__file__).resolve().parent.parent / "urdf" / "make_trc_urdf.py"


def load_generator():
    spec = importlib.util.spec_from_file_location("make_trc_urdf", GENERATOR)
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_trc_urdf"] = module
    spec.loader.exec_module(module)
    return module


def test_committed_urdf_is_the_generators_output() -> None:
    assert DEFAULT_URDF.read_text() == load_generator().make_urdf(3)


def test_spec_from_urdf() -> None:
    spec = RobotSpec.from_urdf()
    assert spec.wheel_radius_m == pytest.approx(0.075)
    assert spec.wheel_base_m == pytest.approx(0.50)
    assert spec.n_sonars == 15
    assert [s.region for s in spec.sonars] == [r for r in REGIONS for _ in range(3)]
    yaws = [s.yaw for s in spec.sonars]
    assert yaws == sorted(yaws) and -math.pi / 2 < yaws[0] and yaws[-1] < math.pi / 2
    for s in spec.sonars:  # on the body's perimeter, front half
        assert max(abs(s.x), abs(s.y)) == pytest.approx(0.30, abs=1e-6) and s.x >= 0
    assert [b.region for b in spec.bumpers] == list(REGIONS)
    assert spec.max_turn_rate_rps == pytest.approx(math.pi / 9)
    assert spec.control_period_s == 0.5


def test_other_sonar_counts(tmp_path: Path) -> None:
    path = tmp_path / "trc5.urdf"
    path.write_text(load_generator().make_urdf(5))
    spec = RobotSpec.from_urdf(path)
    assert spec.n_sonars == 25
    assert sum(s.region == "front" for s in spec.sonars) == 5


def test_clamp_to_limits() -> None:
    spec = RobotSpec.from_urdf()
    c = spec.clamp(Command(2.0, -1.0))
    assert c.speed == spec.max_speed_mps
    assert -math.pi / 9 <= c.turn_rate <= -math.pi / 9 + spec.turn_rate_resolution_rps  # inside, on the grid
    assert spec.clamp(Command(0.3, 0.1)) == Command(0.3, 0.1)
    q = spec.clamp(Command(0.12345, -0.123456))  # quantized as the CAN protocol carries it
    assert q == Command(123 * 0.001, -1235 * 1e-4)
    with pytest.raises(ValueError, match="finite"):
        Command(float("nan"), 0.0)


def test_bad_urdf(tmp_path: Path) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(DEFAULT_URDF.read_text().replace("sonar_front_1", "sonar_middle_1"))
    with pytest.raises(SpecError, match=r"bad.urdf: link 'sonar_middle_1': expected a region"):
        RobotSpec.from_urdf(path)
    with pytest.raises(ValueError, match="control_period_s: expected > 0"):
        RobotSpec.from_urdf(control_period_s=0.0)
