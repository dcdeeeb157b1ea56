"""The bias component: rule-level behaviour, symmetry, bounds, and a scikit-fuzzy cross-check."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from trc.method.bias import (
    DEFAULT_BIAS,
    OUTPUTS,
    RULE_ANTECEDENTS,
    RULE_CONSEQUENTS,
    BiasConfig,
    bias_turn_rate,
    blend,
    decide,
    defuzzify,
    freer_side,
    goal_memberships,
    near_membership,
    obstacle_activation,
    parse_rules,
)

FAR, NEAR = 2.0, 0.2  # depths [m] fully far and fully near
W = math.pi / 9


def depths(rc: float = FAR, r: float = FAR, f: float = FAR, left: float = FAR, lc: float = FAR) -> np.ndarray:
    return np.array([rc, r, f, left, lc])


def test_rule_table_is_complete() -> None:
    assert RULE_ANTECEDENTS.shape == (32, 5) and RULE_CONSEQUENTS.shape == (32, 3)
    assert len({tuple(a) for a in RULE_ANTECEDENTS}) == 32  # every combination once
    all_far = np.flatnonzero((RULE_ANTECEDENTS == 0).all(axis=1))
    assert RULE_CONSEQUENTS[all_far].sum() == 0  # "all far" outputs nothing
    with pytest.raises(ValueError, match="expected 5 of n/f"):
        parse_rules("n n x f f  L")


def expected_outputs(near: tuple[bool, bool, bool, bool, bool]) -> set[str]:
    """What the obstacle rule for these near regions (right corner to left corner) must name,
    written from the design (README, ``trc.method.bias``), not from the module's table: all far
    names nothing; only corners near drives on; otherwise turn away from the side under more
    pressure (a side region weighs 2, a corner 1); equal pressure drives on with the front far
    and names both L and R with the front near."""
    rc, r, f, left, lc = near
    if not any(near):
        return set()
    if not (r or f or left):
        return {"F"}
    right_pressure, left_pressure = 2 * r + rc, 2 * left + lc
    if right_pressure > left_pressure:
        return {"L"}
    if left_pressure > right_pressure:
        return {"R"}
    return {"L", "R"} if f else {"F"}


ALL_NEAR_SETS = list(itertools.product((False, True), repeat=5))


@pytest.mark.parametrize("near", ALL_NEAR_SETS, ids=lambda n: "".join("n" if v else "f" for v in n))
def test_each_obstacle_rule_does_what_the_design_asks(near: tuple[bool, ...]) -> None:
    """With every region fully near or fully far exactly one rule fires; its output sets show
    in the plain centroid's turn rate: L and R at +-w, F at 0, and the goal's vote weighs in by
    how many sets the rule names (d_g / (d_a |C| + d_g)). (The decision between L and R that
    follows the rules is tested below.)"""
    names = expected_outputs(near)  # type: ignore[arg-type]
    d = depths(*(NEAR if v else FAR for v in near))
    centroid = BiasConfig(tie_break="centroid")
    for goal_side in (-1.0, 0.0, 1.0):  # goal fully right, ahead, fully left
        vote = 0.9 * (("L" in names) - ("R" in names)) + 0.1 * goal_side
        want = W * vote / (0.9 * len(names) + 0.1)
        assert bias_turn_rate(d, goal_side * math.radians(60), centroid) == pytest.approx(want, abs=1e-12)


def test_memberships_break_points() -> None:
    assert near_membership([0.0, 0.3, 0.85, 1.4, 2.0]) == pytest.approx([1, 1, 0.5, 0, 0])
    g = goal_memberships([math.radians(a) for a in (-90, -45, -22.5, 0, 22.5, 45, 90)])
    assert g[:, 0] == pytest.approx([0, 0, 0, 0, 0.5, 1, 1])  # left
    assert g[:, 2] == pytest.approx([1, 1, 0.5, 0, 0, 0, 0])  # right
    assert g.sum(axis=1) == pytest.approx(np.ones(7))


def test_near_in_front_free_on_the_left_turns_left() -> None:
    assert bias_turn_rate(depths(rc=NEAR, r=NEAR, f=NEAR), 0.0) > 0.8 * W
    # the sides equally free: a decided turn to the left, whichever side the goal is on
    assert bias_turn_rate(depths(f=NEAR), math.radians(10)) > 0.8 * W
    assert bias_turn_rate(depths(f=NEAR), math.radians(-10)) > 0.5 * W


def test_an_obstacle_ahead_always_gets_a_decided_turn() -> None:
    """Mirror-symmetric depths with the front near: the plain centroid cancels L and R into
    driving on; the decision turns hard to one side (left where the sides are equal)."""
    rng = np.random.default_rng(3)
    side, corner = rng.uniform(0.0, 2.0, size=(2, 500))
    front = rng.uniform(0.0, DEFAULT_BIAS.near_full_m, size=500)  # fully near
    d = np.stack([corner, side, front, side, corner], axis=1)
    assert np.all(bias_turn_rate(d, np.zeros(500)) >= 0.8 * W)
    assert bias_turn_rate(d, np.zeros(500), BiasConfig(tie_break="centroid")) == pytest.approx(0.0, abs=1e-12)
    # the front partly near and L and R both pulling: the turn goes to the freer side
    d = rng.uniform(0.0, 2.0, size=(2000, 5))
    d[:, 2] = rng.uniform(0.3, 1.39, size=2000)
    theta = rng.uniform(-1.5, 1.5, size=2000)
    turn = bias_turn_rate(d, theta)
    alpha = blend(obstacle_activation(d), goal_memberships(theta))
    pulled = (alpha[:, 0] > 0) & (alpha[:, 2] > 0)
    assert pulled.sum() > 1000
    assert np.all(np.sign(turn[pulled]) == freer_side(near_membership(d[pulled]), d[pulled]))


def test_the_decision_drops_the_side_under_more_pressure_only_with_the_front_near() -> None:
    alpha = np.array([[0.3, 0.1, 0.4]] * 5 + [[0.3, 0.1, 0.0]])
    d = np.array(
        [
            [2.0, 2.0, 1.0, 1.0, 1.0],  # front near, the left pressed (near 0.36 each): drop L
            [1.0, 1.0, 1.0, 2.0, 2.0],  # the mirror image: drop R
            # the left side region at 0.54 m weighs 2 x 0.78, the right corner at 0.43 m 0.88: drop L,
            # though the left's depths sum to more (a corner with no echo reads 2 m)
            [0.43, 1.51, 0.70, 0.54, 1.75],
            [1.5, 1.6, 1.0, 1.5, 1.5],  # no pressure either side: the more room, the right: drop L
            [1.0, 1.0, 1.5, 2.0, 2.0],  # front far: keep both
            [1.0, 1.0, 1.0, 2.0, 2.0],  # only L active: nothing to decide
        ]
    )
    assert decide(alpha, d) == pytest.approx(
        np.array(
            [
                [0.0, 0.1, 0.4],
                [0.3, 0.1, 0.0],
                [0.0, 0.1, 0.4],
                [0.0, 0.1, 0.4],
                [0.3, 0.1, 0.4],
                [0.3, 0.1, 0.0],
            ]
        )
    )
    assert decide(alpha, d, BiasConfig(tie_break="centroid")) is alpha
    with pytest.raises(ValueError, match="BiasConfig.tie_break: expected one of open, centroid, got 'mode'"):
        BiasConfig(tie_break="mode")


def test_near_on_the_left_turns_right() -> None:
    assert bias_turn_rate(depths(left=NEAR), 0.0) < -0.8 * W
    assert bias_turn_rate(depths(left=NEAR, lc=NEAR), math.radians(60)) < 0  # avoidance wins


def test_all_far_follows_the_goal() -> None:
    assert bias_turn_rate(depths(), math.radians(60)) == pytest.approx(W)
    assert bias_turn_rate(depths(), math.radians(-60)) == pytest.approx(-W)
    assert bias_turn_rate(depths(), 0.0) == pytest.approx(0.0)


def test_only_corners_near_drives_on() -> None:
    assert bias_turn_rate(depths(rc=NEAR), 0.0) == pytest.approx(0.0, abs=1e-12)


def test_mirror_antisymmetry_and_bounds() -> None:
    rng = np.random.default_rng(0)
    d = rng.uniform(0.0, 2.0, size=(2000, 5))
    theta = rng.uniform(-math.pi, math.pi, size=2000)
    a = bias_turn_rate(d, theta)
    b = bias_turn_rate(d[:, ::-1], -theta)
    assert a == pytest.approx(-b, abs=1e-12)
    assert np.all(np.abs(a) <= W + 1e-12)


def test_fused_inference_equals_the_pipeline() -> None:
    rng = np.random.default_rng(1)
    d = rng.uniform(0.0, 2.0, size=(500, 5))
    theta = rng.uniform(-math.pi, math.pi, size=500)
    for cfg in (DEFAULT_BIAS, BiasConfig(tie_break="centroid")):
        staged = defuzzify(decide(blend(obstacle_activation(d, cfg), goal_memberships(theta)), d, cfg))
        assert bias_turn_rate(d, theta, cfg) == pytest.approx(staged, abs=1e-12)
        one = [float(bias_turn_rate(d[k], float(theta[k]), cfg)) for k in range(len(d))]
        assert one == pytest.approx(staged, abs=1e-12)


def skfuzzy_system():
    """The rule base the design asks for (``expected_outputs``), built with scikit-fuzzy's control
    API, independently of the module's table and inference."""
    skfuzzy = pytest.importorskip("skfuzzy")
    from skfuzzy import control as ctrl

    cfg = DEFAULT_BIAS
    depth_u = np.linspace(0.0, 2.0, 2001)
    angle_u = np.linspace(-math.pi, math.pi, 6283)
    step = W / 200
    turn_u = np.arange(-W - 2 * step, W + 2.5 * step, step)  # singletons clear of the edges
    regions = [ctrl.Antecedent(depth_u, name) for name in ("rc", "r", "f", "l", "lc")]
    for var in regions:
        var["n"] = skfuzzy.trapmf(depth_u, [-1.0, -1.0, cfg.near_full_m, cfg.near_zero_m])
        var["f"] = skfuzzy.trapmf(depth_u, [cfg.near_full_m, cfg.near_zero_m, 3.0, 3.0])
    goal = ctrl.Antecedent(angle_u, "goal")
    g = cfg.goal_full_rad
    goal["left"] = skfuzzy.trapmf(angle_u, [0.0, g, 4.0, 4.0])
    goal["front"] = skfuzzy.trimf(angle_u, [-g, 0.0, g])
    goal["right"] = skfuzzy.trapmf(angle_u, [-4.0, -4.0, -g, 0.0])
    turn = ctrl.Consequent(turn_u, "turn", defuzzify_method="centroid")
    turn.accumulation_method = np.add
    for name, value in zip(OUTPUTS, (W, 0.0, -W), strict=True):
        mf = np.zeros_like(turn_u)
        mf[np.argmin(np.abs(turn_u - value))] = 1.0
        turn[name] = mf
    rules = []
    for near in ALL_NEAR_SETS:  # the rules as the design asks for them, not the module's table
        names = expected_outputs(near)  # type: ignore[arg-type]
        if not names:
            continue  # the all-far rule names no output set
        antecedent = regions[0]["n" if near[0] else "f"]
        for var, bit in zip(regions[1:], near[1:], strict=True):
            antecedent = antecedent & var["n" if bit else "f"]
        outs = [turn[name] % cfg.d_a for name in OUTPUTS if name in names]
        rules.append(ctrl.Rule(antecedent, outs, and_func=np.multiply))
    for term, out in (("left", "L"), ("front", "F"), ("right", "R")):
        rules.append(ctrl.Rule(goal[term], turn[out] % cfg.d_g))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules)), step


