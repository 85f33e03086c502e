"""Reference controllers of ``UAct/CartPendulumSync-v0`` and ``UAct/SphericalPendulum-v0``.

Shiriaev, Freidovich, Gusev (ACC 2009 / IEEE TAC 2010): transverse linearization along the
orbit of the virtual holonomic constraints and periodic LQR (the machinery is
:mod:`uact_gym.baselines.transverse`). The slides give neither constraints nor weights;
the ones here are those of the specs (``docs/reference/cart_pendulum_sync.md``,
``docs/reference/spherical_pendulum.md``), verified in the tests:

* cart-pendulums: ``x⊥ = [δI, y_x1..N, y_θ2..N, ẏ…]``,
  ``Q = diag(200, 1·N, 10·(N−1), 1·N, 1·(N−1))``, ``R = I_N``. The spec's weight on δI is
  50 (closed-loop multipliers ≤ 0.25, as it says, checked in the tests); 200 makes the
  largest multiplier 0.05 and, from starts with less energy than the orbit (where the
  authority over I, ∝ θ̇, is small), reaches the amplitude within 3·10⁻³ rad after two
  periods instead of leaving it 7·10⁻³ short after three, at the same peak force (≈ 6.5 N);
* spherical pendulum: ``x⊥ = [δI, y_x1, y_x2, ε₂, ẏ…]``, ``Q = diag(50, 1, 1, 10, 1, 1, 1)``,
  ``R = I₂``.

The design (linearization, Riccati, Floquet) is cached per (params, orbit, weights).
"""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

from uact_gym.baselines.transverse import (FeedbackTransform, OrbitalStabilizer, TransverseDesign, design,
                                          transverse_linearization)
from uact_gym.models import cart_pendulum, spherical_pendulum
from uact_gym.models.interface import ControlSpec

#: weights (state order as in the module docstring); the spec's I weight is 50
I_WEIGHT = 50.0
CART_I_WEIGHT = 200.0
SYNC_ANGLE_WEIGHT = 10.0
OUT_OF_PLANE_WEIGHT = 10.0
#: orbit samples of the linearization and gain tables
N_SAMPLES = 256


