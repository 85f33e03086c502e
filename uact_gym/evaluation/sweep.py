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
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import gymnasium as gym

from uact_gym.wrappers import ActionDelay, ActionNoise, ObservationNoise, RandomPushes

PUSH_RATE = 0.5  # pushes per second in a ``push`` sweep


@dataclasses.dataclass(frozen=True)
class Sweep:
    """One perturbation axis: ``kind`` (and ``name`` for ``param``) and its ``values``."""

    kind: str
    values: tuple[float, ...]
    name: str | None = None

    @property
    def label(self) -> str:
        return {"param": f"{self.name} multiplier", "obs_noise": "observation noise std",
                "act_noise": "action noise std / bound", "delay": "action delay [steps]",
                "push": "push impulse [N·s]"}[self.kind]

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
    if kind not in ("param", "obs_noise", "act_noise", "delay", "push"):
        raise ValueError(f"unknown sweep kind {kind!r}; use param:NAME, obs_noise, act_noise, delay or push")
    if kind == "param" and not name:
        raise ValueError("a parameter sweep names its parameter: param:NAME=v1,v2")
    try:
        values = tuple(float(v) for v in tail.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"sweep values must be numbers, got {tail!r}") from None
    if not values:
        raise ValueError(f"sweep {text!r} has no values")
    if kind == "delay" and any(v != int(v) or v < 0 for v in values):
        raise ValueError(f"delay sweep values must be non-negative integers, got {values}")
    return Sweep(kind, values, name or None)
