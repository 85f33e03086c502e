algo: td3
env: UAct/HeavyTop-v1
env_kwargs: {}
n_timesteps: 0
seed: 0
