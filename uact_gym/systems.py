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
``benchmark``          the system's benchmark spec, ``"module:NAME"`` (a
                       ``uact_gym.benchmark.specs.BenchmarkSpec``: task error,
                       normalizers, push range, encoder blocks)
``description``        one line
=====================  ==================================================================

Shipped agents are package data found by env id (:meth:`System.shipped_agents`, the
layout of :mod:`uact_gym.agents.zoo`). Adding a system: ``docs/adding_a_system.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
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
class Version:
    """A later version of a system's id (Gymnasium's rule: what changes the meaning of
    observations, rewards, success or episode end is a new id; the earlier ones stay).

    Attributes:
        number: the ``-vN`` suffix.
        kwargs: the keyword arguments the id registers (task settings), as pairs.
        note: the Version History line.
        max_episode_steps: the registered ``TimeLimit`` (``None``: the row's).
    """

    number: int
    kwargs: tuple[tuple[str, Any], ...]
    note: str
    max_episode_steps: int | None = None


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
    benchmark: str | None = None
    #: the later versions of ``env_id`` (the row's id is its first version, ``-v0``)
    versions: tuple[Version, ...] = ()

    def version_id(self, number: int) -> str:
        """The id of version ``number`` (``"UAct/HeavyTop-v1"``); ``ValueError`` if the
        system has none of that number."""
        if number != 0 and number not in {v.number for v in self.versions}:
            raise ValueError(f"{self.env_id} has no version {number}; versions: {[0] + [v.number for v in self.versions]}")
        return f"{self.env_id.rsplit('-v', 1)[0]}-v{number}"

    def registered(self) -> list[tuple[str, dict[str, Any], int]]:
        """``(id, kwargs, max_episode_steps)`` of every version, oldest first."""
        rows = [(self.env_id, {}, self.max_episode_steps)]
        for version in self.versions:
            rows.append((self.version_id(version.number), dict(version.kwargs),
                         version.max_episode_steps or self.max_episode_steps))
        return rows

    @property
    def latest_id(self) -> str:
        """The newest version's id (the one the README and the leaderboard use)."""
        return self.version_id(max([0] + [v.number for v in self.versions]))

    @property
    def hyperparams_key(self) -> str:
        """The key of this system's entries in ``train/hyperparams/<algo>.yml`` (rl-zoo3
        looks its hyperparameters up by env id)."""
        return self.env_id

    def env_class(self) -> type:
        return resolve(self.env)

    def controller_factory(self) -> Any:
        return resolve(self.controller)

    def shipped_agents(self, env_id: str | None = None) -> list[str]:
        """Algorithms (lower case) with a shipped agent trained on ``env_id`` (one of this
        row's versions; default the row's id), in ``uact_gym/agents/zoo/``. An agent an
        earlier version lends a later one (``zoo.trained_on``) counts for the earlier only."""
        from uact_gym.agents.zoo import available

        env_id = self.env_id if env_id is None else env_id
        versions = [version_id for version_id, _, _ in self.registered()]
        if env_id not in versions:
            raise ValueError(f"{env_id!r} is not a version of {self.env_id}; its versions: {', '.join(versions)}")
        return available().get(env_id, [])


_FIGURES = "uact_gym.evaluation.figures"
_SPECS = "uact_gym.benchmark.specs"

#: 2kPi-v1's task settings; v2 is v1 with the Cardan range added
_TWO_K_PI_V1 = (("success", "held"), ("success_tilt", 0.05), ("success_distance", 0.05), ("reward", "upright_gated"))

