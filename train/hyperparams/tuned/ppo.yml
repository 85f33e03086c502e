# The winners of the PPO searches (docs/learning.md, "Tuning PPO on the three unsolved tasks"
# and "Tuning PPO on the regulation systems"): per env, the better at 100k steps of the -v1
# entry of ../ppo.yml and the best of the search's trials, as campaign.py --optimize wrote
# them (runs/campaign/tune_ppo/hyperparams/ppo.yml, runs/campaign/tune_easy/hyperparams/ppo.yml).
# The entry itself won (repeated here unchanged) on 2kPi-v1, CartPendulumSync-v1,
# HeavyTop-v1, DoublePendulum-v1 and Diver-v1; trial 0 of the search won on SphericalPendulum-v1 (mean return 651 against
# the entry's 369) and on Unicycle-v1 (982 against 804). The three-seed runs train from this file:
#   python train/campaign.py --name rl_tuned --envs <id> --algos ppo --seeds 0 1 2 --timesteps 2000000 \
#       --hyperparams-dir train/hyperparams/tuned
UAct/2kPi-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.0
  env_wrapper:
  - gymnasium.wrappers.RescaleAction:
      max_action: 1.0
      min_action: -1.0
  gae_lambda: 0.95
  gamma: 0.997
  learning_rate: 0.0003
  n_envs: 4
  n_epochs: 10
  n_steps: 512
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
UAct/CartPendulumSync-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.0
  env_wrapper:
  - gymnasium.wrappers.RescaleAction:
      max_action: 1.0
      min_action: -1.0
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: 0.0003
  n_envs: 4
  n_epochs: 10
  n_steps: 512
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
UAct/SphericalPendulum-v1:
  batch_size: 64
  clip_range: 0.3
  ent_coef: 0.0003320922888698158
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
UAct/HeavyTop-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.0
  env_wrapper:
  - gymnasium.wrappers.RescaleAction:
      max_action: 1.0
      min_action: -1.0
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  n_envs: 4
  n_epochs: 10
  n_steps: 512
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
UAct/Unicycle-v1:
  batch_size: 64
  clip_range: 0.3
  ent_coef: 0.0003320922888698158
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
UAct/Diver-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.0
  env_wrapper:
  - gymnasium.wrappers.RescaleAction:
      max_action: 1.0
      min_action: -1.0
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: 0.0003
  n_envs: 4
  n_epochs: 10
  n_steps: 512
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
UAct/DoublePendulum-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.0
  env_wrapper:
  - gymnasium.wrappers.RescaleAction:
      max_action: 1.0
      min_action: -1.0
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: 0.0003
  n_envs: 4
  n_epochs: 10
  n_steps: 512
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))
