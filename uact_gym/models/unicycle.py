"""Electric unicycle (pitch plane): a wheel rolling without slip and a rider body pivoted
at the wheel centre, driven by a torque between them.

Source: T. C. Kuo, "Adaptive Hierarchical Decoupling Sliding-Mode Control of an Electric
Unicycle" (slides); read through ``docs/reference/unicycle.md``, which restores the signs and
digits the copy lost.

Coordinates (all SI):

* θ — inclination of body + rider from the upward vertical, rad; θ > 0 leans toward +x.
* φ — wheel angle, rad; φ > 0 rolls toward +x, so the wheel centre is at x = r φ.
* T — torque of the motor between body and wheel, N·m: +T on θ, −T on φ.

Kinetic energy ½ I_φ φ̇² + ½ I_θ θ̇² + M r l θ̇ φ̇ cos θ, potential M g l cos θ, with
I_φ = m r² + I_m + M r² and I_θ = I_M + M l². Friction enters as generalized forces:
bearing friction on the relative rate θ̇ − φ̇ (μ_θ, c_θ) and rolling friction on φ̇
(μ_φ, c_φ). In the slides the bearing friction acts on θ only; ``bearing_reaction=True``
adds its reaction on the wheel (the physically consistent model).

State vector ``x = [θ, φ, θ̇, φ̇]`` in rad, rad, rad/s, rad/s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, ClassVar, Mapping, NamedTuple

import numpy as np

from uact_gym.models._params import (Bound, ModelParams, ModelTask, NONNEGATIVE, POSITIVE, check_value,
                                     check_vector)
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout

#: speed scale of the smooth Coulomb law sgn(v) ≈ tanh(v / ε), rad/s. Small against the
#: rates of interest (≥ 0.1 rad/s) yet large enough for a 1 ms physics step to resolve.
COULOMB_SMOOTHING = 0.01


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters (slides' values; lost digits restored as in the spec).

    Attributes:
        M: body + rider mass, kg.  m: wheel mass, kg.  r: wheel radius, m.
        l: distance from the wheel centre to the body's centre of mass, m.
        I_M: body inertia about its own centre of mass, kg·m².
        I_m: wheel inertia about its axle, kg·m².  g: gravity, m/s².
        mu_theta: viscous bearing friction, N·m·s.  mu_phi: viscous rolling friction, N·m·s.
        c_theta: Coulomb bearing friction, N·m.  c_phi: Coulomb rolling friction, N·m.
        bearing_reaction: apply the bearing friction's reaction on the wheel too.
    """

    M: float = 98.0
    m: float = 2.0
    r: float = 0.25
    l: float = 1.0
    I_M: float = 22.0
    I_m: float = 2.0
    g: float = 9.81
    mu_theta: float = 1.0
    mu_phi: float = 5.0
    c_theta: float = 1.0
    c_phi: float = 10.0
    bearing_reaction: bool = False

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "M": POSITIVE, "m": POSITIVE, "r": POSITIVE, "l": POSITIVE, "I_M": POSITIVE, "I_m": POSITIVE,
        "g": NONNEGATIVE, "mu_theta": NONNEGATIVE, "mu_phi": NONNEGATIVE,
        "c_theta": NONNEGATIVE, "c_phi": NONNEGATIVE,
    }

    @property
    def I_theta(self) -> float:
        """Body inertia about the wheel axle, I_M + M l², kg·m²."""
        return self.I_M + self.M * self.l**2

    @property
    def I_phi(self) -> float:
        """Rolling inertia of the whole unicycle about the contact, m r² + I_m + M r², kg·m²."""
        return self.m * self.r**2 + self.I_m + self.M * self.r**2

    def without_friction(self) -> "Params":
        """The same unicycle with all friction coefficients zero (a controller's nominal model
        in the "uncertain friction" scenarios)."""
        return self.replace(mu_theta=0.0, mu_phi=0.0, c_theta=0.0, c_phi=0.0)


