"""The lecture's computed-torque controller on UAct/Diver-v0 (spec ``docs/reference/diver.md``)."""

import itertools

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.baselines.computed_torque import computed_torque
from uact_gym.evaluation.rollout import run_episode
from uact_gym.models import diver as model

#: the spec's defaults, started exactly straight (no reset noise) so that the tracking
#: error measures the controller, not the start
NOMINAL = dict(reset_noise_scale=0.0)


def fly(controller_params=None, **env_kwargs):
    env = gym.make("UAct/Diver-v0", **{**NOMINAL, **env_kwargs})
    controller = baselines.make(env, params=controller_params)
    return run_episode(env, controller, seed=0), env.unwrapped


@pytest.fixture(scope="module")
def nominal_flight():
    return fly()


def test_reference_tracks_the_lecture_profile(nominal_flight):
    episode, _ = nominal_flight
    assert episode.failure is None and episode.success
    # ω = 20 rad/s, a 10 ms zero-order hold on a profile with φ̈_d up to 5.8 rad/s² and the
    # fold's Coriolis terms: measured max |φ − φ_d| = 3.1 mrad; 1 cm of hand motion is 17 mrad
    assert episode.metrics["tracking_error"].max() < 0.01


def test_feet_meet_hands_at_half_time(nominal_flight):
    episode, env = nominal_flight
    half = int(round(env.t_f / 2 / env.control_period))
    assert episode.times[half] == pytest.approx(env.t_f / 2)
    # measured 1.0 mm; links are 0.6 m long, so 1 cm is "touching"
    assert episode.metrics["gap_at_half_time"][-1] < 0.01
    assert episode.metrics["feet_hands_gap"][half] == episode.metrics["gap_at_half_time"][-1]


def test_two_rad_per_s_take_off_gives_about_one_revolution(nominal_flight):
    episode, env = nominal_flight
    rotation = episode.metrics["total_rotation"][-1]
    assert rotation / (2 * np.pi) == pytest.approx(1.0, abs=0.02)
    # and it is the rotation the model predicts for perfect tracking (measured 2 mrad apart:
    # tracking error and pymunk's first-order integration)
    H = model.rotational_mass_matrix(0.0, 0.0, env.params)[0, 0] * env.takeoff_spin
    assert rotation == pytest.approx(model.rotation_under_profile(H, env.t_f, env.profile_amplitude, env.params), abs=0.01)


def test_reference_peak_torque_is_the_specs_and_within_the_bound(nominal_flight):
    episode, env = nominal_flight
    # spec: ≈ 74 N·m at Ω₀ = 2 (measured 74.6)
    assert episode.peak_effort.max() == pytest.approx(74.0, rel=0.03)
    assert episode.peak_effort.max() < env.max_torque
    fast, fast_env = fly(takeoff_spin=4.0)
    # spec: ≈ 376 N·m at Ω₀ = 4 (measured 376.6), still inside the default bound, and the
    # faster spin still tracks (measured 7 mrad)
    assert fast.peak_effort.max() == pytest.approx(376.0, rel=0.03)
    assert fast.peak_effort.max() < fast_env.max_torque
    assert fast.metrics["tracking_error"].max() < 0.02


def test_controller_torques_do_not_depend_on_gravity():
    """In free flight gravity does not enter the internal dynamics (spec): the law with the
    full mass matrix gives the same torques for g = 0 and g = 9.81."""
    p = model.Params()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd, v = rng.uniform(-2, 2, 5), rng.uniform(-4, 4, 5), rng.uniform(-10, 10, 2)
        with_g = computed_torque(model.mass_matrix(q, p), model.bias(q, qd, p), model.ACTUATED, v)
        without = computed_torque(model.mass_matrix(q, p), model.bias(q, qd, p.replace(g=0.0)), model.ACTUATED, v)
        np.testing.assert_allclose(with_g, without, atol=1e-9)


