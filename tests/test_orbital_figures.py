"""The evaluator's figures of the two orbital-stabilization envs draw what they claim:
one angle curve per pendulum over a log panel of the orbit distance."""

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.evaluation.figures import figures_for
from uact_gym.evaluation.rollout import run_episode


@pytest.mark.parametrize("env_id,kwargs,n_angles", [("UAct/CartPendulumSync-v0", {"n_carts": 4}, 4),
                                                     ("UAct/SphericalPendulum-v0", {}, 2)])
def test_angles_figure_has_one_curve_per_angle_and_log_distance(env_id, kwargs, n_angles):
    env = gym.make(env_id, episode_time=2.0, **kwargs)
    episode = run_episode(env, baselines.make(env), seed=0, policy_name="reference")
    (name, fn, many), = figures_for(env_id)
    assert name == "angles_and_orbit_distance" and not many
    fig = fn(episode)
    ax_angles, ax_log = fig.axes
    assert len(ax_angles.get_lines()) == n_angles + 2  # plus the ±amplitude guides
    assert ax_log.get_yscale() == "log"
    np.testing.assert_allclose(ax_log.get_lines()[0].get_ydata(), episode.metrics["orbit_distance"])
    plt.close(fig)