def cart_pendulum_weights(n_carts: int, i_weight: float = CART_I_WEIGHT) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, R)`` for ``n_carts`` systems; ``i_weight`` on δI (the spec's value is 50)."""
    n = n_carts
    q = [i_weight] + [1.0] * n + [SYNC_ANGLE_WEIGHT] * (n - 1) + [1.0] * n + [1.0] * (n - 1)
    return np.diag(q), np.eye(n)


def spherical_pendulum_weights() -> tuple[np.ndarray, np.ndarray]:
    """The spec's ``(Q, R)``."""
    return np.diag([I_WEIGHT, 1.0, 1.0, OUT_OF_PLANE_WEIGHT, 1.0, 1.0, 1.0]), np.eye(2)


def _weights(Q: Sequence[float] | None, R: Sequence[float] | None, default: tuple[np.ndarray, np.ndarray]) -> tuple[tuple, tuple]:
    """Diagonals as hashable tuples (``Q``/``R`` overrides are given as their diagonals)."""
    q = np.diag(default[0]) if Q is None else np.asarray(Q, float)
    r = np.diag(default[1]) if R is None else np.asarray(R, float)
    return tuple(q.tolist()), tuple(r.tolist())


@functools.lru_cache(maxsize=32)
def _pair_linearization(params: cart_pendulum.Params, amplitude: float, period: float,
                        n_samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times, A, B)`` of two synchronized cart-pendulums (numerical, d = 7, m = 2)."""
    orbit = cart_pendulum.sync_orbit(params, 2, amplitude, period)
    return transverse_linearization(orbit, FeedbackTransform(orbit), n_samples)


def _cart_pendulum_blocks(n_carts: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Indices into ``x⊥`` of N systems: the leader's ``[I, y_x1, ẏ_x1]`` and, per follower
    i = 2..N, ``[y_xi, y_θi, ẏ_xi, ẏ_θi]`` (the order of :class:`~uact_gym.models.orbits.VHCOrbit`:
    ``y = [x_1..x_N, θ_2..θ_N] − Φ``, then ``ẏ``)."""
    n = n_carts
    leader = np.array([0, 1, 2 * n])
    followers = [np.array([i, n + i - 1, 2 * n + i - 1, 3 * n + i - 2]) for i in range(2, n + 1)]
    return leader, followers


def cart_pendulum_linearization(params: cart_pendulum.Params, n_carts: int, amplitude: float, period: float,
                                n_samples: int = N_SAMPLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times, A, B)`` of N synchronized cart-pendulums, assembled from the pair N = 2.

    The systems are mechanically independent and identical, and the constraint couples each
    follower i ≥ 2 only to the leader (``x_i = c θ₁``, ``θ_i = θ₁``), so under ``ÿ_a = v``
    the leader's transverse block ``[I, y_x1, ẏ_x1]`` evolves on its own (input ``v₁``) and
    each follower's block ``[y_xi, y_θi, ẏ_xi, ẏ_θi]`` depends on itself, the leader's block,
    ``v₁`` and ``vᵢ``: the same blocks for every follower, and nothing between followers.
    The pair's numerical linearization therefore holds every entry of the N-system one, and
    the build costs the same for every N instead of growing like N³ (the finite differences
    of the full system evaluate a 2N × 2N model 4N + 2N times per orbit sample). The
    assembled ``A``, ``B`` agree with the direct finite differences to their truncation error
    (tested at N = 3).
    """
    times, A2, B2 = _pair_linearization(params, float(amplitude), float(period), int(n_samples))
    if n_carts == 2:
        return times, A2, B2
    lead2, (follow2,) = _cart_pendulum_blocks(2)
    lead, followers = _cart_pendulum_blocks(n_carts)
    d = 4 * n_carts - 1
    A = np.zeros((len(times), d, d))
    B = np.zeros((len(times), d, n_carts))
    A[:, lead[:, None], lead] = A2[:, lead2[:, None], lead2]
    B[:, lead, 0] = B2[:, lead2, 0]
    for i, block in enumerate(followers, start=1):
        A[:, block[:, None], lead] = A2[:, follow2[:, None], lead2]
        A[:, block[:, None], block] = A2[:, follow2[:, None], follow2]
        B[:, block, 0] = B2[:, follow2, 0]
        B[:, block, i] = B2[:, follow2, 1]
    return times, A, B


@functools.lru_cache(maxsize=32)
def cart_pendulum_design(params: cart_pendulum.Params, n_carts: int, amplitude: float, period: float,
                         Q: tuple, R: tuple, n_samples: int = N_SAMPLES) -> TransverseDesign:
    """Cached transverse design of the synchronized cart-pendulums (``Q``, ``R`` diagonals);
    for N ≥ 2 the linearization is assembled from the pair's (:func:`cart_pendulum_linearization`)."""
    orbit = cart_pendulum.sync_orbit(params, n_carts, amplitude, period)
    linearization = None if n_carts < 2 else cart_pendulum_linearization(params, n_carts, amplitude, period, n_samples)
    return design(orbit, np.diag(Q), np.diag(R), n_samples, linearization=linearization)


@functools.lru_cache(maxsize=32)
def spherical_pendulum_design(params: spherical_pendulum.Params, amplitude: float, period: float,
                              Q: tuple, R: tuple, n_samples: int = N_SAMPLES) -> TransverseDesign:
    """Cached transverse design of the planar spherical-pendulum orbit (``Q``, ``R`` diagonals)."""
    orbit = spherical_pendulum.planar_orbit(params, amplitude, period)
    return design(orbit, np.diag(Q), np.diag(R), n_samples)


def make_cart_pendulum_sync_controller(params: cart_pendulum.Params, task: cart_pendulum.Task, spec: ControlSpec, *,
                                       Q: Sequence[float] | None = None, R: Sequence[float] | None = None,
                                       hold_compensation: bool = True, n_samples: int = N_SAMPLES) -> OrbitalStabilizer:
    """Factory for ``UAct/CartPendulumSync-v0``: the orbit of ``task`` (``n_carts``,
    ``amplitude``, ``period``) under ``params``, the state read from ``spec.layout``'s
    blocks :data:`~uact_gym.models.cart_pendulum.STATE_BLOCKS`. ``Q``, ``R``: diagonals
    overriding the spec's weights."""
    n = task.n_carts
    q, r = _weights(Q, R, cart_pendulum_weights(n))
    plan = cart_pendulum_design(params, n, task.amplitude, task.period, q, r, int(n_samples))
    return OrbitalStabilizer(plan, spec.action_low, spec.action_high, layout=spec.layout,
                             state_blocks=cart_pendulum.STATE_BLOCKS, hold_compensation=hold_compensation)


def make_spherical_pendulum_controller(params: spherical_pendulum.Params, task: spherical_pendulum.Task,
                                       spec: ControlSpec, *, Q: Sequence[float] | None = None,
                                       R: Sequence[float] | None = None, hold_compensation: bool = True,
                                       n_samples: int = N_SAMPLES) -> OrbitalStabilizer:
    """Factory for ``UAct/SphericalPendulum-v0``: the orbit of ``task`` (``amplitude``,
    ``period``) under ``params``, the state read from ``spec.layout``'s blocks
    :data:`~uact_gym.models.spherical_pendulum.STATE_BLOCKS`. ``Q``, ``R``: diagonals
    overriding the spec's weights."""
    q, r = _weights(Q, R, spherical_pendulum_weights())
    plan = spherical_pendulum_design(params, task.amplitude, task.period, q, r, int(n_samples))
    return OrbitalStabilizer(plan, spec.action_low, spec.action_high, layout=spec.layout,
                             state_blocks=spherical_pendulum.STATE_BLOCKS, hold_compensation=hold_compensation)


__all__ = [
    "cart_pendulum_weights",
    "spherical_pendulum_weights",
    "cart_pendulum_linearization",
    "cart_pendulum_design",
    "spherical_pendulum_design",
    "make_cart_pendulum_sync_controller",
    "make_spherical_pendulum_controller",
]
