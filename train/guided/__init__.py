"""Learning guided by the reference controllers (``uact_gym.baselines``).

One job per module:

- :mod:`guided.jsrl`: Jump-Start RL — the controller drives the first ``h`` steps of each
  episode, the learner the rest; a callback moves ``h`` back as the learner succeeds.
- :mod:`guided.imitation`: behaviour cloning from ``TeacherAction`` demonstrations and
  DAgger, as a supervised pass on an SB3 policy's actor (then optional RL fine-tuning).
- Residual RL is ``uact_gym.wrappers.ResidualControl`` around the env (``--guide residual``).

``train/train.py --guide jsrl|bc|dagger|residual`` runs each; see ``docs/learning.md``.
"""

GUIDES = ("jsrl", "bc", "dagger", "residual")
