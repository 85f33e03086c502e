"""Periodic orbits from virtual holonomic constraints, and their transverse coordinates.

Reference: A. Shiriaev, L. Freidovich, S. Gusev, "Transverse linearization for controlled
mechanical systems with several passive degrees of freedom", ACC 2009 / IEEE TAC 55(4),
2010 (spec: ``docs/reference/transverse_linearization.md``, steps 1–4 and the section of step 7).

This module is pure mathematics, shared by the envs (orbit-distance metric, phase) and by
``uact_gym.baselines.transverse`` (the transverse linearization and periodic LQR built on
it). For a mechanical system ``M(q) q̈ + C(q, q̇) q̇ + G(q) = B u`` (``q`` in R^n, ``u`` in
R^m, m < n):

1. a virtual holonomic constraint (VHC) ``q = Φ(θ)``, ``θ = q[k]`` the motion generator;
2. reduced dynamics ``α(θ) θ̈ + β(θ) θ̇² + γ(θ) = 0`` (one passive equation, α ≠ 0),
   ``α = B⊥ M(Φ) Φ′``, ``β = B⊥ [C(Φ, Φ′) Φ′ + M(Φ) Φ″]``, ``γ = B⊥ G(Φ)``;
3. its periodic solution ``θ*(t)`` through the turning point ``(θ₀, 0)``, period ``T``
   found by event detection;
4. the quantity ``I(θ, θ̇) = θ̇² − Ψ(θ₀, θ) θ̇₀² + ∫_{θ₀}^{θ} Ψ(s, θ) 2γ(s)/α(s) ds``,
   evaluated as ``I = θ̇² + J(θ)``, ``J′ = −(2β/α) J + 2γ/α``, ``J(θ₀) = −θ̇₀²``
   (the same function: ``J = e^{−B}(Γ − θ̇₀²)`` with ``B = ∫2β/α``, ``Γ = ∫e^{B} 2γ/α``).
   It vanishes exactly on the orbit; along other reduced solutions ``e^{B} I`` is the
   constant (``I`` itself only when β ≡ 0, as for both systems here);
5. transverse coordinates ``x⊥ = [I, y, ẏ]`` (length 2n − 1), ``y = q_E − φ_E(θ)`` over the
   non-generator coordinates ``E``;
6. the moving Poincaré section by the phase angle ``ψ = atan2(−θ̇/ω_s, θ − θ_c)``, which
   increases monotonically along every orbit of the reduced dynamics that encircles the
   centre ``θ_c``; a precomputed table maps ψ to the orbit time ``τ``.

:class:`OrbitTask` is the base of the two systems' ``Task``: the settings every
orbital-stabilization task shares (target amplitude and period, force bound, start spreads,
reward scales, success threshold).

The model interface (:class:`MechanicalSystem`) needs only the mass matrix, the bias
``h(q, q̇) = C(q, q̇) q̇ + G(q)`` (quadratic in q̇: no velocity-linear friction) and a
constant input matrix ``B``. Everything expensive happens once in :class:`VHCOrbit`'s
constructor; its per-state methods are table look-ups costing a few microseconds.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, ClassVar, Mapping, Protocol, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from uact_gym.models._params import NONNEGATIVE, POSITIVE, Bound, ModelTask

#: tolerances for the reduced-dynamics integrations (θ ~ 1 rad, θ̇ ~ 1 rad/s): the orbit is
#: the reference every transverse coordinate is measured from, so it is computed to near
#: machine precision once
_ODE_RTOL = 1e-11
_ODE_ATOL = 1e-12
#: the θ-table of J spans the orbit's range widened by this factor about its centre ...
_TABLE_WIDENING = 4.0
#: ... but stops where |α| falls below this fraction of its smallest value on the orbit
#: (α → 0 is a singularity of the reduced dynamics)
_ALPHA_MARGIN = 0.5
#: Newton steps refining the inverse of J (each squares the error of the linear guess)
_NEWTON_STEPS = 2


class MechanicalSystem(Protocol):
    """``M(q) q̈ + h(q, q̇) = B u`` with ``h = C(q, q̇) q̇ + G(q)`` quadratic in ``q̇``.

    Attributes:
        input_matrix: ``B``, constant, shape ``(n, m)``, full column rank.
    """

    input_matrix: np.ndarray

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """``M(q)``, shape ``(n, n)``, symmetric positive definite."""

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h(q, q̇) = C(q, q̇) q̇ + G(q)``, shape ``(n,)``."""


