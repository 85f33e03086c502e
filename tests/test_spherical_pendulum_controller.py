"""The reference controller of ``UAct/SphericalPendulum-v0`` (spec ``docs/reference/spherical_pendulum.md``): the
transverse linearization has the spec's analytic entries, the closed loop's Floquet
multipliers are inside the unit circle, and from out-of-plane starts the pendulum
converges to the planar 0.2 rad orbit with exponentially decaying orbit distance.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.evaluation.rollout import run_episode

PERIOD = 5.0
#: the spec's out-of-plane start: x₂ = 0.3, ε₂ = 0.08, ε̇₂ = 0.1, ε₁ = 0.28
SPEC_START = np.array([0.0, 0.3, 0.28, 0.08, 0.0, 0.0, 0.0, 0.1])


@pytest.fixture(scope="module")
def env():
    return gym.make("UAct/SphericalPendulum-v0", episode_time=4 * PERIOD)


@pytest.fixture(scope="module")
def controller(env):
    return baselines.make(env)


def per_period_max(episode, name):
    t, x = episode.times, episode.metrics[name]
    return np.array([x[(t > k * PERIOD) & (t <= (k + 1) * PERIOD)].max() for k in range(int(round(t[-1] / PERIOD)))])


def test_transverse_linearization_matches_spec_analytic_entries(controller):
    """dδI/dt = −(2θ̇* cos θ*/α) V₁, Ÿ₁ = V₁, Ÿ₂ = V₂, Ÿ₃ = κ₂ Y₃ − V₂ with
    κ₂ = g cos θ* − θ̇*² + sin θ* ẍ₁* (m = l = 1), all else 0; to 1e-6 (central differences)."""
    design = controller.design
    orbit = design.orbit
    c, g = orbit.constraint.slope[0], 9.81
    for t, A, B in zip(design.times[::8], design.A[::8], design.B[::8]):
        theta, theta_dot = (float(v) for v in orbit._reduced_state(t))
        alpha = 1 + c * math.cos(theta)
        x_ddot = c * g * math.sin(theta) / alpha
        A_ref, B_ref = np.zeros((7, 7)), np.zeros((7, 2))
        A_ref[1:4, 4:7] = np.eye(3)
        A_ref[6, 3] = g * math.cos(theta) - theta_dot**2 + math.sin(theta) * x_ddot
        B_ref[0, 0] = -2 * theta_dot * math.cos(theta) / alpha
        B_ref[4, 0] = B_ref[5, 1] = 1.0
        B_ref[6, 1] = -1.0
        np.testing.assert_allclose(A, A_ref, atol=1e-6)
        np.testing.assert_allclose(B, B_ref, atol=1e-6)


def test_floquet_multipliers_inside_unit_circle(controller):
    """Spec: with Q = diag(50, 1, 1, 10, 1, 1, 1), R = I the multipliers are ≤ 0.24; open
    loop the upright swing is violently unstable (> 10⁶)."""
    assert controller.design.spectral_radius <= 0.24
    assert np.abs(controller.design.open_loop_multipliers).max() > 1e6


def test_converges_to_planar_orbit_from_spec_start(env, controller):
    """From the spec's start: |ε₂| < 10⁻⁵ rad and orbit distance < 5·10⁻³ after four
    periods, amplitude 0.2 within 10⁻³, per-period maximum distance falling ≥ 3× per period."""
    ep = run_episode(env, controller, seed=0, reset_options={"state": SPEC_START})
    assert ep.failure is None
    peaks = per_period_max(ep, "orbit_distance")
    assert np.all(peaks[1:] < peaks[:-1] / 3), peaks
    assert ep.metrics["out_of_plane"][-1] < 1e-5 and ep.metrics["orbit_distance"][-1] < 5e-3
    assert abs(ep.metrics["amplitude"][-1] - 0.2) < 1e-3


def test_converges_from_random_out_of_plane_starts(env, controller):
    """Default spread (ε₂ up to 0.08 rad, x₂ up to 0.3 m): |ε₂| < 10⁻⁴ and orbit distance
    < 10⁻² after four periods."""
    for seed in (1, 2):
        ep = run_episode(env, controller, seed=seed)
        assert ep.metrics["out_of_plane"][0] > 0.01
        assert ep.metrics["out_of_plane"][-1] < 1e-4 and ep.metrics["orbit_distance"][-1] < 1e-2


def test_other_amplitude_and_period_are_reached():
    """amplitude 0.15 rad, period 4.5 s: amplitude within 10⁻³ and |ε₂| < 10⁻⁴ after 20 s."""
    env = gym.make("UAct/SphericalPendulum-v0", amplitude=0.15, period=4.5, episode_time=20.0)
    ep = run_episode(env, baselines.make(env), seed=0, reset_options={"state": SPEC_START})
    assert abs(ep.metrics["amplitude"][-1] - 0.15) < 1e-3 and ep.metrics["out_of_plane"][-1] < 1e-4
