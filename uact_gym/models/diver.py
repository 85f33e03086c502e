"""The three-link planar diver in free flight (Gans, *Advanced dynamics*, lectures 25–26).

Three uniform slender rods in the vertical (y, z) plane — link 1 the legs (bottom), link 2
the trunk (the reference link), link 3 the arms (top) — joined end to end by revolute
joints (hip between 1 and 2, shoulder between 2 and 3), flying under uniform gravity.

Coordinates (the lecture's choice, which isolates each joint torque in one equation):

    q = (y₂, z₂, θ, φ₁, φ₃)

``(y₂, z₂)`` the centre of link 2 (m, y horizontal, z up), θ the absolute angle of link 2
(rad, counter-clockwise from the upward vertical), and the joint angles

    φ₁ = θ − θ₁,   φ₃ = θ₃ − θ,

the turning angles along the chain from the feet to the hands (θᵢ the absolute angle of
link i). A link at angle α points along ``e(α) = (−sin α, cos α)`` from its foot-side end
to its hand-side end. The joint torques act only on φ₁, φ₃: ``Q = (0, 0, 0, τ₁, τ₃)``.

The equations of motion are ``M(q) q̈ + h(q, q̇) = Q`` with ``M`` the full 5×5 mass matrix
and ``h`` the centripetal and gravity terms. The system's centre of mass is ballistic and
its angular momentum about the centre of mass is conserved (θ is cyclic in the centre of
mass frame). Because gravity's generalized force is ``G = M (0, g, 0, 0, 0)``, gravity
does not enter the internal (shape) dynamics once the unactuated accelerations are
eliminated.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, ClassVar, Mapping

import numpy as np

from uact_gym.models._params import Bound, ModelParams, ModelTask, NONNEGATIVE, POSITIVE
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout

#: 70 kg body split equally over three links (our default, ``docs/reference/diver.md``)
_DEFAULT_LINK_MASS = 70.0 / 3.0
#: joint angle at which the two outboard links of an equal-link diver close an equilateral
#: triangle (feet touch hands); the lecture's peak of the manoeuvre
TOUCH_ANGLE = 2.0 * np.pi / 3.0
#: number of coordinates
N_Q = 5
#: the state vector ``(q, q̇)`` (the env's ``info["state"]``): link 2's centre (m), θ, φ₁, φ₃
#: (rad), and their rates
STATE_NAMES = ("y2", "z2", "theta", "phi1", "phi3", "y2_dot", "z2_dot", "theta_dot", "phi1_dot", "phi3_dot")
#: indices of the unactuated (y₂, z₂, θ) and actuated (φ₁, φ₃) coordinates in q
UNACTUATED = (0, 1, 2)
ACTUATED = (3, 4)
#: the task variants (``Task.name``, the env's ``task`` keyword argument)
TASKS = ("profile", "entry")


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters (our defaults; the lecture gives none).

    Attributes:
        L1, L2, L3: lengths of the legs, trunk and arms, m.
        m1, m2, m3: their masses, kg (uniform slender rods, Iᵢ = mᵢLᵢ²/12).
        g: gravitational acceleration, m/s² (along −z).
    """

    L1: float = 0.6
    L2: float = 0.6
    L3: float = 0.6
    m1: float = _DEFAULT_LINK_MASS
    m2: float = _DEFAULT_LINK_MASS
    m3: float = _DEFAULT_LINK_MASS
    g: float = 9.81

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "L1": POSITIVE, "L2": POSITIVE, "L3": POSITIVE,
        "m1": POSITIVE, "m2": POSITIVE, "m3": POSITIVE,
        "g": NONNEGATIVE,
    }

    @property
    def lengths(self) -> np.ndarray:
        """``(L1, L2, L3)``, m."""
        return np.array([self.L1, self.L2, self.L3])

    @property
    def masses(self) -> np.ndarray:
        """``(m1, m2, m3)``, kg."""
        return np.array([self.m1, self.m2, self.m3])

    @property
    def inertias(self) -> np.ndarray:
        """Central moments of inertia of the slender rods, ``mᵢLᵢ²/12``, kg·m²."""
        return self.masses * self.lengths**2 / 12.0

    @property
    def total_mass(self) -> float:
        return float(self.m1 + self.m2 + self.m3)


