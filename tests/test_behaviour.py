"""train/behaviour.py: a trained run's behaviour in one of its env's metrics."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import behaviour  # noqa: E402


def test_episode_stats_are_mean_min_and_the_fraction_below():
    stats = behaviour.episode_stats(np.array([3.0, 1.0, 0.5, 2.0]), below=1.5)
    assert stats == {"mean": 1.625, "min": 0.5, "fraction_below": 0.5, "steps": 4}
    with pytest.raises(ValueError, match="non-finite"):
        behaviour.episode_stats(np.array([1.0, np.nan]), below=1.0)
    with pytest.raises(ValueError, match="non-empty"):
        behaviour.episode_stats(np.array([]), below=1.0)


@pytest.fixture(scope="module")
def untrained_run(tmp_path_factory):
    """An untrained PPO on 2kPi-v1 saved as a run folder: it cannot swing up the pendulum."""
    import gymnasium as gym
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3 import PPO

    import uact_gym  # noqa: F401

    folder = tmp_path_factory.mktemp("run")
    PPO("MlpPolicy", RescaleAction(gym.make("UAct/2kPi-v1"), -1.0, 1.0), seed=0, device="cpu").save(folder / "model.zip")
    (folder / "meta.json").write_text(json.dumps({"env_id": "UAct/2kPi-v1", "algo": "ppo", "seed": 0, "timesteps": 0}))
    return folder


def test_an_untrained_policy_leaves_the_pendulum_below_the_horizontal(untrained_run):
    result = behaviour.run_behaviour(untrained_run, "tilt", np.pi / 2, seeds=[5])
    (episode,) = result["episodes"]
    assert episode["fraction_below"] == 0.0 and episode["min"] > np.pi / 2  # it starts hanging (tilt ≈ π)
    with pytest.raises(ValueError, match="no metric 'height'"):
        behaviour.run_behaviour(untrained_run, "height", 0.0, seeds=[5])


def test_the_checkpoint_curve_scores_every_checkpoint_and_the_final_model(untrained_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(untrained_run, run)
    (run / "checkpoints").mkdir()
    shutil.copy(run / "model.zip", run / "checkpoints" / "model_0_steps.zip")  # saved at step 0, as the final one
    curve = behaviour.checkpoint_curve(run, "tilt", np.pi / 2, seeds=[5])
    assert curve == {"label": "ppo (the env's defaults)", "steps": [0], "fraction_below": [0.0]}


def test_on_an_orbit_env_each_episode_reports_the_swing_measured_from_its_turning_points(tmp_path):
    """An untrained PPO on CartPendulumSync-v1 lets the pendulums fall within a second: one
    entry per pendulum, none measured (a swing needs two turning points)."""
    import gymnasium as gym
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3 import PPO

    import uact_gym  # noqa: F401

    PPO("MlpPolicy", RescaleAction(gym.make("UAct/CartPendulumSync-v1"), -1.0, 1.0), seed=0, device="cpu").save(tmp_path / "model.zip")
    (tmp_path / "meta.json").write_text(json.dumps({"env_id": "UAct/CartPendulumSync-v1", "algo": "ppo", "seed": 0, "timesteps": 0}))
    (episode,) = behaviour.run_behaviour(tmp_path, "amplitude", 0.1, seeds=[5])["episodes"]
    assert episode["steps"] < 200  # fell (2 s at 0.01 s per step)
    assert episode["ended"] == "pendulum fell"
    assert episode["measured_swing"] == {"amplitude": [None] * 3, "period": [None] * 3}


def test_a_residual_run_acts_on_top_of_its_controller(tmp_path):
    """A residual PPO started at zero (its mean action 0) on CartPendulumSync-v1: run with its
    controller, as it was trained, it keeps the requested swing for the whole episode (the
    controller's own); run alone, as a plain run is, it would let the pendulums fall."""
    import gymnasium as gym
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3 import PPO

    import uact_gym  # noqa: F401
    from uact_gym.wrappers.analytic import ResidualControl
    from guided.residual import start_at_zero

    env_id = "UAct/CartPendulumSync-v1"
    model = PPO("MlpPolicy", RescaleAction(ResidualControl(gym.make(env_id), 0.05), -1.0, 1.0), seed=0, device="cpu")
    start_at_zero(model)
    model.save(tmp_path / "model.zip")
    (tmp_path / "meta.json").write_text(json.dumps({"env_id": env_id, "algo": "ppo", "seed": 0, "timesteps": 0,
                                                    "guide": "residual", "guide_kwargs": {"scale": 0.05, "start_at_zero": True}}))
    (episode,) = behaviour.run_behaviour(tmp_path, "amplitude", 0.1, seeds=[5])["episodes"]
    task = gym.make(env_id).unwrapped.task
    assert episode["steps"] == 2000 and episode["ended"] == "success"  # the controller's own orbit, held
    for amplitude, period in zip(episode["measured_swing"]["amplitude"], episode["measured_swing"]["period"]):
        assert abs(amplitude - task.amplitude) < task.success_amplitude * task.amplitude
        assert abs(period - task.period) < task.success_period * task.period
