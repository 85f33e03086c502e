batch_size: 256
buffer_size: 300000
ent_coef: auto
env_kwargs: {}
env_wrapper:
- gymnasium.wrappers.RescaleAction:
    max_action: 1.0
    min_action: -1.0
gamma: 0.99
gradient_steps: 8
learning_rate: 0.00073
learning_starts: 5000
n_timesteps: 100000.0
policy: MlpPolicy
policy_kwargs: dict(net_arch=[64, 64])
tau: 0.01
train_freq: 8
