algo: sac
env: UAct/2kPi-v0
env_kwargs: {}
n_timesteps: 200000
seed: 0
