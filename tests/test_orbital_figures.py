"""The evaluator's figures of the two orbital-stabilization envs draw what they claim:
one angle curve per pendulum (the episode's recorded angles) with the task's ±amplitude,
over a log panel of the orbit distance."""

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.evaluation.figures import figures_for
from uact_gym.evaluation.rollout import Episode, run_episode

CASES = [("UAct/CartPendulumSync-v0", {"n_carts": 4, "amplitude": 0.15}, ["theta_1", "theta_2", "theta_3", "theta_4"]),
         ("UAct/SphericalPendulum-v0", {"amplitude": 0.25, "max_tilt": 0.9}, ["eps1", "eps2"])]


@pytest.mark.parametrize("env_id,kwargs,angles", CASES)
def test_angles_figure_has_one_curve_per_angle_and_log_distance(env_id, kwargs, angles):
    env = gym.make(env_id, episode_time=2.0, **kwargs)
    episode = run_episode(env, baselines.make(env), seed=0, policy_name="reference")
    (name, fn, many), = figures_for(env_id)
    assert name == "angles_and_orbit_distance" and not many
    fig = fn(episode)
    ax_angles, ax_log = fig.axes
    curves, guides = ax_angles.get_lines()[:len(angles)], ax_angles.get_lines()[len(angles):]
    for curve, state_name in zip(curves, angles):
        np.testing.assert_allclose(curve.get_ydata(), episode.state(state_name), rtol=1e-6, atol=1e-7)
    assert sorted(line.get_ydata()[0] for line in guides) == [-kwargs["amplitude"], kwargs["amplitude"]]
    assert ax_log.get_yscale() == "log"
    np.testing.assert_allclose(ax_log.get_lines()[0].get_ydata(), episode.metrics["orbit_distance"])
    plt.close(fig)


@pytest.mark.parametrize("env_id,kwargs,angles", CASES[:1])
def test_the_figure_survives_a_trip_through_json(env_id, kwargs, angles):
    """The recorded task and layout alone redraw it (the guides at the episode's amplitude)."""
    env = gym.make(env_id, episode_time=0.5, **kwargs)
    episode = Episode.from_dict(run_episode(env, baselines.make(env), seed=1).as_dict())
    (_, fn, _), = figures_for(env_id)
    fig = fn(episode)
    guides = fig.axes[0].get_lines()[len(angles):]
    assert sorted(line.get_ydata()[0] for line in guides) == [-kwargs["amplitude"], kwargs["amplitude"]]
    plt.close(fig)
