"""The learner's update rules, one step each against hand-computed values, and its growth."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from hal import Pose
from trc.method.learner.config import LearnerConfig
from trc.method.learner.learner import Learner, Step
from trc.method.learner.network import Network
from trc.method.learner.presets import PRESETS, learner_config
from trc.method.learner.rules import (
    N_INPUTS,
    centre_shift,
    eligibility,
    search_width,
    situation,
    td_error,
    temperature,
    utility_update,
    weight_update,
    winner,
)
from trc.method.learner.search import (
    FieldSearch,
    HeldSearch,
    field_axes,
    search_field,
    zeta_hold_probabilities,
)
from trc.method.trainer import Outcome, total_reinforcement

# hand-computed values below use the paper preset's numbers: beta 0.05 / 0.01, T(n) = 0.3 * 0.93^n, u0 = -1
CFG = LearnerConfig(**PRESETS["paper"])


def test_situation_vector_eq3() -> None:
    x = situation(np.array([2.0, 1.0, 0.5, 1.0, 2.0]), math.pi / 2, 5.0, 2.0, (10.0, 8.0), 2.0)
    assert x == pytest.approx([1.0, 0.5, 0.25, 0.5, 1.0, 0.0, 1 / math.pi, 0.5, 0.25], abs=1e-12)
    wide = situation(np.array([2.0, 1.0, 0.5, 1.0, 2.0]), math.pi / 2, 5.0, 2.0, (10.0, 8.0), 4.0)
    assert wide == pytest.approx([0.5, 0.25, 0.125, 0.25, 0.5, 0.0, 1 / math.pi, 0.5, 0.25], abs=1e-12)


def test_the_heading_is_continuous_across_west() -> None:
    """Heading west from just above and just below +-180 deg: one direction, one situation; and a
    small turn moves the situation as far as theta / pi would."""
    d = np.full(5, 1.0)
    north_of_west = situation(d, math.pi - 1e-3, 5.0, 4.0, (10.0, 8.0), 6.0)
    south_of_west = situation(d, -math.pi + 1e-3, 5.0, 4.0, (10.0, 8.0), 6.0)
    assert np.linalg.norm(north_of_west - south_of_west) == pytest.approx(2e-3 / math.pi, rel=1e-3)
    east, turned = (
        situation(d, 0.0, 5.0, 4.0, (10.0, 8.0), 6.0),
        situation(d, 0.1, 5.0, 4.0, (10.0, 8.0), 6.0),
    )
    assert np.linalg.norm(turned - east) == pytest.approx(2 * math.sin(0.05) / math.pi)
    assert situation(d, 2 * math.pi + 0.3, 5.0, 4.0, (10.0, 8.0), 6.0) == pytest.approx(
        situation(d, 0.3, 5.0, 4.0, (10.0, 8.0), 6.0)
    )


def test_winner_eq7() -> None:
    """Eq. 7 over the nine inputs of a situation, by hand; and the network's winner search, what
    the learner calls, agrees with the plain formula on a network of 1000 neurons, the same
    neuron and the same squared distance to rounding."""
    c = np.array([[0.0] * N_INPUTS, [1.0] * N_INPUTS, [0.5] * N_INPUTS])
    j, d = winner(c, np.full(N_INPUTS, 0.6))
    assert j == 2 and d == pytest.approx(9 * 0.01)
    rng = np.random.default_rng(7)
    net = Network()
    centres = rng.uniform(-1.0, 1.0, size=(1000, N_INPUTS))
    for centre in centres:
        net.add(centre, 0.0, 0.0)
    for x in rng.uniform(-1.0, 1.0, size=(50, N_INPUTS)):
        j_plain, d_plain = winner(centres, x)
        j_net, d_net = net.winner(x)
        assert j_net == j_plain and d_net == pytest.approx(d_plain, rel=1e-9, abs=1e-12)
    assert Network().winner(np.zeros(N_INPUTS)) == (-1, math.inf)


def test_td_error_eq8() -> None:
    assert td_error(-0.5, -1.0, -2.0, 0.3) == pytest.approx(-0.5 - 0.3 + 2.0)


def test_utility_update_eqs9_10_asymmetric() -> None:
    assert utility_update(-1.0, 0.4, CFG) == pytest.approx(-1.0 + 0.5 * 0.4)
    assert utility_update(-1.0, -0.4, CFG) == pytest.approx(-1.0 - CFG.eta_p * 0.4)
    assert CFG.eta_p < CFG.eta_r


def test_weight_update_eqs11_12_asymmetric() -> None:
    e = eligibility(s=0.05, mu=0.01, sigma=0.02)
    assert e == pytest.approx(2.0)
    assert weight_update(0.01, 0.4, e, CFG) == pytest.approx(0.01 + 0.05 * 0.4 * 2.0)
    assert weight_update(0.01, -0.4, e, CFG) == pytest.approx(0.01 - 0.01 * 0.4 * 2.0)
    assert eligibility(0.3, 0.0, 0.0) == 0.0


def test_centre_shift_eq13() -> None:
    assert centre_shift(np.zeros(N_INPUTS), np.ones(N_INPUTS), 0.05) == pytest.approx(np.full(N_INPUTS, 0.05))


def test_search_width_eq6_falls_with_utility_and_trials() -> None:
    assert temperature(2, CFG) == pytest.approx(0.3 * 0.93**2)
    assert search_width(-1.0, 0, CFG) == pytest.approx(0.15)  # f(u0) = 1/2
    assert search_width(-3.0, 0, CFG) > search_width(0.0, 0, CFG)
    assert search_width(-1.0, 10, CFG) < search_width(-1.0, 0, CFG)


def test_network_grows_past_its_capacity() -> None:
    net = Network()
    for k in range(200):
        net.add(np.full(N_INPUTS, k), float(k), -float(k))
    assert net.size == 200 and net.prototypes[150] == 150.0 and net.weights[199] == 0.0
    assert net.winner(np.full(N_INPUTS, 120.2)) == (120, pytest.approx(N_INPUTS * 0.04))


def obs(depth: float = 2.0, x: float = 1.0, theta: float = 0.0) -> SimpleNamespace:
    return SimpleNamespace(depths=np.full(5, depth), pose=Pose(x, 4.0, 0.0), theta=theta, bumped=False)


def make_learner(**changes) -> Learner:
    return Learner(
        LearnerConfig(**{**PRESETS["paper"], **changes}),
        (10.0, 8.0),
        bias=lambda o: 0.1,
        trainer_terms=lambda o: -0.2,
        rng=np.random.default_rng(0),
    )


def test_distance_driven_neuron_initialization() -> None:
    learner = make_learner()
    learner.begin(obs())
    assert learner.net.size == 1 and learner.bias_calls == 1
    assert learner.net.prototypes[0] == 0.1 and learner.net.utilities[0] == -0.2
    assert learner.net.weights[0] == 0.0
    learner.act(obs())
    learner.feedback(-0.1, obs(x=1.05), Outcome.RUNNING)  # 0.005 in x': within Σ
    assert learner.net.size == 1
    learner.act(obs(x=1.05))
    learner.feedback(-0.1, obs(x=3.0), Outcome.RUNNING)  # 0.2 in x': 0.04 > Σ
    assert learner.net.size == 2 and learner.bias_calls == 2


def test_depth_scale_sets_how_far_a_depth_change_is_novel() -> None:
    # a 0.2 m change of every depth: 5 (0.2 / 2)^2 = 0.05 > Σ over 2 m; 5 (0.2 / 8)^2 = 0.003 < Σ over 8 m
    for scale, novel in ((2.0, True), (8.0, False)):
        learner = make_learner(depth_scale_m=scale)
        learner.begin(obs(depth=1.0))
        learner.act(obs(depth=1.0))
        learner.feedback(-0.1, obs(depth=1.2), Outcome.RUNNING)
        assert learner.net.size == (2 if novel else 1)


def test_error_driven_split() -> None:
    learner = make_learner()
    learner.begin(obs())
    learner.net.move(0, learner.net.centres[0] + 0.01)  # the winner's centre off the situation
    learner.act(obs())
    learner.feedback(-3.0, obs(x=1.05), Outcome.COLLISION)  # delta = -3 + 0 + 0.2 = -2.8 < Δ
    assert learner.net.size == 2 and learner.net.utilities[0] == -0.2  # split, u_j untouched
    assert learner.net.centres[1] == pytest.approx(learner.situation_of(obs()))  # at the situation
    assert learner.bias_calls == 2 and learner.net.prototypes[1] == 0.1  # the bias's action there


def test_after_a_split_the_next_situation_is_won_by_the_nearest_neuron_there_is() -> None:
    """The neuron split off at x(t) is nearer x(t+1) than the winner found before the split: it
    acts at t+1 and eq. 13 moves its centre, not the old neuron's (which the split left alone)."""
    learner = make_learner()
    learner.begin(obs())
    learner.net.move(0, learner.net.centres[0] + 0.01)  # d(x(t), c_0) = 9e-4, within Σ
    old_centre = learner.net.centres[0].copy()
    learner.act(obs())
    # x(t+1): x' 0.005 further; d to c_0 8.25e-4, to the split neuron at x(t) 2.5e-5
    learner.feedback(-3.0, obs(x=1.05), Outcome.RUNNING)  # delta = -3 - 0.06 + 0.2 = -2.86 < Δ
    assert learner.net.size == 2 and learner._current == 1
    learner.act(obs(x=1.05))
    assert learner._steps[-1].neuron == 1
    learner.feedback(-0.1, obs(x=1.1), Outcome.RUNNING)
    assert np.array_equal(learner.net.centres[0], old_centre)
    assert not np.array_equal(learner.net.centres[1], learner.situation_of(obs()))  # eq. 13 moved it


