"""The papers' controllers as reference policies.

``make(env)`` returns the published controller of ``env``, configured from the env's
``Params`` (or from an explicit ``params``, to study model mismatch)::

    env = gymnasium.make("UAct/Unicycle-v0")
    controller = uact_gym.baselines.make(env)
    obs, info = env.reset(seed=0)
    action, _ = controller.predict(obs)

Each env names its controller in its ``reference_controller`` class attribute; the
factories below are imported lazily, so ``envs`` and ``baselines`` never import each other.
"""

from __future__ import annotations

import importlib
from typing import Any

from uact_gym.baselines.base import ReferenceController

#: controller name -> "module:factory"; a factory takes (env, params, **overrides)
_FACTORIES: dict[str, str] = {
    "unicycle_sliding_mode": "uact_gym.baselines.sliding_mode:make_unicycle_controller",
    "heavy_top_controlled_lagrangian": "uact_gym.baselines.controlled_lagrangian:make_heavy_top_controller",
    "diver_computed_torque": "uact_gym.baselines.computed_torque:make_diver_controller",
    "double_pendulum_computed_torque": "uact_gym.baselines.computed_torque:make_double_pendulum_controller",
    "two_k_pi_flatness_tracking": "uact_gym.baselines.flatness_tracking:make_two_k_pi_controller",
    "cart_pendulum_sync_transverse": "uact_gym.baselines.orbital_stabilization:make_cart_pendulum_sync_controller",
    "spherical_pendulum_transverse": "uact_gym.baselines.orbital_stabilization:make_spherical_pendulum_controller",
}


def available() -> list[str]:
    """Names of the registered reference controllers."""
    return sorted(_FACTORIES)


def make(env: Any, params: Any = None, **overrides: Any) -> ReferenceController:
    """The published controller for ``env`` (a Gymnasium env, wrapped or not).

    Args:
        env: the environment; its ``unwrapped`` names its controller and carries its
            ``params`` and task configuration.
        params: the controller's model ``Params``; default: the env's current params.
        **overrides: controller gains and options (see each controller's docstring).
    """
    base = getattr(env, "unwrapped", env)
    name = getattr(base, "reference_controller", None)
    if name is None:
        raise ValueError(f"{type(base).__name__} declares no reference controller")
    if name not in _FACTORIES:
        raise ValueError(f"no reference controller registered under {name!r}; available: {available()}")
    module_name, factory_name = _FACTORIES[name].split(":")
    factory = getattr(importlib.import_module(module_name), factory_name)
    return factory(base, base.params if params is None else params, **overrides)


__all__ = ["make", "available", "ReferenceController"]
