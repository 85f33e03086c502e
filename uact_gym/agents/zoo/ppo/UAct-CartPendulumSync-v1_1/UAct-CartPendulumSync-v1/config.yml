batch_size: 128
clip_range: 0.2
ent_coef: 0.0
env_kwargs: {}
env_wrapper:
- gymnasium.wrappers.RescaleAction:
    max_action: 1.0
    min_action: -1.0
gae_lambda: 0.95
gamma: 0.995
learning_rate: 0.0003
n_envs: 4
n_epochs: 10
n_steps: 512
n_timesteps: 300000.0
policy: MlpPolicy
policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
