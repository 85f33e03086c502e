# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo td3   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo td3 -conf train/hyperparams/td3.yml

UAct/Unicycle-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/HeavyTop-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/CartPendulumSync-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/SphericalPendulum-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/Diver-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/2kPi-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/DoublePendulum-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

# Every v1 id has its own entry (&v1): gamma matched to the task's horizon and a wider
# actor, which the guided runs (BC/DAgger, JSRL) fit the reference controller with
# (docs/learning.md).
UAct/CartPendulumSync-v1: &v1
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 500000
  batch_size: 256
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/2kPi-v1:
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  buffer_size: 500000
  batch_size: 256
  gamma: 0.997
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/Unicycle-v1:
  <<: *v1
  gamma: 0.99

UAct/HeavyTop-v1:
  <<: *v1
  gamma: 0.99

UAct/SphericalPendulum-v1:
  <<: *v1
  gamma: 0.995

UAct/Diver-v1:
  <<: *v1
  gamma: 0.995

UAct/DoublePendulum-v1:
  <<: *v1
  gamma: 0.995
