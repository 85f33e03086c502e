algo: td3
env: UAct/Diver-v1
env_kwargs: {}
n_timesteps: 0
seed: 1
