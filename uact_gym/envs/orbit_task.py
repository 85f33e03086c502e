"""The task shared by the orbital-stabilization envs (CartPendulumSync, SphericalPendulum):
reach and stay on a periodic target orbit ``self.orbit`` (a ``models.orbits.VHCOrbit``).

A mixin for an engine base whose ``task_cls`` is a ``models.orbits.OrbitTask``: it derives
``self.orbit`` from the task and params in :meth:`OrbitTaskEnv._configure`; the env
implements :meth:`OrbitTaskEnv._tilt_fraction` and adds its own metrics to
:meth:`OrbitTaskEnv._orbit_metrics`.
"""

from __future__ import annotations

import numpy as np

from uact_gym.models.orbits import VHCOrbit

#: share of the per-step reward that rewards staying up, whatever the orbit distance: far
#: from the orbit exp(−d/scale) is ~0 everywhere and gives a learner no signal at all
UPRIGHT_WEIGHT = 0.3


class OrbitTaskEnv:
    """Reward ``0.3 (1 − tilt fraction) + 0.7 exp(−d/distance_scale) − force_cost ·
    mean((u/force_limit)²)``, d the distance of the state to the target orbit, in
    ``[−force_cost, 1]``; success while d < ``success_distance`` (settings of ``self.task``)."""

    #: the target orbit of the current task and params (set by :meth:`_configure`)
    orbit: VHCOrbit

    def _configure(self) -> None:
        super()._configure()
        self.orbit = self.task.target_orbit(self.params)

    def _tilt_fraction(self, state: np.ndarray) -> float:
        """How far the pendulum(s) lean toward the fall limit: 0 upright, 1 at the limit."""
        raise NotImplementedError

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        task = self.task
        terms = {
            "upright": UPRIGHT_WEIGHT * (1.0 - min(1.0, self._tilt_fraction(state))),
            "orbit": (1.0 - UPRIGHT_WEIGHT) * float(np.exp(-self.orbit.orbit_distance(state) / task.distance_scale)),
            "force": -task.force_cost * float(np.mean((action / task.force_limit) ** 2)),
        }
        return float(sum(terms.values())), terms

    def _orbit_metrics(self, state: np.ndarray) -> dict[str, float]:
        """Distance to the orbit and phase on it (fraction of a period)."""
        return {
            "orbit_distance": self.orbit.orbit_distance(state),
            "phase": self.orbit.project(state) / self.orbit.period,
        }

    def _is_success(self, state: np.ndarray) -> bool:
        return self.orbit.orbit_distance(state) < self.task.success_distance
