"""``UAct/2kPi-v0`` and ``-v1``: the 2kπ robot (Lenoir, Martin, Rouchon 1998) in MuJoCo — a three-joint
arm swings a Cardan pendulum from hanging to upright and holds it there."""

from __future__ import annotations

import functools
import math
from typing import Any, Mapping, NamedTuple

import mujoco
import numpy as np

from uact_gym.envs.base import OBSERVATION_DTYPE, per_state
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs.mujoco_base import MujocoSimEnv, mjcf_vector
from uact_gym.models import two_k_pi as model
from uact_gym.models._params import NONNEGATIVE, POSITIVE, check_value, check_vector, unknown_names_message
from uact_gym.models.two_k_pi import ACTUATIONS, ROD_AXIAL_INERTIA, TASKS  # noqa: F401  (the env's names for them)

#: reward weights: uprightness, S near O, low effort; they sum to 1, each term is in
#: [0, weight], so a step's reward lies in [0, 1]
UPRIGHT_WEIGHT = 0.6
POSITION_WEIGHT = 0.3
EFFORT_WEIGHT = 0.1
#: drawn radii, m (cosmetic: geoms carry no mass and never collide)
_ROD_RADIUS = 0.006
_TIP_RADIUS = 0.022
_LINK_RADIUS = 0.028


class _Kinematics(NamedTuple):
    """What the task needs of one state (floats): the state's entries, u, u̇ (world), S (m),
    |S − O| (m) and the tilt from upright, acos(u_z) (rad)."""

    x: list[float]  # read only, as the rest
    u: tuple[float, float, float]
    u_dot: tuple[float, float, float]
    S: tuple[float, float, float]
    s_distance: float
    tilt: float


#: ``_new_kinematics((x, u, u_dot, S, s_distance, tilt))`` is ``_Kinematics(x, u, u_dot, S, s_distance, tilt)``
_new_kinematics = functools.partial(tuple.__new__, _Kinematics)


