"""``UAct/SphericalPendulum-v0``: a spherical pendulum on a puck brought to planar oscillations
about the upright (Shiriaev, Freidovich, Gusev, ACC 2009, slide 27), in MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np

from uact_gym.envs.base import OBSERVATION_DTYPE
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs.mujoco_base import MujocoSimEnv, mjcf_vector
from uact_gym.envs.orbit_task import OrbitTaskEnv, orbit_phase
from uact_gym.models import spherical_pendulum as model

#: the bob is a solid sphere of this radius (relative to l); its own rotational inertia
#: (2/5) m r² = 3.6e-4 m l² is the only departure from the point-bob model
BOB_RADIUS = 0.03
#: visual sizes relative to l (the puck's geometry does not enter the dynamics: it only slides)
_PUCK_RADIUS, _PUCK_HALF_HEIGHT, _ROD_RADIUS = 0.15, 0.03, 0.008


class SphericalPendulumEnv(OrbitTaskEnv, MujocoSimEnv):
    """
    ## Description

    A puck of mass ``M`` slides without friction on the horizontal plane under two
    horizontal forces; a point-like bob of mass ``m`` on a massless rod of length ``l``
    is attached to it by a two-axis (Cardan) joint (A. Shiriaev, L. Freidovich, S. Gusev,
    *Transverse linearization for controlled mechanical systems with several passive
    degrees of freedom*, ACC 2009 / IEEE TAC 2010). The task: exponentially orbitally
    stable oscillations of the pendulum **about the upright**, in the vertical x₁–z plane,
    with amplitude ``amplitude`` and period ``period`` — the periodic solution of the
    virtual holonomic constraints ``x₁ = c ε₁``, ``x₂ = 0``, ``ε₂ = 0``
    (``uact_gym.models.spherical_pendulum.planar_orbit``; ``c ≈ −7.29`` m/rad for the
    defaults). Two of the four degrees of freedom (ε₁, ε₂) are passive.

    MuJoCo model: a puck body on two slide joints (x₁ along x, x₂ along y) and a pendulum
    body on two hinges in the same body, ε₁ about y then ε₂ about the rotated −x axis, so
    the bob direction is ``(sin ε₁ cos ε₂, sin ε₂, cos ε₁ cos ε₂)`` as in the model; the
    bob is a sphere of radius ``0.03 l`` (the only departure from a point mass), the rod
    massless. Nothing collides.

    ## Action Space

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0   | force u₁ on the puck along x | -force_limit | force_limit | N |
    | 1   | force u₂ on the puck along y | -force_limit | force_limit | N |

    ## Observation Space

    The named blocks of ``models.spherical_pendulum.observation_layout``
    (``env.observation_layout``):

    | Num | Block | Observation | Unit |
    |-----|-------|-------------|------|
    | 0, 1 | ``puck_position`` | puck position x₁, x₂ | m |
    | 2, 3 | ``angles`` | ε₁, tilt towards +x (the swing angle); ε₂, tilt out of the swing plane (towards +y) | rad |
    | 4, 5 | ``puck_velocity`` | ẋ₁, ẋ₂ | m/s |
    | 6, 7 | ``angle_rates`` | ε̇₁, ε̇₂ | rad/s |

    ``info["state"]``: the same 8 values in float64 (``q = [x₁, x₂, ε₁, ε₂]``, then ``q̇``).

    ## Rewards

    ``0.3 (1 − (tilt / max_tilt)²) + 0.7 exp(−d / distance_scale) − force_cost ·
    mean((u / force_limit)²)`` per step, in ``[−force_cost, 1]`` (tilt = max(|ε₁|, |ε₂|);
    the first term rewards staying up at all, the second being on the orbit), ``d = ‖x⊥‖₂`` the orbit distance of the transverse coordinates
    ``x⊥ = [I, x₁ − c ε₁, x₂, ε₂, their rates]`` (zero exactly on the target orbit).

    ``reward="approach"``, ``"swing"``, ``"swing_approach"``, ``"upright_swing"`` and
    ``"upright_measured"`` are the orbit tasks' alternatives, all in ``[0, 1]``: a broad
    distance term in place of the uprightness, the terms gated by the swing's amplitude
    error, both, or the uprightness term kept beside a gated broad one, the gate read from
    the orbit through (θ, θ̇) or from the measured swing's turning points (formulas, why, and what PPO made of them:
    ``uact_gym.envs.orbit_task``).
    ``info["metrics"]``: ``orbit_distance`` (d), ``amplitude`` (of ε₁ on the reduced
    orbit through (ε₁, ε̇₁), rad), ``out_of_plane`` (|ε₂|, rad), ``phase`` (orbit time of
    the state's Poincaré section over the period, in [0, 1)).

    ## Starting State

    ε₁ ~ U(±angle_spread), ε₂ ~ U(±out_of_plane_spread), ε̇₁, ε̇₂ ~ U(±rate_spread),
    x₁, x₂ ~ U(±position_spread), ẋ₁ = ẋ₂ = 0.

    ## Episode End

    Terminated when |ε₁| or |ε₂| exceeds ``max_tilt`` ("pendulum fell"), the puck leaves
    the square |x₁|, |x₂| ≤ ``arena_half_size`` ("puck left the arena") or the simulation
    diverges. Truncated after ``episode_time``. ``info["is_success"]``: orbit distance
    below ``success_distance`` (v0); the requested planar swing held for one period (v1,
    see the Version History).

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``amplitude`` | 0.2 | amplitude of the target swing, rad |
    | ``period`` | 5.0 | its period, s |
    | ``force_limit`` | 10.0 | bound on each force, N |
    | ``angle_spread``, ``out_of_plane_spread``, ``rate_spread``, ``position_spread`` | 0.25, 0.08, 0.1, 0.3 | start spread, rad, rad, rad/s, m |
    | ``max_tilt`` | 0.8 | rad |
    | ``arena_half_size`` | 4.0 | m |
    | ``distance_scale`` | 0.1 | orbit distance giving reward e⁻¹ |
    | ``reward`` | ``"upright_orbit"`` | the per-step reward: ``"upright_orbit"`` (above), ``"approach"``, ``"swing"``, ``"swing_approach"``, ``"upright_swing"`` or ``"upright_measured"`` (below; the last needs ``success="held"``) |
    | ``approach_scale`` | 1.0 | under ``reward="approach"``, ``"swing_approach"``, ``"upright_swing"``, ``"upright_measured"``: orbit distance giving the broad term e⁻¹ |
    | ``swing_scale`` | 0.2 | under ``reward="swing"``, ``"swing_approach"``, ``"upright_swing"``: mean relative amplitude error giving the swing gate e⁻¹; under ``"upright_measured"`` the mean of the measured amplitude's and period's relative errors |
    | ``force_cost`` | 0.05 | |
    | ``success_distance`` | 0.02 | orbit distance counted as success (v0) |
    | ``success_amplitude``, ``success_period`` | 0.2, 0.15 | relative errors of the swing's measured amplitude and period counted as on task (v1) |
    | ``success_out_of_plane`` | 0.04 | |ε₂| counted as a planar swing, rad (v1) |
    | ``control_period`` | 0.01 | s |
    | ``timestep`` | 0.002 | MuJoCo step (RK4), s |
    | ``integrator`` | ``"RK4"`` | MuJoCo's integrator: ``"RK4"``, ``"implicitfast"``, ``"implicit"`` or ``"Euler"`` |
    | ``episode_time`` | 20.0 | s |
    | physical parameters | see ``models.spherical_pendulum.Params`` | ``M, m, l, g`` |

    The task settings are the fields of ``models.spherical_pendulum.Task`` (``env.task``);
    each may change for one episode: ``reset(options={"task": {"amplitude": 0.15}})``.

    ``gymnasium.make("UAct/SphericalPendulum-v0", amplitude=0.15, period=4.0, M=2.0)``

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task, measured from the swing and held for one
      period (``success="held"``, window ``period`` = 5 s; ``info["metrics"]["held_time"]``
      says for how long): at every step of the last period the last amplitude of ε₁ (half
      the distance between its last maximum and minimum; a turn counts once ε₁ is back by
      a quarter of ``amplitude``) is within ``success_amplitude`` = 20 % of ``amplitude``,
      its last period (between its last two maxima, or minima) within ``success_period`` =
      15 % of ``period``, its last turn at most 0.75 periods old, and |ε₂| below
      ``success_out_of_plane`` = 0.04 rad. Why the swing and not the orbit distance: the
      paper's transverse-linearization controller stabilizes the orbit of its own
      (nominal) model; the distance is measured from the true model's orbit, which under a
      model error is another one that no controller built on the nominal model aims at. So
      v0 scored 0/10 under ±10 % on any parameter, even where the requested swing was kept
      (l ±10 %: 0.17/0.24 rad at 4.97/5.01 s, in the plane; v1: 9/10 each). Why these
      numbers (reference controller, seeds 0–9): nominal it holds the amplitude within 2 %,
      the period within 0.2 % and |ε₂| below 1e-4 rad; under 5 % action noise (σ = 0.5 N)
      the swing wanders — amplitude within 18 %, period within 7 %, |ε₂| up to 0.011 rad —
      visibly the requested planar swing: v1 10/10 (v0 0/10). 0.04 rad is a fifth of the
      amplitude. What does not count: with M, m or g −10 % the closed loop settles on a
      swing of 0.05–0.09 rad, with m +10 % on 0.42 rad (4 of 10 fall), with M or g +10 %
      the pendulum falls or the puck leaves the arena, and with all four drawn in ±10 %
      the swing is off by more than 20 % or the episode ends early: the controller's feed-forward and
      gains are the nominal model's, so these are real misses of the task and count 0/10
      under v1 as under v0; zero or random forces let the pendulum fall within a second.
      Observations, actions, rewards and episode ends are those of v0.
    * v0 and v1, revised: the reward's exponential is ``math.exp`` (the C library's), which
      is what NumPy's ``np.exp`` computes on every CPU without AVX-512 (tests/test_fast_paths.py);
      where NumPy ran its AVX-512 kernel instead, the ``orbit`` term now differs in about 5 %
      of steps by 1 ulp of the exponential (at most 2 ulp of the term, the reward by at most
      1 ulp): within NumPy's own spread across CPUs, so no new version. Observations, actions,
      states, metrics and episode ends are unchanged bit for bit.
    * v0 and v1, revised: the ``amplitude`` metric (of ε₁) lies in [0, 0.8] rad — the edge of
      the reduced-orbit table (|ε₁| up to ``max_tilt``) once the orbit through (ε₁, ε̇₁)
      leaves it, where it could be 7.7 or −5 rad, and near rest no longer −0.009 or 2.7 rad
      (tests/test_orbits_transverse.py); nothing else changes, and the controller's rollouts
      are bit for bit the same. New task fields ``reward="approach"`` / ``"swing"``, the
      default reward unchanged; then ``"swing_approach"`` / ``"upright_swing"``, then
      ``"upright_measured"`` (v1 only: its gate reads the held success's swing meter).
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "timestep": 0.002, "integrator": "RK4", "episode_time": 20.0}
    state_names = ("x1", "x2", "eps1", "eps2", "x1_dot", "x2_dot", "eps1_dot", "eps2_dot")
    action_names = ("force_x1", "force_x2")
    reference_controller = "spherical_pendulum_transverse"
    #: the bodies ``apply_wrench`` (and the push wrappers) may push; the first is the default
    disturbance_bodies = ("pendulum", "puck")
    metric_reductions = {"orbit_distance": "final", "amplitude": "final", "out_of_plane": "final", "phase": "final"}
    log_scale_metrics = ("orbit_distance", "out_of_plane")
    default_camera_config = {"distance": 5.0, "elevation": -15.0, "azimuth": 90.0, "lookat": np.array([0.0, 0.0, 0.5])}

    # ------------------------------------------------------------------ task
    def _action_bound(self) -> np.ndarray:
        return np.full(2, self.task.force_limit)

    def _initial_state(self) -> np.ndarray:
        task, rng = self.task, self.np_random
        return np.array([
            rng.uniform(-task.position_spread, task.position_spread),
            rng.uniform(-task.position_spread, task.position_spread),
            rng.uniform(-task.angle_spread, task.angle_spread),
            rng.uniform(-task.out_of_plane_spread, task.out_of_plane_spread),
            0.0,
            0.0,
            rng.uniform(-task.rate_spread, task.rate_spread),
            rng.uniform(-task.rate_spread, task.rate_spread),
        ])

    def _observation(self, state: np.ndarray) -> np.ndarray:
        return state.astype(OBSERVATION_DTYPE)  # np.asarray(state, dtype=np.float32), cheaper (a new array either way)

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        # OrbitTaskEnv._orbit_metrics' two, with the amplitude and out_of_plane computed by the phase's Deferred
        swing = Deferred(_swing_metrics, self.orbit, state)  # all three when read
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            "orbit_distance": self._orbit_distance(state),
            "phase": swing,
            "amplitude": swing,
            "out_of_plane": swing,
        })

    def _swing_angles(self, state: np.ndarray) -> list[float]:
        return [float(state[2])]

    def _shape_error(self, state: np.ndarray, angles: list[float]) -> float:
        return abs(float(state[3]))

    def _swing_amplitudes(self, state: np.ndarray) -> list[float]:
        return [self.orbit.amplitude_of(state[2], state[6])]  # ε₁, ε̇₁

    def _tilt_fraction(self, state: np.ndarray) -> float:
        eps1, eps2 = state.tolist()[2:4]
        a, b = abs(eps1), abs(eps2)
        return ((b if b > a else a) / self.task.max_tilt) ** 2  # the tilt max(|ε₁|, |ε₂|) (max's choice, without its call), rad

    def _failure(self, state: np.ndarray) -> str | None:
        x1, x2, eps1, eps2 = state.tolist()[:4]
        task = self.task
        # max(|a|, |b|) > limit as |a| > limit or |b| > limit: the same outcome for the finite states step hands it
        if abs(eps1) > task.max_tilt or abs(eps2) > task.max_tilt:  # the tilt
            return "pendulum fell"
        if abs(x1) > task.arena_half_size or abs(x2) > task.arena_half_size:
            return "puck left the arena"
        return None

    # ------------------------------------------------------------------ MuJoCo scene
    def _model_xml(self) -> str:
        p = self.params
        l = p.l
        bob_inertia = 0.4 * p.m * (BOB_RADIUS * l) ** 2
        puck_r, puck_h = _PUCK_RADIUS * l, _PUCK_HALF_HEIGHT * l
        puck_inertia = (p.M * (3 * puck_r**2 + 4 * puck_h**2) / 12, p.M * (3 * puck_r**2 + 4 * puck_h**2) / 12, p.M * puck_r**2 / 2)
        arena, force = self.task.arena_half_size, self.task.force_limit
        return self._mjcf_preamble("spherical_pendulum_on_puck", p.g, skybox=False) + f"""
  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
    <joint damping="0" armature="0" frictionloss="0"/>
  </default>
  <worldbody>
    <light pos="0 -1 6" dir="0 0.15 -1" directional="true" diffuse="0.5 0.5 0.5"/>
    <geom name="floor" type="plane" pos="{mjcf_vector((0, 0, -puck_h))}" size="{mjcf_vector((arena, arena, 0.1))}" material="grid"/>
    <body name="puck">
      <joint name="x1" type="slide" axis="1 0 0"/>
      <joint name="x2" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{p.M:.17g}" diaginertia="{mjcf_vector(puck_inertia)}"/>
      <geom name="puck" type="cylinder" size="{mjcf_vector((puck_r, puck_h))}" rgba="0.25 0.35 0.6 1"/>
      <body name="pendulum">
        <joint name="eps1" type="hinge" axis="0 1 0"/>
        <joint name="eps2" type="hinge" axis="-1 0 0"/>
        <inertial pos="{mjcf_vector((0, 0, l))}" mass="{p.m:.17g}" diaginertia="{mjcf_vector((bob_inertia,) * 3)}"/>
        <geom name="rod" type="capsule" fromto="{mjcf_vector((0, 0, 0, 0, 0, l))}" size="{_ROD_RADIUS * l:.17g}" rgba="0.3 0.3 0.3 1"/>
        <geom name="bob" type="sphere" pos="{mjcf_vector((0, 0, l))}" size="{BOB_RADIUS * l:.17g}" rgba="0.8 0.3 0.15 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force_x1" joint="x1" gear="1" ctrlrange="{-force:.17g} {force:.17g}"/>
    <motor name="force_x2" joint="x2" gear="1" ctrlrange="{-force:.17g} {force:.17g}"/>
  </actuator>
</mujoco>
"""

    def get_state(self) -> np.ndarray:
        return self._read_qpos_qvel()  # np.concatenate((qpos, qvel)), a new float64 array

    def set_state(self, state: np.ndarray) -> None:
        self.data.qpos[:] = state[:4]
        self.data.qvel[:] = state[4:]
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)


def _swing_metrics(orbit, state: np.ndarray) -> dict[str, float]:
    """The ``phase`` metric (``orbit_task.orbit_phase``), the ``amplitude`` metric,
    ``orbit.amplitude_of(ε₁, ε̇₁)`` (rad), and ``out_of_plane``, |ε₂| (rad)."""
    _, _, eps1, eps2, _, _, eps1_dot, _ = state.tolist()
    return {**orbit_phase(orbit, state), "amplitude": orbit.amplitude_of(eps1, eps1_dot), "out_of_plane": abs(eps2)}


__all__ = ["SphericalPendulumEnv", "BOB_RADIUS"]
