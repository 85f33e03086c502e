"""The reference controller of ``UAct/CartPendulumSync-v0`` reproduces the paper's result
(``docs/reference/cart_pendulum_sync.md``): from spread starts the angles synchronize in about one period,
reach the target amplitude, and the orbit distance decays exponentially — for N = 3, 1, 5
carts and for another amplitude. Each configuration's episodes run once per module.

Floors: pymunk's first-order step (0.5 ms) perturbs the orbit by O(step); through
y_x = x − c θ with |c| ≈ 7.3 this leaves an orbit distance ≈ 6–8·10⁻³, so the distance is
required to decay exponentially down to ~2·10⁻², not to zero.
"""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.evaluation.rollout import run_episode

PERIOD = 5.0
EPISODE_TIME = 3 * PERIOD
SEEDS = (0, 1, 2)


def episodes(n_carts=3, amplitude=0.2, seeds=SEEDS):
    env = gym.make("UAct/CartPendulumSync-v0", n_carts=n_carts, amplitude=amplitude, episode_time=EPISODE_TIME)
    controller = baselines.make(env)
    return [run_episode(env, controller, seed=s) for s in seeds]


def at(episode, name, time):
    return episode.metrics[name][int(np.argmin(np.abs(episode.times - time)))]


def per_period_max(episode, name):
    t, x = episode.times, episode.metrics[name]
    return np.array([x[(t > k * PERIOD) & (t <= (k + 1) * PERIOD)].max() for k in range(int(round(t[-1] / PERIOD)))])


@pytest.fixture(scope="module")
def three_carts():
    return episodes()


def test_three_carts_synchronise_in_about_one_period(three_carts):
    """max|θ_i − θ_j| ≤ 3·10⁻² after one period and of order 10⁻³ (≤ 2·10⁻³) after two,
    from spreads of 0.2 rad (the starts differ by up to 0.2 rad)."""
    for ep in three_carts:
        assert ep.failure is None
        assert at(ep, "sync_error", 0.0) > 0.05
        assert at(ep, "sync_error", PERIOD) < 3e-2
        assert at(ep, "sync_error", 2 * PERIOD) < 2e-3


def test_three_carts_reach_target_amplitude(three_carts):
    """The reduced-orbit amplitude of every pendulum is 0.2 rad within 3·10⁻³ after three
    periods, from starts ≥ 0.05 rad away from it; the forces stay below 7 N (spec: ≲ 6.5 N)."""
    for ep in three_carts:
        assert abs(at(ep, "amplitude", 0.0) - 0.2) > 0.05
        assert abs(ep.metrics["amplitude"][-1] - 0.2) < 3e-3
        assert ep.peak_effort.max() < 7.0


def test_three_carts_orbit_distance_decays_exponentially(three_carts):
    """The per-period maximum of the orbit distance falls by ≥ 4× per period until the
    simulator's floor, ending below 2·10⁻²."""
    for ep in three_carts:
        peaks = per_period_max(ep, "orbit_distance")
        assert np.all(peaks[1:3] < peaks[0:2] / 4), peaks
        assert ep.metrics["orbit_distance"][-1] < 2e-2


def test_single_cart_pendulum_reaches_the_orbit():
    """N = 1 (plain orbital stabilization of one cart-pendulum): orbit distance < 2·10⁻²
    and amplitude within 3·10⁻³ after three periods."""
    for ep in episodes(n_carts=1, seeds=(0, 1)):
        assert ep.metrics["orbit_distance"][-1] < 2e-2
        assert abs(ep.metrics["amplitude"][-1] - 0.2) < 3e-3


def test_five_carts_synchronise_and_reach_the_orbit():
    """N = 5: sync error < 3·10⁻³ and orbit distance < 3·10⁻² after three periods."""
    for ep in episodes(n_carts=5, seeds=(0, 1)):
        assert at(ep, "sync_error", 0.0) > 0.05
        assert ep.metrics["sync_error"][-1] < 3e-3
        assert ep.metrics["orbit_distance"][-1] < 3e-2


def test_other_amplitude_is_reached():
    """amplitude = 0.15 rad (c re-solved for the 5 s period): amplitude within 3·10⁻³ and
    sync error < 3·10⁻³ after three periods."""
    for ep in episodes(amplitude=0.15, seeds=(0, 1)):
        assert abs(ep.metrics["amplitude"][-1] - 0.15) < 3e-3
        assert ep.metrics["sync_error"][-1] < 3e-3
