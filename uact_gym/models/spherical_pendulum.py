"""Spherical pendulum on a puck (Shiriaev, Freidovich, Gusev, ACC 2009, slide 27; spec
``docs/reference/spherical_pendulum.md``).

A puck of mass ``M`` slides without friction on the horizontal plane (position ``x₁, x₂``,
forces ``u₁, u₂``); a point bob of mass ``m`` on a massless rod of length ``l`` hangs from
it by a two-axis (Cardan) joint with angles ``ε₁, ε₂``. The bob direction is
``r = (sin ε₁ cos ε₂, sin ε₂, cos ε₁ cos ε₂)``, i.e. ``R = R_y(ε₁) R_x(−ε₂)`` applied to the
upward vertical: ε₁ tilts about the y axis (towards +x), ε₂ then about the tilted −x axis
(towards +y); ``ε₁ = ε₂ = 0`` is upright. Lagrangian (c_i = cos ε_i, s_i = sin ε_i)::

    L = ½ M (ẋ₁² + ẋ₂²) + ½ m [ẋ₁² + ẋ₂² + l² (ε̇₁² c₂² + ε̇₂²)
        + 2 l ẋ₁ (ε̇₁ c₁ c₂ − ε̇₂ s₁ s₂) + 2 l ẋ₂ ε̇₂ c₂] − m g l c₁ c₂

Coordinates ``q = [x₁, x₂, ε₁, ε₂]`` (m, m, rad, rad), state ``s = [q, q̇]``.

Target orbit (spec): VHC ``x₁ = c ε₁``, ``x₂ = 0``, ``ε₂ = 0`` with generator ``θ = ε₁``, a
swing in the x₁–z plane; the ε₁ equation reduces to the cart-pendulum's
``α = m l (l + c cos θ)``, ``β = 0``, ``γ = −m g l sin θ``, the ε₂ equation is trivial
(ε₂ is the second passive degree of freedom, stabilized through the transverse dynamics).

The task (``UAct/SphericalPendulum``): :class:`Task`; its observation, the state itself:
:func:`observation_layout`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar, Mapping

import numpy as np

from uact_gym.models._params import Bound, ModelParams, POSITIVE
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout
from uact_gym.models.orbits import AffineConstraint, OrbitTask, ReducedDynamics, VHCOrbit, solve_for_period

#: the observation blocks that make up the state ``s = [q, q̇]``, in order
STATE_BLOCKS = ("puck_position", "angles", "puck_velocity", "angle_rates")


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters of the puck and pendulum."""

    M: float = 1.0  #: puck mass, kg
    m: float = 1.0  #: bob mass, kg
    l: float = 1.0  #: rod length (joint to bob), m
    g: float = 9.81  #: gravitational acceleration, m/s²

    _bounds = {"M": POSITIVE, "m": POSITIVE, "l": POSITIVE, "g": POSITIVE}


@dataclasses.dataclass(frozen=True)
class Task(OrbitTask):
    """The planar-swing task (``UAct/SphericalPendulum``): the orbit :func:`planar_orbit`
    of amplitude ``amplitude`` and period ``period`` in the x₁–z plane; the shared settings
    are :class:`~uact_gym.models.orbits.OrbitTask`'s (here ε₁ ~ U(±angle_spread),
    x₁, x₂ ~ U(±position_spread))."""

    angle_spread: float = 0.25
    position_spread: float = 0.3
    #: start spread of the out-of-plane angle: ε₂ ~ U(±out_of_plane_spread), rad
    out_of_plane_spread: float = 0.08
    #: |ε₁| or |ε₂| beyond which the pendulum has fallen, rad, in (amplitude, π/2)
    max_tilt: float = 0.8
    #: half-size of the square arena, m: |x₁| or |x₂| beyond it ends the episode
    arena_half_size: float = 4.0

    #: under ``success="held"``: the largest out-of-plane angle |ε₂| counted as a planar swing, rad
    success_out_of_plane: float = 0.04

    _bounds: ClassVar[Mapping[str, Bound]] = {"success_out_of_plane": POSITIVE}  # with OrbitTask's
    _fall_limit: ClassVar[str] = "max_tilt"
    _workspace: ClassVar[str] = "arena_half_size"
    _shape_tolerance: ClassVar[str] = "success_out_of_plane"

    def _check(self) -> None:
        super()._check()
        self._require("out_of_plane_spread", Bound(0.0, self.max_tilt, low_open=False))

    def target_orbit(self, params: Params) -> VHCOrbit:
        """:func:`planar_orbit` under ``params``."""
        return planar_orbit(params, self.amplitude, self.period)


def observation_layout(task: Task) -> ObservationLayout:
    """The state ``[x₁, x₂, ε₁, ε₂, ẋ₁, ẋ₂, ε̇₁, ε̇₂]``."""
    return layout(
        ObservationBlock("puck_position", 2, "m", "x₁, x₂: the puck's position on the plane"),
        ObservationBlock("angles", 2, "rad", "ε₁ (swing, towards +x), ε₂ (out of the swing plane, towards +y)"),
        ObservationBlock("puck_velocity", 2, "m/s", "ẋ₁, ẋ₂"),
        ObservationBlock("angle_rates", 2, "rad/s", "ε̇₁, ε̇₂"),
    )


