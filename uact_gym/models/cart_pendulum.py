"""N identical, mechanically independent cart-pendulums (Shiriaev, Freidovich, Gusev, ACC 2009,
slides 28–29; spec ``docs/reference/cart_pendulum_sync.md``).

Each system: a cart of mass ``M`` on its own horizontal track (position ``x_i``, force
``u_i``) carrying a point bob of mass ``m`` on a massless rod of length ``l``; ``θ_i`` is
measured from the upward vertical, positive when the bob is on the ``+x`` side of the cart
(bob at ``(x_i + l sin θ_i, l cos θ_i)``). Lagrangian of one system::

    L = ½(M + m) ẋ² + m l cos θ ẋ θ̇ + ½ m l² θ̇² − m g l cos θ

and its Euler–Lagrange equations (the slides' form with M = m = l = 1)::

    (M + m) ẍ + m l cos θ θ̈ − m l sin θ θ̇² = u
    m l cos θ ẍ + m l² θ̈ − m g l sin θ = 0

Coordinates of the array: ``q = [x_1..x_N, θ_1..θ_N]`` (m, rad), state ``s = [q, q̇]``.

The target orbit (spec, "Goal and target orbit"): VHC ``x_i = c θ₁`` for every cart and
``θ_i = θ₁`` (i ≥ 2), motion generator ``θ = θ₁``, reduced dynamics
``α = m l (l + c cos θ)``, ``β = 0``, ``γ = −m g l sin θ``; ``c`` is chosen so the orbit
through the turning point ``θ₀ = amplitude`` has the requested period.

The task (``UAct/CartPendulumSync``): :class:`Task`; its observation, the state itself:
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
STATE_BLOCKS = ("x", "theta", "x_dot", "theta_dot")


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters of one cart-pendulum (all N systems are identical)."""

    M: float = 1.0  #: cart mass, kg
    m: float = 1.0  #: bob mass, kg
    l: float = 1.0  #: rod length (pivot to bob), m
    g: float = 9.81  #: gravitational acceleration, m/s²

    _bounds = {"M": POSITIVE, "m": POSITIVE, "l": POSITIVE, "g": POSITIVE}


@dataclasses.dataclass(frozen=True)
class Task(OrbitTask):
    """The synchronization task (``UAct/CartPendulumSync``): ``n_carts`` pendulums on the
    synchronous orbit :func:`sync_orbit` of amplitude ``amplitude`` and period ``period``;
    the shared settings are :class:`~uact_gym.models.orbits.OrbitTask`'s. ``n_carts`` sizes
    the state, action and observation (it cannot change for one episode)."""

    #: number N of cart-pendulums
    n_carts: int = 3
    #: |θ_i| beyond which a pendulum has fallen, rad, in (amplitude, π/2)
    max_angle: float = 0.8
    #: half-length of each track, m: |x_i| beyond it ends the episode
    track_half_length: float = 4.0
    #: under ``success="held"``: the largest spread max_i θ_i − min_i θ_i of the pendulums'
    #: angles counted as synchronized, rad
    success_sync: float = 0.04

    _bounds: ClassVar[Mapping[str, Bound]] = {"n_carts": Bound(low=1, low_open=False), "success_sync": POSITIVE}  # with OrbitTask's
    _fall_limit: ClassVar[str] = "max_angle"
    _workspace: ClassVar[str] = "track_half_length"
    _shape_tolerance: ClassVar[str] = "success_sync"

    def target_orbit(self, params: Params) -> VHCOrbit:
        """:func:`sync_orbit` of ``n_carts`` systems under ``params``."""
        return sync_orbit(params, self.n_carts, self.amplitude, self.period)


def observation_layout(task: Task) -> ObservationLayout:
    """The state ``[x_1..x_N, θ_1..θ_N, ẋ_1..ẋ_N, θ̇_1..θ̇_N]`` (N = ``task.n_carts``)."""
    n = task.n_carts
    return layout(
        ObservationBlock("x", n, "m", "cart positions x_i on their tracks"),
        ObservationBlock("theta", n, "rad", "pendulum angles θ_i from the upward vertical, + with the bob on the cart's +x side"),
        ObservationBlock("x_dot", n, "m/s", "cart velocities ẋ_i"),
        ObservationBlock("theta_dot", n, "rad/s", "pendulum rates θ̇_i"),
    )


