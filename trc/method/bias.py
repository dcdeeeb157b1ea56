"""The bias component (the paper's section 2, Figure 2, eqs. 1-2).

Two fuzzy behaviours propose activations of the output sets L, F, R over the turn rate; a
blender mixes them, alpha_f = d_g alpha_g + d_a alpha_a (eq. 2), and a centroid defuzzifier
makes a crisp turn rate. The inputs are only what the robot senses and estimates: the five
region depths D_j (eq. 1) and the angle theta from the heading to the goal.

Membership functions (break points in ``BiasConfig``):

- depth: ``near`` is 1 up to 0.3 m and falls linearly to 0 at 1.4 m; ``far = 1 - near``. (With
  far starting at 1.2 m obstacles were seen too late; out to the 2.0 m time-out the arena walls
  would dominate.)
- goal angle theta (positive when the goal is to the left): ``left`` rises linearly from 0 at
  0 deg to 1 at +45 deg, ``right`` the mirror image, ``front = 1 - left - right`` (a triangle
  on [-45, 45] deg). The three form a partition of unity.
- output: L, F, R are singletons at +pi/9, 0 and -pi/9 rad/s, so the centroid of the blended
  activations is sum_k alpha_f,k y_k / sum_k alpha_f,k.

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
  corridor).
- With the front near and the sides equal (the four mirror-symmetric rules marked ``L|R``) the
  table names a turn to either side, and the robot must take one: ``BiasConfig.tie_break``
  (``TIE_BREAKS``). The default ``"open"`` takes the side with more free space, the larger sum of
  the side and corner depths (left: D_4 + D_5, right: D_1 + D_2), and where those are equal the
  side of the goal (left when it is dead ahead). Once the robot turns that way the obstacle moves
  into the regions on the other side, whose rules keep the turn going, so the choice holds
  without any memory. ``"centroid"`` is the plain centroid of both sets, the paper's defuzzifier
  read literally: the two turns cancel and, with the goal ahead, goal following adds F, so the
  robot drives into an obstacle on the straight line to the goal (a post, a wall, the back of a
  U); ``"left"`` always turns left.

  Measured with the bias alone on 50 generated worlds (``trc worlds generate --seed 1``, the
  development suite; the committed suite, seed 0, judged the choice) from home and from each
  world's two other starts, 150 runs: reached 64 with "centroid", 79 with "open" (home 14 and
  22 of 50; posts 5 and 10 of 10, boxes 8 and 10 of 10; walls with a gap, staggered walls and
  U traps stay at 0-2 of 10 from home). Holding the side chosen at the first conflict until the
  conflict ends gave the same runs as "open" but one; a defuzzifier keeping only the larger of
  the L and R activations (all conflicts, not only the four rules) reached 82 but drove a 1.4 %
  longer path on paper.toml and lost bias_trap's third start; "left" crashes from paper.toml's
  home. "open" leaves paper.toml's Figure 3 as it was (10.95 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

OUTPUTS = ("L", "F", "R")  # output fuzzy sets, turn left / go straight / turn right

# The obstacle avoidance behaviour's 32 rules, one per line: the depth set of each region
# (n = near, f = far), right corner to left corner, then the output sets the rule names
# ("-": none; "L|R": a turn to one side, which one ``BiasConfig.tie_break`` decides).
OBSTACLE_RULES = """
#   RC R  F  L  LC  -> output
    f  f  f  f  f   -
    f  f  f  f  n   F
    f  f  f  n  f   R
    f  f  f  n  n   R
    f  f  n  f  f   L|R
    f  f  n  f  n   R
    f  f  n  n  f   R
    f  f  n  n  n   R
    f  n  f  f  f   L
    f  n  f  f  n   L
    f  n  f  n  f   F
    f  n  f  n  n   R
    f  n  n  f  f   L
    f  n  n  f  n   L
    f  n  n  n  f   L|R
    f  n  n  n  n   R
    n  f  f  f  f   F
    n  f  f  f  n   F
    n  f  f  n  f   R
    n  f  f  n  n   R
    n  f  n  f  f   L
    n  f  n  f  n   L|R
    n  f  n  n  f   R
    n  f  n  n  n   R
    n  n  f  f  f   L
    n  n  f  f  n   L
    n  n  f  n  f   L
    n  n  f  n  n   F
    n  n  n  f  f   L
    n  n  n  f  n   L
    n  n  n  n  f   L
    n  n  n  n  n   L|R
