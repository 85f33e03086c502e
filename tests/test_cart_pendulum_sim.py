"""pymunk's cart-pendulums against ``models.cart_pendulum``.

Chipmunk integrates with semi-implicit Euler and enforces the groove and pin joints by
iterated impulses, so agreement is first order in the physics step: the tolerances below
are what the default 0.5 ms steps give, and the refinement test shows the error halves
with the step (the simulator converges to the model rather than happening to be close).
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uact_gym.envs.cart_pendulum_sync import CartPendulumSyncEnv
from uact_gym.models import cart_pendulum as cp

N = 3


def random_cases(n, seed=0, angle=0.6):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        state = np.concatenate([rng.uniform(-1, 1, N), rng.uniform(-angle, angle, N), rng.uniform(-1, 1, N),
                                rng.uniform(-1, 1, N)])
        yield state, rng.uniform(-5, 5, N)


def simulate(env, state, force, steps):
    env.reset(seed=0, options={"state": state})
    for _ in range(steps):
        env.step(force)
    return env.get_state()


def reference(env, state, force, duration):
    system = cp.CartPendulums(env.params, env.task.n_carts)
    return solve_ivp(system.rhs, (0, duration), state, args=(force,), rtol=1e-10, atol=1e-12).y[:, -1]


@pytest.mark.parametrize("params", [{}, {"M": 2.0, "m": 0.5, "l": 0.8}])
def test_mean_accelerations_over_one_control_period_match_model(params):
    """Velocity change over 10 ms over 10 ms vs the model's: within 1e-3 of the
    acceleration scale (first-order integration error ~ step × jerk)."""
    env = CartPendulumSyncEnv(n_carts=N, **params)
    for state, force in random_cases(8):
        dt = env.control_period
        sim = (simulate(env, state, force, 1)[2 * N:] - state[2 * N:]) / dt
        ref = (reference(env, state, force, dt)[2 * N:] - state[2 * N:]) / dt
        scale = np.abs(cp.CartPendulums(env.params, N).accelerations(state[:2 * N], state[2 * N:], force)).max() + 1.0
        assert np.all(np.abs(sim - ref) < 1e-3 * scale), (state, sim, ref)


def test_open_loop_rollout_matches_solve_ivp():
    """0.5 s under constant forces: positions and angles within 2e-3, rates within 5e-3."""
    env = CartPendulumSyncEnv(n_carts=N, max_angle=1.5, track_half_length=10.0)
    for state, force in random_cases(4, seed=3, angle=0.3):
        sim, ref = simulate(env, state, force, 50), reference(env, state, force, 0.5)
        assert np.all(np.abs(sim[:2 * N] - ref[:2 * N]) < 2e-3), (sim, ref)
        assert np.all(np.abs(sim[2 * N:] - ref[2 * N:]) < 5e-3), (sim, ref)


def test_rollout_error_halves_when_the_physics_step_halves():
    """First-order convergence: 10 → 40 substeps per control period cuts the 0.5 s error
    by 4 (accepted 3–5.5: the constraint solver adds a little noise)."""
    state, force = next(random_cases(1, seed=5, angle=0.3))
    errors = []
    for substeps in (10, 40):
        env = CartPendulumSyncEnv(n_carts=N, substeps=substeps, max_angle=1.5, track_half_length=10.0)
        errors.append(np.abs(simulate(env, state, force, 50) - reference(env, state, force, 0.5)).max())
    assert 3.0 < errors[0] / errors[1] < 5.5, errors


def test_state_round_trips_through_the_simulator():
    """set_state then get_state returns the generalized state (1e-12)."""
    env = CartPendulumSyncEnv(n_carts=N)
    env.reset(seed=0)
    for state, _ in random_cases(5, seed=7):
        env.set_state(state)
        np.testing.assert_allclose(env.get_state(), state, atol=1e-12)


def test_systems_share_nothing_in_the_simulator():
    """Forcing only cart 2 for 1 s, with every bob hanging in the same place relative to
    its cart, leaves systems 1 and 3 exactly where an unforced system goes."""
    env = CartPendulumSyncEnv(n_carts=N, max_angle=1.5)
    state = np.zeros(4 * N)
    state[N:2 * N] = 0.1
    forced = simulate(env, state, np.array([0.0, 3.0, 0.0]), 100)
    free = simulate(env, state, np.zeros(N), 100)
    idx = [0, 2, N, N + 2, 2 * N, 2 * N + 2, 3 * N, 3 * N + 2]
    np.testing.assert_array_equal(forced[idx], free[idx])
    assert abs(forced[1] - free[1]) > 0.1


def test_metrics_vanish_on_the_target_orbit():
    """A state on the target orbit has orbit distance and sync error ≈ 0 and the target
    amplitude; the reward's orbit term is then 1."""
    env = CartPendulumSyncEnv(n_carts=N, amplitude=0.15, period=4.5)
    state = env.orbit.state(1.3)
    _, info = env.reset(seed=0, options={"state": state})
    metrics = info["metrics"]
    assert metrics["orbit_distance"] < 1e-9 and metrics["sync_error"] < 1e-12
    assert abs(metrics["amplitude"] - 0.15) < 1e-9 and abs(metrics["phase"] - 1.3 / 4.5) < 1e-6
