"""Feedback linearization / computed torque (Gans, *Advanced dynamics*, lecture 26).

For ``M(q) q̈ + h(q, q̇) = Q`` with the torques acting one each on the actuated
coordinates ``a`` (``Q_a = τ``, ``Q_u = 0``), ask every actuated coordinate to obey the
linear error equation ``ë + 2ζω ė + ω² e = 0`` (e = q_a − q_a,d), i.e. ``q̈_a = v`` with

    v = q̈_d − 2ζω (q̇_a − q̇_d) − ω² (q_a − q_d),

eliminate the unactuated accelerations with the full mass matrix,
``q̈_u = −M_uu⁻¹ (M_ua v + h_u)``, and apply ``τ = M_au q̈_u + M_aa v + h_a``.

:class:`ComputedTorqueController` is that law for any model given as a ``(q, q̇) -> (M, h)``
callable and a reference; :class:`DiverController` and :class:`DoublePendulumController`
configure it from a system's ``(Params, Task)`` and observation layout, and the factories
build them from a :class:`~uact_gym.models.interface.ControlSpec`.
"""

from __future__ import annotations

import functools
from types import ModuleType
from typing import Any, Callable, ClassVar, NamedTuple

import numpy as np

from uact_gym.baselines.base import ReferenceController
from uact_gym.models import diver as diver_model
from uact_gym.models import double_pendulum as pendulum_model
from uact_gym.models.interface import ControlSpec, ObservationLayout

#: the lecture's closed-loop error dynamics: critically damped, ω = 20 rad/s
DEFAULT_ZETA = 1.0
DEFAULT_OMEGA = 20.0


def outer_loop(q_a, qd_a, reference: tuple[np.ndarray, np.ndarray, np.ndarray], zeta: float, omega: float) -> np.ndarray:
    """Commanded accelerations ``v`` of the actuated coordinates (rad/s², per coordinate).

    Args:
        q_a, qd_a: actuated coordinates and rates, each (n_a,).
        reference: ``(q_d, q̇_d, q̈_d)``, each (n_a,).
    """
    q_d, qd_d, qdd_d = reference
    return qdd_d - 2.0 * zeta * omega * (np.asarray(qd_a) - qd_d) - omega**2 * (np.asarray(q_a) - q_d)


def computed_torque(M: np.ndarray, h: np.ndarray, actuated: tuple[int, ...], v: np.ndarray) -> np.ndarray:
    """Torques ``τ`` (n_a,) that give the actuated coordinates the accelerations ``v``.

    Args:
        M: full mass matrix (n, n); h: bias (n,) so that ``M q̈ + h = Q``.
        actuated: indices of the actuated coordinates (``Q`` is ``τ`` there, 0 elsewhere).
        v: commanded accelerations of the actuated coordinates (n_a,).
    """
    s = _split(len(h), tuple(actuated))
    if s.u is None:
        return M[s.aa] @ v + h[s.a]
    qdd_u = -np.linalg.solve(M[s.uu], M[s.ua] @ v + h[s.u])
    return M[s.au] @ qdd_u + M[s.aa] @ v + h[s.a]


class _Split(NamedTuple):
    """Indices of the actuated (a) and unactuated (u) coordinates and of the blocks of M
    (``M[aa]`` is M_aa, ...): slices where the coordinates are contiguous (views, no copies);
    the unactuated ones are ``None`` when every coordinate is actuated."""

    a: slice | np.ndarray
    u: slice | np.ndarray | None
    aa: tuple
    au: tuple | None
    ua: tuple | None
    uu: tuple | None


@functools.lru_cache(maxsize=None)
def _split(n: int, actuated: tuple[int, ...]) -> _Split:
    """The index structure of :func:`computed_torque` for ``actuated`` among ``n``, built once."""
    a = _index(actuated)
    unactuated = tuple(i for i in range(n) if i not in actuated)
    if not unactuated:
        return _Split(a, None, _block(a, a, n), None, None, None)
    u = _index(unactuated)
    return _Split(a, u, _block(a, a, n), _block(a, u, n), _block(u, a, n), _block(u, u, n))


def _index(coords: tuple[int, ...]) -> slice | np.ndarray:
    """``coords`` as a slice where they are contiguous and increasing, else an index array."""
    if coords == tuple(range(coords[0], coords[-1] + 1)):
        return slice(coords[0], coords[-1] + 1)
    return np.array(coords, dtype=int)


def _block(rows: slice | np.ndarray, cols: slice | np.ndarray, n: int) -> tuple:
    """Index of the block ``M[rows][:, cols]`` of an (n, n) matrix."""
    if isinstance(rows, slice) and isinstance(cols, slice):
        return rows, cols
    return np.ix_(np.arange(n)[rows], np.arange(n)[cols])