"""

# The goal following behaviour's 3 rules: goal angle set -> output set.
GOAL_RULES = {"left": "L", "front": "F", "right": "R"}


def parse_rules(text: str) -> tuple[npt.NDArray[np.int64], Array]:
    """The rule table as arrays.

    Returns:
        antecedents: (n_rules, 5) 1 where the rule wants the region near, 0 for far.
        consequents: (n_rules, 3) 1 where the rule names the output set L, F, R (both L and R
            for "L|R").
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
        for out in (o for field in outs for o in field.split("|")):
            if out not in ("-", *OUTPUTS):
                raise ValueError(f"rule table: expected outputs among -, L, F, R, L|R, got {line!r}")
            if out != "-":
                row[OUTPUTS.index(out)] = 1.0
        consequents.append(row)
    return np.array(antecedents, dtype=np.int64), np.array(consequents)


RULE_ANTECEDENTS, RULE_CONSEQUENTS = parse_rules(OBSTACLE_RULES)
# The rules that name a turn to either side (L and R): the tie-break decides which.
RULE_EITHER_SIDE = (RULE_CONSEQUENTS[:, 0] > 0) & (RULE_CONSEQUENTS[:, 2] > 0)

TIE_BREAKS = ("open", "left", "centroid")  # BiasConfig.tie_break, see the module docstring


@dataclass(frozen=True)
class BiasConfig:
    """Parameters of the bias component."""

    near_full_m: float = 0.3  # depth below which "near" is fully true [m]
    near_zero_m: float = 1.4  # depth from which "near" is false (and "far" true) [m]
    goal_full_rad: float = math.radians(45.0)  # |theta| at which left / right are fully true [rad]
    d_a: float = 0.9  # desirability of obstacle avoidance d_a (eq. 2)
    d_g: float = 0.1  # desirability of goal following d_g (eq. 2)
    max_turn_rate_rps: float = math.pi / 9  # the singletons L and R sit at +- this [rad/s]
    tie_break: str = "open"  # which way an L|R rule turns: "open", "left" or "centroid" (TIE_BREAKS)

    def __post_init__(self) -> None:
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
    d = np.asarray(depths, dtype=np.float64)
    return np.clip((cfg.near_zero_m - d) / (cfg.near_zero_m - cfg.near_full_m), 0.0, 1.0)


