"""The interface every reference (analytic) controller offers.

It is Stable-Baselines3's ``predict`` signature, so the evaluator treats an analytic
controller and a trained agent alike::

    action, state = controller.predict(obs, state=None, episode_start=None, deterministic=True)

A controller reads only observations and a model ``Params`` (which may differ from the
plant's on purpose, to study model mismatch). Controllers with internal states (adaptive
estimates, dynamic feedback, clocks) reset them in :meth:`ReferenceController.reset`;
``episode_start`` (SB3's vectorised-env flag) resets the matching copy.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np


class ReferenceController:
    """Base class: subclasses implement :meth:`act` for one observation, and :meth:`reset`.

    Args:
        observation_dim: length of the observation vector the controller expects.
        action_low, action_high: the env's action bounds (physical units); actions are
            clipped to them, as the env would.
    """

    def __init__(self, observation_dim: int, action_low: np.ndarray, action_high: np.ndarray):
        self.observation_dim = int(observation_dim)
        self.action_low = np.asarray(action_low, dtype=np.float64)
        self.action_high = np.asarray(action_high, dtype=np.float64)
        self._copies: list[ReferenceController] = []

    def reset(self) -> None:
        """Reset internal states to their initial values (start of an episode)."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """Action (float64, physical units) for one observation; advances internal states."""
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-compatible: one observation ``(obs_dim,)`` or a batch ``(n_envs, obs_dim)``.

        A batch is served by one independent copy of the controller per row, so internal
        states never mix between environments. Returns ``(action, state)`` with
        ``state`` passed through unchanged (these controllers keep their own state).
        """
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[-1:] != (self.observation_dim,) or obs.ndim not in (1, 2):
            raise ValueError(
                f"{type(self).__name__} expects observations of shape ({self.observation_dim},) "
                f"or (n_envs, {self.observation_dim}), got {obs.shape}"
            )
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"{type(self).__name__} received a non-finite observation: {obs}")
        if obs.ndim == 1:
            if episode_start is not None and bool(np.any(episode_start)):
                self.reset()
            return self._clip(self.act(obs)).astype(np.float32), state
        n_envs = obs.shape[0]
        while len(self._copies) < n_envs:
            twin = copy.deepcopy(self)
            twin._copies = []
            twin.reset()
            self._copies.append(twin)
        starts = np.zeros(n_envs, bool) if episode_start is None else np.broadcast_to(episode_start, (n_envs,))
        actions = []
        for row, twin, start in zip(obs, self._copies, starts):
            if start:
                twin.reset()
            actions.append(twin._clip(twin.act(row)))
        return np.stack(actions).astype(np.float32), state

    def _clip(self, action: np.ndarray) -> np.ndarray:
        return np.clip(action, self.action_low, self.action_high)
