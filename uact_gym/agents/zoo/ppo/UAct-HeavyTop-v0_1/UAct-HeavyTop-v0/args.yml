algo: ppo
env: UAct/HeavyTop-v0
env_kwargs: {}
n_timesteps: 301056
seed: 0
