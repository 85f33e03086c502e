"""The envs' per-step fast paths give the same bits as the clear versions they stand in for
(the rollout fingerprints check whole episodes; these check many states, edge values included)."""

from __future__ import annotations

import numpy as np
import pytest

from uact_gym.models import double_pendulum as dp


def _states(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    states = rng.uniform(-4.0, 4.0, size=(n, 4)) * rng.choice([1e-9, 1e-3, 1.0, 10.0], size=(n, 4))
    return np.vstack([states, np.zeros(4), [np.pi, -np.pi, 0.0, -0.0]])


@pytest.mark.parametrize("params", [dp.Params(), dp.Params(l1=0.7, l2=1.3, m1=0.4, m2=2.5, g=9.0)])
def test_double_pendulum_energy_and_tip_height_are_the_clear_versions_bit_for_bit(params):
    for state in _states(500):
        q, qd = state[:2], state[2:]
        energy, tip_height = dp.energy_and_tip_height(q, qd, params)
        assert energy.hex() == dp.energy(q, qd, params).hex()
        assert tip_height.hex() == float(dp.elbow_and_tip(q, params)[1][1]).hex()


def test_double_pendulum_mass_matrix_gives_the_rods_kinetic_energy():
    """½ q̇ᵀ M(q) q̇ is the sum of the two rods' translational and rotational energies."""
    p = dp.Params(l1=0.7, l2=1.3, m1=0.4, m2=2.5)
    for state in _states(200, seed=1):
        q, qd = state[:2], state[2:]
        velocities, rates = dp.link_velocities(q, qd, p)
        rods = sum(0.5 * m * v @ v + 0.5 * inertia * w**2
                   for m, inertia, v, w in zip((p.m1, p.m2), p.inertias, velocities, rates))
        assert 0.5 * qd @ dp.mass_matrix(q, p) @ qd == pytest.approx(rods, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("reaction", [False, True])
def test_unicycle_friction_law_is_friction_torques_bit_for_bit(reaction):
    from uact_gym.models import unicycle as uni

    p = uni.Params(mu_theta=0.3, c_theta=0.2, mu_phi=0.05, c_phi=0.4, bearing_reaction=reaction)
    law = uni.friction_law(p)
    rng = np.random.default_rng(2)
    rates = rng.uniform(-5.0, 5.0, size=(500, 2)) * rng.choice([1e-6, 1e-3, 1.0], size=(500, 2))
    for theta_dot, phi_dot in [*rates.tolist(), (0.0, 0.0), (-0.0, 0.0), (1.0, 1.0)]:
        fast = law(theta_dot, phi_dot)
        clear = uni.friction_torques(p, theta_dot, phi_dot)
        assert [v.hex() for v in fast] == [float(v).hex() for v in clear]
    # and the law is friction: it opposes the bearing's relative rate
    assert law(1.0, 0.0)[0] > 0.0 > law(-1.0, 0.0)[0]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 8, 12])
def test_mean_square_is_numpys_mean_of_squares_bit_for_bit(n):
    from uact_gym.envs.orbit_task import mean_square

    rng = np.random.default_rng(n)
    for _ in range(2000):
        values = rng.uniform(-1.0, 1.0, size=n) * rng.choice([1e-8, 1e-3, 1.0, 3.0], size=n)
        assert mean_square(values).hex() == float(np.mean(values**2)).hex()
        scale = float(rng.choice([1.0, 0.7, 3.0, 150.0]))
        assert mean_square(values, scale).hex() == float(np.mean((values / scale) ** 2)).hex()
    assert mean_square(np.full(n, -0.5)) == 0.25
    assert mean_square(np.full(n, -0.5), 0.5) == 1.0


@pytest.mark.parametrize("env_id, kwargs", [("UAct/SphericalPendulum-v1", {}), ("UAct/CartPendulumSync-v1", {}),
                                            ("UAct/CartPendulumSync-v1", {"n_carts": 2, "amplitude": 0.15})])
def test_affine_transverse_coordinates_are_the_general_ones_bit_for_bit(env_id, kwargs):
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make(env_id, **kwargs)
    orbit = env.unwrapped.orbit
    rng = np.random.default_rng(3)
    size = 2 * orbit.n
    for state in rng.uniform(-0.5, 0.5, size=(300, size)) * rng.choice([1e-7, 1e-2, 1.0], size=(300, size)):
        fast = orbit._affine_transverse_coordinates(state)
        assert fast.tobytes() == orbit._transverse_coordinates(state).tobytes()
        assert fast.shape == (orbit.dim,)
    # on the orbit itself every coordinate vanishes (up to the tabulated invariant)
    for t in np.linspace(0.0, orbit.period, 7):
        assert np.allclose(orbit._affine_transverse_coordinates(orbit.state(t)), 0.0, atol=1e-6)
    env.close()


def test_space_stepper_is_space_step_bit_for_bit_and_defers_to_it_when_pymunk_has_work():
    import functools

    import pymunk

    from uact_gym.envs.pymunk_base import space_stepper

    def scene():
        space = pymunk.Space()
        space.gravity = (0.0, -9.81)
        body = pymunk.Body(1.0, 0.1)
        body.position, body.angular_velocity = (0.3, 1.0), 2.0
        space.add(body, pymunk.Circle(body, 0.1), pymunk.PivotJoint(space.static_body, body, (0.0, 1.0)))
        return space, body

    (plain, a), (fast, b) = scene(), scene()
    assert space_stepper(fast) == fast.step  # a body added since the last step: pymunk checks it
    for _ in range(200):
        plain.step(1e-3)
        space_stepper(fast)(1e-3)
    assert isinstance(space_stepper(fast), functools.partial)
    assert (tuple(a.position), tuple(a.velocity), a.angle) == (tuple(b.position), tuple(b.velocity), b.angle)
    fast.add_post_step_callback(lambda space, key: None, "key")
    assert space_stepper(fast) == fast.step
    fast.step(1e-3)
    fast.on_collision(1, 2)
    assert space_stepper(fast) == fast.step


def test_double_pendulum_held_torques_are_the_models_body_torques_bit_for_bit():
    import gymnasium as gym

    import uact_gym  # noqa: F401

    env = gym.make("UAct/DoublePendulum-v0")
    env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(4)
    for action in rng.uniform(-150.0, 150.0, size=(300, 2)) * rng.choice([1e-9, 1e-3, 1.0], size=(300, 2)):
        held = [torque for _, torque in base._hold(action)]
        assert [t.hex() for t in held] == [float(t).hex() for t in dp.body_torques(action)]
    env.close()
