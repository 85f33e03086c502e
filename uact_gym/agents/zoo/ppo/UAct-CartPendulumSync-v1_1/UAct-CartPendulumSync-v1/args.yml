algo: ppo
env: UAct/CartPendulumSync-v1
env_kwargs: {}
n_timesteps: 2000928
seed: 0
