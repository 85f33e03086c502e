"""Loading any Stable-Baselines3 (or sb3-contrib) model file as a policy for a uact_gym env.

SB3 does not record the algorithm in its zip. It does record the policy class (its
``__module__``, and the class itself pickled) and the algorithm's attributes in the zip's
``data`` JSON, which tell the continuous-action algorithms apart: :func:`algo_from_zip`
reads those first (for a custom policy class, the modules of its base classes) and, for a
file they do not settle, tries each known algorithm's ``load`` in turn. :func:`load_sb3` loads with the right class, checks the spaces against
the env and, for an agent trained behind ``RescaleAction(-1, 1)``, returns a
:class:`RescaledAgent` that acts in the env's physical units.
"""

from __future__ import annotations

import importlib
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

#: continuous-action algorithms this module can load: name -> package that defines it
ALGORITHMS: dict[str, str] = {
    "PPO": "stable_baselines3", "A2C": "stable_baselines3", "SAC": "stable_baselines3",
    "TD3": "stable_baselines3", "DDPG": "stable_baselines3",
    "TQC": "sb3_contrib", "CrossQ": "sb3_contrib", "TRPO": "sb3_contrib", "ARS": "sb3_contrib",
    "RecurrentPPO": "sb3_contrib",
}

#: the ``__module__`` of a saved ``policy_class`` that names one algorithm on its own
_ALGO_OF_POLICY_MODULE = {
    "stable_baselines3.sac.policies": "SAC",
    "sb3_contrib.tqc.policies": "TQC",
    "sb3_contrib.crossq.policies": "CrossQ",
    "sb3_contrib.ars.policies": "ARS",
    "sb3_contrib.common.recurrent.policies": "RecurrentPPO",
}


class PolicyLoadError(ValueError):
    """A policy could not be loaded or does not fit the env (message says why)."""


def algorithm_class(name: str) -> type:
    """The SB3/sb3-contrib class called ``name`` (case-insensitive: ``"ppo"``, ``"CrossQ"``)."""
    canonical = {a.lower(): a for a in ALGORITHMS}.get(str(name).lower())
    if canonical is None:
        raise PolicyLoadError(f"unknown algorithm {name!r}; use one of {', '.join(ALGORITHMS)}")
    package = ALGORITHMS[canonical]
    try:
        return getattr(importlib.import_module(package), canonical)
    except ImportError:
        extra = "sb3-contrib" if package == "sb3_contrib" else "stable-baselines3 (pip install 'uact_gym[train]')"
        raise PolicyLoadError(f"{canonical} needs {extra}, which is not installed") from None


