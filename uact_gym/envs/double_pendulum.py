"""``UAct/DoublePendulum-v0``, ``-v1``: the planar inverted double pendulum of Gans' lecture 26, in pymunk."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pymunk

from uact_gym.envs import pymunk_links as links
from uact_gym.envs.base import per_state
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs.pymunk_base import PymunkEnv, chipmunk
from uact_gym.models import double_pendulum as model
from uact_gym.models.double_pendulum import DEPRECATED_TASKS, TASKS

#: angle error (rad) at which the tracking reward falls to e⁻¹
TRACKING_SCALE = 0.1
#: share of the per-step reward given for low effort
EFFORT_WEIGHT = 0.1
#: pivot separation (fraction of the shorter link) beyond which the solver has failed
MAX_JOINT_SEPARATION = 0.05
_TRACKING_SCALE2 = TRACKING_SCALE**2
_LINK_DRAW_RADIUS = 0.03  # fraction of l1, drawing only
_PENDULUM_GROUP = 1
_LINK_COLOURS = ((40, 90, 170), (200, 80, 40))


class DoublePendulumEnv(PymunkEnv):
    """
    ## Description

    The planar inverted double pendulum of J. Gans' *Advanced dynamics* lecture 26: two
    uniform slender rods, link 1 pinned to a fixed base, link 2 pinned to its top, with a
    torque at each joint. The lecture's example of feedback linearization (computed torque):
    stabilize the upright (``task="stabilize"``), or make the two links follow sinusoids out
    of phase (``task="track"``: θ_d = A sin(Ω t + ψ), ψ = (0, π) by default).

    pymunk simulates the two bodies (mass mᵢ, moment mᵢlᵢ²/12) joined to the ground and to
    each other by stiff pivot joints, without collision between the links; each joint torque
    acts equal and opposite on the two bodies it joins. The equations are those of
    ``uact_gym.models.double_pendulum`` (the tests check accelerations, rollouts and energy).

    ## Action Space

    | Num | Action                          | Min         | Max        | Unit |
    |-----|---------------------------------|-------------|------------|------|
    | 0   | base torque τ₁ (acts on θ₁)      | -max_torque | max_torque | N·m  |
    | 1   | elbow torque τ₂ (acts on θ₂)     | -max_torque | max_torque | N·m  |

    ## Observation Space

    | Num | Observation                                        | Unit  |
    |-----|----------------------------------------------------|-------|
    | 0   | time t                                             | s     |
    | 1   | θ₁, link 1 from the upward vertical (CCW)          | rad   |
    | 2   | θ₂, link 2 relative to link 1 (CCW)                | rad   |
    | 3   | θ̇₁                                                 | rad/s |
    | 4   | θ̇₂                                                 | rad/s |
    | 5–6 | reference θ_d,1, θ_d,2 (zero for ``"stabilize"``)  | rad   |
    | 7–8 | reference θ̇_d,1, θ̇_d,2                             | rad/s |

    By block (``env.observation_layout``, ``models.double_pendulum.observation_layout``):
    ``time``, ``angles``, ``rates``, ``reference_angles``, ``reference_rates``.

    ``info["state"]`` is ``[θ₁, θ₂, θ̇₁, θ̇₂]`` (rad, rad/s).

    ## Rewards

    Per step, in [0, 1]: ``0.9 exp(−|θ − θ_d|²/0.1²) + 0.1 (1 − mean((τ/max_torque)²))``;
    the terms are in ``info["reward_terms"]``. ``info["metrics"]``: ``tracking_error``
    (max |θᵢ − θ_d,i|, rad), ``tip_height`` (m), ``energy`` (J), ``joint_separation`` (m).

    ## Starting State

    ``"stabilize"``: θ₁, θ₂ ~ U(±``initial_angle``), at rest. ``"track"``: on the reference
    at t = 0, perturbed by U(±``initial_angle``) in both angles.

    ## Episode End

    Terminated if |θ₁| or |θ₂| exceeds ``fall_angle`` (``info["failure"] = "fell"``), a pivot
    separates by more than 5 % of the shorter link (``"constraint failure"``), or the
    simulation diverges; truncated after ``episode_time``. ``info["is_success"]``: both
    angle errors |θᵢ − θ_d,i| below ``success_error`` (0.01 rad) at that step; in v1
    (``success="held"``), below 0.25 rad without a break for the last ``success_window`` = 1 s
    (``info["metrics"]["held_time"]``: for how long).

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``task`` | ``"stabilize"`` | ``"stabilize"`` or ``"track"`` (``"stabilise"``: deprecated alias of ``"stabilize"``) |
    | ``amplitude`` | (0.5, 0.5) | A of the tracked sinusoids, rad |
    | ``frequency`` | π | Ω, rad/s (period 2 s) |
    | ``phase`` | (0, π) | ψ, rad (out of phase) |
    | ``initial_angle`` | 0.1 | start spread, rad |
    | ``max_torque`` | 150.0 | N·m (the reference's start transient from up to 0.1 rad off peaks at ≤ 108 N·m over 20 seeds; tracking then needs ≈ 16 N·m) |
    | ``fall_angle`` | π/2 | rad |
    | ``success_error`` | 0.01 (v1: 0.25) | both |θᵢ − θ_d,i| below this count as on task, rad (in (0, ``fall_angle``]) |
    | ``success``, ``success_window`` | ``"step"`` (v1: ``"held"``), ``None`` | success at the step, or the tolerance held for the last window (``None``: 1 s) |
    | ``control_period`` | 0.01 | s |
    | ``substeps`` | 10 | pymunk steps per control period |
    | ``solver_iterations`` | 50 | Chipmunk iterations per step |
    | ``episode_time`` | 5.0 | s |
    | physical parameters | see ``models.double_pendulum.Params`` | ``l1, l2, m1, m2, g`` |

    ``gymnasium.make("UAct/DoublePendulum-v0", task="track", frequency=2.0, m2=0.5)``

    The task settings (``task`` to ``success_window``) are the fields of
    ``models.double_pendulum.Task`` (``env.task``; ``task`` is its ``name``): a reset may
    change ``phase``, ``initial_angle``, ``fall_angle`` and the success settings for one episode with
    ``reset(options={"task": {...}})``; ``task``, ``max_torque`` and (``"track"``)
    ``amplitude`` and ``frequency`` define a space and cannot.

    ## Version History

    * v0: initial version (its task ``"stabilise"`` since renamed ``"stabilize"``, as 2kPi's;
      the old name still works, with a ``DeprecationWarning``, and gives the same episodes).
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task held: both angle errors |θᵢ − θ_d,i| below
      ``success_error`` = 0.25 rad (14°) without a break for the last ``success_window`` = 1 s
      (``success="held"``; ``info["metrics"]["held_time"]`` says for how long), on both
      tasks. Why 0.25 rad: the computed torque brings the nominal pendulum from its 0.1 rad
      start to below 10⁻⁴ rad (upright) and 0.0013 rad (sinusoids) within a second, and with
      ±10 % on ``l1, l2, m1, m2`` below 0.012 rad; under 5 % action noise (σ = 7.5 N·m) it
      keeps both links up, but the noise shakes the elbow: over the last second the largest
      error reaches 0.08–0.23 rad over 30 seeds on either task (link 1 itself stays within
      0.07 rad of its reference, link 2's absolute angle within 0.15 rad). v0's 0.01 rad at
      the last step measured that jitter, not the task: it scored the reference 10 %
      (upright) and 20 % (sinusoids) under that noise. 0.25 rad is half the tracked
      amplitude, so a controller that only balances (its error reaches the full 0.5 rad on
      ``"track"``) never succeeds, and it is a sixth of the fall angle: zero or random
      torques topple the pendulum within a second (``"fell"``), never a success. Measured
      over 10 seeds, the reference succeeds in every episode of both tasks nominal, under 5 %
      action noise and with ±10 % parameters. Observations, actions, rewards and episode
      ends are those of v0.
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "substeps": 10, "solver_iterations": 50, "episode_time": 5.0}
    state_names = ("theta1", "theta2", "theta1_dot", "theta2_dot")
    action_names = ("base_torque", "elbow_torque")
    reference_controller = "double_pendulum_computed_torque"
    #: the links ``apply_wrench`` (and the push wrappers) may push; the first is the default
    disturbance_bodies = ("upper", "lower")
    metric_reductions = {"tracking_error": "max", "tip_height": "min", "energy": "final",
                         "joint_separation": "max"}
    log_scale_metrics = ("tracking_error", "joint_separation")
    view_extent = (-2.4, 2.4, -0.6, 2.6)
    #: the pymunk bodies (lower, upper link) and the base and elbow joints (``_build_space``)
    _bodies: Sequence[pymunk.Body] = ()
    _joints: Sequence[pymunk.PivotJoint] = ()
    _anchors: Sequence[tuple] = ()  # links.joint_anchors(_joints), read once per scene
    _handles: tuple = ()  # links.body_handles(_bodies), for the C calls of every step

    # ------------------------------------------------------------------ task
    def reference(self, time: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(θ_d, θ̇_d, θ̈_d)`` (rad, rad/s, rad/s²; each (2,)) at ``time`` (default: now):
        the task's (``Task.reference``)."""
        return self.task.reference(self.time if time is None else time)

    def _action_bound(self) -> np.ndarray:
        return np.full(2, self.task.max_torque)

    def _initial_state(self) -> np.ndarray:
        theta_d, theta_d_dot, _ = self.reference(0.0)
        spread = self.task.initial_angle
        offset = self.np_random.uniform(-spread, spread, size=2)
        return np.concatenate([theta_d + offset, theta_d_dot])

    def _reference_now(self) -> tuple[float, float, float, float]:
        """``(θ_d,1, θ_d,2, θ̇_d,1, θ̇_d,2)`` of ``task.reference(self.time)`` as floats,
        computed once per step (the observation, reward, metrics and success all read it);
        for ``"stabilize"`` the zeros, once per task (the reference does not move)."""
        cached = self.__dict__.get("_reference_cache")
        task = self.task
        if cached is None or cached[1] is not task or (cached[0] != self.time and task.name != "stabilize"):
            theta_d, theta_d_dot, _ = task.reference(self.time)
            cached = self._reference_cache = (self.time, task, (*theta_d.tolist(), *theta_d_dot.tolist()))
        return cached[2]

    def _observation(self, state: np.ndarray) -> np.ndarray:
        return np.array([self.time, *state.tolist(), *self._reference_now()], dtype=np.float32)

    @per_state
    def _step_values(self, state: np.ndarray) -> tuple[float, float, float]:
        """``(θ₁ − θ_d,1, θ₂ − θ_d,2, joint separation)`` of this state (rad, rad, m), floats
        computed once (the same IEEE differences as the arrays'): the failure test, reward,
        metrics and success all need them (the separation is the bodies', read with the
        state: per_state keeps it for this state array only)."""
        theta1, theta2 = state[:2].tolist()
        d1, d2 = self._reference_now()[:2]
        return theta1 - d1, theta2 - d2, links.anchor_separation(self._anchors)

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        e1, e2, _ = self._step_values(state)
        error2 = e1 * e1 + e2 * e2
        tau1, tau2 = action.tolist()
        u1, u2 = tau1 / self.task.max_torque, tau2 / self.task.max_torque  # NumPy's quotients, on floats
        terms = {
            "tracking": (1.0 - EFFORT_WEIGHT) * float(np.exp(-error2 / _TRACKING_SCALE2)),
            "effort": EFFORT_WEIGHT * (1.0 - (u1 * u1 + u2 * u2) / 2.0),
        }
        return float(sum(terms.values())), terms

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        e1, e2, separation = self._step_values(state)
        later = Deferred(_energy_and_tip_height, state, self.params)  # when the metrics are read
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            "tracking_error": max(abs(e1), abs(e2)),
            "tip_height": later,
            "energy": later,
            "joint_separation": separation,
        })

    def _failure(self, state: np.ndarray) -> str | None:
        fall = self.task.fall_angle
        theta1, theta2 = state.tolist()[:2]
        if abs(theta1) > fall or abs(theta2) > fall:
            return "fell"
        if self._step_values(state)[2] > self._max_separation:
            return "constraint failure"
        return None

    def _is_success(self, state: np.ndarray) -> bool:
        e1, e2, _ = self._step_values(state)
        tolerance = self.task.success_error
        return abs(e1) < tolerance and abs(e2) < tolerance

    def _task_held(self, state: np.ndarray) -> bool:
        return self._is_success(state)

    # ------------------------------------------------------------------ pymunk scene
    def _disturbance_target(self, name: str) -> pymunk.Body:
        return self._bodies[("lower", "upper").index(name)]

    def _build_space(self, space: pymunk.Space) -> None:
        p = self.params
        space.gravity = (0.0, -p.g)
        radius = _LINK_DRAW_RADIUS * p.l1
        self._bodies = [
            links.add_rod(space, m, inertia, length, radius, colour, _PENDULUM_GROUP)
            for m, inertia, length, colour in zip((p.m1, p.m2), p.inertias, (p.l1, p.l2), _LINK_COLOURS)
        ]
        lower, upper = self._bodies
        self._joints = [
            links.add_pivot(space, space.static_body, lower, (0.0, 0.0), (0.0, -p.l1 / 2.0)),  # base
            links.add_pivot(space, lower, upper, (0.0, p.l1 / 2.0), (0.0, -p.l2 / 2.0)),  # elbow
        ]
        self._anchors = links.joint_anchors(self._joints)
        self._handles = links.body_handles(self._bodies)
        self._max_separation = MAX_JOINT_SEPARATION * min(p.l1, p.l2)  # the failure test's bound, m
        base = pymunk.Segment(space.static_body, (-0.15 * p.l1, 0.0), (0.15 * p.l1, 0.0), radius)
        base.filter = pymunk.ShapeFilter(group=_PENDULUM_GROUP)
        base.colour = (120, 120, 120)
        space.add(base)

    def joint_separation(self) -> float:
        """Largest distance between the two anchors of a pivot joint (solver drift), m."""
        return links.anchor_separation(self._anchors)

    def system_energy(self) -> float:
        """Kinetic plus potential energy of the pymunk bodies (J, zero at the base height)."""
        total = 0.0
        for body in self._bodies:
            total += 0.5 * body.mass * body.velocity.dot(body.velocity) + 0.5 * body.moment * body.angular_velocity**2
            total += body.mass * self.params.g * body.position.y
        return float(total)

    def get_state(self) -> np.ndarray:
        # the C getters pymunk's angle and angular_velocity call, on the bodies' handles
        lower, upper = self._handles
        angle, rate = chipmunk.cpBodyGetAngle, chipmunk.cpBodyGetAngularVelocity
        alpha1, w1 = angle(lower), rate(lower)
        return np.array([alpha1, angle(upper) - alpha1, w1, rate(upper) - w1])

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        q, qd = state[:2], state[2:]
        centres = model.link_centres(q, self.params)
        velocities, rates = model.link_velocities(q, qd, self.params)
        for body, r, v, angle, rate in zip(self._bodies, centres, velocities, (q[0], q[0] + q[1]), rates):
            links.set_rod_state(self.space, body, r, v, angle, rate)

    def _hold(self, action: np.ndarray) -> list[tuple[Any, float]]:
        # once per control period: each link's Chipmunk body and its torque, model.body_torques
        # on floats (the same subtraction; tests/test_fast_paths.py)
        tau1, tau2 = action.tolist()
        return links.held_torques(self._handles, (tau1 - tau2, tau2))

    _apply_forces = staticmethod(links.apply_held_torques)  # each link's torque, every substep

    def _view_centre(self) -> tuple[float, float]:
        return (0.0, 0.0)


def _energy_and_tip_height(state: np.ndarray, params: model.Params) -> dict[str, float]:
    """The ``energy`` (J) and ``tip_height`` (m) metrics of ``state``."""
    energy, tip_height = model.energy_and_tip_height(state[:2], state[2:], params)
    return {"energy": energy, "tip_height": tip_height}


__all__ = ["DoublePendulumEnv", "TASKS", "DEPRECATED_TASKS"]
