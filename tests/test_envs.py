"""The Gymnasium environment: the checkers, seeding, and the same trial as the trial loop."""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trc.envs
from hal import WORLDS_DIR, NoiseLevel, Pose, World
from hal.sim import SimRobot
from trc.envs import GoalReachingEnv, ResidualBias
from trc.envs.observations import NavigationObservation
from trc.envs.rewards import NavigationReward, PaperReward
from trc.method.agent import Agent
from trc.method.bias import bias_turn_rate
from trc.method.controller import BiasController, Trial
from trc.method.learner.config import LearnerConfig
from trc.method.learner.rules import situation
from trc.method.observation import Observation
from trc.method.trainer import Outcome

PAPER = WORLDS_DIR / "paper.toml"


def turns(n: int) -> list[float]:
    """Actions in [-1, 1]: a slow weave, so an episode lasts some tens of steps."""
    return [0.8 * math.sin(k / 6.0) for k in range(n)]


def env_rollout(env: GoalReachingEnv, seed: int, actions: list[float]) -> dict[str, object]:
    obs, info = env.reset(seed=seed)
    observations, rewards = [obs], []
    for a in actions:
        obs, r, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        assert env.observation_space.contains(obs)
        observations.append(obs)
        rewards.append(float(r))
        if terminated or truncated:
            break
    return {"obs": np.array(observations), "rewards": rewards, "info": info, "steps": len(rewards)}


class Replay:
    """A controller that replays turn rates and records the situation of each observation."""

    def __init__(self, turn_rates: list[float], world: World) -> None:
        self.turn_rates, self.world = turn_rates, world
        self.situations: list[np.ndarray] = []
        self.k = 0

    def _see(self, obs: Observation) -> None:
        p = obs.pose
        x = situation(obs.depths, p.theta, p.x, p.y, self.world.arena, LearnerConfig().depth_scale_m)
        self.situations.append(x.astype(np.float32))

    def begin(self, obs: Observation) -> None:
        self._see(obs)

    def act(self, obs: Observation) -> float:
        self.k += 1
        return self.turn_rates[self.k - 1]

    def feedback(self, r: float, obs: Observation, outcome: Outcome) -> None:
        self._see(obs)

    def end(self, trial: Trial) -> None:
        pass


@pytest.mark.parametrize("reward", ["paper", "navigation"])
@pytest.mark.parametrize("observation", ["situation", "navigation"])
def test_both_checkers_pass_on_every_option(reward: str, observation: str) -> None:
    env = gymnasium.make(
        trc.envs.ENV_ID, world=str(PAPER), render_mode="rgb_array", reward=reward, observation=observation
    )
    check_env(env.unwrapped)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3's checker warns of what it finds wrong
        sb3.check_env(env.unwrapped, warn=True)
    assert env.spec is not None and env.spec.max_episode_steps == 300  # the trainer's step limit
    assert env.metadata["render_fps"] == 2.0  # one frame per 0.5 s control period
    env.close()


def nav_obs(distance: float, theta: float = 0.0, depths: float = 2.0) -> SimpleNamespace:
    return SimpleNamespace(goal_distance=distance, theta=theta, depths=np.full(5, depths))