def test_computed_torque_produces_the_commanded_joint_accelerations():
    p = model.Params(L1=0.8, m3=10.0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, v = rng.uniform(-2, 2, 5), rng.uniform(-4, 4, 5), rng.uniform(-10, 10, 2)
        tau = computed_torque(model.mass_matrix(q, p), model.bias(q, qd, p), model.ACTUATED, v)
        np.testing.assert_allclose(model.accelerations(q, qd, tau, p)[3:], v, atol=1e-9)


def test_computed_torque_does_not_depend_on_the_order_of_the_coordinates():
    """Listing the coordinates so that neither the actuated nor the unactuated ones are
    contiguous (the index-array path) gives the same torques as the model's order (1e-9 N·m)."""
    p = model.Params()
    order = np.array([3, 0, 2, 4, 1])  # new coordinate j is old coordinate order[j]
    actuated = tuple(int(np.flatnonzero(order == k)[0]) for k in model.ACTUATED)  # (0, 3)
    rng = np.random.default_rng(8)
    for _ in range(5):
        q, qd, v = rng.uniform(-2, 2, 5), rng.uniform(-3, 3, 5), rng.normal(size=2)
        M, h = model.mass_matrix_and_bias(q, qd, p)
        permuted = computed_torque(M[np.ix_(order, order)], h[order], actuated, v)
        np.testing.assert_allclose(permuted, computed_torque(M, h, model.ACTUATED, v), rtol=0, atol=1e-9)


def test_tracking_recovers_from_a_perturbed_take_off():
    episode, env = fly(reset_noise_scale=0.02)
    errors = episode.metrics["tracking_error"]
    settled = episode.times > 5.0 / 20.0  # five time constants of ω = 20 rad/s
    assert errors[0] > 0.005  # the start really is off the profile
    assert errors[settled].max() < 0.01


def test_ten_percent_mass_error_degrades_tracking_but_does_not_break_it(nominal_flight):
    nominal = nominal_flight[0].metrics["tracking_error"].max()
    p = model.Params()
    worst_error = worst_gap = 0.0
    for scales in itertools.product([0.9, 1.1], repeat=3):
        wrong = p.replace(m1=p.m1 * scales[0], m2=p.m2 * scales[1], m3=p.m3 * scales[2])
        episode, _ = fly(controller_params=wrong)
        assert episode.failure is None
        worst_error = max(worst_error, episode.metrics["tracking_error"].max())
        worst_gap = max(worst_gap, episode.metrics["gap_at_half_time"][-1])
        # the fold still turns the body about once (measured 6.29-6.35 rad)
        assert episode.metrics["total_rotation"][-1] / (2 * np.pi) == pytest.approx(1.0, abs=0.03)
    # measured: worst 12.9 mrad against 3.1 nominal, worst gap 5.6 mm
    assert worst_error > 2.0 * nominal
    assert worst_error < 0.03
    assert worst_gap < 0.01


@pytest.mark.parametrize("entry_angle", [np.pi, 5.0])
def test_entry_task_reaches_the_commanded_angle_straight(entry_angle):
    episode, env = fly(task="entry", entry_angle=entry_angle)
    final = episode.states[-1]
    assert episode.success
    # measured 2-3 mrad (the planner assumes perfect tracking)
    assert abs(final[2] - entry_angle) < 0.02
    assert np.all(np.abs(final[3:5]) < 0.02)


# ---------------------------------------------------------------------- without an env
def _spec(task, bound=400.0):
    from uact_gym.models.interface import ControlSpec

    return ControlSpec(model.observation_layout(task), -np.full(2, bound), np.full(2, bound), 0.01)


def _reversed(layout, obs):
    """The same observation under a layout with the blocks in reverse order."""
    from uact_gym.models.interface import ObservationLayout

    permuted = ObservationLayout(tuple(reversed(layout.blocks)))
    return permuted, np.concatenate([obs[layout.slice(name)] for name in permuted.names])


@pytest.mark.parametrize("task", [model.Task(), model.Task(name="entry", entry_angle=4.0, takeoff_spin=3.0)])
def test_controller_reads_the_observation_by_block_name(task):
    """Built from (Params, Task, ControlSpec) without an env, and again for a layout with
    the blocks in reverse order: the same torques on the same (permuted) observation."""
    from uact_gym.baselines.computed_torque import make_diver_controller

    layout = model.observation_layout(task)
    rng = np.random.default_rng(3)
    blocks = {"time": [0.3], "theta": [0.4], "joint_angles": [1.0, 0.8], "theta_dot": [3.0],
              "joint_rates": [0.5, -0.2], "reference_angles": [0.0, 0.0], "reference_rates": [0.0, 0.0],
              "entry_angle": [task.entry_angle]}
    for _ in range(3):
        obs = np.concatenate([np.asarray(blocks[name]) + (0.0 if name == "entry_angle" else rng.normal(scale=0.1, size=len(blocks[name])))
                              for name in layout.names])
        plain = make_diver_controller(model.Params(), task, _spec(task))
        permuted_layout, permuted_obs = _reversed(layout, obs)
        permuted = make_diver_controller(model.Params(), task, _spec(task), layout=permuted_layout)
        action = plain.predict(obs, episode_start=True)[0]
        assert np.all(np.abs(action) > 0.0)
        np.testing.assert_array_equal(permuted.predict(permuted_obs, episode_start=True)[0], action)


def test_entry_plan_built_without_an_env_reaches_the_commanded_angle_under_perfect_tracking():
    """The planned fold s, tracked exactly, turns the body from θ(0) to the entry angle
    (the model's own rotation integral; the plan interpolates a 33-point table)."""
    from uact_gym.baselines.computed_torque import DiverController

    p, task = model.Params(), model.Task(name="entry", entry_angle=4.5)
    layout = model.observation_layout(task)
    controller = DiverController(p, task)
    obs = np.zeros(layout.size)
    obs[layout.index("theta_dot")] = task.takeoff_spin
    obs[layout.index("theta")] = 0.1
    obs[layout.index("entry_angle")] = task.entry_angle
    s = controller.plan_entry(obs)
    assert 0.0 < s < 1.0
    H = model.rotational_mass_matrix(0.0, 0.0, p)[0, 0] * task.takeoff_spin
    rotation = model.rotation_under_profile(H, task.t_f, s * np.asarray(task.profile_amplitude), p)
    assert rotation == pytest.approx(task.entry_angle - 0.1, abs=5e-3)


def test_env_made_controller_is_the_one_built_from_params_task_and_spec():
    env = gym.make("UAct/Diver-v0", task="entry", entry_angle=4.0, t_f=1.2, m1=30.0)
    obs, _ = env.reset(seed=2)
    base = env.unwrapped
    from uact_gym.baselines.computed_torque import make_diver_controller

    standalone = make_diver_controller(base.params, model.Task(name="entry", entry_angle=4.0, t_f=1.2),
                                       baselines.control_spec(env))
    made = baselines.make(env)
    np.testing.assert_array_equal(made.predict(obs, episode_start=True)[0], standalone.predict(obs, episode_start=True)[0])
    assert made.scale == standalone.scale and 0.0 < made.scale < 1.0
