"""``UAct/Diver-v1``'s success: the dive's task at water entry (``success="held"``).

Task ``"profile"``: both joint errors within ``success_tracking`` (0.15 rad) from take-off to
entry; task ``"entry"``: the state at t_f, the trunk within 3° of the commanded entry angle
and both joints within 0.15 rad of straight. The generic held-time checks of
``tests/test_success_held.py`` cover the default task; these cover what the numbers mean.
"""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.baselines.computed_torque import DiverController
from uact_gym.models import diver as model
from uact_gym.wrappers import ActionNoise


def fly(env, controller, seed):
    """The infos of one flight of ``controller`` (``None``: zero torques) from ``seed``."""
    obs, info = env.reset(seed=seed)
    infos, done = [info], False
    while not done:
        action = controller.predict(obs, episode_start=len(infos) == 1)[0] if controller else np.zeros(2)
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        done = terminated or truncated
    return infos


def test_v1_entry_is_the_state_at_entry_and_only_there():
    env = gym.make("UAct/Diver-v1", task="entry")
    for seed in range(2):
        infos = fly(env, baselines.make(env), seed)
        assert infos[-1]["time"] == pytest.approx(1.5) and "failure" not in infos[-1]
        assert abs(infos[-1]["metrics"]["entry_error"]) < math.radians(3.0)
        assert infos[-1]["is_success"] and infos[-1]["metrics"]["held_time"] == 0.0
        assert not any(info["is_success"] for info in infos[:-1])


def test_doing_nothing_nearly_enters_but_misses_by_more_than_3_degrees():
    # the straight body's free spin turns Ω₀ t_f = 3 rad, near the default π
    for seed in range(3):
        infos = fly(gym.make("UAct/Diver-v1", task="entry"), None, seed)
        miss = abs(infos[-1]["metrics"]["entry_error"])
        assert math.radians(3.0) < miss < 0.2 and np.all(np.abs(infos[-1]["state"][3:5]) < 0.05), miss
        assert not infos[-1]["is_success"]


def test_an_entry_angle_out_of_reach_is_not_a_success():
    # the full fold turns the default diver about 2π at most: 3π is out of reach
    env = gym.make("UAct/Diver-v1", task="entry", entry_angle=3 * math.pi)
    infos = fly(env, baselines.make(env), seed=0)
    assert infos[-1]["metrics"]["entry_error"] < -2.0 and not infos[-1]["is_success"]


@pytest.mark.parametrize("task", ["profile", "entry"])
def test_v1_counts_the_reference_under_action_noise(task):
    # σ = 20 N·m shakes the joints by 0.04–0.12 rad: v0's profile tolerance (0.05 rad)
    # fails most of these flights, v1's does not
    v0, v1 = [], []
    for version, results in ((0, v0), (1, v1)):
        env = ActionNoise(gym.make(f"UAct/Diver-v{version}", task=task), 0.05)
        controller = baselines.make(env)
        for seed in range(3):
            results.append(fly(env, controller, seed)[-1]["is_success"])
    assert all(v1), v1
    if task == "profile":
        assert not all(v0), v0


def test_a_fold_to_90_percent_of_the_profile_fails():
    env = gym.make("UAct/Diver-v1")
    base = env.unwrapped
    short = dataclasses.replace(base.task, profile_amplitude=tuple(0.9 * a for a in base.task.profile_amplitude))
    infos = fly(env, DiverController(base.params, short, layout=base.observation_layout), seed=0)
    worst = max(info["metrics"]["tracking_error"] for info in infos)
    assert 0.15 < worst < 0.25 and "failure" not in infos[-1]
    assert not infos[-1]["is_success"]


def test_a_flight_cut_before_entry_never_succeeds():
    for task in ("profile", "entry"):
        env = gym.make("UAct/Diver-v1", task=task, episode_time=1.0)
        infos = fly(env, baselines.make(env), seed=0)
        assert infos[-1]["time"] == pytest.approx(1.0) and not any(info["is_success"] for info in infos)


def test_the_tolerances_are_checked_task_settings_with_v0_defaults():
    task = model.Task()
    assert (task.success_tracking, task.success_entry_angle, task.success_entry_limbs) == (0.05, 0.1, 0.1)
    v1 = gym.make("UAct/Diver-v1").unwrapped.task
    assert (v1.success, v1.success_tracking, v1.success_entry_angle, v1.success_entry_limbs) == ("held", 0.15, math.pi / 60, 0.15)
    for name in ("success_tracking", "success_entry_angle", "success_entry_limbs"):
        for bad in (0.0, -0.1, math.nan):
            with pytest.raises(ValueError, match=name):
                model.Task(**{name: bad})
