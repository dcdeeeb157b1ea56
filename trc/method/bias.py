"""The bias component (the paper's section 2, Figure 2, eqs. 1-2).

Two fuzzy behaviours propose activations of the output sets L, F, R over the turn rate; a
blender mixes them, alpha_f = d_g alpha_g + d_a alpha_a (eq. 2), and a centroid defuzzifier
makes a crisp turn rate. The inputs are only what the robot senses and estimates: the five
region depths D_j (eq. 1) and the angle theta from the heading to the goal.

Membership functions (break points in ``BiasConfig``):

- depth: ``near`` is 1 up to 0.3 m and falls linearly to 0 at 1.4 m; ``far = 1 - near``
  (``docs/bias.md`` on the choice).
- goal angle theta (positive when the goal is to the left): ``left`` rises linearly from 0 at
  0 deg to 1 at +45 deg, ``right`` the mirror image, ``front = 1 - left - right`` (a triangle
  on [-45, 45] deg). The three form a partition of unity.
- output: L, F, R are singletons at +pi/9, 0 and -pi/9 rad/s, so the centroid of the blended
  activations is sum_k alpha_f,k y_k / sum_k alpha_f,k (after the decision below).

Inference: a rule fires with the product of its antecedents' memberships, so the 32 obstacle
rules' firings sum to one; a behaviour's activation of an output set is the sum of the firings
of the rules that name it.

The open points, decided:

- "All regions far" outputs nothing (zero activation): with F at weight 0.9 it would drown goal
  following, and the robot would drive head-on into the first obstacle.
- "Only the corner regions near" outputs F (drive along the wall), which keeps the robot from
  turning away from a wall into the arena's edge.
- Otherwise the robot turns away from the side under more pressure (a near side region weighs
  2, a near corner 1). With the front far and both sides equally pressed it drives on (a
  corridor); with the front near and the sides equal it names both L and R.
- An obstacle ahead gets a decided turn (``BiasConfig.tie_break = "open"``, ``FreerSide``):
  where the front region is near at all and the blended activations name both L and R, the set
  that turns towards the less free side is dropped before the centroid. The freer side is the
  one under less pressure in the table's own terms (left 2 near(D_4) + near(D_5), right
  2 near(D_2) + near(D_1)); where the pressures are equal (as when nothing is near on either
  side) the one with the larger sum of side and corner depths; where those are equal too, the
  left. Once the robot turns that way the obstacle moves into the regions on the other side,
  which keeps the turn going, so the choice holds without memory. Read literally, the paper's
  centroid (``"centroid"``) averages the two: with the front near and the sides equal L and R
  cancel and goal following adds F, so the robot drives into a post, a wall or a U on the
  straight line to the goal; and where two rules pull to opposite sides the turn is too weak
  to clear a wall.

  The measurements behind the choice (against five other decisions, on a development suite)
  are in ``docs/bias.md``.

A controller asks the bias component through the ``Bias`` protocol (``FuzzyBias`` is the paper's);
``BiasConfig.map`` names a bias that steers these rules by the robot's own map instead
(``trc.method.map``), which this module knows only through ``MapSettings``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np
import numpy.typing as npt

from hal import RobotSpec
from trc.method.observation import Array, Observation

OUTPUTS = ("L", "F", "R")  # output fuzzy sets, turn left / go straight / turn right

# The obstacle avoidance behaviour's 32 rules, one per line: the depth set of each region
# (n = near, f = far), right corner to left corner, then the output sets the rule names.
OBSTACLE_RULES = """
#   RC R  F  L  LC  -> output
    f  f  f  f  f   -
    f  f  f  f  n   F
    f  f  f  n  f   R
    f  f  f  n  n   R
    f  f  n  f  f   L R
    f  f  n  f  n   R
    f  f  n  n  f   R
    f  f  n  n  n   R
    f  n  f  f  f   L
    f  n  f  f  n   L
    f  n  f  n  f   F
    f  n  f  n  n   R
    f  n  n  f  f   L
    f  n  n  f  n   L
    f  n  n  n  f   L R
    f  n  n  n  n   R
    n  f  f  f  f   F
    n  f  f  f  n   F
    n  f  f  n  f   R
    n  f  f  n  n   R
    n  f  n  f  f   L
    n  f  n  f  n   L R
    n  f  n  n  f   R
    n  f  n  n  n   R
    n  n  f  f  f   L
    n  n  f  f  n   L
    n  n  f  n  f   L
    n  n  f  n  n   F
    n  n  n  f  f   L
    n  n  n  f  n   L
    n  n  n  n  f   L
    n  n  n  n  n   L R