def test_no_split_at_the_centre_of_the_winner_itself() -> None:
    """The neuron made for this very situation has it as its centre: a split would only copy it
    (argmin keeps the older, the copy never wins) and cost a bias call; u_j is updated instead."""
    learner = make_learner()
    learner.begin(obs())  # neuron 0 made at this situation
    learner.act(obs())
    learner.feedback(-3.0, obs(x=1.05), Outcome.COLLISION)  # delta = -2.8 < Δ
    assert learner.net.size == 1 and learner.bias_calls == 1
    assert learner.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * -2.8)


def test_the_step_limit_bootstraps_without_a_neuron_or_a_bias_call() -> None:
    learner = make_learner()
    learner.begin(obs())
    learner.act(obs())
    learner.feedback(-0.5, obs(x=6.0), Outcome.STEP_LIMIT)  # cut off in a novel situation
    assert learner.net.size == 1 and learner.bias_calls == 1
    delta = -0.5 + CFG.gamma * -0.2 - -0.2  # u_next: the trainer's terms a new neuron would take
    assert learner.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * delta)
    known = make_learner()
    known.begin(obs())
    known.net.utilities[0] = -1.0
    known.act(obs())
    known.feedback(-0.5, obs(x=1.02), Outcome.STEP_LIMIT)  # cut off on neuron 0 itself
    delta = -0.5 + CFG.gamma * -1.0 - -1.0
    assert known.net.utilities[0] == pytest.approx(-1.0 + CFG.eta_r * delta) and known.net.size == 1


def test_the_eligibility_is_of_the_draw_as_driven() -> None:
    """p = 0.3 and a draw s = 0.2 would turn at 0.5 rad/s; the robot turns at the limit pi/9, so
    REINFORCE credits s = pi/9 - 0.3."""
    learner = make_learner()
    learner.begin(obs())
    learner.net.prototypes[0] = 0.3
    learner._draw = lambda mu, sigma, o: 0.2  # type: ignore[method-assign]
    a = learner.act(obs())
    assert a == pytest.approx(math.pi / 9)
    sigma = search_width(-0.2, 0, CFG)
    learner.feedback(0.0, obs(x=1.02), Outcome.RUNNING)  # delta = 0 + 0.3 * -0.2 + 0.2 = 0.14 > 0
    e = (math.pi / 9 - 0.3 - 0.0) / sigma
    assert learner.net.weights[0] == pytest.approx(CFG.beta_r * 0.14 * e)


