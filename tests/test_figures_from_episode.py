"""An ``Episode`` records what produced it (env id, env kwargs, the episode's Params), and
the figures rebuild their model from that record, not from defaults."""

import math

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.evaluation.figures import diver as diver_figures
from uact_gym.evaluation.figures import two_k_pi as two_k_pi_figures
from uact_gym.evaluation.rollout import Episode, run_episode
from uact_gym.models import diver as diver_model


def _controlled_episode(env_id, reset_options=None, **kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        return run_episode(env, baselines.make(env), seed=0, reset_options=reset_options)
    finally:
        env.close()


def _lines(ax, label):
    return [line for line in ax.get_lines() if line.get_label() == label]


def _vertical_lines(ax):
    return sorted(float(line.get_xdata()[0]) for line in ax.get_lines()
                  if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1])


def _two_k_pi_l_H(rod_length, rod_mass, tip_mass):
    """Equivalent length of the rod-and-tip physical pendulum pivoted at S: I_S / (m l_C)."""
    inertia_about_s = rod_mass * rod_length ** 2 / 3 + tip_mass * rod_length ** 2
    first_moment = rod_mass * rod_length / 2 + tip_mass * rod_length
    return inertia_about_s / first_moment


def test_an_episode_records_its_env_kwargs_and_its_per_episode_params():
    episode = _controlled_episode("UAct/Diver-v0", reset_options={"params": {"m2": 25.0}}, m1=20.0, t_f=0.2)
    assert episode.env_id == "UAct/Diver-v0"
    assert episode.env_kwargs == {"m1": 20.0, "t_f": 0.2}
    assert episode.params["m1"] == 20.0 and episode.params["m2"] == 25.0  # the reset's override
    assert episode.params["L1"] == 0.6  # an unchanged field, at the model's default
    assert episode.model_params(diver_model.Params).m2 == 25.0
    assert episode.setting("t_f") == 0.2 and episode.setting("task") == "profile"  # a kwarg, the env's default


def test_an_episode_without_params_is_refused_rather_than_drawn_with_defaults():
    episode = Episode(env_id="UAct/Diver-v0", policy_name="p", seed=0, state_names=(), action_names=(),
                      times=np.zeros(1), states=np.zeros((1, 0)), observations=np.zeros((1, 0)),
                      actions=np.zeros((0, 0)), rewards=np.zeros(0), metrics={}, reward_terms={}, success=False,
                      failure=None, terminated=False, seconds_per_action=0.0)
    with pytest.raises(ValueError, match="records no params"):
        diver_figures.snapshots(episode)
    with pytest.raises(ValueError, match="no task setting 'nope'"):
        episode.setting("nope")


def test_two_k_pi_figures_use_the_episodes_params_and_task():
    tip_mass = 0.08
    l_H = _two_k_pi_l_H(0.40, 0.06, tip_mass)
    assert abs(l_H - 0.35) > 0.01  # far from the default's l_H
    episode = _controlled_episode("UAct/2kPi-v0", task="stabilize", tip_mass=tip_mass, max_episode_steps=40)
    fig = two_k_pi_figures.paths(episode)
    ax = fig.axes[0]
    (reference,) = _lines(ax, "H^r (reference)")
    # stabilize: the reference holds H upright above O, at height l_H
    np.testing.assert_allclose(reference.get_xdata(), 0.0, atol=1e-12)
    np.testing.assert_allclose(reference.get_ydata(), l_H, rtol=1e-9)
    (h_line,), (s_line,) = _lines(ax, "H"), _lines(ax, "S")
    # H − S has length l_H along the rod; drawn in the x–z plane, the pendulum (near upright,
    # tilted by the start's ≤ 0.02 rad) loses at most 1 − cos(0.03) of it
    drawn = np.hypot(np.subtract(h_line.get_xdata(), s_line.get_xdata()),
                     np.subtract(h_line.get_ydata(), s_line.get_ydata()))
    assert np.all(drawn <= l_H * (1 + 1e-9)) and np.all(drawn >= l_H * math.cos(0.03))
    plt.close(fig)
    fig = two_k_pi_figures.tilt_and_distance(episode)
    assert _vertical_lines(fig.axes[0]) == []  # no swing-up: no t_c, no T
    plt.close(fig)


