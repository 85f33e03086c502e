"""The 2kπ robot: a three-joint arm carrying a two-axis Cardan pendulum.

Source: Y. Lenoir, P. Martin, P. Rouchon, "2kπ, the juggling robot", CDC 1998; read through
``docs/reference/two_k_pi.md``, which restores the figures and Greek letters the copy lost.

World frame {O; i, j, k}, k upward, O the reference point where S rests at the start
(``shoulder_offset`` in front of the shoulder, at shoulder height). All SI units.

* §2–3, flatness. The pendulum is a rod from S along the unit vector u = SC/|SC|. Its
  oscillation centre H = S + l_H u, l_H = l_C + I/(m l_C) (:func:`oscillation_centre`),
  satisfies u × (V̇_H − g) = 0: the motion of H fixes u (:func:`direction_from_centre`) and
  S (:func:`point_from_centre`). Given S's acceleration the pendulum is a point pendulum of
  length l_H (:func:`point_pendulum_acceleration`).
* §4, the reference swing-up. H^r = r (cos θ(t/T), 0, sin θ(t/T)) with the degree-9 θ(s);
  s_c and T follow from r = l_H and g (:class:`SwingUpReference`); u^r, S^r and the
  time-scaling ṡ_r = sign(t − t_c) |V̇_H^r − g| are smooth through t_c.
* The arm (the paper gives its lengths only): θ₁ yaw about k at the shoulder, θ₂ shoulder
  elevation, θ₃ elbow angle (elbow up: θ₃ < 0); S = shoulder + (ρ cos θ₁, ρ sin θ₁, z) with
  ρ = L₂ cos θ₂ + L₃ cos(θ₂+θ₃), z = L₂ sin θ₂ + L₃ sin(θ₂+θ₃) (:func:`arm_forward`,
  :func:`arm_jacobian`, :func:`arm_inverse_velocity`).
* The Cardan joint: two hinges at S, the first (α) about the forearm's lateral axis, the
  second (β) about the rod's own transverse axis; the base frame is the forearm's turned so
  that at the nominal pose (S at O) α = β = 0 is the hanging pendulum
  (:func:`cardan_direction`, :func:`cardan_angles`).
* The drives: each joint's speed loop has the gain K_j = M_jj/``speed_loop_time``, M_jj the
  joint's diagonal of the mass matrix at the nominal pose with the pendulum hanging, drive
  inertia included (:func:`joint_inertias`, :func:`speed_loop_gains`).
* The task (``UAct/2kPi``): :class:`Task` (``swingup``, ``stabilize`` or ``cycle``, the
  actuation, thresholds) and :func:`observation_layout`, the named blocks of the observation.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar, Mapping, NamedTuple

import numpy as np
from numpy.polynomial import Polynomial
from scipy.optimize import brentq

from uact_gym.models._params import Bound, ModelParams, ModelTask, NONNEGATIVE, POSITIVE
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout

#: moment of inertia of the 1-D rod about its own axis, kg·m²: zero in the paper's model;
#: MuJoCo needs a positive value. Through the Cardan coupling it perturbs the point
#: pendulum by a relative O(1e-9 / I_S) ≈ 1e-7 (I_S ≈ 0.011 kg·m²)
ROD_AXIAL_INERTIA = 1e-9
#: inertia of an arm link about its own axis as a fraction of its transverse inertia (thin rods)
LINK_AXIAL_FRACTION = 1e-3


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters of the robot (the paper's §6 figures where it gives them).

    Attributes:
        g: gravity, m/s².
        upper_arm_length, forearm_length: L₂, L₃, m (paper: 0.32, 0.28).
        shoulder_offset: horizontal distance from the shoulder to O, m (spec: 0.30).
        shoulder_height: height of the shoulder above the floor, m (the scene's floor only).
        rod_length: pendulum rod length, m (paper: 0.40).
        rod_mass: uniform rod mass, kg.  tip_mass: point mass at the rod's end, kg
            (0.06 and 0.05 give l_H = 0.350 m, the paper's).
        base_mass, upper_arm_mass, forearm_mass: arm links (uniform rods along the link;
            the base a vertical cylinder of radius ``base_radius``), kg.
        base_radius: m.
        drive_inertia: rotor inertia of each drive reflected through its gear (MuJoCo
            ``armature``), kg·m². A geared drive's rotor dominates the arm's own inertia, which is
            what makes the paper's high-gain speed loop a clean first-order lag.
        speed_loop_time: time constant of the joints' speed loop, s (paper: 66 ms).
        max_joint_speed: bound of the velocity set-points, rad/s.
        max_joint_torque: drive torque limit, N·m.
        yaw_limit: |θ₁| limit, rad.
        shoulder_min, shoulder_max: θ₂ range, rad.  elbow_min, elbow_max: θ₃ range, rad
            (elbow up; the range keeps clear of the stretched and folded singularities).
    """

    g: float = 9.81
    upper_arm_length: float = 0.32
    forearm_length: float = 0.28
    shoulder_offset: float = 0.30
    shoulder_height: float = 0.80
    rod_length: float = 0.40
    rod_mass: float = 0.06
    tip_mass: float = 0.05
    base_mass: float = 2.0
    base_radius: float = 0.05
    upper_arm_mass: float = 0.8
    forearm_mass: float = 0.5
    drive_inertia: float = 0.5
    speed_loop_time: float = 0.066
    max_joint_speed: float = 12.0
    max_joint_torque: float = 60.0
    yaw_limit: float = math.radians(90.0)
    shoulder_min: float = math.radians(-30.0)
    shoulder_max: float = math.radians(150.0)
    elbow_min: float = math.radians(-170.0)
    elbow_max: float = math.radians(-10.0)

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "g": POSITIVE, "upper_arm_length": POSITIVE, "forearm_length": POSITIVE,
        "shoulder_offset": POSITIVE, "shoulder_height": POSITIVE, "rod_length": POSITIVE,
        "rod_mass": NONNEGATIVE, "tip_mass": NONNEGATIVE, "base_mass": POSITIVE, "base_radius": POSITIVE,
        "upper_arm_mass": POSITIVE, "forearm_mass": POSITIVE, "drive_inertia": NONNEGATIVE,
        "speed_loop_time": POSITIVE, "max_joint_speed": POSITIVE, "max_joint_torque": POSITIVE,
        "yaw_limit": Bound(0.0, math.pi, high_open=False),
        "shoulder_min": Bound(-math.pi, math.pi), "shoulder_max": Bound(-math.pi, math.pi),
        "elbow_min": Bound(-math.pi, 0.0), "elbow_max": Bound(-math.pi, 0.0),
    }

    def _check(self) -> None:
        if self.rod_mass + self.tip_mass <= 0.0:
            raise ValueError("parameters 'rod_mass' + 'tip_mass' must be positive")
        if self.shoulder_min >= self.shoulder_max:
            raise ValueError("parameter 'shoulder_min' must be below 'shoulder_max'")
        if self.elbow_min >= self.elbow_max:
            raise ValueError("parameter 'elbow_min' must be below 'elbow_max'")
        reach_low = abs(self.upper_arm_length - self.forearm_length)
        if not reach_low < self.shoulder_offset < self.upper_arm_length + self.forearm_length:
            raise ValueError(
                f"parameter 'shoulder_offset' = {self.shoulder_offset:g} must lie in the arm's reach "
                f"({reach_low:g}, {self.upper_arm_length + self.forearm_length:g}) m"
            )

    # ------------------------------------------------------------------ the pendulum (§3)
    @property
    def pendulum_mass(self) -> float:
        """m = rod + tip, kg."""
        return self.rod_mass + self.tip_mass

    @property
    def l_C(self) -> float:
        """Distance S→C of the pendulum's centre of mass, m."""
        return (self.rod_mass * self.rod_length / 2 + self.tip_mass * self.rod_length) / self.pendulum_mass

    @property
    def I_C(self) -> float:
        """Moment of inertia of the (one-dimensional) pendulum about C, kg·m²."""
        L, l_C = self.rod_length, self.l_C
        return (self.rod_mass * L**2 / 12 + self.rod_mass * (L / 2 - l_C) ** 2
                + self.tip_mass * (L - l_C) ** 2)

    @property
    def l_H(self) -> float:
        """Distance S→H of the oscillation centre, l_H = l_C + I/(m l_C), m."""
        return oscillation_centre(self)

    @property
    def nominal_arm_angles(self) -> np.ndarray:
        """Joint angles (θ₁, θ₂, θ₃) putting S at O, elbow up, rad."""
        return arm_inverse_position(np.zeros(3), self)

    @functools.cached_property
    def nominal_forearm_pitch(self) -> float:
        """(θ₂+θ₃) at the nominal pose, rad: the pitch of the Cardan base that α is measured
        from (computed once per ``Params``)."""
        q0 = self.nominal_arm_angles
        return float(q0[1] + q0[2])

    @property
    def joint_ranges(self) -> np.ndarray:
        """``(3, 2)`` lower/upper limits of θ₁, θ₂, θ₃, rad."""
        return np.array([[-self.yaw_limit, self.yaw_limit], [self.shoulder_min, self.shoulder_max],
                         [self.elbow_min, self.elbow_max]])


