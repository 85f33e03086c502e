"""The one table of uact_gym's systems: every registry of the package derives from it.

A row names, as ``"module:attribute"`` strings resolved only when used (importing this
module imports nothing but the standard library), everything that connects a system's
pieces:

=====================  ==================================================================
``env_id``             the Gymnasium id (``uact_gym/__init__.py`` registers every row)
``env``                the env class, ``"module:Class"`` (the registered entry point)
``controller``         the published controller's factory ``(env, params, **overrides)``
                       (``uact_gym.baselines.make`` finds it here, by the env's class)
``max_episode_steps``  the registered ``TimeLimit``: the env's default
                       ``episode_time / control_period``
``figures``            the env's figures for ``uact-eval`` (:class:`Figure`)
``no_hyperparams``     ``(algorithm, why)`` for an algorithm of ``train/hyperparams/`` with
                       no entry for this id (rl-zoo3 keys the entries by env id)
``description``        one line
=====================  ==================================================================

Shipped agents are package data found by env id (:meth:`System.shipped_agents`, the
layout of :mod:`uact_gym.agents.zoo`). Adding a system: ``docs/adding_a_system.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any


def resolve(reference: str) -> Any:
    """The object named by ``"package.module:attribute"`` (the module imported on demand)."""
    module, sep, attribute = reference.partition(":")
    if not sep or not module or not attribute:
        raise ValueError(f"a reference must read 'module:attribute', got {reference!r}")
    target: Any = importlib.import_module(module)
    for part in attribute.split("."):
        target = getattr(target, part)
    return target


@dataclasses.dataclass(frozen=True)
class Figure:
    """One figure of a system: ``function(episode) -> matplotlib Figure`` (or
    ``function(episodes)`` with ``many=True``), saved by ``uact-eval`` as ``<name>.png``."""

    name: str
    function: str
    many: bool = False


@dataclasses.dataclass(frozen=True)
class System:
    """One row of :data:`SYSTEMS` (see the module docstring)."""

    env_id: str
    env: str
    controller: str
    max_episode_steps: int
    description: str
    figures: tuple[Figure, ...] = ()
    no_hyperparams: tuple[tuple[str, str], ...] = ()

    @property
    def hyperparams_key(self) -> str:
        """The key of this system's entries in ``train/hyperparams/<algo>.yml`` (rl-zoo3
        looks its hyperparameters up by env id)."""
        return self.env_id

    def env_class(self) -> type:
        return resolve(self.env)

    def controller_factory(self) -> Any:
        return resolve(self.controller)

    def shipped_agents(self) -> list[str]:
        """Algorithms (lower case) with a shipped agent for this id, in ``uact_gym/agents/zoo/``."""
        from uact_gym.agents.zoo import available

        return available().get(self.env_id, [])


_FIGURES = "uact_gym.evaluation.figures"

#: every system, in the order the README lists them
SYSTEMS: tuple[System, ...] = (
    System(
        "UAct/Unicycle-v0", "uact_gym.envs.unicycle:UnicycleEnv",
        "uact_gym.baselines.sliding_mode:make_unicycle_controller", 1000,
        "electric unicycle (Kuo), sliding-mode control, pymunk",
    ),
    System(
        "UAct/HeavyTop-v0", "uact_gym.envs.heavy_top:HeavyTopEnv",
        "uact_gym.baselines.controlled_lagrangian:make_heavy_top_controller", 1000,
        "heavy top with two internal rotors (Chang & Marsden 2000), controlled Lagrangian, MuJoCo",
        figures=(Figure("tilt_and_gamma", f"{_FIGURES}.heavy_top:tilt_and_gamma"),
                 Figure("tilt_many", f"{_FIGURES}.heavy_top:tilt_many", many=True)),
    ),
    System(
        "UAct/Diver-v0", "uact_gym.envs.diver:DiverEnv",
        "uact_gym.baselines.computed_torque:make_diver_controller", 150,
        "three-link diver in free flight (Gans), computed-torque shape tracking, pymunk",
        figures=(Figure("joint_angles", f"{_FIGURES}.diver:joint_angles"),
                 Figure("snapshots", f"{_FIGURES}.diver:snapshots")),
    ),
    System(
        "UAct/DoublePendulum-v0", "uact_gym.envs.double_pendulum:DoublePendulumEnv",
        "uact_gym.baselines.computed_torque:make_double_pendulum_controller", 500,
        "planar inverted double pendulum (Gans), computed torque, pymunk",
    ),
    System(
        "UAct/2kPi-v0", "uact_gym.envs.two_k_pi:TwoKPiEnv",
        "uact_gym.baselines.flatness_tracking:make_two_k_pi_controller", 1000,
        "2kπ robot swinging up a Cardan pendulum (Lenoir, Martin, Rouchon 1998), flatness tracking, MuJoCo",
        figures=(Figure("paths", f"{_FIGURES}.two_k_pi:paths"),
                 Figure("tilt_and_distance", f"{_FIGURES}.two_k_pi:tilt_and_distance")),
    ),
    System(
        "UAct/CartPendulumSync-v0", "uact_gym.envs.cart_pendulum_sync:CartPendulumSyncEnv",
        "uact_gym.baselines.orbital_stabilization:make_cart_pendulum_sync_controller", 2000,
        "N cart-pendulums oscillating in synchrony (Shiriaev et al. 2009), transverse linearization, pymunk",
        figures=(Figure("angles_and_orbit_distance", f"{_FIGURES}.orbital:cart_angles"),),
    ),
    System(
        "UAct/SphericalPendulum-v0", "uact_gym.envs.spherical_pendulum:SphericalPendulumEnv",
        "uact_gym.baselines.orbital_stabilization:make_spherical_pendulum_controller", 2000,
        "spherical pendulum on a puck brought to planar oscillations (Shiriaev et al. 2009), MuJoCo",
        figures=(Figure("angles_and_orbit_distance", f"{_FIGURES}.orbital:spherical_angles"),),
    ),
)

_BY_ID: dict[str, System] = {s.env_id: s for s in SYSTEMS}
_BY_ENV: dict[str, System] = {s.env: s for s in SYSTEMS}


def ids() -> list[str]:
    """Every registered env id, in table order."""
    return list(_BY_ID)


def get(env_id: str) -> System:
    """The row of ``env_id``; ``ValueError`` listing the known ids if there is none."""
    try:
        return _BY_ID[env_id]
    except KeyError:
        raise ValueError(f"unknown uact_gym env id {env_id!r}; known: {sorted(_BY_ID)}") from None


def for_env_class(cls: type) -> System | None:
    """The row whose env class is ``cls`` or its nearest base class in the table (``None``
    if neither is), so a subclass of a system's env finds that system's row."""
    for klass in cls.__mro__:
        row = _BY_ENV.get(f"{klass.__module__}:{klass.__qualname__}")
        if row is not None:
            return row
    return None


__all__ = ["Figure", "SYSTEMS", "System", "for_env_class", "get", "ids", "resolve"]
