"""The orbit tasks' ``reward="approach"``: a signal from the start on, never below 0, and the
reference controller's orbit earns nearly the most per step."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the envs)
from uact_gym.evaluation.policies import load_policy

ORBIT_IDS = ("UAct/CartPendulumSync-v1", "UAct/SphericalPendulum-v1")


def _episode(env, policy, seed):
    """(rewards, reward terms per step, the last info) of one episode."""
    obs, info = env.reset(seed=seed)
    if policy is not None and hasattr(policy, "reset"):
        policy.reset()
    rewards, terms, done = [], [], False
    while not done:
        action = policy.predict(obs)[0] if policy is not None else env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        terms.append(info["reward_terms"])
        done = terminated or truncated
    return np.array(rewards), terms, info


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_start_spread_gets_a_signal_the_default_orbit_term_does_not_give(env_id):
    approach, default = gym.make(env_id, reward="approach").unwrapped, gym.make(env_id).unwrapped
    zero = np.zeros(approach.action_space.shape, np.float32)
    default_orbit, approach_terms = [], []
    for seed in range(40):
        _, info = approach.reset(seed=seed)
        default.reset(seed=seed)
        approach_terms.append(approach._reward(info["state"], zero)[1]["approach"])
        default_orbit.append(default._reward(info["state"], zero)[1]["orbit"])
    # most starts lie where the default's orbit term is nil (the transverse distance ≈ 1 there)
    assert np.mean(np.array(default_orbit) < 1e-3) > 0.5
    assert min(approach_terms) > 0.03  # 0.3 e^(-d): d < 2.3 over the start spread


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_every_reward_lies_in_0_1_and_is_its_terms_sum_so_ending_early_never_pays(env_id):
    env = gym.make(env_id, reward="approach")
    env.action_space.seed(3)
    for seed in range(3):  # random bang-bang-ish forces: the pendulums fall within a second
        rewards, terms, info = _episode(env, None, seed)
        assert info.get("failure") == "pendulum fell"
        assert np.all(rewards >= 0.0) and np.all(rewards <= 1.0)
        for reward, step_terms in zip(rewards, terms):
            assert set(step_terms) == {"approach", "orbit", "force"}
            assert step_terms["force"] <= 0.0
            assert reward == pytest.approx(sum(step_terms.values()), abs=1e-12)


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_reference_controller_earns_nearly_the_most_once_on_the_orbit(env_id):
    env = gym.make(env_id, reward="approach")
    rewards, _, info = _episode(env, load_policy("analytic", env), seed=0)
    assert info["is_success"] and len(rewards) == env.unwrapped.max_episode_steps
    last_period = env.unwrapped.steps_for(env.unwrapped.task.period)
    assert rewards[-last_period:].mean() > 0.9  # the most any step can earn is 1
    assert rewards[:10].mean() < 0.15  # and far from it at the start: the reward ranks the approach


def test_an_effort_weight_that_could_make_the_reward_negative_is_refused():
    with pytest.raises(ValueError, match="force_cost"):
        gym.make("UAct/CartPendulumSync-v1", reward="approach", force_cost=1.5)
    gym.make("UAct/CartPendulumSync-v1", force_cost=1.5)  # the default reward subtracts it: allowed
