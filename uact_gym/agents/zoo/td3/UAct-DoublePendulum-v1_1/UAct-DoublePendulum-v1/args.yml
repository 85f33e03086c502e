algo: td3
env: UAct/DoublePendulum-v1
env_kwargs: {}
n_timesteps: 0
seed: 1
