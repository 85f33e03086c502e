"""uact_gym: underactuated mechanical systems as Gymnasium environments, each with the
published controller that solved it (``uact_gym.baselines.make(env)``).

Importing the package registers every env id of the system table
(:data:`uact_gym.systems.SYSTEMS`) with Gymnasium.
"""

from gymnasium.envs.registration import WrapperSpec, register, registry

from uact_gym.systems import SYSTEMS

__version__ = "0.1.0"

#: each system's first id (``-v0``) -> entry point (a view of the system table)
ENV_IDS: dict[str, str] = {s.env_id: s.env for s in SYSTEMS}

#: env id -> registered ``max_episode_steps``: its default ``episode_time / control_period``
#: (the env's own default truncation step; ``uact_gym.envs.limits`` keeps the two one limit)
MAX_EPISODE_STEPS: dict[str, int] = {s.env_id: s.max_episode_steps for s in SYSTEMS}

_EPISODE_LIMIT = WrapperSpec(name="EpisodeLimit", entry_point="uact_gym.envs.limits:EpisodeLimit", kwargs={})

#: every registered id, all versions (``ENV_IDS`` holds each system's first, ``-v0``) -> entry point
ALL_ENV_IDS: dict[str, str] = {env_id: s.env for s in SYSTEMS for env_id, _, _ in s.registered()}
#: the newest version of each system (what the README and the leaderboard use)
LATEST_ENV_IDS: tuple[str, ...] = tuple(s.latest_id for s in SYSTEMS)

for _system in SYSTEMS:
    for _env_id, _kwargs, _steps in _system.registered():
        if _env_id not in registry:
            register(id=_env_id, entry_point=_system.env, kwargs=_kwargs, disable_env_checker=False,
                     max_episode_steps=_steps, additional_wrappers=(_EPISODE_LIMIT,))
