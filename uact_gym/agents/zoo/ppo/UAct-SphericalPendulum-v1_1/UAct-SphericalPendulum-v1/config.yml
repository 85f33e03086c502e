batch_size: 64
clip_range: 0.3
ent_coef: 0.0003320922888698158
env_kwargs: {}
env_wrapper:
- gymnasium.wrappers.RescaleAction:
    max_action: 1.0
    min_action: -1.0
gae_lambda: 0.9956882899413145
gamma: 0.9968874382909099
learning_rate: 9.437183529913972e-05
max_grad_norm: 0.4207612989364078
n_envs: 4
n_epochs: 20
n_steps: 1024
n_timesteps: 300000.0
policy: MlpPolicy
policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.ReLU)
