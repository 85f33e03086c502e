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
        obs, reward, terminated, truncated, info = self.env.step(applied_action(reference, residual))
        info["reference_action"], info["residual_action"] = reference, residual
        self._obs = obs
        return obs, reward, terminated, truncated, info


def applied_action(reference: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """What residual control applies: the controller's action plus the (already bounded)
    residual, float32, shape of the env's action."""
    return (reference + residual).astype(np.float32)


class ResidualPolicy:
    """A residual agent and its reference controller as one policy, acting as
    :class:`ResidualControl` applies them: the controller's action plus the agent's, the
    agent's clipped to the residual bounds. So a residual agent is evaluated and
    benchmarked like any policy (SB3's ``predict`` signature, ``reset`` between episodes).

    Args:
        agent: the residual policy (``predict``), acting in the residual space.
        controller: the reference controller (``predict``, ``reset``).
        residual_space: the residual's Box, ``scale`` times the env's bounds
            (``ResidualControl(env, scale).action_space``).
    """

    def __init__(self, agent: Any, controller: Any, residual_space: gym.spaces.Box):
        self.agent, self.controller = agent, controller
        self.low, self.high = residual_space.low, residual_space.high

    @classmethod
    def for_env(cls, agent_loader: Any, env: gym.Env, scale: float = 0.2) -> "ResidualPolicy":
        """The residual policy on ``env``: ``agent_loader(residual_env)`` loads the agent
        against the env as ``ResidualControl(env, scale)`` presents it."""
        residual_env = ResidualControl(env, scale=scale)
        return cls(agent_loader(residual_env), residual_env.controller, residual_env.action_space)

    def reset(self) -> None:
        self.controller.reset()
        if hasattr(self.agent, "reset"):
            self.agent.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        residual, _ = self.agent.predict(observation, deterministic=deterministic)
        reference, _ = self.controller.predict(observation)
        return applied_action(reference, np.clip(residual, self.low, self.high)), None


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
