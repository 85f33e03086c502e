"""``UAct/CartPendulumSync-v0``: N identical cart-pendulums oscillating in synchrony about
the upright (Shiriaev, Freidovich, Gusev, ACC 2009, slides 28–29), in pymunk."""

from __future__ import annotations

from typing import Any

import numpy as np
import pymunk

from uact_gym.envs.base import OBSERVATION_DTYPE
from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.envs.orbit_task import OrbitTaskEnv, mean_square
from uact_gym.envs.pymunk_base import PymunkEnv, chipmunk, cp_vect
from uact_gym.models import cart_pendulum as model

#: drawing sizes relative to the rod length l (the dynamics do not depend on them)
_CART_SIZE = (0.3, 0.12)
_BOB_RADIUS = 0.06
_TRACK_SPACING = 1.6
#: the groove is this much longer than the documented track, so the episode ends (cart
#: left its track) before the groove's end could act as a stop
_GROOVE_MARGIN = 1.25
#: no two shapes of the scene ever collide: the systems share nothing physically
_NO_COLLISIONS = pymunk.ShapeFilter(group=1)
_ORIGIN = cp_vect(0.0, 0.0)  # a cart's force acts at its body origin


class CartPendulumSyncEnv(OrbitTaskEnv, PymunkEnv):
    """
    ## Description

    ``n_carts`` identical cart-pendulums, each a cart of mass ``M`` on its own horizontal
    track carrying a point bob of mass ``m`` on a massless rod of length ``l``
    (A. Shiriaev, L. Freidovich, S. Gusev, *Transverse linearization for controlled
    mechanical systems with several passive degrees of freedom*, ACC 2009 / IEEE TAC 2010).
    The systems share nothing physically (in pymunk no shape collides with another); the
    task is to make all pendulums oscillate **in synchrony** about their upright
    equilibria on the target orbit of amplitude ``amplitude`` and period ``period``: the
    periodic solution of the virtual holonomic constraints ``x_i = c θ₁``, ``θ_i = θ₁``
    (``uact_gym.models.cart_pendulum.sync_orbit``; ``c ≈ −7.29`` m/rad for the defaults).

    pymunk simulates each cart as a body of infinite moment held on its track by a
    ``GrooveJoint`` and each bob as a small disc of mass ``m`` joined to the cart centre
    by a ``PinJoint`` of length ``l`` (a massless rod; the pin acts at the disc's centre,
    so the disc's own rotation is decoupled). θ_i is measured from the upward vertical,
    positive with the bob on the cart's +x side.

    ## Action Space

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | i   | horizontal force on cart i+1 | -force_limit | force_limit | N |

    ## Observation Space

    ``4 N`` float32 entries, the state: ``[x_1..x_N, θ_1..θ_N, ẋ_1..ẋ_N, θ̇_1..θ̇_N]``, in the
    named blocks of ``models.cart_pendulum.observation_layout`` (``env.observation_layout``).

    | Num | Block | Observation | Unit |
    |-----|-------|-------------|------|
    | 0..N−1 | ``x`` | cart positions x_i on their tracks | m |
    | N..2N−1 | ``theta`` | pendulum angles θ_i from the upward vertical | rad |
    | 2N..3N−1 | ``x_dot`` | cart velocities | m/s |
    | 3N..4N−1 | ``theta_dot`` | pendulum rates | rad/s |

    ``info["state"]`` is the same vector in float64.

    ## Rewards

    ``0.3 (1 − mean((θ_i / max_angle)²)) + 0.7 exp(−d / distance_scale) − force_cost ·
    mean((u_i / force_limit)²)`` per step, in ``[−force_cost, 1]`` (the first term rewards
    staying up at all, the second being on the orbit), with ``d`` the orbit distance ``‖x⊥‖₂`` of the transverse
    coordinates ``x⊥ = [I, y, ẏ]`` of the target orbit (``I`` the conserved quantity of the
    reduced dynamics, rad²/s²; ``y = [x_i − c θ₁, θ_j − θ₁]``, m and rad; ``ẏ``): zero
    exactly on the synchronous orbit. Terms in ``info["reward_terms"]``.

    ``reward="approach"``, ``"swing"``, ``"swing_approach"``, ``"upright_swing"`` and
    ``"upright_measured"`` are the orbit tasks' alternatives, all in ``[0, 1]``: a broad
    distance term in place of the uprightness, the terms gated by the swing's amplitude
    error, both, or the uprightness term kept beside a gated broad one, the gate read from
    the orbit through (θ, θ̇) or from the measured swing's turning points (formulas, why, and what PPO made of them:
    ``uact_gym.envs.orbit_task``).

    ``info["metrics"]``: ``orbit_distance`` (d), ``sync_error`` (max_i θ_i − min_i θ_i,
    rad), ``amplitude`` (mean over pendulums of the amplitude of the reduced-dynamics
    orbit through (θ_i, θ̇_i), rad; equals ``amplitude`` on the target), ``phase`` (orbit
    time of the state's Poincaré section over the period, in [0, 1)).

    ## Starting State

    θ_i ~ U(±angle_spread), θ̇_i ~ U(±rate_spread), x_i ~ U(±position_spread), ẋ_i = 0,
    independently for each system.

    ## Episode End

    Terminated when a pendulum leans beyond ``max_angle`` (``info["failure"] =
    "pendulum fell"``), a cart leaves its track |x_i| > ``track_half_length`` ("cart left
    its track") or the simulation diverges. Truncated after ``episode_time``.
    ``info["is_success"]``: orbit distance below ``success_distance`` (v0); the requested
    synchronous swing held for one period (v1, see the Version History).

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``n_carts`` | 3 | number N of cart-pendulums |
    | ``amplitude`` | 0.2 | amplitude of the target oscillation, rad |
    | ``period`` | 5.0 | period of the target oscillation, s |
    | ``force_limit`` | 10.0 | bound on each cart force, N (the reference peaks at ≤ 6.5 N from the default spread) |
    | ``angle_spread``, ``rate_spread``, ``position_spread`` | 0.1, 0.1, 0.1 | start spread, rad, rad/s, m |
    | ``max_angle`` | 0.8 | |θ_i| beyond which a pendulum has fallen, rad |
    | ``track_half_length`` | 4.0 | m |
    | ``distance_scale`` | 0.1 | orbit distance giving reward e⁻¹ |
    | ``reward`` | ``"upright_orbit"`` | the per-step reward: ``"upright_orbit"`` (above), ``"approach"``, ``"swing"``, ``"swing_approach"``, ``"upright_swing"`` or ``"upright_measured"`` (below; the last needs ``success="held"``) |
    | ``approach_scale`` | 1.0 | under ``reward="approach"``, ``"swing_approach"``, ``"upright_swing"``, ``"upright_measured"``: orbit distance giving the broad term e⁻¹ |
    | ``swing_scale`` | 0.2 | under ``reward="swing"``, ``"swing_approach"``, ``"upright_swing"``: mean relative amplitude error giving the swing gate e⁻¹; under ``"upright_measured"`` the mean of the measured amplitude's and period's relative errors |
    | ``force_cost`` | 0.05 | weight of the force term |
    | ``success_distance`` | 0.02 | orbit distance counted as success (v0) |
    | ``success_amplitude``, ``success_period`` | 0.2, 0.15 | relative errors of each swing's measured amplitude and period counted as on task (v1) |
    | ``success_sync`` | 0.04 | spread max θ_i − min θ_i counted as synchronized, rad (v1) |
    | ``control_period`` | 0.01 | s |
    | ``substeps`` | 20 | pymunk steps per control period (0.5 ms: pymunk's first-order step leaves an orbit-distance floor ≈ 16·step/s, ≈ 8e-3) |
    | ``solver_iterations`` | 30 | pymunk's constraint-solver iterations per step |
    | ``episode_time`` | 20.0 | s (four periods) |
    | physical parameters | see ``models.cart_pendulum.Params`` | ``M, m, l, g`` |

    The task settings are the fields of ``models.cart_pendulum.Task`` (``env.task``); all
    but ``n_carts`` (it sizes the spaces) may change for one episode:
    ``reset(options={"task": {"amplitude": 0.15}})``.

    ``gymnasium.make("UAct/CartPendulumSync-v0", n_carts=5, amplitude=0.15, m=0.5)``

    ## Version History

    * v0: initial version.
    * v0, revised in the same release: the same observations, rewards and episode ends from the
      same seeds and actions; only inputs that used to fail late or silently changed (checked
      types, finite observation bounds, copies that continue the episode, a non-finite
      observation ending the episode instead of leaving the env, uniform ``info`` keys).
    * v1: ``info["is_success"]`` is the task, measured from the swing and held for one
      period (``success="held"``, window ``period`` = 5 s; ``info["metrics"]["held_time"]``
      says for how long): at every step of the last period each pendulum's last amplitude
      (half the distance between its last maximum and minimum; a turn counts once θ_i is
      back by a quarter of ``amplitude``) is within ``success_amplitude`` = 20 % of
      ``amplitude``, its last period (between its last two maxima, or minima) within
      ``success_period`` = 15 % of ``period``, its last turn at most 0.75 periods old, and
      the spread max θ_i − min θ_i below ``success_sync`` = 0.04 rad. Why the swing and not
      the orbit distance: the paper's transverse-linearization controller stabilizes the
      orbit of its own (nominal) model; the distance is measured from the true model's
      orbit, which under a model error is another one that no controller built on the
      nominal model aims at. So v0 scored 0/10 under ±10 % on any parameter, even where
      the requested swing was kept (l ±10 %: 0.18/0.22 rad at 4.93/5.06 s, synchronized
      to 0.014 rad; v1: 10/10). Why these numbers (reference controller, seeds 0–9): nominal
      it holds the amplitude within 0.1 %, the period within 0.2 % and the spread below
      about 1e-4 rad; under 5 % action noise (σ = 0.5 N) the swing wanders — amplitude within
      19 %, period within 11 %, spread up to 0.035 rad — visibly the requested synchronous
      swing: v1 10/10 (v0 0/10). 0.04 rad is a fifth of the amplitude, a lag of about 3 %
      of a period (a quarter-period lag spreads the angles by ≈ 0.28 rad). What does not
      count: with M or m −10 % the closed loop settles on a swing of 0.11–0.13 rad, with
      M or m +10 % on 0.31–0.38 rad, with g −10 % on 0.07–0.09 rad (periods 4.4–5.7 s),
      with g +10 % a cart leaves its track, and with all four drawn in ±10 % the swing
      is off by more than 20 % or a cart leaves its track: the controller's feed-forward and gains are
      the nominal model's, so these are real misses of the task and count 0/10 under v1 as
      under v0; zero or random forces let a pendulum fall within a second. Observations,
      actions, rewards and episode ends are those of v0.
    * v0 and v1, revised: the reward's exponential is ``math.exp`` (the C library's), which
      is what NumPy's ``np.exp`` computes on every CPU without AVX-512 (tests/test_fast_paths.py);
      where NumPy ran its AVX-512 kernel instead, the ``orbit`` term now differs in about 5 %
      of steps by 1 ulp of the exponential (at most 2 ulp of the term, the reward by at most
      1 ulp): within NumPy's own spread across CPUs, so no new version. Observations, actions,
      states, metrics and episode ends are unchanged bit for bit.
    * v0 and v1, revised: the ``amplitude`` metric (mean over the pendulums) lies in [0, 0.8]:
      a pendulum whose reduced orbit leaves the table of reduced orbits (|θ| up to
      ``max_angle``) counts the table's edge, where it could count 7.7 or −5 rad, and one
      within 0.01 of rest its true small amplitude, not −0.009 or 2.7 rad (a Newton step
      leaving its bracket; tests/test_orbits_transverse.py). Only ``metrics.amplitude`` of
      such states changes (the reference controller's rollouts are bit for bit the same).
      Added: ``reward="approach"`` and ``reward="swing"`` (task fields; the default reward is
      unchanged), then ``reward="swing_approach"`` and ``reward="upright_swing"``, then
      ``reward="upright_measured"`` (v1 only: its gate reads the held success's swing meter).
    """

    params_cls = model.Params
    task_cls = model.Task
    layout_of = staticmethod(model.observation_layout)
    option_defaults = {"control_period": 0.01, "substeps": 20, "solver_iterations": 30, "episode_time": 20.0}
    reference_controller = "cart_pendulum_sync_transverse"
    #: what ``apply_wrench`` (and the push wrappers) may push: the first cart's bob or cart
    disturbance_bodies = ("bob", "cart")
    metric_reductions = {"orbit_distance": "final", "sync_error": "final", "amplitude": "final", "phase": "final"}
    log_scale_metrics = ("orbit_distance", "sync_error")

    def _configure(self) -> None:
        """The orbit (:class:`OrbitTaskEnv`), the names of the ``4 N`` state entries and
        ``N`` forces, and the drawn extent of the ``N`` tracks."""
        super()._configure()
        n, l, half = self.task.n_carts, self.params.l, self.task.track_half_length
        self.state_names = tuple(f"{name}_{i}" for name in ("x", "theta", "x_dot", "theta_dot") for i in range(1, n + 1))
        self.action_names = tuple(f"force_{i}" for i in range(1, n + 1))
        self.view_extent = (-half, half, -(n - 1) * _TRACK_SPACING * l - 0.4 * l, 1.3 * l)

    # ------------------------------------------------------------------ task
    def _action_bound(self) -> np.ndarray:
        return np.full(self.task.n_carts, self.task.force_limit)

    def _initial_state(self) -> np.ndarray:
        task, rng = self.task, self.np_random
        n = task.n_carts
        return np.concatenate([
            rng.uniform(-task.position_spread, task.position_spread, n),
            rng.uniform(-task.angle_spread, task.angle_spread, n),
            np.zeros(n),
            rng.uniform(-task.rate_spread, task.rate_spread, n),
        ])

    def _observation(self, state: np.ndarray) -> np.ndarray:
        return state.astype(OBSERVATION_DTYPE)  # np.asarray(state, dtype=np.float32), cheaper (a new array either way)

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        n = self.task.n_carts
        theta = state[n : 2 * n].tolist()  # plain floats: n is small, NumPy's per-call cost dominates
        return Metrics({  # the base takes it as it is (no search for Deferred values)
            **self._orbit_metrics(state),
            "sync_error": max(theta) - min(theta),
            "amplitude": Deferred(_mean_amplitude, self.orbit, theta, state[3 * n :]),  # when read
        })

    def _swing_angles(self, state: np.ndarray) -> list[float]:
        n = self.task.n_carts
        return state[n : 2 * n].tolist()

    def _shape_error(self, state: np.ndarray, angles: list[float]) -> float:
        return max(angles) - min(angles)

    def _swing_amplitudes(self, state: np.ndarray) -> list[float]:
        n = self.task.n_carts
        return self.orbit.amplitudes_of(state[n : 2 * n], state[3 * n :])

    def _tilt_fraction(self, state: np.ndarray) -> float:
        n = self.task.n_carts
        return mean_square(state[n : 2 * n], self.task.max_angle)

    def _failure(self, state: np.ndarray) -> str | None:
        # on floats: the state is finite here, so "any |v| > limit" is "max |v| > limit"
        task = self.task
        n = task.n_carts
        values = state[: 2 * n].tolist()
        if max(map(abs, values[n:])) > task.max_angle:
            return "pendulum fell"
        if max(map(abs, values[:n])) > task.track_half_length:
            return "cart left its track"
        return None

    # ------------------------------------------------------------------ pymunk scene
    def _track_height(self, i: int) -> float:
        return -i * _TRACK_SPACING * self.params.l

    def _build_space(self, space: pymunk.Space) -> None:
        p = self.params
        space.gravity = (0.0, -p.g)
        half = self.task.track_half_length
        groove = _GROOVE_MARGIN * half
        self.carts, self.bobs = [], []
        for i in range(self.task.n_carts):
            y = self._track_height(i)
            track = pymunk.Segment(space.static_body, (-half, y), (half, y), 0.01 * p.l)
            track.colour = (150, 150, 150)
            cart = pymunk.Body(p.M, float("inf"))  # slides, never turns
            cart.position = (0.0, y)
            box = pymunk.Poly.create_box(cart, (_CART_SIZE[0] * p.l, _CART_SIZE[1] * p.l))
            bob = pymunk.Body(p.m, 0.5 * p.m * (_BOB_RADIUS * p.l) ** 2)
            bob.position = (0.0, y + p.l)
            disc = pymunk.Circle(bob, _BOB_RADIUS * p.l)
            for shape in (track, box, disc):
                shape.filter = _NO_COLLISIONS
            rail = pymunk.GrooveJoint(space.static_body, cart, (-groove, y), (groove, y), (0.0, 0.0))
            rod = pymunk.PinJoint(cart, bob, (0.0, 0.0), (0.0, 0.0))
            space.add(track, cart, box, bob, disc, rail, rod)
            self.carts.append(cart)
            self.bobs.append(bob)

    def _disturbance_target(self, name: str) -> pymunk.Body:
        return (self.bobs if name == "bob" else self.carts)[0]

    def _hold(self, action: np.ndarray) -> list[tuple[Any, Any]]:
        # once per control period: each cart's Chipmunk body and its force (N, as a cpVect:
        # the same doubles as the tuple (force, 0.0), without cffi converting it every substep)
        return [(cart._body, cp_vect(force, 0.0)) for cart, force in zip(self.carts, action.tolist())]

    def _apply_forces(self, held: list[tuple[Any, Any]]) -> None:
        # cart.apply_force_at_local_point(force, (0, 0)) at every substep, as the C call it makes
        apply = chipmunk.cpBodyApplyForceAtLocalPoint
        for body, force in held:
            apply(body, force, _ORIGIN)

    def get_state(self) -> np.ndarray:
        # the bodies' positions and velocities as pymunk reads them (cpBodyGetPosition...),
        # without building a Vec2d for each
        position, velocity = chipmunk.cpBodyGetPosition, chipmunk.cpBodyGetVelocity
        x, rod_x, rod_y, x_dot, theta_dot = [], [], [], [], []
        for cart, bob in zip(self.carts, self.bobs):
            cart, bob = cart._body, bob._body
            cp, cv, bp, bv = position(cart), velocity(cart), position(bob), velocity(bob)
            rx, ry, vx, vy = bp.x - cp.x, bp.y - cp.y, bv.x - cv.x, bv.y - cv.y
            x.append(cp.x)
            rod_x.append(rx)
            rod_y.append(ry)
            x_dot.append(cv.x)
            theta_dot.append((vx * ry - vy * rx) / (rx * rx + ry * ry))
        # every θ in one np.arctan2 call: its loop gives each the bits of a call per cart
        # (tests/test_fast_paths.py), at one call's cost
        theta = np.arctan2(rod_x, rod_y).tolist()
        return np.array(x + theta + x_dot + theta_dot, dtype=np.float64)

    def set_state(self, state: np.ndarray) -> None:
        n, l = self.task.n_carts, self.params.l
        for i, (cart, bob) in enumerate(zip(self.carts, self.bobs)):
            x, theta, x_dot, theta_dot = (float(state[j * n + i]) for j in range(4))
            cart.position = (x, self._track_height(i))
            cart.velocity = (x_dot, 0.0)
            bob.position = (x + l * np.sin(theta), self._track_height(i) + l * np.cos(theta))
            bob.velocity = (x_dot + l * theta_dot * np.cos(theta), -l * theta_dot * np.sin(theta))
            bob.angle, bob.angular_velocity = 0.0, 0.0

    def _draw_extras(self, draw, to_pixels) -> None:
        for cart, bob in zip(self.carts, self.bobs):
            draw.line([to_pixels(*cart.position), to_pixels(*bob.position)], fill=(60, 60, 60), width=2)


def _mean_amplitude(orbit, theta: list[float], theta_dot: np.ndarray) -> dict[str, float]:
    """The ``amplitude`` metric: the mean over the pendulums of ``orbit.amplitudes_of``, rad."""
    return {"amplitude": sum(orbit.amplitudes_of(theta, theta_dot)) / len(theta)}


__all__ = ["CartPendulumSyncEnv"]
