# CartPendulumSync-v1's PPO entry of ../ppo.yml with a 10 s horizon: gamma 0.999 (1/(1 - gamma)
# = 1,000 steps of 10 ms) and gae_lambda 0.98, for the swing-gated orbit reward, under which
# PPO with gamma 0.995 (a 2 s horizon) learned the swing and let the carts leave their tracks
# at 2.2-2.7 s (docs/learning.md, "The orbit reward gated by the swing"):
#   python train/campaign.py --name swing_cps_h10 --envs UAct/CartPendulumSync-v1 --algos ppo --seeds 0 1 2 \
#       --timesteps 500000 --env-kwarg reward=swing --hyperparams-dir train/hyperparams/long_horizon --eval-freq 50000
UAct/CartPendulumSync-v1:
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  n_envs: 4
  n_steps: 512
  batch_size: 128
  gae_lambda: 0.98
  gamma: 0.999
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
