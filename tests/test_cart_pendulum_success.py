"""``UAct/CartPendulumSync-v1``'s success, the requested swing measured from the trajectory
(``envs.orbit_task.SwingMeter`` and ``OrbitTaskEnv._task_held``, shared with
SphericalPendulum): the meter's turning points on known signals, the task's tolerances
checked, the window one period, and the point of v1 — a model error that leaves the
requested swing intact is a success (v0 counts it as none), a swing of another size is
not. The generic held-time semantics: ``test_success_held.py``."""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from episodes import run_to_end
from uact_gym import baselines
from uact_gym.baselines.orbital_stabilization import make_cart_pendulum_sync_controller
from uact_gym.envs.orbit_task import STALE_AFTER, SwingMeter
from uact_gym.models import cart_pendulum as cp

DT = 0.01


def meter_of(signal, times, hysteresis=0.05):
    """A meter fed ``signal`` (shape (steps, k)) at ``times``, and its within-check per step."""
    meter = SwingMeter(hysteresis)
    for t, angles in zip(times, signal):
        meter.update(float(t), [float(a) for a in angles])
    return meter


def test_the_meter_measures_amplitude_and_period_of_a_sampled_swing_and_ignores_small_wiggles():
    times = np.arange(0.0, 12.0, DT)
    # two angles: 0.2 rad at 5 s, and 0.15 rad at 4 s with a 0.02 rad, 20 Hz wiggle (below the 0.05 rad hysteresis)
    swing = np.stack([0.2 * np.cos(2 * math.pi * times / 5.0 + 0.3),
                      0.15 * np.sin(2 * math.pi * times / 4.0) + 0.02 * np.sin(2 * math.pi * 20 * times)], axis=1)
    meter = meter_of(swing, times)
    assert meter.amplitude[0] == pytest.approx(0.2, abs=1e-4) and meter.period[0] == pytest.approx(5.0, abs=DT)
    assert meter.amplitude[1] == pytest.approx(0.17, abs=2e-3)  # the wiggle's crest rides on the peaks
    assert meter.period[1] == pytest.approx(4.0, abs=0.06)
    assert meter.within(times[-1], 0.2, 5.0, 0.2, 0.15) is False  # the second swing's period is 20 % short
    assert meter_of(swing[:, :1], times).within(times[-1], 0.2, 5.0, 0.01, 0.01)


def test_the_start_is_no_turn_and_a_stalled_swing_goes_stale():
    times = np.arange(0.0, 30.0, DT)
    # starts at its maximum 0.3 rad: a turn there would give a wrong first amplitude
    # then stops at its minimum at 12.5 s and stays there
    theta = np.where(times < 12.5, 0.2 * np.cos(2 * math.pi * times / 5.0) + 0.1 * (times == 0.0), -0.2)
    meter = SwingMeter(0.05)
    seen = []
    for t, a in zip(times, theta):
        meter.update(float(t), [float(a)])
        seen.append((t, meter.amplitude[0], meter.within(float(t), 0.2, 5.0, 0.1, 0.1)))
    first = next(amplitude for _, amplitude, _ in seen if amplitude is not None)
    assert first == pytest.approx(0.2, abs=1e-4)
    held = [t for t, _, ok in seen if ok]
    last_turn = 10.0  # the last maximum (the minimum it stops at never turns)
    assert held and max(held) == pytest.approx(last_turn + STALE_AFTER * 5.0, abs=DT)


@pytest.mark.parametrize("field, value", [("success_sync", 0.0), ("success_amplitude", 1.0), ("success_period", -0.1)])
def test_the_tolerances_are_checked(field, value):
    with pytest.raises(ValueError, match=field):
        cp.Task(**{field: value})


def test_the_window_is_one_period_of_the_episodes_task():
    env = gym.make("UAct/CartPendulumSync-v1").unwrapped
    assert env._success_window == env.task.period == 5.0
    env.reset(seed=0, options={"task": {"period": 4.0}})
    assert env._success_window == 4.0
    _, info = env.reset(seed=0)
    assert env._success_window == 5.0 and info["metrics"]["held_time"] == 0.0


def final_success(env_id, seed, params=None, controller_task=None):
    """``(is_success, terminated)`` at the end of an episode of the reference controller (built
    on the nominal model, for ``controller_task`` if given) under the true ``params``."""
    env = gym.make(env_id)
    base = env.unwrapped
    if controller_task is None:
        controller = baselines.make(env)
    else:
        controller = make_cart_pendulum_sync_controller(base.params, controller_task, baselines.control_spec(env))
    info, terminated = run_to_end(env, controller, seed, None if params is None else {"params": params})
    return info["is_success"], terminated


def test_a_model_error_that_keeps_the_requested_swing_succeeds_under_v1_only():
    """l +10 %: the nominal controller keeps the swing at 0.22 rad, 5.06 s, synchronized —
    the task — while the true model's orbit it is measured from under v0 is another one."""
    assert final_success("UAct/CartPendulumSync-v1", seed=0, params={"l": 1.1}) == (True, False)
    assert final_success("UAct/CartPendulumSync-v0", seed=0, params={"l": 1.1}) == (False, False)


def test_a_synchronous_swing_of_another_amplitude_is_no_success():
    """The controller of the 0.14 rad task (30 % short) keeps its pendulums up and in step
    for the whole episode, and never succeeds on the 0.2 rad task."""
    assert final_success("UAct/CartPendulumSync-v1", seed=0, controller_task=cp.Task(amplitude=0.14)) == (False, False)