def test_the_navigation_rewards_terms_against_hand_computed_values() -> None:
    """Tai, Paolo and Liu's reward as they give it; its potential-based variant: the shaping
    gamma Phi(s') - Phi(s), Phi = -2 d, Phi = 0 once ended, beside the bonus, the penalty and the
    step cost (gamma 0.99 by default)."""
    reward = NavigationReward()
    assert reward(nav_obs(5.0), nav_obs(4.85), Outcome.RUNNING, -0.3) == pytest.approx(2.0 * 0.15 - 0.01)
    assert reward(nav_obs(5.0), nav_obs(5.1), Outcome.RUNNING, -0.3) == pytest.approx(-0.2 - 0.01)
    assert reward(nav_obs(0.5), nav_obs(0.38), Outcome.GOAL, -0.1) == 10.0
    assert reward(nav_obs(3.0), nav_obs(2.9), Outcome.COLLISION, -3.0) == -10.0
    assert reward(nav_obs(3.0), nav_obs(2.9), Outcome.VIRTUAL_COLLISION, -1.0) == -10.0
    assert reward(nav_obs(3.0), nav_obs(2.85), Outcome.STEP_LIMIT, -1.0) == pytest.approx(0.29)
    assert PaperReward()(nav_obs(3.0), nav_obs(2.9), Outcome.COLLISION, -3.0) == -3.0
    custom = NavigationReward(arrival_bonus=5.0, collision_penalty=-2.0, progress_gain=1.0, step_cost=0.0)
    assert custom(nav_obs(3.0), nav_obs(2.9), Outcome.RUNNING, 0.0) == pytest.approx(0.1)
    shaped = NavigationReward(shaping="potential")
    assert shaped(nav_obs(5.0), nav_obs(4.85), Outcome.RUNNING, -0.3) == pytest.approx(
        0.99 * -2 * 4.85 + 2 * 5.0 - 0.01
    )
    assert shaped(nav_obs(0.5), nav_obs(0.38), Outcome.GOAL, -0.1) == pytest.approx(10.0 + 1.0)
    assert shaped(nav_obs(3.0), nav_obs(2.9), Outcome.COLLISION, -3.0) == pytest.approx(-10.0 + 6.0)
    # a step limit truncates the episode: its next state's potential stands
    assert shaped(nav_obs(3.0), nav_obs(2.85), Outcome.STEP_LIMIT, -1.0) == pytest.approx(
        0.99 * -5.7 + 6.0 - 0.01
    )
    with pytest.raises(ValueError, match="NavigationReward.collision_penalty: expected a finite number <= 0"):
        NavigationReward(collision_penalty=1.0)
    with pytest.raises(ValueError, match=r"NavigationReward.discount: expected a number in \(0, 1\], got 0"):
        NavigationReward(discount=0.0)
    with pytest.raises(
        ValueError, match="NavigationReward.shaping: expected difference or potential, got 'ng'"
    ):
        NavigationReward(shaping="ng")


@pytest.mark.parametrize("gamma", [0.95, 0.99, 1.0])
def test_the_potential_shaping_sums_to_the_same_over_any_path(gamma: float) -> None:
    """``navigation-potential``: over any episode the discounted shaping sums to gain d(0), crash or
    arrival, so it does not change which policy is best for the agent of that discount; Tai et
    al.'s difference does so only without a discount."""
    rng = np.random.default_rng(7)
    reward = NavigationReward(
        arrival_bonus=0.0, collision_penalty=0.0, step_cost=0.0, shaping="potential", discount=gamma
    )
    for end in (Outcome.GOAL, Outcome.COLLISION, Outcome.VIRTUAL_COLLISION):
        for _ in range(5):
            d = [6.0, *rng.uniform(0.5, 9.0, size=int(rng.integers(1, 40)))]
            outcomes = [Outcome.RUNNING] * (len(d) - 2) + [end]
            total = sum(
                gamma**t * reward(nav_obs(d[t]), nav_obs(d[t + 1]), o, 0.0) for t, o in enumerate(outcomes)
            )
            assert total == pytest.approx(2.0 * 6.0)
    tai = NavigationReward(arrival_bonus=0.0, collision_penalty=0.0, step_cost=0.0, discount=gamma)
    d = [6.0, 5.0, 6.0, 5.0, 4.0]  # an approach, a retreat, an approach, then a crash
    outcomes = [Outcome.RUNNING] * 3 + [Outcome.COLLISION]
    total = sum(gamma**t * tai(nav_obs(d[t]), nav_obs(d[t + 1]), o, 0.0) for t, o in enumerate(outcomes))
    assert total == pytest.approx(2.0 * (1 - gamma + gamma**2))  # the last step's progress unpaid


def test_the_navigation_observation_is_scaled_to_one() -> None:
    observe = NavigationObservation(2.0, (10.0, 8.0), 6.0)
    diagonal = math.hypot(10.0, 8.0)
    x = observe(nav_obs(diagonal / 4, theta=math.pi / 2, depths=0.5), previous_action=-0.25)
    assert x.dtype == np.float32 and x.shape == (8,)
    assert x.tolist() == pytest.approx([-0.5] * 5 + [-0.5, 0.5, -0.25])
    assert observe.space.contains(x)


def drive_return(env: GoalReachingEnv, controller: str, discount: float = 1.0) -> tuple[str, float, float]:
    """An episode from home driven straight on (``"straight"``) or by the bias: its outcome, its
    return (discounted by ``discount``) and the paper's R."""
    env.reset(seed=0)
    total, done, info, t = 0.0, False, {}, 0
    while not done:
        if controller == "straight":
            a = 0.0
        else:
            o = env.observation
            a = float(bias_turn_rate(o.depths, o.theta)) / env.turn_rate_limit
        _, r, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        total += discount**t * float(r)
        t += 1
        done = terminated or truncated
    return info["outcome"], total, info["total_reinforcement"]