# ---------------------------------------------------------------------------- task
class Scenario(NamedTuple):
    """One of the slides' scenarios: the commanded wheel speed (rad/s) and whether the
    reference controller's model includes the plant's friction."""

    wheel_speed_command: float
    controller_knows_friction: bool


#: the slides' scenarios 1-3 (each starts at rest, leaning PAPER_INITIAL_LEAN)
SCENARIOS: Mapping[int, Scenario] = {
    1: Scenario(0.0, True),
    2: Scenario(0.0, False),
    3: Scenario(5.0, False),
}
#: the slides' initial lean, 10°, rad
PAPER_INITIAL_LEAN = math.radians(10.0)


@dataclasses.dataclass(frozen=True)
class Task(ModelTask):
    """The balance-and-roll task (``UAct/Unicycle``): the commanded wheel speed over time,
    the start, the fall bound and the reward's scales. Every field is a keyword argument of
    the env. A ``scenario`` (1-3) is one of the slides' runs: it replaces
    ``wheel_speed_command`` and the start, and says whether the controller knows the
    friction (:attr:`controller_knows_friction`); ``replace(scenario=None)`` is the RL task
    with the fields as given."""

    #: the slides' scenario 1, 2 or 3; None: the RL task
    scenario: int | None = None
    #: commanded wheel speed φ̇_d, rad/s (a scenario's replaces it)
    wheel_speed_command: float = 0.0
    #: ((t, φ̇_d), ...): from time t (s, increasing) on, the command is φ̇_d (rad/s); None: none
    speed_schedule: tuple[tuple[float, float], ...] | None = None
    #: motor torque bound, N·m
    max_torque: float = 150.0
    #: |θ| beyond which the rider has fallen, rad (in (0, π/2])
    fall_angle: float = 0.5
    #: the RL task's initial lean is drawn from U(±initial_lean), rad (in [0, fall_angle))
    initial_lean: float = PAPER_INITIAL_LEAN
    #: the RL task's initial lean rate is drawn from U(±initial_rate), rad/s
    initial_rate: float = 0.1
    #: speed error giving a speed reward of 0.5 e⁻¹, rad/s
    speed_scale: float = 1.0
    #: |θ| below which the rider counts as upright for success, rad (in (0, fall_angle))
    success_lean: float = 0.05
    #: speed error allowed for success at a zero command, rad/s (see :meth:`speed_tolerance`)
    success_speed: float = 0.2
    #: part of |φ̇_d| added to ``success_speed`` (0.1: a further 10 % of the command)
    success_speed_fraction: float = 0.0

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "max_torque": POSITIVE, "fall_angle": Bound(0.0, math.pi / 2, high_open=False),
        "initial_rate": NONNEGATIVE, "speed_scale": POSITIVE,
        "success_speed": POSITIVE, "success_speed_fraction": NONNEGATIVE,
    }
    _choices: ClassVar[Mapping[str, tuple]] = {"scenario": (None, *SCENARIOS)}

    def _check(self) -> None:
        self._require("initial_lean", Bound(0.0, self.fall_angle, low_open=False))
        self._require("success_lean", Bound(0.0, self.fall_angle))
        if self.speed_schedule is not None:
            object.__setattr__(self, "speed_schedule", _checked_schedule(self.speed_schedule))

    @functools.cached_property
    def initial_command(self) -> float:
        """φ̇_d before the schedule's first time, rad/s: the scenario's, else
        ``wheel_speed_command``."""
        return self.wheel_speed_command if self.scenario is None else SCENARIOS[self.scenario].wheel_speed_command

    @property
    def controller_knows_friction(self) -> bool:
        """Whether the reference controller's model includes the friction (``False`` in the
        slides' scenarios 2 and 3, the "uncertain friction" runs)."""
        return True if self.scenario is None else SCENARIOS[self.scenario].controller_knows_friction

    @property
    def paper_start(self) -> bool:
        """Whether an episode starts at the slides' state (θ = 10°, at rest): in a scenario."""
        return self.scenario is not None

    def commands(self) -> tuple[float, ...]:
        """Every commanded wheel speed of an episode, rad/s (the initial one first)."""
        return (self.initial_command, *(speed for _, speed in self.speed_schedule or ()))

    def commanded_speed(self, time: float) -> float:
        """φ̇_d (rad/s) at ``time`` (s): the initial command, replaced from each schedule
        time on."""
        command = self.initial_command
        for start, speed in self.speed_schedule or ():
            if time >= start - 1e-12:
                command = speed
        return command


    def speed_tolerance(self, command: float) -> float:
        """The speed error (rad/s) allowed for success under the command ``command``
        (rad/s): ``success_speed + success_speed_fraction · |command|``."""
        return self.success_speed + self.success_speed_fraction * abs(command)

    def on_task(self, lean: float, speed_error: float, command: float) -> bool:
        """Whether a step meets the task's tolerance: upright, |θ| < ``success_lean``, and
        tracking, |φ̇ − φ̇_d| < :meth:`speed_tolerance` of the command (rad, rad/s, rad/s)."""
        return abs(lean) < self.success_lean and abs(speed_error) < self.speed_tolerance(command)


