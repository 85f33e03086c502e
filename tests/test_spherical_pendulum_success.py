"""``UAct/SphericalPendulum-v1``'s success, the requested planar swing measured from the
trajectory (the meter itself, shared with CartPendulumSync: ``test_cart_pendulum_success.py``;
the held-time semantics: ``test_success_held.py``): a model error that leaves the
requested swing intact is a success (v0 counts it as none), a swing of another size is
not; the out-of-plane tolerance is a checked task setting."""

import gymnasium as gym
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from episodes import run_to_end
from uact_gym import baselines
from uact_gym.baselines.orbital_stabilization import make_spherical_pendulum_controller
from uact_gym.models import spherical_pendulum as sp


def final_success(env_id, seed, params=None, controller_task=None, state=None):
    """``(is_success, terminated)`` at the end of an episode of the reference controller (built
    on the nominal model, for ``controller_task`` if given) under the true ``params``."""
    env = gym.make(env_id)
    task = env.unwrapped.task if controller_task is None else controller_task
    controller = make_spherical_pendulum_controller(env.unwrapped.params, task, baselines.control_spec(env))
    options = {k: v for k, v in (("params", params), ("state", state)) if v is not None}
    info, terminated = run_to_end(env, controller, seed, options or None)
    return info["is_success"], terminated


def test_a_model_error_that_keeps_the_requested_swing_succeeds_under_v1_only():
    """l +10 %: the nominal controller keeps a planar swing of 0.23–0.24 rad at 5.01 s — the
    task within its tolerances — while v0 measures it from the true model's orbit."""
    assert final_success("UAct/SphericalPendulum-v1", seed=0, params={"l": 1.1}) == (True, False)
    assert final_success("UAct/SphericalPendulum-v0", seed=0, params={"l": 1.1}) == (False, False)


def test_a_swing_of_another_amplitude_is_no_success():
    """The controller of the 0.14 rad task (30 % short) swings the pendulum for the whole
    episode and never succeeds on the 0.2 rad task."""
    assert final_success("UAct/SphericalPendulum-v1", seed=0, controller_task=sp.Task(amplitude=0.14)) == (False, False)


def test_the_out_of_plane_tolerance_is_checked():
    with pytest.raises(ValueError, match="success_out_of_plane"):
        sp.Task(success_out_of_plane=0.0)
    env = gym.make("UAct/SphericalPendulum-v1").unwrapped
    assert env.task.success_out_of_plane == 0.04 and env._success_window == 5.0
