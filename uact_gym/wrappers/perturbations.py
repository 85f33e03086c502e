"""Perturbation wrappers: the robustness conditions under which policies are compared.

Each draws its randomness from its own generator, seeded from the ``seed`` given to
``reset`` (so paired seeds give paired perturbations across policies), and records what
it did in ``info`` under its own key.
"""

from __future__ import annotations

from collections import deque
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

#: draws of RandomizeParams before it gives up on ranges the model's constraints exclude
MAX_DRAWS = 100

_SEED_OFFSETS = {"params": 1, "obs_noise": 2, "act_noise": 3, "push": 4}


class _SeededWrapper(gym.Wrapper):
    """Keeps a generator re-seeded from each ``reset(seed=...)`` (offset per wrapper kind)."""

    _kind = "params"

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.rng = np.random.default_rng()

    def _reseed(self, seed: int | None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng([seed, _SEED_OFFSETS[self._kind]])


class RandomizeParams(_SeededWrapper):
    """Draw physical parameters per episode: each named parameter is its nominal value times
    a factor uniform in ``[low, high]``, passed through ``reset(options={"params": ...})``.
    A combination the model's ``Params`` rejects (a range or a relation between fields) is
    redrawn, so every episode gets an admissible model.

    Args:
        env: a uact_gym env.
        multipliers: parameter name -> ``(low, high)`` factor range, e.g. ``{"M": (0.8, 1.2)}``.
    """

    _kind = "params"

    def __init__(self, env: gym.Env, multipliers: Mapping[str, tuple[float, float]]):
        super().__init__(env)
        nominal = env.unwrapped.nominal_params
        for name, (low, high) in multipliers.items():
            if name not in nominal.field_names():
                raise ValueError(f"unknown parameter {name!r}; known: {list(nominal.field_names())}")
            if not 0.0 < low <= high:
                raise ValueError(f"multiplier range for {name!r} must satisfy 0 < low <= high, got ({low}, {high})")
        self.multipliers = {k: (float(lo), float(hi)) for k, (lo, hi) in multipliers.items()}

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        self._reseed(seed)
        drawn = self._draw(self.env.unwrapped.nominal_params)
        options = dict(options or {})
        options["params"] = {**drawn, **dict(options.get("params") or {})}
        obs, info = self.env.reset(seed=seed, options=options)
        info["randomized_params"] = drawn
        return obs, info


    def _draw(self, nominal) -> dict[str, float]:
        """One admissible draw: combinations the model's constraints reject are redrawn."""
        for _ in range(MAX_DRAWS):
            drawn = {name: getattr(nominal, name) * self.rng.uniform(lo, hi) for name, (lo, hi) in self.multipliers.items()}
            try:
                nominal.replace(**drawn)
            except ValueError:
                continue
            return drawn
        raise ValueError(f"no admissible parameters in {MAX_DRAWS} draws from {self.multipliers}: narrow the ranges")


class ObservationNoise(_SeededWrapper):
    """Add zero-mean Gaussian noise to observations: ``std`` in the observation's units
    (a scalar or one value per component)."""

    _kind = "obs_noise"

    def __init__(self, env: gym.Env, std: float | np.ndarray):
        super().__init__(env)
        self.std = np.broadcast_to(np.asarray(std, dtype=np.float64), env.observation_space.shape).copy()
        if np.any(self.std < 0) or not np.all(np.isfinite(self.std)):
            raise ValueError(f"observation noise std must be finite and >= 0, got {std!r}")

    def _noisy(self, obs: np.ndarray) -> np.ndarray:
        return (obs + self.rng.normal(0.0, 1.0, obs.shape) * self.std).astype(obs.dtype)

    def reset(self, *, seed=None, options=None):
        self._reseed(seed)
        obs, info = self.env.reset(seed=seed, options=options)
        return self._noisy(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._noisy(obs), reward, terminated, truncated, info


class ActionNoise(_SeededWrapper):
    """Add zero-mean Gaussian noise to actions before the env (then clipped by the env):
    ``std`` as a fraction of each action's bound."""

    _kind = "act_noise"

    def __init__(self, env: gym.Env, std: float | np.ndarray):
        super().__init__(env)
        fraction = np.broadcast_to(np.asarray(std, dtype=np.float64), env.action_space.shape)
        if np.any(fraction < 0) or not np.all(np.isfinite(fraction)):
            raise ValueError(f"action noise std must be finite and >= 0, got {std!r}")
        self.std = fraction * env.action_space.high.astype(np.float64)

    def reset(self, *, seed=None, options=None):
        self._reseed(seed)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        noisy = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        noisy = noisy + self.rng.normal(0.0, 1.0, noisy.shape) * self.std
        return self.env.step(noisy.astype(np.float32))


class ActionDelay(gym.Wrapper):
    """Apply each action ``steps`` control periods late (zero action until then): the
    transport delay of a real sensing-computing-actuation chain."""

    def __init__(self, env: gym.Env, steps: int):
        super().__init__(env)
        if int(steps) != steps or steps < 0:
            raise ValueError(f"delay steps must be a non-negative integer, got {steps!r}")
        self.delay = int(steps)
        self._queue: deque = deque()

    def reset(self, *, seed=None, options=None):
        zero = np.zeros(self.action_space.shape, dtype=np.float32)
        self._queue = deque([zero] * self.delay)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self._queue.append(np.asarray(action, dtype=np.float32).reshape(self.action_space.shape))
        return self.env.step(self._queue.popleft())


class RandomPushes(_SeededWrapper):
    """Random external impulses on the env's ``push_body``: at each step with probability
    ``rate * control_period`` (a Poisson process of ``rate`` pushes per second), a linear
    impulse of magnitude ``magnitude`` (N·s) in a random horizontal direction, through the
    engine base's ``apply_impulse``. ``info["push"]`` holds the impulse of that step."""

    _kind = "push"

    def __init__(self, env: gym.Env, magnitude: float, rate: float = 0.5):
        super().__init__(env)
        if not (magnitude >= 0 and np.isfinite(magnitude)) or not (rate >= 0 and np.isfinite(rate)):
            raise ValueError(f"push magnitude and rate must be finite and >= 0, got {magnitude!r}, {rate!r}")
        if getattr(env.unwrapped, "push_body", None) is None:
            raise ValueError(f"{type(env.unwrapped).__name__} cannot be pushed (no push_body)")
        self.magnitude, self.rate = float(magnitude), float(rate)
        self._planar = hasattr(env.unwrapped, "space")

    def reset(self, *, seed=None, options=None):
        self._reseed(seed)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        base = self.env.unwrapped
        impulse = None
        if self.magnitude > 0 and self.rng.random() < self.rate * base.control_period:
            angle = self.rng.uniform(0.0, 2.0 * np.pi)
            if self._planar:
                impulse = self.magnitude * np.array([np.sign(np.cos(angle)) or 1.0, 0.0])
            else:
                impulse = self.magnitude * np.array([np.cos(angle), np.sin(angle), 0.0])
            base.apply_impulse(impulse)
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["push"] = impulse
        return obs, reward, terminated, truncated, info
