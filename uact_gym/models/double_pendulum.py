"""The planar inverted double pendulum of Gans' lecture 26 (slides 12–22).

Two uniform slender rods (length lᵢ, mass mᵢ, Iᵢ = mᵢlᵢ²/12) in the vertical (y, z) plane,
link 1 pinned to the fixed base at the origin, link 2 pinned to the top of link 1. A torque
acts at each joint (the lecture's computed-torque example has as many torques as
controlled angles).

Coordinates (the lecture's): ``q = (θ₁, θ₂)``, θ₁ the absolute angle of link 1 from the
upward vertical and θ₂ the angle of link 2 relative to link 1, both counter-clockwise; a
link at absolute angle α points along ``(−sin α, cos α)`` from its lower end. τ₁ (base,
ground on link 1) acts on θ₁ and τ₂ (elbow, link 1 on link 2) on θ₂: ``Q = (τ₁, τ₂)``.

``M(q) q̈ + h(q, q̇) = Q`` with, writing ``a = m₂ l₁ l₂ / 2``,

    M₁₁ = m₁l₁²/3 + m₂(l₁² + l₂²/3) + 2a cos θ₂,  M₁₂ = m₂l₂²/3 + a cos θ₂,  M₂₂ = m₂l₂²/3,
    h₁ = −a sin θ₂ (2θ̇₁θ̇₂ + θ̇₂²) − g[(m₁/2 + m₂) l₁ sin θ₁ + m₂ l₂/2 sin(θ₁+θ₂)],
    h₂ = a sin θ₂ θ̇₁² − g m₂ l₂/2 sin(θ₁+θ₂).

The upright q = 0 is the unstable equilibrium the lecture stabilizes.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Callable, ClassVar, Mapping

import numpy as np

from uact_gym.models._params import Bound, ModelParams, ModelTask, NONNEGATIVE, POSITIVE
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout

#: both coordinates are actuated
ACTUATED = (0, 1)
#: the task variants (``Task.name``, the env's ``task`` keyword argument)
TASKS = ("stabilize", "track")
#: former task names still accepted, with a DeprecationWarning naming the current one
DEPRECATED_TASKS = {"stabilise": "stabilize"}


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters (our defaults; the lecture gives none).

    Attributes:
        l1, l2: link lengths, m. m1, m2: link masses, kg. g: gravity, m/s² (along −z).
    """

    l1: float = 1.0
    l2: float = 1.0
    m1: float = 1.0
    m2: float = 1.0
    g: float = 9.81

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "l1": POSITIVE, "l2": POSITIVE, "m1": POSITIVE, "m2": POSITIVE, "g": NONNEGATIVE,
    }

    @property
    def inertias(self) -> np.ndarray:
        """Central moments of inertia ``mᵢlᵢ²/12`` of the rods, kg·m²."""
        return np.array([self.m1 * self.l1**2, self.m2 * self.l2**2]) / 12.0


