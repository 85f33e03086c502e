"""The shipped SB3 agents, usable without this project's scripts.

    >>> import gymnasium as gym
    >>> from uact_gym import agents
    >>> agents.available()                       # {"UAct/Unicycle-v0": ["ppo"], ...}
    >>> policy = agents.load("UAct/Unicycle-v0")  # acts in the env's physical units
    >>> env = gym.make("UAct/Unicycle-v0")
    >>> obs, info = env.reset(seed=0)
    >>> action, _ = policy.predict(obs, deterministic=True)

Each agent was trained behind ``gymnasium.wrappers.RescaleAction(env, -1, 1)``; its model
card (:func:`card`) says how to load it with plain SB3 on the wrapped env, what it was
trained on and what it scores. The files are package data in ``uact_gym/agents/zoo/``,
laid out for ``rl_zoo3.enjoy`` (see :mod:`uact_gym.agents.zoo`). Loading needs
stable-baselines3 (``pip install 'uact_gym[train]'``).
"""

from __future__ import annotations

from typing import Any

from uact_gym.agents.sb3 import ALGORITHMS, PolicyLoadError, RescaledAgent, algo_from_zip, load_sb3
from uact_gym.agents.zoo import ZOO_DIR, available, card, check_layout, find, meta

__all__ = ["ALGORITHMS", "PolicyLoadError", "RescaledAgent", "ZOO_DIR", "algo_from_zip", "available", "card",
           "check_layout", "find", "load", "load_sb3", "meta", "path"]


def path(env_id: str, algo: str = "ppo") -> Any:
    """The shipped agent's SB3 zip (``PolicyLoadError`` if there is none)."""
    return find(env_id, algo)


def load(env_id: str, algo: str = "ppo", env: Any = None) -> Any:
    """The shipped ``algo`` agent for ``env_id``, with SB3's ``predict`` signature.

    Its actions are in the physical units of ``env`` (default: ``gym.make(env_id)`` with
    the kwargs the agent was trained on). Pass an env already wrapped in
    ``RescaleAction(-1, 1)`` to get the bare SB3 model acting in [-1, 1] instead.

    ``PolicyLoadError`` (a ``ValueError``) naming the differences if the agent's record
    says it was trained on another observation layout than ``env``'s (:func:`check_layout`).
    """
    zip_path = find(env_id, algo)
    record = meta(env_id, algo)
    if env is None:
        import gymnasium as gym

        import uact_gym  # noqa: F401  (registers the ids)

        env = gym.make(env_id, **(record.get("env_kwargs") or {}))
    check_layout(record, env)
    return load_sb3(zip_path, env, algo)
