algo: td3
env: UAct/2kPi-v1
env_kwargs: {}
n_timesteps: 0
seed: 0
