# SAC for the swing-up tasks with the entropy target at 0 nats instead of SB3's -dim(A), and
# SB3's own learning rate and target-network rate (3e-4, tau 0.005) instead of the zoo
# pendulum entry's (7.3e-4, 0.01); everything else is ../sac.yml's -v1 entry (64-64, gamma
# matched to the horizon).
#
# Why: with ../sac.yml on 2kPi-v1 (docs/learning.md, "Off-policy pure RL: SAC on 2kpi-v1")
# the automatic entropy coefficient held the policy's entropy at the target, -3 nats, and
# rose to 0.7-12.9; SAC's soft return then pays alpha * entropy = -3 alpha per step alive,
# more than the best step earns once alpha > 1/3, so ending the episode became the optimum
# of SAC's objective, and every seed learned it while the critics diverged. With the target
# at 0 the entropy bonus is zero on average whatever alpha is, so staying alive costs
# nothing: the soft optimum is again the task's. A tanh-squashed Gaussian reaches 0 nats
# (a uniform action on [-1, 1] per component has log 2 each), so the target is attainable.
# Measured (3 seeds x 500k on 2kPi-v1, docs/learning.md "SAC with the entropy target at 0
# nats"): 0/5 per seed; the critics still diverged (at 74k-345k steps) and every seed again
# learned to leave the workspace, so the entropy cost was not the first cause.
#   python train/campaign.py --name sac_h0_2kpi --envs UAct/2kPi-v1 --algos sac --seeds 0 1 2 \
#       --timesteps 500000 --hyperparams-dir train/hyperparams/entropy_zero --eval-freq 25000
# The critics' divergence was the env's (2kPi-v1 hands out blown-up states at the Cardan
# joint's gimbal lock). On UAct/2kPi-v2, which ends the episode short of it and trains from
# the v1 entry below, the critics stay stable (loss under 10 for 500k steps, 3 seeds) and
# the policies pump the pendulum without catching it: 0/5 per seed, score returns 219-307
# (docs/learning.md "SAC on 2kpi-v2").
UAct/2kPi-v1: &base
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: 'auto'
  target_entropy: 0.0
  gamma: 0.997
  tau: 0.005
  train_freq: 8
  gradient_steps: 8
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0

UAct/CartPendulumSync-v1:
  <<: *base
  gamma: 0.995

UAct/SphericalPendulum-v1:
  <<: *base
  gamma: 0.995
