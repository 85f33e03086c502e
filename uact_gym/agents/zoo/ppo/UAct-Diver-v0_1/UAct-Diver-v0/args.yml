algo: ppo
env: UAct/Diver-v0
env_kwargs: {}
n_timesteps: 1000416
seed: 0
