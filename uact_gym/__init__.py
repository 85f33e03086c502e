"""uact_gym: underactuated mechanical systems as Gymnasium environments, each with the
published controller that solved it (``uact_gym.baselines.make(env)``).

Importing the package registers every environment id below with Gymnasium.
"""

from gymnasium.envs.registration import WrapperSpec, register, registry

__version__ = "0.1.0"

#: env id -> entry point; every id listed here exists (no placeholders)
ENV_IDS: dict[str, str] = {
    "UAct/Unicycle-v0": "uact_gym.envs.unicycle:UnicycleEnv",
    "UAct/HeavyTop-v0": "uact_gym.envs.heavy_top:HeavyTopEnv",
    "UAct/Diver-v0": "uact_gym.envs.diver:DiverEnv",
    "UAct/DoublePendulum-v0": "uact_gym.envs.double_pendulum:DoublePendulumEnv",
    "UAct/2kPi-v0": "uact_gym.envs.two_k_pi:TwoKPiEnv",
    "UAct/CartPendulumSync-v0": "uact_gym.envs.cart_pendulum_sync:CartPendulumSyncEnv",
    "UAct/SphericalPendulum-v0": "uact_gym.envs.spherical_pendulum:SphericalPendulumEnv",
}

#: env id -> registered ``max_episode_steps``: its default ``episode_time / control_period``
#: (the env's own default truncation step; ``uact_gym.envs.limits`` keeps the two one limit)
MAX_EPISODE_STEPS: dict[str, int] = {
    "UAct/Unicycle-v0": 1000,
    "UAct/HeavyTop-v0": 1000,
    "UAct/Diver-v0": 150,
    "UAct/DoublePendulum-v0": 500,
    "UAct/2kPi-v0": 1000,
    "UAct/CartPendulumSync-v0": 2000,
    "UAct/SphericalPendulum-v0": 2000,
}

_EPISODE_LIMIT = WrapperSpec(name="EpisodeLimit", entry_point="uact_gym.envs.limits:EpisodeLimit", kwargs={})

for _env_id, _entry_point in ENV_IDS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, disable_env_checker=False,
                 max_episode_steps=MAX_EPISODE_STEPS[_env_id], additional_wrappers=(_EPISODE_LIMIT,))