def accelerations(system: MechanicalSystem, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``q̈ = M(q)⁻¹ (B u − h(q, q̇))``, shape ``(n,)``."""
    return np.linalg.solve(system.mass_matrix(q), system.input_matrix @ np.asarray(u, float) - system.bias(q, qd))


def annihilator(input_matrix: np.ndarray) -> np.ndarray:
    """``B⊥`` with ``B⊥ B = 0``, shape ``(n − m, n)``.

    For ``B`` whose rows are zero on the passive coordinates (the usual case: forces act
    on some coordinates directly) this is the passive rows of the identity, so each row
    of ``B⊥ (M q̈ + h)`` is one passive Euler–Lagrange equation; otherwise an orthonormal
    basis of the left null space.
    """
    B = np.asarray(input_matrix, float)
    n, m = B.shape
    passive = np.flatnonzero(np.all(B == 0.0, axis=1))
    if len(passive) == n - m and np.linalg.matrix_rank(B[np.any(B != 0.0, axis=1)]) == m:
        return np.eye(n)[passive]
    u, s, _ = np.linalg.svd(B)
    return u[:, m:].T


class VirtualConstraint:
    """A VHC ``q = Φ(θ)`` with ``θ = q[generator]`` (so ``φ_generator(θ) = θ``).

    Args:
        generator: index ``k`` of the motion generator θ in ``q``.
        size: ``n``, the number of generalized coordinates.
        function: ``θ -> (Φ(θ), Φ′(θ), Φ″(θ))``, three arrays of shape ``(n,)``.
    """

    def __init__(self, generator: int, size: int, function: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]):
        self.generator = int(generator)
        self.size = int(size)
        if not 0 <= self.generator < self.size:
            raise ValueError(f"generator index {generator} outside 0..{size - 1}")
        self._function = function
        self.others = np.array([j for j in range(self.size) if j != self.generator], dtype=int)
        phi, dphi, ddphi = self.evaluate(0.3)
        if abs(phi[self.generator] - 0.3) > 1e-12 or abs(dphi[self.generator] - 1.0) > 1e-12 or ddphi[self.generator] != 0:
            raise ValueError("the constraint must satisfy φ_k(θ) = θ for the generator k")

    def evaluate(self, theta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Φ(θ), Φ′(θ), Φ″(θ))``, each shape ``(n,)``."""
        return self._function(theta)


class AffineConstraint(VirtualConstraint):
    """``Φ(θ) = offset + slope · θ`` (``slope[k] = 1``, ``offset[k] = 0``)."""

    def __init__(self, generator: int, slope: Sequence[float], offset: Sequence[float] | None = None):
        self.slope = np.array(slope, dtype=float)
        self.offset = np.zeros_like(self.slope) if offset is None else np.array(offset, dtype=float)
        self._zeros = np.zeros_like(self.slope)
        super().__init__(generator, len(self.slope), self._affine)

    def _affine(self, theta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.offset + self.slope * theta, self.slope, self._zeros


def reduced_coefficients(
    system: MechanicalSystem, constraint: VirtualConstraint, theta: float, passive_rows: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(α(θ), β(θ), γ(θ))`` of every passive equation, each shape ``(n − m,)`` (step 2).

    ``C(Φ, Φ′) Φ′ = h(Φ, Φ′) − h(Φ, 0)`` because ``h`` is quadratic in ``q̇``.
    """
    phi, dphi, ddphi = constraint.evaluate(theta)
    mass = system.mass_matrix(phi)
    gravity = system.bias(phi, np.zeros_like(phi))
    coriolis = system.bias(phi, dphi) - gravity
    return passive_rows @ (mass @ dphi), passive_rows @ (coriolis + mass @ ddphi), passive_rows @ gravity


class ReducedDynamics:
    """``α(θ) θ̈ + β(θ) θ̇² + γ(θ) = 0`` for one passive equation of a system under a VHC.

    Args:
        system, constraint: the model and the VHC.
        equation: index (into the passive equations, the rows of ``B⊥``) of the equation
            to use; ``None``: the one with the largest |α| at ``theta_ref``.
        theta_ref: where ``equation=None`` compares |α|, rad.
    """

    def __init__(self, system: MechanicalSystem, constraint: VirtualConstraint, equation: int | None = None, theta_ref: float = 0.0):
        self.system = system
        self.constraint = constraint
        self.passive_rows = annihilator(system.input_matrix)
        if equation is None:
            alpha, _, _ = reduced_coefficients(system, constraint, theta_ref, self.passive_rows)
            equation = int(np.argmax(np.abs(alpha)))
        if not 0 <= equation < self.passive_rows.shape[0]:
            raise ValueError(f"equation index {equation} outside 0..{self.passive_rows.shape[0] - 1}")
        self.equation = equation

    def coefficients(self, theta: float) -> tuple[float, float, float]:
        """``(α, β, γ)`` at θ for the chosen equation."""
        alpha, beta, gamma = reduced_coefficients(self.system, self.constraint, theta, self.passive_rows[self.equation : self.equation + 1])
        return float(alpha[0]), float(beta[0]), float(gamma[0])

    def acceleration(self, theta: float, theta_dot: float) -> float:
        """θ̈ = −(β θ̇² + γ)/α, rad/s²."""
        alpha, beta, gamma = self.coefficients(theta)
        return -(beta * theta_dot**2 + gamma) / alpha

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        """Right-hand side for ``solve_ivp`` with ``z = [θ, θ̇]``."""
        return np.array([z[1], self.acceleration(z[0], z[1])])

    def integrate_period(self, theta0: float) -> tuple[float, list]:
        """Period T (s) of the solution through the turning point ``(θ₀, θ̇ = 0)`` and the
        dense solutions of its two legs ``[(t_start, t_end, sol), ...]``.

        The first leg ends at the next zero of θ̇ (the opposite turning point, where θ̇
        crosses zero in the direction opposite to the initial θ̈), the second at the
        return to θ̇ = 0 with the initial sign of θ̈.
        """
        sign0 = math.copysign(1.0, self.acceleration(theta0, 0.0))
        if self.acceleration(theta0, 0.0) == 0.0:
            raise ValueError(f"θ₀ = {theta0:g} is an equilibrium of the reduced dynamics, not a turning point")
        legs = []
        start, z0 = 0.0, np.array([theta0, 0.0])
        for direction in (-sign0, sign0):
            event = lambda t, z: z[1]  # noqa: E731
            event.terminal, event.direction = True, direction
            sol = solve_ivp(self.rhs, (start, start + 1e4), z0, method="DOP853", rtol=_ODE_RTOL, atol=_ODE_ATOL,
                            events=event, dense_output=True)
            if sol.status != 1 or len(sol.t_events[0]) == 0:
                raise ValueError(f"no periodic solution of the reduced dynamics through θ₀ = {theta0:g} (no turning point)")
            end = float(sol.t_events[0][0])
            legs.append((start, end, sol.sol))
            start, z0 = end, np.array([sol.y_events[0][0][0], 0.0])
        return legs[-1][1], legs


def solve_for_period(period_of: Callable[[float], float], period: float, bracket: tuple[float, float], *, expand: float = 1.6, tries: int = 40) -> float:
    """The constraint parameter ``c`` with ``period_of(c) = period`` (brentq).

    ``bracket = (c_a, c_b)``: ``c_b`` is kept fixed (it should be the valid end near the
    singular limit); ``c_a`` moves away from it by factors of ``expand`` until the sign
    changes. ``period_of`` may raise ``ValueError`` where no orbit exists.
    """
    c_a, c_b = bracket

    def residual(c: float) -> float:
        return period_of(c) - period

    r_b = residual(c_b)
    for _ in range(tries):
        r_a = residual(c_a)
        if r_a * r_b < 0:
            return brentq(residual, c_a, c_b, xtol=1e-13, rtol=1e-13)
        c_a = c_b + (c_a - c_b) * expand
    raise ValueError(f"found no constraint parameter giving period {period:g} s")


class _Hermite:
    """Cubic Hermite interpolant of ``values`` with derivatives ``slopes`` on a uniform
    ``grid`` (error ~ step⁴), held constant outside it; scalar evaluation in pure Python."""

    def __init__(self, grid: np.ndarray, values: np.ndarray, slopes: np.ndarray):
        self.grid, self.values = np.asarray(grid, float), np.asarray(values, float)
        self._lo, self._step = float(grid[0]), float(grid[1] - grid[0])
        self._last = len(grid) - 1
        self._v = self.values.tolist()
        self._d = (np.asarray(slopes, float) * self._step).tolist()

    def __call__(self, x: float) -> float:
        u = (x - self._lo) / self._step
        if u <= 0.0:
            return self._v[0]
        if u >= self._last:
            return self._v[self._last]
        i = int(u)
        f = u - i
        f2 = f * f
        f3 = f2 * f
        v, d = self._v, self._d
        # float constants: the same products as with the small ints (each converted exactly), without the conversions
        return (2.0 * f3 - 3.0 * f2 + 1.0) * v[i] + (f3 - 2.0 * f2 + f) * d[i] + (3.0 * f2 - 2.0 * f3) * v[i + 1] + (f3 - f2) * d[i + 1]

    def value_and_slope(self, x: float) -> tuple[float, float]:
        """The interpolant and its derivative at x (the derivative is 0 outside the grid)."""
        u = (x - self._lo) / self._step
        if u <= 0.0:
            return self._v[0], 0.0
        if u >= self._last:
            return self._v[self._last], 0.0
        i = int(u)
        f = u - i
        f2 = f * f
        f3 = f2 * f
        v, d = self._v, self._d
        value = (2.0 * f3 - 3.0 * f2 + 1.0) * v[i] + (f3 - 2.0 * f2 + f) * d[i] + (3.0 * f2 - 2.0 * f3) * v[i + 1] + (f3 - f2) * d[i + 1]
        slope = ((6.0 * f2 - 6.0 * f) * (v[i] - v[i + 1]) + (3.0 * f2 - 4.0 * f + 1.0) * d[i] + (3.0 * f2 - 2.0 * f) * d[i + 1]) / self._step
        return value, slope


class VHCOrbit:
    """The periodic orbit ``q*(t) = Φ(θ*(t))`` and its transverse coordinates.

    Args:
        system: the model (:class:`MechanicalSystem`).
        constraint: the VHC.
        theta0: the turning point ``θ*(0)`` (rad) where the orbit starts at rest in θ.
        equation: passive equation used for the reduced dynamics and I (see
            :class:`ReducedDynamics`); ``None`` picks the one with the largest |α|.
        n_table: samples of the uniform tables (J over θ, τ over ψ, orbit over t).

    Attributes:
        period: T, s. ``n``: number of coordinates; ``dim``: 2n − 1 transverse coordinates.
        theta_min, theta_max: the turning points of θ* (rad); ``theta_centre`` their mean.
        amplitude: ``(theta_max − theta_min)/2``, rad.
        generator: index k of θ in q; ``others``: the indices E of y.

    The state ``s = [q, q̇]`` (shape ``(2n,)``) everywhere below.
    """

    def __init__(self, system: MechanicalSystem, constraint: VirtualConstraint, theta0: float, *,
                 equation: int | None = None, n_table: int = 2048):
        self.system = system
        self.constraint = constraint
        self.n = constraint.size
        self.dim = 2 * self.n - 1
        self.generator = constraint.generator
        self.others = constraint.others
        self.reduced = ReducedDynamics(system, constraint, equation, theta_ref=theta0)
        self.theta0 = float(theta0)
        self.period, self._legs = self.reduced.integrate_period(self.theta0)
        half = self._legs[0][1]
        theta_half = float(self._legs[0][2](half)[0])
        self.theta_min, self.theta_max = min(self.theta0, theta_half), max(self.theta0, theta_half)
        self.theta_centre = 0.5 * (self.theta_min + self.theta_max)
        self.amplitude = 0.5 * (self.theta_max - self.theta_min)
        self.n_table = int(n_table)

        # orbit samples on a uniform time grid (for tables and the linearization)
        self.times = np.linspace(0.0, self.period, self.n_table, endpoint=False)
        z = self._reduced_state(self.times)
        self._theta_table, self._theta_dot_table = z
        alphas = np.array([self.reduced.coefficients(th)[0] for th in z[0]])
        if np.any(alphas == 0) or np.any(np.sign(alphas) != np.sign(alphas[0])):
            raise ValueError("α(θ) vanishes on the orbit: choose another passive equation or constraint")
        self._build_conserved_table(float(np.min(np.abs(alphas))))
        self._build_phase_table()

    # ------------------------------------------------------------------ orbit
    def _reduced_state(self, t: np.ndarray | float) -> np.ndarray:
        """``[θ*(t), θ̇*(t)]`` from the dense solutions; t is taken modulo T."""
        t = np.mod(np.asarray(t, float), self.period)
        out = np.empty((2,) + t.shape)
        first = t <= self._legs[0][1]
        if np.any(first):
            out[:, first] = self._legs[0][2](t[first])
        if np.any(~first):
            out[:, ~first] = self._legs[1][2](t[~first])
        return out

    def state(self, t: float | np.ndarray) -> np.ndarray:
        """``s*(t) = [Φ(θ*), Φ′(θ*) θ̇*]``, shape ``(2n,)`` (or ``(len(t), 2n)``)."""
        scalar = np.ndim(t) == 0
        theta, theta_dot = self._reduced_state(np.atleast_1d(t))
        rows = []
        for th, thd in zip(theta, theta_dot):
            phi, dphi, _ = self.constraint.evaluate(th)
            rows.append(np.concatenate([phi, dphi * thd]))
        out = np.array(rows)
        return out[0] if scalar else out

    def state_derivative(self, t: float) -> np.ndarray:
        """``ṡ*(t) = [Φ′ θ̇*, Φ″ θ̇*² + Φ′ θ̈*]``, shape ``(2n,)``."""
        theta, theta_dot = self._reduced_state(t)
        phi, dphi, ddphi = self.constraint.evaluate(float(theta))
        theta_ddot = self.reduced.acceleration(float(theta), float(theta_dot))
        return np.concatenate([dphi * theta_dot, ddphi * theta_dot**2 + dphi * theta_ddot])

    # ------------------------------------------------------------------ conserved quantity I
    def _build_conserved_table(self, min_abs_alpha: float) -> None:
        reach = _TABLE_WIDENING * self.amplitude
        lo, hi = self.theta_centre - reach, self.theta_centre + reach
        # shrink the range where |α| gets close to zero
        probe = np.linspace(lo, hi, 801)
        ok = np.array([abs(self.reduced.coefficients(th)[0]) >= _ALPHA_MARGIN * min_abs_alpha for th in probe])
        left = right = int(np.argmin(np.abs(probe - self.theta_centre)))
        while right + 1 < len(probe) and ok[right + 1]:
            right += 1
        while left > 0 and ok[left - 1]:
            left -= 1
        lo, hi = float(probe[left]), float(probe[right])
        lo, hi = min(lo, self.theta_min), max(hi, self.theta_max)

        def rates(theta: float, z: np.ndarray) -> np.ndarray:  # z = [J, B]
            alpha, beta, gamma = self.reduced.coefficients(theta)
            return np.array([(-2.0 * beta * z[0] + 2.0 * gamma) / alpha, 2.0 * beta / alpha])

        grid = np.linspace(lo, hi, self.n_table)
        values = np.empty((2, self.n_table))
        z0 = np.array([0.0, 0.0])  # J(θ₀) = −θ̇₀² = 0 at the turning point, B(θ₀) = 0
        upper, lower = grid >= self.theta0, grid < self.theta0
        for mask, end in ((upper, hi), (lower, lo)):
            if not np.any(mask):
                continue
            span = (self.theta0, end) if end != self.theta0 else (self.theta0, end + 1e-12)
            sol = solve_ivp(rates, span, z0, method="DOP853", rtol=_ODE_RTOL, atol=_ODE_ATOL, dense_output=True)
            values[:, mask] = sol.sol(grid[mask])
        slopes = np.array([rates(th, z) for th, z in zip(grid, values.T)]).T
        J, B = values
        weight = np.exp(B)
        self._J = _Hermite(grid, J, slopes[0])
        self._B = _Hermite(grid, B, slopes[1])
        # β ≡ 0 (both systems here): B and its interpolant vanish identically, e^B = 1 exactly
        self._beta_free = not (np.any(B) or np.any(slopes[1]))
        # F = e^B J = Γ − θ̇₀², F′ = e^B 2γ/α: the invariant's value at rest (turning points)
        self._F = _Hermite(grid, weight * J, weight * (slopes[0] + slopes[1] * J))
        # the amplitude's two branches: F falls to its minimum (the reduced dynamics'
        # centre) and rises on the other side
        bottom = int(np.argmin(self._F.values))
        self._F_bottom = bottom
        # inverse tables θ_a(level) of both branches on one uniform level grid (linear
        # guess for amplitude_of, refined by Newton steps on the Hermite interpolant)
        top = min(self._F.values[-1], self._F.values[0])
        levels = np.linspace(self._F.values[bottom], top, self.n_table)
        right = np.interp(levels, self._F.values[bottom:], grid[bottom:])
        left = np.interp(levels, self._F.values[bottom::-1], grid[bottom::-1])
        self._level_lo, self._level_step = float(levels[0]), float(levels[1] - levels[0])
        self._inverse = (right.tolist(), left.tolist())
        #: the largest tabulated amplitude: what a level beyond the table gets
        self._edge_amplitude = 0.5 * (float(right[-1]) - float(left[-1]))
        self._last_state: bytes | None = None

    @property
    def theta_range(self) -> tuple[float, float]:
        """θ-interval (rad) on which J is tabulated; outside it J is held at the end values."""
        return float(self._J.grid[0]), float(self._J.grid[-1])

    def J(self, theta: float) -> float:
        """``J(θ) = I(θ, 0)`` (cubic Hermite interpolation of the table; scalar, fast)."""
        return self._J(theta)

    def conserved_quantity(self, theta: float, theta_dot: float) -> float:
        """``I(θ, θ̇; θ₀, 0) = θ̇² + J(θ)`` (rad²/s², step 3): zero exactly on the orbit.

        It is "conserved" as a function of a reduced solution's own initial point; with the
        reference point fixed, along other reduced solutions ``dI/dt = −(2θ̇β/α) I``, so
        ``I`` is constant only where β ≡ 0, and :meth:`reduced_invariant` ``e^{B(θ)} I`` is
        the quantity constant along every reduced solution.
        """
        return theta_dot * theta_dot + self._J(theta)

    def reduced_invariant(self, theta: float, theta_dot: float) -> float:
        """``e^{B(θ)} I(θ, θ̇)``, ``B = ∫_{θ₀}^{θ} 2β/α``: constant along every solution of
        the reduced dynamics (``= I`` when β ≡ 0), zero on the orbit."""
        if self._beta_free:
            return self.conserved_quantity(theta, theta_dot)
        return math.exp(self._B(theta)) * self.conserved_quantity(theta, theta_dot)

    def amplitude_of(self, theta: float, theta_dot: float) -> float:
        """Half the peak-to-peak θ-range (rad) of the reduced-dynamics orbit through
        ``(θ, θ̇)``: its turning points solve ``e^{B(θ_a)} J(θ_a) = e^{B(θ)} I(θ, θ̇)``.
        Equals :attr:`amplitude` on the target orbit; 0 below the centre's level; limited
        to the table range."""
        return self._amplitude_at(self.reduced_invariant(float(theta), float(theta_dot)))

    def amplitudes_of(self, theta: Sequence[float], theta_dot: Sequence[float]) -> list[float]:
        """:meth:`amplitude_of` of several states ``(θ_i, θ̇_i)`` (rad, rad/s), e.g. one per
        pendulum; plain floats throughout (NumPy scalars would triple the cost)."""
        thetas, rates = np.asarray(theta, dtype=float).tolist(), np.asarray(theta_dot, dtype=float).tolist()
        return [self._amplitude_at(self.reduced_invariant(a, b)) for a, b in zip(thetas, rates)]

    def _amplitude_at(self, level: float) -> float:
        """Half the distance between the two turning points ``F(θ_a) = level``."""
        x = (level - self._level_lo) / self._level_step
        if x <= 0.0:
            return 0.0
        if x >= self.n_table - 1:  # the orbit through the state leaves the table (beyond the fall limit)
            return self._edge_amplitude
        i = int(x)  # below the last level: i ≤ n_table − 2 and f < 1
        f = x - i
        F = self._F
        ends = []
        for branch in self._inverse:
            a, b = branch[i], branch[i + 1]
            # F is monotone on a branch: the turning point lies between the table's θ for the
            # levels either side (up to the linear table's error, well inside one spacing)
            # and on its own side of the centre (branch[0], where both branches start)
            width, centre = abs(b - a), branch[0]
            low, high = (max(a - width, centre), b + width) if a <= b else (b - width, min(a + width, centre))
            theta_a = (1.0 - f) * a + f * b
            for _ in range(_NEWTON_STEPS):  # refine the linear inverse on the Hermite interpolant
                value, slope = F.value_and_slope(theta_a)
                if slope == 0.0:
                    break
                step = theta_a - (value - level) / slope
                if not low <= step <= high:  # near the centre F is flat and a step can leap out: kept in
                    break
                theta_a = step
            ends.append(theta_a)
        return 0.5 * (ends[0] - ends[1])

    # ------------------------------------------------------------------ transverse coordinates
    def transverse_coordinates(self, state: np.ndarray) -> np.ndarray:
        """``x⊥ = [I, y, ẏ]``, shape ``(2n − 1,)``, for a state ``s = [q, q̇]`` (step 4):
        ``y = q_E − φ_E(θ)``, ``ẏ = q̇_E − φ′_E(θ) θ̇``; zero exactly on the orbit."""
        s = np.asarray(state, float)
        key = s.tobytes()
        if key == self._last_state:  # the envs ask twice per step (reward, metrics)
            return self._last_transverse.copy()
        if type(self.constraint) is AffineConstraint:
            out = self._affine_transverse_coordinates(s)
        else:
            out = self._transverse_coordinates(s)
        self._last_state, self._last_transverse = key, out.copy()
        return out

    def _transverse_coordinates(self, s: np.ndarray) -> np.ndarray:
        """:meth:`transverse_coordinates` of a float64 state, for any constraint."""
        q, qd = s[: self.n], s[self.n :]
        theta, theta_dot = q[self.generator], qd[self.generator]
        phi, dphi, _ = self.constraint.evaluate(theta)
        out = np.empty(self.dim)
        out[0] = self.conserved_quantity(theta, theta_dot)
        out[1 : self.n] = q[self.others] - phi[self.others]
        out[self.n :] = qd[self.others] - dphi[self.others] * theta_dot
        return out

    def _affine_transverse_coordinates(self, s: np.ndarray) -> np.ndarray:
        """:meth:`_transverse_coordinates` for an :class:`AffineConstraint` (every run of an
        env step: both envs' constraints are affine) on plain floats: the same products,
        sums and differences, entry by entry, so the same bits."""
        return self._affine_transverse_values(s.tolist())

    def _affine_transverse_values(self, x: list[float]) -> np.ndarray:
        """:meth:`_affine_transverse_coordinates` of the state's floats ``x``, with the
        constraint's indices and coefficients as floats read once per orbit."""
        terms = self.__dict__.get("_affine_terms")
        if terms is None or terms[0] is not self.constraint:
            constraint = self.constraint
            offset, slope = constraint.offset.tolist(), constraint.slope.tolist()
            terms = self._affine_terms = (constraint, self.n, self.generator,
                                          [(j, offset[j], slope[j]) for j in self.others.tolist()])
        _, n, g, others = terms
        theta, theta_dot = x[g], x[n + g]
        values = [theta_dot * theta_dot + self._J(theta)]  # conserved_quantity(θ, θ̇)
        for j, b, a in others:  # y = q_E − (offset + slope θ)
            values.append(x[j] - (b + a * theta))
        for j, b, a in others:  # ẏ = q̇_E − slope θ̇
            values.append(x[n + j] - a * theta_dot)
        return np.array(values)

    def orbit_distance(self, state: np.ndarray) -> float:
        """``‖x⊥‖₂`` (mixed units: rad²/s², m or rad, m/s or rad/s): zero exactly on the orbit."""
        if type(self.constraint) is AffineConstraint:
            # transverse_coordinates' vector without its one-state cache and copies (the same
            # floats: tests/test_fast_paths.py); the envs keep the distance per step
            x = self._affine_transverse_values(np.asarray(state, float).tolist())
        else:
            x = self.transverse_coordinates(state)
        return math.sqrt(x.dot(x))  # what np.linalg.norm computes for a vector, without its Python layers

    # ------------------------------------------------------------------ moving Poincaré section
    def _build_phase_table(self) -> None:
        peak_rate = float(np.max(np.abs(self._theta_dot_table)))
        self.phase_rate_scale = peak_rate / self.amplitude  # ω_s, 1/s: makes the (θ, θ̇/ω_s) orbit round
        raw = np.arctan2(-self._theta_dot_table / self.phase_rate_scale, self._theta_table - self.theta_centre)
        self._psi0 = float(raw[0])
        psi = np.mod(raw - self._psi0, 2 * np.pi)
        psi[0] = 0.0
        if np.any(np.diff(psi) <= 0):
            raise ValueError("the phase angle is not monotone along this orbit: it cannot serve as Poincaré section")
        grid = np.linspace(0.0, 2 * np.pi, self.n_table + 1)
        self._tau_list = np.interp(grid, np.append(psi, 2 * np.pi), np.append(self.times, self.period)).tolist()
        self._psi_step = 2 * np.pi / self.n_table

    def phase_angle(self, theta: float, theta_dot: float) -> float:
        """ψ ∈ [0, 2π) of ``(θ, θ̇)``, 0 at the orbit's start, increasing along the flow."""
        return (math.atan2(-theta_dot / self.phase_rate_scale, theta - self.theta_centre) - self._psi0) % (2 * math.pi)

    def phase_time(self, theta: float, theta_dot: float) -> float:
        """τ ∈ [0, T): the orbit time whose section ``{ψ = ψ*(τ)}`` contains ``(θ, θ̇)``
        (step 7, phase-angle variant)."""
        x = self.phase_angle(theta, theta_dot) / self._psi_step
        i = int(x)
        if i >= self.n_table:
            i, x = self.n_table - 1, float(self.n_table)
        f = x - i
        return (1.0 - f) * self._tau_list[i] + f * self._tau_list[i + 1]

    def project(self, state: np.ndarray) -> float:
        """τ of a full state ``[q, q̇]`` (uses the generator's θ, θ̇)."""
        return self.phase_time(float(state[self.generator]), float(state[self.n + self.generator]))


# ---------------------------------------------------------------------------- task
#: the per-step rewards (:class:`OrbitTask`'s ``reward``; the envs' ``OrbitTaskEnv``):
#: ``"upright_orbit"`` adds an uprightness term to the orbit term; ``"approach"`` replaces it
#: by a broad orbit term (scale ``approach_scale``), so the reward grows all the way from the
#: start to the orbit, and multiplies both by the effort factor, so it lies in [0, 1];
#: ``"swing"`` gates a constant and the orbit term by the swing's amplitude error (scale
#: ``swing_scale``), so a pendulum at rest earns almost nothing, also in [0, 1];
#: ``"swing_approach"`` gates the approach reward so (its broad term pulls the carts or the
#: puck back to the orbit's shape, which the constant of ``"swing"`` does not), in [0, 1];
#: ``"upright_swing"`` keeps the default's uprightness term (staying up pays, as under the
#: default) and replaces its orbit term by the gated broad one, in [0, 1];
#: ``"upright_measured"`` is ``"upright_swing"`` gated by the measured swing's amplitude and
#: period error instead (``success="held"`` only: the held success's meter measures it)
ORBIT_REWARDS = ("upright_orbit", "approach", "swing", "swing_approach", "upright_swing", "upright_measured")


@dataclasses.dataclass(frozen=True)
class OrbitTask(ModelTask):
    """The settings shared by the orbital-stabilization tasks: reach and stay on the target
    orbit of :meth:`target_orbit` (amplitude ``amplitude``, period ``period``) from a random
    start near the upright. The env's reward is ``0.3 (1 − tilt fraction) + 0.7
    exp(−d/distance_scale) − force_cost · mean((u/force_limit)²)``, ``d`` the orbit distance
    (``reward="upright_orbit"``), or ``(0.3 exp(−d/approach_scale) + 0.7 exp(−d/distance_scale))
    (1 − force_cost · mean((u/force_limit)²))`` (``reward="approach"``), or ``exp(−e/swing_scale)
    (0.3 + 0.7 exp(−d/distance_scale)) (1 − force_cost · mean((u/force_limit)²))``, ``e`` the
    mean relative amplitude error of the swing (``reward="swing"``), or the approach reward
    times that gate (``reward="swing_approach"``), or ``(0.3 (1 − tilt fraction) + 0.7
    exp(−e/swing_scale) exp(−d/approach_scale)) (1 − force_cost · mean((u/force_limit)²))``
    (``reward="upright_swing"``), or the same with the gate's ``e`` the mean relative error of
    the measured swing's amplitude and period (``reward="upright_measured"``, under
    ``success="held"`` only); a step succeeds while ``d < success_distance`` (``success="step"``). Under
    ``success="held"`` the task is measured from the trajectory instead (the envs'
    ``OrbitTaskEnv``): the swing's amplitude and period within ``success_amplitude`` and
    ``success_period`` of the requested ones and the orbit's shape within the subclass's
    ``_shape_tolerance``, held for one ``period``.

    A subclass adds its fall limit and the extent of its workspace and names them in
    ``_fall_limit`` (an angle, rad, in (amplitude, π/2)) and ``_workspace`` (m, > 0): the
    angle spread lies in [0, fall limit), the position spread in [0, workspace)."""

    #: amplitude of the target oscillation of the motion generator θ, rad, in (0, π/2)
    amplitude: float = 0.2
    #: its period, s
    period: float = 5.0
    #: bound on each force, N (also the controller's)
    force_limit: float = 10.0
    #: start spread of the swing angle(s): θ ~ U(±angle_spread), rad
    angle_spread: float = 0.1
    #: start spread of the angle rates, rad/s
    rate_spread: float = 0.1
    #: start spread of the positions, m
    position_spread: float = 0.1
    #: orbit distance giving the orbit term e⁻¹ (mixed units, as the distance)
    distance_scale: float = 0.1
    #: weight of the force term of the reward
    force_cost: float = 0.05
    #: the per-step reward, one of :data:`ORBIT_REWARDS`
    reward: str = "upright_orbit"
    #: under ``reward="approach"`` (and the gated ``"swing_approach"``, ``"upright_swing"``):
    #: orbit distance giving the broad term e⁻¹ (the start spread's states lie at d ≈
    #: 0.3–1.8, where exp(−d/distance_scale) is mostly below 10⁻³)
    approach_scale: float = 1.0
    #: under ``reward="swing"``, ``"swing_approach"``, ``"upright_swing"``: the mean relative
    #: error |a − amplitude| / amplitude of the swing's amplitude (of the reduced orbit
    #: through each swing angle and rate) giving the swing gate e⁻¹; at rest the error is 1;
    #: under ``"upright_measured"`` the mean of the measured amplitude's and period's errors
    swing_scale: float = 0.2
    #: orbit distance below which a step counts as a success (``success="step"``, the ``-v0`` ids)
    success_distance: float = 0.02
    #: under ``success="held"``: the largest relative error of the measured swing amplitude
    #: (half the distance between the last maximum and minimum of each swing angle)
    success_amplitude: float = 0.2
    #: under ``success="held"``: the largest relative error of the measured period (the time
    #: between the last two maxima, or the last two minima, of each swing angle)
    success_period: float = 0.15

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "amplitude": Bound(0.0, math.pi / 2), "period": POSITIVE, "force_limit": POSITIVE,
        "rate_spread": NONNEGATIVE, "distance_scale": POSITIVE, "approach_scale": POSITIVE, "swing_scale": POSITIVE,
        "force_cost": NONNEGATIVE,
        "success_distance": POSITIVE, "success_amplitude": Bound(0.0, 1.0), "success_period": Bound(0.0, 1.0),
    }
    _choices: ClassVar[Mapping[str, tuple]] = {"reward": ORBIT_REWARDS}
    #: the subclass's fields of the fall limit (rad) and the workspace's half-size (m)
    _fall_limit: ClassVar[str]
    _workspace: ClassVar[str]
    #: the subclass's field of the largest departure (rad) from the orbit's shape under
    #: ``success="held"`` (the pendulums' spread, the out-of-plane angle)
    _shape_tolerance: ClassVar[str]

    def _check(self) -> None:
        self._require(self._fall_limit, Bound(self.amplitude, math.pi / 2))
        self._require("angle_spread", Bound(0.0, getattr(self, self._fall_limit), low_open=False))
        self._require(self._workspace, POSITIVE)
        if self.reward == "upright_measured" and self.success != "held":
            raise ValueError(f"parameter 'reward' = 'upright_measured' needs success='held' (its gate reads the "
                             f"held success's swing meter), not success={self.success!r}")
        if self.reward != "upright_orbit":  # the effort factor 1 − force_cost · mean((u/force_limit)²) stays ≥ 0
            self._require("force_cost", Bound(0.0, 1.0, low_open=False, high_open=False))
        self._require("position_spread", Bound(0.0, getattr(self, self._workspace), low_open=False))

    def target_orbit(self, params: Any) -> "VHCOrbit":
        """The target orbit of this task under the model's ``params`` (cached by the model)."""
        raise NotImplementedError


__all__ = [
    "OrbitTask",
    "MechanicalSystem",
    "VirtualConstraint",
    "AffineConstraint",
    "ReducedDynamics",
    "VHCOrbit",
    "accelerations",
    "annihilator",
    "reduced_coefficients",
    "solve_for_period",
]