class TwoKPiEnv(MujocoSimEnv):
    """
    ## Description

    The 2kπ robot of Y. Lenoir, P. Martin and P. Rouchon (*2kπ, the juggling robot*,
    CDC 1998): a manipulator with three actuated revolute joints — θ₁ base yaw, θ₂
    shoulder elevation (upper arm 0.32 m), θ₃ elbow (forearm 0.28 m) — carries at its end
    point S a pendulum on a two-axis Cardan joint (2 unactuated angles). The pendulum is a
    0.40 m rod with a tip mass whose oscillation centre H lies l_H = 0.35 m from S. The
    task is the paper's: swing the pendulum from hanging to upright — through the
    singularity where H is in free fall, which every swing-up must cross — and hold it
    there with S back at the reference point O.

    MuJoCo simulates the arm (links as uniform rods with explicit inertias; each drive's
    rotor inertia reflected through its gear as the joint's ``armature``; the arm's own
    weight balanced, ``gravcomp="1"``, as by the drives' gravity compensation) and the
    pendulum: one body carrying both Cardan hinges at S (MuJoCo composes a body's joints
    in order, the second axis turned by the first, which is exactly a Cardan joint with
    nothing between the two axes), with the one-dimensional rod's exact mass, centre and
    inertia. O is ``shoulder_offset`` in front of the shoulder at shoulder height; the
    swing happens in the vertical plane (x, z) through O. No geom collides.

    The default actuation is the robot's own low level: MuJoCo ``velocity`` servos whose
    gains kᵥ = M_jj/``speed_loop_time`` (M_jj the joint's diagonal of the mass matrix at the
    nominal pose, rotor inertia included: ``models.two_k_pi.speed_loop_gains(params)``) give
    each joint the 66 ms speed loop; the gains are the attribute ``speed_loop_gains``.
    ``actuation="torque"`` hands the agent the joint torques instead.

    ## Action Space

    | Num | Action (velocity actuation) | Min | Max | Unit |
    |-----|------------------------------|-----|-----|------|
    | 0–2 | set-points θ̇₁ˢᵖ, θ̇₂ˢᵖ, θ̇₃ˢᵖ | -max_joint_speed | max_joint_speed | rad/s |

    | Num | Action (torque actuation) | Min | Max | Unit |
    |-----|---------------------------|-----|-----|------|
    | 0–2 | joint torques τ₁, τ₂, τ₃   | -max_joint_torque | max_joint_torque | N·m |

    The servos' torque is limited to ±``max_joint_torque`` too.

    ## Observation Space

    | Num   | Block (``observation_layout``) | Observation                                  | Min  | Max | Unit  |
    |-------|--------------------------------|----------------------------------------------|------|-----|-------|
    | 0–2   | ``joint_angles``               | joint angles θ₁, θ₂, θ₃                      | -Inf | Inf | rad   |
    | 3–5   | ``joint_rates``                | joint rates θ̇₁, θ̇₂, θ̇₃                      | -Inf | Inf | rad/s |
    | 6–8   | ``pendulum_direction``         | pendulum direction u = SC/|SC| (world frame) | -1   | 1   | 1     |
    | 9–11  | ``pendulum_direction_rate``    | its rate u̇                                   | -Inf | Inf | 1/s   |
    | 12    | ``time``                       | time since the start of the episode          | 0    | Inf | s     |

    ``info["state"]`` is the exact generalized state ``[θ₁, θ₂, θ₃, α, β, θ̇₁, θ̇₂, θ̇₃, α̇, β̇]``
    (rad, rad/s), α the Cardan angle about the forearm's lateral axis and β the second;
    :func:`uact_gym.models.two_k_pi.cardan_direction` maps them to u.

    ## Rewards

    Per step, with k_target = +k (upright) — in the ``cycle`` task −k once the fall starts:

    ``0.6 (1 + u·k_target)/2 + 0.3 exp(−(|S − O|/position_scale)²) + 0.1 (1 − mean((a/a_max)²))``

    in [0, 1] (never worth ending early); the terms (``upright``, ``position``, ``effort``)
    are in ``info["reward_terms"]``. With ``reward="upright_gated"`` (the ``-v1`` ids) the
    position and effort terms are multiplied by the uprightness factor f = (1 + u·k_target)/2:

    ``f (0.6 + 0.3 exp(−(|S − O|/position_scale)²) + 0.1 (1 − mean((a/a_max)²)))``

    — 0 hanging, ≈ 1 upright at O; the terms are the three summands.

    ## Starting State

    The arm at rest with S at O (elbow up). ``swingup`` and ``cycle``: the pendulum hanging
    at rest, ``stabilize``: upright at rest; both Cardan angles perturbed by
    U(±``initial_tilt``).

    ## Episode End

    Terminated when a joint reaches its limit (``info["failure"] = "joint limit <name>"``), S
    leaves the ball of radius ``workspace_radius`` about O (``"left the workspace"``), the
    Cardan angle |β| reaches ``cardan_range`` where one is given (``"pendulum joint at its
    range"``; none on ``-v0`` and ``-v1``, whose simulation can reach the joint's gimbal lock
    at ±π/2 and blow up there) or the simulation diverges; truncated after ``episode_time``
    s. ``info["is_success"]``: the pendulum within ``success_tilt`` of its target direction
    and |S − O| < ``success_distance`` at that step; under ``success="held"`` (the ``-v1`` ids) that
    tolerance held without a break for the last ``success_window`` s (default 1 s; ``cycle``:
    0.5 s back hanging after the fall, and only if it held at every step of the upright hold's
    last second, ``upright_check``). ``info["metrics"]``: ``tilt`` (angle from upright,
    rad), ``s_distance`` (|S − O|, m), ``hold_tilt`` and ``hold_s_distance`` (the same while
    the task holds the pendulum upright, 0 otherwise), ``centre_error`` (|H − H^r| of the
    paper's reference, m), ``joint_speed`` (max |θ̇ᵢ|, rad/s).

    Reset options beyond ``params``/``state``: ``push = {"time": s, "force": (Fx, Fy, Fz) N,
    "duration": s}`` applies that force at the pendulum's centre of mass during the control
    periods that start in [time, time + duration) of the episode (through ``apply_wrench``);
    ``apply_wrench`` and ``apply_impulse`` push the pendulum at any step, adding to it.

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``task`` | ``"swingup"`` | ``"swingup"`` (hanging → upright, hold), ``"stabilize"`` (start near upright), ``"cycle"`` (rise, hold, fall) |
    | ``actuation`` | ``"velocity"`` | ``"velocity"``: joint speed set-points through the 66 ms servos; ``"torque"``: joint torques |
    | ``hold_time`` | 2.0 | ``cycle``: time held upright between rise and fall, s |
    | ``initial_tilt`` | 0.02 | spread of the initial Cardan angles, rad |
    | ``workspace_radius`` | 0.35 | |S − O| beyond which the episode fails, m (the reference reaches 0.226 m) |
    | ``position_scale`` | 0.1 | |S − O| giving a position reward of 0.3 e⁻¹, m |
    | ``reward`` | ``"v0"`` | ``"v0"`` or ``"upright_gated"`` (see Rewards) |
    | ``success_tilt``, ``success_distance`` | 0.1, 0.05 | success thresholds, rad, m |
    | ``cardan_range`` | ``None`` | |β| at which the episode fails, rad, in (0, π/2] (``None``: never; e.g. 1.396 = 80°, short of the gimbal lock at π/2) |
    | ``success``, ``success_window`` | ``"step"``, ``None`` | success at the step, or the tolerance held for the last window (``None``: 1 s; ``cycle`` 0.5 s) |
    | ``control_period`` | 0.004 | s (the robot's measurement period) |
    | ``timestep`` | 0.001 | MuJoCo step, s (RK4; halving it changes the swing-up's metrics by < 1e-8) |
    | ``integrator`` | ``"RK4"`` | MuJoCo's integrator: ``"RK4"``, ``"implicitfast"``, ``"implicit"`` or ``"Euler"`` |
    | ``episode_time`` | ``None`` | s; ``None``: 4 s (``swingup``, ``stabilize``), 2T + ``hold_time`` + 1.5 s (``cycle``) |
    | physical parameters | see ``models.two_k_pi.Params`` | arm lengths, masses, drive inertia, speed-loop time, limits, ``g`` … |

    ``gymnasium.make("UAct/2kPi-v0", task="cycle", actuation="torque", tip_mass=0.06)``

    The task settings (the rows from ``task`` to ``success_window``) are the fields of
    ``models.two_k_pi.Task`` (``env.task``; ``task`` is its ``name``): a reset may change them
    for one episode with ``reset(options={"task": {...}})`` (or ``{"task": "stabilize"}``),
    except ``actuation``, which defines the action space. Public attributes:
    ``speed_loop_gains`` (K, N·m·s/rad), ``schedule`` (the paper's reference for the task,
    ``models.two_k_pi.ReferenceSchedule``), ``hold_window`` ([start, end) of the upright
    hold, s), ``upright_check`` (``cycle``: [start, end) of the hold's last second, which
    ``success="held"`` checks, s; ``None`` otherwise), :meth:`start_state` and
    :meth:`target_direction`.

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v0, revised: an impulse (``apply_impulse``, ``RandomPushes``) during an active ``push``
      reset option adds to the push instead of cancelling it.
    * v0, revised: the task settings are a ``models.two_k_pi.Task`` (``env.task``; the task's
      variant is ``env.task.name``, where ``env.task`` used to be that string) and a reset may
      change them for one episode; the servo gains are a closed form of the Params
      (``models.two_k_pi.speed_loop_gains``), so the constructor builds no simulator. With the
      default Params the same episodes bit for bit; with others the gains may differ from
      MuJoCo's mass matrix in the last bit, and the episodes by as little.
    * v1: two changes; observations, actions, dynamics and episode ends are those of v0.
      (1) ``info["is_success"]`` is the task held (``success="held"``): the pendulum within
      ``success_tilt`` = 0.05 rad (2.9°) of upright and the end point within
      ``success_distance`` = 5 cm of O, without a break for the last 1 s (``stabilize`` the
      same; ``cycle``: that tolerance at every step of the upright hold's last 1 s, then back
      hanging within 0.05 rad with |S − O| < 5 cm for the last 0.5 s of the 1.5 s rest;
      ``info["metrics"]["held_time"]`` says for how long). Why: 0.05 rad is upright by eye
      and well inside the pendulum's capture range, 5 cm is a seventh of the 0.35 m
      workspace (the swing itself takes S 0.23 m away). Measured over 10 seeds, the flatness
      controller reaches over its last 1 s a tilt of 0.0003 rad and |S − O| = 2.8 mm
      nominal; under 5 % action noise (0.6 rad/s on the speed set-points every 4 ms) up to
      0.028 rad and 3.6 cm (hence not 2° and 2 cm); with ±10 % on ``tip_mass, rod_mass, g,
      drive_inertia, speed_loop_time, upper_arm_mass, forearm_mass`` (the controller
      nominal) up to 0.011 rad and 1.6 cm — except the cycle's rest, where S is still
      returning after a fall timed by the nominal model (over 20 such episodes up to 8 cm over
      the rest's last 1 s, 3.4 cm over its last 0.5 s: hence its 0.5 s window). It passes
      every task in each of the 10 episodes under each of the three (as under v0's last-step
      criterion); zero or random actions (the pendulum hangs or tumbles, 180° from upright)
      and the printed law's position sign (S drifts out of the workspace) never do. In the
      cycle the upright check is what v0 lacked: a policy that never swings up, or drops the
      pendulum early, ends hanging at O too.
      (2) ``reward="upright_gated"``: v0 paid 0.38 per step for hanging still (its
      position and effort terms), while trying risked the termination that ends all reward, so a
      learner's optimum was to hang (PPO 1M and SAC 200k steps stayed hanging). Now the
      uprightness factor multiplies the position and effort terms: hanging still earns 0,
      every reward is in [0, 1] (ending early never pays), and upright at O with little
      effort earns ≈ 1 per step. Episode returns (swingup, 1000 steps; v1 / v0): the
      flatness controller 787 / 817, zero actions 0.0 / 379, turning the base until S leaves
      the workspace (68 steps) 2.5 / 15.6, random actions 10 / 59, the printed position sign
      (upright, then drifts out at 3.7 s) 615 / 646; ``cycle``: 1112 / 1169 against 634 /
      946 for zero actions (which hang when the target is hanging); ``stabilize``: 999.5
      against 682 for zero actions (the pendulum falls and swings).
    * v2: v1 with one more episode end: ``cardan_range`` = 80° (1.396 rad), i.e. terminated
      with ``"pendulum joint at its range"`` when the Cardan angle |β| reaches it. Why: at
      β = ±90° the rod lies along the α axis, whose only inertia is then the rod's axial
      1e-9 kg·m² (gimbal lock; the mass matrix's smallest eigenvalue 1.0e-2 at β = 0, 3.3e-4
      at 80°), and the RK4 step blows up within a control period. Off-policy learners on v1
      found it: joint rates of 250–1e7 rad/s handed out as observations, each SAC or TD3
      critic diverging after the first such sample in its replay buffer. The flatness
      controller keeps |β| ≤ 1.1° and scores as on v1; observations, actions, rewards and
      success are v1's.
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.004, "timestep": 0.001}
    state_names = ("theta1", "theta2", "theta3", "alpha", "beta",
                   "theta1_dot", "theta2_dot", "theta3_dot", "alpha_dot", "beta_dot")
    action_names = ("joint1", "joint2", "joint3")
    reference_controller = "two_k_pi_flatness_tracking"
    metric_reductions = {"tilt": "final", "s_distance": "final", "hold_tilt": "max", "hold_s_distance": "max",
                         "centre_error": "max", "joint_speed": "max"}
    log_scale_metrics = ("hold_tilt",)
    #: the body ``apply_wrench`` (and the push wrappers) act on
    disturbance_bodies = ("pendulum",)
    #: the tabulated reference is a cache, rebuilt on first use: a copy leaves it behind (it
    #: costs 10x more to copy than to rebuild)
    _transient_attributes = MujocoSimEnv._transient_attributes + ("_centre_table",)
    _centre_table: tuple[model.ReferenceSchedule, list[tuple[float, float, float]]] | None = None
    #: the reset option's push, checked (``None``: none this episode)
    _push: Mapping[str, Any] | None = None

    _ARM_JOINTS = ("yaw", "shoulder", "elbow")
    _CARDAN_JOINTS = ("cardan_alpha", "cardan_beta")

    # ------------------------------------------------------------------ task
    def _configure(self) -> None:
        """The task's reference, its phases and the servos' gains under ``self.task`` and
        ``self.params``."""
        task, params = self.task, self.params
        #: the paper's reference for the task (``models.two_k_pi.ReferenceSchedule``)
        self.schedule = task.schedule(params)
        #: [start, end) of the phase where the pendulum is held upright, s
        self.hold_window = task.hold_window(self.schedule.swing.T)
        #: time from which the target direction is −k: the hold's end (``cycle``; inf otherwise), s
        self.fall_start = self.hold_window[1]
        #: the velocity servos' gains K (3,), N·m·s/rad: M_jj/``speed_loop_time``
        self.speed_loop_gains = model.speed_loop_gains(params)
        self._l_H = params.l_H
        #: the action space's upper bounds as floats (float32 values: the effort term's scale)
        self._action_high = tuple(self._action_bound().astype(np.float32).tolist())
        self._joint_ranges = [tuple(limits) for limits in params.joint_ranges.tolist()]
        #: ``cycle`` under ``success="held"``: [start, end) of the upright hold's checked stretch, s
        self.upright_check = task.upright_check(self.schedule.swing.T) if task.name == "cycle" else None
        if task.success == "held" and task.name == "cycle" and task.hold_time < self.control_period:
            raise ValueError(f"parameter 'hold_time' = {task.hold_time:g} s is shorter than a control period "
                             f"({self.control_period:g} s): success='held' checks the cycle's upright hold, "
                             "which needs at least one step")

    def _default_success_window(self) -> float:
        """1 s (swingup, stabilize), 0.5 s (cycle's rest after the fall): ``Task.default_success_window``."""
        return self.task.default_success_window()

    def _default_episode_time(self) -> float:
        """4 s (swingup, stabilize), 2T + hold_time + 1.5 s (cycle): ``Task.default_episode_time``."""
        return self.task.default_episode_time(self.params)

    def target_direction(self, time: float | None = None) -> np.ndarray:
        """The task's target pendulum direction at ``time`` (default now): ±k."""
        return np.array([0.0, 0.0, self._target_sign(time)])

    def _target_sign(self, time: float | None = None) -> float:
        """k·(target direction) at ``time`` (default now): +1 (upright) or −1."""
        time = self.time if time is None else time
        return -1.0 if time >= self.fall_start else 1.0

    def _centre_rows(self) -> list[tuple[float, float, float]]:
        """H^r on the control grid, m: row k at time k·control_period (the env's times), over
        the episode; tabulated once per schedule (see :func:`_centre_at`)."""
        table = self._centre_table
        if table is None or table[0] is not self.schedule:
            dt = self.control_period
            horizon = self.episode_time if math.isfinite(self.episode_time) else self._default_episode_time()
            n = int(math.ceil(horizon / dt)) + 2
            table = self._centre_table = (self.schedule, [tuple(h) for h in self.schedule.on_grid(dt, n).H.tolist()])
        return table[1]

    def _reset_option_names(self) -> tuple[str, ...]:
        return super()._reset_option_names() + ("push",)

    def _on_reset(self, options: Mapping[str, Any]) -> None:
        push = options.get("push")
        if push is not None:
            if not isinstance(push, Mapping):
                raise ValueError(f"reset option 'push' must be a mapping with 'time', 'force', 'duration', got {push!r}")
            unknown = set(push) - {"time", "force", "duration"}
            if unknown:
                raise ValueError(unknown_names_message("key(s) of reset option 'push'", unknown, ("time", "force", "duration")))
            force = np.array(check_vector("push force", push.get("force", (0.0, 0.0, 0.0)), 3))
            push = {"time": check_value("push time", push.get("time", 0.0), NONNEGATIVE),
                    "duration": check_value("push duration", push.get("duration", self.control_period), POSITIVE),
                    "force": force}
        self._push = push
        # the cycle's upright hold under success="held": steps checked so far, all within the tolerance
        self._upright_steps, self._upright_ok = 0, True

    def _action_bound(self) -> np.ndarray:
        p = self.params
        bound = p.max_joint_speed if self.task.actuation == "velocity" else p.max_joint_torque
        return np.full(3, bound)

    def fixed_params(self) -> tuple[str, ...]:
        # the action bound (and the servos' or motors' ctrlrange, and the effort reward's scale)
        return ("max_joint_speed",) if self.task.actuation == "velocity" else ("max_joint_torque",)

    def _check_params(self, params: model.Params) -> None:
        # MuJoCo's bodies are rigid: principal inertias obey A + B >= C. The pendulum's are
        # (I_C, I_C, ROD_AXIAL_INERTIA), so I_C must be at least half the rod's axial inertia;
        # I_C -> 0 as rod_mass -> 0 (a point tip on a massless rod has no inertia about its
        # centre of mass), which MuJoCo refuses to compile
        if 2.0 * params.I_C < ROD_AXIAL_INERTIA:
            raise ValueError(
                f"parameter 'rod_mass' = {params.rod_mass:g} is too small for a rigid pendulum in MuJoCo: its "
                f"inertia about its centre of mass I_C = {params.I_C:.3g} kg·m² must be at least half the rod's "
                f"axial inertia {ROD_AXIAL_INERTIA:g} kg·m² (rod_mass of order 1e-8 kg or more with the default tip)")

    def _initial_state(self) -> np.ndarray:
        p = self.params
        q = p.nominal_arm_angles
        up = self.task.name == "stabilize"
        alpha0 = math.pi if up else 0.0
        spread = self.task.initial_tilt
        tilt = self.np_random.uniform(-spread, spread, size=2)
        state = np.zeros(len(self.state_names))
        state[:3] = q
        state[3] = alpha0 + tilt[0]
        state[4] = tilt[1]
        return state

    def start_state(self, tilt_in_plane: float = 0.0, tilt_out_of_plane: float = 0.0, upright: bool = False) -> np.ndarray:
        """A start state (ordered as ``state_names``): arm at rest with S at O, pendulum at rest
        hanging (or ``upright``), turned by ``tilt_in_plane`` about the lateral axis and
        ``tilt_out_of_plane`` out of the swing plane (rad); pass it as ``reset(options={"state": ...})``."""
        state = np.zeros(len(self.state_names))
        state[:3] = self.params.nominal_arm_angles
        state[3] = (math.pi if upright else 0.0) + tilt_in_plane
        state[4] = tilt_out_of_plane
        return state

    # ------------------------------------------------------------------ state -> quantities
    def pendulum_direction(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u, u̇) in the world frame for a generalized ``state``."""
        return model.cardan_direction_rate(state[0:3], state[5:8], state[3], state[4], state[8], state[9], self.params)

    @per_state
    def _kinematics(self, state: np.ndarray) -> _Kinematics:
        # the observation, reward, metrics, failure and success all need these of one state
        x = state.tolist()
        u, u_dot, S = model.state_kinematics(x, self.params)  # cardan_kinematics' u, u̇ and arm_forward's S
        uz = u[2]  # in [-1, 1] as a product of a cosine and a cosine; clamped where it is not
        tilt = math.acos(uz if -1.0 <= uz <= 1.0 else max(-1.0, min(1.0, uz)))
        S0, S1, S2 = S
        # |S| in IEEE double arithmetic, the same bits on every machine (np.linalg.norm's dot runs
        # the BLAS kernel of the CPU at hand: equal to this here, a few ulp from it at most); the
        # tuple made by tuple.__new__ (C) without NamedTuple's Python __new__
        return _new_kinematics((x, u, u_dot, S, math.sqrt(S0 * S0 + S1 * S1 + S2 * S2), tilt))

    def _observation(self, state: np.ndarray) -> np.ndarray:
        kin = self._kinematics(state)
        x, (u0, u1, u2), (d0, d1, d2) = kin.x, kin.u, kin.u_dot  # the joint angles are x[0:3], their rates x[5:8]
        return np.array((x[0], x[1], x[2], x[5], x[6], x[7], u0, u1, u2, d0, d1, d2, self.time), dtype=OBSERVATION_DTYPE)

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        kin = self._kinematics(state)
        (a1, a2, a3), (b1, b2, b3) = action.tolist(), self._action_high
        r1, r2, r3 = a1 / b1, a2 / b2, a3 / b3
        if self.task.reward == "upright_gated":
            upright = 0.5 * (1.0 + self._target_sign() * kin.u[2])
            terms = {
                "upright": UPRIGHT_WEIGHT * upright,
                "position": POSITION_WEIGHT * upright * math.exp(-((kin.s_distance / self.task.position_scale) ** 2)),
                "effort": EFFORT_WEIGHT * upright * (1.0 - (r1 * r1 + r2 * r2 + r3 * r3) / 3.0),
            }
        else:
            terms = {
                "upright": UPRIGHT_WEIGHT * 0.5 * (1.0 + self._target_sign() * kin.u[2]),
                "position": POSITION_WEIGHT * math.exp(-((kin.s_distance / self.task.position_scale) ** 2)),
                "effort": EFFORT_WEIGHT * (1.0 - (r1 * r1 + r2 * r2 + r3 * r3) / 3.0),
            }
        # sum(terms.values()) is 0 + upright + position + effort: upright >= +0.0 (|u_z| <= 1),
        # so the same bits without the 0 (tests/test_fast_paths.py)
        return terms["upright"] + terms["position"] + terms["effort"], terms

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        kin = self._kinematics(state)
        # the four others computed when read (_later_metrics; H^r looked up then too)
        later = Deferred(_later_metrics, kin, self.hold_window, self._l_H, self._centre_rows(), self.schedule,
                         self.time, self.control_period)
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            "tilt": kin.tilt,
            "s_distance": kin.s_distance,
            "hold_tilt": later,
            "hold_s_distance": later,
            "centre_error": later,
            "joint_speed": later,
        })

    def _failure(self, state: np.ndarray) -> str | None:
        kin = self._kinematics(state)
        yaw, shoulder, elbow = kin.x[0:3]
        (yaw_low, yaw_high), (shoulder_low, shoulder_high), (elbow_low, elbow_high) = self._joint_ranges
        if not (yaw_low < yaw < yaw_high and shoulder_low < shoulder < shoulder_high and elbow_low < elbow < elbow_high):
            for angle, (low, high), name in zip((yaw, shoulder, elbow), self._joint_ranges, self._ARM_JOINTS):
                if not low < angle < high:  # the first joint out of its range names the failure
                    return f"joint limit {name}"
        if kin.s_distance > self.task.workspace_radius:
            return "left the workspace"
        cardan_range = self.task.cardan_range
        if cardan_range is not None and abs(kin.x[4]) >= cardan_range:
            return "pendulum joint at its range"
        return None

    def _on_target(self, state: np.ndarray) -> bool:
        """The pendulum within ``success_tilt`` of its target direction and |S − O| <
        ``success_distance`` now (``Task.on_target``)."""
        kin = self._kinematics(state)
        sign = self._target_sign()
        # the angle to ±k: acos(u·(±k)); toward +k that is the tilt (1.0 * u_z is u_z)
        angle = kin.tilt if sign == 1.0 else math.acos(max(-1.0, min(1.0, sign * kin.u[2])))
        return self.task.on_target(angle, kin.s_distance)

    #: ``success="step"``: on target now (the on-target test itself, without a call of its own per step)
    _is_success = _on_target

    def _task_held(self, state: np.ndarray) -> bool:
        # swingup, stabilize: on target (upright at O). cycle: back on target (hanging at O)
        # after the fall, provided the upright hold's last second was on target at every step
        on_target = self._on_target(state)
        if self.upright_check is None:
            return on_target
        start, end = self.upright_check
        if self.time >= end:  # as _target_sign: the fall has started
            return on_target and self._upright_steps > 0 and self._upright_ok
        if self.time + 1e-9 >= start:
            self._upright_steps += 1
            self._upright_ok = self._upright_ok and on_target
        return False

    # ------------------------------------------------------------------ MuJoCo model
    @property
    def default_camera_config(self) -> dict[str, Any]:  # type: ignore[override]
        return {"distance": 1.75, "elevation": -6.0, "azimuth": 90.0, "lookat": np.array([-0.06, 0.0, 0.02])}

    def _model_xml(self) -> str:
        p = self.params
        L2, L3, L = p.upper_arm_length, p.forearm_length, p.rod_length
        q0 = p.nominal_arm_angles
        pitch0 = float(q0[1] + q0[2])
        ranges = p.joint_ranges
        floor = -p.shoulder_height

        base_h = p.shoulder_height
        if self.task.actuation == "velocity":
            actuators = "\n".join(
                f'    <velocity name="{j}" joint="{j}" kv="1" ctrlrange="{-p.max_joint_speed:.17g} {p.max_joint_speed:.17g}" '
                f'forcerange="{-p.max_joint_torque:.17g} {p.max_joint_torque:.17g}"/>' for j in self._ARM_JOINTS)
        else:
            actuators = "\n".join(
                f'    <motor name="{j}" joint="{j}" gear="1" ctrlrange="{-p.max_joint_torque:.17g} {p.max_joint_torque:.17g}"/>'
                for j in self._ARM_JOINTS)
        return self._mjcf_preamble("two_k_pi", p.g, extra_assets=(
            '    <material name="arm" rgba="0.25 0.32 0.45 1"/>\n'
            '    <material name="joint" rgba="0.12 0.12 0.14 1"/>\n'
            '    <material name="rod" rgba="0.9 0.55 0.12 1"/>\n'
            '    <material name="tip" rgba="0.8 0.15 0.12 1"/>\n')) + f"""
  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
    <joint damping="0" frictionloss="0"/>
  </default>
  <worldbody>
    <light pos="0.3 -1.2 2.0" dir="-0.15 0.5 -1" directional="true" diffuse="0.5 0.5 0.5"/>
    <geom name="floor" type="plane" pos="{mjcf_vector((0, 0, floor))}" size="2 2 0.1" material="grid"/>
    <site name="O" pos="0 0 0" size="0.012" rgba="0.1 0.7 0.2 0.8"/>
    <body name="base" pos="{mjcf_vector((-p.shoulder_offset, 0, 0))}" gravcomp="1">
      <joint name="yaw" type="hinge" axis="0 0 1" range="{mjcf_vector(ranges[0])}" armature="{p.drive_inertia:.17g}"/>
      <inertial pos="{mjcf_vector((0, 0, -base_h / 2))}" mass="{p.base_mass:.17g}" diaginertia="{mjcf_vector(model.base_inertia(p))}"/>
      <geom name="base" type="cylinder" fromto="{mjcf_vector((0, 0, floor, 0, 0, -0.04))}" size="{p.base_radius:.17g}" material="arm"/>
      <geom name="shoulder" type="sphere" size="0.042" material="joint"/>
      <body name="upper_arm" gravcomp="1">
        <joint name="shoulder" type="hinge" axis="0 -1 0" range="{mjcf_vector(ranges[1])}" armature="{p.drive_inertia:.17g}"/>
        <inertial pos="{mjcf_vector((L2 / 2, 0, 0))}" mass="{p.upper_arm_mass:.17g}" diaginertia="{mjcf_vector(model.link_inertia(p.upper_arm_mass, L2))}"/>
        <geom name="upper_arm" type="capsule" fromto="{mjcf_vector((0, 0, 0, L2, 0, 0))}" size="{_LINK_RADIUS}" material="arm"/>
        <body name="forearm" pos="{mjcf_vector((L2, 0, 0))}" gravcomp="1">
          <joint name="elbow" type="hinge" axis="0 -1 0" range="{mjcf_vector(ranges[2])}" armature="{p.drive_inertia:.17g}"/>
          <inertial pos="{mjcf_vector((L3 / 2, 0, 0))}" mass="{p.forearm_mass:.17g}" diaginertia="{mjcf_vector(model.link_inertia(p.forearm_mass, L3))}"/>
          <geom name="elbow" type="sphere" size="0.034" material="joint"/>
          <geom name="forearm" type="capsule" fromto="{mjcf_vector((0, 0, 0, L3, 0, 0))}" size="{0.8 * _LINK_RADIUS}" material="arm"/>
          <body name="pendulum" pos="{mjcf_vector((L3, 0, 0))}" axisangle="{mjcf_vector((0, 1, 0, pitch0))}">
            <joint name="cardan_alpha" type="hinge" axis="0 1 0"/>
            <joint name="cardan_beta" type="hinge" axis="1 0 0"/>
            <inertial pos="{mjcf_vector((0, 0, -p.l_C))}" mass="{p.pendulum_mass:.17g}" diaginertia="{mjcf_vector((p.I_C, p.I_C, ROD_AXIAL_INERTIA))}"/>
            <geom name="cardan" type="sphere" size="0.016" material="joint"/>
            <geom name="rod" type="capsule" fromto="{mjcf_vector((0, 0, 0, 0, 0, -L))}" size="{_ROD_RADIUS}" material="rod"/>
            <geom name="tip" type="sphere" pos="{mjcf_vector((0, 0, -L))}" size="{_TIP_RADIUS}" material="tip"/>
            <site name="S" pos="0 0 0" size="0.005"/>
            <site name="H" pos="{mjcf_vector((0, 0, -p.l_H))}" size="0.009" rgba="0.2 0.5 0.95 1"/>
            <site name="tip" pos="{mjcf_vector((0, 0, -L))}" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
{actuators}
  </actuator>
</mujoco>
"""

    def _on_model_built(self) -> None:
        m = self.model
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)  # a NaN state must stay NaN
        self._qpos = np.array([m.jnt_qposadr[m.joint(n).id] for n in self._ARM_JOINTS + self._CARDAN_JOINTS])
        self._qvel = np.array([m.jnt_dofadr[m.joint(n).id] for n in self._ARM_JOINTS + self._CARDAN_JOINTS])
        if self._qpos.tolist() != list(range(m.nq)) or self._qvel.tolist() != list(range(m.nv)):
            raise RuntimeError("the 2kPi model's joints must be its whole qpos and qvel, in the state's order")
        if self.task.actuation == "velocity":  # the servos: torque K (set-point − rate)
            for i, name in enumerate(self._ARM_JOINTS):
                a = m.actuator(name).id
                m.actuator_gainprm[a, 0] = self.speed_loop_gains[i]
                m.actuator_biasprm[a, 2] = -self.speed_loop_gains[i]

    def get_state(self) -> np.ndarray:
        return self._read_qpos_qvel()  # np.concatenate((qpos, qvel)): the joints are qpos, qvel in order

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qpos] = state[:5]
        d.qvel[self._qvel] = state[5:]
        if np.all(np.isfinite(state)):
            mujoco.mj_forward(m, d)

    def _advance(self, action: np.ndarray) -> None:
        push = self._push
        if push is not None:
            periods = self._push_periods(push)
            if periods:
                self.apply_wrench(push["force"], duration=periods * self.control_period)
        MujocoSimEnv._advance(self, action)  # as super()._advance, without the super object per step

    def _push_periods(self, push: Mapping[str, Any]) -> int:
        """The reset option's push, in whole control periods: on the first step that starts
        in [time, time + duration), the number of steps that do (0 on every other step)."""
        start, end = push["time"] - 1e-9, push["time"] + push["duration"] - 1e-9
        k, dt = self._steps, self.control_period
        if not start <= k * dt < end or (k > 0 and start <= (k - 1) * dt):
            return 0
        last = max(k, math.ceil(end / dt) - 1)  # the last step that starts before the end
        while (last + 1) * dt < end:
            last += 1
        while last * dt >= end:
            last -= 1
        return last - k + 1


def _centre_at(rows: list[tuple[float, float, float]], schedule: model.ReferenceSchedule, time: float,
               dt: float) -> tuple[float, float, float]:
    """H^r at ``time`` (s), m: ``rows[k]`` of the table on the control grid of step ``dt``
    (``TwoKPiEnv._centre_rows``) at ``time`` = k·dt, else the schedule evaluated directly
    (off the grid or beyond the table)."""
    k = int(round(time / dt))
    if 0 <= k < len(rows) and k * dt == time:
        return rows[k]
    return tuple(schedule.evaluate(np.array([time])).H[0].tolist())


def _later_metrics(kin: _Kinematics, hold_window: tuple[float, float], l_H: float, rows: list[tuple[float, float, float]],
                   schedule: model.ReferenceSchedule, time: float, dt: float) -> dict[str, float]:
    """The metrics ``hold_tilt`` and ``hold_s_distance`` (the tilt, rad, and |S − O|, m, while
    ``time`` is in the upright hold's ``hold_window``, else 0), ``joint_speed`` (max |θ̇ᵢ|,
    rad/s) and ``centre_error`` (:func:`_centre_error`) of a step's kinematics ``kin``."""
    holding = hold_window[0] <= time + 1e-9 < hold_window[1]
    w1, w2, w3 = kin.x[5:8]
    return {"hold_tilt": kin.tilt if holding else 0.0, "hold_s_distance": kin.s_distance if holding else 0.0,
            "joint_speed": max(abs(w1), abs(w2), abs(w3)), **_centre_error(kin.S, kin.u, l_H, rows, schedule, time, dt)}


def _centre_error(S: tuple[float, ...], u: tuple[float, ...], l_H: float, rows: list[tuple[float, float, float]],
                  schedule: model.ReferenceSchedule, time: float, dt: float) -> dict[str, float]:
    """The ``centre_error`` metric ‖H − H^r‖ (m) at ``time``, H = S + l_H u (``S``, ``u``: the
    step's kinematics, floats), H^r by :func:`_centre_at`, the norm as np.linalg.norm's (a BLAS dot)."""
    H_ref = _centre_at(rows, schedule, time, dt)
    error = np.array([s + l_H * c - h for s, c, h in zip(S, u, H_ref)])
    return {"centre_error": math.sqrt(error.dot(error))}


__all__ = ["TwoKPiEnv", "TASKS", "ACTUATIONS"]
