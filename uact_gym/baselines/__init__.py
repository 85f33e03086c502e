"""The papers' controllers as reference policies.

``make(env)`` returns the published controller of ``env``, configured from the env's
``Params`` (or from an explicit ``params``, to study model mismatch)::

    env = gymnasium.make("UAct/Unicycle-v0")
    controller = uact_gym.baselines.make(env)
    obs, info = env.reset(seed=0)
    action, _ = controller.predict(obs, episode_start=True)

The controller acts in the action space of the env it is given: through
``gymnasium.wrappers.RescaleAction`` and ``ClipAction`` (which it inverts), through the
perturbation wrappers of :mod:`uact_gym.wrappers` and through wrappers that change neither
space. Wrappers it cannot see through (another action or observation transform, a changed
space) raise ``ValueError``: make the controller on the env inside them.

Each env names its controller in its ``reference_controller`` class attribute; the
factories below are imported lazily, so ``envs`` and ``baselines`` never import each other.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

import gymnasium as gym
from gymnasium.wrappers import ClipAction, FlattenObservation, RescaleAction
from gymnasium.wrappers.utils import rescale_box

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
    transforms = _action_transforms(env)
    name = getattr(base, "reference_controller", None)
    if name is None:
        raise ValueError(f"{type(base).__name__} declares no reference controller")
    if name not in _FACTORIES:
        raise ValueError(f"no reference controller registered under {name!r}; available: {available()}")
    module_name, factory_name = _FACTORIES[name].split(":")
    factory = getattr(importlib.import_module(module_name), factory_name)
    controller = factory(base, base.params if params is None else params, **overrides)
    controller.action_transforms = transforms
    return controller


def _action_transforms(env: Any) -> tuple[Callable[[Any], Any], ...]:
    """Maps from the unwrapped env's action to ``env``'s, innermost first.

    Walks the wrapper chain from ``env`` to ``env.unwrapped``; raises ``ValueError`` at the
    first wrapper whose action or observation transform the controller cannot account for.
    """
    transforms: list[Callable[[Any], Any]] = []
    layer = env
    while isinstance(layer, gym.Wrapper):
        inner = layer.env
        kind = type(layer).__name__
        if isinstance(layer, RescaleAction):
            # RescaleAction applies rescale_box's backward map; its forward map inverts it
            _, forward, _ = rescale_box(inner.action_space, layer.action_space.low, layer.action_space.high)
            transforms.append(forward)
        elif isinstance(layer, ClipAction):
            pass  # the controller's actions already lie within the bounds it clips to
        elif isinstance(layer, gym.ActionWrapper):
            raise ValueError(
                f"baselines.make cannot invert the action wrapper {kind} (only RescaleAction and ClipAction): "
                f"make the controller on the env inside it"
            )
        elif isinstance(layer, gym.ObservationWrapper) and not (
            isinstance(layer, FlattenObservation) and layer.observation_space == inner.observation_space
        ):
            raise ValueError(
                f"the reference controller reads the env's own observations, which the observation wrapper "
                f"{kind} changes: make the controller on the env inside it"
            )
        elif layer.action_space != inner.action_space or layer.observation_space != inner.observation_space:
            raise ValueError(
                f"{kind} changes the env's action or observation space in a way the reference controller "
                f"cannot account for: make the controller on the env inside it"
            )
        layer = inner
    return tuple(reversed(transforms))


__all__ = ["make", "available", "ReferenceController"]
