"""Orbital stabilization by transverse linearization and periodic LQR.

Reference: A. Shiriaev, L. Freidovich, S. Gusev, "Transverse linearization for controlled
mechanical systems with several passive degrees of freedom (application to orbital
stabilization)", ACC 2009 / IEEE TAC 55(4) 2010 (spec ``docs/reference/transverse_linearization.md``).

Law: ``u = U(s, v)`` makes the actuated part of the constraint deviations obey ``ÿ_a = v``
(partial feedback linearization); ``v = K(τ) x⊥(s)`` with ``x⊥ = [I, y, ẏ]`` the transverse
coordinates of :class:`uact_gym.models.orbits.VHCOrbit`, ``τ`` the orbit time of the
moving Poincaré section through ``s`` and ``K(τ) = −R⁻¹ B(τ)ᵀ P(τ)`` from the T-periodic
solution of the Riccati equation of the transverse linearization
``d/dt x⊥ = A(t) x⊥ + B(t) v``.

Precomputation (once per model, orbit and weights; :func:`design`):

1. ``A(t), B(t)`` on a uniform grid of the orbit by central finite differences of the exact
   transverse vector field ``g(s, v) = d x⊥/dt`` (:func:`transverse_rate`), mapped to
   transverse coordinates with the pseudo-inverse of ``∂x⊥/∂s`` (the kernel of ``∂x⊥/∂s``
   is the flow direction ``ṡ*``, which ``∂g/∂s`` also annihilates, so ``A`` is unique and
   independent of the section);
2. the periodic Riccati solution by integrating backwards period after period until
   ``P(0) = P(T)`` (:func:`periodic_riccati`);
3. Floquet multipliers of ``A + B K`` (closed loop) and of ``A`` (open loop) as diagnostics.

Per call: a phase-angle look-up for τ, a linear interpolation of ``K``, ``x⊥``, and one
``n × n`` and one ``m × m`` linear solve for ``U`` (tens of microseconds); optionally a
compensation of the zero-order hold (see :class:`OrbitalStabilizer`).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.linalg.lapack import dgesv as _solve, dposv as _solve_spd

from uact_gym.baselines.base import ReferenceController
from uact_gym.models.interface import ObservationLayout
from uact_gym.models.orbits import VHCOrbit

#: relative step of the central finite differences of the transverse vector field: the
#: truncation error ~ step² and the round-off ~ 1e-16/step balance near 1e-5..1e-6
FD_STEP = 1e-6
#: Riccati: stop iterating periods when P(0) changes by less than this (relative)
RICCATI_TOL = 1e-10
RICCATI_MAX_PERIODS = 200
_RICCATI_RTOL = 1e-9
_RICCATI_ATOL = 1e-11


class FeedbackTransform:
    """``u = U(s, v)`` with ``ÿ_a = v``: the constraint deviations of the directly actuated
    coordinates ``a`` (rows of ``B`` that are not zero) follow the new input ``v``.

    ``ÿ = L q̈ − φ″_E θ̇²`` with ``L = [e_j − φ′_j e_k]_{j∈E}`` and
    ``q̈ = M⁻¹(B u − h)``, so ``N u = v + φ″_a θ̇² + (M⁻¹h)_a − φ′_a (M⁻¹h)_k`` with
    ``N = (M⁻¹B)_a − φ′_a (M⁻¹B)_k``; ``N`` is invertible where α ≠ 0.
    """

    def __init__(self, orbit: VHCOrbit):
        self.orbit = orbit
        self.system = orbit.system
        B = np.asarray(self.system.input_matrix, float)
        self.n, self.m = B.shape
        actuated = np.flatnonzero(np.any(B != 0.0, axis=1))
        if len(actuated) != self.m or orbit.generator in actuated:
            raise ValueError("the feedback transform needs B acting on m coordinates other than the generator")
        self.actuated = actuated
        self.k = orbit.generator
        #: positions of the actuated coordinates inside y (= q_E)
        self.y_index = np.searchsorted(orbit.others, actuated)
        self._rhs = np.empty((self.n, self.m + 1))
        self._rhs[:, : self.m] = B

    def input(self, q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Actuator input ``u`` (shape ``(m,)``) giving ``ÿ_a = v``."""
        theta_dot = qd[self.k]
        _, dphi, ddphi = self.orbit.constraint.evaluate(q[self.k])
        rhs = self._rhs
        rhs[:, self.m] = self.system.bias(q, qd)
        # LAPACK directly: numpy's solve costs ~4 µs of overhead per call at these sizes
        _, sol, info = _solve_spd(self.system.mass_matrix(q), rhs)  # [M⁻¹B, M⁻¹h]
        if info != 0:
            raise np.linalg.LinAlgError(f"mass matrix not positive definite at q = {q}")
        a, k = self.actuated, self.k
        coupling = sol[a] - dphi[a][:, None] * sol[k]
        target = v + ddphi[a] * (theta_dot * theta_dot) + coupling[:, self.m]
        _, _, u, info = _solve(coupling[:, : self.m], target)
        if info != 0:
            raise np.linalg.LinAlgError(f"feedback transform singular (α = 0?) at q = {q}")
        return u