def test_td_step_updates_the_previous_winner() -> None:
    learner = make_learner()
    learner.begin(obs())
    x = situation(np.full(5, 2.0), 0.0, 1.0, 4.0, (10.0, 8.0), CFG.depth_scale_m)
    c = x + np.array([0, 0, 0, 0, 0, 0, 0, 0, 0.04])  # the winner's centre off the situation (within Σ)
    learner.net.move(0, c)
    a = learner.act(obs())
    # eq. 6 by hand: mu = w = 0, sigma = T(0) f(u) = 0.3 / (1 + e^(3 (-0.2 + 1))), z the generator's
    # first standard normal (the paper's search draws it afresh every move), a = p + sigma z
    z = float(np.random.default_rng(0).standard_normal())
    sigma = 0.3 / (1.0 + math.exp(2.4))
    assert a == pytest.approx(0.1 + sigma * z, rel=1e-12)
    learner.feedback(-0.5, obs(x=1.05), Outcome.RUNNING)
    delta = -0.5 + 0.3 * -0.2 - -0.2  # r + γ u_i - u_j, i = j: -0.36 < 0, so the rates eta_p, beta_p
    assert learner.net.size == 1  # neuron 0 won both situations
    assert learner.net.utilities[0] == pytest.approx(-0.2 + 0.25 * delta)  # eta_p 0.25
    assert learner.net.weights[0] == pytest.approx(0.01 * delta * z)  # beta_p 0.01, eligibility z
    assert learner.net.centres[0] == pytest.approx(c + 0.05 * (x - c))  # eq. 13, toward the situation
    assert learner.net.centres[0][8] == pytest.approx(x[8] + 0.95 * 0.04)


def test_back_up_and_prototype_replacement_with_r_max() -> None:
    learner = make_learner()
    for k in range(3):
        learner.net.add(np.full(N_INPUTS, k), 0.0, -1.0)
    steps = [
        Step(0, np.zeros(N_INPUTS), 0.2, -0.5),
        Step(1, np.zeros(N_INPUTS), -0.1, -0.5),
        Step(2, np.zeros(N_INPUTS), 0.05, -0.2),
    ]
    learner.back_up(steps)
    # backward: u2: delta = -0.2 + 0 + 1 = 0.8 -> -1 + 0.4 = -0.6; u1: -0.5 + 0.3 * -0.6 + 1 = 0.32 -> -0.84
    assert learner.net.utilities[2] == pytest.approx(-0.6)
    assert learner.net.utilities[1] == pytest.approx(-1.0 + 0.5 * (-0.5 + 0.3 * -0.6 + 1.0))
    learner._steps = steps
    learner.net.weights[:3] = 0.3
    trial = SimpleNamespace(
        outcome=Outcome.GOAL,
        bias_calls=0,
        neurons=0,
        total_reinforcement=total_reinforcement([st.r for st in steps]),
    )
    learner.end(trial)  # R = -1.2 beats R_max = -inf
    assert learner.r_max == pytest.approx(-1.2)
    assert list(learner.net.prototypes[:3]) == [0.2, -0.1, 0.05] and not learner.net.weights[:3].any()
    learner._steps = [Step(0, np.zeros(N_INPUTS), 0.9, -5.0)]
    worse = SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=0, total_reinforcement=-5.0)
    learner.end(worse)  # R = -5 does not beat R_max
    assert learner.net.prototypes[0] == 0.2 and learner.r_max == pytest.approx(-1.2)


def test_greedy_mode_neither_explores_nor_learns() -> None:
    learner = Learner(
        LearnerConfig(),
        (10.0, 8.0),
        bias=lambda o: 0.1 * o.pose.x,
        trainer_terms=lambda o: -0.2,
        rng=np.random.default_rng(0),
    )
    learner.begin(obs(x=1.0))
    learner.net.prototypes[0] = -0.2
    learner.greedy = True
    before = learner.net.utilities[0]
    calls = learner.bias_calls
    learner.begin(obs(x=1.0))
    assert learner.act(obs(x=1.0)) == pytest.approx(-0.2)  # p + w, no noise
    learner.feedback(-3.0, obs(x=3.0), Outcome.RUNNING)  # novel: the bias acts, the net does not grow
    assert learner.act(obs(x=3.0)) == pytest.approx(0.3)
    learner.feedback(-0.1, obs(x=1.0), Outcome.RUNNING)
    assert learner.act(obs(x=1.0)) == pytest.approx(-0.2)  # back on the known neuron
    learner.feedback(-0.1, obs(x=1.0), Outcome.GOAL)
    trials = learner.trial
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=0, total_reinforcement=-3.2))
    assert learner.net.prototypes[0] == -0.2 and learner.trial == trials  # no replacement, no count
    assert learner.net.utilities[0] == before  # no TD update
    assert learner.bias_calls == 1 and calls == 1


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="eta_r > eta_p"):
        LearnerConfig(eta_r=0.01, eta_p=0.02)
    with pytest.raises(ValueError, match="delta_split: expected < 0"):
        LearnerConfig(delta_split=1.0)
    with pytest.raises(
        ValueError, match="exploration: expected one of 'field', 'step', 'correlated', 'held', got 'ou'"
    ):
        LearnerConfig(exploration="ou")
    with pytest.raises(
        ValueError, match="anneal: expected one of 'trial', 'goal', 'success', 'after_goal', got 'never'"
    ):
        LearnerConfig(anneal="never")
    with pytest.raises(ValueError, match=r"rho: expected in \[0, 1\), got 1.0"):
        LearnerConfig(rho=1.0)
    with pytest.raises(ValueError, match="depth_scale_m: expected 0.01 to 1000 m, got 0.0"):
        LearnerConfig(depth_scale_m=0.0)
    with pytest.raises(ValueError, match="failure_utility: expected <= 0, got 5.0"):
        LearnerConfig(failure_utility=5.0)
    with pytest.raises(ValueError, match="consolidate: expected in \\[0, 1\\], got 1.5"):
        LearnerConfig(consolidate=1.5)
    with pytest.raises(ValueError, match="hold_max_periods: expected an integer from 1 to 10000, got 0"):
        LearnerConfig(hold_max_periods=0)
    with pytest.raises(ValueError, match="count_gain: expected >= 0, got -1.0"):
        LearnerConfig(count_gain=-1.0)


