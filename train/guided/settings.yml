# Settings of the guided methods (train/train.py --guide ...), keyed by env id; "default"
# applies to every id not listed, an id's entry overrides it key by key. Why these values:
# docs/learning.md.
#   jsrl:     hand-over stages from first x horizon down to 0 (n_stages), moved when the
#             learner's success over the last `window` episodes of a stage >= threshold
#   bc/dagger: guided.imitation.ImitationConfig (dagger = bc with `rounds` > 0; select_episodes > 0:
#             keep the round whose fit succeeds most alone on that many validation episodes;
#             critic_warmup > 0: RL fine-tuning holds the imitated actor fixed for that many steps;
#             bc_weight > 0: RL fine-tuning pulls the actor toward the teacher, TD3+BC's alpha)
#   residual: ResidualControl's scale (residual bound / action bound); start_at_zero: the actor's
#             mean-action layer zeroed before RL, so the first policy is the controller alone
default:
  jsrl: {n_stages: 5, first: 0.9, threshold: 0.8, window: 20}
  bc: {demos: 40, rounds: 0, gradient_steps: 20000, batch_size: 256, learning_rate: 1.0e-3, select_episodes: 0,
       critic_warmup: 0, bc_weight: 0}
  dagger: {demos: 40, rounds: 6, episodes_per_round: 20, beta0: 0.5, beta_decay: 0.1,
           gradient_steps: 20000, batch_size: 256, learning_rate: 1.0e-3, select_episodes: 0, critic_warmup: 0,
           bc_weight: 0}
  residual: {scale: 0.2, start_at_zero: false}

UAct/2kPi-v1:
  # the swing-up is 1.2 s of a 4 s episode at 4 ms: start by handing over only the final hold
  jsrl: {n_stages: 6, first: 0.75, threshold: 0.8, window: 20}
