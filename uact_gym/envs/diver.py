"""``UAct/Diver-v0``, ``-v1``: the three-link diver of Gans' lecture 26, in free flight, in pymunk."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import pymunk

from uact_gym.envs.base import per_state
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs import pymunk_links as links
from uact_gym.envs.pymunk_base import PymunkEnv, chipmunk
from uact_gym.models import diver as model
from uact_gym.models._params import Bound, check_value
from uact_gym.models.diver import TASKS
from uact_gym.models.interface import ObservationLayout

#: joint-angle error (rad) at which the tracking reward falls to e⁻¹
TRACKING_SCALE = 0.1
#: entry-angle error (rad) at which the entry bonus falls to e⁻¹
ENTRY_SCALE = 0.1
#: share of the per-step reward given for low effort (the rest for the task)
EFFORT_WEIGHT = 0.1
#: pivot-joint separation (as a fraction of the shortest link) beyond which the constraint
#: solver has failed and the episode terminates
MAX_JOINT_SEPARATION = 0.05
_TRACKING_SCALE2 = TRACKING_SCALE**2
#: drawn radius of the links, as a fraction of the trunk length (drawing only: no mass)
_LINK_DRAW_RADIUS = 0.06
#: all links share this non-zero shape-filter group: they never collide with each other
_DIVER_GROUP = 1
_LINK_COLOURS = ((40, 90, 170), (200, 80, 40), (60, 150, 80))
#: the C getters get_state calls, bound once (no lookup on Chipmunk's library per step)
_get_position, _get_velocity = chipmunk.cpBodyGetPosition, chipmunk.cpBodyGetVelocity
_get_angle, _get_rate = chipmunk.cpBodyGetAngle, chipmunk.cpBodyGetAngularVelocity


def _gap_and_momentum(state: np.ndarray, lengths: tuple[float, ...], dynamics: model.ClosedFormDynamics
                      ) -> dict[str, float]:
    """The ``feet_hands_gap`` (m) and ``angular_momentum`` (about the centre of mass, kg·m²/s)
    metrics of ``state`` (``gap_at_half_time`` too, for the steps before t_f/2)."""
    gap = model.feet_hands_gap(state[:5].tolist(), lengths)
    return {"feet_hands_gap": gap, "gap_at_half_time": gap,
            "angular_momentum": dynamics.angular_momentum(state[:5], state[5:])}


class DiverEnv(PymunkEnv):
    """
    ## Description

    The three-link diver of J. Gans' *Advanced dynamics* lectures 25–26: legs (link 1),
    trunk (link 2) and arms (link 3), uniform slender rods joined by a hip and a shoulder
    joint, fly from take-off to water entry under gravity. Only the two joint torques act;
    the body's overall rotation is unactuated — the angular momentum about the centre of
    mass is fixed at take-off, and the diver turns faster or slower only by changing shape.
    The lecture's manoeuvre folds both joints from straight to 2π/3 and back over the
    flight time ``t_f``, so that midway the feet touch the hands, and the fold multiplies
    the spin rate (4.5× for equal links): with take-off spin Ω₀ = 2 rad/s and t_f = 1.5 s the
    body turns about one revolution.

    pymunk simulates three bodies (mass mᵢ, moment mᵢLᵢ²/12) joined by pivot joints, with
    no collision between the links (one shape-filter group); each joint torque is applied
    as equal and opposite body torques, re-applied every substep. The equations it
    simulates are those of ``uact_gym.models.diver`` (the tests check accelerations,
    conservation of angular momentum about the centre of mass and the ballistic centre of
    mass).

    Coordinates: y horizontal, z up; angles counter-clockwise. θ is the absolute angle of the
    trunk from the upward vertical; the joint angles are φ₁ = θ − θ₁ and φ₃ = θ₃ − θ
    (turning angles from feet to hands). Both positive bring the feet and the hands toward
    the trunk's side ``(−cos θ, −sin θ)`` (−y when upright), the way a positive spin θ̇ turns
    the head: a forward pike; φ₁ = φ₃ = 2π/3 closes an equilateral triangle (equal links).

    Task ``"profile"`` (default): follow the shape profile φ_d(t) = A sin²(π t / t_f) on both
    joints (amplitudes ``profile_amplitude``). Task ``"entry"``: reach the commanded entry
    angle θ(t_f) = ``entry_angle`` with a straight body at t_f (the observation still
    carries the default profile, as a hint only).

    ## Action Space

    | Num | Action                         | Min         | Max        | Unit |
    |-----|--------------------------------|-------------|------------|------|
    | 0   | hip torque τ₁ (acts on φ₁)      | -max_torque | max_torque | N·m  |
    | 1   | shoulder torque τ₃ (acts on φ₃) | -max_torque | max_torque | N·m  |

    ## Observation Space

    | Num | Observation                                   | Unit  |
    |-----|-----------------------------------------------|-------|
    | 0   | time since take-off t                         | s     |
    | 1   | trunk angle θ (unwrapped, from the vertical)  | rad   |
    | 2   | hip angle φ₁                                  | rad   |
    | 3   | shoulder angle φ₃                             | rad   |
    | 4   | θ̇                                             | rad/s |
    | 5   | φ̇₁                                            | rad/s |
    | 6   | φ̇₃                                            | rad/s |
    | 7   | reference φ_d,1(t)                            | rad   |
    | 8   | reference φ_d,3(t)                            | rad   |
    | 9   | reference φ̇_d,1(t)                            | rad/s |
    | 10  | reference φ̇_d,3(t)                            | rad/s |
    | 11  | (task ``"entry"`` only) commanded entry angle | rad   |

    By block (``env.observation_layout``, ``models.diver.observation_layout``): ``time``,
    ``theta``, ``joint_angles``, ``theta_dot``, ``joint_rates``, ``reference_angles``,
    ``reference_rates`` and (``"entry"``) ``entry_angle``. The clock's bound is ``t_f`` on the
    control grid (the time of the last step).

    The position and velocity of the centre of mass do not affect the task and are not
    observed. ``info["state"]`` is ``q, q̇`` with ``q = (y₂, z₂, θ, φ₁, φ₃)`` (link 2's
    centre in m, angles in rad; rates in m/s, rad/s).

    ## Rewards

    Per step, in [0, 1]: ``effort = 0.1 (1 − mean((τ/max_torque)²))`` plus, task
    ``"profile"``, ``tracking = 0.9 exp(−|φ − φ_d|² / 0.1²)``. Task ``"entry"``: at the last
    step only, ``entry = 0.9 N exp(−((θ − θ_entry)² + |φ|²) / 0.1²)`` with N the number of
    steps of the episode (so a perfect entry is worth as much as a whole flight of perfect
    tracking). The terms are in ``info["reward_terms"]``.

    ``info["metrics"]``: ``tracking_error`` (max |φᵢ − φ_d,i|, rad), ``total_rotation``
    (θ − θ(0), rad), ``feet_hands_gap`` (m), ``gap_at_half_time`` (the gap at the first step
    with t ≥ t_f/2, the current gap before), ``body_angle`` (θ, rad; its final value is the
    entry angle), ``entry_error`` (θ − θ_entry, rad), ``angular_momentum`` (about the centre
    of mass, kg·m²/s), ``joint_separation`` (largest pivot-joint drift, m).

    ## Starting State

    Straight (φ = 0) and vertical (θ = 0), spinning at θ̇ = ``takeoff_spin``, the centre of
    mass at the origin moving at ``takeoff_velocity`` (default: upward at g t_f / 2, so it is
    back at take-off height at t_f); θ, φ₁, φ₃, θ̇, φ̇₁, φ̇₃ each perturbed by
    U(±``reset_noise_scale``) (rad, rad/s).

    ## Episode End

    Truncated at t = ``episode_time`` (default t_f, the water entry). Terminated if a joint
    angle leaves ±``joint_limit`` (``info["failure"] = "joint limit"``), a pivot joint
    separates by more than 5 % of the shortest link (``"constraint failure"``), or the
    simulation diverges. ``info["is_success"]``: task ``"profile"``, max |φ − φ_d| so far
    < ``success_tracking`` (0.05 rad); task ``"entry"``, at the end |θ − θ_entry| <
    ``success_entry_angle`` (0.1 rad) and |φᵢ| < ``success_entry_limbs`` (0.1 rad). In v1
    (``success="held"``): ``"profile"``, |φᵢ − φ_d,i| < 0.15 rad held from take-off to the
    entry (``success_window`` = t_f on the control grid); ``"entry"``, at the entry step
    (t = t_f) |θ − θ_entry| < 3° and |φᵢ| < 0.15 rad (window 0: the entry instant). An
    episode cut before t_f (``episode_time`` < t_f) has no entry and never succeeds in v1.

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``task`` | ``"profile"`` | ``"profile"`` or ``"entry"`` |
    | ``t_f`` | 1.5 | flight time, s |
    | ``takeoff_spin`` | 2.0 | Ω₀ = θ̇(0), rad/s |
    | ``takeoff_velocity`` | ``None`` | centre-of-mass velocity at take-off (m/s, (y, z)); ``None``: (0, g t_f/2) |
    | ``profile_amplitude`` | (2π/3, 2π/3) | peak (A₁, A₃) of the shape profile, rad |
    | ``entry_angle`` | π | commanded θ(t_f) of task ``"entry"`` (π: head first, vertical), rad |
    | ``max_torque`` | 400.0 | torque bound, N·m (the reference peaks at ≈ 74 N·m for Ω₀ = 2, ≈ 376 N·m for Ω₀ = 4) |
    | ``joint_limit`` | 0.9π | |φᵢ| beyond which the episode terminates, rad |
    | ``reset_noise_scale`` | 0.02 | start spread, rad and rad/s |
    | ``success_tracking`` | 0.05 (v1: 0.15) | ``"profile"``: |φᵢ − φ_d,i| below this counts as tracked, rad |
    | ``success_entry_angle`` | 0.1 (v1: π/60, 3°) | ``"entry"``: |θ(t_f) − θ_entry| below this counts as on target, rad |
    | ``success_entry_limbs`` | 0.1 (v1: 0.15) | ``"entry"``: |φᵢ(t_f)| below this counts as straight, rad |
    | ``success``, ``success_window`` | ``"step"`` (v1: ``"held"``), ``None`` | success at the step, or the tolerance held for the last window (``None``: t_f for ``"profile"``, 0 for ``"entry"``) |
    | ``control_period`` | 0.01 | s |
    | ``substeps`` | 10 | pymunk steps per control period |
    | ``solver_iterations`` | 50 | pymunk constraint-solver iterations per step |
    | ``episode_time`` | ``None`` | s, in (0, t_f]; ``None``: t_f |
    | physical parameters | see ``models.diver.Params`` | ``L1, L2, L3, m1, m2, m3, g`` |

    ``gymnasium.make("UAct/Diver-v0", takeoff_spin=4.0, task="entry", entry_angle=3 * math.pi, m1=20.0)``

    The task settings (``task`` to ``success_window``) are the fields of
    ``models.diver.Task`` (``env.task``; ``task`` is its ``name``): a reset may change them
    for one episode with ``reset(options={"task": {...}})`` where the spaces stay the same
    (``takeoff_spin``, ``takeoff_velocity``, ``entry_angle``, ``joint_limit``,
    ``reset_noise_scale``, the success settings; not ``task``, ``t_f``, ``profile_amplitude``
    or ``max_torque``).

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task at water entry (``success="held"``,
      ``info["metrics"]["held_time"]``). ``"entry"``: at t_f the trunk within
      ``success_entry_angle`` = 3° of ``entry_angle`` and both joints within
      ``success_entry_limbs`` = 0.15 rad of straight (window 0: the state at entry is what
      the dive asks). ``"profile"``: both |φᵢ − φ_d,i| below ``success_tracking`` = 0.15 rad
      (8.6°, 7 % of the 2π/3 fold) at every step from take-off to entry (window t_f). Why:
      the computed torque tracks the nominal profile within 0.02 rad and, with ±10 % on
      ``L1..L3, m1..m3``, within 0.025 rad; 5 % action noise (σ = 20 N·m) shakes the joints
      by up to 0.12 rad over 40 seeds (median 0.06), which v0's 0.05 rad counted as a failure
      (it scored the reference 10 % over seeds 0–9, 30 % over 40) though the dive is
      visibly the lecture's. A fold to 90 % of the
      profile misses it by 0.2 rad and fails. On entry, the reference's entry-angle error is
      below 0.01 rad nominal and with ±10 % parameters and below 0.05 rad (2.8°) under noise
      over 40 seeds, its joints within 0.12 rad of straight (v0's 0.1 rad failed one of the
      40); doing nothing, the straight
      body's free spin (Ω₀ t_f = 3 rad) ends 0.10–0.17 rad short of the default π, which
      v0's 0.1 rad nearly counted (0.102 on one seed) and 3° never does. Random torques hit
      the joint limit (``"joint limit"``). Out of the default, the entry plan is open loop in
      the rotation: at Ω₀ = 4 rad/s towards 3π, ±10 % parameters make the nominal plan miss
      by up to 0.3 rad, a failure under either version (10 seeds: v0 30 %, v1 20 %).
      Measured over 10 seeds, the reference succeeds in every episode of both default tasks
      nominal, under 5 % action noise and with ±10 % parameters (v0: 100 %, 10 % and 100 % on
      ``"profile"``, 100 % on ``"entry"``); zero and random torques never. Observations,
      actions, rewards and episode ends are those of v0.
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "substeps": 10, "solver_iterations": 50}
    state_names = model.STATE_NAMES
    action_names = ("hip_torque", "shoulder_torque")
    reference_controller = "diver_computed_torque"
    #: the links ``apply_wrench`` (and the push wrappers) may push; the first is the default
    disturbance_bodies = ("trunk", "legs", "arms")
    metric_reductions = {
        "tracking_error": "max",
        "total_rotation": "final",
        "feet_hands_gap": "min",
        "gap_at_half_time": "final",
        "body_angle": "final",
        "entry_error": "final",
        "angular_momentum": "final",
        "joint_separation": "max",
    }
    log_scale_metrics = ("tracking_error", "joint_separation")
    view_extent = (-1.4, 1.4, -1.05, 1.05)

    #: the pymunk bodies (legs, trunk, arms), the hip and shoulder joints with their
    #: anchors, the link lengths and the closed-form dynamics of the metrics (``_build_space``)
    _bodies: Sequence[pymunk.Body] = ()
    _joints: Sequence[pymunk.PivotJoint] = ()
    _anchors: Sequence = ()
    _handles: tuple = ()  # links.body_handles(_bodies), for the C calls of every step
    _lengths: tuple[float, ...] = ()
    _dynamics: model.ClosedFormDynamics | None = None
    #: θ at the start, the largest tracking error so far and the gap at t_f/2 (per episode)
    _theta0 = 0.0
    _max_tracking_error = 0.0
    _gap_at_half_time: float | None = None

    # ------------------------------------------------------------------ task
    def _configure(self) -> None:
        self._reference_now: tuple = (None, (), ())  # (time, φ_d, φ̇_d) of the task's profile

    def _layout(self, task: model.Task) -> ObservationLayout:
        # the clock runs to the last step: t_f on the control grid
        return model.observation_layout(task, self.steps_for(task.t_f) * self.control_period)

    def _default_episode_time(self) -> float:
        return self.task.t_f  # the water entry

    def _checked_episode_time(self, episode_time: Any) -> float:
        return check_value("episode_time", episode_time, Bound(0.0, self.task.t_f, high_open=False))

    def longest_episode_time(self) -> float:
        return self.task.t_f

    def reference(self, time: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shape profile ``(φ_d, φ̇_d, φ̈_d)`` (rad, rad/s, rad/s²; each (2,)) at ``time``
        (default: now): the task's (``Task.reference``)."""
        return self.task.reference(self.time if time is None else time)

    def _action_bound(self) -> np.ndarray:
        return np.full(2, self.task.max_torque)

    def _initial_state(self) -> np.ndarray:
        p, task = self.params, self.task
        noise = self.np_random.uniform(-task.reset_noise_scale, task.reset_noise_scale, size=6)
        q = np.array([0.0, 0.0, noise[0], noise[1], noise[2]])
        qd = np.array([0.0, 0.0, task.takeoff_spin + noise[3], noise[4], noise[5]])
        velocity = np.array(task.takeoff_centre_velocity(p))
        # place and launch link 2 so that the system's centre of mass starts at the origin
        # with the take-off velocity (the centre of mass is affine in (y₂, z₂), (ẏ₂, ż₂))
        q[:2] -= model.centre_of_mass(q, p)
        qd[:2] += velocity - model.centre_of_mass_velocity(q, qd, p)
        return np.concatenate([q, qd])

    def _on_reset(self, options: Mapping[str, Any]) -> None:
        self._max_tracking_error = 0.0
        self._gap_at_half_time = None

    def _reference_values(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(φ_d, φ̇_d) now as floats (:meth:`reference`): the observation, reward, metrics and
        success all need them, so they are kept for the current time."""
        cached = self._reference_now
        if cached[0] != self.time:
            phi_d, phi_d_dot = self.task.shape_values(self.time)  # reference_values' floats
            cached = self._reference_now = (self.time, phi_d, phi_d_dot)
        return cached[1], cached[2]


    def _observation(self, state: np.ndarray) -> np.ndarray:
        phi_d, phi_d_dot = self._reference_values()
        x = state.tolist()
        obs = [self.time, *x[2:5], *x[7:10], *phi_d, *phi_d_dot]
        task = self.task
        if task.name == "entry":
            obs.append(task.entry_angle)
        return np.array(obs, dtype=np.float32)

    @per_state
    def _step_values(self, state: np.ndarray) -> tuple[float, float, float, float, float, float, float]:
        """``(φ₁ − φ_d,1, φ₃ − φ_d,3, tracking error, joint separation, θ, φ₁, φ₃)`` of this
        state (rad, rad, rad, m, rad, rad, rad), floats computed once: the failure test,
        reward, metrics and success all need them (the separation is the bodies', read with
        the state: per_state keeps it for this state array only)."""
        (d1, d3), _ = self._reference_values()
        theta, phi1, phi3 = state[2:5].tolist()
        e1, e3 = phi1 - d1, phi3 - d3
        return e1, e3, max(abs(e1), abs(e3)), links.anchor_separation(self._anchors), theta, phi1, phi3

    def _tracking_error(self, state: np.ndarray) -> float:
        """max |φᵢ − φ_d,i| now, rad."""
        return self._step_values(state)[2]

    def _at_end(self) -> bool:
        return self.time >= self.episode_time - 1e-9

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        task = self.task
        tau1, tau3 = action.tolist()
        max_torque = task.max_torque
        r1, r3 = tau1 / max_torque, tau3 / max_torque
        effort = EFFORT_WEIGHT * (1.0 - (r1 * r1 + r3 * r3) / 2.0)
        if task.name == "profile":
            e1, e3, _, _, _, _, _ = self._step_values(state)
            error2 = e1 * e1 + e3 * e3
            # numpy's exp, not math.exp: the two differ in the last bit now and then
            tracking = (1.0 - EFFORT_WEIGHT) * float(np.exp(-error2 / _TRACKING_SCALE2))
            # sum(terms.values()) is 0 + effort + tracking: effort + tracking, the same bits
            # (tracking ≥ +0.0, so a -0.0 effort cannot show; tests/test_fast_paths.py)
            return effort + tracking, {"effort": effort, "tracking": tracking}
        bonus = 0.0
        if self._at_end():
            steps = int(round(self.episode_time / self.control_period))
            miss2 = (state[2] - task.entry_angle) ** 2 / ENTRY_SCALE**2 + float(np.sum(state[3:5] ** 2)) / TRACKING_SCALE**2
            bonus = (1.0 - EFFORT_WEIGHT) * steps * float(np.exp(-miss2))
        terms = {"effort": effort, "entry": bonus}
        return float(sum(terms.values())), terms

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        later = Deferred(_gap_and_momentum, state, self._lengths, self._dynamics)  # when the metrics are read
        _, _, error, separation, theta, _, _ = self._step_values(state)
        self._max_tracking_error = max(self._max_tracking_error, error)
        gap = later
        task = self.task
        if self._gap_at_half_time is None and self.time >= task.t_f / 2.0 - 1e-9:
            self._gap_at_half_time = later.value("feet_hands_gap")  # kept: computed at this step
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            "tracking_error": error,
            "total_rotation": theta - self._theta0,
            "feet_hands_gap": gap,
            "gap_at_half_time": gap if self._gap_at_half_time is None else self._gap_at_half_time,
            "body_angle": theta,
            "entry_error": theta - task.entry_angle,
            "angular_momentum": later,
            "joint_separation": separation,
        })

    def _failure(self, state: np.ndarray) -> str | None:
        _, _, _, separation, _, phi1, phi3 = self._step_values(state)
        limit = self.task.joint_limit
        if abs(phi1) > limit or abs(phi3) > limit:
            return "joint limit"
        if separation > self._max_separation:
            return "constraint failure"
        return None

    def _is_success(self, state: np.ndarray) -> bool:
        task = self.task
        if task.name == "profile":
            # the base's _info runs _metrics first, which took this state's error into the max
            return self._max_tracking_error < task.success_tracking
        return self._at_end() and self._entered(state)

    def _entered(self, state: np.ndarray) -> bool:
        """Whether ``state`` is the commanded entry: θ within ``success_entry_angle`` of
        ``entry_angle`` and both joints within ``success_entry_limbs`` of straight."""
        task = self.task
        theta, phi1, phi3 = state[2:5].tolist()
        limbs = task.success_entry_limbs
        return abs(theta - task.entry_angle) < task.success_entry_angle and abs(phi1) < limbs and abs(phi3) < limbs

    def _entry_step(self) -> int:
        """The step of the water entry, t_f on the control grid."""
        return self.steps_for(self.task.t_f)

    def _task_held(self, state: np.ndarray) -> bool:
        # "profile": the shape within its tolerance now (held from take-off to entry);
        # "entry": the entry state, at the entry step only
        if self.task.name == "profile":
            return self._tracking_error(state) < self.task.success_tracking
        return self._steps >= self._entry_step() and self._entered(state)

    def _default_success_window(self) -> float:
        # "profile": the whole flight, take-off to entry; "entry": the instant of entry
        return self._entry_step() * self.control_period if self.task.name == "profile" else 0.0

    # ------------------------------------------------------------------ pymunk scene
    def _disturbance_target(self, name: str) -> pymunk.Body:
        return self._bodies[("legs", "trunk", "arms").index(name)]

    def _build_space(self, space: pymunk.Space) -> None:
        p = self.params
        space.gravity = (0.0, -p.g)
        radius = _LINK_DRAW_RADIUS * p.L2
        # each link's local +y axis runs from its foot-side end to its hand-side end, so
        # pymunk's (counter-clockwise) body angle is the link's absolute angle θᵢ
        self._bodies = [
            links.add_rod(space, mass, inertia, length, radius, colour, _DIVER_GROUP)
            for length, mass, inertia, colour in zip(p.lengths, p.masses, p.inertias, _LINK_COLOURS)
        ]
        legs, trunk, arms = self._bodies
        self._joints = [
            links.add_pivot(space, legs, trunk, (0.0, p.L1 / 2.0), (0.0, -p.L2 / 2.0)),  # hip
            links.add_pivot(space, trunk, arms, (0.0, p.L2 / 2.0), (0.0, -p.L3 / 2.0)),  # shoulder
        ]
        self._anchors = links.joint_anchors(self._joints)
        self._handles = links.body_handles(self._bodies)
        self._lengths = tuple(p.lengths.tolist())
        self._max_separation = MAX_JOINT_SEPARATION * min(self._lengths)  # the failure test's bound, m
        self._dynamics = model.ClosedFormDynamics(p)  # the metrics' angular momentum, in closed form

    def joint_separation(self) -> float:
        """Largest distance between the two anchors of a pivot joint (solver drift), m."""
        return links.joint_separation(self._joints)

    def system_centre_of_mass(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass position (m) and velocity (m/s) of the pymunk bodies themselves."""
        return links.centre_of_mass(self._bodies)

    def system_angular_momentum(self) -> float:
        """Angular momentum of the pymunk bodies about their centre of mass, kg·m²/s."""
        return links.angular_momentum(self._bodies)

    def get_state(self) -> np.ndarray:
        # the C getters pymunk's properties call, on the bodies' handles (no Vec2d built)
        legs, trunk, arms = self._handles
        position, velocity = _get_position(trunk), _get_velocity(trunk)
        angle, rate = _get_angle, _get_rate
        theta, theta_dot = angle(trunk), rate(trunk)
        return np.array([
            position.x, position.y, theta, theta - angle(legs), angle(arms) - theta,
            velocity.x, velocity.y, theta_dot, theta_dot - rate(legs), rate(arms) - theta_dot,
        ])

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        q, qd = state[:5], state[5:]
        p = self.params
        centres = model.link_centres(q, p)
        velocities, rates = model.link_velocities(q, qd, p)
        for body, r, v, angle, rate in zip(self._bodies, centres, velocities, model.link_angles(q), rates):
            links.set_rod_state(self.space, body, r, v, angle, rate)
        self._theta0 = float(q[2])

    def _hold(self, action: np.ndarray) -> list[tuple[Any, float]]:
        # once per control period (the action is held): each link's Chipmunk body and its
        # torque, the pairs of links.held_torques built without its call and zip
        legs, trunk, arms = self._handles
        legs_torque, trunk_torque, arms_torque = model.body_torque_values(*action.tolist())
        return [(legs, legs_torque), (trunk, trunk_torque), (arms, arms_torque)]

    _apply_forces = staticmethod(links.apply_held_torques)  # each link's torque, every substep

    def _view_centre(self) -> tuple[float, float]:
        if not self._bodies:
            return (0.0, 0.0)
        rc, _ = self.system_centre_of_mass()
        return (float(rc[0]), float(rc[1]))

    def _draw_extras(self, draw, to_pixels) -> None:
        if not self._bodies:
            return
        rc, _ = self.system_centre_of_mass()
        u, v = to_pixels(*rc)
        draw.ellipse([u - 3, v - 3, u + 3, v + 3], fill=(0, 0, 0))


__all__ = ["DiverEnv", "TASKS"]
