"""The 2kπ task as data (``models.two_k_pi.Task``): a reset may switch the task for one
episode and then runs exactly the episode of an env made for it; settings that define the
action space are refused; the default episode length follows the task and the Params."""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.models import two_k_pi as model


def _episode(env, steps=150, **reset):
    """Observations, rewards, success flags and hold metrics of ``steps`` seeded random actions."""
    obs, info = env.reset(seed=5, **reset)
    rng = np.random.default_rng(5)
    rows = [np.concatenate([obs, [info["metrics"]["hold_tilt"]]])]
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        rows.append(np.concatenate([obs, [reward, info["is_success"], info["metrics"]["hold_tilt"],
                                          info["metrics"]["centre_error"]]]))
        if terminated or truncated:
            break
    return rows


@pytest.mark.parametrize("switch", ["stabilize", {"name": "cycle", "hold_time": 0.1}, {"workspace_radius": 0.3}])
def test_a_reset_switches_the_task_for_one_episode_as_an_env_made_for_it(switch):
    settings = {"name": switch} if isinstance(switch, str) else switch
    kwargs = {("task" if k == "name" else k): v for k, v in settings.items()}
    env = gym.make("UAct/2kPi-v0").unwrapped
    made = gym.make("UAct/2kPi-v0", **kwargs).unwrapped
    switched = _episode(env, options={"task": switch})
    assert env.task == model.Task(**settings) and env.schedule.segments == made.schedule.segments
    expected = _episode(made)
    assert len(switched) == len(expected)
    for a, b in zip(switched, expected):
        np.testing.assert_array_equal(a, b)
    plain = gym.make("UAct/2kPi-v0").unwrapped
    again = _episode(env)  # the next plain reset: the constructor's task again
    assert env.task == model.Task()
    for a, b in zip(again, _episode(plain)):
        np.testing.assert_array_equal(a, b)


def test_a_reset_cannot_change_the_actuation_which_defines_the_action_space():
    env = gym.make("UAct/2kPi-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actuation.*action space"):
        env.reset(options={"task": {"actuation": "torque"}})
    assert env.task.actuation == "velocity" and env.model.actuator("yaw").gainprm[0] == env.speed_loop_gains[0]


def test_the_default_episode_length_follows_the_task_and_the_params():
    for name in ("swingup", "stabilize"):
        assert gym.make("UAct/2kPi-v0", task=name).unwrapped.episode_time == 4.0
    for g in (9.81, 9.81 / 4):
        env = gym.make("UAct/2kPi-v0", task="cycle", hold_time=0.7, g=g).unwrapped
        T = model.SwingUpReference(model.Params(g=g)).T
        assert env.episode_time == pytest.approx(2 * T + 0.7 + 1.5, rel=1e-15)
        assert env.hold_window == (T, T + 0.7) and env.fall_start == T + 0.7
    # the hold ends where the cycle's fall starts; the swing-up holds for good
    assert model.Task(name="cycle").hold_window(1.0) == (1.0, 3.0)
    assert model.Task(name="swingup").hold_window(1.0) == (1.0, math.inf)


def test_the_layout_names_the_documented_observation():
    layout = model.observation_layout(model.Task())
    assert layout.structure() == {"joint_angles": 3, "joint_rates": 3, "pendulum_direction": 3,
                                  "pendulum_direction_rate": 3, "time": 1}
    low, high = layout.bounds()
    assert np.flatnonzero(np.isfinite(low)).tolist() == [6, 7, 8, 12]
    assert low[12] == 0.0 and np.all(low[6:9] == -1.0) and np.all(high[6:9] == 1.0)
    for name in model.TASKS:  # the same observation for every task
        assert model.observation_layout(model.Task(name=name)) == layout
