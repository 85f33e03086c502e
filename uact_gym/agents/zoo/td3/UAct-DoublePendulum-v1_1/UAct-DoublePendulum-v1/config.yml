batch_size: 256
buffer_size: 500000
env_kwargs: {}
env_wrapper:
- gymnasium.wrappers.RescaleAction:
    max_action: 1.0
    min_action: -1.0
gamma: 0.995
gradient_steps: 1
learning_rate: 0.001
learning_starts: 5000
n_timesteps: 500000.0
noise_std: 0.1
noise_type: normal
policy: MlpPolicy
policy_kwargs: dict(net_arch=[256, 256])
train_freq: 1
