"""Gymnasium wrappers for robustness studies and for learning with the analytic controllers.

Perturbations: :class:`RandomizeParams`, :class:`ObservationNoise`, :class:`ActionNoise`,
:class:`ActionDelay`, :class:`RandomPushes`, :class:`ActuatorGain`, :class:`Encoder`. Learning
aids: :class:`ResidualControl` (residual RL on top of the reference controller),
:class:`TeacherAction` (the reference action in ``info`` for imitation).
"""

from uact_gym.wrappers.analytic import ResidualControl, ResidualPolicy, TeacherAction
from uact_gym.wrappers.perturbations import (ActionDelay, ActionNoise, ActuatorGain, Encoder, ObservationNoise,
                                            RandomizeParams, RandomPushes)

__all__ = ["RandomizeParams", "ObservationNoise", "ActionNoise", "ActionDelay", "RandomPushes", "ActuatorGain", "Encoder",
           "ResidualControl", "ResidualPolicy", "TeacherAction"]