def _checked_schedule(schedule: Any) -> tuple[tuple[float, float], ...]:
    """``schedule`` as ``((t, φ̇_d), ...)`` floats, times non-negative and increasing, or
    ``ValueError`` naming ``speed_schedule``."""
    if isinstance(schedule, (str, bytes, dict)) or not hasattr(schedule, "__iter__"):
        raise ValueError(f"parameter 'speed_schedule' must be a sequence of (time, speed) pairs, got {schedule!r}")
    checked = []
    for entry in schedule:
        time, speed = check_vector("speed_schedule", entry, 2)
        checked.append((check_value("speed_schedule", time, NONNEGATIVE), speed))
    times = [t for t, _ in checked]
    if times != sorted(times):
        raise ValueError(f"speed_schedule times must be increasing, got {times}")
    return tuple(checked)


def observation_layout(task: Task) -> ObservationLayout:
    """``[θ, θ̇, φ̇, φ̇_d]``: lean, lean rate, wheel speed and the commanded wheel speed, the
    last bounded by the task's smallest and largest command."""
    commands = task.commands()
    return layout(
        ObservationBlock("lean", 1, "rad", "θ: inclination from the upward vertical, > 0 toward +x"),
        ObservationBlock("lean_rate", 1, "rad/s", "θ̇"),
        ObservationBlock("wheel_speed", 1, "rad/s", "φ̇: > 0 rolls toward +x"),
        ObservationBlock("speed_command", 1, "rad/s", "φ̇_d: the commanded wheel speed", min(commands), max(commands)),
    )


def smooth_sign(v: float) -> float:
    """Smooth sgn(v) = tanh(v / COULOMB_SMOOTHING) used for Coulomb friction (scalar: it
    runs on every physics substep, where numpy's per-call overhead would dominate)."""
    return math.tanh(v / COULOMB_SMOOTHING)


def friction_torques(p: Params, theta_dot: float, phi_dot: float) -> tuple[float, float]:
    """Friction generalized forces ``(D_θ, D_φ)`` (subtracted in (1)-(2)), N·m.

    D_θ = μ_θ(θ̇−φ̇) + c_θ sgn(θ̇−φ̇) on θ; D_φ = μ_φ φ̇ + c_φ sgn φ̇ on φ, minus D_θ when the
    bearing reaction is modelled.
    """
    relative = theta_dot - phi_dot
    bearing = p.mu_theta * relative + p.c_theta * smooth_sign(relative)
    rolling = p.mu_phi * phi_dot + p.c_phi * smooth_sign(phi_dot)
    if p.bearing_reaction:
        rolling = rolling - bearing
    return bearing, rolling