def test_a_crash_scores_below_an_arrival_with_the_navigation_reward() -> None:
    """On paper.toml the straight run into the box beats the bias's path to the goal under the
    paper's reward, and returns less than it under both navigation rewards, discounted as the
    agent of each discount (0.95, the baselines' tuned gamma, and 0.99) discounts; the bound says
    when every crash returns less than every arrival."""
    paper = GoalReachingEnv(PAPER)
    crash_outcome, crash_paper, _ = drive_return(paper, "straight")
    goal_outcome, goal_paper, _ = drive_return(paper, "bias")
    paper.close()
    assert (crash_outcome, goal_outcome) == ("collision", "goal") and crash_paper > goal_paper
    for shaping, name in (("difference", "navigation"), ("potential", "navigation-potential")):
        for gamma in (0.95, 0.99):
            reward = NavigationReward(shaping=shaping, discount=gamma)
            nav = GoalReachingEnv(PAPER, reward=name, observation="navigation", navigation=reward)
            _, crash_nav, r_crash = drive_return(nav, "straight", gamma)
            _, goal_nav, r_goal = drive_return(nav, "bias", gamma)
            nav.close()
            assert crash_nav < goal_nav, (shaping, gamma)
            assert (r_crash, r_goal) == pytest.approx((crash_paper, goal_paper))  # info keeps R
    d0, step = math.hypot(9.0 - 1.0, 4.0 - 4.0), 0.3 * 0.5  # from home; the top speed's period [m]
    for gamma in (0.95, 0.99):  # potential-based: the rest's bound holds
        assert NavigationReward(shaping="potential", discount=gamma).crash_below_arrival(300, step, d0, 0.4)
    # by hand, for gamma 0.95: a crash at the first period returns -10; an arrival at the last
    # period -c (1 - 0.95^299) / 0.05 + 10 x 0.95^299, about -20 c: above -10 while c < 0.5, the
    # step cost at which waiting to crash pays as much as crashing at once
    assert NavigationReward(shaping="potential", step_cost=0.49, discount=0.95).crash_below_arrival(
        300, step, d0, 0.4
    )
    assert not NavigationReward(shaping="potential", step_cost=0.51, discount=0.95).crash_below_arrival(
        300, step, d0, 0.4
    )
    # Tai et al.'s without a discount: crash <= 2 x 8 - 10 = 6; arrival >= 2 (8 - 0.4 - 0.15) - c 300
    # + 10, above 6 while c < 18.9 / 300 = 0.063; with a discount an approach and a retreat pay,
    # and no bound holds
    assert NavigationReward(step_cost=0.0629, discount=1.0).crash_below_arrival(300, step, d0, 0.4)
    assert not NavigationReward(step_cost=0.0631, discount=1.0).crash_below_arrival(300, step, d0, 0.4)
    assert not NavigationReward(discount=0.95).crash_below_arrival(300, step, d0, 0.4)
    assert not NavigationReward(arrival_bonus=0.0, collision_penalty=0.0, discount=1.0).crash_below_arrival(
        300, step, d0, 0.4
    )


def test_the_options_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="reward: expected one of paper, navigation, navigation-potential, got 'sparse'"):
        GoalReachingEnv(PAPER, reward="sparse")
    with pytest.raises(ValueError, match="observation: expected one of situation, navigation, got 'rgb'"):
        GoalReachingEnv(PAPER, observation="rgb")
    with pytest.raises(ValueError, match="navigation: the navigation reward's constants"):
        GoalReachingEnv(PAPER, navigation=NavigationReward())  # with the paper's reward


def test_made_by_id_with_a_module_prefix_and_rendered() -> None:
    env = gymnasium.make("trc.envs:trc/GoalReaching-v0", render_mode="rgb_array")
    assert isinstance(env.unwrapped, GoalReachingEnv) and env.unwrapped.world.name == "paper"
    env.reset(seed=0)
    env.step(np.array([0.2], dtype=np.float32))
    picture = env.render()
    assert isinstance(picture, np.ndarray) and picture.dtype == np.uint8
    assert picture.ndim == 3 and picture.shape[2] == 3 and picture.shape[0] > 100
    assert len(np.unique(picture.reshape(-1, 3), axis=0)) > 10  # a picture, not a blank
    env.close()


