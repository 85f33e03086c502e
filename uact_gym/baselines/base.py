"""The interface every reference (analytic) controller offers.

It is Stable-Baselines3's ``predict`` signature, so the evaluator treats an analytic
controller and a trained agent alike::

    action, state = controller.predict(obs, state=None, episode_start=None, deterministic=True)

A controller reads only observations and a model ``Params`` (which may differ from the
plant's on purpose, to study model mismatch). Controllers with internal states (adaptive
estimates, dynamic feedback, clocks) start an episode afresh where ``episode_start`` is
true (SB3's convention: ``True`` on the first step of each episode), or at :meth:`reset`.
"""

from __future__ import annotations

import copy
from typing import Any, Callable, Sequence

import numpy as np


class ReferenceController:
    """Base class: subclasses implement :meth:`act` for one observation and, when they keep
    internal states, :meth:`reset_state`.

    Args:
        observation_dim: length of the observation vector the controller expects.
        action_low, action_high: the env's action bounds (physical units); actions are
            clipped to them, as the env would.

    Attributes:
        action_transforms: maps applied, in order, to the clipped physical action before
            :meth:`predict` returns it (``uact_gym.baselines.make`` sets them so that the
            action is in the units of a ``RescaleAction``-wrapped env); empty by default.
    """

    def __init__(self, observation_dim: int, action_low: np.ndarray, action_high: np.ndarray):
        self.observation_dim = int(observation_dim)
        self.action_low = np.asarray(action_low, dtype=np.float64)
        self.action_high = np.asarray(action_high, dtype=np.float64)
        self.action_transforms: tuple[Callable[[np.ndarray], np.ndarray], ...] = ()
        self._copies: list[ReferenceController] = []

    def reset(self) -> None:
        """Start a new episode: reset the internal states of this controller and of the
        per-env copies that serve batched observations."""
        self.reset_state()
        for twin in self._copies:
            twin.reset_state()

    def reset_state(self) -> None:
        """Set this controller's own internal states to their initial values (override in
        controllers that have any; :meth:`reset` and ``episode_start`` call it)."""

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

        ``episode_start``: ``None`` (continue), or a flag per observation — a bool or
        shape ``(1,)`` for one observation, a bool or shape ``(n_envs,)`` for a batch;
        where it is true the controller (or that row's copy) starts a new episode before
        acting. A batch is served by one independent copy of the controller per row, so
        internal states never mix between environments. Returns ``(action, state)``:
        float32 actions of shape ``(n_act,)`` or ``(n_envs, n_act)``, in the units of the
        env the controller was made for, and ``state`` passed through unchanged (these
        controllers keep their own state).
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
            if self._starts(episode_start, 1)[0]:
                self.reset_state()
            return self._output(self.act(obs)), state
        n_envs = obs.shape[0]
        starts = self._starts(episode_start, n_envs)
        while len(self._copies) < n_envs:
            self._copies.append(self._fresh_copy())
        actions = []
        for row, twin, start in zip(obs, self._copies, starts):
            if start:
                twin.reset_state()
            actions.append(self._output(twin.act(row)))
        return np.stack(actions), state

    def _starts(self, episode_start: Any, n_envs: int) -> Sequence[bool]:
        if episode_start is None:
            return [False] * n_envs
        flags = np.asarray(episode_start)
        if flags.dtype.kind not in "biuf" or flags.shape not in ((), (n_envs,)) or not np.all(np.isfinite(flags)):
            raise ValueError(
                f"episode_start must be a bool or {n_envs} flag(s) (one per observation), got {episode_start!r}"
            )
        return np.broadcast_to(flags.astype(bool), (n_envs,)).tolist()

    def _fresh_copy(self) -> ReferenceController:
        twin = copy.deepcopy(self, {id(self._copies): []})  # the copy has no copies of its own
        twin.reset_state()
        return twin

    def _output(self, action: np.ndarray) -> np.ndarray:
        out = self._clip(action)
        for transform in self.action_transforms:
            out = transform(out)
        return np.asarray(out, dtype=np.float32)

    def _clip(self, action: np.ndarray) -> np.ndarray:
        return np.clip(action, self.action_low, self.action_high)
