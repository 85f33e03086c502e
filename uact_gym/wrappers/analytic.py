"""Wrappers that bring the reference controller into learning: residual RL and imitation."""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import numpy as np

from uact_gym import baselines
from uact_gym.wrappers.perturbations import checked_action, require_box_actions


class ResidualControl(gym.Wrapper):
    """Residual RL: the applied action is the reference controller's plus the policy's.

    The wrapped action space is the residual, ``scale`` times the env's bounds on each side
    (so ``scale=0.2`` lets the policy correct the controller by up to 20 % of the bound).
    ``info["reference_action"]`` and ``info["residual_action"]`` record both parts.

    Args:
        env: a uact_gym env.
        scale: residual bound as a fraction of the action bound.
        controller: the reference policy (default ``baselines.make(env)``).
    """

    def __init__(self, env: gym.Env, scale: float = 0.2, controller: Any = None):
        super().__init__(env)
        require_box_actions(env, "ResidualControl")
        if isinstance(scale, bool) or not (isinstance(scale, numbers.Real) and 0.0 < scale < float("inf")):
            raise ValueError(f"residual scale must be a positive finite number, got {scale!r}")
        self.controller = controller if controller is not None else baselines.make(env)
        high = (scale * env.action_space.high).astype(np.float32)
        self.action_space = gym.spaces.Box(-high, high, dtype=np.float32)
        self._obs = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset()
        self._obs = obs
        return obs, info

    def step(self, action):
        residual = np.clip(checked_action(self.env, action), self.action_space.low, self.action_space.high)
        reference, _ = self.controller.predict(self._obs)
        obs, reward, terminated, truncated, info = self.env.step((reference + residual).astype(np.float32))
        info["reference_action"], info["residual_action"] = reference, residual
        self._obs = obs
        return obs, reward, terminated, truncated, info


class TeacherAction(gym.Wrapper):
    """Imitation: ``info["teacher_action"]`` is the reference controller's action for the
    observation just returned (what the teacher would do next). The action actually applied
    is the caller's."""

    def __init__(self, env: gym.Env, controller: Any = None):
        super().__init__(env)
        self.controller = controller if controller is not None else baselines.make(env)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset()
        info["teacher_action"] = self.controller.predict(obs)[0]
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if not (terminated or truncated):
            info["teacher_action"] = self.controller.predict(obs)[0]
        return obs, reward, terminated, truncated, info