def oscillation_centre(params: Params) -> float:
    """l_H = l_C + I/(m l_C) (paper §3), from the rod's mass distribution, m."""
    return params.l_C + params.I_C / (params.pendulum_mass * params.l_C)


def gravity_vector(params: Params) -> np.ndarray:
    """g = −g k, m/s², shape (3,)."""
    return np.array([0.0, 0.0, -params.g])


# ---------------------------------------------------------------------- flatness (§3)
def direction_from_centre(a_H: np.ndarray, g: float, w_sign: float) -> np.ndarray:
    """u = −sgn(w) (V̇_H − g)/|V̇_H − g| from H's acceleration ``a_H`` (…, 3) in m/s².

    ``w_sign`` is sgn(w) with V̇_H = g − l_H w u: +1 on the hanging side, −1 on the upright
    side; undefined at the singularity V̇_H = g (H in free fall).
    """
    f = np.asarray(a_H, dtype=np.float64) - np.array([0.0, 0.0, -g])
    return -np.sign(w_sign) * f / np.linalg.norm(f, axis=-1, keepdims=True)


def point_from_centre(H: np.ndarray, u: np.ndarray, l_H: float) -> np.ndarray:
    """S = H − l_H u, m."""
    return np.asarray(H) - l_H * np.asarray(u)


def point_pendulum_acceleration(u: np.ndarray, u_dot: np.ndarray, a_S: np.ndarray, l_H: float, g: float) -> np.ndarray:
    """ü of the point pendulum of length ``l_H`` whose pivot S accelerates at ``a_S``:

    ü = −[(a_S − g) − ((a_S − g)·u) u]/l_H − |u̇|² u   (shapes (…, 3); 1/s², m/s², m).
    """
    u, u_dot = np.asarray(u, dtype=np.float64), np.asarray(u_dot, dtype=np.float64)
    f = np.asarray(a_S, dtype=np.float64) - np.array([0.0, 0.0, -g])
    along = np.sum(f * u, axis=-1, keepdims=True)
    return -(f - along * u) / l_H - np.sum(u_dot * u_dot, axis=-1, keepdims=True) * u


