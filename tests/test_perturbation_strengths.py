"""Every perturbation wrapper applies the strength it is given, at several strengths and per
component (``uact_gym.wrappers.perturbations``).

Noise is checked statistically on N = 20 000 draws: the sample mean of N(0, σ²) has standard
error σ/√N and the sample standard deviation ≈ σ/√(2N) (0.5 % of σ), so a 5-standard-error
band (mean within 5σ/√N, std within 2.5 % of σ) fails a correct wrapper with probability
< 1e-6 while any strength error above 2.5 % (or a component mix-up) fails it. Counts of
random events are checked the same way against their binomial law.
"""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.wrappers import ActionDelay, ActionNoise, ObservationNoise, RandomizeParams, RandomPushes

N = 20_000
BOUNDS = np.array([2.0, 5.0, 0.5])


class EchoEnv(gym.Env):
    """Observation = the action it received, unclipped (bounds ``BOUNDS``); base observation
    on reset: ``RESET_OBS``."""

    RESET_OBS = np.array([0.3, -1.0, 2.0], np.float32)
    observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
    action_space = gym.spaces.Box(-BOUNDS.astype(np.float32), BOUNDS.astype(np.float32), dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.RESET_OBS.copy(), {}

    def step(self, action):
        return np.asarray(action, np.float32).copy(), 0.0, False, False, {}


class PushableEchoEnv(EchoEnv):
    """An env RandomPushes accepts (it declares a body and spatial wrenches): records every
    impulse applied to it."""

    disturbance_bodies = ("body",)
    wrench_shape = (3, 3)
    control_period = 0.01

    def __init__(self):
        self.impulses = []

    def apply_wrench(self, force, torque=None, duration=None, body=None):
        assert torque is None and duration is None and body is None  # an impulse on the default body
        self.impulses.append(np.array(force, dtype=np.float64))


def assert_gaussian(samples, mean, std):
    samples = np.asarray(samples, dtype=np.float64)
    std = np.broadcast_to(np.asarray(std, dtype=np.float64), samples.shape[1:])
    assert np.all(np.abs(samples.mean(axis=0) - mean) <= 5 * std / np.sqrt(len(samples)) + 1e-6)
    np.testing.assert_allclose(samples.std(axis=0), std, rtol=0.025)


@pytest.mark.parametrize("std", [0.01, 0.3, [0.02, 0.5, 0.1], [0.0, 0.2, 1.5]])
def test_observation_noise_has_the_requested_std_per_component(std):
    env = ObservationNoise(EchoEnv(), std=std)
    obs, _ = env.reset(seed=1)
    action = np.array([1.0, -2.0, 0.25], np.float32)
    samples = np.array([env.step(action)[0] for _ in range(N)])
    assert_gaussian(samples, action, std)
    zero = np.asarray(std) == 0
    if np.any(zero):  # a zero std leaves that component exact
        np.testing.assert_array_equal(samples[:, np.broadcast_to(zero, (3,))], np.broadcast_to(action, (N, 3))[:, zero])


def test_observation_noise_also_perturbs_the_reset_observation():
    env = ObservationNoise(EchoEnv(), std=[0.1, 0.0, 1.0])
    samples = np.array([env.reset(seed=s)[0] for s in range(N // 4)])
    np.testing.assert_allclose(samples.std(axis=0), [0.1, 0.0, 1.0], rtol=0.05)
    np.testing.assert_array_equal(samples[:, 1], EchoEnv.RESET_OBS[1])


@pytest.mark.parametrize("fraction", [0.01, 0.2, [0.02, 0.1, 0.2], [0.2, 0.0, 0.05]])
def test_action_noise_std_is_the_requested_fraction_of_each_bound(fraction):
    """Actions 10 % of the bound and std ≤ 20 % of it: a clip at the bound (≥ 4.5σ away)
    changes the sample std by < 1e-4 relative."""
    env = ActionNoise(EchoEnv(), std=fraction)
    env.reset(seed=2)
    action = (0.1 * BOUNDS * np.array([1.0, -1.0, 1.0])).astype(np.float32)
    samples = np.array([env.step(action)[0] for _ in range(N)])
    assert_gaussian(samples, action, np.asarray(fraction) * BOUNDS)


@pytest.mark.parametrize("steps", [0, 1, 2, 5])
def test_action_delay_is_the_requested_number_of_periods(steps):
    env = ActionDelay(EchoEnv(), steps=steps)
    for episode in range(2):  # the second episode starts from zeros again, not the first's queue
        env.reset(seed=episode)
        sign = 1 - 2 * episode  # actions inside the bounds, different in each episode
        sent = [(sign * BOUNDS * np.array([k, -k, 0.5 * k]) / 12).astype(np.float32) for k in range(1, 12)]
        seen = [env.step(a)[0] for a in sent]
        zero = np.zeros(3, np.float32)
        expected = [zero] * steps + sent[: len(sent) - steps]
        np.testing.assert_array_equal(np.array(seen), np.array(expected))


@pytest.mark.parametrize("steps", [1, 3])
def test_delayed_env_is_the_plain_env_driven_by_the_shifted_actions(steps):
    """On a real env: the delayed run equals a plain run fed zeros, then the same actions."""
    rng = np.random.default_rng(steps)
    actions = rng.uniform(-40.0, 40.0, size=(30, 1)).astype(np.float32)
    delayed = ActionDelay(gym.make("UAct/Unicycle-v0"), steps=steps)
    plain = gym.make("UAct/Unicycle-v0")
    delayed.reset(seed=0)
    plain.reset(seed=0)
    shifted = np.concatenate([np.zeros((steps, 1), np.float32), actions[:-steps]])
    for a, b in zip(actions, shifted):
        np.testing.assert_array_equal(delayed.step(a)[0], plain.step(b)[0])


@pytest.mark.parametrize("magnitude, rate", [(0.5, 1.0), (20.0, 5.0), (3.0, 30.0)])
def test_random_pushes_have_the_requested_size_and_rate(magnitude, rate):
    base = PushableEchoEnv()
    env = RandomPushes(base, magnitude=magnitude, rate=rate)
    env.reset(seed=3)
    recorded = [env.step(np.zeros(3, np.float32))[4]["push"] for _ in range(N)]
    pushes = [p for p in recorded if p is not None]
    p = rate * base.control_period
    assert abs(len(pushes) - N * p) <= 5 * np.sqrt(N * p * (1 - p))
    assert len(base.impulses) == len(pushes)
    for applied, reported in zip(base.impulses, pushes):
        np.testing.assert_array_equal(applied, reported)
    impulses = np.array(pushes)
    np.testing.assert_allclose(np.linalg.norm(impulses, axis=1), magnitude, rtol=1e-12)
    np.testing.assert_array_equal(impulses[:, 2], 0.0)  # horizontal
    # directions uniform on the circle: each horizontal component has mean 0 and variance ½
    directions = impulses[:, :2] / magnitude
    assert np.all(np.abs(directions.mean(axis=0)) < 5 * np.sqrt(0.5 / len(directions)))


def test_random_pushes_of_zero_size_never_push():
    base = PushableEchoEnv()
    env = RandomPushes(base, magnitude=0.0, rate=50.0)
    env.reset(seed=0)
    assert all(env.step(np.zeros(3, np.float32))[4]["push"] is None for _ in range(200))
    assert base.impulses == []


@pytest.mark.parametrize("ranges", [{"M": (0.8, 1.2)}, {"M": (0.5, 0.6), "m": (1.5, 3.0)}, {"l": (1.0, 1.0)}])
def test_randomize_params_draws_uniform_factors_in_each_range(ranges):
    """Factors uniform on [low, high]: mean (low + high)/2 and std (high − low)/√12 within
    5 standard errors over 2 000 episodes, every draw inside its range, applied to the env."""
    env = RandomizeParams(gym.make("UAct/Unicycle-v0"), ranges)
    nominal = env.unwrapped.nominal_params
    n = 2000
    factors = {name: [] for name in ranges}
    for seed in range(n):
        _, info = env.reset(seed=seed)
        for name in ranges:
            value = getattr(env.unwrapped.params, name)
            assert value == info["randomized_params"][name]
            factors[name].append(value / getattr(nominal, name))
    for name, (low, high) in ranges.items():
        f = np.array(factors[name])
        assert np.all((f >= low * (1 - 1e-12)) & (f <= high * (1 + 1e-12)))
        width = high - low
        assert abs(f.mean() - (low + high) / 2) <= 5 * width / np.sqrt(12 * n) + 1e-12
        assert f.std() == pytest.approx(width / np.sqrt(12), rel=0.1, abs=1e-12)
    untouched = [k for k in nominal.field_names() if k not in ranges]
    assert all(getattr(env.unwrapped.params, k) == getattr(nominal, k) for k in untouched)
