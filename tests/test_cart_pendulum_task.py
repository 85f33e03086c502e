"""``models.cart_pendulum.Task`` and ``observation_layout`` as the contract of
``UAct/CartPendulumSync-v0``: the layout names the env's observation entries, the task
sizes the spaces and orbit and changes per episode where the spaces allow, and the
reference controller is built from ``(Params, Task, ControlSpec)`` without an env (its
reading of the state by block name: ``test_orbits_transverse.py``)."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.baselines.orbital_stabilization import make_cart_pendulum_sync_controller
from uact_gym.models import cart_pendulum as cp
from uact_gym.models.interface import ControlSpec, ObservationBlock, layout


def episode_observations(env, controller, seed, steps):
    """The observations of ``steps`` steps under ``controller`` from ``seed``."""
    obs, _ = env.reset(seed=seed)
    observations = [obs]
    for t in range(steps):
        action, _ = controller.predict(obs, episode_start=t == 0)
        obs, _, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        if terminated or truncated:
            break
    return observations


@pytest.mark.parametrize("n_carts", [1, 2, 4])
def test_the_layout_names_each_observation_entry_after_its_state_entry(n_carts):
    """Block ``b``'s entry i is the state entry named ``b_{i+1}`` (state_names sized by the task)."""
    env = gym.make("UAct/CartPendulumSync-v0", n_carts=n_carts).unwrapped
    obs, info = env.reset(seed=3)
    assert env.observation_layout == cp.observation_layout(cp.Task(n_carts=n_carts))
    assert env.observation_space.shape == (4 * n_carts,) and env.action_space.shape == (n_carts,)
    for block in env.observation_layout:
        for i, value in enumerate(obs[env.observation_layout.slice(block.name)]):
            assert value == np.float32(info["state"][env.state_names.index(f"{block.name}_{i + 1}")])


def test_a_task_reset_moves_the_orbit_and_the_next_plain_reset_restores_it():
    env = gym.make("UAct/CartPendulumSync-v0", n_carts=2).unwrapped
    target = cp.sync_orbit(cp.Params(), 2, 0.15, 4.5)
    _, info = env.reset(seed=0, options={"task": {"amplitude": 0.15, "period": 4.5}, "state": target.state(1.0)})
    assert info["metrics"]["orbit_distance"] < 1e-9 and abs(info["metrics"]["amplitude"] - 0.15) < 1e-9
    assert env.task.amplitude == 0.15 and env.orbit is target
    _, info = env.reset(seed=0, options={"state": target.state(1.0)})
    assert env.task == env.nominal_task and abs(env.orbit.amplitude - 0.2) < 1e-9
    assert info["metrics"]["orbit_distance"] > 0.01


def test_n_carts_cannot_change_for_one_episode():
    env = gym.make("UAct/CartPendulumSync-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="n_carts"):
        env.reset(options={"task": {"n_carts": 2}})
    assert env.task.n_carts == 3 and len(env.state_names) == 12


def test_controller_built_without_an_env_acts_as_the_env_made_one():
    """From (Params, Task, ControlSpec) alone, on a non-default task: the same actions on the
    observations of a closed-loop episode."""
    task = cp.Task(n_carts=2, amplitude=0.15)
    env = gym.make("UAct/CartPendulumSync-v0", n_carts=2, amplitude=0.15, m=0.8)
    made = baselines.make(env)
    observations = episode_observations(env, made, seed=1, steps=150)
    spec = ControlSpec(cp.observation_layout(task), -np.full(2, 10.0), np.full(2, 10.0), 0.01)
    alone = make_cart_pendulum_sync_controller(cp.Params(m=0.8), task, spec)
    made.reset()
    for t, obs in enumerate(observations):
        np.testing.assert_array_equal(alone.predict(obs, episode_start=t == 0)[0],
                                      made.predict(obs, episode_start=t == 0)[0])


def test_state_blocks_the_layout_lacks_raise_value_error():
    task = cp.Task(n_carts=2)
    spec = ControlSpec(layout(ObservationBlock("x", 2, "m"), ObservationBlock("theta", 2, "rad")),
                       -np.ones(2), np.ones(2), 0.01)
    with pytest.raises(ValueError, match="x_dot"):
        make_cart_pendulum_sync_controller(cp.Params(), task, spec)