def point_pendulum_rhs(a_S_of_t, l_H: float, g: float):
    """Right-hand side ``f(t, x)`` for ``solve_ivp`` with x = [u (3), u̇ (3)] and the pivot's
    acceleration ``a_S_of_t(t)`` (m/s², shape (3,))."""

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        u, u_dot = x[:3], x[3:]
        return np.concatenate([u_dot, point_pendulum_acceleration(u, u_dot, a_S_of_t(t), l_H, g)])

    return rhs


# ---------------------------------------------------------------------- the arm
def shoulder_position(params: Params) -> np.ndarray:
    """Shoulder (intersection of the yaw and shoulder axes) in the world frame, m."""
    return np.array([-params.shoulder_offset, 0.0, 0.0])


def arm_forward(q: np.ndarray, params: Params) -> np.ndarray:
    """S (3,) in m for joint angles ``q = (θ₁, θ₂, θ₃)`` in rad."""
    return np.array(arm_point(q, params))


def arm_point(q, params: Params) -> tuple[float, float, float]:
    """:func:`arm_forward` as a tuple of plain floats (m), without NumPy (for the env, at every step)."""
    t1, t2, t3 = q
    L2, L3 = params.upper_arm_length, params.forearm_length
    rho = L2 * math.cos(t2) + L3 * math.cos(t2 + t3)
    z = L2 * math.sin(t2) + L3 * math.sin(t2 + t3)
    return (rho * math.cos(t1) - params.shoulder_offset, rho * math.sin(t1), z)


def arm_jacobian(q: np.ndarray, params: Params) -> np.ndarray:
    """J = ∂S/∂q, (3, 3) in m/rad."""
    t1, t2, t3 = q
    L2, L3 = params.upper_arm_length, params.forearm_length
    c1, s1 = math.cos(t1), math.sin(t1)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    rho = L2 * math.cos(t2) + L3 * c23
    z = L2 * math.sin(t2) + L3 * s23
    return np.array([
        [-rho * s1, -z * c1, -L3 * s23 * c1],
        [rho * c1, -z * s1, -L3 * s23 * s1],
        [0.0, rho, L3 * c23],
    ])


def arm_jacobian_dot_qdot(q: np.ndarray, q_dot: np.ndarray, params: Params) -> np.ndarray:
    """J̇ q̇ (3,), m/s²: S's acceleration at zero joint accelerations (see :func:`arm_kinematics`)."""
    return np.array(arm_kinematics(q, q_dot, params)[3])


def arm_kinematics(q, q_dot, params: Params) -> tuple[tuple, tuple, tuple, tuple]:
    """(S, V_S, J, J̇q̇) at once, as plain tuples of floats (J as three rows) — the same as
    :func:`arm_forward`, ``J @ q_dot``, :func:`arm_jacobian` and
    :func:`arm_jacobian_dot_qdot`, sharing the trigonometry and skipping numpy (for the
    controller called at every sample). ``q``, ``q_dot`` (3,) in rad, rad/s."""
    t1, t2, t3 = q
    w1, w2, w3 = q_dot
    w23 = w2 + w3
    L2, L3 = params.upper_arm_length, params.forearm_length
    c1, s1 = math.cos(t1), math.sin(t1)
    c2, s2, c23, s23 = math.cos(t2), math.sin(t2), math.cos(t2 + t3), math.sin(t2 + t3)
    rho = L2 * c2 + L3 * c23
    z = L2 * s2 + L3 * s23
    rho_dot = -z * w2 - L3 * s23 * w3
    z_dot = rho * w2 + L3 * c23 * w3
    J = ((-rho * s1, -z * c1, -L3 * s23 * c1), (rho * c1, -z * s1, -L3 * s23 * s1), (0.0, rho, L3 * c23))
    S = (rho * c1 - params.shoulder_offset, rho * s1, z)
    V_S = (rho_dot * c1 - rho * s1 * w1, rho_dot * s1 + rho * c1 * w1, z_dot)
    rho_dd = -L2 * c2 * w2**2 - L3 * c23 * w23**2 - rho * w1**2
    z_dd = -L2 * s2 * w2**2 - L3 * s23 * w23**2
    coriolis = 2.0 * rho_dot * w1
    Jdqd = (rho_dd * c1 - coriolis * s1, rho_dd * s1 + coriolis * c1, z_dd)
    return S, V_S, J, Jdqd


def arm_inverse_velocity(q: np.ndarray, V: np.ndarray, params: Params) -> np.ndarray:
    """q̇ = J(q)⁻¹ V (closed form), rad/s, for S's velocity ``V`` (3,) in m/s.

    Singular where ρ = 0 (S on the yaw axis) or sin θ₃ = 0 (arm stretched or folded).
    """
    t1, t2, t3 = q
    L2, L3 = params.upper_arm_length, params.forearm_length
    c1, s1 = math.cos(t1), math.sin(t1)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    rho = L2 * math.cos(t2) + L3 * c23
    z = L2 * math.sin(t2) + L3 * s23
    v_rho = V[0] * c1 + V[1] * s1
    v_tan = -V[0] * s1 + V[1] * c1
    det = L2 * L3 * math.sin(t3)
    w2 = (L3 * c23 * v_rho + L3 * s23 * V[2]) / det
    w3 = (-rho * v_rho - z * V[2]) / det
    return np.array([v_tan / rho, w2, w3])


def arm_inverse_position(S: np.ndarray, params: Params) -> np.ndarray:
    """Joint angles (elbow up, θ₃ < 0) placing the arm's end at ``S`` (3,), rad."""
    p = np.asarray(S, dtype=np.float64) - shoulder_position(params)
    L2, L3 = params.upper_arm_length, params.forearm_length
    t1 = math.atan2(p[1], p[0])
    rho, z = math.hypot(p[0], p[1]), p[2]
    c3 = (rho**2 + z**2 - L2**2 - L3**2) / (2 * L2 * L3)
    if abs(c3) > 1.0:
        raise ValueError(f"point {S} is out of the arm's reach")
    t3 = -math.acos(c3)
    t2 = math.atan2(z, rho) - math.atan2(L3 * math.sin(t3), L2 + L3 * math.cos(t3))
    return np.array([t1, t2, t3])