def test_a_seeded_rollout_is_deterministic_and_the_trial_loops_trial() -> None:
    actions = turns(300)
    env = GoalReachingEnv(PAPER, noise=NoiseLevel.REALISTIC)
    first = env_rollout(env, 11, actions)
    again = env_rollout(env, 11, actions)
    other = env_rollout(env, 12, actions)  # another seed: other sensor errors
    env.close()
    assert first["steps"] > 10
    assert np.array_equal(first["obs"], again["obs"]) and first["rewards"] == again["rewards"]
    assert first["info"] == again["info"]
    assert not np.array_equal(first["obs"][: other["steps"]], other["obs"][: first["steps"]])
    info = first["info"]
    assert isinstance(info, dict) and set(info) >= {"outcome", "path_length_m", "path_efficiency"}

    world = env.world
    limit = env.turn_rate_limit
    replay = Replay([min(max(float(np.float32(a)), -1.0), 1.0) * limit for a in actions], world)
    with SimRobot(world, noise=NoiseLevel.REALISTIC.noise()) as robot:
        trial = Agent(robot, world).run_trial(replay, seed=11)
    assert trial.steps == first["steps"] and trial.outcome.value == info["outcome"]
    assert trial.rewards.tolist() == first["rewards"]
    assert np.array_equal(np.array(replay.situations), first["obs"])
    assert info["total_reinforcement"] == trial.total_reinforcement
    assert info["path_length_m"] == trial.path_length_m


def test_terminated_and_truncated_as_the_outcome_says() -> None:
    from trc.method.trainer import TrainerConfig

    env = GoalReachingEnv(PAPER, trainer=TrainerConfig(max_steps=5))
    result = env_rollout(env, 0, [0.0] * 10)
    assert result["steps"] == 5 and result["info"]["outcome"] == "step_limit"  # type: ignore[index]
    env.close()
    env = GoalReachingEnv(PAPER)
    env.reset(seed=0)
    while True:  # straight on into the box
        _, r, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["outcome"] == "collision" and float(r) <= -3.0
    assert info["path_efficiency"] is None and info["shortest_path_m"] == pytest.approx(8.12, abs=0.01)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(1, dtype=np.float32))
    env.close()


def test_reset_options_and_bad_input() -> None:
    env = GoalReachingEnv(PAPER)
    obs, _ = env.reset(seed=0, options={"start": [1.0, 2.0, 20.0]})
    assert obs[7] == pytest.approx(0.1) and obs[8] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="reset: options: expected 'start' or 'robot_seed', got 'goal'"):
        env.reset(options={"goal": 1})
    with pytest.raises(ValueError, match="reset: options: start"):
        env.reset(options={"start": [50.0, 2.0, 0.0]})
    # inside the box: refused as a world file's start is, before the robot is put there
    with pytest.raises(
        ValueError, match=r"start: expected the robot \(0.44 m around its centre\) clear of obstacles"
    ):
        env.reset(options={"start": [5.0, 4.4, 0.0]})
    with pytest.raises(ValueError, match="start: expected a start outside the goal"):
        env.reset(options={"start": [9.0, 4.1, 0.0]})
    # one unit, a world file's: a Pose (radians) is named, not read as degrees or let through
    with pytest.raises(ValueError, match=r"got a Pose \(heading in radians\): pass \[100, 100, 0\]"):
        env.reset(options={"start": Pose(100.0, 100.0, 0.0)})
    with pytest.raises(ValueError, match="start: expected \\[x, y, heading_deg\\], got 'home'"):
        env.reset(options={"start": "home"})
    for bad in (1.7, True, -1, "3"):
        with pytest.raises(ValueError, match="robot_seed: expected an integer >= 0"):
            env.reset(options={"robot_seed": bad})
    env.reset(options={"robot_seed": np.int64(3)})  # numpy's integers are integers
    env.reset(seed=0)
    with pytest.raises(ValueError, match="step: action: expected one finite number"):
        env.step(np.array([math.nan]))
    env.close()
    with pytest.raises(ValueError, match="noise: expected one of none, realistic, got 'loud'"):
        GoalReachingEnv(PAPER, noise="loud")


