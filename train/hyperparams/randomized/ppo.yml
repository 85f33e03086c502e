# PPO entries for learning under parameter randomization: each is the system's -v1 entry of
# ../ppo.yml (same settings, gamma matched to the horizon) with every model parameter drawn
# per episode uniformly within +-10 % of nominal (uact_gym.wrappers.RandomizeParams), the
# range over which the reference controllers of these two systems lose the orbit (their
# benchmark `model` axis breaks at 0.95x / 1.05x). Used for residual RL on top of the
# controller (docs/learning.md, "Residual RL"):
#   python train/campaign.py --name residual_dr --envs UAct/SphericalPendulum-v1 UAct/CartPendulumSync-v1 \
#       --algos ppo --guides residual --seeds 0 1 2 --timesteps 500000 --hyperparams-dir train/hyperparams/randomized
# The periodic evaluation env gets the same wrappers, so the learning curves are under
# randomization; the final score (train.py's score seeds) is on the nominal env, and the
# benchmark scores the agent on the nominal env and on every robustness axis.
UAct/CartPendulumSync-v1: &randomized
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.95
  gamma: 0.995
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
    - uact_gym.wrappers.RandomizeParams:
        multipliers: {M: [0.9, 1.1], m: [0.9, 1.1], l: [0.9, 1.1], g: [0.9, 1.1]}

UAct/SphericalPendulum-v1:
  <<: *randomized
