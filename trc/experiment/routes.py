"""Hand-made routes, to see what the trainer's reward prefers (``experiments/routes.py``).

A route is a list of waypoints followed by pure pursuit (turn rate = the angle to the next
waypoint, clipped to the robot's limit) and then the goal. It runs through the same trial
loop, estimator and trainer as the learner, so its R (eq. 14) compares with the learner's and
the bias component's.
"""

from __future__ import annotations

from hal import RobotSpec, World
from trc.method.controller import BiasController
from trc.method.geometry import goal_angle, goal_distance
from trc.method.observation import Observation
from trc.method.trainer import Outcome, f2_goal


class BiasTerms(BiasController):
    """The bias component alone, summing the f2 part of R (eq. 5) over the trial."""

    def begin(self, obs: Observation) -> None:
        super().begin(obs)
        self.f2 = 0.0

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        self.f2 += f2_goal(obs.theta)


class Pursuit(BiasTerms):
    """Pure pursuit through waypoints, then to the goal, summing f2 as ``BiasTerms`` does."""

    def __init__(
        self,
        waypoints: list[tuple[float, float]],
        world: World,
        reach_m: float = 0.4,
        max_turn_rate_rps: float = RobotSpec.max_turn_rate_rps,
    ) -> None:
        super().__init__()
        self.targets = [*waypoints, world.goal]
        self.reach_m = reach_m
        self.limit = max_turn_rate_rps  # the robot's limit, from its spec by default [rad/s]
        self.next = 0

    def begin(self, obs: Observation) -> None:
        super().begin(obs)
        self.next = 0

    def act(self, obs: Observation) -> float:
        last = len(self.targets) - 1
        while self.next < last and goal_distance(obs.pose, self.targets[self.next]) < self.reach_m:
            self.next += 1
        angle = goal_angle(obs.pose, self.targets[self.next])
        return max(-self.limit, min(self.limit, angle))


def parse_route(text: str) -> list[tuple[float, float]]:
    """Waypoints from ``'x,y x,y ...'`` [m]."""
    try:
        points = [tuple(float(v) for v in pair.split(",")) for pair in text.split()]
    except ValueError:
        points = []
    if not points or any(len(p) != 2 for p in points):
        raise ValueError(f"route {text!r}: expected waypoints as 'x,y x,y ...' in metres")
    return [(p[0], p[1]) for p in points]
