algo: ppo
env: UAct/2kPi-v0
env_kwargs: {}
n_timesteps: 1001472
seed: 0