def test_matches_scikit_fuzzy() -> None:
    """Rule firing, weighting and accumulation by scikit-fuzzy; then its centroid defuzzifier.

    scikit-fuzzy's control API implies by clipping (min), which shrinks a clipped singleton's
    area non-linearly in its activation; the paper's centroid of singletons weights each set by
    its activation. So the activations of L, F, R come from scikit-fuzzy's rule engine and the
    crisp value from ``skfuzzy.defuzz`` over singleton spikes of those heights.
    """
    skfuzzy = pytest.importorskip("skfuzzy")
    sim, step = skfuzzy_system()
    turn = sim.ctrl.consequents
    (turn_var,) = list(turn)
    rng = np.random.default_rng(2)
    # depths and angles on the antecedents' grids, so no input interpolation differs
    d = np.round(rng.uniform(0.0, 2.0, size=(300, 5)), 3)
    theta = np.linspace(-math.pi, math.pi, 6283)[rng.integers(0, 6283, size=300)]
    # the engine's centroid, before the decision that ``bias_turn_rate`` adds
    centroid = BiasConfig(tie_break="centroid")
    ours = bias_turn_rate(d, theta, centroid)
    ours_alpha = blend(obstacle_activation(d, centroid), goal_memberships(theta))  # before the decision
    spikes_at = [int(np.argmin(np.abs(turn_var.universe - v))) for v in (W, 0.0, -W)]
    for k in range(300):
        for name, value in zip(("rc", "r", "f", "l", "lc"), d[k], strict=True):
            sim.input[name] = value
        sim.input["goal"] = theta[k]
        sim.compute()
        alpha = np.array([turn_var.terms[n].membership_value[sim] or 0.0 for n in OUTPUTS])
        assert alpha == pytest.approx(ours_alpha[k], abs=1e-9)
        mf = np.zeros_like(turn_var.universe)
        mf[spikes_at] = alpha
        theirs = skfuzzy.defuzz(turn_var.universe, mf, "centroid")
        assert abs(ours[k] - theirs) <= 1e-6