def test_learner_config_from_a_preset_or_json() -> None:
    paper = learner_config("paper")
    assert paper.exploration == "step" and paper.depth_scale_m == 2.0 and paper.beta_r == 0.05
    assert paper.t_decay == 0.93 and paper.f_center == -1.0 and paper.beta_p == 0.01
    assert learner_config("{}") == LearnerConfig() != paper
    mixed = learner_config('{"preset": "paper", "anneal": "success", "t_decay": 0.7}')
    assert mixed == dataclasses.replace(paper, anneal="success", t_decay=0.7)
    assert learner_config('{"rho": 0.5}') == LearnerConfig(rho=0.5)
    detour = learner_config("detour")
    assert detour == LearnerConfig(anneal="after_goal", gamma=0.8, t_decay=0.85, delta_split=-5.0)
    with pytest.raises(ValueError, match=r"^--learner: expected a preset \(paper, detour\) or a JSON object"):
        learner_config("papper")
    with pytest.raises(ValueError, match="^--learner: preset: expected one of paper, detour, got 'fast'$"):
        learner_config('{"preset": "fast"}')
    with pytest.raises(ValueError, match="^--learner: sigma: expected one of "):
        learner_config('{"sigma": 0.1}')


def test_network_copy_keeps_every_neuron() -> None:
    net = Network()
    for k in range(130):
        j = net.add(np.full(N_INPUTS, k * 0.01), float(k), -float(k))
        net.weights[j] = 0.5 * k
    twin = net.copy()
    assert twin.size == 130
    assert np.array_equal(twin.weights[:130], net.weights[:130])
    assert np.array_equal(twin.centres[:130], net.centres[:130])
    assert twin.winner(np.full(N_INPUTS, 1.0)) == net.winner(np.full(N_INPUTS, 1.0))
    twin.weights[0] = 9.0
    assert net.weights[0] == 0.0


def test_correlated_search_follows_its_recursion() -> None:
    learner = make_learner(exploration="correlated", rho=0.8)
    replay = np.random.default_rng(0)
    learner.begin(obs())
    z = 0.0
    for _ in range(5):
        a = learner.act(obs())
        sigma = search_width(-0.2, 0, learner.cfg)
        z = 0.8 * z + math.sqrt(1 - 0.8**2) * replay.standard_normal()
        assert learner._sigma == pytest.approx(sigma)
        assert a == pytest.approx(0.1 + sigma * z)  # p + w + sigma z, w = 0 (no feedback yet)


def test_goal_annealing_cools_with_the_trials_that_reached_the_goal() -> None:
    learner = make_learner(anneal="goal")
    learner.net.add(np.zeros(N_INPUTS), 0.0, -1.0)
    for outcome in (Outcome.COLLISION, Outcome.GOAL, Outcome.VIRTUAL_COLLISION, Outcome.COLLISION):
        learner._steps = [Step(0, np.zeros(N_INPUTS), 0.0, -1.0)]
        learner.end(SimpleNamespace(outcome=outcome, bias_calls=0, neurons=1, total_reinforcement=-1.0))
    assert learner.trial == 4 and learner.goals == 1
    learner._current = 0
    learner.act(obs())
    assert learner._sigma == pytest.approx(search_width(-1.0, 1, learner.cfg))  # T(1), not T(4)
    snap = learner.snapshot()
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=1, total_reinforcement=-1.0))
    assert learner.goals == 2
    learner.restore(snap)
    assert learner.goals == 1 and learner.trial == 4


def test_correlated_search_keeps_unit_variance_and_its_correlation() -> None:
    learner = make_learner(exploration="correlated", rho=0.9)
    learner.begin(obs())
    zs = np.array([learner._draw(0.0, 1.0, obs()) for _ in range(20000)])
    assert abs(zs.std() - 1.0) < 0.05 and abs(zs.mean()) < 0.1
    assert np.corrcoef(zs[:-1], zs[1:])[0, 1] == pytest.approx(0.9, abs=0.02)
    white = make_learner()
    ws = np.array([white._draw(0.0, 1.0, obs()) for _ in range(20000)])
    assert abs(np.corrcoef(ws[:-1], ws[1:])[0, 1]) < 0.03


def test_success_annealing_cools_only_the_neurons_of_goal_trials() -> None:
    learner = make_learner(anneal="success")
    for k in range(3):
        learner.net.add(np.full(N_INPUTS, k), 0.0, -1.0)
    learner.trial = 40  # the run's T(40) would be tiny; neurons off every goal path keep T(0)
    learner._steps = [Step(0, np.zeros(N_INPUTS), 0.0, -0.5), Step(0, np.zeros(N_INPUTS), 0.0, -0.5)]
    learner._steps.append(Step(1, np.zeros(N_INPUTS), 0.0, -0.5))
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=0, total_reinforcement=-1.5))
    assert list(learner.net.goal_trials[:3]) == [1.0, 1.0, 0.0]  # once per trial, however often visited
    learner._steps = [Step(2, np.zeros(N_INPUTS), 0.0, -3.0)]
    learner.end(SimpleNamespace(outcome=Outcome.COLLISION, bias_calls=0, neurons=0, total_reinforcement=-3.0))
    assert learner.net.goal_trials[2] == 0.0  # a collision cools nothing
    learner._current = 2
    learner.act(obs())
    assert learner._sigma == pytest.approx(search_width(-1.0, 0, learner.cfg))
    learner._current = 0
    learner.act(obs())
    assert learner._sigma == pytest.approx(search_width(-1.0, 1, learner.cfg))
    assert learner.net.copy().goal_trials[1] == 1.0