# ---------------------------------------------------------------------- masses and drives
def link_inertia(mass: float, length: float) -> tuple[float, float, float]:
    """Principal inertias of an arm link, a thin uniform rod of ``mass`` (kg) and ``length``
    (m), about its centre: (about its own axis, transverse, transverse), kg·m²."""
    transverse = mass * length**2 / 12.0
    return (LINK_AXIAL_FRACTION * transverse, transverse, transverse)


def base_inertia(params: Params) -> tuple[float, float, float]:
    """Principal inertias of the base, a vertical uniform cylinder of radius ``base_radius``
    and height ``shoulder_height``, about its centre: (Ixx, Iyy, Izz), Izz about the yaw axis,
    kg·m²."""
    h, r = params.shoulder_height, params.base_radius
    transverse = params.base_mass * (3 * r**2 + h**2) / 12.0
    return (transverse, transverse, 0.5 * params.base_mass * r**2)


def joint_inertias(params: Params) -> np.ndarray:
    """M_jj (3,), kg·m²: the diagonal of the arm joints' mass matrix at the nominal pose (S
    at O) with the pendulum hanging at rest, drive inertia included — the inertia each
    drive moves alone. Every body beyond joint j counts with its inertia about its centre
    (principal axes as :func:`link_inertia`, the pendulum's (I_C, I_C, ROD_AXIAL_INERTIA)
    with its axis along u = −k) plus m·d², d its centre's distance from the joint's axis:

    * yaw (the vertical through the shoulder): the base's Izz; each link's
      m (x_c)² + I_axial sin²φ + I_transverse cos²φ, x_c the horizontal distance of its
      centre, φ its elevation; the pendulum's m d² + ROD_AXIAL_INERTIA (C below O);
    * shoulder and elbow (horizontal, ⟂ the swing plane): each body's m |centre − pivot|²
      plus its transverse inertia (the pendulum's I_C).

    MuJoCo's ``mj_fullM`` at that pose gives the same values (to a few units in the last
    place; bit-identical with the default ``Params``: ``tests/test_two_k_pi_sim.py``)."""
    _, t2, t3 = params.nominal_arm_angles.tolist()
    L2, L3, d = params.upper_arm_length, params.forearm_length, params.shoulder_offset
    c2, s2 = math.cos(t2), math.sin(t2)
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    m_u, m_f = params.upper_arm_mass, params.forearm_mass
    upper_axial, upper, _ = link_inertia(m_u, L2)
    fore_axial, fore, _ = link_inertia(m_f, L3)
    m, l_C, I_C = params.pendulum_mass, params.l_C, params.I_C
    # the forearm's centre relative to the shoulder (horizontal, vertical), m
    x_f, z_f = L2 * c2 + L3 / 2 * c23, L2 * s2 + L3 / 2 * s23
    upper_yaw = m_u * (L2 / 2 * c2) ** 2 + (upper_axial * s2**2 + upper * c2**2)
    fore_yaw = m_f * x_f**2 + (fore_axial * s23**2 + fore * c23**2)
    yaw = base_inertia(params)[2] + upper_yaw + fore_yaw + m * d**2 + ROD_AXIAL_INERTIA
    shoulder = m_u * (L2 / 2) ** 2 + upper + m_f * (x_f**2 + z_f**2) + fore + m * (d**2 + l_C**2) + I_C
    # the pendulum's centre relative to the elbow: S − elbow = L₃(cos, sin)(θ₂+θ₃), C = S − l_C k
    x_e, z_e = L3 * c23, L3 * s23 - l_C
    elbow = m_f * (L3 / 2) ** 2 + fore + m * (x_e**2 + z_e**2) + I_C
    return np.array([yaw, shoulder, elbow]) + params.drive_inertia


def speed_loop_gains(params: Params) -> np.ndarray:
    """K (3,), N·m·s/rad: the gains K_j = M_jj/``speed_loop_time`` (:func:`joint_inertias`)
    that give each joint's speed loop the time constant ``speed_loop_time`` — the env's
    velocity servos' and the reference controller's (its own loop under torque actuation)."""
    return joint_inertias(params) / params.speed_loop_time


# ---------------------------------------------------------------------- the Cardan joint
def _forearm_pitch_offset(q: np.ndarray, params: Params) -> float:
    """Δ = (θ₂+θ₃)_nominal − (θ₂+θ₃): the in-plane turn of the Cardan base from nominal, rad."""
    return float(params.nominal_forearm_pitch - q[1] - q[2])


def cardan_direction(q: np.ndarray, alpha: float, beta: float, params: Params) -> np.ndarray:
    """Pendulum direction u (3,) for arm angles ``q`` and Cardan angles ``alpha`` (first
    hinge, about the forearm's lateral axis) and ``beta`` (second hinge), rad:

    u = R_z(θ₁) R_y(α + Δ) R_x(β) (−k), Δ the forearm's pitch from nominal.
    """
    gamma = alpha + _forearm_pitch_offset(q, params)
    cb = math.cos(beta)
    v = np.array([-cb * math.sin(gamma), math.sin(beta), -cb * math.cos(gamma)])
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    return np.array([c1 * v[0] - s1 * v[1], s1 * v[0] + c1 * v[1], v[2]])


