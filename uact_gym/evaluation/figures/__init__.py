"""Per-env figures for ``uact-eval``, beside the generic time-series plot.

An env's figure module registers functions ``fn(episode: Episode) -> matplotlib Figure``
(or ``fn(episodes: list[Episode])`` with ``many=True``) for its env id; the evaluator
saves each as ``<name>.png``. Modules are imported lazily from ``_MODULES``.
"""

from __future__ import annotations

import importlib
from typing import Callable

#: env id -> module that registers that env's figures on import
_MODULES: dict[str, str] = {
    "UAct/Diver-v0": "uact_gym.evaluation.figures.diver",
    "UAct/HeavyTop-v0": "uact_gym.evaluation.figures.heavy_top",
    "UAct/2kPi-v0": "uact_gym.evaluation.figures.two_k_pi",
    "UAct/CartPendulumSync-v0": "uact_gym.evaluation.figures.orbital",
    "UAct/SphericalPendulum-v0": "uact_gym.evaluation.figures.orbital",
}

_REGISTRY: dict[str, list[tuple[str, Callable, bool]]] = {}


def register(env_id: str, name: str, many: bool = False):
    """Decorator: register ``fn`` as figure ``name`` of ``env_id``."""

    def decorator(fn: Callable) -> Callable:
        _REGISTRY.setdefault(env_id, []).append((name, fn, many))
        return fn

    return decorator


def figures_for(env_id: str) -> list[tuple[str, Callable, bool]]:
    """``[(name, fn, many)]`` registered for ``env_id`` (importing its module on first use)."""
    module = _MODULES.get(env_id)
    if module is not None and env_id not in _REGISTRY:
        importlib.import_module(module)
    return list(_REGISTRY.get(env_id, []))
