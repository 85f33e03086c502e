"""The reduced dynamics α θ̈ + β θ̇² + γ = 0 of a virtual constraint is the full model's
passive equation on it (``models.orbits.ReducedDynamics``): at q = Φ(θ), q̇ = Φ′θ̇,
q̈ = Φ′θ̈ + Φ″θ̇², the passive row of M(q) q̈ + h(q, q̇) = B u (h evaluated at the actual
rates, not split into coefficients) vanishes exactly at the reduced θ̈. Checked where every
term of β matters — the spherical pendulum on a non-planar, curved constraint, whose
Coriolis terms (2 l ε̇₁ε̇₂ sin ε₂, l ε̇₁² sin ε₂ cos ε₂) enter the passive equations — so a
dropped Coriolis or Φ″ term shows (on the shipped planar orbits both vanish)."""

import numpy as np
import pytest

from uact_gym.models import spherical_pendulum as sp
from uact_gym.models.orbits import ReducedDynamics, VirtualConstraint

#: x₁ = a θ + b θ², x₂ = c θ, ε₁ = θ (the generator), ε₂ = d θ + e θ²
A, B, C, D, E = -2.5, 0.8, 0.6, 0.7, -0.9


def curved_constraint():
    def phi(th):
        return (np.array([A * th + B * th * th, C * th, th, D * th + E * th * th]),
                np.array([A + 2 * B * th, C, 1.0, D + 2 * E * th]),
                np.array([2 * B, 0.0, 0.0, 2 * E]))
    return VirtualConstraint(2, 4, phi)


@pytest.mark.parametrize("equation", [0, 1])
def test_reduced_acceleration_solves_the_full_passive_equation(equation):
    system = sp.SphericalPendulumOnPuck(sp.Params(M=1.3, m=0.8, l=1.2))
    vhc = curved_constraint()
    reduced = ReducedDynamics(system, vhc, equation=equation)
    row = reduced.passive_rows[equation]
    assert np.array_equal(np.abs(row), np.eye(4)[2 + equation])  # the passive angle's own equation
    for theta in np.linspace(-0.4, 0.4, 9):
        for theta_dot in (-1.5, 0.7, 2.0):
            q, dq, ddq = vhc.evaluate(theta)
            M = system.mass_matrix(q)
            h = system.bias(q, dq * theta_dot)
            coriolis = h - system.bias(q, np.zeros(4))
            if abs(theta) > 0.05:
                assert abs(row @ coriolis) > 1e-3  # the Coriolis terms are there to be dropped
            theta_ddot = reduced.acceleration(theta, theta_dot)
            residual = row @ (M @ (dq * theta_ddot + ddq * theta_dot**2) + h)
            assert abs(residual) < 1e-12 * (1 + abs(row @ h))