def cardan_direction_rate(q: np.ndarray, q_dot: np.ndarray, alpha: float, beta: float,
                          alpha_dot: float, beta_dot: float, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """(u, u̇) (3,) each, for arm angles/rates ``q``, ``q_dot`` (rad, rad/s) and Cardan
    angles/rates (rad, rad/s): u̇ = θ̇₁ k × u + R_z(θ₁)(∂v/∂γ γ̇ + ∂v/∂β β̇), γ̇ = α̇ − θ̇₂ − θ̇₃."""
    u, u_dot = cardan_kinematics(q, q_dot, alpha, beta, alpha_dot, beta_dot, params)
    return np.array(u), np.array(u_dot)


def cardan_kinematics(q, q_dot, alpha: float, beta: float, alpha_dot: float, beta_dot: float,
                      params: Params) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """:func:`cardan_direction_rate` as plain tuples of floats (no numpy: for the env, called
    at every step)."""
    gamma = alpha + _forearm_pitch_offset(q, params)
    gamma_dot = alpha_dot - q_dot[1] - q_dot[2]
    cg, sg, cb, sb = math.cos(gamma), math.sin(gamma), math.cos(beta), math.sin(beta)
    v0, v1, v2 = -cb * sg, sb, -cb * cg
    w0, w1, w2 = -cb * cg * gamma_dot + sb * sg * beta_dot, cb * beta_dot, cb * sg * gamma_dot + sb * cg * beta_dot
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    u0, u1 = c1 * v0 - s1 * v1, s1 * v0 + c1 * v1
    # u̇ = R_z(θ₁) v̇ + θ̇₁ k × u (the "+ θ̇₁ · 0" keeps the sign of a zero as before)
    yaw_rate = q_dot[0]
    u_dot = (c1 * w0 - s1 * w1 + yaw_rate * -u1, s1 * w0 + c1 * w1 + yaw_rate * u0, w2 + yaw_rate * 0.0)
    return (u0, u1, v2), u_dot


def state_kinematics(x: list[float], params: Params) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                                               tuple[float, float, float]]:
    """(u, u̇, S) of a generalized state's 10 floats ``x`` (θ₁, θ₂, θ₃, α, β and their rates;
    rad, rad/s): :func:`cardan_kinematics`' u, u̇ (1, 1/s) and :func:`arm_point`'s S (m), plain
    floats, for the env at every step."""
    q = x[0:3]
    u, u_dot = cardan_kinematics(q, x[5:8], x[3], x[4], x[8], x[9], params)
    return u, u_dot, arm_point(q, params)


def cardan_angles(q: np.ndarray, u: np.ndarray, params: Params) -> tuple[float, float]:
    """Inverse of :func:`cardan_direction`: (α, β) in rad, β ∈ [−π/2, π/2], α ∈ (−π, π] + Δ."""
    u = np.asarray(u, dtype=np.float64) / np.linalg.norm(u)
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    v = np.array([c1 * u[0] + s1 * u[1], -s1 * u[0] + c1 * u[1], u[2]])
    beta = math.asin(max(-1.0, min(1.0, v[1])))
    gamma = math.atan2(-v[0], -v[2])
    return gamma - _forearm_pitch_offset(q, params), beta


# ---------------------------------------------------------------------- the reference (§4)
def swing_polynomial() -> Polynomial:
    """θ(s) = −π/2 + π P(s), P the degree-9 polynomial with P(0) = 0, P(1) = 1 and
    derivatives 1…4 zero at both ends (unique; symmetric: P(1−s) = 1 − P(s))."""
    smoothstep = Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
    return -math.pi / 2 + math.pi * smoothstep


def _exp_i_theta_taylor(theta: Polynomial, s0: np.ndarray, order: int) -> np.ndarray:
    """Taylor coefficients e_n(s0), n = 0…order, of exp(iθ(s0 + σ)) = Σ e_n σⁿ (complex,
    shape (order+1, len(s0))), by the recurrence n e_n = i Σ_k k a_k e_{n−k}, a_k the
    Taylor coefficients of the polynomial θ at s0."""
    s0 = np.atleast_1d(np.asarray(s0, dtype=np.float64))
    a = [theta(s0)]
    poly = theta
    for k in range(1, order + 1):
        poly = poly.deriv()
        a.append(poly(s0) / math.factorial(k))
    e = np.zeros((order + 1, s0.size), dtype=np.complex128)
    e[0] = np.exp(1j * a[0])
    for n in range(1, order + 1):
        e[n] = 1j / n * sum(k * a[k] * e[n - k] for k in range(1, n + 1))
    return e


class ReferencePoint(NamedTuple):
    """The reference at times ``t`` (N,): vectors (N, 3), scalars (N,). SI units.

    H, V_H, A_H: oscillation centre and its derivatives.  u, u_dot, u_ddot: pendulum
    direction and derivatives.  S, V_S, A_S: the arm's end point.  s_dot: ṡ_r, m/s².
    """

    H: np.ndarray
    V_H: np.ndarray
    A_H: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    u_ddot: np.ndarray
    S: np.ndarray
    V_S: np.ndarray
    A_S: np.ndarray
    s_dot: np.ndarray


def _planar(z: np.ndarray) -> np.ndarray:
    """complex x + i z (N,) -> vectors (x, 0, z) (N, 3)."""
    return np.stack([z.real, np.zeros_like(z.real), z.imag], axis=-1)