#: every system, in the order the README lists them
SYSTEMS: tuple[System, ...] = (
    System(
        "UAct/Unicycle-v0", "uact_gym.envs.unicycle:UnicycleEnv",
        "uact_gym.baselines.sliding_mode:make_unicycle_controller", 1000,
        "electric unicycle (Kuo), sliding-mode control, pymunk",
        benchmark=f"{_SPECS}:UNICYCLE",
        versions=(Version(1, (("success", "held"), ("success_lean", 0.1), ("success_speed", 0.75),
                              ("success_speed_fraction", 0.1)),
                          "success: |lean| below 0.1 rad and |wheel speed - command| below "
                          "0.75 rad/s + 10 % of |command|, held for the last 1 s"),),
    ),
    System(
        "UAct/HeavyTop-v0", "uact_gym.envs.heavy_top:HeavyTopEnv",
        "uact_gym.baselines.controlled_lagrangian:make_heavy_top_controller", 1000,
        "heavy top with two internal rotors (Chang & Marsden 2000), controlled Lagrangian, MuJoCo",
        benchmark=f"{_SPECS}:HEAVY_TOP",
        figures=(Figure("tilt_and_gamma", f"{_FIGURES}.heavy_top:tilt_and_gamma"),
                 Figure("tilt_many", f"{_FIGURES}.heavy_top:tilt_many", many=True)),
        versions=(Version(1, (("success", "held"), ("success_tilt", 0.1)),
                          "success: tilt below 0.1 rad held for the last 1 s"),),
    ),
    System(
        "UAct/Diver-v0", "uact_gym.envs.diver:DiverEnv",
        "uact_gym.baselines.computed_torque:make_diver_controller", 150,
        "three-link diver in free flight (Gans), computed-torque shape tracking, pymunk",
        benchmark=f"{_SPECS}:DIVER",
        figures=(Figure("joint_angles", f"{_FIGURES}.diver:joint_angles"),
                 Figure("snapshots", f"{_FIGURES}.diver:snapshots")),
        versions=(Version(1, (("success", "held"), ("success_tracking", 0.15), ("success_entry_angle", math.pi / 60),
                              ("success_entry_limbs", 0.15)),
                          "success: profile, |joint angle - profile| below 0.15 rad over the whole flight; "
                          "entry, at t_f the entry angle within 3 degrees and the joints within 0.15 rad of straight"),),
    ),
    System(
        "UAct/DoublePendulum-v0", "uact_gym.envs.double_pendulum:DoublePendulumEnv",
        "uact_gym.baselines.computed_torque:make_double_pendulum_controller", 500,
        "planar inverted double pendulum (Gans), computed torque, pymunk",
        benchmark=f"{_SPECS}:DOUBLE_PENDULUM",
        versions=(Version(1, (("success", "held"), ("success_error", 0.25)),
                          "success: both angle errors below 0.25 rad held for the last 1 s"),),
    ),
    System(
        "UAct/2kPi-v0", "uact_gym.envs.two_k_pi:TwoKPiEnv",
        "uact_gym.baselines.flatness_tracking:make_two_k_pi_controller", 1000,
        "2kπ robot swinging up a Cardan pendulum (Lenoir, Martin, Rouchon 1998), flatness tracking, MuJoCo",
        benchmark=f"{_SPECS}:TWO_K_PI",
        figures=(Figure("paths", f"{_FIGURES}.two_k_pi:paths"),
                 Figure("tilt_and_distance", f"{_FIGURES}.two_k_pi:tilt_and_distance")),
        versions=(Version(1, _TWO_K_PI_V1,
                          "success: the pendulum within 0.05 rad of its target and |S - O| below 0.05 m, held "
                          "for the last 1 s (cycle: the upright hold's last 1 s, then the last 0.5 s hanging); "
                          "reward: the position and effort terms multiplied by the uprightness factor "
                          "(hanging earns 0)"),
                  Version(2, _TWO_K_PI_V1 + (("cardan_range", math.radians(80.0)),),
                          "episode end: also when the Cardan angle |beta| reaches 80 deg (1.396 rad; failure "
                          "'pendulum joint at its range'), short of the joint's gimbal lock at 90 deg, where "
                          "the simulation could blow up within a control period; otherwise v1")),
    ),
    System(
        "UAct/CartPendulumSync-v0", "uact_gym.envs.cart_pendulum_sync:CartPendulumSyncEnv",
        "uact_gym.baselines.orbital_stabilization:make_cart_pendulum_sync_controller", 2000,
        "N cart-pendulums oscillating in synchrony (Shiriaev et al. 2009), transverse linearization, pymunk",
        benchmark=f"{_SPECS}:CART_PENDULUM_SYNC",
        figures=(Figure("angles_and_orbit_distance", f"{_FIGURES}.orbital:cart_angles"),),
        versions=(Version(1, (("success", "held"), ("success_amplitude", 0.2), ("success_period", 0.15), ("success_sync", 0.04)),
                          "success: every pendulum's amplitude within 20 % and period within 15 % of the task's, "
                          "synchronized to 0.04 rad, held for the last period (measured from the swing, not the orbit)"),),
    ),
    System(
        "UAct/SphericalPendulum-v0", "uact_gym.envs.spherical_pendulum:SphericalPendulumEnv",
        "uact_gym.baselines.orbital_stabilization:make_spherical_pendulum_controller", 2000,
        "spherical pendulum on a puck brought to planar oscillations (Shiriaev et al. 2009), MuJoCo",
        benchmark=f"{_SPECS}:SPHERICAL_PENDULUM",
        figures=(Figure("angles_and_orbit_distance", f"{_FIGURES}.orbital:spherical_angles"),),
        versions=(Version(1, (("success", "held"), ("success_amplitude", 0.2), ("success_period", 0.15),
                              ("success_out_of_plane", 0.04)),
                          "success: the swing's amplitude within 20 % and period within 15 % of the task's, "
                          "out of plane below 0.04 rad, held for the last period (measured from the swing, not the orbit)"),),
    ),
)

_BY_ID: dict[str, System] = {s.env_id: s for s in SYSTEMS}
#: every registered id (all versions) -> its row
_BY_ANY_ID: dict[str, System] = {env_id: s for s in SYSTEMS for env_id, _, _ in s.registered()}
_BY_ENV: dict[str, System] = {s.env: s for s in SYSTEMS}


def ids() -> list[str]:
    """Every registered env id, in table order."""
    return list(_BY_ID)


def all_ids() -> list[str]:
    """Every registered id, every version, in table order."""
    return list(_BY_ANY_ID)


def latest_ids() -> list[str]:
    """The newest version of each system, in table order."""
    return [s.latest_id for s in SYSTEMS]


def get(env_id: str) -> System:
    """The row of ``env_id`` (any of its versions); ``ValueError`` listing the known ids if
    there is none."""
    try:
        return _BY_ANY_ID[env_id]
    except KeyError:
        raise ValueError(f"unknown uact_gym env id {env_id!r}; known: {sorted(_BY_ANY_ID)}") from None


def for_env_class(cls: type) -> System | None:
    """The row whose env class is ``cls`` or its nearest base class in the table (``None``
    if neither is), so a subclass of a system's env finds that system's row."""
    for klass in cls.__mro__:
        row = _BY_ENV.get(f"{klass.__module__}:{klass.__qualname__}")
        if row is not None:
            return row
    return None


__all__ = ["Figure", "SYSTEMS", "System", "Version", "all_ids", "for_env_class", "get", "ids", "latest_ids", "resolve"]
