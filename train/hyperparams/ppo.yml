# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo ppo   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo ppo -conf train/hyperparams/ppo.yml

UAct/Unicycle-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/HeavyTop-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/CartPendulumSync-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/SphericalPendulum-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/Diver-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/2kPi-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/DoublePendulum-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
