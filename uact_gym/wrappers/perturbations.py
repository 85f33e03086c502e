"""Perturbation wrappers: the robustness conditions under which policies are compared.

Each random one draws its randomness from its own generator, seeded from the ``seed``
given to ``reset`` (so paired seeds give paired perturbations across policies), and
records what it did in ``info`` under its own key (:class:`ActuatorGain` and
:class:`Encoder` are deterministic). A wrapper that acts on actions checks each action
on entry by the env's own rules (the same ``ValueError``) and clips it where the env would,
so a perturbation never turns a valid action into an invalid one, nor defers an error.
"""

from __future__ import annotations

import math
import numbers
from collections import deque
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

#: draws of RandomizeParams before it gives up on ranges the model's constraints exclude
MAX_DRAWS = 100

_SEED_OFFSETS = {"params": 1, "obs_noise": 2, "act_noise": 3, "push": 4}


def require_box_actions(env: gym.Env, wrapper: str) -> None:
    """``ValueError`` unless ``env``'s actions are a finite Box shaped like the base env's."""
    space, base = env.action_space, env.unwrapped.action_space
    if not isinstance(space, gym.spaces.Box) or space.shape != base.shape or not (
        np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    ):
        raise ValueError(f"{wrapper} needs a finite Box action space of shape {base.shape}, got {space}")


def checked_action(env: gym.Env, action: Any) -> np.ndarray:
    """``action`` as the env would take it, float64: checked by the base env's own rules
    (numeric, finite, its shape; the same ``ValueError``) and, for a uact_gym env (which
    clips), clipped to ``env.action_space``. Another env gets the checked action unclipped."""
    space, base = env.action_space, env.unwrapped
    if not clips_actions(env):
        return _plain_check(action, base.action_space.shape)
    checked = base._check_action(action)
    if space == base.action_space:
        return checked
    return np.clip(np.asarray(action, dtype=np.float64).reshape(space.shape), space.low, space.high)


def clips_actions(env: gym.Env) -> bool:
    """Whether the env under the wrappers is a uact_gym env, which clips actions to its bounds."""
    return hasattr(env.unwrapped, "_check_action")


