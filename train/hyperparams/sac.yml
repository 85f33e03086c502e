# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo sac   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo sac -conf train/hyperparams/sac.yml

UAct/Unicycle-v0: &unicycle
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/HeavyTop-v0: &heavytop
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/CartPendulumSync-v0: &cart_pendulumsync
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/SphericalPendulum-v0: &spherical_pendulum
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/Diver-v0: &diver
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/2kPi-v0: &2kpi
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/DoublePendulum-v0: &double_pendulum
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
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
