"""Robustness sweeps: the same policies, seeds and metrics under growing perturbations.

A sweep is written ``KIND=v1,v2,...`` (``KIND:NAME=...`` for parameters):

=====================  ===============================================================
``param:M=0.8,1,1.2``  multiply physical parameter ``M`` by each factor (model mismatch:
                       the reference controller keeps its nominal model)
``obs_noise=0,0.01``   Gaussian observation noise, std in observation units
``act_noise=0,0.05``   Gaussian action noise, std as a fraction of the action bound
``delay=0,1,2``        action delay in control periods
``push=0,10,20``       random pushes of this impulse (N·s), 0.5 per second on average
=====================  ===============================================================

Values are finite: multipliers positive, noise and push sizes non-negative, delays
non-negative integers. Parameter names are the model's ``Params`` fields, case-sensitive
(``M`` and ``m`` are different masses), and only real-valued ones (a multiplier on a
true/false setting means nothing). :func:`parse_sweep` checks the text,
:meth:`Sweep.check` what depends on the env (the name, each value's admissible model,
whether the env can be pushed).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Any, Callable

import gymnasium as gym

from uact_gym.wrappers import ActionDelay, ActionNoise, ObservationNoise, RandomPushes
from uact_gym.wrappers.perturbations import scalable_parameters

KINDS = ("param", "obs_noise", "act_noise", "delay", "push")

PUSH_RATE = 0.5  # pushes per second in a ``push`` sweep


@dataclasses.dataclass(frozen=True)
class Sweep:
    """One perturbation axis: ``kind`` (and ``name`` for ``param``) and its ``values``."""

    kind: str
    values: tuple[float, ...]
    name: str | None = None

    @property
    def key(self) -> str:
        """``"param:M"``, ``"delay"``, ...: the axis, as written before ``=``."""
        return f"param:{self.name}" if self.kind == "param" else self.kind

    @property
    def stem(self) -> str:
        """File name stem of the sweep's CSV and plot: ``sweep_param_M``, ``sweep_delay``."""
        return "sweep_" + self.key.replace(":", "_")

    @property
    def label(self) -> str:
        return {"param": f"{self.name} multiplier", "obs_noise": "observation noise std",
                "act_noise": "action noise std / bound", "delay": "action delay [steps]",
                "push": "push impulse [N·s]"}[self.kind]

    def check(self, env: gym.Env) -> None:
        """``ValueError`` unless every value of the sweep can run on ``env`` (unwrapped:
        its nominal params; wrapped: each perturbation is built on it once)."""
        if self.kind == "param":
            nominal = env.unwrapped.nominal_params
            scalable = scalable_parameters(nominal)
            if self.name not in scalable:
                if self.name in nominal.field_names():
                    reason = f"{self.name} = {getattr(nominal, self.name)!r} is not a number"
                else:
                    close = difflib.get_close_matches(self.name, scalable, n=1)
                    reason = f"unknown parameter {self.name!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
                raise ValueError(f"sweep {self.key}: {reason}; numeric parameters: {list(scalable)}")
            for value in self.values:
                try:
                    nominal.replace(**self.reset_options(value, nominal)["params"])
                except ValueError as error:
                    raise ValueError(f"sweep {self.key}={value:g}: {error}") from None
            return
        steps = _episode_steps(env)
        if self.kind == "delay" and steps is not None and max(self.values) >= steps:
            raise ValueError(f"sweep delay={max(self.values):g}: a delay of the whole episode ({steps} steps) or "
                             f"more applies no action at all")
        for value in self.values:
            try:
                self.wrapper(value)(env)
            except ValueError as error:
                raise ValueError(f"sweep {self.key}={value:g}: {error}") from None

    def reset_options(self, value: float, nominal_params: Any) -> dict | None:
        if self.kind == "param":
            return {"params": {self.name: getattr(nominal_params, self.name) * value}}
        return None

    def wrapper(self, value: float) -> Callable[[gym.Env], gym.Env]:
        if self.kind == "obs_noise":
            return lambda env: ObservationNoise(env, std=value)
        if self.kind == "act_noise":
            return lambda env: ActionNoise(env, std=value)
        if self.kind == "delay":
            return lambda env: ActionDelay(env, steps=int(value))
        if self.kind == "push":
            return lambda env: RandomPushes(env, magnitude=value, rate=PUSH_RATE)
        return lambda env: env


def parse_sweep(text: str) -> Sweep:
    """``"param:M=0.8,1.2"`` -> ``Sweep("param", (0.8, 1.2), "M")`` (see the module docstring)."""
    if "=" not in text:
        raise ValueError(f"sweep must look like KIND=v1,v2 or param:NAME=v1,v2; got {text!r}")
    head, _, tail = text.partition("=")
    kind, _, name = head.partition(":")
    if kind not in KINDS:
        raise ValueError(f"unknown sweep kind {kind!r}; use param:NAME, obs_noise, act_noise, delay or push")
    if kind == "param" and not name.strip():
        raise ValueError("a parameter sweep names its parameter: param:NAME=v1,v2")
    if kind != "param" and name:
        raise ValueError(f"only a parameter sweep takes a name (param:NAME=...), got {head!r}")
    items = tail.split(",")
    if any(not v.strip() for v in items):
        raise ValueError(f"sweep {text!r} has an empty value")
    try:
        values = tuple(float(v) for v in items)
    except ValueError:
        raise ValueError(f"sweep values must be numbers, got {tail!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"sweep values must be finite, got {tail!r}")
    if kind == "param" and any(v <= 0 for v in values):
        raise ValueError(f"parameter sweep values are multipliers of the nominal value and must be > 0, got {tail!r}")
    if kind in ("obs_noise", "act_noise", "push") and any(v < 0 for v in values):
        raise ValueError(f"{kind} sweep values must be >= 0, got {tail!r}")
    if kind == "delay" and any(v != int(v) or v < 0 for v in values):
        raise ValueError(f"delay sweep values must be non-negative integers, got {tail!r}")
    return Sweep(kind, values, name.strip() or None)


def _episode_steps(env: gym.Env) -> int | None:
    """Steps in an episode of ``env`` (the shorter of Gymnasium's limit and the env's own
    ``episode_time``), or ``None`` when neither limits it."""
    limits = []
    if env.spec is not None and env.spec.max_episode_steps is not None:
        limits.append(int(env.spec.max_episode_steps))
    base = env.unwrapped
    episode_time, period = getattr(base, "episode_time", None), getattr(base, "control_period", None)
    if episode_time is not None and period and math.isfinite(episode_time):
        limits.append(int(math.ceil(episode_time / period - 1e-9)))
    return min(limits) if limits else None