def test_an_action_that_is_no_number_a_speed_beyond_the_robot_and_a_closed_render_are_refused() -> None:
    """``step("0.5")`` was taken as 0.5; ``speed_mps=100`` was clamped to the robot's 0.5 m/s
    without a word; ``render`` after ``close`` raised PyBullet's own error where ``reset`` and
    ``step`` raise ``RobotClosedError``."""
    from hal import RobotClosedError

    env = GoalReachingEnv(PAPER, render_mode="rgb_array")
    env.reset(seed=0)
    for bad in ("0.5", ["0.5"], np.array(["0.5"]), True, np.array([True]), None, object()):
        with pytest.raises(ValueError, match="step: action: expected one finite number in \\[-1, 1\\]"):
            env.step(bad)  # type: ignore[arg-type]
    env.step(0.5)  # a plain number is one
    env.step([np.float32(-0.5)])
    env.close()
    with pytest.raises(RobotClosedError, match="the robot is closed"):
        env.step(np.zeros(1, dtype=np.float32))
    with pytest.raises(RobotClosedError, match="the robot is closed"):
        env.render()
    with pytest.raises(RobotClosedError, match="the robot is closed"):
        env.reset(seed=0)
    with pytest.raises(ValueError, match=r"speed_mps: expected more than 0 and at most the robot's 0.5 m/s"):
        GoalReachingEnv(PAPER, speed_mps=100.0)
    at_the_limit = GoalReachingEnv(PAPER, speed_mps=0.5)
    assert at_the_limit.agent.config.speed_mps == 0.5
    at_the_limit.close()


def test_a_zero_correction_on_the_map_bias_drives_its_path_on_the_map_it_keeps() -> None:
    """Residual on the map bias: c = 0 drives trial after trial what the map bias alone drives,
    its map kept across the episodes (on bias_trap.toml the first trial crashes into the trap
    and the second, on the map of the first, reaches the goal; a fresh map would crash again)."""
    from hal import SimConfig, load_world
    from hal.simconfig import PhysicsMode
    from trc.method.map.biases import BIASES

    kinematic, cfg = SimConfig(mode=PhysicsMode.KINEMATIC), BIASES["map"]
    world = load_world(WORLDS_DIR / "bias_trap.toml")

    def zero_correction(env: ResidualBias, seed: int) -> Trial:
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
            done = terminated or truncated
        return env.unwrapped.trial  # type: ignore[attr-defined, no-any-return]

    env = ResidualBias(GoalReachingEnv(world, robot_options={"config": kinematic}), bias=cfg)
    residual = [zero_correction(env, seed) for seed in (0, 1)]
    fresh = ResidualBias(GoalReachingEnv(world, robot_options={"config": kinematic}), bias=cfg)
    anew = zero_correction(fresh, 1)
    with SimRobot(world, config=kinematic) as robot:
        agent = Agent(robot, world)
        alone = BiasController(cfg, agent.make_bias(cfg))
        bias = [agent.run_trial(alone, seed=seed) for seed in (0, 1)]
    assert [t.outcome for t in residual] == [Outcome.COLLISION, Outcome.GOAL] == [t.outcome for t in bias]
    assert all(np.array_equal(r.actions, b.actions) for r, b in zip(residual, bias, strict=True))
    assert anew.outcome is Outcome.COLLISION  # the same start on an empty map
    env.close()
    fresh.close()


def test_a_zero_correction_drives_exactly_the_bias_path() -> None:
    env = ResidualBias(GoalReachingEnv(PAPER))
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        done = terminated or truncated
    residual = env.unwrapped.trial  # type: ignore[attr-defined]
    assert info["outcome"] == "goal"
    world = env.unwrapped.world  # type: ignore[attr-defined]
    with SimRobot(world) as robot:
        bias = Agent(robot, world).run_trial(BiasController(), seed=0)
    assert residual.steps == bias.steps
    assert np.array_equal(residual.actions, bias.actions)
    assert np.array_equal(residual.true_path, bias.true_path)
    # a correction does change the path
    env.reset(seed=0)
    _, _, _, _, _ = env.step(np.array([0.5], dtype=np.float32))
    moved = env.unwrapped.episode.actions[0]  # type: ignore[attr-defined]
    assert moved == pytest.approx(bias.actions[0] + 0.5 * env.unwrapped.turn_rate_limit, abs=1e-4)  # type: ignore[attr-defined]
    env.close()
