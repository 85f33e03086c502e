"""An ``Episode`` records the task settings and the observation layout its env ran with
(beside params and env kwargs), carries them through JSON, and figures rebuilt from a
saved episode draw with them."""

import json

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines, systems
from uact_gym.evaluation.figures import heavy_top as heavy_top_figures
from uact_gym.evaluation.rollout import Episode, load_episode, run_episode, save_episode
from uact_gym.evaluation.summary import episode_record
from uact_gym.models import heavy_top as model
from uact_gym.models.interface import ObservationLayout

TOP = "UAct/HeavyTop-v0"


def _top_episode(reset_options=None, **kwargs):
    env = gym.make(TOP, **{"episode_time": 0.3, **kwargs})
    try:
        episode = run_episode(env, baselines.make(env), seed=3, reset_options=reset_options)
        return episode, env.unwrapped.task.as_dict(), env.unwrapped.observation_layout
    finally:
        env.close()


def test_an_episode_of_a_migrated_env_records_exactly_its_task_and_layout():
    episode, task, layout = _top_episode(success_tilt=0.02, max_torque=1.5)
    assert episode.task == task
    assert episode.task["success_tilt"] == 0.02 and episode.task["max_torque"] == 1.5
    assert episode.task["fall_angle"] == model.Task().fall_angle  # an untouched field, at its default
    assert episode.layout == layout == model.observation_layout(model.Task(success_tilt=0.02, max_torque=1.5))
    assert episode.task_settings(model.Task) == model.Task(success_tilt=0.02, max_torque=1.5)
    # the blocks read back the columns the env wrote
    np.testing.assert_array_equal(episode.observed("gamma"), episode.observations[:, 3:6])
    np.testing.assert_allclose(episode.observed("omega"), episode.states[:, model.OMEGA], rtol=1e-6, atol=1e-6)


class _Zero:
    """A policy acting 0 (the middle of every shipped env's action bounds)."""

    def __init__(self, env):
        self.shape = env.action_space.shape

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(self.shape, dtype=np.float32), state


@pytest.mark.parametrize("env_id", systems.ids())
def test_every_migrated_env_records_its_task_and_layout_through_json(env_id):
    env = gym.make(env_id, max_episode_steps=3)
    base = env.unwrapped
    if base.task_cls is None:
        pytest.skip(f"{env_id} declares no Task yet")
    episode = run_episode(env, _Zero(env), seed=1)
    assert episode.task == base.task.as_dict() and episode.layout == base.observation_layout
    assert episode.observations.shape[1] == episode.layout.size
    back = Episode.from_dict(json.loads(json.dumps(episode.as_dict())))
    assert back.task == episode.task and back.layout == episode.layout
    assert back.task_settings(base.task_cls) == base.task
    env.close()


def test_a_reset_override_of_the_task_is_what_the_episode_records_and_setting_prefers():
    episode, task, _ = _top_episode(reset_options={"task": {"success_tilt": 0.05}}, success_tilt=0.02)
    assert episode.env_kwargs["success_tilt"] == 0.02  # what gym.make was given...
    assert episode.task["success_tilt"] == 0.05 == task["success_tilt"]  # ...and what the episode ran with
    assert episode.setting("success_tilt") == 0.05
    assert episode.setting("episode_time") == 0.3  # not a task field: the env kwarg


def test_the_record_round_trips_through_json():
    episode, _, _ = _top_episode(success_tilt=0.02, I3bar=0.015)
    back = Episode.from_dict(json.loads(json.dumps(episode.as_dict())))
    assert back.task == episode.task and back.params == episode.params and back.env_kwargs == episode.env_kwargs
    assert isinstance(back.task["tilt_range"], tuple)  # a vector comes back as the tuple it was
    assert back.layout == episode.layout
    for name in ("times", "states", "observations", "actions", "rewards"):
        np.testing.assert_array_equal(getattr(back, name), getattr(episode, name))
    assert back.metrics.keys() == episode.metrics.keys()
    for name, series in episode.metrics.items():
        np.testing.assert_array_equal(back.metrics[name], series)
    assert (back.seed, back.success, back.failure, back.state_names) == \
        (episode.seed, episode.success, episode.failure, episode.state_names)
    record = json.loads(json.dumps(episode_record(episode)))
    assert record["task"]["success_tilt"] == 0.02 and record["params"]["I3bar"] == 0.015
    assert ObservationLayout.from_dict(record["layout"]) == episode.layout