def _plain_check(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.asarray(action)
        if a.dtype.kind not in "biuf":
            raise TypeError
        a = a.astype(np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be numeric, got {action!r}") from None
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"action must be finite, got {a}")
    return a


def scalable_parameters(params: Any) -> tuple[str, ...]:
    """Names of the physical parameters that are real numbers (a multiplier applies to
    them; true/false settings and names are left out)."""
    return tuple(name for name in params.field_names()
                 if isinstance(getattr(params, name), numbers.Real) and not isinstance(getattr(params, name), bool))


def check_multiplier_range(name: str, low: Any, high: Any) -> tuple[float, float]:
    """``(low, high)`` as floats, or ``ValueError`` unless ``0 < low <= high < inf``."""
    try:
        lo, hi = float(low), float(high)
    except (TypeError, ValueError):
        raise ValueError(f"multiplier range for {name!r} must be two numbers, got ({low!r}, {high!r})") from None
    if not (0.0 < lo <= hi and math.isfinite(hi)):
        raise ValueError(f"multiplier range for {name!r} must satisfy 0 < low <= high < inf, got ({low}, {high})")
    return lo, hi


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
        scalable = scalable_parameters(nominal)
        self.multipliers: dict[str, tuple[float, float]] = {}
        for name, bounds in dict(multipliers).items():
            if name not in nominal.field_names():
                raise ValueError(f"unknown parameter {name!r}; known: {list(nominal.field_names())}")
            if name not in scalable:
                raise ValueError(f"parameter {name!r} = {getattr(nominal, name)!r} is not a number and cannot be "
                                 f"multiplied; numeric parameters: {list(scalable)}")
            if not (isinstance(bounds, (tuple, list)) and len(bounds) == 2):
                raise ValueError(f"multiplier range for {name!r} must be a pair (low, high), got {bounds!r}")
            self.multipliers[name] = check_multiplier_range(name, *bounds)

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
        self.std = _broadcast_std(std, env.observation_space.shape, "observation noise std")
        if np.any(self.std > np.finfo(env.observation_space.dtype).max):
            raise ValueError(f"observation noise std must be finite in {env.observation_space.dtype}, got {std!r}")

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
        require_box_actions(env, "ActionNoise")
        fraction = _broadcast_std(std, env.action_space.shape, "action noise std")
        self.std = fraction * env.action_space.high.astype(np.float64)
        if not np.all(np.isfinite(self.std)):
            raise ValueError(f"action noise std must be finite, got {std!r} of the bound {env.action_space.high}")

    def reset(self, *, seed=None, options=None):
        self._reseed(seed)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        space = self.env.action_space
        noisy = checked_action(self.env, action) + self.rng.normal(0.0, 1.0, space.shape) * self.std
        if clips_actions(self.env):
            noisy = np.clip(noisy, space.low, space.high)
        return self.env.step(noisy.astype(np.float32))


class ActionDelay(gym.Wrapper):
    """Apply each action ``steps`` control periods late (zero action until then): the
    transport delay of a real sensing-computing-actuation chain."""

    def __init__(self, env: gym.Env, steps: int):
        super().__init__(env)
        require_box_actions(env, "ActionDelay")
        integral = isinstance(steps, numbers.Integral) or (isinstance(steps, float) and steps.is_integer())
        if isinstance(steps, bool) or not integral or steps < 0:
            raise ValueError(f"delay steps must be a non-negative integer, got {steps!r}")
        self.delay = int(steps)
        self._zero = np.zeros(self.action_space.shape, dtype=np.float32)
        self._queue: deque = deque()
        self._zeros_due = self.delay  # zero actions still to apply (not stored: a delay may be long)

    def reset(self, *, seed=None, options=None):
        self._queue, self._zeros_due = deque(), self.delay
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self._queue.append(checked_action(self.env, action).astype(np.float32))
        if self._zeros_due:
            self._zeros_due -= 1
            return self.env.step(self._zero)
        return self.env.step(self._queue.popleft())


class RandomPushes(_SeededWrapper):
    """Random external impulses on the env's default disturbance body: at each step with
    probability ``rate * control_period`` (a Poisson process of ``rate`` pushes per second),
    a linear impulse of magnitude ``magnitude`` (N·s) in a random horizontal direction,
    through the env's ``apply_wrench``. Horizontal is ±x for a planar env (force size 2 in
    its ``wrench_shape``: the sign of the direction drawn on the circle) and the x-y plane
    for a spatial one. ``info["push"]`` holds the impulse of that step."""

    _kind = "push"

    def __init__(self, env: gym.Env, magnitude: float, rate: float = 0.5):
        super().__init__(env)
        if not (magnitude >= 0 and np.isfinite(magnitude)) or not (rate >= 0 and np.isfinite(rate)):
            raise ValueError(f"push magnitude and rate must be finite and >= 0, got {magnitude!r}, {rate!r}")
        base = env.unwrapped
        if not getattr(base, "disturbance_bodies", ()) or not hasattr(base, "apply_wrench"):
            raise ValueError(f"{type(base).__name__} cannot be pushed (no disturbance_bodies and apply_wrench)")
        if base.wrench_shape[0] not in (2, 3):
            raise ValueError(f"RandomPushes pushes planar or spatial bodies (force size 2 or 3), got wrench_shape "
                             f"{base.wrench_shape}")
        self.magnitude, self.rate = float(magnitude), float(rate)
        self._planar = base.wrench_shape[0] == 2

    def reset(self, *, seed=None, options=None):
        self._reseed(seed)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        checked_action(self.env, action)  # a step that will raise must not push first
        base = self.env.unwrapped
        impulse = None
        if self.magnitude > 0 and self.rng.random() < self.rate * base.control_period:
            angle = self.rng.uniform(0.0, 2.0 * np.pi)
            if self._planar:
                impulse = self.magnitude * np.array([np.sign(np.cos(angle)) or 1.0, 0.0])
            else:
                impulse = self.magnitude * np.array([np.cos(angle), np.sin(angle), 0.0])
            base.apply_wrench(impulse)
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["push"] = impulse
        return obs, reward, terminated, truncated, info


class ActuatorGain(gym.Wrapper):
    """A weaker or stronger actuator: the env receives ``factor`` × the commanded action
    (after the env's own check and clipping of the command), clipped again to the bounds.
    ``info["applied_action"]`` holds what was applied (float64, physical units)."""

    def __init__(self, env: gym.Env, factor: float):
        super().__init__(env)
        require_box_actions(env, "ActuatorGain")
        if isinstance(factor, bool) or not isinstance(factor, numbers.Real) or not (factor >= 0 and math.isfinite(factor)):
            raise ValueError(f"actuator factor must be a finite number >= 0, got {factor!r}")
        self.factor = float(factor)

    def step(self, action):
        space = self.env.action_space
        applied = self.factor * checked_action(self.env, action)
        if clips_actions(self.env):
            applied = np.clip(applied, space.low, space.high)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        info["applied_action"] = applied
        return obs, reward, terminated, truncated, info


class Encoder(gym.Wrapper):
    """Angles as an incremental encoder reports them and their rates as a first-order
    derivator estimates them, as on the 2kπ robot (0.000628 rad, i.e. 10 000 counts per
    turn, at a 4 ms period).

    Each entry of an angle block is replaced by ``resolution · round(angle / resolution)``
    and, where the angle has a rate block in the observation, that rate by the difference
    quotient of the quantized angle over the control period,
    ``(q̂ₖ − q̂ₖ₋₁) / control_period``, the difference wrapped to [−π, π) (an angle reported
    modulo 2π does not jump). At reset there is no earlier sample: the previous one is the
    angle one period back along the true rate, ``q₀ − T·q̇₀``, quantized, so the estimate
    has the same form from the first observation on. ``resolution`` 0: no quantization
    (the derivator alone).

    Args:
        env: an env with an observation layout (``env.unwrapped.observation_layout``).
        resolution: rad per count, ≥ 0.
        blocks: angle block name -> the name of its rate block, or ``None`` when the rate
            is not observed; every angle block in rad, every rate block in rad/s, of the
            angle's size.
    """

    def __init__(self, env: gym.Env, resolution: float, blocks: Mapping[str, str | None]):
        super().__init__(env)
        if isinstance(resolution, bool) or not isinstance(resolution, numbers.Real) or not (
                resolution >= 0 and math.isfinite(resolution)):
            raise ValueError(f"encoder resolution must be a finite number >= 0 (rad), got {resolution!r}")
        layout = getattr(env.unwrapped, "observation_layout", None)
        if layout is None:
            raise ValueError(f"Encoder needs an observation layout; {type(env.unwrapped).__name__} declares none")
        if not blocks:
            raise ValueError("Encoder needs at least one angle block")
        angles, rates = [], []
        for angle, rate in dict(blocks).items():
            block = _layout_block(layout, angle, "rad")
            angles.append(np.arange(block.size) + layout.slice(angle).start)
            if rate is not None:
                if _layout_block(layout, rate, "rad/s").size != block.size:
                    raise ValueError(f"rate block {rate!r} has {layout.block(rate).size} entries, the angle block "
                                     f"{angle!r} {block.size}")
                rates.append(np.arange(block.size) + layout.slice(rate).start)
            else:
                rates.append(np.full(block.size, -1))
        self.resolution = float(resolution)
        self.period = float(env.unwrapped.control_period)
        self._angles = np.concatenate(angles)
        rate_index = np.concatenate(rates)
        self._has_rate = rate_index >= 0
        self._rates = rate_index[self._has_rate]
        self._previous = np.zeros(len(self._angles))

    def quantize(self, angle: np.ndarray) -> np.ndarray:
        """``resolution · round(angle / resolution)`` (the angle itself at resolution 0)."""
        if self.resolution == 0:
            return np.asarray(angle, dtype=np.float64)
        return self.resolution * np.round(np.asarray(angle, dtype=np.float64) / self.resolution)

    def _measured(self, obs: np.ndarray, previous: np.ndarray) -> np.ndarray:
        quantized = self.quantize(obs[self._angles])
        out = np.array(obs, dtype=np.float64)
        out[self._angles] = quantized
        step = np.remainder(quantized - previous + np.pi, 2 * np.pi) - np.pi
        out[self._rates] = step[self._has_rate] / self.period
        self._previous = quantized
        return out.astype(obs.dtype)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        rate = np.zeros(len(self._angles))
        rate[self._has_rate] = obs[self._rates]
        return self._measured(obs, self.quantize(obs[self._angles] - self.period * rate)), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._measured(obs, self._previous), reward, terminated, truncated, info


def _layout_block(layout: Any, name: str, unit: str) -> Any:
    try:
        block = layout.block(name)
    except KeyError as error:
        raise ValueError(str(error).strip("'\"")) from None
    if block.unit != unit:
        raise ValueError(f"observation block {name!r} is in {block.unit}, an encoder block must be in {unit}")
    return block


def _broadcast_std(std: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        out = np.broadcast_to(np.asarray(std, dtype=np.float64), shape).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number or one number per component {shape}, got {std!r}") from None
    if np.any(out < 0) or not np.all(np.isfinite(out)):
        raise ValueError(f"{what} must be finite and >= 0, got {std!r}")
    return out
