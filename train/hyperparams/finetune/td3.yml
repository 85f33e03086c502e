# TD3 entries for RL fine-tuning from an imitated actor (train.py --guide dagger with
# --timesteps > 0 and the guide setting critic_warmup): the system's -v1 entry of ../td3.yml
# with two changes, both about starting from a good actor instead of a random one:
#   learning_starts: 0    the first steps are the imitated actor's (with TD3's exploration
#                         noise), not uniform random actions that fill the replay buffer with
#                         failures the imitated policy never makes;
#   learning_rate: 3e-4   a third of the from-scratch rate, so the first actor updates after
#                         the critic warm-up move the imitated actor in small steps.
#   python train/campaign.py --name dagger_ft --envs UAct/2kPi-v1 --algos td3 --guides dagger --seeds 0 1 2 \
#       --guide-kwarg rounds=8 --guide-kwarg gradient_steps=10000 --guide-kwarg select_episodes=10 \
#       --guide-kwarg critic_warmup=10000 --timesteps 60000 --eval-episodes 10 --hyperparams-dir train/hyperparams/finetune
UAct/2kPi-v1:
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 500000
  batch_size: 256
  gamma: 0.997
  train_freq: 1
  gradient_steps: 1
  learning_starts: 0
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