class CartPendulums:
    """Equations of motion of ``n_carts`` independent cart-pendulums, ``M(q) q̈ + h = B u``.

    Args:
        params: :class:`Params`.
        n_carts: N ≥ 1.
    """

    def __init__(self, params: Params, n_carts: int):
        if int(n_carts) != n_carts or n_carts < 1:
            raise ValueError(f"n_carts must be a positive integer, got {n_carts!r}")
        self.params = params
        self.n_carts = int(n_carts)
        n = self.n_carts
        self.n_q = 2 * n
        #: B = [I_N; 0]: force u_i acts on cart i
        self.input_matrix = np.vstack([np.eye(n), np.zeros((n, n))])
        self._cart = np.arange(n)
        self._pend = np.arange(n, 2 * n)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """``M(q)``, shape ``(2N, 2N)``: blocks ``[[(M+m) I, m l diag cos θ], [.., m l² I]]``."""
        p = self.params
        out = np.zeros((self.n_q, self.n_q))
        coupling = p.m * p.l * np.cos(q[self._pend])
        out[self._cart, self._cart] = p.M + p.m
        out[self._pend, self._pend] = p.m * p.l * p.l
        out[self._cart, self._pend] = coupling
        out[self._pend, self._cart] = coupling
        return out

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h = C(q, q̇) q̇ + G(q) = [−m l sin θ θ̇², −m g l sin θ]``, shape ``(2N,)``."""
        p = self.params
        sin = np.sin(q[self._pend])
        return np.concatenate([-p.m * p.l * sin * qd[self._pend] ** 2, -p.m * p.g * p.l * sin])

    def accelerations(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹(B u − h)``, shape ``(2N,)`` (m/s², rad/s²); ``u`` in N, shape ``(N,)``."""
        return np.linalg.solve(self.mass_matrix(q), self.input_matrix @ np.asarray(u, float) - self.bias(q, qd))

    def rhs(self, t: float, state: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``ṡ`` for ``solve_ivp`` with constant forces ``u`` (N), ``s = [q, q̇]``."""
        q, qd = state[: self.n_q], state[self.n_q :]
        return np.concatenate([qd, self.accelerations(q, qd, u)])

    def energy(self, state: np.ndarray) -> float:
        """Total mechanical energy (J), zero potential at the pivot height."""
        p = self.params
        x_dot, th_dot = state[self.n_q :][self._cart], state[self.n_q :][self._pend]
        th = state[self._pend]
        kinetic = 0.5 * (p.M + p.m) * x_dot**2 + p.m * p.l * np.cos(th) * x_dot * th_dot + 0.5 * p.m * p.l**2 * th_dot**2
        return float(np.sum(kinetic + p.m * p.g * p.l * np.cos(th)))

    def bob_positions(self, state: np.ndarray) -> np.ndarray:
        """Bob positions ``(N, 2)`` relative to each track's origin, m."""
        p = self.params
        x, th = state[self._cart], state[self._pend]
        return np.stack([x + p.l * np.sin(th), p.l * np.cos(th)], axis=1)


def sync_constraint(n_carts: int, c: float) -> AffineConstraint:
    """VHC ``x_i = c θ₁``, ``θ_i = θ₁``; generator θ₁ (index N of q)."""
    slope = np.concatenate([np.full(n_carts, float(c)), np.ones(n_carts)])
    return AffineConstraint(generator=n_carts, slope=slope)


@functools.lru_cache(maxsize=64)
def sync_slope(params: Params, amplitude: float, period: float) -> float:
    """The constraint slope ``c`` (m/rad) whose orbit through ``θ₀ = amplitude`` has ``period``.

    Needs ``l + c cos θ < 0`` on the orbit (oscillation about the upright), so
    ``c < −l / cos θ₀``; the search runs from just beyond that limit (short periods)
    towards the small-amplitude estimate ``l + c = −g T²/(4π²)`` for twice the period.
    """
    if not 0.0 < amplitude < math.pi / 2:
        raise ValueError(f"amplitude must be in (0, π/2) rad, got {amplitude!r}")
    single = CartPendulums(params, 1)

    def period_of(c: float) -> float:
        return ReducedDynamics(single, sync_constraint(1, c), equation=0).integrate_period(amplitude)[0]

    limit = -params.l / math.cos(amplitude)
    far = -params.l - params.g * (2.0 * period) ** 2 / (4 * math.pi**2)
    return solve_for_period(period_of, period, (min(far, limit - 1.0), limit * (1.0 + 1e-6)))


@functools.lru_cache(maxsize=64)
def sync_orbit(params: Params, n_carts: int, amplitude: float = 0.2, period: float = 5.0) -> VHCOrbit:
    """The synchronous target orbit of ``n_carts`` systems (cached per arguments)."""
    c = sync_slope(params, float(amplitude), float(period))
    return VHCOrbit(CartPendulums(params, n_carts), sync_constraint(n_carts, c), float(amplitude), equation=0)


__all__ = ["Params", "Task", "observation_layout", "STATE_BLOCKS", "CartPendulums", "sync_constraint", "sync_slope", "sync_orbit"]