def test_two_k_pi_swing_up_times_follow_the_episodes_gravity():
    """T and t_c scale as sqrt(r / g) (the swing polynomial and s_c are fixed): a quarter g
    doubles both."""
    default = _controlled_episode("UAct/2kPi-v0", max_episode_steps=5)
    weak = _controlled_episode("UAct/2kPi-v0", g=9.81 / 4, max_episode_steps=5)
    marks = []
    for episode in (default, weak):
        fig = two_k_pi_figures.tilt_and_distance(episode)
        marks.append(_vertical_lines(fig.axes[0]))
        plt.close(fig)
    assert len(marks[0]) == 2  # t_c, then T (the hold starts)
    np.testing.assert_allclose(marks[1], 2 * np.array(marks[0]), rtol=1e-9)


def test_diver_profile_figure_draws_the_episodes_own_profile():
    amplitude, t_f = (1.0, 1.5), 1.2
    episode = _controlled_episode("UAct/Diver-v0", profile_amplitude=amplitude, t_f=t_f)
    fig = diver_figures.joint_angles(episode)
    ax_phi, ax_err, _ = fig.axes
    for label, a in zip(("hip φ₁ reference", "shoulder φ₃ reference"), amplitude):
        (line,) = _lines(ax_phi, label)
        t = np.asarray(line.get_xdata())
        np.testing.assert_allclose(line.get_ydata(), a * np.sin(np.pi * t / t_f) ** 2, atol=1e-12)
    assert "profile task" in fig._suptitle.get_text()
    plt.close(fig)


def test_diver_entry_figure_draws_the_commanded_entry_and_the_distance_from_straight():
    entry_angle = 3 * math.pi
    episode = _controlled_episode("UAct/Diver-v0", task="entry", entry_angle=entry_angle, takeoff_spin=4.0)
    fig = diver_figures.joint_angles(episode)
    ax_phi, ax_err, ax_rot = fig.axes
    theta = episode.state("theta")
    (target,) = [line for line in ax_rot.get_lines() if line.get_label().startswith("entry angle")]
    np.testing.assert_allclose(target.get_ydata(), (entry_angle - theta[0]) / (2 * math.pi))
    # the error panel shows |φ| (the entry asks for a straight body), not the distance to the profile
    errors = [np.asarray(line.get_ydata()) for line in ax_err.get_lines()]
    np.testing.assert_allclose(errors[0], np.maximum(np.abs(episode.state("phi1")), 1e-6))
    np.testing.assert_allclose(errors[1], np.maximum(np.abs(episode.state("phi3")), 1e-6))
    assert "entry task" in fig._suptitle.get_text()
    plt.close(fig)


@pytest.mark.parametrize("task", ["profile", "entry"])
def test_diver_snapshots_draw_the_episodes_body(task):
    """Legs of L1 = 0.9 m are drawn 0.9 m long, and each snapshot is centred on the mass
    centre of the episode's masses (m1 = 40 kg)."""
    L1, m1, m2, m3 = 0.9, 40.0, 70.0 / 3, 70.0 / 3
    episode = _controlled_episode("UAct/Diver-v0", task=task, L1=L1, m1=m1, t_f=0.4)
    fig = diver_figures.snapshots(episode)
    ax = fig.axes[0]
    links = [line for line in ax.get_lines() if line.get_linewidth() == 4]
    assert links and len(links) % 3 == 0  # legs, trunk, arms per snapshot
    legs, trunks, arms = links[0::3], links[1::3], links[2::3]
    for leg in legs:
        assert np.hypot(*np.diff(leg.get_xdata()), *np.diff(leg.get_ydata())) == pytest.approx(L1, rel=1e-9)
    centres = [line for line in ax.get_lines() if line.get_marker() == "+"]
    for leg, trunk, arm, centre in zip(legs, trunks, arms, centres):
        mids = [np.array([np.mean(l.get_xdata()), np.mean(l.get_ydata())]) for l in (leg, trunk, arm)]
        com = (m1 * mids[0] + m2 * mids[1] + m3 * mids[2]) / (m1 + m2 + m3)
        np.testing.assert_allclose(com, [centre.get_xdata()[0], centre.get_ydata()[0]], atol=1e-9)
    plt.close(fig)


def test_uact_eval_writes_what_produced_each_episode_into_episodes_json(tmp_path, capsys):
    import json

    from uact_gym.evaluation.cli import main

    assert main(["UAct/Diver-v0", "--episodes", "2", "--no-plots", "--out", str(tmp_path),
                 "--env-kwarg", "m1=20.0", "--env-kwarg", "t_f=0.2"]) == 0
    rows = json.loads((tmp_path / "episodes.json").read_text())
    assert [row["seed"] for row in rows] == [0, 1]
    for row in rows:
        assert row["env_id"] == "UAct/Diver-v0" and row["env_kwargs"] == {"m1": 20.0, "t_f": 0.2}
        assert row["params"]["m1"] == 20.0 and row["params"]["L1"] == 0.6
