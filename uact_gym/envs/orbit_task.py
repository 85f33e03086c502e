"""The task shared by the orbital-stabilization envs (CartPendulumSync, SphericalPendulum):
reach and stay on a periodic target orbit ``self.orbit`` (a ``models.orbits.VHCOrbit``).

A mixin for an engine base: the env sets ``orbit``, ``distance_scale`` (orbit distance
giving the orbit term e⁻¹), ``force_cost``, ``force_limit`` and ``success_distance``,
implements :meth:`OrbitTask._tilt_fraction`, and adds its own metrics to
:meth:`OrbitTask._orbit_metrics`.
"""

from __future__ import annotations

import numpy as np


#: share of the per-step reward that rewards staying up, whatever the orbit distance: far
#: from the orbit exp(−d/scale) is ~0 everywhere and gives a learner no signal at all
UPRIGHT_WEIGHT = 0.3


class OrbitTask:
    """Reward ``0.3 (1 − tilt fraction) + 0.7 exp(−d/distance_scale) − force_cost ·
    mean((u/force_limit)²)``, d the distance of the state to the target orbit, in
    ``[−force_cost, 1]``; success while d < ``success_distance``."""

    orbit = None

    def _tilt_fraction(self, state: np.ndarray) -> float:
        """How far the pendulum(s) lean toward the fall limit: 0 upright, 1 at the limit."""
        raise NotImplementedError

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        terms = {
            "upright": UPRIGHT_WEIGHT * (1.0 - min(1.0, self._tilt_fraction(state))),
            "orbit": (1.0 - UPRIGHT_WEIGHT) * float(np.exp(-self.orbit.orbit_distance(state) / self.distance_scale)),
            "force": -self.force_cost * float(np.mean((action / self.force_limit) ** 2)),
        }
        return float(sum(terms.values())), terms

    def _orbit_metrics(self, state: np.ndarray) -> dict[str, float]:
        """Distance to the orbit and phase on it (fraction of a period)."""
        return {
            "orbit_distance": self.orbit.orbit_distance(state),
            "phase": self.orbit.project(state) / self.orbit.period,
        }

    def _is_success(self, state: np.ndarray) -> bool:
        return self.orbit is not None and self.orbit.orbit_distance(state) < self.success_distance
