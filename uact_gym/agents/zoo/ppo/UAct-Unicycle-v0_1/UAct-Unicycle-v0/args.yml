algo: ppo
env: UAct/Unicycle-v0
env_kwargs: {}
n_timesteps: 301056
seed: 0
