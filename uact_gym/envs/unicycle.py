"""``UAct/Unicycle-v0``: the electric unicycle of Kuo's slides, in pymunk."""

from __future__ import annotations

import numpy as np
import pymunk

from uact_gym.envs.pymunk_base import PymunkEnv, chipmunk
from uact_gym.models import unicycle as model

#: the C functions of pymunk's ``Body.angle``, ``angular_velocity`` and ``torque``, bound once
_get_angle, _get_rate, _set_torque = chipmunk.cpBodyGetAngle, chipmunk.cpBodyGetAngularVelocity, chipmunk.cpBodySetTorque

#: the slides' scenarios (``models.unicycle.SCENARIOS``) and initial lean, rad
SCENARIOS = model.SCENARIOS
PAPER_INITIAL_LEAN = model.PAPER_INITIAL_LEAN
#: Chipmunk friction coefficient of the tyre/ground pair: high enough that the contact never
#: slides at the torques allowed here (rolling without slip, as in the model)
TYRE_FRICTION = 1e3
_GROUND_HALF_LENGTH = 1e4  # m


class UnicycleEnv(PymunkEnv):
    """
    ## Description

    An electric unicycle in its pitch plane (T. C. Kuo, *Adaptive hierarchical decoupling
    sliding-mode control of an electric unicycle*): a wheel of radius ``r`` rolls without
    slipping on level ground; the rider and frame, one rigid body of mass ``M`` whose centre
    of mass lies ``l`` above the axle, pivot about the wheel centre. A motor applies a
    torque ``T`` between body and wheel. The system is underactuated: one torque must both
    keep the body upright (θ → 0) and make the wheel roll at the commanded speed. The
    bearing and rolling friction of the slides (viscous plus Coulomb) are applied as
    torques; by default as in the slides (bearing friction on the body only), with
    ``bearing_reaction=True`` its reaction acts on the wheel too.

    pymunk simulates the wheel (mass ``m``, inertia ``I_m``) resting on a static ground
    segment with a high-friction contact, the body (mass ``M``, inertia ``I_M`` about its
    centre of mass) joined to it by a pivot joint, and gravity; the equations of
    ``uact_gym.models.unicycle`` are what this simulates, as the tests check.

    ## Action Space

    | Num | Action                      | Min     | Max    | Unit |
    |-----|-----------------------------|---------|--------|------|
    | 0   | motor torque T (body/wheel) | -max_torque | max_torque | N·m |

    ## Observation Space

    | Num | Block             | Observation                          | Unit  |
    |-----|-------------------|--------------------------------------|-------|
    | 0   | ``lean``          | lean θ from the upward vertical (+x) | rad   |
    | 1   | ``lean_rate``     | lean rate θ̇                          | rad/s |
    | 2   | ``wheel_speed``   | wheel speed φ̇ (> 0 rolls toward +x)  | rad/s |
    | 3   | ``speed_command`` | commanded wheel speed φ̇_d            | rad/s |

    The blocks are ``models.unicycle.observation_layout(task)`` (``env.observation_layout``).
    Entry 3 is bounded in the observation space by the smallest and largest command
    (``wheel_speed_command``, or the scenario's, and the schedule's speeds); the others are
    unbounded.
    ``info["state"]`` is ``[θ, φ, θ̇, φ̇]`` (rad, rad, rad/s, rad/s).

    ## Rewards

    ``0.5 (1 − (θ/fall_angle)²) + 0.5 exp(−((φ̇ − φ̇_d)/speed_scale)²) − 0.1 (T/max_torque)²``
    per step, in [−0.1, 1]; the three terms are in ``info["reward_terms"]``.

    ## Starting State

    ``scenario`` 1–3: the slides' start, θ = 10°, at rest. Otherwise θ ~ U(±initial_lean),
    θ̇ ~ U(±initial_rate), φ = φ̇ = 0.

    ## Episode End

    Terminated when |θ| > ``fall_angle`` (``info["failure"] = "fell"``) or the simulation
    diverges; truncated after ``episode_time`` seconds. ``info["is_success"]``: |θ| <
    ``success_lean`` and |φ̇ − φ̇_d| < ``success_speed`` + ``success_speed_fraction`` · |φ̇_d|
    (``Task.on_task``; by default 0.05 rad and 0.2 rad/s) at that step; ``info["metrics"]``:
    ``lean`` θ (rad) and ``speed_error`` φ̇ − φ̇_d (rad/s).

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``scenario`` | ``None`` | 1, 2 or 3: the slides' scenario (command, start, controller model); ``None``: the RL task |
    | ``wheel_speed_command`` | 0.0 | φ̇_d, rad/s (overridden by a scenario) |
    | ``speed_schedule`` | ``None`` | ``[(t, φ̇_d), ...]``: piecewise-constant command from time t (s) |
    | ``max_torque`` | 150.0 | torque bound, N·m (the reference peaks at ≈ 66 N·m in scenario 1) |
    | ``fall_angle`` | 0.5 | |θ| beyond which the rider has fallen, rad |
    | ``initial_lean``, ``initial_rate`` | 0.17453, 0.1 | start spread (RL task), rad, rad/s |
    | ``speed_scale`` | 1.0 | speed error giving reward e⁻¹, rad/s |
    | ``success_lean`` | 0.05 | |θ| below which a step may succeed, rad |
    | ``success_speed``, ``success_speed_fraction`` | 0.2, 0.0 | speed error allowed for success: ``success_speed`` + ``success_speed_fraction`` · |φ̇_d|, rad/s |
    | ``success``, ``success_window`` | ``"step"``, ``None`` | success at the step, or the tolerance held for the last window (1 s) |
    | ``control_period`` | 0.01 | s |
    | ``substeps`` | 10 | pymunk steps per control period |
    | ``episode_time`` | 10.0 | s |
    | physical parameters | see ``models.unicycle.Params`` | ``M, m, r, l, I_M, I_m, g, mu_theta, mu_phi, c_theta, c_phi, bearing_reaction`` |

    The task settings (``scenario`` to ``success_window``) are the fields of
    ``models.unicycle.Task`` (``env.task``); ``reset(options={"task": {...}})`` changes them
    for one episode where the spaces stay the same.

    ``gymnasium.make("UAct/Unicycle-v0", scenario=3, episode_time=20.0, r=0.5)``

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task held: upright, |θ| < ``success_lean`` = 0.1 rad
      (5.7°), and tracking, |φ̇ − φ̇_d| < ``success_speed`` + ``success_speed_fraction`` · |φ̇_d|
      = 0.75 rad/s + 10 % of |φ̇_d|, without a break for the last ``success_window`` = 1 s
      (``success="held"``; ``info["metrics"]["held_time"]`` says for how long). Why: 0.1 rad
      is a rider standing up (the fall is at 0.5 rad) and leaves room for the lean that
      rolling against friction needs (0.03 rad at 5 rad/s, 0.05 rad at 10 rad/s,
      ``models.unicycle.steady_lean``), which v0's 0.05 rad would fail. The speed bound is
      0.19 m/s of ground speed at a standstill command and grows by 10 % of the command:
      the sliding-mode controller keeps θ_d = 0, so it rolls with a steady error of about
      ten times the steady lean (0.3 rad/s at 5 rad/s, 0.6 rad/s at 10 rad/s), and 5 %
      action noise (σ = 7.5 N·m) shakes the wheel speed by up to 0.42 rad/s at a zero
      command and 0.8 rad/s at ±5 rad/s, a controller visibly doing its job. v0's 0.2 rad/s
      at the last step measured that jitter and the steady error: 80 % under noise on the
      default task, 0 % (nominal) in the slides' scenario 3, 10 % at a 5 rad/s command.
      Measured over 10 seeds, the reference holds v1's tolerance to the end in every
      episode of the default task, scenarios 1–3, a 5 rad/s command and a 2 → −2 rad/s
      schedule, nominal, under 5 % action noise and with ±10 % on ``M, m, r, I_m`` and the
      four friction coefficients. The window: the nominal tolerance holds from 1.3 s on at
      the latest in the default task, 2.6 s when rolling up to 5 rad/s and 3.2 s after a
      4 rad/s change of command, so the last 1 s of a 10 s episode is settled. Zero or
      random torques let the rider fall within 0.5 s, never a success; a balancing
      controller that ignores the command misses it by the command. Observations, actions,
      rewards and episode ends are those of v0.
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "episode_time": 10.0}
    state_names = ("theta", "phi", "theta_dot", "phi_dot")
    action_names = ("torque",)
    reference_controller = "unicycle_sliding_mode"
    #: the body that pushes (``apply_wrench``, ``apply_impulse``) act on
    disturbance_bodies = ("body",)
    metric_reductions = {"lean": ("final_abs", "max_abs"), "speed_error": ("final_abs", "mean_abs")}
    view_extent = (-1.6, 1.6, -0.4, 2.0)

    # ------------------------------------------------------------------ task
    @property
    def controller_knows_friction(self) -> bool:
        """Whether the reference controller's model includes the friction (the task's)."""
        return self.task.controller_knows_friction

    def commanded_speed(self, time: float | None = None) -> float:
        """φ̇_d (rad/s) at ``time`` (default: now)."""
        return self.task.commanded_speed(self.time if time is None else time)

    def _action_bound(self) -> np.ndarray:
        return np.array([self.task.max_torque])

    def _initial_state(self) -> np.ndarray:
        task = self.task
        if task.paper_start:
            return np.array([PAPER_INITIAL_LEAN, 0.0, 0.0, 0.0])
        theta = self.np_random.uniform(-task.initial_lean, task.initial_lean)
        theta_dot = self.np_random.uniform(-task.initial_rate, task.initial_rate)
        return np.array([theta, 0.0, theta_dot, 0.0])

    # the hooks read the state as floats (state.tolist()): the same IEEE operations as on
    # NumPy's scalars (``x ** 2`` is C's pow on both), without their per-operation cost
    def _observation(self, state: np.ndarray) -> np.ndarray:
        theta, _, theta_dot, phi_dot = state.tolist()
        return np.array([theta, theta_dot, phi_dot, self.task.commanded_speed(self.time)], dtype=np.float32)

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        theta, _, _, phi_dot = state.tolist()
        task = self.task
        terms = {
            "upright": 0.5 * (1.0 - (theta / task.fall_angle) ** 2),
            "speed": 0.5 * float(np.exp(-(((phi_dot - task.commanded_speed(self.time)) / task.speed_scale) ** 2))),
            "effort": -0.1 * (action.tolist()[0] / task.max_torque) ** 2,
        }
        return float(sum(terms.values())), terms

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        theta, _, _, phi_dot = state.tolist()
        return {"lean": theta, "speed_error": phi_dot - self.task.commanded_speed(self.time)}

    def _failure(self, state: np.ndarray) -> str | None:
        return "fell" if abs(state.item(0)) > self.task.fall_angle else None

    def _is_success(self, state: np.ndarray) -> bool:
        return self._on_task(state)

    def _task_held(self, state: np.ndarray) -> bool:
        return self._on_task(state)

    def _on_task(self, state: np.ndarray) -> bool:
        command = self.task.commanded_speed(self.time)
        theta, _, _, phi_dot = state.tolist()
        return self.task.on_task(theta, phi_dot - command, command)

    # ------------------------------------------------------------------ pymunk scene
    def _build_space(self, space: pymunk.Space) -> None:
        p = self.params
        space.gravity = (0.0, -p.g)
        space.collision_slop = 1e-5 * p.r
        ground = pymunk.Segment(space.static_body, (-_GROUND_HALF_LENGTH, 0.0), (_GROUND_HALF_LENGTH, 0.0), 0.0)
        ground.friction = TYRE_FRICTION
        ground.elasticity = 0.0
        ground.colour = (120, 120, 120)
        self.wheel = pymunk.Body(p.m, p.I_m)
        tyre = pymunk.Circle(self.wheel, p.r)
        tyre.friction = TYRE_FRICTION
        tyre.elasticity = 0.0
        self.body = pymunk.Body(p.M, p.I_M)
        # the body's shapes are drawn but never collide (sensor): only the tyre touches ground
        frame = pymunk.Segment(self.body, (0.0, -p.l), (0.0, 0.4 * p.l), 0.03 * p.l)
        head = pymunk.Circle(self.body, 0.12 * p.l, (0.0, 0.55 * p.l))
        for shape in (frame, head):
            shape.sensor = True
        axle = pymunk.PivotJoint(self.wheel, self.body, (0.0, 0.0), (0.0, -p.l))
        space.add(ground, self.wheel, tyre, self.body, frame, head, axle)
        self._handles = (self.body._body, self.wheel._body)  # Chipmunk's, for _apply_forces
        self._friction = model.friction_law(p)

    def get_state(self) -> np.ndarray:
        # pymunk angles are counter-clockwise; θ and φ are positive clockwise (toward +x)
        # (the C getters the properties call, on the handles)
        body, wheel = self._handles
        return np.array([-_get_angle(body), -_get_angle(wheel), -_get_rate(body), -_get_rate(wheel)])

    def set_state(self, state: np.ndarray) -> None:
        theta, phi, theta_dot, phi_dot = (float(v) for v in state)
        p = self.params
        self.wheel.position = (p.r * phi, p.r)
        self.wheel.velocity = (p.r * phi_dot, 0.0)
        self.wheel.angle, self.wheel.angular_velocity = -phi, -phi_dot
        self.body.position = (p.r * phi + p.l * np.sin(theta), p.r + p.l * np.cos(theta))
        self.body.velocity = (p.r * phi_dot + p.l * np.cos(theta) * theta_dot, -p.l * np.sin(theta) * theta_dot)
        self.body.angle, self.body.angular_velocity = -theta, -theta_dot
        self.space.reindex_shapes_for_body(self.wheel)
        self.space.reindex_shapes_for_body(self.body)

    def _hold(self, action: np.ndarray) -> float:
        return float(action[0])

    def _apply_forces(self, torque: float) -> None:
        # every substep (the friction follows the rates): Chipmunk's getters and setters as
        # pymunk's properties call them (bound once at import), on the bodies' handles, and
        # the friction law bound once
        body, wheel = self._handles
        d_theta, d_phi = self._friction(-_get_rate(body), -_get_rate(wheel))
        # generalized forces on θ: T − D_θ, on φ: −T − D_φ; pymunk torques are their negatives
        _set_torque(body, d_theta - torque)
        _set_torque(wheel, torque + d_phi)

    def _draw_extras(self, draw, to_pixels) -> None:
        # ground marks every 0.25 m make the rolling visible while the view follows the wheel
        centre = float(self.wheel.position.x)
        for mark in np.arange(np.floor(centre) - 2.0, centre + 2.0, 0.25):
            u, v = to_pixels(mark, 0.0)
            draw.line([(u, v), (u - 6, v + 8)], fill=(120, 120, 120), width=1)

    def _view_centre(self) -> tuple[float, float]:
        return (float(self.wheel.position.x), 0.0) if self.space is not None else (0.0, 0.0)
