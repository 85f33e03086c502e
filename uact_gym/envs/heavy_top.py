"""``UAct/HeavyTop-v0``: the heavy top with two internal rotors (Chang & Marsden 2000), in MuJoCo."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from uact_gym.envs.base import per_state
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs.mujoco_base import MujocoSimEnv, mjcf_vector
from uact_gym.models import heavy_top as model

#: reward weights (see the class docstring): the two uprightness terms share 1, the
#: penalties at most 0.1 each, so a step's reward lies in [−0.2, 1]
UPRIGHT_WEIGHT = 0.5
PRECISION_WEIGHT = 0.5
ROTOR_RATE_WEIGHT = 0.1
EFFORT_WEIGHT = 0.1
#: drawn radii of the rotor disks and of the top's crown, in units of h (cosmetic)
VISUAL_ROTOR_RADIUS = 0.7
VISUAL_CROWN_RADIUS = 1.5
#: MuJoCo's default offscreen framebuffer, pixels (enlarged when render_size asks for more)


class HeavyTopEnv(MujocoSimEnv):
    """
    ## Description

    A heavy top on a fixed frictionless pivot with two rotors inside (D. E. Chang,
    J. E. Marsden, *Asymptotic Stabilization of the Heavy Top Using Controlled
    Lagrangians*, CDC 2000). The centre of mass lies ``h`` above the pivot on the top's
    symmetry axis (body axis 3); rotor i spins about body axis i (i = 1, 2) and is driven
    by a motor torque uᵢ relative to the top. The goal is the upright spinning top with
    the rotors at rest, Γ = (0, 0, 1), Ω = (0, 0, Ω₃ᵉ), θ̇ = 0, for a spin slower than the
    gyroscopic limit √(Mgh/Ī₃) — zero included — where the upright is unstable without
    control. The internal torques cannot change the vertical angular momentum Π·Γ, so
    the final spin Ω₃ᵉ = Π·Γ/Ī₃ is fixed by the start.

    MuJoCo simulates a top body on a ball joint at the world origin and two rotor bodies
    on hinge joints with torque motors (gear 1); gravity is −g e_z. The bodies' masses,
    centres and inertias come from ``uact_gym.models.heavy_top.body_inertias`` so that the
    aggregates λ₁, λ₂, Ī₃, J₁, J₂, M g h of ``Params`` hold exactly; the reduced
    Euler–Poincaré equations of that module are what this simulates, as the tests check.
    No geom collides.

    ## Action Space

    | Num | Action                          | Min         | Max        | Unit |
    |-----|---------------------------------|-------------|------------|------|
    | 0   | torque u₁ on rotor 1 (axis 1)   | -max_torque | max_torque | N·m  |
    | 1   | torque u₂ on rotor 2 (axis 2)   | -max_torque | max_torque | N·m  |

    ## Observation Space

    | Num | Observation                                      | Min  | Max | Unit  |
    |-----|--------------------------------------------------|------|-----|-------|
    | 0–2 | Ω₁, Ω₂, Ω₃: the top's angular velocity, body axes | -Inf | Inf | rad/s |
    | 3–5 | Γ₁, Γ₂, Γ₃: upward unit vertical in the body frame | -1   | 1   | 1     |
    | 6–7 | θ̇₁, θ̇₂: rotor rates relative to the top          | -Inf | Inf | rad/s |

    ``info["state"]`` is the exact generalized state ``[q_w, q_x, q_y, q_z, Ω₁, Ω₂, Ω₃, θ₁,
    θ₂, θ̇₁, θ̇₂]`` (attitude quaternion body → world, rad/s, rad, rad/s), as
    ``state_names`` and ``uact_gym.models.heavy_top.STATE_NAMES``.

    ## Rewards

    Per step, with α the tilt (angle between body axis 3 and the vertical):

    ``0.5 (Γ₃ − cos fall_angle)/(1 − cos fall_angle) + 0.5 exp(−(α/tilt_scale)²)
    − 0.1 mean((θ̇ᵢ/max_rotor_speed)²) − 0.1 mean((uᵢ/max_torque)²)``,

    in [−0.2, 1] and positive near the upright; the terms (``upright``, ``precision``,
    ``rotor_rates``, ``effort``) are in ``info["reward_terms"]``.

    ## Starting State

    Tilted by α ~ U(``tilt_range``) about the horizontal axis (cos φ, sin φ, 0),
    φ ~ U(0, 2π); Ω = (0, 0, Ω₃) with Ω₃ ~ U(0, ``spin_fraction``·√(Mgh/Ī₃)) (the
    attribute ``max_initial_spin``); rotors at angle 0 and at rest. Then Ω₃ᵉ = Ω₃ cos α.
    :meth:`start_state` builds such a state for given (α, φ, Ω₃), to pass as
    ``reset(options={"state": ...})``.

    ## Episode End

    Terminated when the tilt exceeds ``fall_angle`` (``info["failure"] = "fell"``), a rotor
    turns faster than ``max_rotor_speed`` (``"rotor overspeed"``) or the simulation
    diverges; truncated after ``episode_time`` seconds. ``info["is_success"]``: tilt below
    ``success_tilt`` at that step. ``info["metrics"]``: ``tilt`` (rad), ``rotor_speed``
    (max |θ̇ᵢ|, rad/s), ``transverse_rate`` (|(Ω₁, Ω₂)|, rad/s), ``vertical_momentum``
    (Π·Γ, kg·m²/s), ``equilibrium_spin`` (Π·Γ/Ī₃, rad/s), ``energy`` (J).

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``tilt_range`` | (0.05, 0.2) | range of the initial tilt α, rad |
    | ``spin_fraction`` | 0.5 | largest initial spin as a fraction of √(Mgh/Ī₃) (≈ 9.9 rad/s by default) |
    | ``max_torque`` | 2.0 | torque bound, N·m (the reference peaks at ≈ 0.7 N·m from 0.15 rad, ≈ 0.9 from 0.2) |
    | ``max_rotor_speed`` | 100.0 | rotor rate beyond which the episode fails, rad/s |
    | ``fall_angle`` | 1.2 | tilt beyond which the top has fallen, rad |
    | ``success_tilt`` | 0.01 | tilt below which the step counts as a success, rad |
    | ``tilt_scale`` | 0.05 | tilt giving a precision reward of e⁻¹·0.5, rad |
    | ``control_period`` | 0.01 | s |
    | ``timestep`` | 0.001 | MuJoCo step, s (RK4; the fastest closed-loop mode is ≈ 27 rad/s) |
    | ``integrator`` | ``"RK4"`` | MuJoCo's integrator: ``"RK4"``, ``"implicitfast"``, ``"implicit"`` or ``"Euler"`` |
    | ``episode_time`` | 10.0 | s |
    | physical parameters | see ``models.heavy_top.Params`` | ``M, h, g, lambda1, lambda2, I3bar, J1, J2, rotor_mass, rotor_height, rotor_transverse_ratio`` |

    ``gymnasium.make("UAct/HeavyTop-v0", spin_fraction=0.3, tilt_range=(0.1, 0.3), h=0.08)``

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task held: the tilt below ``success_tilt`` = 0.1 rad
      (5.7°) without a break for the last ``success_window`` = 1 s (``success="held"``;
      ``info["metrics"]["held_time"]`` says for how long it has held). Why 0.1 rad: the
      controller brings the nominal top below 10⁻⁴ rad within a few seconds, and under 5 %
      action noise (σ = 0.1 N·m) it keeps it within 0.06 rad, which is a top standing up;
      v0's 0.01 rad at the last step measured that precision, not the task (it scored 20 %
      under that noise). A top left alone falls (tilt beyond ``fall_angle`` within a second
      from the start distribution) and never counts. Observations, actions, rewards and episode ends
      are those of v0.
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "timestep": 0.001, "episode_time": 10.0}
    state_names = model.STATE_NAMES
    action_names = ("rotor1_torque", "rotor2_torque")
    reference_controller = "heavy_top_controlled_lagrangian"
    metric_reductions = {"tilt": "final", "rotor_speed": "max", "transverse_rate": "final",
                         "vertical_momentum": "final", "energy": "final"}
    log_scale_metrics = ("tilt", "transverse_rate")
    #: the body that pushes (``apply_wrench``, ``apply_impulse``) act on
    disturbance_bodies = ("top",)

    # ------------------------------------------------------------------ task
    @property
    def max_initial_spin(self) -> float:
        """Largest initial spin Ω₃ drawn at reset, rad/s: ``spin_fraction``·√(Mgh/Ī₃)."""
        return self.task.max_initial_spin(self.params)

    @staticmethod
    def start_state(tilt: float, direction: float = 0.0, spin: float = 0.0) -> np.ndarray:
        """State tilted by ``tilt`` (rad) about (cos ``direction``, sin ``direction``, 0),
        spinning at Ω = (0, 0, ``spin``) (rad/s), rotors at rest; ordered as ``state_names``."""
        state = np.zeros(len(model.STATE_NAMES))
        state[model.QUAT] = model.tilt_quaternion(tilt, direction)
        state[model.OMEGA] = (0.0, 0.0, spin)
        return state

    def _action_bound(self) -> np.ndarray:
        return np.full(2, self.task.max_torque)

    def _initial_state(self) -> np.ndarray:
        tilt = self.np_random.uniform(*self.task.tilt_range)
        direction = self.np_random.uniform(0.0, 2.0 * np.pi)
        spin = self.np_random.uniform(0.0, self.max_initial_spin)
        return self.start_state(tilt, direction, spin)

    @per_state
    def _gamma(self, state: np.ndarray) -> np.ndarray:
        return model.gamma_from_quaternion(state[model.QUAT])

    def _observation(self, state: np.ndarray) -> np.ndarray:
        return np.concatenate([state[model.OMEGA], self._gamma(state), state[model.ROTOR_RATE]]).astype(np.float32)

    @per_state
    def _tilt(self, state: np.ndarray) -> float:
        return model.tilt_angle(self._gamma(state))

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        gamma, task = self._gamma(state), self.task
        cos_fall = np.cos(task.fall_angle)
        tilt = self._tilt(state)
        # the means of two squares as floats: (a² + b²) / 2, numpy's sum and division exactly
        r1, r2 = (state[model.ROTOR_RATE] / task.max_rotor_speed).tolist()
        u1, u2 = (action / task.max_torque).tolist()
        terms = {
            "upright": UPRIGHT_WEIGHT * float((gamma[2] - cos_fall) / (1.0 - cos_fall)),
            "precision": PRECISION_WEIGHT * float(np.exp(-((tilt / task.tilt_scale) ** 2))),
            "rotor_rates": -ROTOR_RATE_WEIGHT * ((r1 * r1 + r2 * r2) / 2.0),
            "effort": -EFFORT_WEIGHT * ((u1 * u1 + u2 * u2) / 2.0),
        }
        return float(sum(terms.values())), terms

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        later = Deferred(_rates_momentum_and_energy, self.params, state, self._gamma(state))  # when read
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            "tilt": self._tilt(state),
            "rotor_speed": self._rotor_speed(state),
            "transverse_rate": later,
            "vertical_momentum": later,
            "equilibrium_spin": later,
            "energy": later,
        })

    @staticmethod
    def _rotor_speed(state: np.ndarray) -> float:
        """max |θ̇ᵢ| of the two rotors, rad/s."""
        r1, r2 = state[model.ROTOR_RATE].tolist()
        return max(abs(r1), abs(r2))

    def _failure(self, state: np.ndarray) -> str | None:
        if self._tilt(state) > self.task.fall_angle:
            return "fell"
        if self._rotor_speed(state) > self.task.max_rotor_speed:
            return "rotor overspeed"
        return None

    def _is_success(self, state: np.ndarray) -> bool:
        return self._tilt(state) < self.task.success_tilt

    def _task_held(self, state: np.ndarray) -> bool:
        return self._tilt(state) < self.task.success_tilt

    # ------------------------------------------------------------------ MuJoCo model
    @property
    def default_camera_config(self) -> dict[str, Any]:  # type: ignore[override]
        h = self.params.h
        return {"distance": 8.0 * h, "elevation": -20.0, "azimuth": 135.0, "lookat": np.array([0.0, 0.0, 0.8 * h])}

    def _model_xml(self) -> str:
        p = self.params
        bodies = model.body_inertias(p)
        top, r1, r2 = bodies["top"], bodies["rotor1"], bodies["rotor2"]
        h = p.h
        # visual sizes only, in units of h (no geom has mass or collides): a spindle with a
        # crown at the centre of mass, two rotor disks inside the crown's radius
        rotor_radius = [VISUAL_ROTOR_RADIUS * h, VISUAL_ROTOR_RADIUS * h]
        crown = VISUAL_CROWN_RADIUS * h


        return self._mjcf_preamble("heavy_top", p.g) + f"""
  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
  </default>
  <worldbody>
    <light pos="{mjcf_vector((0.5 * h, -h, 12 * h))}" dir="0 0.1 -1" directional="true" diffuse="0.5 0.5 0.5"/>
    <geom name="floor" type="plane" pos="{mjcf_vector((0, 0, -3 * h))}" size="{mjcf_vector((8 * h, 8 * h, 0.1 * h))}" material="grid"/>
    <geom name="pedestal" type="cylinder" fromto="{mjcf_vector((0, 0, -3 * h, 0, 0, -0.12 * h))}" size="{0.12 * h:.17g}" rgba="0.35 0.35 0.4 1"/>
    <geom name="pivot" type="sphere" size="{0.1 * h:.17g}" rgba="0.2 0.2 0.2 1"/>
    <body name="top">
      <joint name="pivot" type="ball" damping="0" armature="0" frictionloss="0"/>
      <inertial pos="{mjcf_vector(top.pos)}" mass="{top.mass:.17g}" diaginertia="{mjcf_vector(top.inertia)}"/>
      <geom name="spindle" type="capsule" fromto="{mjcf_vector((0, 0, 0, 0, 0, 2.2 * h))}" size="{0.06 * h:.17g}" rgba="0.85 0.55 0.15 1"/>
      <geom name="crown" type="cylinder" pos="{mjcf_vector((0, 0, h))}" size="{mjcf_vector((crown, 0.03 * h))}" rgba="0.85 0.55 0.15 0.45"/>
      <geom name="cap" type="sphere" pos="{mjcf_vector((0, 0, 2.2 * h))}" size="{0.12 * h:.17g}" rgba="0.8 0.2 0.15 1"/>
      <body name="rotor1" pos="{mjcf_vector(r1.pos)}">
        <joint name="rotor1" type="hinge" axis="1 0 0" damping="0" armature="0" frictionloss="0"/>
        <inertial pos="0 0 0" mass="{r1.mass:.17g}" diaginertia="{mjcf_vector(r1.inertia)}"/>
        <geom name="rotor1_disk" type="cylinder" zaxis="1 0 0" size="{mjcf_vector((rotor_radius[0], 0.04 * h))}" rgba="0.2 0.4 0.8 0.9"/>
        <geom name="rotor1_mark" type="box" pos="{mjcf_vector((0, 0, 0.6 * rotor_radius[0]))}" size="{mjcf_vector((0.05 * h, 0.1 * h, 0.4 * rotor_radius[0]))}" rgba="0.95 0.95 0.95 1"/>
      </body>
      <body name="rotor2" pos="{mjcf_vector(r2.pos)}">
        <joint name="rotor2" type="hinge" axis="0 1 0" damping="0" armature="0" frictionloss="0"/>
        <inertial pos="0 0 0" mass="{r2.mass:.17g}" diaginertia="{mjcf_vector(r2.inertia)}"/>
        <geom name="rotor2_disk" type="cylinder" zaxis="0 1 0" size="{mjcf_vector((rotor_radius[1], 0.04 * h))}" rgba="0.2 0.7 0.35 0.9"/>
        <geom name="rotor2_mark" type="box" pos="{mjcf_vector((0, 0, 0.6 * rotor_radius[1]))}" size="{mjcf_vector((0.1 * h, 0.05 * h, 0.4 * rotor_radius[1]))}" rgba="0.95 0.95 0.95 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="rotor1_torque" joint="rotor1" gear="1" ctrlrange="{-self.task.max_torque:.17g} {self.task.max_torque:.17g}"/>
    <motor name="rotor2_torque" joint="rotor2" gear="1" ctrlrange="{-self.task.max_torque:.17g} {self.task.max_torque:.17g}"/>
  </actuator>
</mujoco>
"""

    def _on_model_built(self) -> None:
        m = self.model
        self._ball_qpos = int(m.jnt_qposadr[m.joint("pivot").id])
        self._ball_qvel = int(m.jnt_dofadr[m.joint("pivot").id])
        self._rotor_qpos = [int(m.jnt_qposadr[m.joint(n).id]) for n in ("rotor1", "rotor2")]
        self._rotor_qvel = [int(m.jnt_dofadr[m.joint(n).id]) for n in ("rotor1", "rotor2")]
        ball_q, ball_v, nq = self._ball_qpos, self._ball_qvel, m.nq
        self._state_index = np.array([*range(ball_q, ball_q + 4), *(nq + i for i in range(ball_v, ball_v + 3)),
                                      *self._rotor_qpos, *(nq + i for i in self._rotor_qvel)])

    def get_state(self) -> np.ndarray:
        # [quaternion, Ω, rotor angles, rotor rates]: one gather from qpos ++ qvel
        return np.concatenate((self._qpos_now, self._qvel_now))[self._state_index]

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        d = self.data
        q = state[model.QUAT]
        norm = np.linalg.norm(q)
        d.qpos[self._ball_qpos:self._ball_qpos + 4] = q / norm if norm > 0 else q
        d.qvel[self._ball_qvel:self._ball_qvel + 3] = state[model.OMEGA]
        d.qpos[self._rotor_qpos] = state[model.ROTOR_ANGLE]
        d.qvel[self._rotor_qvel] = state[model.ROTOR_RATE]
        d.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)


def _rates_momentum_and_energy(params: model.Params, state: np.ndarray, gamma: np.ndarray) -> dict[str, float]:
    """The ``transverse_rate`` (rad/s), ``vertical_momentum`` (kg·m²/s), ``equilibrium_spin``
    (rad/s) and ``energy`` (J) metrics of ``state`` (``gamma``: its Γ)."""
    omega, rates = state[model.OMEGA], state[model.ROTOR_RATE]
    momentum = model.vertical_momentum(params, omega, gamma, rates)
    return {"transverse_rate": float(np.hypot(omega[0], omega[1])), "vertical_momentum": momentum,
            "equilibrium_spin": momentum / params.I3bar,  # model.equilibrium_spin, its Π·Γ read once
            "energy": model.energy(params, omega, gamma, rates)}


__all__ = ["HeavyTopEnv"]