"""

# The goal following behaviour's 3 rules: goal angle set -> output set.
GOAL_RULES = {"left": "L", "front": "F", "right": "R"}


def parse_rules(text: str) -> tuple[npt.NDArray[np.int64], Array]:
    """The rule table as arrays.

    Returns:
        antecedents: (n_rules, 5) 1 where the rule wants the region near, 0 for far.
        consequents: (n_rules, 3) 1 where the rule names the output set L, F, R.
    """
    antecedents, consequents = [], []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split()
        sets, outs = fields[:5], fields[5:]
        if len(sets) != 5 or any(s not in "nf" for s in sets) or not outs:
            raise ValueError(f"rule table: expected 5 of n/f and an output, got {line!r}")
        antecedents.append([1 if s == "n" else 0 for s in sets])
        row = [0.0, 0.0, 0.0]
        for out in outs:
            if out != "-":
                row[OUTPUTS.index(out)] = 1.0
        consequents.append(row)
    return np.array(antecedents, dtype=np.int64), np.array(consequents)


RULE_ANTECEDENTS, RULE_CONSEQUENTS = parse_rules(OBSTACLE_RULES)


TIE_BREAKS = ("open", "centroid")  # BiasConfig.tie_break: the names of TIE_BREAK_CLASSES


class Bias(Protocol):
    """The bias component as the controllers use it: ``begin`` at a trial's first observation,
    ``observe`` at each later one, asked or not; called with an observation, a turn rate [rad/s]."""

    def begin(self, obs: Observation) -> None: ...

    def observe(self, obs: Observation) -> None: ...

    def __call__(self, obs: Observation) -> float: ...


@runtime_checkable
class MapSettings(Protocol):
    """What ``BiasConfig.map`` holds: the settings of a bias that steers the fuzzy rules by a map
    (``trc.method.map.bias.MapConfig``), which make that bias for a robot and a task."""

    def make_bias(
        self, cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
    ) -> Bias: ...


T = TypeVar("T")
# the class of ``reads_recorded_map``, and what a run recorded before a field existed had of it
_recorded_map: list[tuple[Callable[..., Any], dict[str, Any]]] = []


def reads_recorded_map(unrecorded: dict[str, Any]) -> Callable[[type[T]], type[T]]:
    """Class decorator: the class is what a ``BiasConfig.map`` given as a run's metadata holds it
    (a dict of fields) is read into, a field the record lacks taken from ``unrecorded`` before the
    class's default (``trc.method.map.bias.MapConfig`` registers itself, as ``trc.envs`` registers
    its environment with Gymnasium)."""

    def register(settings: type[T]) -> type[T]:
        _recorded_map[:] = [(settings, dict(unrecorded))]
        return settings

    return register


@dataclass(frozen=True)
class BiasConfig:
    """Parameters of the bias component."""

    near_full_m: float = 0.3  # depth below which "near" is fully true [m]
    near_zero_m: float = 1.4  # depth from which "near" is false (and "far" true) [m]
    goal_full_rad: float = math.radians(45.0)  # |theta| at which left / right are fully true [rad]
    d_a: float = 0.9  # desirability of obstacle avoidance d_a (eq. 2)
    d_g: float = 0.1  # desirability of goal following d_g (eq. 2)
    max_turn_rate_rps: float = math.pi / 9  # the singletons L and R sit at +- this [rad/s]
    tie_break: str = "open"  # L and R both active with the front near: "open" or "centroid" (``decide``)
    # the goal input θ towards a waypoint on the robot's own map: a ``MapSettings``
    # (``trc.method.map.bias.MapConfig``; typed ``Any``, as its readers take it for that class);
    # None: towards the goal itself, the paper's bias
    map: Any = None

    def __post_init__(self) -> None:
        if isinstance(self.map, dict):  # as a run's metadata holds it
            if not _recorded_map:
                raise ValueError("BiasConfig.map: a recorded map, but no map's settings to read it into")
            try:
                settings, unrecorded = _recorded_map[0]
                object.__setattr__(self, "map", settings(**{**unrecorded, **self.map}))
            except TypeError as exc:
                raise ValueError(f"BiasConfig.map: {exc}") from None
        elif self.map is not None and not isinstance(self.map, MapSettings):
            raise ValueError(f"BiasConfig.map: expected the map's settings or none, got {self.map!r}")
        if self.tie_break not in TIE_BREAKS:
            raise ValueError(
                f"BiasConfig.tie_break: expected one of {', '.join(TIE_BREAKS)}, got {self.tie_break!r}"
            )
        if not 0 <= self.near_full_m < self.near_zero_m:
            raise ValueError(
                f"BiasConfig: expected 0 <= near_full_m < near_zero_m, got {self.near_full_m}, "
                f"{self.near_zero_m}"
            )
        if not self.goal_full_rad > 0:
            raise ValueError(f"BiasConfig.goal_full_rad: expected > 0, got {self.goal_full_rad}")
        if not (self.d_a >= 0 and self.d_g > 0):
            raise ValueError(f"BiasConfig: expected d_a >= 0 and d_g > 0, got {self.d_a}, {self.d_g}")

    @property
    def singletons(self) -> Array:
        """(3,) turn rates of L, F, R [rad/s]."""
        return np.array([self.max_turn_rate_rps, 0.0, -self.max_turn_rate_rps])


DEFAULT_BIAS = BiasConfig()


def near_membership(depths: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """Degree to which each depth [m] is "near": 1 below near_full_m, 0 from near_zero_m."""
    return np.asarray(
        np.interp(np.asarray(depths, dtype=np.float64), (cfg.near_full_m, cfg.near_zero_m), (1.0, 0.0))
    )


def goal_memberships(theta: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """(..., 3) memberships of theta [rad] in left, front, right."""
    t = np.asarray(theta, dtype=np.float64)
    left = np.clip(t / cfg.goal_full_rad, 0.0, 1.0)
    right = np.clip(-t / cfg.goal_full_rad, 0.0, 1.0)
    return np.stack([left, 1.0 - left - right, right], axis=-1)


_RULE_NEAR = RULE_ANTECEDENTS.astype(bool)  # (32, 5)


def rule_firing(near: Array) -> Array:
    """(..., 32) firing of each obstacle rule from (..., 5) near memberships: the product of
    its antecedents' memberships (near, or far = 1 - near)."""
    return np.where(_RULE_NEAR, near[..., None, :], 1.0 - near[..., None, :]).prod(axis=-1)  # type: ignore[no-any-return]


