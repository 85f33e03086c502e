"""pymunk's unicycle against the model's equations (1)-(2).

Chipmunk integrates with semi-implicit Euler and solves the axle joint and the tyre
contact by sequential impulses, so agreement is first order in the physics step: the
tolerances below are what 1 ms steps give over the horizons used, and the refinement test
shows the error shrinks as the step does (the simulator converges to the model, rather
than happening to be close). States are kept inside the task's envelope, where the tyre's
normal force stays positive and the no-slip model applies.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uact_gym.envs.unicycle import UnicycleEnv
from uact_gym.models import unicycle as model


def random_cases(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        state = np.array([rng.uniform(-0.3, 0.3), 0.0, rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)])
        yield state, rng.uniform(-50, 50)


def simulate(env, state, torque, steps):
    env.reset(seed=0, options={"state": state})
    for _ in range(steps):
        env.step(np.array([torque]))
    return env.get_state()


def reference(params, state, torque, duration):
    sol = solve_ivp(model.rhs, (0, duration), state, args=(params, torque), rtol=1e-10, atol=1e-10)
    return sol.y[:, -1]


@pytest.mark.parametrize("bearing_reaction", [False, True])
def test_mean_accelerations_over_one_control_period_match_model(bearing_reaction):
    """Velocity change over 10 ms divided by 10 ms, vs the model's: within 3 % of the
    acceleration scale (per-substep impulses fluctuate; their mean is what must agree)."""
    env = UnicycleEnv(bearing_reaction=bearing_reaction)
    for state, torque in random_cases(10):
        dt = env.control_period
        sim = (simulate(env, state, torque, 1)[2:] - state[2:]) / dt
        ref = (reference(env.params, state, torque, dt)[2:] - state[2:]) / dt
        scale = np.abs(model.accelerations(env.params, state, torque)) + 1.0
        assert np.all(np.abs(sim - ref) < 0.03 * scale), (state, torque, sim, ref)


def test_open_loop_rollout_matches_solve_ivp():
    """0.5 s under constant torque: angles within 3e-3 rad, rates within 2e-2 rad/s."""
    env = UnicycleEnv()
    for state, torque in random_cases(6, seed=3):
        sim = simulate(env, state, torque, 50)
        ref = reference(env.params, state, torque, 0.5)
        assert np.all(np.abs(sim[:2] - ref[:2]) < 3e-3), (sim, ref)
        assert np.all(np.abs(sim[2:] - ref[2:]) < 2e-2), (sim, ref)


def test_rollout_error_shrinks_with_physics_step():
    """Quadrupling the substeps cuts the rollout error at least twofold (first order)."""
    state, torque = np.array([0.2, 0.0, -0.3, 2.0]), 30.0
    errors = []
    for substeps in (5, 20):
        env = UnicycleEnv(substeps=substeps)
        errors.append(np.max(np.abs(simulate(env, state, torque, 50) - reference(env.params, state, torque, 0.5))))
    assert errors[1] < 0.5 * errors[0], errors


def test_wheel_rolls_without_slipping():
    """The wheel centre stays at x = r φ and on the ground during a 2 s rollout."""
    env = UnicycleEnv()
    simulate(env, np.array([0.1, 0.0, 0.0, 3.0]), 20.0, 200)
    phi = env.get_state()[1]
    assert env.wheel.position.x == pytest.approx(env.params.r * phi, abs=1e-4)
    assert env.wheel.position.y == pytest.approx(env.params.r, abs=1e-4)


def test_uncontrolled_frictionless_unicycle_conserves_energy():
    """Without friction and torque the energy is conserved: drift < 0.5 % of the potential
    energy scale M g l over 1 s of falling from a small lean (first-order integrator)."""
    env = UnicycleEnv(mu_theta=0, mu_phi=0, c_theta=0, c_phi=0)
    state = np.array([0.05, 0.0, 0.0, 0.0])
    e0 = model.energy(env.params, state)
    final = simulate(env, state, 0.0, 100)
    scale = env.params.M * env.params.g * env.params.l
    assert abs(model.energy(env.params, final) - e0) < 5e-3 * scale
