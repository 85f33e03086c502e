"""uact_gym: underactuated mechanical systems as Gymnasium environments, each with the
published controller that solved it (``uact_gym.baselines.make(env)``).

Importing the package registers every environment id below with Gymnasium.
"""

from gymnasium.envs.registration import register, registry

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

for _env_id, _entry_point in ENV_IDS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, disable_env_checker=False)
