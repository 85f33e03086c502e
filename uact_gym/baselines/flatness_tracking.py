"""Flatness-based two-level tracking of the 2kπ robot (Lenoir, Martin, Rouchon, CDC 1998,
§5; ``docs/reference/two_k_pi.md``).

Reference: the oscillation centre H^r on the circle of §4 (``models.two_k_pi``), u^r, S^r and
the time-scaling ṡ_r = sign(t − t_c)|V̇_H^r − g|. Law, with H = S + l_H u, V_H = V_S + l_H u̇:

* high level — dynamic feedback (states ξ, ζ; ξ(0) = 0, ζ(0) = 1)::

      Ξṡ_r = u̇^r + λ₁ṡ_r (ζu − u^r) + λ₂ṡ_r (V_H − V_H^r − (H − H^r) ṡ_r/τ₃)     (6)–(7)
      ζ̇ = u·(Ξṡ_r),  −l_H w = ζṡ_r,  W⊥ = Ξṡ_r − (u·Ξṡ_r) u
      V = ξu + V_H⊥ − l_H W⊥,  ξ̇ = g·u + V_H⊥·W⊥ − l_H w

  with λ₁ = 1/τ₁ + 1/τ₂, λ₂ = −1/(τ₁τ₂), τᵢṡ_r < 0 (so the τᵢ change sign at t_c); the
  real-time constants at hover τᵢ' = |τᵢ|/g are the paper's 150, 225 and 675 ms;
* low level — joint speed set-points θ̇ˢᵖ = J(θ)⁻¹(V + ε(a_S^r − J̇θ̇)): with the servo
  ε θ̈ ≈ θ̇ˢᵖ − θ̇ (ε = ``speed_loop_time``, 66 ms) this is the spec's loop
  ε(V̇_S − a_S^r) = V − V_S, the reference acceleration fed forward. Optionally
  (``load_feedforward``) the rest of the paper's "reference torque" — the drive torque
  Jᵀ m(a_C^r − g) that holds and swings the pendulum — is added as θ̇ˢᵖ += K⁻¹Jᵀ m(a_C^r − g),
  K the servos' gains. With ``actuation="torque"`` the controller closes the same speed loop
  itself: τ = K(θ̇ˢᵖ − θ̇).

The two readings of the printed law corrected here (both checked: derivation below and
the tests ``test_two_k_pi_controller.py``):

1. λ₁ term: the print has λ₁(ζu − [V_H^r]'). The velocity-tracking error dynamics of (6)
   are those of the flat output V_P = V_H − t g in the scale s_r: V_P' = ζu (since
   V̇_P = −l_H w u = ζṡ_r u), so the term must be λ₁(ζu − [V_P^r]') with [V_P^r]' = u^r. The
   print's [V_H^r]' = V̇_H^r/ṡ_r grows without bound at t_c (ṡ_r → 0, V̇_H^r → g); and even
   times ṡ_r it leaves λ₁ṡ_r(u^r − V̇_H^r/ṡ_r) = λ₁ g k ≠ 0 on the reference itself (g k is
   V̇_P^r − V̇_H^r), so the reference is not a solution — the pendulum is driven off even at
   rest (``printed_lambda1=True`` reproduces it).
2. Position term (7): with τ₃ṡ_r < 0 the reference must be V_P^r + (H − H^r)ṡ_r/τ₃. Fast
   velocity tracking then gives (H − H^r)˙ = (ṡ_r/τ₃)(H − H^r), a decay at the rate
   |ṡ_r|/|τ₃| (1/675 ms at hover). At hover the closed loop in real time is
   p³ + (a₁ + a₂)p² + a₁a₂p + a₁a₂a₃ with aᵢ = 1/τᵢ' > 0: Hurwitz since a₁ + a₂ > a₃. The
   opposite sign (the print's "−", ``printed_position_sign=True``) flips the last
   coefficient: a real positive root, the position drifts away exponentially.

Cost per call: a table look-up of the reference (precomputed once on the control grid)
and a few dozen floating-point operations.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uact_gym.baselines.base import ReferenceController
from uact_gym.models import two_k_pi as model
from uact_gym.models.interface import ControlSpec, ObservationLayout

#: the paper's time constants in real time at hover (§6), s
PAPER_TAU1 = 0.150
PAPER_TAU2 = 0.225
PAPER_TAU3 = 0.675
#: reference samples beyond the episode kept in the table, s (the last segment rests)
_TABLE_MARGIN = 1.0


class FlatnessTrackingController(ReferenceController):
    """The paper's two-level tracking controller (see the module docstring), on observations
    with the blocks ``joint_angles`` (θ, rad), ``joint_rates`` (θ̇, rad/s),
    ``pendulum_direction`` (u), ``pendulum_direction_rate`` (u̇, 1/s) and ``time`` (s) of
    ``models.two_k_pi.observation_layout``; actions joint speed set-points (rad/s) or
    torques (N·m), ``(3,)``.

    Args:
        params: the controller's model of the robot (``l_H``, ``g``, geometry; the
            pendulum's mass and centre only with ``load_feedforward``).
        schedule: the reference (``models.two_k_pi.ReferenceSchedule``).
        control_period: s; the internal states are integrated (explicit Euler) and the
            reference tabulated at this period.
        horizon: s of reference to tabulate (later times hold the last value).
        actuation: ``"velocity"`` (output joint speed set-points, rad/s) or ``"torque"``
            (output K(θ̇ˢᵖ − θ̇), N·m).
        speed_loop_gains: K (3,), N·m·s/rad: the servos' gains (needed for
            ``load_feedforward`` and for torque actuation).
        tau1, tau2, tau3: real-time constants at hover, s.
        feedforward: add ε(a_S^r − J̇θ̇) to the set-point (the paper: without it the
            errors reach ~16 cm).
        load_feedforward: add K⁻¹Jᵀ m(a_C^r − g), the pendulum's share of the reference torque.
        printed_lambda1, printed_position_sign: use the printed law's readings instead
            of the corrected ones (to show that they fail).
        layout: the observation's layout (default: the model's).
    """

    def __init__(
        self,
        params: model.Params,
        schedule: model.ReferenceSchedule,
        *,
        control_period: float,
        horizon: float,
        action_low: np.ndarray,
        action_high: np.ndarray,
        actuation: str = "velocity",
        speed_loop_gains: np.ndarray | None = None,
        tau1: float = PAPER_TAU1,
        tau2: float = PAPER_TAU2,
        tau3: float = PAPER_TAU3,
        feedforward: bool = True,
        load_feedforward: bool = True,
        printed_lambda1: bool = False,
        printed_position_sign: bool = False,
        layout: ObservationLayout | None = None,
    ):
        layout = model.observation_layout(model.Task()) if layout is None else layout
        super().__init__(layout.size, action_low, action_high)
        self._q, self._qd, self._u, self._u_dot = (layout.slice(name) for name in (
            "joint_angles", "joint_rates", "pendulum_direction", "pendulum_direction_rate"))
        self._t = layout.index("time")
        if actuation not in ("velocity", "torque"):
            raise ValueError(f"actuation must be 'velocity' or 'torque', got {actuation!r}")
        for name, value in (("tau1", tau1), ("tau2", tau2), ("tau3", tau3), ("control_period", control_period)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
        if (load_feedforward or actuation == "torque") and speed_loop_gains is None:
            raise ValueError("speed_loop_gains are needed for load_feedforward and torque actuation")
        self.params = params
        self.schedule = schedule
        self.dt = float(control_period)
        self.actuation = actuation
        self.gains = None if speed_loop_gains is None else np.asarray(speed_loop_gains, dtype=np.float64)
        self.feedforward = bool(feedforward)
        self.load_feedforward = bool(load_feedforward)
        self.printed_lambda1 = bool(printed_lambda1)
        self.position_sign = -1.0 if printed_position_sign else 1.0
        g = params.g
        # |τᵢ| in the scale s_r (m/s): real-time constant × |ṡ_r| at hover (= g)
        self.tau_s = np.array([tau1, tau2, tau3]) * g
        self.l_H = params.l_H
        self.eps = params.speed_loop_time
        self.g_vec = model.gravity_vector(params)
        # ------------------------------------------------ the reference, tabulated once
        self._n = int(math.ceil((horizon + _TABLE_MARGIN) / self.dt)) + 1
        ref = schedule.on_grid(self.dt, self._n)  # the schedule's own table on the control grid
        s_dot = ref.s_dot
        abs_sd = np.abs(s_dot)
        a1 = 1.0 / self.tau_s[0] + 1.0 / self.tau_s[1]
        self._lam1_sd = -abs_sd * a1                                   # λ₁ṡ_r (τᵢṡ_r < 0)
        self._lam2_sd = -s_dot / (self.tau_s[0] * self.tau_s[1])      # λ₂ṡ_r, λ₂ = −1/(τ₁τ₂)
        self._pos_gain = -abs_sd / self.tau_s[2]                      # ṡ_r/τ₃ (< 0)
        a_C = ref.A_S + params.l_C * ref.u_ddot
        load = params.pendulum_mass * (a_C - self.g_vec)              # m(a_C^r − g), N
        u_dot_r = ref.u_dot
        if printed_lambda1:
            # λ₁ṡ_r(ζu − [V_H^r]') = λ₁ṡ_r ζu − λ₁V̇_H^r, λ₁ = −sign(ṡ_r)(1/|τ₁| + 1/|τ₂|):
            # the same as the corrected law with u̇^r replaced by the row below
            u_dot_r = u_dot_r + self._lam1_sd[:, None] * ref.u + (np.sign(s_dot) * a1)[:, None] * ref.A_H
        ff = self.eps * ref.A_S if self.feedforward else np.zeros_like(ref.A_S)
        # one row per control instant: (H^r, V_H^r, u^r, u̇^r, ε a_S^r, m(a_C^r − g), λ₁ṡ, λ₂ṡ, ṡ/τ₃, ṡ)
        table = np.column_stack([ref.H, ref.V_H, ref.u, u_dot_r, ff, load, self._lam1_sd, self._lam2_sd,
                                 self.position_sign * self._pos_gain, s_dot])
        self._rows = [tuple(row) for row in table.tolist()]
        self.reference = ref
        self._inv_gains = None if self.gains is None else 1.0 / self.gains
        self.reset()

    def reset_state(self) -> None:
        self.xi = 0.0
        self.zeta = 1.0

    def act(self, observation: np.ndarray) -> np.ndarray:
        # plain floats throughout: numpy's per-operation overhead on 3-vectors would cost
        # several times the arithmetic (the per-call target is ≤ 50 µs)
        p, l_H, dt = self.params, self.l_H, self.dt
        o = np.asarray(observation, dtype=np.float64).tolist()
        q, qd = o[self._q], o[self._qd]
        ux, uy, uz = o[self._u]
        n = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)       # float32 observations: renormalize
        ux, uy, uz = ux * n, uy * n, uz * n
        dx, dy, dz = o[self._u_dot]
        along = dx * ux + dy * uy + dz * uz
        dx, dy, dz = dx - along * ux, dy - along * uy, dz - along * uz
        k = min(max(int(round(o[self._t] / dt)), 0), self._n - 1)
        (Hrx, Hry, Hrz, Vrx, Vry, Vrz, urx, ury, urz, wrx, wry, wrz, fx, fy, fz, Fx, Fy, Fz,
         lam1_sd, lam2_sd, pos_gain, s_dot) = self._rows[k]
        S, V_S, J, Jdqd = model.arm_kinematics(q, qd, p)
        # measured oscillation centre H = S + l_H u, V_H = V_S + l_H u̇
        Hx, Hy, Hz = S[0] + l_H * ux, S[1] + l_H * uy, S[2] + l_H * uz
        Vx, Vy, Vz = V_S[0] + l_H * dx, V_S[1] + l_H * dy, V_S[2] + l_H * dz
        # (6)-(7): Ξṡ_r = u̇^r + λ₁ṡ(ζu − u^r) + λ₂ṡ(V_H − V_H^r − (ṡ/τ₃)(H − H^r))
        zeta = self.zeta
        Xx = wrx + lam1_sd * (zeta * ux - urx) + lam2_sd * (Vx - Vrx - pos_gain * (Hx - Hrx))
        Xy = wry + lam1_sd * (zeta * uy - ury) + lam2_sd * (Vy - Vry - pos_gain * (Hy - Hry))
        Xz = wrz + lam1_sd * (zeta * uz - urz) + lam2_sd * (Vz - Vrz - pos_gain * (Hz - Hrz))
        x_along = Xx * ux + Xy * uy + Xz * uz
        Wx, Wy, Wz = Xx - x_along * ux, Xy - x_along * uy, Xz - x_along * uz      # W⊥
        v_along = Vx * ux + Vy * uy + Vz * uz
        Px, Py, Pz = Vx - v_along * ux, Vy - v_along * uy, Vz - v_along * uz      # V_H⊥
        # V = ξu + V_H⊥ − l_H W⊥
        xi = self.xi
        V = [xi * ux + Px - l_H * Wx, xi * uy + Py - l_H * Wy, xi * uz + Pz - l_H * Wz]
        # dynamic feedback states: ξ̇ = g·u + V_H⊥·W⊥ − l_H w, ζ̇ = u·Ξṡ_r; −l_H w = ζṡ_r
        self.xi = xi + dt * (-p.g * uz + Px * Wx + Py * Wy + Pz * Wz + zeta * s_dot)
        self.zeta = zeta + dt * x_along
        # low level: θ̇ˢᵖ = J⁻¹(V + ε(a_S^r − J̇θ̇)) (+ K⁻¹Jᵀ m(a_C^r − g))
        if self.feedforward:
            eps = self.eps
            V = [V[0] + fx - eps * Jdqd[0], V[1] + fy - eps * Jdqd[1], V[2] + fz - eps * Jdqd[2]]
        qd_sp = model.arm_inverse_velocity(q, V, p)
        if self.load_feedforward:
            J0, J1, J2 = J
            qd_sp += self._inv_gains * np.array([J0[0] * Fx + J1[0] * Fy + J2[0] * Fz,
                                                 J0[1] * Fx + J1[1] * Fy + J2[1] * Fz,
                                                 J0[2] * Fx + J1[2] * Fy + J2[2] * Fz])
        if self.actuation == "torque":
            return self.gains * (qd_sp - np.asarray(qd))
        return qd_sp


def make_two_k_pi_controller(params: model.Params, task: model.Task, spec: ControlSpec,
                             **overrides: Any) -> FlatnessTrackingController:
    """Factory for ``UAct/2kPi-v0`` (``uact_gym.baselines.make``): the reference of the task
    (``task.schedule(params)``) tabulated at the control period over the task's default
    episode (later times hold the last row, the final rest), the task's actuation, the
    servos' gains ``models.two_k_pi.speed_loop_gains(params)`` and the spec's action bounds
    and layout; ``overrides`` replace any of them."""
    options: dict[str, Any] = dict(control_period=spec.control_period, horizon=task.default_episode_time(params),
                                   actuation=task.actuation, speed_loop_gains=model.speed_loop_gains(params),
                                   layout=spec.layout)
    options.update(overrides)
    return FlatnessTrackingController(params, task.schedule(params), action_low=spec.action_low,
                                      action_high=spec.action_high, **options)


__all__ = ["FlatnessTrackingController", "make_two_k_pi_controller", "PAPER_TAU1", "PAPER_TAU2", "PAPER_TAU3"]
