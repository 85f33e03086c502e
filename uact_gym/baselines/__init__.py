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

The system table (:data:`uact_gym.systems.SYSTEMS`) names each env class's controller
factory; factories are imported lazily, so ``envs`` and ``baselines`` never import each
other. (An env's ``reference_controller`` attribute is only the controller's name, for
records.)
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium as gym
from gymnasium.wrappers import ClipAction, FlattenObservation, RescaleAction
from gymnasium.wrappers.utils import rescale_box

from uact_gym import systems
from uact_gym.baselines.base import ReferenceController
from uact_gym.models.interface import ControlSpec


def available() -> list[str]:
    """Env ids of the system table that have a reference controller."""
    return sorted(system.env_id for system in systems.SYSTEMS if system.controller)


def make(env: Any, params: Any = None, **overrides: Any) -> ReferenceController:
    """The published controller for ``env`` (a Gymnasium env, wrapped or not).

    Args:
        env: the environment; the class of its ``unwrapped`` (or the nearest base class)
            finds its controller in the system table; it carries its ``params`` and task
            configuration.
        params: the controller's model ``Params``; default: the env's current params.
        **overrides: controller gains and options (see each controller's docstring).
    """
    base = getattr(env, "unwrapped", env)
    transforms = _action_transforms(env)
    system = systems.for_env_class(type(base))
    if system is None:
        raise ValueError(f"{type(base).__name__} is no env of the system table (uact_gym.systems), so it has no "
                         f"reference controller; the table's envs: {sorted(s.env for s in systems.SYSTEMS)}")
    factory = system.controller_factory()
    model_params = base.params if params is None else params
    controller = factory(model_params, base.task, control_spec(base), **overrides)
    controller.action_transforms = transforms
    return controller


def control_spec(env: Any) -> ControlSpec:
    """What a controller is told about ``env`` (unwrapped): its observation layout, action
    bounds (physical units) and control period."""
    base = getattr(env, "unwrapped", env)
    return ControlSpec(base.observation_layout, base.action_space.low, base.action_space.high, base.control_period)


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


__all__ = ["make", "available", "control_spec", "ReferenceController", "ControlSpec"]