def transverse_rate(orbit: VHCOrbit, feedback: FeedbackTransform, state: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The exact transverse vector field ``d x⊥/dt`` at ``s = [q, q̇]`` under ``u = U(s, v)``.

    ``dI/dt = (2θ̇/α)(w − β I)`` with ``w = α θ̈ + β θ̇² + γ`` (step 3 of the spec; holds off
    the orbit too), ``d y/dt = ẏ``, ``d ẏ/dt = q̈_E − φ′_E θ̈ − φ″_E θ̇²``.
    """
    n, k, E = orbit.n, orbit.generator, orbit.others
    q, qd = state[:n], state[n:]
    u = feedback.input(q, qd, v)
    qdd = np.linalg.solve(orbit.system.mass_matrix(q), orbit.system.input_matrix @ u - orbit.system.bias(q, qd))
    theta, theta_dot, theta_ddot = q[k], qd[k], qdd[k]
    _, dphi, ddphi = orbit.constraint.evaluate(theta)
    alpha, beta, gamma = orbit.reduced.coefficients(theta)
    w = alpha * theta_ddot + beta * theta_dot**2 + gamma
    out = np.empty(orbit.dim)
    out[0] = 2.0 * theta_dot / alpha * (w - beta * orbit.conserved_quantity(theta, theta_dot))
    out[1:n] = qd[E] - dphi[E] * theta_dot
    out[n:] = qdd[E] - dphi[E] * theta_ddot - ddphi[E] * theta_dot**2
    return out


def transverse_jacobian(orbit: VHCOrbit, state: np.ndarray) -> np.ndarray:
    """``∂x⊥/∂s``, shape ``(2n − 1, 2n)``, analytically (``∂I/∂θ = J′(θ)``, ``∂I/∂θ̇ = 2θ̇``)."""
    n, k, E = orbit.n, orbit.generator, orbit.others
    theta, theta_dot = state[k], state[n + k]
    _, dphi, ddphi = orbit.constraint.evaluate(theta)
    alpha, beta, gamma = orbit.reduced.coefficients(theta)
    J = orbit.conserved_quantity(theta, 0.0)
    out = np.zeros((orbit.dim, 2 * n))
    out[0, k] = (-2.0 * beta * J + 2.0 * gamma) / alpha
    out[0, n + k] = 2.0 * theta_dot
    rows = np.arange(len(E))
    out[1 + rows, E] = 1.0
    out[1 + rows, k] = -dphi[E]
    out[n + rows, n + E] = 1.0
    out[n + rows, n + k] = -dphi[E]
    out[n + rows, k] = -ddphi[E] * theta_dot
    return out


def transverse_linearization(orbit: VHCOrbit, feedback: FeedbackTransform, n_samples: int = 256,
                             step: float = FD_STEP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times, A, B)``: ``A(t)`` shape ``(n_samples, 2n−1, 2n−1)``, ``B(t)`` shape
    ``(n_samples, 2n−1, m)`` at ``times = k T / n_samples`` (numerical, step 5 of the spec)."""
    times = np.linspace(0.0, orbit.period, n_samples, endpoint=False)
    dim, m = orbit.dim, feedback.m
    A = np.empty((n_samples, dim, dim))
    Bv = np.empty((n_samples, dim, m))
    zero_v = np.zeros(m)
    for i, t in enumerate(times):
        s = orbit.state(t)
        jac_s = np.empty((dim, 2 * orbit.n))
        for j in range(2 * orbit.n):
            h = step * max(1.0, abs(s[j]))
            plus, minus = s.copy(), s.copy()
            plus[j] += h
            minus[j] -= h
            jac_s[:, j] = (transverse_rate(orbit, feedback, plus, zero_v) - transverse_rate(orbit, feedback, minus, zero_v)) / (2 * h)
        for j in range(m):
            dv = np.zeros(m)
            dv[j] = step
            Bv[i, :, j] = (transverse_rate(orbit, feedback, s, dv) - transverse_rate(orbit, feedback, s, -dv)) / (2 * step)
        A[i] = jac_s @ np.linalg.pinv(transverse_jacobian(orbit, s))
    return times, A, Bv


def state_entries(layout: ObservationLayout | None, blocks: Sequence[str], size: int) -> slice | np.ndarray:
    """Where the ``size`` entries of the state lie in an observation of ``layout``: the
    ``blocks`` concatenated in order, as a slice when they are contiguous (the usual case:
    the observation is the state), else an index array. ``layout`` ``None``: the first
    ``size`` entries. ``ValueError`` for a name the layout lacks or blocks that do not
    hold ``size`` entries."""
    if layout is None:
        return slice(0, size)
    missing = [name for name in blocks if name not in layout]
    if not blocks or missing:
        raise ValueError(f"state_blocks must name blocks of the observation layout that make up the state; "
                         f"got {list(blocks)}, the layout's blocks: {list(layout.names)}")
    index = np.concatenate([np.arange(layout.slice(name).start, layout.slice(name).stop) for name in blocks])
    if len(index) != size:
        raise ValueError(f"the state blocks {list(blocks)} hold {len(index)} entries; the orbit's state has {size}")
    if np.array_equal(index, np.arange(index[0], index[0] + size)):
        return slice(int(index[0]), int(index[0]) + size)
    return index


def _periodic_spline(times: np.ndarray, period: float, values: np.ndarray) -> CubicSpline:
    return CubicSpline(np.append(times, period), np.concatenate([values, values[:1]]), axis=0, bc_type="periodic")


def periodic_riccati(times: np.ndarray, period: float, A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                     *, tol: float = RICCATI_TOL, max_periods: int = RICCATI_MAX_PERIODS) -> tuple[np.ndarray, int]:
    """T-periodic stabilizing solution of ``Ṗ + AᵀP + PA + Q − P B R⁻¹ Bᵀ P = 0`` at ``times``
    (shape ``(len(times), d, d)``) and the number of backward periods it took.

    Integrates backwards from ``P(T) = Q``, period after period, until ``P(0)`` is a fixed
    point (relative change < ``tol``).
    """
    d = A.shape[1]
    A_of, B_of = _periodic_spline(times, period, A), _periodic_spline(times, period, B)
    R_inv = np.linalg.inv(R)

    def rhs(s: float, p: np.ndarray) -> np.ndarray:  # s = T − t, dP/ds = −Ṗ
        t = period - s
        a, b = A_of(t), B_of(t)
        P = p.reshape(d, d)
        PA = P @ a
        dP = PA + PA.T + Q - P @ b @ R_inv @ b.T @ P
        return (0.5 * (dP + dP.T)).ravel()

    P_end = np.array(Q, dtype=float)
    s_eval = period - times[::-1]  # s increasing ↔ t decreasing
    for count in range(1, max_periods + 1):
        sol = solve_ivp(rhs, (0.0, period), P_end.ravel(), method="DOP853", rtol=_RICCATI_RTOL, atol=_RICCATI_ATOL,
                        t_eval=s_eval)
        if not sol.success:
            raise RuntimeError(f"periodic Riccati integration failed: {sol.message}")
        P_start = sol.y[:, -1].reshape(d, d)  # P(t = 0)
        change = np.linalg.norm(P_start - P_end) / np.linalg.norm(P_start)
        P_end = P_start
        if change < tol:
            P = sol.y.T.reshape(-1, d, d)[::-1]  # back to increasing t
            return 0.5 * (P + P.transpose(0, 2, 1)), count
    raise RuntimeError(f"periodic Riccati solution did not converge in {max_periods} periods")


def floquet_multipliers(times: np.ndarray, period: float, A: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix of ``ẋ = A(t) x`` (A tabulated at ``times``),
    sorted by decreasing modulus."""
    d = A.shape[1]
    A_of = _periodic_spline(times, period, A)
    sol = solve_ivp(lambda t, x: (A_of(t) @ x.reshape(d, d)).ravel(), (0.0, period), np.eye(d).ravel(),
                    method="DOP853", rtol=1e-10, atol=1e-12)
    eig = np.linalg.eigvals(sol.y[:, -1].reshape(d, d))
    return eig[np.argsort(-np.abs(eig))]


@dataclasses.dataclass
class TransverseDesign:
    """Everything precomputed for one (model, orbit, weights).

    Attributes:
        orbit, feedback: the target orbit and the feedback transform ``U``.
        times: ``(N,)`` orbit times of the tables, s. ``A``, ``B``: transverse linearization.
        P: ``(N, d, d)`` periodic Riccati solution; ``K``: ``(N, m, d)`` gains, ``v = K x⊥``.
        Q, R: LQR weights; riccati_periods: backward periods the fixed point took.
        multipliers: Floquet multipliers of ``A + B K``; :attr:`open_loop_multipliers` (those of
            ``A``, a diagnostic) are computed on first use.
    """

    orbit: VHCOrbit
    feedback: FeedbackTransform
    times: np.ndarray
    A: np.ndarray
    B: np.ndarray
    P: np.ndarray
    K: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    riccati_periods: int
    multipliers: np.ndarray

    @functools.cached_property
    def open_loop_multipliers(self) -> np.ndarray:
        """Floquet multipliers of the uncontrolled transverse linearization ``A``."""
        return floquet_multipliers(self.times, self.orbit.period, self.A)

    @property
    def spectral_radius(self) -> float:
        """Largest closed-loop Floquet multiplier modulus (< 1: exponentially orbitally stable)."""
        return float(np.max(np.abs(self.multipliers)))


def design(orbit: VHCOrbit, Q: np.ndarray, R: np.ndarray, n_samples: int = 256,
           linearization: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> TransverseDesign:
    """Transverse linearization, periodic LQR and Floquet diagnostics for ``orbit``.

    ``linearization``: ``(times, A, B)`` of ``orbit`` computed elsewhere (e.g. assembled from
    a smaller system with the same structure); default: :func:`transverse_linearization`.
    """
    Q, R = np.atleast_2d(np.asarray(Q, float)), np.atleast_2d(np.asarray(R, float))
    feedback = FeedbackTransform(orbit)
    if Q.shape != (orbit.dim, orbit.dim) or R.shape != (feedback.m, feedback.m):
        raise ValueError(f"Q must be ({orbit.dim}, {orbit.dim}) and R ({feedback.m}, {feedback.m}); got {Q.shape}, {R.shape}")
    if linearization is None:
        linearization = transverse_linearization(orbit, feedback, n_samples)
    times, A, B = linearization
    if A.shape != (len(times), orbit.dim, orbit.dim) or B.shape != (len(times), orbit.dim, feedback.m):
        raise ValueError(f"linearization must have A ({len(times)}, {orbit.dim}, {orbit.dim}) and B "
                         f"({len(times)}, {orbit.dim}, {feedback.m}); got {A.shape}, {B.shape}")
    P, count = periodic_riccati(times, orbit.period, A, B, Q, R)
    K = -np.linalg.solve(R, B.transpose(0, 2, 1) @ P)
    return TransverseDesign(
        orbit=orbit, feedback=feedback, times=times, A=A, B=B, P=P, K=K, Q=Q, R=R, riccati_periods=count,
        multipliers=floquet_multipliers(times, orbit.period, A + B @ K),
    )


class OrbitalStabilizer(ReferenceController):
    """``u = U(s, K(τ) x⊥(s))`` on observations that hold the state ``s = [q, q̇]``.

    Args:
        design: a :class:`TransverseDesign`.
        action_low, action_high: as :class:`ReferenceController` (physical units).
        layout: the observation's layout; ``None``: the observation is the state itself
            (``2n`` entries).
        state_blocks: the blocks of ``layout`` whose entries, concatenated in this order,
            are ``s`` (required with ``layout``).
        hold_compensation: the env holds each action for one control period (zero-order
            hold), which lags the orbit's feedforward force ``u*(t)`` by half a period; on
            these orbits the lag acts as a periodic disturbance of ``ÿ`` amplified by |α|
            and leaves an O(control period) orbit-distance floor (≈ 0.1 at 10 ms for the
            cart-pendulum). With ``True`` the action is the interval average of the
            linear extrapolation of the law, ``u_k + ½(u_k − u_{k−1})`` (Adams–Bashforth 2),
            which lowers the floor to O(period²) (≈ 4·10⁻⁴ at 10 ms). It assumes one call
            per control period; :meth:`reset` forgets ``u_{k−1}``.
    """

    def __init__(self, design: TransverseDesign, action_low: np.ndarray, action_high: np.ndarray, *,
                 layout: ObservationLayout | None = None, state_blocks: Sequence[str] = (),
                 hold_compensation: bool = True):
        n = design.orbit.n
        self._state = state_entries(layout, state_blocks, 2 * n)
        super().__init__(2 * n if layout is None else layout.size, action_low, action_high)
        self.hold_compensation = bool(hold_compensation)
        self._previous: np.ndarray | None = None
        self.design = design
        self.orbit = design.orbit
        self._n = n
        self._K = np.concatenate([design.K, design.K[:1]])  # wrap point for interpolation
        self._dt = float(design.times[1] - design.times[0])
        self._n_gain = len(design.times)
        self.last_phase = 0.0
        self.last_transverse = np.zeros(self.orbit.dim)

    def state_of(self, observation: np.ndarray) -> np.ndarray:
        """The state ``s = [q, q̇]``, shape ``(2n,)``, held by ``observation``."""
        return observation[self._state]

    def reset_state(self) -> None:
        self._previous = None
        self.last_phase = 0.0
        self.last_transverse = np.zeros(self.orbit.dim)

    @property
    def multipliers(self) -> np.ndarray:
        """Closed-loop Floquet multipliers of the design (diagnostic)."""
        return self.design.multipliers

    def gain(self, tau: float) -> np.ndarray:
        """``K(τ)``, shape ``(m, 2n − 1)``, linearly interpolated."""
        x = tau / self._dt
        i = int(x)
        if i >= self._n_gain:
            i, x = self._n_gain - 1, float(self._n_gain)
        f = x - i
        return self._K[i] + f * (self._K[i + 1] - self._K[i])

    def act(self, observation: np.ndarray) -> np.ndarray:
        s = observation[self._state]
        n, k = self._n, self.orbit.generator
        tau = self.orbit.phase_time(s[k], s[n + k])
        x = self.orbit.transverse_coordinates(s)
        self.last_phase, self.last_transverse = tau, x
        u = self.design.feedback.input(s[:n], s[n:], self.gain(tau) @ x)
        if not self.hold_compensation:
            return u
        previous, self._previous = self._previous, u
        return u if previous is None else 1.5 * u - 0.5 * previous


__all__ = [
    "FeedbackTransform",
    "transverse_rate",
    "transverse_jacobian",
    "transverse_linearization",
    "periodic_riccati",
    "floquet_multipliers",
    "TransverseDesign",
    "design",
    "OrbitalStabilizer",
    "state_entries",
]