# ---------------------------------------------------------------------- task
@dataclasses.dataclass(frozen=True)
class Task(ModelTask):
    """The task of ``UAct/Diver-v0``, shared by the env, its computed-torque controller and
    its figures: the flight (time, take-off), the shape profile φ_d(t) = A sin²(π t/t_f)
    (:meth:`reference`), the entry angle, the torque and joint bounds, the start spread and
    the success tolerances. Every field is a keyword argument of the env (``name`` as ``task``)."""

    #: ``"profile"`` (follow the shape profile) or ``"entry"`` (θ(t_f) = ``entry_angle``, straight)
    name: str = "profile"
    #: flight time from take-off to water entry, s
    t_f: float = 1.5
    #: Ω₀ = θ̇(0), the take-off spin, rad/s
    takeoff_spin: float = 2.0
    #: centre-of-mass velocity at take-off, (y, z) m/s; ``None``: (0, g t_f/2), back at
    #: take-off height at t_f
    takeoff_velocity: tuple[float, ...] | None = None
    #: peaks (A₁, A₃) of the shape profile, rad (each inside (−joint_limit, joint_limit))
    profile_amplitude: tuple[float, ...] = (TOUCH_ANGLE, TOUCH_ANGLE)
    #: commanded θ(t_f) of the ``"entry"`` task, rad (π: head first, vertical)
    entry_angle: float = math.pi
    #: bound of both joint torques, N·m
    max_torque: float = 400.0
    #: |φᵢ| beyond which the episode terminates, rad
    joint_limit: float = 0.9 * math.pi
    #: half-width of the uniform start spread of θ, φ₁, φ₃ (rad) and their rates (rad/s)
    reset_noise_scale: float = 0.02
    #: ``"profile"``: max |φᵢ − φ_d,i| below which the shape counts as tracked, rad
    success_tracking: float = 0.05
    #: ``"entry"``: |θ(t_f) − entry_angle| below which the entry counts as on target, rad
    success_entry_angle: float = 0.1
    #: ``"entry"``: |φᵢ(t_f)| below which the body counts as straight (limbs closed), rad
    success_entry_limbs: float = 0.1

    _choices: ClassVar[Mapping[str, tuple]] = {"name": TASKS}
    _lengths: ClassVar[Mapping[str, int]] = {"takeoff_velocity": 2}
    _bounds: ClassVar[Mapping[str, Bound]] = {
        "t_f": POSITIVE, "max_torque": POSITIVE, "reset_noise_scale": NONNEGATIVE,
        "joint_limit": Bound(0.0, math.pi, high_open=False),
        "success_tracking": POSITIVE, "success_entry_angle": POSITIVE, "success_entry_limbs": POSITIVE,
    }

    def _check(self) -> None:
        self._require("profile_amplitude", Bound(-self.joint_limit, self.joint_limit))

    def reference(self, t: float, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shape profile ``(φ_d, φ̇_d, φ̈_d)`` at ``t`` (s), each (2,) in rad, rad/s,
        rad/s²: :func:`sine_squared_profile` of ``t_f`` and ``scale`` × ``profile_amplitude``
        (the entry controller's fold is a ``scale`` in [0, 1])."""
        return sine_squared_profile(t, self.t_f, tuple(scale * a for a in self.profile_amplitude))

    def reference_values(self, t: float) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """:meth:`reference` (of scale 1) as tuples of floats, for the env's every step."""
        return sine_squared_profile_values(t, self.t_f, self.profile_amplitude)

    def shape_values(self, t: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """``(φ_d, φ̇_d)`` of :meth:`reference_values` (the same floats), for the env's every
        step: :func:`sine_squared_shape_and_rate`."""
        return sine_squared_shape_and_rate(t, self.t_f, self.profile_amplitude)

    def takeoff_centre_velocity(self, params: "Params") -> tuple[float, float]:
        """The centre of mass's take-off velocity (y, z), m/s: ``takeoff_velocity``, or
        (0, g t_f/2) under ``params``."""
        if self.takeoff_velocity is not None:
            return self.takeoff_velocity
        return (0.0, params.g * self.t_f / 2.0)


def observation_layout(task: Task, clock_bound: float | None = None) -> ObservationLayout:
    """``[t, θ, φ (2), θ̇, φ̇ (2), φ_d (2), φ̇_d (2)]``, and for ``"entry"`` the commanded
    entry angle: the clock, the trunk angle, the joint angles, their rates and the profile.

    Args:
        task: the diver's task.
        clock_bound: the largest time observed, s: the env's last step, ``t_f`` on its
            control grid (the env passes it; the control period is no setting of the task).
            Default ``t_f``.
    """
    amplitude, t_f = task.profile_amplitude, task.t_f
    # φ̇_d = A (π/t_f) sin(2π t/t_f): one float32 step wider, for the rounding of 2 sin cos
    rate = [np.float32(abs(a) * math.pi / t_f) for a in amplitude]
    blocks = [
        ObservationBlock("time", 1, "s", "t, time since take-off", 0.0, t_f if clock_bound is None else clock_bound),
        ObservationBlock("theta", 1, "rad", "θ, trunk angle from the upward vertical (CCW, unwrapped)"),
        ObservationBlock("joint_angles", 2, "rad", "φ₁ (hip), φ₃ (shoulder)"),
        ObservationBlock("theta_dot", 1, "rad/s", "θ̇"),
        ObservationBlock("joint_rates", 2, "rad/s", "φ̇₁, φ̇₃"),
        ObservationBlock("reference_angles", 2, "rad", "φ_d,1, φ_d,3 = A sin²(π t/t_f)",
                         tuple(min(a, 0.0) for a in amplitude), tuple(max(a, 0.0) for a in amplitude)),
        ObservationBlock("reference_rates", 2, "rad/s", "φ̇_d,1, φ̇_d,3",
                         tuple(float(np.nextafter(-r, np.float32(-np.inf))) for r in rate),
                         tuple(float(np.nextafter(r, np.float32(np.inf))) for r in rate)),
    ]
    if task.name == "entry":  # constant over an episode; any angle (a reset may change it)
        blocks.append(ObservationBlock("entry_angle", 1, "rad", "θ_entry, the commanded θ(t_f)"))
    return layout(*blocks)


# ---------------------------------------------------------------------- kinematics
def direction(angle: float) -> np.ndarray:
    """Unit vector ``e(α) = (−sin α, cos α)`` of a link at absolute angle α (rad)."""
    return np.array([-np.sin(angle), np.cos(angle)])


#: ∂(θ₁, θ₂, θ₃)/∂q — the link angles are θ₁ = θ − φ₁, θ₂ = θ, θ₃ = θ + φ₃
ANGLE_JACOBIAN = np.array([
    [0.0, 0.0, 1.0, -1.0, 0.0],
    [0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0, 1.0],
])


def link_angles(q: np.ndarray) -> np.ndarray:
    """Absolute link angles ``(θ₁, θ₂, θ₃)`` (rad) from ``q`` (5,)."""
    return ANGLE_JACOBIAN @ np.asarray(q, dtype=np.float64)


def _lever_arms(p: Params) -> np.ndarray:
    """``c[i, k]``: link i's centre is ``r₂ + Σₖ c[i, k] e(θₖ)`` (m), shape (3, 3)."""
    L1, L2, L3 = p.lengths
    return np.array([
        [-L1 / 2.0, -L2 / 2.0, 0.0],  # legs: hip = r₂ − L₂/2 e(θ), centre = hip − L₁/2 e(θ₁)
        [0.0, 0.0, 0.0],
        [0.0, L2 / 2.0, L3 / 2.0],  # arms: shoulder = r₂ + L₂/2 e(θ), centre = shoulder + L₃/2 e(θ₃)
    ])


def _directions(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``e(θₖ)`` and ``de/dα(θₖ)`` of the three links, each (3, 2)."""
    s, c = np.sin(angles), np.cos(angles)
    return np.stack([-s, c], axis=1), np.stack([-c, -s], axis=1)


#: ∂r₂/∂q: the translation part shared by every link centre's Jacobian
_TRANSLATION = np.eye(2, N_Q)


def link_centres(q: np.ndarray, p: Params) -> np.ndarray:
    """Centres of mass of the links, shape (3, 2), m."""
    q = np.asarray(q, dtype=np.float64)
    e, _ = _directions(link_angles(q))
    return q[:2] + _lever_arms(p) @ e


def link_jacobians(q: np.ndarray, p: Params) -> np.ndarray:
    """``∂rᵢ/∂q`` of the link centres, shape (3, 2, 5):
    ``Jᵢ = ∂r₂/∂q + Σₖ cᵢₖ de/dα(θₖ) ∂θₖ/∂q``."""
    _, de = _directions(link_angles(np.asarray(q, dtype=np.float64)))
    return _TRANSLATION + np.einsum("ik,ka,kl->ial", _lever_arms(p), de, ANGLE_JACOBIAN)


def link_velocities(q: np.ndarray, qd: np.ndarray, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """Velocities of the link centres (3, 2) in m/s and angular velocities (3,) in rad/s."""
    qd = np.asarray(qd, dtype=np.float64)
    return link_jacobians(q, p) @ qd, ANGLE_JACOBIAN @ qd


def joint_positions(q: np.ndarray, p: Params) -> dict[str, np.ndarray]:
    """World positions (m) of the feet, hip, shoulder and hands."""
    q = np.asarray(q, dtype=np.float64)
    th1, th2, th3 = link_angles(q)
    L1, L2, L3 = p.lengths
    hip = q[:2] - L2 / 2.0 * direction(th2)
    shoulder = q[:2] + L2 / 2.0 * direction(th2)
    return {
        "feet": hip - L1 * direction(th1),
        "hip": hip,
        "shoulder": shoulder,
        "hands": shoulder + L3 * direction(th3),
    }


def feet_hands_gap(q, lengths) -> float:
    """Distance between the free ends of links 1 and 3 (the feet and the hands), m.

    ``|hands − feet|`` with ``hip, shoulder = r₂ ∓ L₂/2 e(θ)``, ``feet = hip − L₁ e(θ₁)`` and
    ``hands = shoulder + L₃ e(θ₃)`` (:func:`joint_positions`), in plain floats: the env's
    per-step metric. ``q`` (5,) and ``lengths`` ``(L1, L2, L3)`` in m (``Params.lengths``):
    arrays or sequences of floats.
    """
    y2, z2, theta, phi1, phi3 = q
    L1, L2, L3 = lengths
    th1, th3 = theta - phi1, theta + phi3
    ey, ez = -math.sin(theta), math.cos(theta)
    half = L2 / 2.0
    hip, shoulder = (y2 - half * ey, z2 - half * ez), (y2 + half * ey, z2 + half * ez)
    feet = (hip[0] - L1 * -math.sin(th1), hip[1] - L1 * math.cos(th1))
    hands = (shoulder[0] + L3 * -math.sin(th3), shoulder[1] + L3 * math.cos(th3))
    gap = np.array([hands[0] - feet[0], hands[1] - feet[1]])
    return math.sqrt(gap.dot(gap))  # as np.linalg.norm (a BLAS dot)


def centre_of_mass(q: np.ndarray, p: Params) -> np.ndarray:
    """The system's centre of mass ``(y_c, z_c)``, m."""
    return p.masses @ link_centres(q, p) / p.total_mass


def centre_of_mass_velocity(q: np.ndarray, qd: np.ndarray, p: Params) -> np.ndarray:
    """``(ẏ_c, ż_c)``, m/s."""
    v, _ = link_velocities(q, qd, p)
    return p.masses @ v / p.total_mass


def angular_momentum(q: np.ndarray, qd: np.ndarray, p: Params) -> float:
    """Angular momentum about the system's centre of mass (counter-clockwise), kg·m²/s.

    ``H = Σᵢ mᵢ (rᵢ − r_c) × (ṙᵢ − ṙ_c) + Iᵢ θ̇ᵢ``, conserved in free flight; evaluated in
    closed form by :meth:`ClosedFormDynamics.angular_momentum`.
    """
    return ClosedFormDynamics(p).angular_momentum(q, qd)


# ---------------------------------------------------------------------- dynamics
class ClosedFormDynamics:
    """The equations of motion ``M(q) q̈ + h(q, q̇) = Q`` for one ``Params``, in closed form
    with the constants computed once (the one implementation: the module functions
    :func:`mass_matrix`, :func:`bias`, :func:`mass_matrix_and_bias` and
    :func:`angular_momentum` build one per call; controllers and the env keep one).

    From the link-centre Jacobians ``Jᵢ = ∂rᵢ/∂q`` (:func:`link_jacobians`) and the angle
    rows ``jᵢ = ∂θᵢ/∂q`` (:data:`ANGLE_JACOBIAN`):

        M = Σᵢ mᵢ Jᵢᵀ Jᵢ + Iᵢ jᵢᵀ jᵢ,   h = Σᵢ mᵢ Jᵢᵀ (J̇ᵢ q̇ + g ẑ),   J̇ᵢ q̇ = −Σₖ cᵢₖ θ̇ₖ² e(θₖ)

    (planar rods: no gyroscopic term). With the lever arms ``c`` of :func:`_lever_arms`,
    ``wₖ = Σᵢ mᵢcᵢₖ`` and ``Wₖₗ = Σᵢ mᵢcᵢₖcᵢₗ``, and since ``e′(θₖ)·e′(θₗ) = cos(θₖ − θₗ)``,
    ``e′(θₖ)·e(θₗ) = sin(θₗ − θₖ)`` (e′ = de/dα), the sums over the links become

        M_tt = m I,   M_tr = Σₖ wₖ e′(θₖ) aₖ,   M_rr = Aᵀ R A,  Rₖₗ = Wₖₗ cos(θₖ − θₗ) + Iₖ δₖₗ,
        h_t = −Σₖ wₖ θ̇ₖ² e(θₖ) + m g ẑ,   h_r = Aᵀ ρ,  ρₖ = −Σₗ Wₖₗ θ̇ₗ² sin(θₗ − θₖ) − g wₖ sin θₖ,

    for t = (y₂, z₂), r = (θ, φ₁, φ₃), m the total mass and ``A = ∂(θ₁, θ₂, θ₃)/∂(θ, φ₁, φ₃)``
    (rows aₖ; columns (1, 1, 1), (−1, 0, 0), (0, 0, 1)). No link has a lever arm along both
    θ₁ and θ₃, so ``W₁₃ = 0``; and ``θ₁ − θ₂ = −φ₁``, ``θ₃ − θ₂ = φ₃``.
    """

    def __init__(self, p: Params):
        c, m = _lever_arms(p), p.masses
        W = c.T @ (m[:, None] * c)
        self.w1, self.w2, self.w3 = (m @ c).tolist()
        self.W12, self.W23 = float(W[0, 1]), float(W[1, 2])
        self.R11, self.R22, self.R33 = (np.diag(W) + p.inertias).tolist()  # cos 0 = 1 on the diagonal
        self.total_mass, self.g = p.total_mass, float(p.g)

    def mass_matrix_and_bias(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M(q), h(q, q̇))``, (5, 5) and (5,), for ``q``, ``q̇`` (5,) in m, rad and m/s, rad/s."""
        _, _, theta, phi1, phi3 = np.asarray(q, dtype=np.float64).tolist()
        _, _, theta_dot, phi1_dot, phi3_dot = np.asarray(qd, dtype=np.float64).tolist()
        w1, w2, w3, W12, W23, g = self.w1, self.w2, self.w3, self.W12, self.W23, self.g
        th1, th3 = theta - phi1, theta + phi3
        s1, c1, s2, c2, s3, c3 = math.sin(th1), math.cos(th1), math.sin(theta), math.cos(theta), math.sin(th3), math.cos(th3)
        sp1, cp1, sp3, cp3 = math.sin(phi1), math.cos(phi1), math.sin(phi3), math.cos(phi3)
        # rotation block: R in the link angles, then Aᵀ R A
        R11, R22, R33, R12, R23 = self.R11, self.R22, self.R33, W12 * cp1, W23 * cp3
        M_tt, M_tp1, M_tp3 = R11 + R22 + R33 + 2.0 * (R12 + R23), -(R11 + R12), R23 + R33
        # translation–rotation block: e′(θₖ) = (−cos θₖ, −sin θₖ)
        y_t, z_t = -(w1 * c1 + w2 * c2 + w3 * c3), -(w1 * s1 + w2 * s2 + w3 * s3)
        m = self.total_mass
        M = np.array([
            [m, 0.0, y_t, w1 * c1, -w3 * c3],
            [0.0, m, z_t, w1 * s1, -w3 * s3],
            [y_t, z_t, M_tt, M_tp1, M_tp3],
            [w1 * c1, w1 * s1, M_tp1, R11, 0.0],
            [-w3 * c3, -w3 * s3, M_tp3, 0.0, R33],
        ])
        # bias, with the link rates θ̇ₖ
        v1, v2, v3 = (theta_dot - phi1_dot) ** 2, theta_dot**2, (theta_dot + phi3_dot) ** 2
        rho1 = -W12 * v2 * sp1 - g * w1 * s1
        rho2 = W12 * v1 * sp1 - W23 * v3 * sp3 - g * w2 * s2
        rho3 = W23 * v2 * sp3 - g * w3 * s3
        h = np.array([
            w1 * v1 * s1 + w2 * v2 * s2 + w3 * v3 * s3,
            m * g - (w1 * v1 * c1 + w2 * v2 * c2 + w3 * v3 * c3),
            rho1 + rho2 + rho3,
            -rho1,
            rho3,
        ])
        return M, h

    def angular_momentum(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Angular momentum about the centre of mass, kg·m²/s (:func:`angular_momentum`).

        H = p_θ − (d × P)/m with p_θ = M[θ]·q̇ the momentum conjugate to θ (the angular
        momentum about link 2's centre), P = M[(y, z)]·q̇ the linear momentum and
        d = m(r_c − r₂) = Σₖ wₖ e(θₖ) = (z_t, −y_t); the centre-of-mass velocity cancels, which
        leaves the first row of :func:`rotational_mass_matrix` times ν = (θ̇, φ̇₁, φ̇₃).
        """
        _, _, theta, phi1, phi3 = np.asarray(q, dtype=np.float64).tolist()
        _, _, theta_dot, phi1_dot, phi3_dot = np.asarray(qd, dtype=np.float64).tolist()
        w1, w2, w3 = self.w1, self.w2, self.w3
        th1, th3 = theta - phi1, theta + phi3
        s1, c1, s2, c2, s3, c3 = math.sin(th1), math.cos(th1), math.sin(theta), math.cos(theta), math.sin(th3), math.cos(th3)
        R11, R22, R33, R12, R23 = self.R11, self.R22, self.R33, self.W12 * math.cos(phi1), self.W23 * math.cos(phi3)
        y_t, z_t = -(w1 * c1 + w2 * c2 + w3 * c3), -(w1 * s1 + w2 * s2 + w3 * s3)
        p_theta = (R11 + R22 + R33 + 2.0 * (R12 + R23)) * theta_dot - (R11 + R12) * phi1_dot + (R23 + R33) * phi3_dot
        P_y = y_t * theta_dot + w1 * c1 * phi1_dot - w3 * c3 * phi3_dot   # without m ẏ₂: it cancels
        P_z = z_t * theta_dot + w1 * s1 * phi1_dot - w3 * s3 * phi3_dot
        return p_theta - (y_t * P_y + z_t * P_z) / self.total_mass


def mass_matrix(q: np.ndarray, p: Params) -> np.ndarray:
    """Full mass matrix ``M(q)`` (5, 5) for ``q = (y₂, z₂, θ, φ₁, φ₃)`` (:class:`ClosedFormDynamics`)."""
    return ClosedFormDynamics(p).mass_matrix_and_bias(q, np.zeros(N_Q))[0]


def bias(q: np.ndarray, qd: np.ndarray, p: Params) -> np.ndarray:
    """``h(q, q̇)`` (5,): centripetal terms plus gravity, so that ``M q̈ + h = Q``
    (:class:`ClosedFormDynamics`)."""
    return ClosedFormDynamics(p).mass_matrix_and_bias(q, qd)[1]


def mass_matrix_and_bias(q: np.ndarray, qd: np.ndarray, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """``(M(q), h(q, q̇))``, (5, 5) and (5,) (:class:`ClosedFormDynamics`)."""
    return ClosedFormDynamics(p).mass_matrix_and_bias(q, qd)


def generalized_force(tau: np.ndarray) -> np.ndarray:
    """``Q = (0, 0, 0, τ₁, τ₃)`` (5,) from the joint torques ``(τ₁, τ₃)`` in N·m."""
    Q = np.zeros(N_Q)
    Q[list(ACTUATED)] = tau
    return Q


def body_torques(tau: np.ndarray) -> np.ndarray:
    """Torques (N·m, counter-clockwise) on links 1, 2, 3 equivalent to the joint torques.

    By virtual work ``τ₁ δφ₁ + τ₃ δφ₃ = −τ₁ δθ₁ + (τ₁ − τ₃) δθ₂ + τ₃ δθ₃``: each joint
    torque acts equal and opposite on the two links it joins.
    """
    return np.array(body_torque_values(*tau))


def body_torque_values(tau1: float, tau3: float) -> tuple[float, float, float]:
    """:func:`body_torques` as a tuple of floats (for the simulator, every substep)."""
    return -tau1, tau1 - tau3, tau3


def accelerations(q: np.ndarray, qd: np.ndarray, tau: np.ndarray, p: Params) -> np.ndarray:
    """``q̈ = M⁻¹ (Q − h)`` (5,) under joint torques ``tau`` (2,) N·m."""
    M, h = mass_matrix_and_bias(q, qd, p)
    return np.linalg.solve(M, generalized_force(tau) - h)


def rhs(p: Params, tau: Callable[[float, np.ndarray], np.ndarray]) -> Callable[[float, np.ndarray], np.ndarray]:
    """ODE right-hand side ``f(t, x)`` for ``x = (q, q̇)`` (10,) under ``tau(t, x)`` (N·m)."""

    def f(t: float, x: np.ndarray) -> np.ndarray:
        q, qd = x[:N_Q], x[N_Q:]
        return np.concatenate([qd, accelerations(q, qd, np.asarray(tau(t, x), dtype=np.float64), p)])

    return f


def _jacobian_mass_matrix(q: np.ndarray, p: Params) -> np.ndarray:
    """``M = Σᵢ mᵢ Jᵢᵀ Jᵢ + Iᵢ jᵢᵀ jᵢ`` (5, 5) summed over :func:`link_jacobians`, for
    :func:`rotational_mass_matrix` only: the Diver entry planner's tables are computed from
    these very bits, and :class:`ClosedFormDynamics` (the same matrix to round-off, ~1e-15
    relative) would move the planned fold and so the controller's rollouts in the last bits."""
    J = link_jacobians(q, p)
    mJ = p.masses[:, None, None] * J
    return np.einsum("iak,ial->kl", mJ, J) + ANGLE_JACOBIAN.T @ (p.inertias[:, None] * ANGLE_JACOBIAN)


def rotational_mass_matrix(phi1: float, phi3: float, p: Params) -> np.ndarray:
    """Mass matrix (3, 3) of ``ν = (θ̇, φ̇₁, φ̇₃)`` in the centre-of-mass frame, kg·m².

    The Schur complement of the translation block of ``M``; ``H = (first row) · ν`` is the
    angular momentum about the centre of mass. Independent of θ.
    """
    M = _jacobian_mass_matrix(np.array([0.0, 0.0, 0.0, phi1, phi3]), p)
    t, r = slice(0, 2), slice(2, 5)
    return M[r, r] - M[r, t] @ np.linalg.solve(M[t, t], M[t, r])


# ---------------------------------------------------------------------- the manoeuvre
def sine_squared_profile(t: float, t_f: float, amplitude: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lecture's manoeuvre ``φ_d(t) = A sin²(π t / t_f)`` on each joint.

    Args:
        t: time since take-off, s (the profile is zero outside ``[0, t_f]``).
        t_f: flight time, s.
        amplitude: peak joint angles ``(A₁, A₃)``, rad.

    Returns:
        ``(φ_d, φ̇_d, φ̈_d)``, each (2,), in rad, rad/s, rad/s².
    """
    phi, phi_dot, phi_ddot = sine_squared_profile_values(t, t_f, np.asarray(amplitude, dtype=np.float64).tolist())
    return np.array(phi), np.array(phi_dot), np.array(phi_ddot)


def sine_squared_profile_values(t: float, t_f: float, amplitude) -> tuple[tuple[float, ...], ...]:
    """:func:`sine_squared_profile` as tuples of floats (``amplitude`` a sequence of floats)."""
    if t < 0.0 or t > t_f:
        zero = (0.0,) * len(amplitude)
        return zero, zero, zero
    w = math.pi / t_f
    s, c = math.sin(w * t), math.cos(w * t)
    shape, rate, curvature = s * s, 2.0 * w * s * c, 2.0 * w * w * (c * c - s * s)
    return (tuple(a * shape for a in amplitude), tuple(a * rate for a in amplitude),
            tuple(a * curvature for a in amplitude))


def sine_squared_shape_and_rate(t: float, t_f: float, amplitude) -> tuple[tuple[float, float], tuple[float, float]]:
    """The first two of :func:`sine_squared_profile_values` for two amplitudes ``(A₁, A₃)``
    (the same floating-point operations, without the curvature and the generators)."""
    a1, a3 = amplitude
    if t < 0.0 or t > t_f:
        return (0.0, 0.0), (0.0, 0.0)
    w = math.pi / t_f
    s, c = math.sin(w * t), math.cos(w * t)
    shape, rate = s * s, 2.0 * w * s * c
    return (a1 * shape, a3 * shape), (a1 * rate, a3 * rate)


def rotation_under_profile(
    H: float, t_f: float, amplitude: np.ndarray, p: Params, n_points: int = 401
) -> float:
    """Rotation θ(t_f) − θ(0) (rad) of a body with angular momentum ``H`` (kg·m²/s) about
    its centre of mass whose joints follow :func:`sine_squared_profile` exactly.

    From ``H = M₀₀ θ̇ + M₀₁ φ̇₁ + M₀₂ φ̇₃`` (first row of :func:`rotational_mass_matrix`),
    integrated with Simpson's rule on ``n_points`` (odd) samples.
    """
    times = np.linspace(0.0, t_f, n_points)
    rates = np.empty(n_points)
    for j, t in enumerate(times):
        phi, phi_dot, _ = sine_squared_profile(t, t_f, amplitude)
        row = rotational_mass_matrix(phi[0], phi[1], p)[0]
        rates[j] = (H - row[1] * phi_dot[0] - row[2] * phi_dot[1]) / row[0]
    h = times[1] - times[0]
    return float(h / 3.0 * (rates[0] + rates[-1] + 4.0 * rates[1:-1:2].sum() + 2.0 * rates[2:-1:2].sum()))


__all__ = [
    "Params", "Task", "TASKS", "observation_layout", "STATE_NAMES", "N_Q", "TOUCH_ANGLE", "UNACTUATED", "ACTUATED", "direction", "link_angles", "link_centres",
    "link_jacobians", "link_velocities", "joint_positions", "feet_hands_gap", "centre_of_mass",
    "centre_of_mass_velocity", "angular_momentum", "mass_matrix", "bias", "mass_matrix_and_bias", "ClosedFormDynamics",
    "generalized_force",
    "body_torques", "body_torque_values", "accelerations", "rhs", "rotational_mass_matrix", "sine_squared_profile",
    "sine_squared_profile_values", "sine_squared_shape_and_rate",
    "rotation_under_profile",
]
