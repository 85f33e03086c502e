"""The HeavyTop figure module draws a recorded episode (the evaluator saves these)."""

import gymnasium as gym
import matplotlib.pyplot as plt

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.evaluation.figures import figures_for
from uact_gym.evaluation.rollout import run_episode


def test_figures_are_registered_and_draw_a_controlled_episode():
    env = gym.make("UAct/HeavyTop-v0", episode_time=0.5)
    episodes = [run_episode(env, baselines.make(env), seed=s, policy_name="reference") for s in range(2)]
    figures = figures_for("UAct/HeavyTop-v0")
    assert {name for name, _, _ in figures} == {"tilt_and_gamma", "tilt_many"}
    for name, fn, many in figures:
        fig = fn(episodes) if many else fn(episodes[0])
        assert fig.axes and all(ax.has_data() for ax in fig.axes if ax.get_label() != "<colorbar>")
        plt.close(fig)
