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


def test_figures_read_the_observation_by_block_name_not_by_position():
    """The same episode recorded with its blocks in another order (observations permuted to
    match) draws the same curves: the figures find Ω, Γ and θ̇ through the layout."""
    import dataclasses

    import numpy as np

    from uact_gym.evaluation.figures import heavy_top as figures
    from uact_gym.models.interface import ObservationLayout

    env = gym.make("UAct/HeavyTop-v0", episode_time=0.3)
    episode = run_episode(env, baselines.make(env), seed=1)
    layout = episode.layout
    order = ("rotor_rates", "gamma", "omega")
    shuffled = ObservationLayout(tuple(layout.block(name) for name in order))
    permuted = dataclasses.replace(
        episode, observations=np.concatenate([layout.get(episode.observations, n) for n in order], axis=1),
        layout_data=shuffled.as_dict(), metrics={})  # no metrics: the tilt comes from Γ too
    assert not np.array_equal(permuted.observations, episode.observations)
    for draw in (figures.tilt_and_gamma, lambda e: figures.tilt_many([e])):
        drawn = []
        for e in (dataclasses.replace(episode, metrics={}), permuted):
            fig = draw(e)
            drawn.append([np.asarray(line.get_ydata(), dtype=float) for ax in fig.axes for line in ax.get_lines()])
            plt.close(fig)
        assert len(drawn[0]) == len(drawn[1]) > 0
        for a, b in zip(*drawn):
            np.testing.assert_array_equal(a, b)