class SwingUpReference:
    """The paper's §4 swing-up: H on the circle of radius r = l_H through O, rest at 0 and T.

    Computed (not typed in) from r and g: s_c ∈ ]½, 1[ is the root of d²/ds² cos θ(s),
    T = √(−(r/g) d²/ds² sin θ(s_c)), t_c = s_c T (paper: s_c ≈ 0.630, T ≈ 1.238 s for
    g = 9.81, r = 0.35; its caption's "degree 8" is a typo for 9).

    u^r = sign(t − t_c)(V̇_H^r − g)/|V̇_H^r − g| is evaluated as G/|G| with
    G = (V̇_H^r − g)/(t − t_c), smooth and non-zero through t_c; within ``window`` of t_c G
    comes from its Taylor series at t_c (order ``taylor_order``), so nothing divides by a
    vanishing number. ṡ_r = (t − t_c)|G| = sign(t − t_c)|V̇_H^r − g|.
    """

    #: Taylor order of G about t_c and half-width of the window (fraction of T) where it
    #: is used: with |τ| ≤ 0.05 T the series' terms shrink like (0.05 π)ⁿ/n!, so order 14
    #: is exact to rounding.
    taylor_order: ClassVar[int] = 14
    window: ClassVar[float] = 0.05

    def __init__(self, params: Params):
        self.params = params
        self.r = params.l_H
        self.l_H = params.l_H
        self.g = params.g
        self.theta = swing_polynomial()
        self.s_c = self._crossing()
        d2 = complex(self._path_derivative(np.array([self.s_c]), 2)[0, 0])
        self.T = math.sqrt(-(self.r / self.g) * d2.imag)
        self.t_c = self.s_c * self.T
        # Taylor coefficients of G(t_c + τ) = Σ_j G_j τ^j, G_j = f^{(j+1)}(t_c)/(j+1)!,
        # f = Ḧ + g k, f^{(k)} = H^{(k+2)}
        n = self.taylor_order + 3
        e = _exp_i_theta_taylor(self.theta, np.array([self.s_c]), n)[:, 0]
        self._G = np.array([
            self.r * math.factorial(j + 3) * e[j + 3] / (self.T ** (j + 3) * math.factorial(j + 1))
            for j in range(self.taylor_order + 1)
        ])

    # -------------------------------------------------------------- the path
    def _path_derivative(self, s: np.ndarray, k: int) -> np.ndarray:
        """d^k/ds^k exp(iθ(s)) = d^k/ds^k (cos θ + i sin θ), complex (1, N)."""
        e = _exp_i_theta_taylor(self.theta, s, k)
        return (math.factorial(k) * e[k])[None, :]

    def _crossing(self) -> float:
        """s_c: the sign change of d²/ds² cos θ in ]½, 1[ (from − at ½ to + near 1)."""
        s = np.linspace(0.5, 1.0, 2001)[1:-1]
        d2x = self._path_derivative(s, 2)[0].real
        i = int(np.argmax(d2x > 0.0))
        if d2x[i] <= 0.0 or i == 0:
            raise RuntimeError("no sign change of d²/ds² cos θ in ]1/2, 1[")

        def d2(s_: float) -> float:
            return float(self._path_derivative(np.array([s_]), 2)[0, 0].real)

        return brentq(d2, s[i - 1], s[i], xtol=1e-15, rtol=1e-15)

    def centre_derivatives(self, t: np.ndarray, order: int = 4) -> np.ndarray:
        """H^{(k)}(t), k = 0…order, as complex x + i z, shape (order+1, N); t clamped to [0, T]
        (H rests before 0 and after T)."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        s = np.clip(t / self.T, 0.0, 1.0)
        e = _exp_i_theta_taylor(self.theta, s, order)
        out = np.array([self.r * math.factorial(k) * e[k] / self.T**k for k in range(order + 1)])
        rest = (t < 0.0) | (t > self.T)
        out[1:, rest] = 0.0
        return out

    # -------------------------------------------------------------- the reference
    def evaluate(self, t: np.ndarray) -> ReferencePoint:
        """The reference at times ``t`` (s, any shape flattened to (N,))."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel()
        h = self.centre_derivatives(t, 4)
        f, f1, f2 = h[2] + 1j * self.g, h[3], h[4]
        tau = t - self.t_c
        near = np.abs(tau) < self.window * self.T
        G = np.zeros_like(f)
        psi1 = np.zeros(t.size)
        psi2 = np.zeros(t.size)
        s_dot = np.zeros(t.size)
        far = ~near
        if np.any(far):
            sig = np.sign(tau[far])
            G[far] = sig * f[far]            # same direction as G (a positive multiple of it)
            q1 = f1[far] / f[far]
            psi1[far] = q1.imag
            psi2[far] = (f2[far] / f[far] - q1**2).imag
            s_dot[far] = sig * np.abs(f[far])
        if np.any(near):
            tn = tau[near]
            c = self._G
            Gn = np.polyval(c[::-1], tn)
            c1 = np.array([j * c[j] for j in range(1, c.size)])
            c2 = np.array([j * (j - 1) * c[j] for j in range(2, c.size)])
            G1 = np.polyval(c1[::-1], tn)
            G2 = np.polyval(c2[::-1], tn)
            G[near] = Gn
            q1 = G1 / Gn
            psi1[near] = q1.imag
            psi2[near] = (G2 / Gn - q1**2).imag
            s_dot[near] = tn * np.abs(Gn)
        U = G / np.abs(G)
        U1 = 1j * psi1 * U
        U2 = (1j * psi2 - psi1**2) * U
        H, V_H, A_H = _planar(h[0]), _planar(h[1]), _planar(h[2])
        u, u_dot, u_ddot = _planar(U), _planar(U1), _planar(U2)
        l = self.l_H
        return ReferencePoint(H=H, V_H=V_H, A_H=A_H, u=u, u_dot=u_dot, u_ddot=u_ddot,
                              S=H - l * u, V_S=V_H - l * u_dot, A_S=A_H - l * u_ddot, s_dot=s_dot)


#: the kinds of segment a reference schedule is made of
SEGMENTS = ("down", "rise", "up", "fall")