class ComputedTorqueController(ReferenceController):
    """Computed torque for a model ``(M, h)`` tracking a reference of its actuated coordinates.

    Args:
        dynamics: ``(q, q̇) -> (M, h)``, the mass matrix (n, n) and bias (n,) of the model.
        actuated: indices of the actuated coordinates in q.
        decode: ``obs -> (t, q, q̇)``: the clock (s) and the generalized state the law needs.
        reference: ``t -> (q_d, q̇_d, q̈_d)`` for the actuated coordinates.
        zeta, omega: damping ratio and natural frequency (rad/s) of the error dynamics.
        observation_dim, action_low, action_high: as :class:`ReferenceController`.
    """

    def __init__(
        self,
        *,
        dynamics: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
        actuated: tuple[int, ...],
        decode: Callable[[np.ndarray], tuple[float, np.ndarray, np.ndarray]],
        reference: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
        zeta: float,
        omega: float,
        observation_dim: int,
        action_low: np.ndarray,
        action_high: np.ndarray,
    ):
        super().__init__(observation_dim, action_low, action_high)
        self.dynamics, self.actuated = dynamics, tuple(actuated)
        self._actuated_index = _index(self.actuated)
        self.decode, self.reference = decode, reference
        self.zeta, self.omega = float(zeta), float(omega)

    def act(self, observation: np.ndarray) -> np.ndarray:
        t, q, qd = self.decode(observation)
        a = self._actuated_index
        v = outer_loop(q[a], qd[a], self.reference(t), self.zeta, self.omega)
        M, h = self.dynamics(q, qd)
        return computed_torque(M, h, self.actuated, v)