def test_search_field_is_standard_normal_and_smooth_in_space() -> None:
    xs, ys = field_axes((10.0, 8.0), 1.0)
    eps = np.random.default_rng(3).standard_normal((4000, len(ys), len(xs)))

    def z(x: float, y: float) -> np.ndarray:
        return np.array([search_field(xs, ys, e, x, y, 1.0) for e in eps])

    here, near, far = z(4.3, 2.7), z(4.5, 2.7), z(8.3, 2.7)
    assert abs(here.std() - 1.0) < 0.05 and abs(here.mean()) < 0.1
    assert np.corrcoef(here, near)[0, 1] > 0.97 and abs(np.corrcoef(here, far)[0, 1]) < 0.1


def test_field_search_is_drawn_once_per_trial_and_not_in_greedy_mode() -> None:
    learner = make_learner(exploration="field", t0=0.01)  # sigma small enough not to clip
    learner.begin(obs(x=1.0))
    field = learner.search.weights.copy()
    a1 = learner.act(obs(x=1.0))
    a2 = learner.act(obs(x=1.0))
    assert a1 == a2  # the same place in the same trial: the same deviation
    sigma = learner._sigma
    # the field's weights are the generator's first draws, one per anchor of the 1 m grid over the
    # 10 x 8 m arena, row by row from (0, 0); z at (1, 4) m by the formula of the search field
    assert np.array_equal(field.ravel(), np.random.default_rng(0).standard_normal(11 * 9))
    num = den = 0.0
    for row in range(9):
        for col in range(11):
            g = math.exp(-((col - 1.0) ** 2 + (row - 4.0) ** 2) / 2.0)
            num += g * field.ravel()[row * 11 + col]
            den += g * g
    assert a1 == pytest.approx(0.1 + sigma * num / math.sqrt(den))
    state = dict(learner.rng.bit_generator.state)
    learner.greedy = True
    learner.begin(obs(x=1.0))
    assert learner.rng.bit_generator.state == state and (learner.search.weights == field).all()


@pytest.mark.parametrize("length", [0.5, 1.0, 2.5])
def test_the_field_s_anchors_are_its_length_apart(length: float) -> None:
    search = FieldSearch((10.0, 8.0), length)
    assert np.allclose(np.diff(search.xs), length) and np.allclose(np.diff(search.ys), length)
    assert search.xs[-1] <= 10.0 < search.xs[-1] + length and search.ys[-1] <= 8.0 < search.ys[-1] + length
    search.begin(np.random.default_rng(0))
    assert search.weights.shape == (len(search.ys), len(search.xs))
    # correlated over about the length: a fifth of it apart nearly the same, three lengths apart not
    eps = np.random.default_rng(1).standard_normal((3000, *search.weights.shape))
    here = np.array([search_field(search.xs, search.ys, e, 1.0, 4.0, length) for e in eps])
    near = np.array([search_field(search.xs, search.ys, e, 1.0 + length / 5, 4.0, length) for e in eps])
    far = np.array([search_field(search.xs, search.ys, e, 1.0 + 3 * length, 4.0, length) for e in eps])
    assert np.corrcoef(here, near)[0, 1] > 0.95 and abs(np.corrcoef(here, far)[0, 1]) < 0.15


def test_the_field_search_reads_the_field_within_its_lattice_s_error() -> None:
    """The draws interpolate the field on its lattice: within (h / l)^2 / 8 of the field's range
    everywhere (h = l / 20), and at the lattice's points the field itself."""
    search = FieldSearch((10.0, 8.0), 1.0)
    search.begin(np.random.default_rng(4))
    points = np.random.default_rng(5).uniform((-0.9, -0.9), (10.9, 8.9), size=(500, 2))
    exact = np.array([search_field(search.xs, search.ys, search.weights, x, y, 1.0) for x, y in points])
    read = np.array([search.at(x, y) for x, y in points])
    bound = (1 / FieldSearch.LATTICE_STEPS) ** 2 / 8 * (exact.max() - exact.min())
    assert np.abs(read - exact).max() < bound
    x, y = float(search.px[37]), float(search.py[91])
    assert search.at(x, y) == pytest.approx(
        search_field(search.xs, search.ys, search.weights, x, y, 1.0), abs=1e-12
    )


def test_held_search_holds_each_draw_for_a_zeta_number_of_periods() -> None:
    p = zeta_hold_probabilities(4)
    assert p == pytest.approx(np.array([1, 1 / 4, 1 / 9, 1 / 16]) / (1 + 1 / 4 + 1 / 9 + 1 / 16))
    search, replay = HeldSearch(4), np.random.default_rng(5)
    rng = np.random.default_rng(5)
    search.begin(rng)
    zs = [search.z(rng, obs()) for _ in range(30)]
    expected: list[float] = []  # the same draws by hand: a value, then its hold from the zeta pmf
    while len(expected) < 30:
        value = float(replay.standard_normal())
        expected += [value] * (1 + int(replay.choice(4, p=p)))
    assert zs == expected[:30]
    search.begin(rng)  # a new trial starts a new hold
    assert search.left == 0
    runs, lengths = HeldSearch(20), []
    rng = np.random.default_rng(1)
    runs.begin(rng)
    last, n = runs.z(rng, obs()), 1
    for _ in range(40000):
        z = runs.z(rng, obs())
        if z == last:
            n += 1
        else:
            lengths.append(n)
            last, n = z, 1
    share = np.bincount(lengths, minlength=21)[1:] / len(lengths)
    assert share[:3] == pytest.approx(zeta_hold_probabilities(20)[:3], abs=0.01)
    z = np.array([runs.z(rng, obs()) for _ in range(20000)])
    assert abs(z.mean()) < 0.1 and abs(z.std() - 1.0) < 0.1


