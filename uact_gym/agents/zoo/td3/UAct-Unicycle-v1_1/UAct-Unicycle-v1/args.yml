algo: td3
env: UAct/Unicycle-v1
env_kwargs: {}
n_timesteps: 0
seed: 1
