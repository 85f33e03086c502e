"""Turning a policy name on the command line into something with ``predict``.

* ``analytic`` — the env's published controller (``uact_gym.baselines.make``);
* ``ppo``, ``sac``, ``td3``, ... — the agent shipped in ``train/agents/<env>/<algo>.zip``;
* a path to an SB3 ``.zip`` — loaded with the algorithm named by ``algo`` or, when that is
  not given, the one recorded in the zip (SB3 stores the class in its ``data`` file).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from uact_gym import baselines

SB3_ALGOS = ("PPO", "SAC", "TD3", "A2C", "DDPG")


class PolicyLoadError(ValueError):
    """A policy could not be loaded or does not fit the env (message says why)."""


def _algo_from_zip(path: Path) -> str:
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as error:
        raise PolicyLoadError(f"{path} is not a Stable-Baselines3 model file ({error})") from None
    policy_class = data.get("policy_class", {})
    text = json.dumps(policy_class)
    for algo in SB3_ALGOS:
        if f"{algo.lower()}." in text.lower() or f"stable_baselines3.{algo.lower()}" in text.lower():
            return algo
    raise PolicyLoadError(f"cannot tell the algorithm of {path}; pass it explicitly (one of {SB3_ALGOS})")


def load_sb3(path: str | Path, env: Any, algo: str | None = None) -> Any:
    """Load an SB3 model from ``path`` and check its spaces against ``env``."""
    path = Path(path)
    if not path.is_file():
        raise PolicyLoadError(f"no agent file at {path}")
    algo = (algo or _algo_from_zip(path)).upper()
    if algo not in SB3_ALGOS:
        raise PolicyLoadError(f"unknown algorithm {algo!r}; use one of {SB3_ALGOS}")
    import stable_baselines3

    try:
        model = getattr(stable_baselines3, algo).load(path, device="cpu")
    except Exception as error:  # SB3 raises many types for a corrupt file
        raise PolicyLoadError(f"could not load {path} as {algo}: {error}") from None
    if model.observation_space.shape != env.observation_space.shape:
        raise PolicyLoadError(
            f"agent {path} expects observations of shape {model.observation_space.shape}, "
            f"the env gives {env.observation_space.shape}"
        )
    if model.action_space.shape != env.action_space.shape:
        raise PolicyLoadError(
            f"agent {path} produces actions of shape {model.action_space.shape}, the env takes {env.action_space.shape}"
        )
    low, high = model.action_space.low, model.action_space.high
    if np.allclose(low, env.action_space.low) and np.allclose(high, env.action_space.high):
        return model
    if np.allclose(low, -1.0) and np.allclose(high, 1.0):
        return RescaledAgent(model, env.action_space)
    raise PolicyLoadError(f"agent {path} acts in [{low}, {high}], which is neither the env's bounds nor [-1, 1]")


class RescaledAgent:
    """An agent trained behind ``RescaleAction(-1, 1)``, acting in the env's physical units."""

    def __init__(self, model: Any, action_space: Any):
        self.model = model
        self.low = action_space.low.astype(np.float64)
        self.high = action_space.high.astype(np.float64)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, state = self.model.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)
        unit = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return (self.low + 0.5 * (unit + 1.0) * (self.high - self.low)).astype(np.float32), state


#: where ``train/train.py --ship`` puts agents: ``<repo>/train/agents/<env id with _>/<algo>.zip``
AGENTS_DIR = Path(__file__).resolve().parents[2] / "train" / "agents"


def shipped_agent_path(env_id: str, algo: str) -> Path:
    return AGENTS_DIR / env_id.replace("/", "_") / f"{algo.lower()}.zip"


def load_policy(name: str, env: Any, algo: str | None = None, **controller_overrides: Any) -> Any:
    """The policy called ``name`` for ``env`` (see the module docstring)."""
    if name == "analytic":
        return baselines.make(env, **controller_overrides)
    if name.lower() in (a.lower() for a in SB3_ALGOS):
        env_id = env.spec.id if env.spec is not None else None
        path = shipped_agent_path(env_id or "", name)
        if not path.is_file():
            raise PolicyLoadError(f"no shipped {name} agent for {env_id} (looked for {path})")
        return load_sb3(path, env, name)
    if name.endswith(".zip") or Path(name).exists():
        return load_sb3(name, env, algo)
    raise PolicyLoadError(
        f"unknown policy {name!r}: use 'analytic', a shipped agent's algorithm ({', '.join(a.lower() for a in SB3_ALGOS)}) "
        "or a path to an SB3 .zip file"
    )
