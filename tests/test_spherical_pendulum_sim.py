"""MuJoCo's puck and Cardan pendulum against ``models.spherical_pendulum``.

MuJoCo's bob is a sphere of radius 0.03 l: with its own inertia I_b = (2/5) m r² added to
the model (``bob_inertia``) MuJoCo and the model agree to round-off (accelerations) and
to RK4's error (rollouts); against the paper's point bob the difference is that inertia,
3.6e-4 m l², i.e. below 1e-3 of the acceleration scale.
"""

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from uact_gym.envs.spherical_pendulum import BOB_RADIUS, SphericalPendulumEnv
from uact_gym.models import spherical_pendulum as spm


def random_cases(n, seed=0, tilt=0.7):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-tilt, tilt, 2), rng.uniform(-1, 1, 4)]), rng.uniform(-5, 5, 2)


def sphere_model(env):
    return spm.SphericalPendulumOnPuck(env.params, bob_inertia=0.4 * env.params.m * (BOB_RADIUS * env.params.l) ** 2)


def mujoco_accelerations(env, state, force):
    env.set_state(state)
    env.data.ctrl[:] = force
    mujoco.mj_forward(env.model, env.data)
    return env.data.qacc.copy()


def test_accelerations_equal_model_with_sphere_inertia():
    """qacc equals M⁻¹(Bu − h) of the model with the sphere's inertia to 1e-10: the joint
    conventions (axes, order, signs) are the model's."""
    for params in ({}, {"M": 2.0, "m": 0.4, "l": 1.3}):
        env = SphericalPendulumEnv(**params)
        env.reset(seed=0)
        for state, force in random_cases(6):
            ref = sphere_model(env).accelerations(state[:4], state[4:], force)
            np.testing.assert_allclose(mujoco_accelerations(env, state, force), ref, atol=1e-10)


def test_accelerations_match_point_bob_model_within_sphere_inertia():
    """Against the paper's point bob: within 1e-3 of the acceleration scale (the sphere's
    inertia is 3.6e-4 of m l²)."""
    env = SphericalPendulumEnv()
    env.reset(seed=0)
    point = spm.SphericalPendulumOnPuck(env.params)
    for state, force in random_cases(6, seed=2):
        ref = point.accelerations(state[:4], state[4:], force)
        assert np.all(np.abs(mujoco_accelerations(env, state, force) - ref) < 1e-3 * (np.abs(ref).max() + 1.0))


def test_open_loop_rollout_matches_solve_ivp():
    """0.5 s under constant forces, RK4 at 2 ms: within 1e-8 of the sphere model."""
    env = SphericalPendulumEnv(max_tilt=1.5)
    for state, force in random_cases(4, seed=3, tilt=0.3):
        env.reset(seed=0, options={"state": state})
        for _ in range(50):
            env.step(force)
        system = sphere_model(env)
        ref = solve_ivp(system.rhs, (0, 0.5), state, args=(force,), rtol=1e-11, atol=1e-12).y[:, -1]
        np.testing.assert_allclose(env.get_state(), ref, atol=1e-8)


def test_metrics_vanish_on_the_target_orbit():
    """On the planar target orbit: orbit distance ≈ 0, no out-of-plane angle, the target
    amplitude and the orbit's phase."""
    env = SphericalPendulumEnv(amplitude=0.25, period=5.5)
    _, info = env.reset(seed=0, options={"state": env.orbit.state(2.0)})
    metrics = info["metrics"]
    assert metrics["orbit_distance"] < 1e-9 and metrics["out_of_plane"] == 0.0
    assert abs(metrics["amplitude"] - 0.25) < 1e-9 and abs(metrics["phase"] - 2.0 / 5.5) < 1e-6
