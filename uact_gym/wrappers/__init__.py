"""Gymnasium wrappers for robustness studies and for learning with the analytic controllers.

Perturbations: :class:`RandomizeParams`, :class:`ObservationNoise`, :class:`ActionNoise`,
:class:`ActionDelay`, :class:`RandomPushes`. Learning aids: :class:`ResidualControl`
(residual RL on top of the reference controller), :class:`TeacherAction` (the reference
action in ``info`` for imitation).
"""

from uact_gym.wrappers.analytic import ResidualControl, TeacherAction
from uact_gym.wrappers.perturbations import ActionDelay, ActionNoise, ObservationNoise, RandomizeParams, RandomPushes

__all__ = ["RandomizeParams", "ObservationNoise", "ActionNoise", "ActionDelay", "RandomPushes", "ResidualControl", "TeacherAction"]
