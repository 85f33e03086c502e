algo: ppo
env: UAct/2kPi-v1
env_kwargs: {}
n_timesteps: 2000000
seed: 0