# ---------------------------------------------------------------------------- task
@dataclasses.dataclass(frozen=True)
class Task(ModelTask):
    """The task of ``UAct/DoublePendulum-v0``, shared by the env and its computed-torque
    controller: hold the upright (``"stabilize"``) or follow the out-of-phase sinusoids
    θ_d = A sin(Ω t + ψ) (``"track"``), with the start spread, the torque bound, the fall
    angle and the success tolerance. Every field is a keyword argument of the env (``name`` as ``task``); the deprecated
    name ``"stabilise"`` becomes ``"stabilize"`` with a ``DeprecationWarning``."""

    #: ``"stabilize"`` (the upright, θ_d = 0) or ``"track"`` (the sinusoids)
    name: str = "stabilize"
    #: A of the tracked sinusoids, rad (each inside (−fall_angle, fall_angle))
    amplitude: tuple[float, ...] = (0.5, 0.5)
    #: Ω of the tracked sinusoids, rad/s (period 2 s)
    frequency: float = math.pi
    #: ψ of the tracked sinusoids, rad (out of phase)
    phase: tuple[float, ...] = (0.0, math.pi)
    #: half-width of the uniform start spread of both angles, rad (in [0, fall_angle))
    initial_angle: float = 0.1
    #: bound of both joint torques, N·m
    max_torque: float = 150.0
    #: |θ₁| or |θ₂| beyond which the pendulum has fallen, rad
    fall_angle: float = math.pi / 2
    #: both |θᵢ − θ_d,i| below this count as on task (success), rad (in (0, fall_angle])
    success_error: float = 0.01

    _choices: ClassVar[Mapping[str, tuple]] = {"name": TASKS}
    _bounds: ClassVar[Mapping[str, Bound]] = {
        "frequency": NONNEGATIVE, "max_torque": POSITIVE, "fall_angle": Bound(0.0, math.pi, high_open=False),
    }

    def __post_init__(self) -> None:
        if isinstance(self.name, str) and self.name in DEPRECATED_TASKS:
            current = DEPRECATED_TASKS[self.name]
            warnings.warn(f"task={self.name!r} is deprecated; use task={current!r}", DeprecationWarning, stacklevel=4)
            object.__setattr__(self, "name", current)
        super().__post_init__()

    def _check(self) -> None:
        self._require("amplitude", Bound(-self.fall_angle, self.fall_angle))
        self._require("initial_angle", Bound(0.0, self.fall_angle, low_open=False))
        self._require("success_error", Bound(0.0, self.fall_angle, high_open=False))

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(θ_d, θ̇_d, θ̈_d)`` at time ``t`` (s), each (2,) in rad, rad/s, rad/s²: zero for
        ``"stabilize"``, :func:`sinusoid_reference` for ``"track"``."""
        if self.name == "stabilize":
            return np.zeros(2), np.zeros(2), np.zeros(2)
        return sinusoid_reference(t, self.amplitude, self.frequency, self.phase)


def observation_layout(task: Task) -> ObservationLayout:
    """``[t, θ (2), θ̇ (2), θ_d (2), θ̇_d (2)]``: the clock, the joint angles and rates, and
    the reference (zero, so constant, for ``"stabilize"``; bounded by |A| and |A Ω| for
    ``"track"``)."""
    if task.name == "stabilize":
        angle_bound = rate_bound = (0.0, 0.0)
    else:
        angle_bound = tuple(abs(a) for a in task.amplitude)  # θ_d = A sin(Ω t + ψ)
        rate_bound = tuple(abs(a * task.frequency) for a in task.amplitude)  # θ̇_d = A Ω cos(Ω t + ψ)
    return layout(
        ObservationBlock("time", 1, "s", "t, time since the episode began", 0.0),
        ObservationBlock("angles", 2, "rad", "θ₁ (link 1 from the upward vertical), θ₂ (link 2 relative to link 1), CCW"),
        ObservationBlock("rates", 2, "rad/s", "θ̇₁, θ̇₂"),
        ObservationBlock("reference_angles", 2, "rad", "θ_d,1, θ_d,2 (zero for 'stabilize')",
                         tuple(-b for b in angle_bound), angle_bound),
        ObservationBlock("reference_rates", 2, "rad/s", "θ̇_d,1, θ̇_d,2", tuple(-b for b in rate_bound), rate_bound),
    )


def direction(angle: float) -> np.ndarray:
    """Unit vector ``(−sin α, cos α)`` of a link at absolute angle α (rad)."""
    return np.array([-np.sin(angle), np.cos(angle)])


def link_centres(q: np.ndarray, p: Params) -> np.ndarray:
    """Centres of the two rods, (2, 2), m."""
    th1, th2 = q
    elbow = p.l1 * direction(th1)
    return np.array([p.l1 / 2.0 * direction(th1), elbow + p.l2 / 2.0 * direction(th1 + th2)])


def link_velocities(q: np.ndarray, qd: np.ndarray, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """Velocities of the rod centres (2, 2) in m/s and absolute rates (2,) in rad/s."""
    th1, th2 = q
    w1, w2 = qd[0], qd[0] + qd[1]

    def d(angle):  # d e/dα
        return np.array([-np.cos(angle), -np.sin(angle)])

    v1 = p.l1 / 2.0 * w1 * d(th1)
    v2 = p.l1 * w1 * d(th1) + p.l2 / 2.0 * w2 * d(th1 + th2)
    return np.array([v1, v2]), np.array([w1, w2])


def elbow_and_tip(q: np.ndarray, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """World positions of the elbow and of the free tip, m."""
    elbow = p.l1 * direction(q[0])
    return elbow, elbow + p.l2 * direction(q[0] + q[1])


def mass_matrix(q: np.ndarray, p: Params) -> np.ndarray:
    """``M(q)`` of the module docstring, (2, 2), kg·m²."""
    a = p.m2 * p.l1 * p.l2 / 2.0
    c2 = np.cos(q[1])
    m22 = p.m2 * p.l2**2 / 3.0
    return np.array([
        [p.m1 * p.l1**2 / 3.0 + p.m2 * (p.l1**2 + p.l2**2 / 3.0) + 2.0 * a * c2, m22 + a * c2],
        [m22 + a * c2, m22],
    ])


def mass_matrix_and_bias(q: np.ndarray, qd: np.ndarray, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """``(M(q), h(q, q̇))`` of the module docstring, (2, 2) and (2,)."""
    th1, th2 = q
    w1, w2 = qd
    a = p.m2 * p.l1 * p.l2 / 2.0
    s2 = np.sin(th2)
    M = mass_matrix(q, p)
    top = p.g * p.m2 * p.l2 / 2.0 * np.sin(th1 + th2)
    h = np.array([
        -a * s2 * (2.0 * w1 * w2 + w2**2) - p.g * (p.m1 / 2.0 + p.m2) * p.l1 * np.sin(th1) - top,
        a * s2 * w1**2 - top,
    ])
    return M, h


def accelerations(q: np.ndarray, qd: np.ndarray, tau: np.ndarray, p: Params) -> np.ndarray:
    """``q̈ = M⁻¹ (τ − h)`` (2,) under joint torques ``tau`` (2,) N·m."""
    M, h = mass_matrix_and_bias(q, qd, p)
    return np.linalg.solve(M, np.asarray(tau, dtype=np.float64) - h)


def rhs(p: Params, tau: Callable[[float, np.ndarray], np.ndarray]) -> Callable[[float, np.ndarray], np.ndarray]:
    """ODE right-hand side ``f(t, x)`` for ``x = (θ₁, θ₂, θ̇₁, θ̇₂)`` under ``tau(t, x)``."""

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:], accelerations(x[:2], x[2:], tau(t, x), p)])

    return f


def energy(q: np.ndarray, qd: np.ndarray, p: Params) -> float:
    """Kinetic plus potential energy (J), zero potential at the base height."""
    M, _ = mass_matrix_and_bias(q, qd, p)
    centres = link_centres(q, p)
    return float(0.5 * qd @ M @ qd + p.g * (p.m1 * centres[0, 1] + p.m2 * centres[1, 1]))


def energy_and_tip_height(q: np.ndarray, qd: np.ndarray, p: Params) -> tuple[float, float]:
    """``(energy(q, qd, p), elbow_and_tip(q, p)[1][1])`` (J, m) in one pass, for the env's
    per-step metrics: the same floating-point operations on the same values, so the same
    bits, without the bias vector and the intermediate position arrays."""
    th1, th2 = q
    c1, c12 = np.cos(th1), np.cos(th1 + th2)
    potential = p.g * (p.m1 * (p.l1 / 2.0 * c1) + p.m2 * (p.l1 * c1 + p.l2 / 2.0 * c12))
    return float(0.5 * qd @ mass_matrix(q, p) @ qd + potential), float(p.l1 * c1 + p.l2 * c12)


def body_torques(tau: np.ndarray) -> np.ndarray:
    """Torques on links 1, 2 (N·m, counter-clockwise) equivalent to ``(τ₁, τ₂)``; the base
    takes −τ₁. By virtual work ``τ₁ δθ₁ + τ₂ δθ₂ = (τ₁ − τ₂) δα₁ + τ₂ δα₂`` (α absolute)."""
    tau1, tau2 = tau
    return np.array([tau1 - tau2, tau2])


def sinusoid_reference(t: float, amplitude: np.ndarray, frequency: float, phase: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q_d = A sin(Ω t + ψ)`` and its first two derivatives, each (2,) (rad, rad/s, rad/s²).

    Args:
        amplitude: ``A`` (2,), rad. frequency: Ω, rad/s. phase: ψ (2,), rad (the lecture's
        out-of-phase motion: ψ₂ − ψ₁ = π).
    """
    A = np.asarray(amplitude, dtype=np.float64)
    arg = frequency * t + np.asarray(phase, dtype=np.float64)
    return A * np.sin(arg), A * frequency * np.cos(arg), -A * frequency**2 * np.sin(arg)


__all__ = ["Params", "Task", "TASKS", "DEPRECATED_TASKS", "observation_layout", "ACTUATED", "direction", "link_centres", "link_velocities", "elbow_and_tip",
           "mass_matrix", "mass_matrix_and_bias", "accelerations", "rhs", "energy", "energy_and_tip_height", "body_torques", "sinusoid_reference"]