def goal_memberships(theta: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """(..., 3) memberships of theta [rad] in left, front, right."""
    t = np.asarray(theta, dtype=np.float64)
    left = np.clip(t / cfg.goal_full_rad, 0.0, 1.0)
    right = np.clip(-t / cfg.goal_full_rad, 0.0, 1.0)
    return np.stack([left, 1.0 - left - right, right], axis=-1)


def tie_side(depths: npt.ArrayLike, theta: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """(...) the side an L|R rule turns to: +1 left, -1 right, 0 both (the plain centroid).

    "open": the side with the larger sum of side and corner depths, else the goal's side, else
    left; "left": always left; "centroid": both.
    """
    d = np.asarray(depths, dtype=np.float64)
    shape = np.broadcast_shapes(d.shape[:-1], np.shape(theta))
    if cfg.tie_break == "centroid":
        return np.zeros(shape)
    if cfg.tie_break == "left":
        return np.ones(shape)
    room = np.sign((d[..., 3] + d[..., 4]) - (d[..., 0] + d[..., 1]))
    goal = np.sign(np.asarray(theta, dtype=np.float64))
    return np.broadcast_to(np.where(room != 0, room, np.where(goal != 0, goal, 1.0)), shape).copy()


def _firing(depths: npt.ArrayLike, cfg: BiasConfig) -> Array:
    """(..., 32) firing of each obstacle rule: the product of its antecedents' memberships."""
    near = near_membership(depths, cfg)[..., None, :]  # (..., 1, 5)
    return np.where(RULE_ANTECEDENTS.astype(bool), near, 1.0 - near).prod(axis=-1)  # type: ignore[no-any-return]


def obstacle_activation(
    depths: npt.ArrayLike, cfg: BiasConfig = DEFAULT_BIAS, side: npt.ArrayLike | None = None
) -> Array:
    """(..., 3) activations alpha_a of L, F, R by the 32 obstacle rules, from (..., 5) depths.

    An L|R rule activates the set of ``side`` (+1 L, -1 R, 0 both); by default ``tie_side``
    with the goal dead ahead.
    """
    firing = _firing(depths, cfg)
    s = tie_side(depths, 0.0, cfg) if side is None else np.asarray(side, dtype=np.float64)
    plain = firing[..., ~RULE_EITHER_SIDE] @ RULE_CONSEQUENTS[~RULE_EITHER_SIDE]
    either = firing[..., RULE_EITHER_SIDE].sum(axis=-1)
    chosen = np.stack([s >= 0, np.zeros_like(s, dtype=bool), s <= 0], axis=-1).astype(np.float64)
    return plain + either[..., None] * chosen  # type: ignore[no-any-return]


def blend(alpha_a: Array, alpha_g: Array, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """alpha_f = d_g alpha_g + d_a alpha_a (eq. 2)."""
    return cfg.d_g * alpha_g + cfg.d_a * alpha_a


def defuzzify(alpha_f: Array, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """Centroid of the singletons L, F, R weighted by alpha_f (..., 3) -> turn rate [rad/s]."""
    return (alpha_f @ cfg.singletons) / alpha_f.sum(axis=-1)  # type: ignore[no-any-return]


_RULE_NEAR = RULE_ANTECEDENTS.astype(bool)  # (32, 5)
# Per rule that names one side or none: its net vote L - R and its number of named sets.
_PLAIN_VOTES = np.where(
    RULE_EITHER_SIDE[:, None],
    0.0,
    np.stack([RULE_CONSEQUENTS[:, 0] - RULE_CONSEQUENTS[:, 2], RULE_CONSEQUENTS.sum(axis=1)], axis=1),
)
_EITHER = RULE_EITHER_SIDE.astype(np.float64)


def bias_turn_rate(depths: Array | float, theta: Array | float, cfg: BiasConfig = DEFAULT_BIAS) -> Array:
    """The bias component's crisp turn rate [rad/s], vectorized: eqs. 1-2 and the centroid.

    This is ``defuzzify(blend(obstacle_activation(D, side), goal_memberships(theta)))`` fused,
    with ``side = tie_side(D, theta)``: with singletons at (+w, 0, -w) the centroid is
    w (a_L - a_R) / (a_L + a_F + a_R), and since the goal sets sum to one and left - right =
    clip(theta / 45 deg, -1, 1),

        turn = w (d_a (sum_r phi_r (C_rL - C_rR) + s phi_e) + d_g clip(theta / 45 deg, -1, 1))
                 / (d_a (sum_r phi_r |C_r| + (2 - |s|) phi_e) + d_g)

    with phi_r the firing of obstacle rule r over the rules naming one side or none, |C_r| the
    number of sets it names, phi_e the firing of the L|R rules and s their side.

    Args:
        depths: (..., 5) region depths D_1..D_5 [m], right corner to left corner.
        theta: (...) angle from the heading to the goal [rad], positive to the left.
    Returns:
        (...) turn rates in [-max_turn_rate, max_turn_rate], positive to the left.
    """
    near = np.asarray(np.interp(depths, (cfg.near_full_m, cfg.near_zero_m), (1.0, 0.0)))[..., None, :]
    firing = np.where(_RULE_NEAR, near, 1.0 - near).prod(axis=-1)  # (..., 32)
    votes = firing @ _PLAIN_VOTES  # (..., 2)
    either = firing @ _EITHER  # (...)
    s = tie_side(depths, theta, cfg)
    g = np.interp(theta, (-cfg.goal_full_rad, cfg.goal_full_rad), (-1.0, 1.0))  # left - right
    num = cfg.d_a * (votes[..., 0] + s * either) + cfg.d_g * g
    den = cfg.d_a * (votes[..., 1] + (2.0 - np.abs(s)) * either) + cfg.d_g
    return cfg.max_turn_rate_rps * num / den  # type: ignore[no-any-return]