def obstacle_activation(depths: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """(..., 3) activations alpha_a of L, F, R by the 32 obstacle rules, from (..., 5) depths."""
    return rule_firing(near_membership(depths, cfg)) @ RULE_CONSEQUENTS  # type: ignore[no-any-return]


def blend(alpha_a: Array, alpha_g: Array, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """alpha_f = d_g alpha_g + d_a alpha_a (eq. 2)."""
    return cfg.d_g * alpha_g + cfg.d_a * alpha_a


def freer_side(near: Array, depths: npt.ArrayLike) -> Array:
    """(...) +1 where the left is the freer side, -1 where the right is.

    Freer by the rule table's own pressure (a near side region weighs 2, a near corner 1: left
    2 near(D_4) + near(D_5), right 2 near(D_2) + near(D_1)); where the pressures are equal, by
    the larger sum of side and corner depths; where those are equal too, the left.
    """
    d = np.asarray(depths, dtype=np.float64)
    left = 2.0 * near[..., 3] + near[..., 4]
    right = 2.0 * near[..., 1] + near[..., 0]
    room = (d[..., 3] + d[..., 4]) - (d[..., 0] + d[..., 1])
    return np.where(left < right, 1.0, np.where(left > right, -1.0, np.where(room >= 0, 1.0, -1.0)))  # type: ignore[no-any-return]


class TieBreak(Protocol):
    """What the defuzzifier does where L and R are both active (``BiasConfig.tie_break``)."""

    def decide(self, alpha_f: Array, near: Array, depths: npt.ArrayLike) -> Array:
        """(..., 3) alpha_f as the centroid is to weigh it, from (..., 5) near memberships."""

    def decide_one(self, a_l: float, a_r: float, near: Array, depths: Array) -> tuple[float, float]:
        """``decide`` for one situation with L and R both active, in plain floats."""


class Centroid:
    """The paper's centroid read literally: L and R are averaged."""

    def decide(self, alpha_f: Array, near: Array, depths: npt.ArrayLike) -> Array:
        return alpha_f

    def decide_one(self, a_l: float, a_r: float, near: Array, depths: Array) -> tuple[float, float]:
        return a_l, a_r


class FreerSide:
    """Where the front region is near and both L and R are active, the set that turns towards
    the less free side (``freer_side``) is dropped."""

    def decide(self, alpha_f: Array, near: Array, depths: npt.ArrayLike) -> Array:
        both = (near[..., 2] > 0) & (alpha_f[..., 0] > 0) & (alpha_f[..., 2] > 0)
        left = freer_side(near, depths) > 0
        out = np.array(alpha_f, dtype=np.float64, copy=True)
        out[..., 2] = np.where(both & left, 0.0, out[..., 2])
        out[..., 0] = np.where(both & ~left, 0.0, out[..., 0])
        return out

    def decide_one(self, a_l: float, a_r: float, near: Array, depths: Array) -> tuple[float, float]:
        if not near[2] > 0:
            return a_l, a_r
        n = near.tolist()
        left, right = 2.0 * n[3] + n[4], 2.0 * n[1] + n[0]
        if left == right:
            d = depths.tolist()
            left, right = -(d[3] + d[4]), -(d[0] + d[1])  # more room, less pressure
            return (a_l, 0.0) if left <= right else (0.0, a_r)
        return (a_l, 0.0) if left < right else (0.0, a_r)


TIE_BREAK_CLASSES: dict[str, TieBreak] = {"open": FreerSide(), "centroid": Centroid()}


def decide(alpha_f: Array, depths: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """(..., 3) alpha_f after ``cfg.tie_break``'s decision between L and R."""
    return TIE_BREAK_CLASSES[cfg.tie_break].decide(alpha_f, near_membership(depths, cfg), depths)


def defuzzify(alpha_f: Array, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """Centroid of the singletons L, F, R weighted by alpha_f (..., 3) -> turn rate [rad/s]."""
    return (alpha_f @ cfg.singletons) / alpha_f.sum(axis=-1)  # type: ignore[no-any-return]


def bias_turn_rate(depths: Array | float, theta: Array | float, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """The bias component's crisp turn rate [rad/s], vectorized: eqs. 1-2 and the centroid.

    ``defuzzify(decide(blend(obstacle_activation(D), goal_memberships(theta)), D))``, with the
    memberships computed once. One situation ((5,) depths, a scalar theta) takes a path in
    plain floats for goal following and the centroid, since numpy's overhead would dominate.

    Args:
        depths: (..., 5) region depths D_1..D_5 [m], right corner to left corner.
        theta: (...) angle from the heading to the goal [rad], positive to the left.
    Returns:
        (...) turn rates in [-max_turn_rate, max_turn_rate], positive to the left.
    """
    near = near_membership(depths, cfg)
    alpha_a = rule_firing(near) @ RULE_CONSEQUENTS  # (..., 3)
    tie = TIE_BREAK_CLASSES[cfg.tie_break]
    if alpha_a.ndim == 1 and np.ndim(theta) == 0:
        lr = min(max(float(theta) / cfg.goal_full_rad, -1.0), 1.0)  # goal following: left - right
        al, af, ar = alpha_a.tolist()
        a_l = cfg.d_a * al + cfg.d_g * max(lr, 0.0)
        a_f = cfg.d_a * af + cfg.d_g * (1.0 - abs(lr))
        a_r = cfg.d_a * ar + cfg.d_g * max(-lr, 0.0)
        if a_l > 0 and a_r > 0:
            a_l, a_r = tie.decide_one(a_l, a_r, near, np.asarray(depths, dtype=np.float64))
        return np.float64(cfg.max_turn_rate_rps * (a_l - a_r) / (a_l + a_f + a_r))  # type: ignore[return-value]
    return defuzzify(tie.decide(blend(alpha_a, goal_memberships(theta, cfg), cfg), near, depths), cfg)


class FuzzyBias:
    """The paper's bias component as a ``Bias``: region depths and the angle to the goal; it
    keeps nothing between observations."""

    def __init__(self, cfg: BiasConfig) -> None:
        self.cfg = cfg

    def begin(self, obs: Observation) -> None:
        pass

    def observe(self, obs: Observation) -> None:
        pass

    def __call__(self, obs: Observation) -> float:
        return float(bias_turn_rate(obs.depths, obs.theta, self.cfg))


def make_bias(
    cfg: BiasConfig, spec: RobotSpec, arena: tuple[float, float], goal: tuple[float, float]
) -> Bias:
    """The bias ``cfg`` asks for, for a robot of ``spec`` and the task of ``arena`` and ``goal``
    [m]: the one its map's settings make (``BiasConfig.map``), else the paper's."""
    return FuzzyBias(cfg) if cfg.map is None else cfg.map.make_bias(cfg, spec, arena, goal)