def friction_law(p: Params):
    """``f(θ̇, φ̇) -> (D_θ, D_φ)``: :func:`friction_torques` under ``p`` with its constants
    bound once (the same operations in the same order, so the same bits), for the env's
    per-substep call."""
    mu_theta, c_theta, mu_phi, c_phi, reaction = p.mu_theta, p.c_theta, p.mu_phi, p.c_phi, bool(p.bearing_reaction)
    tanh, smoothing = math.tanh, COULOMB_SMOOTHING

    def friction(theta_dot: float, phi_dot: float) -> tuple[float, float]:
        relative = theta_dot - phi_dot
        bearing = mu_theta * relative + c_theta * tanh(relative / smoothing)
        rolling = mu_phi * phi_dot + c_phi * tanh(phi_dot / smoothing)
        return bearing, (rolling - bearing if reaction else rolling)

    return friction


def mass_matrix(p: Params, theta: float) -> np.ndarray:
    """M(θ) for q = (θ, φ), kg·m², ``(2, 2)``."""
    coupling = p.M * p.l * p.r * np.cos(theta)
    return np.array([[p.I_theta, coupling], [coupling, p.I_phi]])


def decoupled_coefficients(
    p: Params, theta: float, theta_dot: float, phi_dot: float
) -> tuple[float, float, float, float]:
    """``(A, B, C, D)`` of θ̈ = A T + B, φ̈ = C T + D (the spec's solved form of (1)-(2))."""
    mlr_c = p.M * p.l * p.r * np.cos(theta)
    delta = p.I_theta * p.I_phi - mlr_c**2
    d_theta, d_phi = friction_torques(p, theta_dot, phi_dot)
    f_theta = -d_theta + p.M * p.l * p.g * np.sin(theta)
    f_phi = -d_phi + p.M * p.r * p.l * theta_dot**2 * np.sin(theta)
    A = (p.I_phi + mlr_c) / delta
    C = -(p.I_theta + mlr_c) / delta
    B = (p.I_phi * f_theta - mlr_c * f_phi) / delta
    D = (-mlr_c * f_theta + p.I_theta * f_phi) / delta
    return A, B, C, D


def accelerations(p: Params, state: np.ndarray, torque: float) -> np.ndarray:
    """``[θ̈, φ̈]`` in rad/s² at ``state = [θ, φ, θ̇, φ̇]`` under motor torque ``torque`` (N·m)."""
    theta, _, theta_dot, phi_dot = state
    A, B, C, D = decoupled_coefficients(p, theta, theta_dot, phi_dot)
    return np.array([A * torque + B, C * torque + D])


def rhs(t: float, state: np.ndarray, p: Params, torque: float) -> np.ndarray:
    """ODE right-hand side d/dt [θ, φ, θ̇, φ̇] for ``scipy.integrate.solve_ivp``."""
    return np.concatenate([state[2:], accelerations(p, state, torque)])


def energy(p: Params, state: np.ndarray) -> float:
    """Total mechanical energy (kinetic + potential, zero at θ = π/2), J."""
    theta, _, theta_dot, phi_dot = state
    kinetic = 0.5 * p.I_phi * phi_dot**2 + 0.5 * p.I_theta * theta_dot**2 + p.M * p.r * p.l * theta_dot * phi_dot * np.cos(theta)
    return float(kinetic + p.M * p.g * p.l * np.cos(theta))


def steady_lean(p: Params, wheel_speed: float) -> float:
    """Lean θ (rad) at which gravity balances friction when rolling at constant ``wheel_speed``
    (rad/s) with θ̇ = 0: M g l sin θ = (μ_φ − μ_θ) φ̇ + (c_φ − c_θ) sgn φ̇ (slides' model).

    Derived from (1)+(2) with θ̈ = φ̈ = θ̇ = 0: the motor torque cancels in the sum.
    """
    d_theta, d_phi = friction_torques(p, 0.0, wheel_speed)
    # (1): 0 = T + M g l sin θ − D_θ ; (2): 0 = −T − D_φ  =>  M g l sin θ = D_θ + D_φ
    value = (d_theta + d_phi) / (p.M * p.g * p.l)
    if abs(value) >= 1.0:
        raise ValueError(f"no steady lean exists at wheel speed {wheel_speed:g} rad/s (friction exceeds M g l)")
    return float(np.arcsin(value))
