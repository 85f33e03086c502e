"""Adaptive hierarchical decoupling sliding-mode control of the electric unicycle (Kuo).

Surfaces S_TH = θ̇ + k_TH(θ − θ_d), S_PH = φ̇ − φ̇_d, S_T = S_TH + α S_PH; the law

    T = −[B̂ + k_TH θ̇ + α D̂ + β S_T + k̂_v sat(S_T) + k̂_c sgn(S_T φ̇)] / (Â + α Ĉ)

solves Ṡ_T = Â T + B̂ + k_TH θ̇ + α(Ĉ T + D̂) = −β S_T − k̂_v sat(S_T) − k̂_c sgn(S_T φ̇)
exactly, with the adaptive gains dk̂_v/dt = γ_v S_T sat(S_T), dk̂_c/dt = γ_c S_T sgn(S_T φ̇),
both starting at 0, compensating the friction the nominal model Â..D̂ lacks.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uact_gym.baselines.base import ReferenceController
from uact_gym.models import unicycle as model
from uact_gym.models.interface import ControlSpec, ObservationLayout


class UnicycleSlidingMode(ReferenceController):
    """The slides' controller on observations with the blocks ``lean`` (θ, rad),
    ``lean_rate`` (θ̇, rad/s), ``wheel_speed`` (φ̇, rad/s) and ``speed_command`` (φ̇_d, rad/s)
    of ``models.unicycle.observation_layout``; action ``[T]``, N·m.

    Args:
        params: the controller's nominal model (friction included or not).
        control_period: s; the adaptive gains integrate with this step (forward Euler).
        alpha, beta, gamma_v, gamma_c, k_theta: gains α, β, γ_v, γ_c, k_TH of the law.
        boundary_layer: Φ of sat(x) = clip(x/Φ, −1, 1).
        lean_command: θ_d, rad (the slides use 0, which is not an equilibrium when
            rolling against friction: scenario 3's steady-state error).
        action_bound: torque bound, N·m.
        layout: the observation's layout (default: the model's for the default task).
    """

    def __init__(
        self,
        params: model.Params,
        *,
        control_period: float,
        action_bound: float,
        alpha: float = 0.1,
        beta: float = 1.0,
        gamma_v: float = 1.0,
        gamma_c: float = 1.0,
        k_theta: float = 1.0,
        boundary_layer: float = 0.1,
        lean_command: float = 0.0,
        layout: ObservationLayout | None = None,
    ):
        layout = model.observation_layout(model.Task()) if layout is None else layout
        super().__init__(layout.size, [-action_bound], [action_bound])
        self._lean, self._lean_rate, self._wheel_speed, self._command = (
            layout.index(name) for name in ("lean", "lean_rate", "wheel_speed", "speed_command"))
        alpha_max = (params.I_phi + params.M * params.r * params.l) / (params.I_theta + params.M * params.r * params.l)
        if not 0.0 < alpha < alpha_max:
            raise ValueError(f"alpha = {alpha:g} must lie in (0, {alpha_max:.4g}) for stable zero dynamics on S_T = 0")
        for name, value in (("beta", beta), ("k_theta", k_theta), ("boundary_layer", boundary_layer), ("control_period", control_period)):
            if not value > 0.0:
                raise ValueError(f"{name} must be positive, got {value!r}")
        for name, value in (("gamma_v", gamma_v), ("gamma_c", gamma_c)):
            if not value >= 0.0:
                raise ValueError(f"{name} must be non-negative, got {value!r}")
        self.params = params
        self.dt = float(control_period)
        self.alpha, self.beta, self.k_theta = float(alpha), float(beta), float(k_theta)
        self.gamma_v, self.gamma_c, self.boundary_layer = float(gamma_v), float(gamma_c), float(boundary_layer)
        self.lean_command = float(lean_command)
        self.reset()

    def reset_state(self) -> None:
        self.k_v = 0.0
        self.k_c = 0.0

    def act(self, observation: np.ndarray) -> np.ndarray:
        theta, theta_dot = observation[self._lean], observation[self._lean_rate]
        phi_dot, phi_dot_d = observation[self._wheel_speed], observation[self._command]
        s_theta = theta_dot + self.k_theta * (theta - self.lean_command)
        s_phi = phi_dot - phi_dot_d
        s_total = s_theta + self.alpha * s_phi
        sat = float(np.clip(s_total / self.boundary_layer, -1.0, 1.0))
        sgn = float(np.sign(s_total * phi_dot))
        A, B, C, D = model.decoupled_coefficients(self.params, theta, theta_dot, phi_dot)
        torque = -(B + self.k_theta * theta_dot + self.alpha * D + self.beta * s_total + self.k_v * sat + self.k_c * sgn) / (
            A + self.alpha * C
        )
        self.k_v += self.gamma_v * s_total * sat * self.dt
        self.k_c += self.gamma_c * s_total * sgn * self.dt
        return np.array([torque])


def make_unicycle_controller(params: model.Params, task: model.Task, spec: ControlSpec,
                             **overrides: Any) -> UnicycleSlidingMode:
    """Factory for ``uact_gym.baselines.make``: the task's torque bound, the spec's control
    period and layout; in the slides' scenarios 2 and 3 (the "uncertain friction" runs,
    ``task.controller_knows_friction`` false) its nominal model has no friction."""
    if not task.controller_knows_friction:
        params = params.without_friction()
    kwargs: dict[str, Any] = dict(control_period=spec.control_period, action_bound=task.max_torque, layout=spec.layout)
    kwargs.update(overrides)
    return UnicycleSlidingMode(params, **kwargs)
