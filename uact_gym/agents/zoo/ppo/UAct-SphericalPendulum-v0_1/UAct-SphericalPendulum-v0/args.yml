algo: ppo
env: UAct/SphericalPendulum-v0
env_kwargs: {}
n_timesteps: 1500128
seed: 0