class SphericalPendulumOnPuck:
    """``M(q) q̈ + h(q, q̇) = B u`` for ``q = [x₁, x₂, ε₁, ε₂]``, ``u = [u₁, u₂]`` (N).

    Args:
        params: :class:`Params`.
        bob_inertia: moment of inertia of the bob about its own centre, kg·m² (0: the
            point bob of the paper). A spherical bob adds ``½ I_b |ω|²`` with
            ``|ω|² = ε̇₁² + ε̇₂²`` (the Cardan axes are orthogonal), i.e. ``I_b`` on the two
            angle entries of the mass matrix' diagonal and nothing to ``h``.
    """

    n_q = 4
    #: forces act on the puck's two coordinates
    input_matrix = np.vstack([np.eye(2), np.zeros((2, 2))])

    def __init__(self, params: Params, bob_inertia: float = 0.0):
        self.params = params
        self.bob_inertia = float(bob_inertia)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """``M(q)``, shape ``(4, 4)`` (kg, kg·m, kg·m²)."""
        p = self.params
        c1, s1, c2, s2 = math.cos(q[2]), math.sin(q[2]), math.cos(q[3]), math.sin(q[3])
        ml = p.m * p.l
        total = p.M + p.m
        return np.array([
            [total, 0.0, ml * c1 * c2, -ml * s1 * s2],
            [0.0, total, 0.0, ml * c2],
            [ml * c1 * c2, 0.0, ml * p.l * c2 * c2 + self.bob_inertia, 0.0],
            [-ml * s1 * s2, ml * c2, 0.0, ml * p.l + self.bob_inertia],
        ])

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h = C(q, q̇) q̇ + G(q)``, shape ``(4,)`` (N, N, N·m, N·m)."""
        p = self.params
        c1, s1, c2, s2 = math.cos(q[2]), math.sin(q[2]), math.cos(q[3]), math.sin(q[3])
        e1d, e2d = qd[2], qd[3]
        ml = p.m * p.l
        return np.array([
            -ml * (e1d * e1d * s1 * c2 + 2.0 * e1d * e2d * s2 * c1 + e2d * e2d * s1 * c2),
            -ml * e2d * e2d * s2,
            -ml * c2 * (2.0 * p.l * e1d * e2d * s2 + p.g * s1),
            ml * s2 * (p.l * e1d * e1d * c2 - p.g * c1),
        ])

    def accelerations(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹(B u − h)``, shape ``(4,)``; ``u`` in N, shape ``(2,)``."""
        return np.linalg.solve(self.mass_matrix(q), self.input_matrix @ np.asarray(u, float) - self.bias(q, qd))

    def rhs(self, t: float, state: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``ṡ`` for ``solve_ivp`` with constant forces ``u`` (N)."""
        return np.concatenate([state[4:], self.accelerations(state[:4], state[4:], u)])

    def bob_position(self, state: np.ndarray) -> np.ndarray:
        """Bob position relative to the puck's start plane, m, shape ``(3,)``."""
        p = self.params
        x1, x2, e1, e2 = state[:4]
        return np.array([x1 + p.l * math.sin(e1) * math.cos(e2), x2 + p.l * math.sin(e2), p.l * math.cos(e1) * math.cos(e2)])

    def energy(self, state: np.ndarray) -> float:
        """Total mechanical energy (J), zero potential at the joint height."""
        q, qd = state[:4], state[4:]
        p = self.params
        kinetic = 0.5 * qd @ self.mass_matrix(q) @ qd
        return float(kinetic + p.m * p.g * p.l * math.cos(q[2]) * math.cos(q[3]))


def planar_constraint(c: float) -> AffineConstraint:
    """VHC ``x₁ = c ε₁``, ``x₂ = 0``, ``ε₂ = 0``; generator ε₁ (index 2 of q)."""
    return AffineConstraint(generator=2, slope=[float(c), 0.0, 1.0, 0.0])


@functools.lru_cache(maxsize=64)
def planar_slope(params: Params, amplitude: float, period: float) -> float:
    """The slope ``c`` (m/rad) whose planar orbit through ``ε₁ = amplitude`` has ``period``
    (``c < −l / cos(amplitude)`` keeps α ≠ 0 on the orbit)."""
    if not 0.0 < amplitude < math.pi / 2:
        raise ValueError(f"amplitude must be in (0, π/2) rad, got {amplitude!r}")
    system = SphericalPendulumOnPuck(params)

    def period_of(c: float) -> float:
        return ReducedDynamics(system, planar_constraint(c), equation=0).integrate_period(amplitude)[0]

    limit = -params.l / math.cos(amplitude)
    far = -params.l - params.g * (2.0 * period) ** 2 / (4 * math.pi**2)
    return solve_for_period(period_of, period, (min(far, limit - 1.0), limit * (1.0 + 1e-6)))


@functools.lru_cache(maxsize=64)
def planar_orbit(params: Params, amplitude: float = 0.2, period: float = 5.0) -> VHCOrbit:
    """The planar target orbit (cached per arguments); equation 0 is the ε₁ equation."""
    c = planar_slope(params, float(amplitude), float(period))
    return VHCOrbit(SphericalPendulumOnPuck(params), planar_constraint(c), float(amplitude), equation=0)


__all__ = ["Params", "Task", "observation_layout", "STATE_BLOCKS", "SphericalPendulumOnPuck", "planar_constraint", "planar_slope", "planar_orbit"]
