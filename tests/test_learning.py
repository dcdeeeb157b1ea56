"""The method learns: a few trials in the simulator teach the critic and the actor something a
learner with a broken update could not have."""

from __future__ import annotations

import numpy as np

from hal import World
from hal.sim import SimRobot
from trc.cli.backends import sim_factory
from trc.experiment.run.evaluation import evaluate
from trc.experiment.run.config import TrainConfig, trial_seed
from trc.experiment.run.training import make_learner, train
from trc.method.agent import Agent


def test_the_critic_learns_the_return_to_go(open_world: World) -> None:
    """After 5 trials the utilities along the fifth predict its discounted return
    G_t = sum_k gamma^k r(t + k) better than they did when their neurons were made (the
    trainer's terms there, the starting point of eq. 8): TD learning (eqs. 8-10) moves them
    toward r + gamma u'. A learner whose utilities are never updated keeps the two errors equal;
    with the update the error is 0.4-0.7 of the initial one on seeds 0-3."""
    for seed in (0, 2):
        cfg = TrainConfig(seed=seed)
        learner = make_learner(open_world, cfg)
        made: list[float] = []  # the utility each neuron was made with, in the order they were made
        terms = learner.trainer_terms

        def recorded(obs, terms=terms, made=made):  # type: ignore[no-untyped-def]
            made.append(float(terms(obs)))
            return made[-1]

        learner.trainer_terms = recorded
        with SimRobot(open_world) as robot:
            agent = Agent(robot, open_world)
            for n in range(1, 6):
                last = agent.run_trial(learner, seed=trial_seed(seed, n))
        assert last.outcome.value == "goal" and len(learner._steps) == last.steps
        steps = [st for st in learner._steps if st.neuron >= 0]
        gamma = cfg.learner.gamma
        ret, to_go = 0.0, []
        for st in reversed(steps):
            ret = st.r + gamma * ret
            to_go.append(ret)
        g = np.array(to_go[::-1])
        js = [st.neuron for st in steps]
        learned = np.abs(learner.net.utilities[js] - g).mean()
        initial = np.abs(np.array(made)[js] - g).mean()
        assert learned < 0.8 * initial, (seed, learned, initial)


def test_without_the_bias_the_actor_learns_a_route_to_the_goal(open_world: World, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """With zero prototypes the greedy robot drives straight on and hits the arena's wall (the
    goal lies 25 deg to its left); 20 trials of search and the prototype replacement of a trial
    that reached the goal teach it a route there, on 3 of 4 seeds at least (on 120 Hz physics:
    seeds 1-3; seed 0 reaches the goal in 4 of its trials, but its greedy run ends in a virtual
    collision). The replacement does it: with eqs. 9-12 off the route is found too, so the
    updates themselves are tested apart (``test_the_actor_and_the_critic_learn...``)."""
    learned = 0
    for seed in range(4):
        cfg = TrainConfig(trials=20, seed=seed, no_bias=True)
        untrained = make_learner(open_world, cfg)
        before = evaluate(open_world, untrained, sim_factory(), cfg, home_only=True)[0].greedy
        assert before.outcome.value == "collision"
        result = train(open_world, tmp_path / f"run{seed}", cfg, sim_factory())
        assert any(r.outcome == "goal" for r in result.rows)
        after = evaluate(open_world, result.learner, sim_factory(), cfg, home_only=True)[0].greedy
        learned += after.outcome.value == "goal" and after.total_reinforcement > before.total_reinforcement
    assert learned >= 3


def _one_situation_run(trials: int, monkeypatch=None, off: bool = False):  # type: ignore[no-untyped-def]
    """A learner in one situation for ``trials`` one-move trials; the move earns r = -|a - 0.25|
    and ends the trial (a crash, so no prototype is replaced): only eqs. 8-12 can teach it."""
    from types import SimpleNamespace

    from hal import Pose
    from trc.method.learner import learner as learner_module
    from trc.method.learner.config import LearnerConfig
    from trc.method.learner.learner import Learner
    from trc.method.trainer import Outcome

    if off:  # learning off: eqs. 9-12 leave u and w as they are (as eta = beta = 0 would)
        monkeypatch.setattr(learner_module, "utility_update", lambda u, delta, cfg: u)
        monkeypatch.setattr(learner_module, "weight_update", lambda w, delta, e, cfg: w)
    cfg = LearnerConfig(exploration="step", t_decay=1.0, f_slope=0.0, beta_r=0.05, beta_p=0.01)
    learner = Learner(
        cfg, (10.0, 8.0), bias=lambda o: 0.0, trainer_terms=lambda o: -1.0, rng=np.random.default_rng(3)
    )
    here = SimpleNamespace(depths=np.full(5, 2.0), pose=Pose(5.0, 4.0, 0.0), theta=0.0, bumped=False)
    rewards = []
    for _ in range(trials):
        learner.begin(here)
        a = learner.act(here)
        rewards.append(-abs(a - 0.25))
        learner.feedback(rewards[-1], here, Outcome.COLLISION)
        learner.end(
            SimpleNamespace(
                outcome=Outcome.COLLISION, bias_calls=0, neurons=0, total_reinforcement=rewards[-1]
            )
        )
    return learner, rewards


def test_the_actor_and_the_critic_learn_from_the_reinforcement_alone(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """In one situation whose best turn rate is 0.25 rad/s above the prototype (0), REINFORCE
    (eqs. 11-12) moves the mean of the search, w, toward it, and TD (eqs. 8-10) the utility
    toward the reinforcement earned: the last 100 of 400 moves earn more than the first 100 (by
    0.047 rad/s on this seed). With learning off (u and w never updated) none of this happens, and
    this test fails."""
    learner, rewards = _one_situation_run(400)
    assert learner.net.size == 1
    assert 0.12 < learner.net.weights[0] < 0.4  # toward 0.25 from 0
    assert abs(learner.net.utilities[0] - np.mean(rewards[-50:])) < 0.15  # from -1 toward what it earns
    assert np.mean(rewards[-100:]) > np.mean(rewards[:100]) + 0.03
    frozen, frozen_rewards = _one_situation_run(400, monkeypatch, off=True)
    assert frozen.net.weights[0] == 0.0 and frozen.net.utilities[0] == -1.0
    assert not np.mean(frozen_rewards[-100:]) > np.mean(frozen_rewards[:100]) + 0.03