def test_after_goal_annealing_starts_the_clock_at_the_first_goal() -> None:
    learner = make_learner(anneal="after_goal")
    learner.net.add(np.zeros(N_INPUTS), 0.0, -1.0)
    learner._current = 0

    def finish(outcome: Outcome) -> None:
        learner._steps = [Step(0, np.zeros(N_INPUTS), 0.0, -1.0)]
        learner.end(SimpleNamespace(outcome=outcome, bias_calls=0, neurons=1, total_reinforcement=-1.0))

    for _ in range(5):
        finish(Outcome.COLLISION)
    learner.act(obs())
    assert learner._sigma == pytest.approx(search_width(-1.0, 0, learner.cfg))  # T(0) after 5 failures
    finish(Outcome.GOAL)  # trial n = 5 is the first goal
    finish(Outcome.COLLISION)
    finish(Outcome.COLLISION)
    assert learner.first_goal == 5 and learner.trial == 8
    learner.act(obs())
    assert learner._sigma == pytest.approx(search_width(-1.0, 3, learner.cfg))  # T(8 - 5)
    snap = make_learner(anneal="after_goal")
    assert snap.snapshot().first_goal is None
    taken = learner.snapshot()
    learner.first_goal = None
    learner.restore(taken)
    assert learner.first_goal == 5


def test_a_failure_is_charged_the_failure_utility() -> None:
    learner = make_learner(failure_utility=-8.0)
    learner.begin(obs())
    learner.net.utilities[0] = -2.0
    learner.act(obs())
    learner.feedback(-1.0, obs(x=1.05), Outcome.VIRTUAL_COLLISION)
    delta = -1.0 + CFG.gamma * -8.0 - -2.0  # -1.4: above Δ, no split
    assert learner.net.utilities[0] == pytest.approx(-2.0 + CFG.eta_p * delta)
    goal = make_learner(failure_utility=-8.0)
    goal.begin(obs())
    goal.act(obs())
    goal.feedback(-1.0, obs(x=1.05), Outcome.GOAL)  # the goal is no failure: u = 0 after it
    assert goal.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * (-1.0 - -0.2))


@pytest.mark.parametrize("outcome", [Outcome.COLLISION, Outcome.VIRTUAL_COLLISION])
def test_a_crash_far_below_the_split_threshold_is_charged_not_split(outcome: Outcome) -> None:
    learner = make_learner(failure_utility=-30.0)
    learner.begin(obs())
    learner.net.move(0, learner.net.centres[0] + 0.01)  # the winner's centre off the situation
    learner.act(obs())
    learner.feedback(-3.0, obs(x=1.05), outcome)
    delta = -3.0 + CFG.gamma * -30.0 - -0.2  # -11.8, far below Δ = -1.5
    assert learner.net.size == 1  # no split: the failure is charged to the neuron that drove into it
    assert learner.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * delta)
    plain = make_learner()  # failure_utility 0, the paper's rule: a large TD error splits
    plain.begin(obs())
    plain.net.move(0, plain.net.centres[0] + 0.01)
    plain.act(obs())
    plain.feedback(-3.0, obs(x=1.05), outcome)
    assert plain.net.size == 2 and plain.net.utilities[0] == pytest.approx(-0.2)


def test_the_step_limit_is_a_failure_where_failures_are_charged() -> None:
    charged = make_learner(failure_utility=-30.0)  # as the count cells count it: a failed trial
    charged.begin(obs())
    charged.act(obs())
    charged.feedback(-0.5, obs(), Outcome.STEP_LIMIT)
    delta = -0.5 + CFG.gamma * -30.0 - -0.2
    assert charged.net.size == 1 and charged.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * delta)
    plain = make_learner()  # no failure utility: the cut-off trial bootstraps from its own neuron
    plain.begin(obs())
    plain.act(obs())
    plain.feedback(-0.5, obs(), Outcome.STEP_LIMIT)
    delta = -0.5 + CFG.gamma * -0.2 - -0.2
    assert plain.net.utilities[0] == pytest.approx(-0.2 + CFG.eta_p * delta)


def test_a_split_move_is_the_new_neurons() -> None:
    """After an error-driven split the step names the neuron split off, so the goal's prototype
    replacement writes the move's action there and leaves the old neuron's prototype alone."""
    learner = make_learner()
    learner.begin(obs())
    learner.net.move(0, learner.net.centres[0] + 0.01)  # the winner's centre off the situation
    a = learner.act(obs())
    learner.feedback(-3.0, obs(x=1.05), Outcome.GOAL)  # delta = -2.8, below the split threshold
    assert learner.net.size == 2 and learner._steps[0].neuron == 1
    p0 = float(learner.net.prototypes[0])
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=2, total_reinforcement=-3.0))
    assert learner.net.prototypes[1] == pytest.approx(a) and learner.net.prototypes[0] == p0
    assert learner.net.goal_trials[0] == 0 and learner.net.goal_trials[1] == 1


@pytest.mark.parametrize(("replacement", "expected"), [("last", [-0.1, 0.25]), ("mean", [0.1, 0.25])])
def test_a_neuron_won_several_moves_takes_its_last_or_their_mean_action(
    replacement: str, expected: list[float]
) -> None:
    learner = make_learner(replacement=replacement)
    learner.net.add(np.zeros(N_INPUTS), 0.0, -1.0)
    learner.net.add(np.ones(N_INPUTS), 0.0, -1.0)
    learner._steps = [
        Step(0, np.zeros(N_INPUTS), 0.3),
        Step(1, np.zeros(N_INPUTS), 0.25),
        Step(0, np.zeros(N_INPUTS), 0.1),
        Step(-1, np.zeros(N_INPUTS), 0.2),  # greedy mode's novel situation: no neuron's
        Step(0, np.zeros(N_INPUTS), -0.1),
    ]
    learner.replace_prototypes(learner._steps)
    assert list(learner.net.prototypes[:2]) == pytest.approx(expected)
    assert list(learner.net.weights[:2]) == [0.0, 0.0]


