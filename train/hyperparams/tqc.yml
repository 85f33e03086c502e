# rl-zoo3 format, keyed by env id. Actions are rescaled to [-1, 1] for the agent by a wrapper.
# python train/train.py --env <id> --algo tqc   or   python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo tqc -conf train/hyperparams/tqc.yml
# v0 ids share one entry (&base); each v1 id has gamma matched to its task's horizon (docs/learning.md).

UAct/Unicycle-v0: &base
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 7.3e-4
  buffer_size: 500000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  ent_coef: 'auto'
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/HeavyTop-v0: *base

UAct/CartPendulumSync-v0: *base

UAct/SphericalPendulum-v0: *base

UAct/Diver-v0: *base

UAct/2kPi-v0: *base

UAct/DoublePendulum-v0: *base

UAct/Unicycle-v1:
  <<: *base
  gamma: 0.99

UAct/HeavyTop-v1:
  <<: *base
  gamma: 0.99

UAct/CartPendulumSync-v1:
  <<: *base
  gamma: 0.995

UAct/SphericalPendulum-v1:
  <<: *base
  gamma: 0.995

UAct/Diver-v1:
  <<: *base
  gamma: 0.995

UAct/2kPi-v1:
  <<: *base
  gamma: 0.997

UAct/DoublePendulum-v1:
  <<: *base
  gamma: 0.995
