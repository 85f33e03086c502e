# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo ppo   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo ppo -conf train/hyperparams/ppo.yml

UAct/Unicycle-v0: &unicycle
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

UAct/HeavyTop-v0: &heavytop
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

UAct/CartPendulumSync-v0: &cart_pendulumsync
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

UAct/SphericalPendulum-v0: &spherical_pendulum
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

UAct/Diver-v0: &diver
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

UAct/2kPi-v0: &2kpi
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

UAct/DoublePendulum-v0: &double_pendulum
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

# v1 ids: their system's v0 entry with gamma matched to the task's horizon (docs/learning.md).

UAct/Unicycle-v1:
  <<: *unicycle
  gamma: 0.99

UAct/HeavyTop-v1:
  <<: *heavytop
  gamma: 0.99

UAct/CartPendulumSync-v1:
  <<: *cart_pendulumsync
  gamma: 0.995

UAct/SphericalPendulum-v1:
  <<: *spherical_pendulum
  gamma: 0.995

UAct/Diver-v1:
  <<: *diver
  gamma: 0.995

UAct/2kPi-v1:
  <<: *2kpi
  gamma: 0.997

UAct/DoublePendulum-v1:
  <<: *double_pendulum
  gamma: 0.995