# ---------------------------------------------------------------------- the lecture's two systems
class LectureController(ComputedTorqueController):
    """Computed torque for one of the lecture's systems, configured from its model module
    (``model``: ``Task``, ``observation_layout``, ``ACTUATED``) and built from
    ``(Params, Task)``; subclasses read the observation's blocks in :meth:`_read_layout`
    and give the dynamics, the decoding and the reference.

    Args:
        params: the controller's model (may differ from the plant's).
        task: the task (default the model's ``Task()``).
        zeta, omega: damping ratio and natural frequency (rad/s) of the error dynamics.
        action_bound: bound of the joint torques, N·m (a number or one per joint; default
            the task's ``max_torque``).
        layout: the observation's layout (default: the model's for ``task``).
    """

    model: ClassVar[ModuleType]

    def __init__(self, params: Any, task: Any = None, *, zeta: float = DEFAULT_ZETA, omega: float = DEFAULT_OMEGA,
                 action_bound: Any = None, layout: ObservationLayout | None = None):
        model = self.model
        task = model.Task() if task is None else task
        layout = model.observation_layout(task) if layout is None else layout
        self.params, self.task = params, task
        self._read_layout(layout)
        bound = np.broadcast_to(np.asarray(task.max_torque if action_bound is None else action_bound,
                                           dtype=np.float64), (len(model.ACTUATED),))
        if not (np.all(np.isfinite(bound)) and np.all(bound > 0.0)):
            raise ValueError(f"action_bound must be positive and finite (N·m), got {action_bound!r}")
        super().__init__(dynamics=self._dynamics(params), actuated=model.ACTUATED, decode=self._decode,
                         reference=self._reference, zeta=zeta, omega=omega, observation_dim=layout.size,
                         action_low=-bound, action_high=bound.copy())

    @classmethod
    def from_spec(cls, params: Any, task: Any, spec: ControlSpec, **overrides: Any) -> "LectureController":
        """The controller of ``spec``'s torque bound and layout (``overrides``: the other
        arguments): what ``uact_gym.baselines.make`` builds."""
        kwargs: dict[str, Any] = dict(action_bound=spec.action_high, layout=spec.layout)
        kwargs.update(overrides)
        return cls(params, task, **kwargs)

    def _read_layout(self, layout: ObservationLayout) -> None:
        """Keep the positions of the blocks :meth:`_decode` reads."""
        raise NotImplementedError

    def _dynamics(self, params: Any) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        raise NotImplementedError

    def _decode(self, obs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.task.reference(t)


#: samples of the fold scale on which the entry planner tabulates the rotation
_ENTRY_PLAN_SAMPLES = 33


class DiverController(LectureController):
    """Computed torque for ``UAct/Diver-v0`` on the full 5×5 mass matrix, on observations
    with the blocks ``time``, ``theta``, ``joint_angles``, ``theta_dot``, ``joint_rates``
    (and, task ``"entry"``, ``entry_angle``) of ``models.diver.observation_layout``; actions
    the hip and shoulder torques, N·m. Arguments as :class:`LectureController`.

    Task ``"profile"``: track the task's profile ``A sin²(π t/t_f)`` (``Task.reference``).
    Task ``"entry"``: at the first call of an episode, read the angular momentum about the
    centre of mass and the commanded entry angle from the observation and choose the fold
    ``s A`` (0 ≤ s ≤ 1) whose perfectly tracked rotation
    (``models.diver.rotation_under_profile`` on the controller's Params) ends at the entry
    angle; then track it (s clipped to [0, 1] when the angle is out of reach).
    """

    model = diver_model

    def __init__(self, params: diver_model.Params, task: diver_model.Task | None = None, **kwargs: Any):
        super().__init__(params, task, **kwargs)
        task = self.task
        entry = task.name == "entry"
        self.scale: float | None = None if entry else 1.0
        if entry:
            # rotation(s; H) = H a(s) − b(s): tabulate a, b once (the law is linear in H)
            amplitude, t_f = np.asarray(task.profile_amplitude, dtype=np.float64), task.t_f
            self._scales = np.linspace(0.0, 1.0, _ENTRY_PLAN_SAMPLES)
            zero = np.array([diver_model.rotation_under_profile(0.0, t_f, s * amplitude, params) for s in self._scales])
            unit = np.array([diver_model.rotation_under_profile(1.0, t_f, s * amplitude, params) for s in self._scales])
            self._per_momentum, self._offset = unit - zero, -zero

    def _read_layout(self, layout: ObservationLayout) -> None:
        self._time, self._theta, self._theta_dot = (layout.index(n) for n in ("time", "theta", "theta_dot"))
        self._phi, self._phi_dot = layout.slice("joint_angles"), layout.slice("joint_rates")
        self._entry_angle = layout.index("entry_angle") if self.task.name == "entry" else None

    def _dynamics(self, params: diver_model.Params):
        return diver_model.ClosedFormDynamics(params).mass_matrix_and_bias  # the constants once per Params

    def _decode(self, obs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        # M and h do not depend on the position or the velocity of link 2's centre (the
        # flight is translation invariant), which the env does not observe: set them to 0
        x = obs.tolist()
        (phi1, phi3), (phi1_dot, phi3_dot) = x[self._phi], x[self._phi_dot]
        return (x[self._time], np.array([0.0, 0.0, x[self._theta], phi1, phi3]),
                np.array([0.0, 0.0, x[self._theta_dot], phi1_dot, phi3_dot]))

    def _reference(self, t: float):
        return self.task.reference(t, self.scale)

    def plan_entry(self, observation: np.ndarray) -> float:
        """Fold scale s in [0, 1] whose tracked rotation reaches the commanded entry angle."""
        _, q, qd = self._decode(observation)
        entry_angle = float(observation[self._entry_angle])
        row = diver_model.rotational_mass_matrix(q[3], q[4], self.params)[0]
        H = float(row @ qd[2:])
        rotations = H * self._per_momentum - self._offset
        needed = entry_angle - q[2]
        if H < 0.0:  # spinning backwards: mirror so that the table increases with s
            rotations, needed = -rotations, -needed
        if not np.all(np.diff(rotations) > 0.0):
            raise RuntimeError("the tracked rotation does not grow with the fold; cannot plan the entry")
        return float(np.interp(needed, rotations, self._scales))  # clipped to [0, 1] at the ends

    def reset_state(self) -> None:
        if self.task.name == "entry":
            self.scale = None

    def act(self, observation: np.ndarray) -> np.ndarray:
        if self.scale is None:
            self.scale = self.plan_entry(observation)
        return super().act(observation)


class DoublePendulumController(LectureController):
    """The lecture's computed torque for ``UAct/DoublePendulum-v0``: both angles actuated,
    so ``τ = M v + h``, tracking the task's reference (``Task.reference``: the upright, or
    the out-of-phase sinusoids), on observations with the blocks ``time``, ``angles`` and
    ``rates`` of ``models.double_pendulum.observation_layout``; actions τ₁, τ₂ in N·m.
    Arguments as :class:`LectureController`."""

    model = pendulum_model

    def _read_layout(self, layout: ObservationLayout) -> None:
        self._time, self._angles, self._rates = layout.index("time"), layout.slice("angles"), layout.slice("rates")

    def _dynamics(self, params: pendulum_model.Params):
        return functools.partial(pendulum_model.mass_matrix_and_bias, p=params)

    def _decode(self, obs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        return float(obs[self._time]), np.asarray(obs[self._angles], dtype=np.float64), np.asarray(obs[self._rates], dtype=np.float64)


def make_diver_controller(params: diver_model.Params, task: diver_model.Task, spec: ControlSpec,
                          **overrides: Any) -> DiverController:
    """Factory for ``uact_gym.baselines.make``: the lecture's computed torque for
    ``UAct/Diver-v0`` (``overrides``: ``zeta``, ``omega`` and the other arguments)."""
    return DiverController.from_spec(params, task, spec, **overrides)


def make_double_pendulum_controller(params: pendulum_model.Params, task: pendulum_model.Task, spec: ControlSpec,
                                    **overrides: Any) -> DoublePendulumController:
    """Factory for ``uact_gym.baselines.make``: the lecture's computed torque for
    ``UAct/DoublePendulum-v0`` (``overrides``: ``zeta``, ``omega`` and the other arguments)."""
    return DoublePendulumController.from_spec(params, task, spec, **overrides)


__all__ = ["outer_loop", "computed_torque", "ComputedTorqueController", "LectureController", "DiverController",
           "DoublePendulumController", "make_diver_controller", "make_double_pendulum_controller"]
