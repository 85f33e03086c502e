"""The ``-v1`` ids' success (``success="held"``): the task's tolerance held without a break
for the last ``success_window`` seconds.

For every id with a later version: its spaces are those of ``-v0``; along episodes of the
reference controller and of zero actions, ``info["metrics"]["held_time"]`` grows by one
control period per step while the tolerance holds and restarts at 0 when it starts
holding again, and ``is_success`` is "held now and for at least the window" — with the
tolerance recomputed here from ``info`` by each system's documented formula (``TOLERANCE``
below), not read from the env. The reference controller succeeds on the nominal task;
doing nothing does not. ``-v0`` is untouched: no ``held_time`` metric.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym
from uact_gym import baselines, systems


def heavy_top(env, info):
    return info["metrics"]["tilt"] < env.task.success_tilt


def unicycle(env, info):
    # v1: |θ| < 0.1 rad and |φ̇ − φ̇_d| < 0.75 rad/s + 10 % of |φ̇_d|
    lean, speed_error = info["metrics"]["lean"], info["metrics"]["speed_error"]
    command = info["state"][3] - speed_error
    return abs(lean) < 0.1 and abs(speed_error) < 0.75 + 0.1 * abs(command)


#: id -> the tolerance at one step, from info (each system's documented v1 criterion)
TOLERANCE = {
    "UAct/Unicycle-v1": unicycle,
    "UAct/HeavyTop-v1": heavy_top,
}

LATER = [env_id for s in systems.SYSTEMS for env_id, _, _ in s.registered()[1:]]


def test_every_later_version_has_its_tolerance_written_here():
    assert set(LATER) == set(TOLERANCE)
    assert set(uact_gym.LATEST_ENV_IDS) <= set(uact_gym.ALL_ENV_IDS)


def run(env_id, policy, seed):
    env = gym.make(env_id)
    controller = baselines.make(env) if policy == "reference" else None
    obs, info = env.reset(seed=seed)
    infos = [info]
    done = False
    while not done:
        action = controller.predict(obs, episode_start=len(infos) == 1)[0] if controller else np.zeros(env.action_space.shape)
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        done = terminated or truncated
    return env.unwrapped, infos


@pytest.mark.parametrize("env_id", LATER)
def test_spaces_are_those_of_the_first_version(env_id):
    first = gym.make(systems.get(env_id).env_id)
    later = gym.make(env_id)
    assert later.observation_space == first.observation_space and later.action_space == first.action_space
    assert later.unwrapped.observation_layout == first.unwrapped.observation_layout
    _, info = first.reset(seed=0)
    assert "held_time" not in info["metrics"]


@pytest.mark.parametrize("policy", ["reference", "zero"])
@pytest.mark.parametrize("env_id", LATER)
def test_success_is_the_tolerance_held_for_the_window(env_id, policy):
    env, infos = run(env_id, policy, seed=1)
    dt, window = env.control_period, env._success_window
    held_before = False
    for k, info in enumerate(infos):
        held = bool(TOLERANCE[env_id](env, info)) and "failure" not in info
        expected_time = (infos[k - 1]["metrics"]["held_time"] + dt) if held and held_before and k > 0 else 0.0
        assert math.isclose(info["metrics"]["held_time"], expected_time, abs_tol=1e-9), (k, info["metrics"])
        assert info["is_success"] == (held and info["metrics"]["held_time"] >= window - 1e-9), k
        held_before = held


@pytest.mark.parametrize("env_id", LATER)
def test_the_reference_controller_succeeds_and_doing_nothing_does_not(env_id):
    successes = [run(env_id, "reference", seed)[1][-1]["is_success"] for seed in range(3)]
    assert all(successes), successes
    assert not run(env_id, "zero", seed=0)[1][-1]["is_success"]
