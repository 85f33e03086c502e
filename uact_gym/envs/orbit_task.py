"""The task shared by the orbital-stabilisation envs (CartPendulumSync, SphericalPendulum):
reach and stay on a periodic target orbit ``self.orbit`` (a ``models.orbits.VHCOrbit``).

A mixin for an engine base: the env sets ``orbit``, ``distance_scale`` (m-equivalent
orbit distance giving reward e⁻¹), ``force_cost``, ``force_limit`` and
``success_distance``, and adds its own metrics to :meth:`_orbit_metrics`.
"""

from __future__ import annotations

import numpy as np


class OrbitTask:
    """Reward ``exp(−d/distance_scale) − force_cost · mean((u/force_limit)²)`` with d the
    distance of the state to the target orbit; success while d < ``success_distance``."""

    orbit = None

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        terms = {
            "orbit": float(np.exp(-self.orbit.orbit_distance(state) / self.distance_scale)),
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
