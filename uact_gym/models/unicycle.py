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
import math
from typing import ClassVar, Mapping

import numpy as np

from uact_gym.models._params import Bound, ModelParams, NONNEGATIVE, POSITIVE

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
