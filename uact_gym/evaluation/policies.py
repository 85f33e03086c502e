"""Turning a policy name on the command line into something with ``predict``.

* ``analytic`` — the env's published controller (``uact_gym.baselines.make``);
* ``ppo``, ``sac``, ``td3``, ... — the agent shipped for the env (``uact_gym.agents``);
* a path to an SB3 or sb3-contrib ``.zip`` — loaded with the algorithm named by ``algo``
  or, when that is not given, the one read from the file (``uact_gym.agents.algo_from_zip``).
  A residual agent (a ``train.py --guide residual`` run: its folder's ``meta.json`` says
  ``"guide": "residual"``) is loaded with its reference controller as one
  :class:`~uact_gym.wrappers.ResidualPolicy`, at the run's residual ``scale``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from uact_gym import baselines
from uact_gym.agents import zoo
from uact_gym.agents.sb3 import ALGORITHMS, PolicyLoadError, RescaledAgent, algo_from_zip, load_sb3

__all__ = ["PolicyLoadError", "RescaledAgent", "algo_from_zip", "load_agent", "load_policy", "load_sb3", "shipped_agent_path"]


def shipped_agent_path(env_id: str, algo: str) -> Path:
    """Where the shipped ``algo`` agent for ``env_id`` lives (it may not exist)."""
    return zoo.model_path(env_id, algo)


def load_policy(name: str, env: Any, algo: str | None = None, **controller_overrides: Any) -> Any:
    """The policy called ``name`` for ``env`` (see the module docstring)."""
    if name == "analytic":
        return baselines.make(env, **controller_overrides)
    if name.lower() in (a.lower() for a in ALGORITHMS):
        env_id = env.spec.id if env.spec is not None else ""
        path = zoo.find(env_id, name)
        zoo.check_layout(zoo.meta(env_id, name), env)  # a changed layout: refused, naming the change
        return load_sb3(path, env, name)
    if name.endswith(".zip") or Path(name).exists():
        return load_agent(name, env, algo, residual=residual_run_kwargs(Path(name)))
    raise PolicyLoadError(
        f"unknown policy {name!r}: use 'analytic', a shipped agent's algorithm ({', '.join(a.lower() for a in ALGORITHMS)}) "
        "or a path to an SB3 .zip file"
    )


def load_agent(path: str | Path, env: Any, algo: str | None = None, residual: dict[str, Any] | None = None) -> Any:
    """The SB3 agent saved at ``path`` acting on ``env``; with ``residual`` (``ResidualControl``'s
    arguments, e.g. :func:`residual_control_kwargs` of its run's guide settings) the agent is
    a residual and acts on top of the env's reference controller (``ResidualPolicy``)."""
    if residual is None:
        return load_sb3(path, env, algo)
    from uact_gym.wrappers.analytic import ResidualPolicy

    return ResidualPolicy.for_env(lambda residual_env: load_sb3(path, residual_env, algo), env, **residual)


def training_record(path: Path) -> dict[str, Any] | None:
    """The training run's record (``meta.json``) beside an agent file, or ``None`` when the
    file is not in a ``train.py`` run folder."""
    meta_path = Path(path).parent / "meta.json"
    if not meta_path.is_file():
        return None
    try:
        return json.loads(meta_path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise PolicyLoadError(f"{meta_path}: unreadable run record beside the agent: {error}") from None


def run_method(path: Path) -> str | None:
    """``<algo>`` or ``<algo>+<guide>`` of the run an agent file comes from, else ``None``."""
    meta = training_record(path)
    return None if meta is None or "algo" not in meta else zoo.method_name(meta)


def residual_run_kwargs(path: Path) -> dict[str, Any] | None:
    """``ResidualControl``'s settings (``scale``) if ``path`` is the agent of a residual
    training run (``meta.json`` beside it with ``"guide": "residual"``), else ``None``; the
    run's other guide settings (``start_at_zero``) concern its training only."""
    return residual_record_kwargs(training_record(path))


def residual_record_kwargs(meta: dict[str, Any] | None) -> dict[str, Any] | None:
    """:func:`residual_run_kwargs` from a run's record (``meta.json``'s contents; ``None``:
    none): ``ResidualControl``'s settings if the run is residual, else ``None``."""
    if meta is None or meta.get("guide") != "residual":
        return None
    return residual_control_kwargs(meta.get("guide_kwargs"))


def residual_control_kwargs(guide_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """``ResidualControl``'s arguments among a residual run's guide settings: its ``scale``
    (``{}`` where none was recorded: the wrapper's default)."""
    guide_kwargs = guide_kwargs or {}
    return {"scale": guide_kwargs["scale"]} if "scale" in guide_kwargs else {}