def test_consolidation_pulls_prototypes_toward_a_goal_trial_short_of_the_best() -> None:
    learner = make_learner(consolidate=0.25)
    for k in range(2):
        learner.net.add(np.full(N_INPUTS, k), 0.0, -1.0)
    learner.r_max = -2.0
    learner.net.weights[:2] = 0.1
    learner._steps = [Step(0, np.zeros(N_INPUTS), 0.2, -1.5), Step(1, np.zeros(N_INPUTS), -0.3, -1.5)]
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=2, total_reinforcement=-3.0))
    assert list(learner.net.prototypes[:2]) == pytest.approx([0.05, -0.075])  # p + 0.25 (a - p)
    assert list(learner.net.weights[:2]) == [0.1, 0.1] and learner.r_max == -2.0
    learner._steps = [Step(0, np.zeros(N_INPUTS), 0.2, -5.0)]
    learner.end(SimpleNamespace(outcome=Outcome.COLLISION, bias_calls=0, neurons=2, total_reinforcement=-5.0))
    assert learner.net.prototypes[0] == pytest.approx(0.05)  # a failure pulls nothing
    plain = make_learner()
    plain.net.add(np.zeros(N_INPUTS), 0.0, -1.0)
    plain.r_max = -2.0
    plain._steps = [Step(0, np.zeros(N_INPUTS), 0.2, -3.0)]
    plain.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=1, total_reinforcement=-3.0))
    assert plain.net.prototypes[0] == 0.0  # the paper's: only a new best R replaces


def test_a_situation_near_a_known_one_inherits_its_prototype() -> None:
    """Σ = 0.005 < d <= Σ_i = 0.02: a new neuron with the nearest one's prototype and no bias
    call; farther, the bias's action as in the paper."""
    learner = make_learner(sigma_inherit=0.02)
    learner.begin(obs(x=1.0))
    learner.net.prototypes[0] = -0.25
    learner.act(obs(x=1.0))
    learner.feedback(-0.1, obs(x=2.0), Outcome.RUNNING)  # d = (1.0 / 10)^2 = 0.01
    assert learner.net.size == 2 and learner.bias_calls == 1
    assert learner.net.prototypes[1] == -0.25 and learner.net.utilities[1] == -0.2
    learner.act(obs(x=2.0))
    learner.feedback(-0.1, obs(x=4.0), Outcome.RUNNING)  # d = 0.04 from the nearest: novel
    assert learner.net.size == 3 and learner.bias_calls == 2 and learner.net.prototypes[2] == 0.1
    learner.greedy = True
    learner.begin(obs(x=5.0))  # near neuron 2 (d = 0.01): it acts, the bias is not asked
    assert learner.act(obs(x=5.0)) == pytest.approx(0.1) and learner.bias_calls == 0
    with pytest.raises(ValueError, match="sigma_inherit: expected 0 \\(off\\) or > sigma_width"):
        LearnerConfig(sigma_inherit=0.004)


def test_failed_trials_widen_the_search_in_their_cells() -> None:
    """N counts the failed trials through each 1 m cell (once per trial); sigma grows by
    1 + ν sqrt(N) there, and a trial that reached the goal counts nothing."""
    learner = make_learner(count_gain=0.5)
    learner.net.add(np.zeros(N_INPUTS), 0.0, -1.0)
    x = situation(np.full(5, 2.0), 0.0, 1.5, 4.5, (10.0, 8.0), CFG.depth_scale_m)  # cell (1, 4)
    for outcome in (Outcome.COLLISION, Outcome.VIRTUAL_COLLISION, Outcome.STEP_LIMIT, Outcome.COLLISION):
        cell = learner._cell(1.5, 4.5)
        learner._steps = [Step(0, x, 0.0, -1.0, cell), Step(0, x, 0.0, -1.0, cell)]  # counted once
        learner.end(SimpleNamespace(outcome=outcome, bias_calls=0, neurons=1, total_reinforcement=-2.0))
    learner._steps = [Step(0, x, 0.0, -1.0, (1, 4))]
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=1, total_reinforcement=-1.0))
    assert learner.fail_counts[1, 4] == 4 and learner.fail_counts.sum() == 4
    learner._current = 0
    learner.act(SimpleNamespace(depths=np.full(5, 2.0), pose=Pose(1.5, 4.5, 0.0), theta=0.0, bumped=False))
    assert learner._sigma == pytest.approx(search_width(-1.0, 5, learner.cfg) * (1 + 0.5 * 2.0))
    learner.act(SimpleNamespace(depths=np.full(5, 2.0), pose=Pose(7.5, 4.5, 0.0), theta=0.0, bumped=False))
    assert learner._sigma == pytest.approx(search_width(-1.0, 5, learner.cfg))  # a cell no failure crossed
    assert learner._steps[-2].cell == (1, 4) and learner._steps[-1].cell == (7, 4)  # as the moves counted
    with pytest.raises(ValueError, match="count_cell_m: expected > 0"):
        LearnerConfig(count_cell_m=0.0)


def test_an_unknown_search_is_refused_not_taken_for_the_field() -> None:
    from trc.method.learner.search import make_search

    cfg = dataclasses.replace(LearnerConfig(), exploration="field")
    object.__setattr__(cfg, "exploration", "ornstein-uhlenbeck")  # past the config's own check
    with pytest.raises(ValueError, match="make_search: exploration: expected one of 'field', .*'ornstein"):
        make_search(cfg, (10.0, 8.0))