def read_data(path: str | Path) -> dict[str, Any]:
    """The raw JSON of an SB3 zip's ``data`` member (nothing deserialized)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return json.loads(archive.read("data"))
    except (OSError, zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise PolicyLoadError(f"{path} is not a Stable-Baselines3 model file ({error})") from None


def _algo_of_policy_module(module: str, data: dict[str, Any]) -> str | None:
    if module in _ALGO_OF_POLICY_MODULE:
        return _ALGO_OF_POLICY_MODULE[module]
    if module == "stable_baselines3.td3.policies":  # DDPG is TD3 with one update delay and no target noise
        return "DDPG" if data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0.0 else "TD3"
    if module == "stable_baselines3.common.policies":  # ActorCriticPolicy: PPO, A2C or TRPO
        if "cg_max_steps" in data:
            return "TRPO"
        if "clip_range" in data and "n_epochs" in data:
            return "PPO"
        if "n_steps" in data and "batch_size" not in data:
            return "A2C"
    return None


def _algo_from_data(data: dict[str, Any]) -> str | None:
    """The algorithm told by the saved policy class's module, or by the modules of its base
    classes (a custom policy subclassing SB3's), with the algorithm's saved attributes."""
    policy_class = data.get("policy_class")
    if not isinstance(policy_class, dict):
        return None
    algo = _algo_of_policy_module(policy_class.get("__module__", ""), data)
    if algo is not None:
        return algo
    try:
        from stable_baselines3.common.save_util import json_to_data

        cls = json_to_data(json.dumps({"policy_class": policy_class}))["policy_class"]
        bases = cls.__mro__ if isinstance(cls, type) else ()
    except Exception:  # noqa: BLE001 - an unimportable custom class: nothing to learn here
        return None
    return next((a for base in bases if (a := _algo_of_policy_module(base.__module__, data))), None)


def algo_from_zip(path: str | Path) -> str:
    """The algorithm that saved ``path``: read from its data, else the first that loads it."""
    algo = _algo_from_data(read_data(path))
    if algo is not None:
        return algo
    for name in ALGORITHMS:
        try:
            algorithm_class(name).load(path, device="cpu")
        except Exception:  # noqa: BLE001 - a wrong class fails in many ways
            continue
        return name
    raise PolicyLoadError(f"cannot tell the algorithm of {path}; pass it explicitly (one of {', '.join(ALGORITHMS)})")


def recorded_spaces(path: str | Path) -> tuple[Any, Any]:
    """(observation space, action space) recorded in an SB3 zip."""
    from stable_baselines3.common.save_util import json_to_data

    data = read_data(path)
    try:
        spaces = json_to_data(json.dumps({k: data[k] for k in ("observation_space", "action_space")}))
    except KeyError as error:
        raise PolicyLoadError(f"{path} records no {error.args[0]}") from None
    return spaces["observation_space"], spaces["action_space"]


def load_sb3(path: str | Path, env: Any, algo: str | None = None) -> Any:
    """Load the model in ``path`` as a policy for ``env`` (SB3's ``predict`` signature).

    The model's spaces must have the env's shapes; observation bounds may differ (the
    model is loaded with the env's observation space, so ``model.set_env(env)`` works).
    Returns the model itself when it acts in the env's action bounds, a
    :class:`RescaledAgent` when it acts in [-1, 1] (trained behind ``RescaleAction``).
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyLoadError(f"no agent file at {path}")
    cls = algorithm_class(algo or algo_from_zip(path))
    observation_space, action_space = recorded_spaces(path)
    if observation_space.shape != env.observation_space.shape:
        raise PolicyLoadError(
            f"agent {path} expects observations of shape {observation_space.shape}, "
            f"the env gives {env.observation_space.shape}"
        )
    if action_space.shape != env.action_space.shape:
        raise PolicyLoadError(
            f"agent {path} produces actions of shape {action_space.shape}, the env takes {env.action_space.shape}"
        )
    try:
        model = cls.load(path, device="cpu", custom_objects={"observation_space": env.observation_space})
    except Exception as error:  # noqa: BLE001 - SB3 raises many types for a corrupt file
        raise PolicyLoadError(f"could not load {path} as {cls.__name__}: {error}") from None
    low, high = model.action_space.low, model.action_space.high
    if np.allclose(low, env.action_space.low) and np.allclose(high, env.action_space.high):
        return model
    if np.allclose(low, -1.0) and np.allclose(high, 1.0):
        return RescaledAgent(model, env.action_space)
    raise PolicyLoadError(f"agent {path} acts in [{low}, {high}], which is neither the env's bounds nor [-1, 1]")


class RescaledAgent:
    """An agent trained behind ``RescaleAction(-1, 1)``, acting in the env's physical units.

    ``predict`` has SB3's signature; the action the model gives in [-1, 1] is mapped
    affinely onto [``action_space.low``, ``action_space.high``] (float32, shape of the
    env's action). ``model`` is the SB3 model itself.
    """

    def __init__(self, model: Any, action_space: Any):
        self.model = model
        self.low = action_space.low.astype(np.float64)
        self.high = action_space.high.astype(np.float64)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, state = self.model.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)
        unit = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return (self.low + 0.5 * (unit + 1.0) * (self.high - self.low)).astype(np.float32), state


def rewrite_recorded_spaces(path: str | Path, observation_space: Any, action_space: Any) -> bool:
    """Record new spaces in an SB3 zip, every other member byte for byte as it was.

    For a shipped agent whose env changed only in its spaces' bounds; the shapes must stay
    the same. Returns whether the file changed.
    """
    from stable_baselines3.common.save_util import data_to_json

    from uact_gym.agents.files import write_atomically

    old_obs, old_act = recorded_spaces(path)
    if old_obs.shape != observation_space.shape or old_act.shape != action_space.shape:
        raise PolicyLoadError(f"{path}: new spaces must keep the shapes {old_obs.shape}, {old_act.shape}")
    if old_obs == observation_space and old_act == action_space:
        return False
    data = read_data(path)
    data.update(json.loads(data_to_json({"observation_space": observation_space, "action_space": action_space})))
    with zipfile.ZipFile(path) as archive:
        members = [(info, archive.read(info)) for info in archive.infolist()]

    def write(f):
        with zipfile.ZipFile(f, "w") as out:
            for info, payload in members:
                out.writestr(info, json.dumps(data, indent=4) if info.filename == "data" else payload)

    write_atomically(path, write)
    return True
