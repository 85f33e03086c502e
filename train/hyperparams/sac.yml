# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo sac   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo sac -conf train/hyperparams/sac.yml

UAct/Unicycle-v0:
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

UAct/HeavyTop-v0:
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

UAct/CartPendulumSync-v0:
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

UAct/SphericalPendulum-v0:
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

UAct/Diver-v0:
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

UAct/2kPi-v0:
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

UAct/DoublePendulum-v0:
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