class ReferenceSchedule:
    """A piecewise reference: ``[(t_start, kind), ...]`` with kind in :data:`SEGMENTS`:
    ``"down"``/``"up"`` rest hanging/upright with S at O (ṡ_r = ∓g), ``"rise"`` the swing-up
    of :class:`SwingUpReference` from t_start, ``"fall"`` its time reverse. The first
    segment applies before its start time too.
    """

    def __init__(self, params: Params, segments: tuple[tuple[float, str], ...]):
        if not segments:
            raise ValueError("a reference schedule needs at least one segment")
        for start, kind in segments:
            if kind not in SEGMENTS:
                raise ValueError(f"segment kind must be one of {SEGMENTS}, got {kind!r}")
        self.swing = SwingUpReference(params)
        self.segments = tuple((float(s), k) for s, k in segments)
        self._grids: dict[tuple[float, int], ReferencePoint] = {}

    @classmethod
    def for_task(cls, params: Params, task: str, hold_time: float = 2.0) -> "ReferenceSchedule":
        """The schedule of an env task: ``"swingup"`` (rise at 0, then hold), ``"stabilize"``
        (hold upright) or ``"cycle"`` (rise, hold ``hold_time`` s, fall, rest hanging)."""
        T = SwingUpReference(params).T
        if task == "swingup":
            return cls(params, ((0.0, "rise"), (T, "up")))
        if task == "stabilize":
            return cls(params, ((0.0, "up"),))
        if task == "cycle":
            return cls(params, ((0.0, "rise"), (T, "up"), (T + hold_time, "fall"), (2 * T + hold_time, "down")))
        raise ValueError(f"task must be 'swingup', 'stabilize' or 'cycle', got {task!r}")

    def on_grid(self, dt: float, n: int) -> ReferencePoint:
        """The reference at the control instants t = k·dt, k = 0…n−1 (s): :meth:`evaluate`
        once per (``dt``, ``n``), kept for the schedule's lifetime (read-only arrays), so that
        an env and a controller stepping at ``dt`` look it up instead of evaluating it."""
        key = (float(dt), int(n))
        grids = self._grids
        if key not in grids:
            point = self.evaluate(np.arange(key[1]) * key[0])
            for value in point:
                value.setflags(write=False)
            grids[key] = point
        return grids[key]

    def evaluate(self, t: np.ndarray) -> ReferencePoint:
        """The reference at times ``t`` (N,) in s."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel()
        starts = np.array([s for s, _ in self.segments])
        which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        sw = self.swing
        fields = {name: np.zeros((t.size, 3)) for name in ReferencePoint._fields if name != "s_dot"}
        s_dot = np.zeros(t.size)
        for i, (start, kind) in enumerate(self.segments):
            mask = which == i
            if not np.any(mask):
                continue
            local = t[mask] - start
            if kind in ("down", "up"):
                up = 1.0 if kind == "up" else -1.0
                fields["H"][mask, 2] = up * sw.r
                fields["u"][mask, 2] = up
                s_dot[mask] = up * sw.g
                fields["S"][mask] = fields["H"][mask] - sw.l_H * fields["u"][mask]
                continue
            if kind == "fall":
                local = sw.T - local
            point = sw.evaluate(local)
            for name in fields:
                value = getattr(point, name)
                if kind == "fall" and name in ("V_H", "u_dot", "V_S"):
                    value = -value  # odd derivatives change sign under time reversal
                fields[name][mask] = value
            s_dot[mask] = point.s_dot
        return ReferencePoint(s_dot=s_dot, **fields)


# ---------------------------------------------------------------------- the task
#: the task's variants (:class:`Task`'s ``name``; the env's ``task`` keyword argument)
TASKS = ("swingup", "stabilize", "cycle")
#: what the agent commands: joint speed set-points through the servos, or joint torques
ACTUATIONS = ("velocity", "torque")
#: the per-step rewards (:class:`Task`'s ``reward``): ``"v0"`` adds the uprightness, position
#: and effort terms; ``"upright_gated"`` multiplies the position and effort terms by the
#: uprightness factor, so that a hanging pendulum earns nothing (the ``-v1`` ids)
REWARDS = ("v0", "upright_gated")
#: default episode length per task, s: the swing-up (T ≈ 1.24 s) and ≈ 2.8 s of holding;
#: the cycle's: its rise, ``hold_time`` upright, fall and this long at rest hanging
_EPISODE_TIME = {"swingup": 4.0, "stabilize": 4.0}
_CYCLE_REST = 1.5
#: ``cycle`` under ``success="held"``: the last seconds of the upright hold that must be within
#: the tolerance (:meth:`Task.upright_check`), and the default window of the rest hanging
#: after the fall (:meth:`Task.default_success_window`), s
CYCLE_UPRIGHT_CHECK = 1.0
CYCLE_REST_WINDOW = 0.5


@dataclasses.dataclass(frozen=True)
class Task(ModelTask):
    """The task of ``UAct/2kPi`` (every field a keyword argument of the env; ``name`` is its
    ``task``), shared by the env, the reference controller and the figures.

    Attributes:
        name: ``"swingup"`` (hanging → upright, hold), ``"stabilize"`` (start near upright,
            hold) or ``"cycle"`` (rise, hold ``hold_time``, fall, rest hanging); it sets the
            reference (:meth:`schedule`).
        actuation: ``"velocity"`` (joint speed set-points, rad/s, through the servos of
            :func:`speed_loop_gains`) or ``"torque"`` (joint torques, N·m); it defines the
            action space.
        hold_time: ``cycle``: time held upright between rise and fall, s.
        initial_tilt: spread of the initial Cardan angles, U(±initial_tilt), rad.
        workspace_radius: |S − O| beyond which the episode fails, m.
        position_scale: |S − O| giving a position reward of 0.3 e⁻¹, m.
        reward: ``"v0"`` (0.6 f + 0.3 p + 0.1 e, f the uprightness factor (1 + u·k_target)/2, p
            the position and e the effort factor, each in [0, 1]) or ``"upright_gated"``
            (0.6 f + 0.3 f p + 0.1 f e: 0 hanging, ≈ 1 upright at O; the ``-v1`` ids).
        success_tilt: angle from the target direction below which a step may succeed, rad
            (under ``success="held"``: the tolerance that must hold).
        success_distance: |S − O| below which a step may succeed, m (the same).
        cardan_range: |β| (the Cardan joint's second angle) at which the episode fails,
            rad, in (0, π/2]; ``None`` (the ``-v0`` and ``-v1`` ids): no such failure. At
            β = ±π/2 the rod lies along the α axis and the only inertia about it is
            :data:`ROD_AXIAL_INERTIA` (gimbal lock: the mass matrix is singular to 1e-9
            kg·m² and the simulation blows up within a control period), so a bound short of
            it, e.g. 80°, ends the episode before that; the reference controller keeps
            |β| ≤ 1.1°.
    """

    name: str = "swingup"
    actuation: str = "velocity"
    hold_time: float = 2.0
    initial_tilt: float = 0.02
    workspace_radius: float = 0.35
    position_scale: float = 0.1
    reward: str = "v0"
    success_tilt: float = 0.1
    success_distance: float = 0.05
    cardan_range: float | None = None

    _choices: ClassVar[Mapping[str, tuple]] = {"name": TASKS, "actuation": ACTUATIONS, "reward": REWARDS}
    _bounds: ClassVar[Mapping[str, Bound]] = {
        "hold_time": NONNEGATIVE, "initial_tilt": Bound(0.0, 0.5, low_open=False),
        "workspace_radius": POSITIVE, "position_scale": POSITIVE,
        "success_tilt": Bound(0.0, math.pi), "success_distance": POSITIVE,
        "cardan_range": Bound(0.0, math.pi / 2, high_open=False),
    }

    def schedule(self, params: Params) -> ReferenceSchedule:
        """The paper's reference for this task under ``params`` (:meth:`ReferenceSchedule.for_task`)."""
        return ReferenceSchedule.for_task(params, self.name, self.hold_time)

    def default_episode_time(self, params: Params) -> float:
        """The episode length when none is given, s: 4 s (swingup, stabilize), 2T + hold_time
        + 1.5 s (cycle; T the swing-up's duration under ``params``)."""
        if self.name in _EPISODE_TIME:
            return _EPISODE_TIME[self.name]
        return 2 * SwingUpReference(params).T + self.hold_time + _CYCLE_REST

    def hold_window(self, swing_time: float) -> tuple[float, float]:
        """[start, end) of the phase where the pendulum is held upright, s, for a swing-up of
        ``swing_time`` s (T): after the rise (swingup: for good), from the start (stabilize),
        ``hold_time`` s after the rise (cycle, whose fall starts at the end)."""
        T = swing_time
        return {"swingup": (T, math.inf), "stabilize": (0.0, math.inf), "cycle": (T, T + self.hold_time)}[self.name]

    def on_target(self, angle: float, s_distance: float) -> bool:
        """Whether one step is within the success tolerance: the pendulum within
        ``success_tilt`` of its target direction (``angle``, rad) and |S − O| = ``s_distance``
        (m) below ``success_distance``."""
        return angle < self.success_tilt and s_distance < self.success_distance

    def upright_check(self, swing_time: float) -> tuple[float, float]:
        """``cycle`` under ``success="held"``: [start, end) of the stretch at the end of the
        upright hold during which the tolerance must hold at every step for the cycle to
        count — the hold's last :data:`CYCLE_UPRIGHT_CHECK` s (all of it if shorter), s."""
        start, end = self.hold_window(swing_time)
        return max(start, end - CYCLE_UPRIGHT_CHECK), end

    def default_success_window(self) -> float:
        """Seconds the tolerance must hold at the episode's end under ``success="held"`` when
        ``success_window`` is ``None``: 1 s (swingup, stabilize: upright at O), or
        :data:`CYCLE_REST_WINDOW` (cycle: back hanging at O after the fall)."""
        return CYCLE_REST_WINDOW if self.name == "cycle" else 1.0


def observation_layout(task: Task) -> ObservationLayout:
    """``[θ (3), θ̇ (3), u (3), u̇ (3), t]``: the arm's joint angles and rates, the pendulum's
    direction u = SC/|SC| and its rate (world frame), and the time since the start of the
    episode (the reference's clock). The same for every task."""
    return layout(
        ObservationBlock("joint_angles", 3, "rad", "θ₁, θ₂, θ₃: base yaw, shoulder elevation, elbow"),
        ObservationBlock("joint_rates", 3, "rad/s", "θ̇₁, θ̇₂, θ̇₃"),
        ObservationBlock("pendulum_direction", 3, "1", "u = SC/|SC|, the pendulum's unit direction, world frame",
                         -1.0, 1.0),
        ObservationBlock("pendulum_direction_rate", 3, "1/s", "u̇, world frame"),
        ObservationBlock("time", 1, "s", "time since the start of the episode", 0.0),
    )


__all__ = [
    "Task", "TASKS", "ACTUATIONS", "REWARDS", "CYCLE_UPRIGHT_CHECK", "CYCLE_REST_WINDOW", "observation_layout", "ROD_AXIAL_INERTIA", "LINK_AXIAL_FRACTION",
    "link_inertia", "base_inertia", "joint_inertias", "speed_loop_gains",
    "Params", "oscillation_centre", "gravity_vector", "direction_from_centre", "point_from_centre",
    "point_pendulum_acceleration", "point_pendulum_rhs", "shoulder_position", "arm_forward", "arm_point", "arm_jacobian",
    "arm_jacobian_dot_qdot", "arm_kinematics", "arm_inverse_velocity", "arm_inverse_position", "cardan_direction",
    "cardan_angles", "cardan_direction_rate", "cardan_kinematics", "state_kinematics", "swing_polynomial", "SwingUpReference", "ReferencePoint", "ReferenceSchedule", "SEGMENTS",
]
