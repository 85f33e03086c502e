"""The unicycle's success: the step criterion of ``-v0`` (|θ| < 0.05 rad, speed error below
0.2 rad/s) as Task fields, and ``-v1``'s tolerance held (|θ| < 0.1 rad, speed error below
0.75 rad/s + 10 % of the command, for the last 1 s) on runs that tell them apart."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.models import unicycle as model


def test_the_default_task_is_v0s_step_criterion():
    task = model.Task()
    assert task.speed_tolerance(0.0) == task.speed_tolerance(5.0) == 0.2
    assert task.on_task(0.049, -0.199, 5.0) and task.on_task(-0.049, 0.199, 0.0)
    assert not task.on_task(0.05, 0.0, 0.0) and not task.on_task(0.0, 0.2, 5.0)


def test_the_speed_tolerance_grows_with_the_command():
    task = model.Task(success_lean=0.1, success_speed=0.75, success_speed_fraction=0.1)
    assert task.speed_tolerance(0.0) == 0.75
    assert task.speed_tolerance(-5.0) == task.speed_tolerance(5.0) == pytest.approx(1.25)
    assert task.on_task(0.09, 1.2, -5.0) and not task.on_task(0.09, 1.2, 0.0)
    assert not task.on_task(0.1, 0.0, 0.0)


@pytest.mark.parametrize("kwargs, name", [
    (dict(success_lean=0.0), "success_lean"), (dict(success_lean=0.5), "success_lean"),  # below fall_angle
    (dict(fall_angle=0.3, initial_lean=0.1, success_lean=0.4), "success_lean"),
    (dict(success_speed=0.0), "success_speed"), (dict(success_speed_fraction=-0.1), "success_speed_fraction"),
    (dict(success_speed=float("nan")), "success_speed"),
])
def test_bad_success_settings_raise_naming_the_setting(kwargs, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        model.Task(**kwargs)


def run(env_id, seed=0, ignore_command=False, **kwargs):
    """The reference controller's episode; ``ignore_command``: it is told the command is 0."""
    env = gym.make(env_id, **kwargs)
    controller = baselines.make(env)
    command = env.unwrapped.observation_layout.index("speed_command")
    obs, info = env.reset(seed=seed)
    done, first = False, True
    while not done:
        if ignore_command:
            obs = obs.copy()
            obs[command] = 0.0
        obs, _, terminated, truncated, info = env.step(controller.predict(obs, episode_start=first)[0])
        first, done = False, terminated or truncated
    return info


def test_scenario_3s_steady_speed_error_fails_v0_and_passes_v1():
    # rolling at 5 rad/s with θ_d = 0 leaves a steady speed error of ≈ 0.3 rad/s (the slides')
    v0, v1 = run("UAct/Unicycle-v0", scenario=3), run("UAct/Unicycle-v1", scenario=3)
    assert 0.2 < abs(v0["metrics"]["speed_error"]) < 0.5 and not v0["is_success"]
    assert v1["is_success"] and v1["metrics"]["held_time"] >= 4.0  # from ≈ 5 s on, when the speed is reached


def test_a_rider_who_balances_but_ignores_the_command_does_not_succeed():
    kwargs = dict(wheel_speed_command=2.0)
    assert run("UAct/Unicycle-v1", **kwargs)["is_success"]
    info = run("UAct/Unicycle-v1", ignore_command=True, **kwargs)
    assert "failure" not in info and abs(info["metrics"]["lean"]) < 0.1  # upright, still
    assert abs(info["metrics"]["speed_error"]) > 1.5 and not info["is_success"]
    assert info["metrics"]["held_time"] == 0.0


def test_v1_keeps_v0s_rollout():
    a, b = run("UAct/Unicycle-v0", seed=3), run("UAct/Unicycle-v1", seed=3)
    assert np.array_equal(a["state"], b["state"]) and a["metrics"]["lean"] == b["metrics"]["lean"]
