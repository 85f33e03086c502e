"""``models.spherical_pendulum.Task`` and ``observation_layout`` as the contract of
``UAct/SphericalPendulum-v0``: the layout describes the env's observation, a task reset
moves the orbit, and the reference controller is built from ``(Params, Task, ControlSpec)``
without an env (its reading of the state by block name: ``test_orbits_transverse.py``)."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.baselines.orbital_stabilization import make_spherical_pendulum_controller
from uact_gym.models import spherical_pendulum as sp
from uact_gym.models.interface import ControlSpec

BOUNDS = -np.full(2, 10.0), np.full(2, 10.0)


def test_the_layout_blocks_are_the_documented_state_entries():
    env = gym.make("UAct/SphericalPendulum-v0").unwrapped
    obs, info = env.reset(seed=2)
    named = dict(zip(env.state_names, info["state"].astype(np.float32)))
    blocks = env.observation_layout.split(obs)
    assert blocks["puck_position"].tolist() == [named["x1"], named["x2"]]
    assert blocks["angles"].tolist() == [named["eps1"], named["eps2"]]
    assert blocks["puck_velocity"].tolist() == [named["x1_dot"], named["x2_dot"]]
    assert blocks["angle_rates"].tolist() == [named["eps1_dot"], named["eps2_dot"]]


def test_a_task_reset_moves_the_orbit_and_refuses_a_tilt_limit_below_the_amplitude():
    env = gym.make("UAct/SphericalPendulum-v0").unwrapped
    target = sp.planar_orbit(sp.Params(), 0.15, 4.5)
    _, info = env.reset(seed=0, options={"task": {"amplitude": 0.15, "period": 4.5}, "state": target.state(2.0)})
    assert info["metrics"]["orbit_distance"] < 1e-9 and abs(info["metrics"]["amplitude"] - 0.15) < 1e-9
    with pytest.raises(ValueError, match="max_tilt"):
        env.reset(options={"task": {"max_tilt": 0.1}})
    assert env.orbit is target  # the refused reset changed nothing


def test_controller_built_without_an_env_acts_as_the_env_made_one():
    task = sp.Task(amplitude=0.15, period=4.5)
    env = gym.make("UAct/SphericalPendulum-v0", amplitude=0.15, period=4.5, M=1.5)
    made = baselines.make(env)
    alone = make_spherical_pendulum_controller(sp.Params(M=1.5), task,
                                               ControlSpec(sp.observation_layout(task), *BOUNDS, 0.01))
    obs, _ = env.reset(seed=1)
    for t in range(150):
        action, _ = made.predict(obs, episode_start=t == 0)
        np.testing.assert_array_equal(alone.predict(obs, episode_start=t == 0)[0], action)
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