def test_an_episode_without_task_or_layout_says_so():
    episode = Episode(env_id="X-v0", policy_name="p", seed=0, state_names=(), action_names=(),
                      times=np.zeros(1), states=np.zeros((1, 0)), observations=np.zeros((1, 0)),
                      actions=np.zeros((0, 0)), rewards=np.zeros(0), metrics={}, reward_terms={}, success=False,
                      failure=None, terminated=False, seconds_per_action=0.0)
    with pytest.raises(ValueError, match="records no observation layout"):
        episode.layout
    with pytest.raises(ValueError, match="records no task"):
        episode.task_settings(model.Task)
    with pytest.raises(ValueError, match="missing"):
        Episode.from_dict({"env_id": "X-v0"})


def test_a_figure_rebuilt_from_a_saved_episode_uses_its_task_and_params(tmp_path):
    """success_tilt and max_torque (Task) and Ī₃ (Params) off their defaults: the saved and
    reloaded episode draws the success line, the torque bound and Ω₃ᵉ = Π·Γ/Ī₃ with them."""
    episode, _, _ = _top_episode(success_tilt=0.03, max_torque=1.5, I3bar=0.015)
    loaded = load_episode(save_episode(episode, tmp_path / "episode.json"))
    fig = heavy_top_figures.tilt_and_gamma(loaded)
    ax_tilt, _, ax_omega, _, ax_torque = fig.axes
    (success,) = [line for line in ax_tilt.get_lines() if line.get_label() == "success tilt"]
    assert list(success.get_ydata()) == [0.03, 0.03]
    bounds = sorted(float(line.get_ydata()[0]) for line in ax_torque.get_lines() if line.get_label() == "±max_torque")
    assert bounds == [-1.5, 1.5]
    (spin,) = [line for line in ax_omega.get_lines() if line.get_label().startswith("Ω₃ᵉ")]
    # the env's own metric, from the exact state with its Params; the figure's from the float32
    # observation: equal to that rounding
    np.testing.assert_allclose(spin.get_ydata(), episode.metrics["equilibrium_spin"], rtol=1e-5, atol=1e-5)
    # Π·Γ is conserved: with the episode's Ī₃ the line is flat (float32 noise); the default
    # Ī₃ = 0.01 would draw a drifting one
    default = [model.equilibrium_spin(model.Params(), w, g, r) for w, g, r in
               zip(loaded.observed("omega"), loaded.observed("gamma"), loaded.observed("rotor_rates"))]
    assert np.ptp(spin.get_ydata()) < 1e-5 < 1e-4 < np.ptp(default)
    plt.close(fig)
    fig = heavy_top_figures.tilt_many([loaded])
    assert [float(line.get_ydata()[0]) for line in fig.axes[0].get_lines()[1:]] == [0.03]
    plt.close(fig)


def test_uact_eval_writes_the_task_and_layout_into_episodes_json(tmp_path):
    from uact_gym.evaluation.cli import main

    assert main([TOP, "--episodes", "1", "--no-plots", "--out", str(tmp_path),
                 "--env-kwarg", "episode_time=0.2", "--env-kwarg", "success_tilt=0.02"]) == 0
    (row,) = json.loads((tmp_path / "episodes.json").read_text())
    env = gym.make(TOP, episode_time=0.2, success_tilt=0.02)
    assert row["task"] == json.loads(json.dumps(env.unwrapped.task.as_dict()))
    assert ObservationLayout.from_dict(row["layout"]) == env.unwrapped.observation_layout
