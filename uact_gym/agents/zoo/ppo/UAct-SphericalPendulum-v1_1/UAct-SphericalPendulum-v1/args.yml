algo: ppo
env: UAct/SphericalPendulum-v1
env_kwargs: {}
n_timesteps: 2002944
seed: 0
