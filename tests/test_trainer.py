"""The trainer: each branch of eqs. 4 and 5 with the values the equations give."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trc.method.trainer import (
    DEFAULT_TRAINER,
    Outcome,
    TrainerConfig,
    f1_obstacles,
    f2_goal,
    outcome,
    reinforcement,
    total_reinforcement,
)

CFG = DEFAULT_TRAINER


def test_f1_collision() -> None:
    assert f1_obstacles(np.full(5, 2.0), collided=True) == -3.0


def test_f1_close_is_minus_dn_over_the_nearest_normalized_depth() -> None:
    depths = np.array([2.0, 0.4, 1.0, 2.0, 0.45])
    # D'_min = 0.4 / 2.0 = 0.2 -> -0.075 / 0.2
    assert f1_obstacles(depths, collided=False) == pytest.approx(-0.375)


def test_f1_close_is_capped_at_the_collision_penalty() -> None:
    assert f1_obstacles(np.array([2.0, 2.0, 0.01, 2.0, 2.0]), collided=False) == -3.0


def test_f1_otherwise_zero() -> None:
    assert f1_obstacles(np.array([0.5, 1.0, 2.0, 2.0, 0.6]), collided=False) == 0.0  # 0.5 is not below


def test_f2_inside_and_beyond_theta() -> None:
    theta_max = CFG.theta_max_rad
    assert f2_goal(0.0) == 0.0
    assert f2_goal(math.radians(60)) == pytest.approx(-0.5)
    assert f2_goal(-math.radians(90)) == pytest.approx(-0.75)
    assert f2_goal(theta_max) == pytest.approx(-1.0)
    assert f2_goal(theta_max + 1e-6) == -3.0
    assert f2_goal(-math.pi) == -3.0


def test_r_is_the_sum() -> None:
    depths = np.array([2.0, 0.4, 1.0, 2.0, 2.0])
    assert reinforcement(depths, False, math.radians(60)) == pytest.approx(-0.375 - 0.5)
    assert reinforcement(depths, True, math.radians(150)) == pytest.approx(-6.0)


def test_total_reinforcement_eq14() -> None:
    assert total_reinforcement([-0.5, -0.5, -0.2]) == pytest.approx(-1.2)


def test_outcomes_and_their_order() -> None:
    assert outcome(False, 0.1, 3.0, 0.4, 5) is Outcome.RUNNING
    assert outcome(False, 0.1, 0.39, 0.4, 5) is Outcome.GOAL
    assert outcome(True, 0.1, 0.39, 0.4, 5) is Outcome.COLLISION
    assert outcome(False, 2.5, 3.0, 0.4, 5) is Outcome.VIRTUAL_COLLISION
    assert outcome(False, 0.1, 3.0, 0.4, CFG.max_steps) is Outcome.STEP_LIMIT
    assert all(o.terminal for o in Outcome if o is not Outcome.RUNNING)


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="theta_max_rad"):
        TrainerConfig(theta_max_rad=4.0)
    with pytest.raises(ValueError, match="d_n: expected > 0"):
        TrainerConfig(d_n=0.0)


def test_the_method_s_limits_are_checked_against_the_robot_s() -> None:
    """The trainer's sonar time-out and the bias's and the learner's turn-rate limits are the
    robot's figures: other values are refused where the robot is known."""
    import dataclasses
    import math

    from hal import RobotSpec
    from trc.method.agent import check_limits
    from trc.method.bias import BiasConfig
    from trc.method.learner.config import LearnerConfig

    spec = RobotSpec.from_urdf()
    check_limits(spec, TrainerConfig(), BiasConfig(), LearnerConfig())  # the defaults are the robot's
    with pytest.raises(
        ValueError, match="TrainerConfig.max_range_m: expected the robot's sonar time-out, 2 m"
    ):
        check_limits(spec, TrainerConfig(max_range_m=3.0))
    with pytest.raises(ValueError, match="BiasConfig.max_turn_rate_rps: expected at most the robot's"):
        check_limits(spec, bias=BiasConfig(max_turn_rate_rps=math.pi / 4))
    with pytest.raises(ValueError, match="LearnerConfig.max_turn_rate_rps: expected at most the robot's"):
        check_limits(spec, learner=LearnerConfig(max_turn_rate_rps=1.0))
    slower = dataclasses.replace(spec, max_turn_rate_rps=0.2)
    with pytest.raises(ValueError, match="LearnerConfig.max_turn_rate_rps"):
        check_limits(slower, learner=LearnerConfig())