def test_a_long_run_whose_search_vanishes_stays_finite() -> None:
    """Past trial 700 or so T(n) = 0.3 x 0.9^n is below 1e-30 rad/s: the draw is then no search
    at all (``SEARCH_FLOOR_RPS``), and the weights stay finite instead of dividing the rounding of
    s - mu by a vanishing sigma."""
    learner = make_learner(t_decay=0.9, f_center=0.0)
    learner.trial = 1000
    learner.begin(obs())
    learner.net.weights[0] = 0.0123  # a mean the rounding of p + mu - p misses
    for k in range(30):
        learner.act(obs(x=1.0 + 0.01 * k))
        learner.feedback(0.5 if k % 2 else -0.5, obs(x=1.0 + 0.01 * (k + 1)), Outcome.RUNNING)
    assert np.isfinite(learner.net.weights[: learner.net.size]).all()
    assert learner._sigma == 0.0


def test_the_actor_learns_only_from_positive_td_errors_where_asked() -> None:
    for update, moves in (("always", True), ("positive", False)):
        learner = make_learner(actor_update=update)
        learner.begin(obs())
        learner.act(obs())
        learner.feedback(-1.0, obs(x=1.001), Outcome.RUNNING)  # delta = -1 + 0.3 u - u < 0, no split
        assert bool(learner.net.weights[0] != 0.0) is moves
    with pytest.raises(ValueError, match="LearnerConfig.actor_update: expected one of 'always', 'positive'"):
        LearnerConfig(actor_update="sometimes")


def test_self_imitation_drives_the_best_route_again_after_a_failure() -> None:
    learner = make_learner(imitate=True)
    for k in range(3):
        learner.net.add(np.full(N_INPUTS, float(k)), 0.1 * k, -1.0)
    learner._steps = [Step(0, np.zeros(N_INPUTS), 0.2, -0.5), Step(2, np.zeros(N_INPUTS), -0.1, -0.5)]
    learner.end(SimpleNamespace(outcome=Outcome.GOAL, bias_calls=0, neurons=3, total_reinforcement=-1.0))
    assert learner.best_path.tolist() == [0, 2]
    learner.net.weights[:3] = 0.05  # the search's means drift after the route was found
    learner._steps = [Step(1, np.zeros(N_INPUTS), 0.0, -3.0)]
    learner.end(SimpleNamespace(outcome=Outcome.COLLISION, bias_calls=0, neurons=3, total_reinforcement=-3.0))
    assert learner.net.weights[:3].tolist() == [0.0, 0.05, 0.0]  # the best route's neurons reset
    assert learner.net.prototypes[[0, 2]].tolist() == pytest.approx([0.2, -0.1])


def test_the_actor_updates_and_the_replacements_are_small_objects_chosen_by_name() -> None:
    from trc.method.learner.actor import ACTOR_UPDATES
    from trc.method.learner.replacement import REPLACEMENTS

    always, positive = ACTOR_UPDATES["always"], ACTOR_UPDATES["positive"]
    assert always.learns(-1.0) and always.learns(0.0) and always.learns(0.5)
    assert positive.learns(0.5) and not positive.learns(0.0) and not positive.learns(-1.0)
    neuron = np.array([2, 0, 2, 5, 0], dtype=np.int64)
    action = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    neurons, last = REPLACEMENTS["last"](neuron, action)
    assert neurons.tolist() == [0, 2, 5] and last == pytest.approx([0.5, 0.3, 0.4])
    neurons, mean = REPLACEMENTS["mean"](neuron, action)
    assert neurons.tolist() == [0, 2, 5] and mean == pytest.approx([0.35, 0.2, 0.4])
    with pytest.raises(ValueError, match="LearnerConfig.actor_update: expected one of 'always', 'positive'"):
        LearnerConfig(actor_update="sometimes")
    with pytest.raises(ValueError, match="LearnerConfig.replacement: expected one of 'last', 'mean'"):
        LearnerConfig(replacement="first")


class Waypointer:
    """A bias that steers towards a waypoint the test moves, as the map bias does when its plan changes."""

    def __init__(self) -> None:
        self.point = (5.0, 4.0)

    def __call__(self, o: object) -> float:
        return 0.1

    def waypoint(self, pose: Pose) -> tuple[float, float]:
        return self.point


def test_the_plan_situation_adds_the_waypoint_s_bearing_and_a_changed_plan_is_novel() -> None:
    bias = Waypointer()
    learner = Learner(
        LearnerConfig(**{**PRESETS["paper"], "situation": "plan", "plan_weight": 0.5}),
        (10.0, 8.0),
        bias=bias,
        trainer_terms=lambda o: -0.2,
        rng=np.random.default_rng(0),
    )
    o = obs()  # at (1, 4) heading east: the waypoint (5, 4) lies at bearing 0
    x = learner.situation_of(o)
    assert x.shape == (N_INPUTS + 2,)
    assert x[:N_INPUTS] == pytest.approx(situation(o.depths, 0.0, 1.0, 4.0, (10.0, 8.0), CFG.depth_scale_m))
    assert x[N_INPUTS:] == pytest.approx([0.5 / math.pi, 0.0])
    learner.begin(o)
    learner.act(o)
    learner.feedback(-0.1, obs(), Outcome.RUNNING)  # the same place and plan: the same neuron
    assert learner.net.size == 1 and learner.bias_calls == 1
    bias.point = (1.0, 8.0)  # the plan turned 90 degrees: (2 sin 45 deg 0.5 / pi)^2 = 0.05 > Σ
    learner.act(obs())
    learner.feedback(-0.1, obs(), Outcome.RUNNING)
    assert learner.net.size == 2 and learner.bias_calls == 2
    assert learner.net.centres[1, N_INPUTS:] == pytest.approx([0.0, 0.5 / math.pi])
    # with the paper's situation a changed plan changes nothing the learner sees
    paper = make_learner()
    assert paper.situation_of(o).shape == (N_INPUTS,)


def test_the_plan_situation_without_a_planning_bias_is_eq3() -> None:
    plan, paper = make_learner(situation="plan"), make_learner()
    o = obs(theta=0.5)
    assert plan.situation_of(o) == pytest.approx(paper.situation_of(o))
    assert plan.situation_of(o).shape == (N_INPUTS,)
    with pytest.raises(ValueError, match="situation"):
        LearnerConfig(situation="map")
