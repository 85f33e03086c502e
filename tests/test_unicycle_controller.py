"""The slides' three scenarios under the adaptive sliding-mode controller (``docs/reference/unicycle.md``)."""

import numpy as np
import pytest

from uact_gym import baselines
from uact_gym.baselines.sliding_mode import UnicycleSlidingMode, make_unicycle_controller
from uact_gym.envs.unicycle import UnicycleEnv
from uact_gym.evaluation.rollout import run_episode
from uact_gym.models import unicycle as model
from uact_gym.models.interface import ControlSpec, ObservationLayout


def closed_loop(env):
    controller = baselines.make(env)
    episode = run_episode(env, controller, seed=0)
    assert episode.failure is None, episode.failure
    return episode.times, episode.states, episode.actions[:, 0], controller


def test_scenario1_known_friction_balances_within_5s():
    env = UnicycleEnv(scenario=1, episode_time=10.0)
    times, states, torques, _ = closed_loop(env)
    assert np.all(np.abs(states[times >= 5.0, 0]) < 0.01)
    assert np.all(np.abs(states[times >= 8.0, 3]) < 0.05)  # the wheel comes to rest too
    assert np.max(np.abs(torques)) < env.max_torque  # the bound is never active


def test_scenario2_unknown_friction_balances_within_10s():
    env = UnicycleEnv(scenario=2, episode_time=15.0)
    times, states, _, controller = closed_loop(env)
    assert np.all(np.abs(states[times >= 10.0, 0]) < 0.02)
    assert controller.k_v > 0 and controller.k_c > 0  # the adaptation did the compensating


def test_scenario3_settles_at_friction_balance():
    """φ̇_d = 5 rad/s with θ_d = 0 is no equilibrium: the closed loop settles where gravity
    balances friction (M g l sin θ = (μ_φ−μ_θ)φ̇ + (c_φ−c_θ)) near S_T = 0, short of φ̇_d.

    Time averages over 20-40 s (the sgn term chatters). The lean must satisfy the balance at
    the measured speed within 2 % (the smooth Coulomb law and chattering account for less).
    The speed must lie within 0.2 rad/s of the balance's intersection with S_T = 0: inside
    the boundary layer sat() is linear and S_T settles at a small residual (≈ 0.01, i.e.
    0.1 rad/s of speed through α = 0.1), not exactly at 0. And a clear speed error remains."""
    env = UnicycleEnv(scenario=3, episode_time=40.0)
    times, states, _, _ = closed_loop(env)
    window = states[times >= 20.0]
    lean, speed = window[:, 0].mean(), window[:, 3].mean()
    p = env.params
    assert lean == pytest.approx(model.steady_lean(p, speed), rel=0.02)
    # intersection of the balance with S_T = k_TH θ + α(φ̇ − φ̇_d) = 0 (k_TH = 1, α = 0.1)
    candidates = np.linspace(3.0, 5.0, 20001)
    residual = [model.steady_lean(p, s) + 0.1 * (s - 5.0) for s in candidates]
    predicted_speed = candidates[np.argmin(np.abs(residual))]
    assert speed == pytest.approx(predicted_speed, abs=0.2)
    assert 5.0 - speed > 0.1  # the paper's steady-state error


@pytest.mark.parametrize("kwargs", [{}, {"r": 0.4, "l": 0.8, "M": 70.0}])
def test_controller_rejects_alpha_outside_zero_dynamics_range(kwargs):
    """α must lie in (0, α*), α* the value at which the law's divisor Â + αĈ vanishes at θ = 0
    (α* = −A/C from the model's solved form); probed 1e-6 inside and outside both ends."""
    env = UnicycleEnv(scenario=1, **kwargs)
    A, _, C, _ = model.decoupled_coefficients(env.params, 0.0, 0.0, 0.0)
    alpha_max = -A / C
    for alpha in (1e-6 * alpha_max, (1 - 1e-6) * alpha_max):
        assert baselines.make(env, alpha=alpha).alpha == alpha
    for alpha in (0.0, -1e-6 * alpha_max, (1 + 1e-6) * alpha_max):
        with pytest.raises(ValueError, match=r"\balpha\b"):
            baselines.make(env, alpha=alpha)


def spec_for(task, control_period=0.01):
    return ControlSpec(model.observation_layout(task), [-task.max_torque], [task.max_torque], control_period)


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_controller_built_without_an_env_acts_as_the_env_made_one(scenario):
    """From (Params, Task, ControlSpec) alone, the factory gives the controller
    ``baselines.make`` gives for the env: equal actions (adaptive gains included) along a
    closed-loop run of the env-made one."""
    task = model.Task(scenario=scenario)
    standalone = make_unicycle_controller(model.Params(), task, spec_for(task))
    env = UnicycleEnv(scenario=scenario)
    from_env = baselines.make(env)
    obs, _ = env.reset(seed=0)
    for t in range(200):
        action, _ = from_env.predict(obs, episode_start=t == 0)
        np.testing.assert_array_equal(standalone.predict(obs, episode_start=t == 0)[0], action)
        obs, *_ = env.step(action)
    assert standalone.k_v == from_env.k_v > 0.0


def test_unknown_friction_scenarios_give_the_controller_a_frictionless_model():
    """The slides' scenarios 2 and 3 withhold the friction from the controller's model; the
    RL task (scenario None) and scenario 1 keep the plant's."""
    plant = model.Params(c_phi=4.0)
    for scenario, knows in ((None, True), (1, True), (2, False), (3, False)):
        task = model.Task(scenario=scenario)
        controller = make_unicycle_controller(plant, task, spec_for(task))
        assert controller.params == (plant if knows else plant.without_friction()), scenario
    assert model.Task(scenario=3).replace(scenario=None).controller_knows_friction


def test_controller_reads_the_observation_by_block_name():
    """A layout with the blocks in another order, and the observation permuted to match,
    gives the same torque: nothing is read by position."""
    default = model.observation_layout(model.Task())
    shuffled = ObservationLayout(tuple(reversed(default.blocks)))
    obs = np.array([0.12, -0.3, 1.5, 2.0])  # θ, θ̇, φ̇, φ̇_d
    plain = UnicycleSlidingMode(model.Params(), control_period=0.01, action_bound=150.0)
    reordered = UnicycleSlidingMode(model.Params(), control_period=0.01, action_bound=150.0, layout=shuffled)
    torque = plain.predict(obs)[0]
    assert torque[0] != 0.0
    np.testing.assert_array_equal(reordered.predict(obs[::-1])[0], torque)
    # and the command matters: another φ̇_d, another torque
    assert plain.predict(np.array([0.12, -0.3, 1.5, -2.0]), episode_start=True)[0][0] != torque[0]
