algo: ppo
env: UAct/CartPendulumSync-v0
env_kwargs: {}
n_timesteps: 1500128
seed: 0
