"""The unicycle's friction law on its own, against the slides' formula (Kuo; spec
``docs/reference/unicycle.md``): bearing friction D_θ = μ_θ w + c_θ sgn w on the relative rate
w = θ̇ − φ̇, rolling friction D_φ = μ_φ φ̇ + c_φ sgn φ̇, both subtracted from the generalized
forces; with ``bearing_reaction=True`` the bearing's reaction −D_θ acts on φ too.

Coefficients are non-default and all different, so a swapped or dropped coefficient shows;
rates are far above the Coulomb smoothing scale (0.01 rad/s), where sgn is exact to 1e-8.
"""

import numpy as np
import pytest

from uact_gym.envs.unicycle import UnicycleEnv
from uact_gym.models import unicycle as model

COEFFICIENTS = {"mu_theta": 1.5, "c_theta": 2.0, "mu_phi": 4.0, "c_phi": 7.0}
RATES = [(0.8, -2.0), (-1.5, 0.6), (0.3, 2.5), (-0.7, -2.2)]


def slides_friction(theta_dot, phi_dot, bearing_reaction):
    """(D_θ, D_φ) written from the formula, N·m."""
    w = theta_dot - phi_dot
    bearing = COEFFICIENTS["mu_theta"] * w + COEFFICIENTS["c_theta"] * np.sign(w)
    rolling = COEFFICIENTS["mu_phi"] * phi_dot + COEFFICIENTS["c_phi"] * np.sign(phi_dot)
    return bearing, rolling - bearing if bearing_reaction else rolling


@pytest.mark.parametrize("bearing_reaction", [False, True])
@pytest.mark.parametrize("rates", RATES)
def test_model_friction_is_the_slides_formula(bearing_reaction, rates):
    p = model.Params(bearing_reaction=bearing_reaction, **COEFFICIENTS)
    np.testing.assert_allclose(model.friction_torques(p, *rates), slides_friction(*rates, bearing_reaction),
                               rtol=1e-7)


def test_coulomb_term_is_odd_and_vanishes_at_rest():
    p = model.Params(**COEFFICIENTS)
    assert model.friction_torques(p, 0.0, 0.0) == (0.0, 0.0)
    forward, backward = np.array(model.friction_torques(p, 0.4, 1.1)), np.array(model.friction_torques(p, -0.4, -1.1))
    np.testing.assert_allclose(forward, -backward, rtol=1e-15)


def one_period_accelerations(env, state):
    env.reset(seed=0, options={"state": state})
    env.step(np.zeros(1))
    return (env.get_state()[2:] - state[2:]) / env.control_period


@pytest.mark.parametrize("bearing_reaction", [False, True])
def test_simulator_applies_the_friction_law(bearing_reaction):
    """The generalized force friction exerts in pymunk: the mass matrix (from the kinetic
    energy in the model's docstring, written out here) times the difference of the mean
    accelerations over one 10 ms period with and without friction, from the same state and
    zero torque (gravity and the Coriolis terms cancel in the difference). It equals
    −(D_θ, D_φ) of the formula within 3 % (the physics step's first-order error; measured ≤ 1.5 %)."""
    env = UnicycleEnv(bearing_reaction=bearing_reaction, **COEFFICIENTS)
    frictionless = UnicycleEnv(bearing_reaction=bearing_reaction, **{k: 0.0 for k in COEFFICIENTS})
    p = env.params
    theta = 0.05
    coupling = p.M * p.r * p.l * np.cos(theta)
    mass = np.array([[p.I_M + p.M * p.l**2, coupling], [coupling, p.m * p.r**2 + p.I_m + p.M * p.r**2]])
    for theta_dot, phi_dot in RATES:
        state = np.array([theta, 0.0, theta_dot, phi_dot])
        force = mass @ (one_period_accelerations(env, state) - one_period_accelerations(frictionless, state))
        expected = -np.array(slides_friction(theta_dot, phi_dot, bearing_reaction))
        np.testing.assert_allclose(force, expected, rtol=0.03)
