"""UAct/Diver-v0 as a task: arguments, observation, metrics, the entry variant."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uact_gym  # noqa: F401
from uact_gym.envs.diver import DiverEnv
from uact_gym.models import diver as model


@pytest.mark.parametrize("kwargs, name", [
    (dict(task="somersault"), "task"),
    (dict(t_f=-1.0), "t_f"),
    (dict(profile_amplitude=(4.0, 0.0)), "profile_amplitude"),
    (dict(profile_amplitude=(1.0,)), "profile_amplitude"),
    (dict(episode_time=2.0), "episode_time"),  # beyond t_f = 1.5
    (dict(max_torque=0.0), "max_torque"),
])
def test_bad_task_arguments_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("UAct/Diver-v0", **kwargs)


def test_entry_variant_passes_the_gymnasium_checker_and_observes_its_command():
    env = gym.make("UAct/Diver-v0", task="entry", entry_angle=4.0)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (12,) and obs[11] == pytest.approx(4.0)


def test_episode_ends_at_flight_time_with_the_profile_back_to_straight():
    env = DiverEnv(t_f=0.6)
    obs, info = env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        obs, _, terminated, truncated, info = env.step(np.zeros(2))
        assert not terminated
        steps += 1
    assert steps == 60 and info["time"] == pytest.approx(0.6)
    np.testing.assert_allclose(obs[7:11], 0.0, atol=1e-6)  # reference straight at t_f


def test_observation_carries_time_and_reference():
    env = DiverEnv()
    env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(np.zeros(2))
    phi_d, phi_d_dot, _ = model.sine_squared_profile(0.3, env.t_f, env.profile_amplitude)
    assert obs[0] == pytest.approx(0.3)
    np.testing.assert_allclose(obs[7:9], phi_d, rtol=1e-6)
    np.testing.assert_allclose(obs[9:11], phi_d_dot, rtol=1e-6)


def test_start_has_the_take_off_spin_and_centre_of_mass_at_rest_origin():
    env = DiverEnv(reset_noise_scale=0.0, takeoff_spin=3.0, takeoff_velocity=(1.0, 2.0), L1=0.9, m3=12.0)
    _, info = env.reset(seed=0)
    x = info["state"]
    assert x[7] == 3.0 and np.all(x[[2, 3, 4, 8, 9]] == 0.0)
    np.testing.assert_allclose(model.centre_of_mass(x[:5], env.params), 0.0, atol=1e-12)
    np.testing.assert_allclose(model.centre_of_mass_velocity(x[:5], x[5:], env.params), [1.0, 2.0], atol=1e-12)
    assert info["metrics"]["angular_momentum"] == pytest.approx(env.system_angular_momentum(), rel=1e-12)


def test_view_follows_the_falling_centre_of_mass():
    env = DiverEnv(render_mode="rgb_array", render_size=(120, 90), takeoff_velocity=(0.0, 0.0))
    env.reset(seed=0)
    first = env.render()
    for _ in range(100):
        env.step(np.zeros(2))
    assert env.system_centre_of_mass()[0][1] < -4.0  # fell 5 m, beyond the 2.1 m view height ...
    later = env.render()
    dark = lambda frame: np.argwhere(frame.min(axis=2) < 200)  # noqa: E731
    assert len(dark(later)) > 0.5 * len(dark(first))  # ... yet the body is still in view


def test_joint_limit_terminates():
    env = DiverEnv(joint_limit=2.2)
    env.reset(seed=0)
    terminated = False
    for _ in range(100):
        _, reward, terminated, _, info = env.step(np.array([env.max_torque, 0.0]))
        if terminated:
            break
    assert terminated and info["failure"] == "joint limit" and reward >= 0.0


def test_evaluator_figures_are_registered_and_draw():
    import matplotlib.pyplot as plt

    from uact_gym import baselines
    from uact_gym.evaluation import figures
    from uact_gym.evaluation.rollout import run_episode

    names = [name for name, _, _ in figures.figures_for("UAct/Diver-v0")]
    assert {"joint_angles", "snapshots"} <= set(names)
    env = gym.make("UAct/Diver-v0", t_f=0.2)
    episode = run_episode(env, baselines.make(env), seed=0)
    for _, fn, _ in figures.figures_for("UAct/Diver-v0"):
        fig = fn(episode)
        assert len(fig.axes) >= 1
        plt.close(fig)


def test_episode_time_defaults_to_the_flight_and_cannot_exceed_it():
    assert DiverEnv(t_f=1.2).episode_time == 1.2
    assert DiverEnv(t_f=1.2, episode_time=0.5).max_episode_steps == 50
    with pytest.raises(ValueError, match=r"episode_time.*\(0, 1\.2\]"):
        DiverEnv(t_f=1.2, episode_time=1.3)


def test_clock_bound_is_the_flight_on_the_control_grid():
    """t_f = 0.055 s at 10 ms: the flight ends at the 6th step, t = 0.06 s > t_f; the
    observation space holds that last observation."""
    env = DiverEnv(t_f=0.055)
    layout = env.observation_layout
    obs, _ = env.reset(seed=0)
    truncated = False
    while not truncated:
        obs, _, terminated, truncated, _ = env.step(np.zeros(2))
        assert not terminated
    assert obs[layout.index("time")] == np.float32(0.06) > np.float32(0.055)
    assert env.observation_space.contains(obs)
    assert env.observation_space.high[layout.index("time")] == np.float32(0.06)


def test_observation_blocks_are_named_and_the_entry_adds_its_angle():
    profile, entry = DiverEnv().observation_layout, DiverEnv(task="entry").observation_layout
    assert profile.names == ("time", "theta", "joint_angles", "theta_dot", "joint_rates", "reference_angles",
                             "reference_rates")
    assert entry.names == profile.names + ("entry_angle",) and entry.size == 12
    assert DiverEnv(task="entry").task.name == "entry"


def test_a_reset_may_change_the_entry_angle_but_not_the_flight():
    env = DiverEnv(task="entry")
    obs, _ = env.reset(seed=0, options={"task": {"entry_angle": 4.0}})
    assert obs[env.observation_layout.index("entry_angle")] == np.float32(4.0) and env.task.entry_angle == 4.0
    obs, _ = env.reset(seed=0)
    assert obs[env.observation_layout.index("entry_angle")] == np.float32(np.pi)  # the constructor's again
    with pytest.raises(ValueError, match="t_f.*observation space"):
        env.reset(seed=0, options={"task": {"t_f": 1.0}})  # the clock's and the profile's bounds
    with pytest.raises(ValueError, match="task"):
        env.reset(seed=0, options={"task": "somersault"})


def test_figure_draws_the_episodes_own_entry_angle():
    """A reset's task override (entry angle 4 rad) is what the figure draws, not the
    constructor's π."""
    import matplotlib.pyplot as plt

    from uact_gym import baselines
    from uact_gym.evaluation.figures import diver as figures
    from uact_gym.evaluation.rollout import run_episode

    env = gym.make("UAct/Diver-v0", task="entry", t_f=0.3)
    episode = run_episode(env, baselines.make(env), seed=0, reset_options={"task": {"entry_angle": 4.0}})
    fig = figures.joint_angles(episode)
    (line,) = [l for l in fig.axes[2].get_lines() if l.get_label().startswith("entry angle")]
    theta0 = episode.state("theta")[0]
    np.testing.assert_allclose(line.get_ydata(), (4.0 - theta0) / (2 * np.pi))
    plt.close(fig)
