"""Heavy top with two internal rotors: the reduced Euler–Poincaré equations.

Source: D. E. Chang, J. E. Marsden, "Asymptotic Stabilization of the Heavy Top Using
Controlled Lagrangians", Proc. CDC 39 (2000), §3; read through ``docs/reference/heavy_top.md``,
which restores the signs, squares and roots the copy lost.

A rigid top turns about a fixed frictionless pivot O; the centre of mass of the whole
system lies at distance ``h`` on body axis 3 (χ = e₃). Rotor i (i = 1, 2) spins about body
axis i, driven by a torque uᵢ (N·m) relative to the top. Notation (all SI, body frame):

* Ω — angular velocity of the top, rad/s;  Γ — unit vector opposite to gravity ("up"),
  dimensionless;  θᵢ, θ̇ᵢ — rotor angles relative to the top, rad, rad/s.
* λᵢ — inertia of the whole system about axis i through O with the rotors locked; Ī₃ —
  the same about axis 3; Jᵢ — rotor i about its spin axis (kg·m²).

Reduced Lagrangian (paper eq. 10)
``l = ½ λ₁Ω₁² + ½ λ₂Ω₂² + ½ Ī₃Ω₃² + Σ Jᵢ Ωᵢ θ̇ᵢ + ½ Σ Jᵢ θ̇ᵢ² − M g h Γ₃``, angular momentum
``Π = (λ₁Ω₁ + J₁θ̇₁, λ₂Ω₂ + J₂θ̇₂, Ī₃Ω₃)`` (eq. 11) and equations (eqs. 12–14)

    Π̇ = Π × Ω + M g h Γ × χ,   Γ̇ = Γ × Ω,   d/dt[Jᵢ(Ωᵢ + θ̇ᵢ)] = uᵢ.

Π is the total angular momentum about O in the body frame, so Π·Γ is its vertical
component, conserved with or without the internal torques, and |Γ| = 1 is a Casimir.

Full state vector (the env's ``info["state"]``, and the state of :func:`rhs`), length 11::

    x = [q_w, q_x, q_y, q_z,  Ω₁, Ω₂, Ω₃,  θ₁, θ₂,  θ̇₁, θ̇₂]

with q the unit quaternion of the top's attitude (body → world, scalar first, as MuJoCo
stores it), Ω in rad/s (body frame), θ in rad, θ̇ in rad/s. Γ = Rᵀ(q) e_z.

Mass distribution (for the simulator). Only the aggregates (M, h, λᵢ, Ī₃, Jᵢ) enter the
equations; a simulator needs bodies. :func:`body_inertias` places both rotors' centres on
axis 3 at ``rotor_height`` (default: at h), each rotor axisymmetric about its spin axis
with transverse inertia ``rotor_transverse_ratio``·Jᵢ about its own centre (0.5: a thin
disk), and gives the top body whatever mass, centre and principal inertias make the
aggregates exact; :class:`Params` refuses values for which that body cannot exist.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, ClassVar, Mapping

import numpy as np

from uact_gym.models._params import Bound, ModelParams, ModelTask, POSITIVE
from uact_gym.models.interface import ObservationBlock, ObservationLayout, layout

#: state vector layout (see the module docstring)
STATE_NAMES = ("q_w", "q_x", "q_y", "q_z", "omega_1", "omega_2", "omega_3", "theta_1", "theta_2",
               "theta_dot_1", "theta_dot_2")
QUAT = slice(0, 4)
OMEGA = slice(4, 7)
ROTOR_ANGLE = slice(7, 9)
ROTOR_RATE = slice(9, 11)
#: χ: direction of the centre of mass from the pivot, body frame
CHI = np.array([0.0, 0.0, 1.0])


@dataclasses.dataclass(frozen=True)
class Params(ModelParams):
    """Physical parameters (the spec's defaults; the paper gives no numbers).

    Attributes:
        M: total mass (top + rotors), kg.
        h: distance from the pivot to the centre of mass, along body axis 3, m.
        g: gravitational acceleration, m/s².
        lambda1, lambda2: inertia of the whole system about body axes 1, 2 through the
            pivot with the rotors locked (λᵢ = Īᵢ + Jᵢ), kg·m².
        I3bar: the same about body axis 3 (Ī₃), kg·m².
        J1, J2: inertia of rotor 1 (2) about its spin axis, body axis 1 (2), kg·m².
        rotor_mass: mass of each rotor, kg (geometric choice; < M/2).
        rotor_height: height of both rotors' centres on body axis 3 above the pivot, m;
            ``None``: at the centre of mass, h (geometric choice).
        rotor_transverse_ratio: each rotor's inertia about a diameter through its centre
            divided by its spin inertia Jᵢ; ≥ 0.5 for a real body, 0.5 is a thin disk
            (geometric choice).

    The geometric choices change the simulator's bodies, never the equations.
    """

    M: float = 1.0
    h: float = 0.1
    g: float = 9.81
    lambda1: float = 0.02
    lambda2: float = 0.02
    I3bar: float = 0.01
    J1: float = 0.002
    J2: float = 0.002
    rotor_mass: float = 0.1
    rotor_height: float | None = None
    rotor_transverse_ratio: float = 0.5

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "M": POSITIVE,
        "h": POSITIVE,
        "g": POSITIVE,
        "lambda1": POSITIVE,
        "lambda2": POSITIVE,
        "I3bar": POSITIVE,
        "J1": POSITIVE,
        "J2": POSITIVE,
        "rotor_mass": POSITIVE,
        "rotor_height": Bound(None, None),
        "rotor_transverse_ratio": Bound(0.5, None, low_open=False),
    }

    def _check(self) -> None:
        for lam, J, i in ((self.lambda1, self.J1, 1), (self.lambda2, self.J2, 2)):
            if not lam > J:
                raise ValueError(f"parameter 'lambda{i}' = {lam:g} must exceed 'J{i}' = {J:g} (λᵢ = Īᵢ + Jᵢ > Jᵢ)")
        if not 2.0 * self.rotor_mass < self.M:
            raise ValueError(f"parameter 'rotor_mass' = {self.rotor_mass:g} must be below M/2 = {self.M / 2:g} "
                             "(the top body needs a positive mass)")
        top = _top_body(self)
        names = ("lambda1", "lambda2", "I3bar")
        for k in range(3):
            if not top.inertia[k] > 0.0:
                raise ValueError(
                    f"parameter {names[k]!r} = {getattr(self, names[k]):g} is too small for these rotors and "
                    f"this mass distribution: the top body's principal inertia {k + 1} would be "
                    f"{top.inertia[k]:.3g} kg·m² (must be > 0)")
        a, b, c = top.inertia
        for k, (x, y, z) in enumerate(((b, c, a), (a, c, b), (a, b, c))):
            if not x + y >= z:
                raise ValueError(
                    f"parameter {names[k]!r} = {getattr(self, names[k]):g} is too large for a rigid top body: its "
                    f"principal inertias {a:.4g}, {b:.4g}, {c:.4g} kg·m² would violate the triangle inequality")

    @property
    def Mgh(self) -> float:
        """M g h, N·m: the gravity torque at 90° tilt."""
        return self.M * self.g * self.h

    @property
    def rotor_centre_height(self) -> float:
        """Height of the rotors' centres on body axis 3, m (``rotor_height`` or h)."""
        return self.h if self.rotor_height is None else float(self.rotor_height)

    @property
    def critical_spin(self) -> float:
        """√(M g h / Ī₃), rad/s: the upright with Ī₃(Ω₃ᵉ)² < M g h is the "slow" (unstable) top."""
        return math.sqrt(self.Mgh / self.I3bar)


# ---------------------------------------------------------------------------- task
@dataclasses.dataclass(frozen=True)
class Task(ModelTask):
    """The stabilization task (``UAct/HeavyTop``): the start distribution, the bounds of a
    run, the success threshold and the reward's scales. Every field is a keyword argument
    of the env; ``max_torque`` is the controller's bound too and ``spin_fraction`` sets the
    spins it must cover (:meth:`max_initial_spin`)."""

    #: range of the initial tilt α, rad (within [0, fall_angle])
    tilt_range: tuple[float, ...] = (0.05, 0.2)
    #: largest initial spin as a fraction of √(Mgh/Ī₃)
    spin_fraction: float = 0.5
    #: torque bound of each rotor motor, N·m
    max_torque: float = 2.0
    #: rotor rate beyond which the episode fails, rad/s
    max_rotor_speed: float = 100.0
    #: tilt beyond which the top has fallen, rad
    fall_angle: float = 1.2
    #: tilt below which a step counts as a success, rad
    success_tilt: float = 0.01
    #: tilt giving a precision reward of e⁻¹·0.5, rad
    tilt_scale: float = 0.05

    _bounds: ClassVar[Mapping[str, Bound]] = {
        "spin_fraction": Bound(0.0, 1.0, low_open=False, high_open=False),
        "max_torque": POSITIVE, "max_rotor_speed": POSITIVE, "tilt_scale": POSITIVE,
        "fall_angle": Bound(0.0, math.pi),
    }

    def _check(self) -> None:
        low, high = self.tilt_range
        self._require("tilt_range", Bound(0.0, self.fall_angle, low_open=False, high_open=False))
        if low > high:
            raise ValueError(f"parameter 'tilt_range' must be (low, high) with low <= high, got {self.tilt_range}")
        self._require("success_tilt", Bound(0.0, self.fall_angle))

    def max_initial_spin(self, params: Params) -> float:
        """Largest initial spin Ω₃ drawn at reset, rad/s: ``spin_fraction``·√(Mgh/Ī₃)."""
        return self.spin_fraction * params.critical_spin


def observation_layout(task: Task) -> ObservationLayout:
    """``[Ω (3), Γ (3), θ̇ (2)]``: the top's angular velocity and the upward vertical in the
    body frame, and the rotor rates relative to the top."""
    return layout(
        ObservationBlock("omega", 3, "rad/s", "Ω: the top's angular velocity, body axes"),
        ObservationBlock("gamma", 3, "1", "Γ: the upward unit vertical in the body frame", -1.0, 1.0),
        ObservationBlock("rotor_rates", 2, "rad/s", "θ̇₁, θ̇₂: rotor rates relative to the top"),
    )


# ---------------------------------------------------------------------------- bodies
@dataclasses.dataclass(frozen=True)
class BodyInertia:
    """One rigid body, expressed in the top's body frame (origin at the pivot).

    Attributes:
        mass: kg.  pos: centre of mass, m, shape (3,).
        inertia: principal inertias about the centre of mass along the body axes 1, 2, 3,
            kg·m², shape (3,).
    """

    mass: float
    pos: np.ndarray
    inertia: np.ndarray


def _rotor_bodies(p: Params) -> tuple[BodyInertia, BodyInertia]:
    z = p.rotor_centre_height
    t1, t2 = p.rotor_transverse_ratio * p.J1, p.rotor_transverse_ratio * p.J2
    rotor1 = BodyInertia(p.rotor_mass, np.array([0.0, 0.0, z]), np.array([p.J1, t1, t1]))
    rotor2 = BodyInertia(p.rotor_mass, np.array([0.0, 0.0, z]), np.array([t2, p.J2, t2]))
    return rotor1, rotor2


def _about_pivot(body: BodyInertia) -> np.ndarray:
    """Inertia tensor of ``body`` about the pivot (parallel-axis theorem), kg·m², (3, 3)."""
    r = body.pos
    return np.diag(body.inertia) + body.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))


def _top_body(p: Params) -> BodyInertia:
    rotors = _rotor_bodies(p)
    mass = p.M - sum(b.mass for b in rotors)
    # centre of mass: M h χ = m_top z_top χ + Σ m_r z_r χ
    z = (p.M * p.h - sum(b.mass * b.pos[2] for b in rotors)) / mass
    pos = np.array([0.0, 0.0, z])
    locked = np.diag([p.lambda1, p.lambda2, p.I3bar])
    about_pivot = locked - sum(_about_pivot(b) for b in rotors)
    # remove the top's own parallel-axis term: what is left is diagonal (all centres on axis 3)
    about_com = about_pivot - mass * (np.dot(pos, pos) * np.eye(3) - np.outer(pos, pos))
    return BodyInertia(mass, pos, np.diag(about_com).copy())


def body_inertias(p: Params) -> dict[str, BodyInertia]:
    """Bodies ``{"top", "rotor1", "rotor2"}`` whose aggregates are exactly those of ``p``.

    Both rotor centres lie on body axis 3 at ``p.rotor_centre_height``; rotor i is
    axisymmetric about body axis i (spin inertia Jᵢ, transverse ``rotor_transverse_ratio``·Jᵢ),
    so its inertia tensor in the top's frame does not depend on θᵢ. The top body takes
    the rest: mass M − 2 m_r, centre on axis 3 such that the total centre is at h, and
    principal inertias such that the locked inertia about the pivot is diag(λ₁, λ₂, Ī₃).
    """
    rotor1, rotor2 = _rotor_bodies(p)
    return {"top": _top_body(p), "rotor1": rotor1, "rotor2": rotor2}


# ---------------------------------------------------------------------------- kinematics
def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (body → world), (3, 3), of a quaternion [w, x, y, z] (normalized here)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def gamma_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Γ = Rᵀ e_z: the upward unit vertical in the body frame, (3,) — the third row of
    ``quaternion_to_matrix(q)``, computed alone (it runs several times per env step)."""
    w, x, y, z = np.asarray(q, dtype=np.float64).tolist()
    norm2 = w * w + x * x + y * y + z * z
    if norm2 == 0.0:  # not an attitude
        return np.full(3, np.nan)
    scale = 2.0 / norm2  # normalizes q on the way
    return np.array([scale * (x * z - w * y), scale * (y * z + w * x), 1.0 - scale * (x * x + y * y)])


def tilt_quaternion(tilt: float, direction: float, yaw: float = 0.0) -> np.ndarray:
    """Attitude tilted by ``tilt`` (rad) about the horizontal axis (cos d, sin d, 0),
    ``direction`` d in rad, after a turn ``yaw`` (rad) about body axis 3; [w, x, y, z].
    Γ₃ = cos(tilt)."""
    tilt_q = np.array([math.cos(tilt / 2), math.sin(tilt / 2) * math.cos(direction),
                       math.sin(tilt / 2) * math.sin(direction), 0.0])
    yaw_q = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    return quaternion_multiply(tilt_q, yaw_q)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of quaternions [w, x, y, z]."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def tilt_angle(gamma: np.ndarray) -> float:
    """Angle between body axis 3 and the upward vertical, rad, in [0, π]."""
    gamma = np.asarray(gamma, dtype=np.float64)
    # atan2 of |Γ × e₃| and Γ₃ is accurate near 0, where arccos(Γ₃) loses half the digits
    return float(math.atan2(math.hypot(gamma[0], gamma[1]), gamma[2]))


# ---------------------------------------------------------------------------- equations (paper §3)
def angular_momentum(p: Params, omega: np.ndarray, rotor_rates: np.ndarray) -> np.ndarray:
    """Π = ∂l/∂Ω = (λ₁Ω₁ + J₁θ̇₁, λ₂Ω₂ + J₂θ̇₂, Ī₃Ω₃), kg·m²/s (eq. 11)."""
    return np.array([p.lambda1 * omega[0] + p.J1 * rotor_rates[0],
                     p.lambda2 * omega[1] + p.J2 * rotor_rates[1],
                     p.I3bar * omega[2]])


def momentum_rate(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray) -> np.ndarray:
    """f = Π × Ω + M g h Γ × χ = Π̇, N·m (eq. 12); independent of the rotor torques."""
    return np.cross(angular_momentum(p, omega, rotor_rates), omega) + p.Mgh * np.cross(gamma, CHI)


def accelerations(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray,
                  u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Ω̇ (3,), θ̈ (2,)), rad/s², under rotor torques ``u`` (2,), N·m (eqs. 12, 14 solved):
    Ω̇ᵢ = (fᵢ − uᵢ)/(λᵢ − Jᵢ), Ω̇₃ = f₃/Ī₃, θ̈ᵢ = uᵢ/Jᵢ − Ω̇ᵢ."""
    f = momentum_rate(p, omega, gamma, rotor_rates)
    omega_dot = np.array([(f[0] - u[0]) / (p.lambda1 - p.J1), (f[1] - u[1]) / (p.lambda2 - p.J2), f[2] / p.I3bar])
    rotor_acc = np.array([u[0] / p.J1 - omega_dot[0], u[1] / p.J2 - omega_dot[1]])
    return omega_dot, rotor_acc


def gamma_rate(gamma: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Γ̇ = Γ × Ω (eq. 13): a world-fixed vector seen from the turning body."""
    return np.cross(gamma, omega)


# ---------------------------------------------------------------------------- conserved quantities
def vertical_momentum(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray) -> float:
    """Π·Γ, kg·m²/s: the angular momentum about the upward vertical (conserved)."""
    return float(np.dot(angular_momentum(p, omega, rotor_rates), gamma))


def equilibrium_spin(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray) -> float:
    """Ω₃ᵉ = Π·Γ / Ī₃, rad/s: the spin of the upright equilibrium on this state's level set."""
    return vertical_momentum(p, omega, gamma, rotor_rates) / p.I3bar


def energy(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray) -> float:
    """Total energy, J: ½ΩᵀΛΩ + Σ JᵢΩᵢθ̇ᵢ + ½Σ Jᵢθ̇ᵢ² + M g h Γ₃ (Λ = diag(λ₁, λ₂, Ī₃)).
    Conserved without control; its rate is Σ uᵢ θ̇ᵢ."""
    kinetic = 0.5 * (p.lambda1 * omega[0] ** 2 + p.lambda2 * omega[1] ** 2 + p.I3bar * omega[2] ** 2)
    kinetic += p.J1 * omega[0] * rotor_rates[0] + p.J2 * omega[1] * rotor_rates[1]
    kinetic += 0.5 * (p.J1 * rotor_rates[0] ** 2 + p.J2 * rotor_rates[1] ** 2)
    return float(kinetic + p.Mgh * gamma[2])


# ---------------------------------------------------------------------------- controlled Lagrangian
def controlled_momenta(p: Params, omega: np.ndarray, rotor_rates: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """𝒥ᵢ = JᵢΩᵢ + Jᵢρᵢθ̇ᵢ, kg·m²/s (eq. 16), shape (2,)."""
    J = np.array([p.J1, p.J2])
    return J * np.asarray(omega[:2]) + J * np.asarray(rho) * np.asarray(rotor_rates)


def shaped_energy(p: Params, omega: np.ndarray, gamma: np.ndarray, rotor_rates: np.ndarray, *,
                  spin: float, rho: np.ndarray, eps: np.ndarray, a1: float, a2: float) -> float:
    """E_Φ = K_τσρ + M g h Γ₃ + Φ(Π·Γ, |Γ|²) + Σ 𝒥ᵢ²/(2εᵢJᵢ), J (eqs. 23–24).

    K_τσρ = ½Σ(λᵢ − Jᵢ/ρᵢ)Ωᵢ² + ½Ī₃Ω₃² + Σ 𝒥ᵢ²/(2Jᵢρᵢ) and
    Φ(x, y) = −w(x − Ī₃w) + ½(Ī₃w² − M g h)(y − 1) + ½a₁(x − Ī₃w)² + ½a₂(y − 1)², with
    w = ``spin`` = Ω₃ᵉ (rad/s) of the level set; ``rho``, ``eps`` (2,) are ρᵢ, εᵢ.
    Along the controlled closed loop dE_Φ/dt = Σ cᵢ(θ̇ᵢ + 𝒥ᵢ/(εᵢJᵢ))² ≥ 0.
    """
    rho, eps = np.asarray(rho, dtype=np.float64), np.asarray(eps, dtype=np.float64)
    J = np.array([p.J1, p.J2])
    lam = np.array([p.lambda1, p.lambda2])
    cm = controlled_momenta(p, omega, rotor_rates, rho)
    kinetic = 0.5 * np.sum((lam - J / rho) * np.asarray(omega[:2]) ** 2) + 0.5 * p.I3bar * omega[2] ** 2
    kinetic += np.sum(cm ** 2 / (2.0 * J * rho))
    x = vertical_momentum(p, omega, gamma, rotor_rates) - p.I3bar * spin
    y = float(np.dot(gamma, gamma)) - 1.0
    casimir = -spin * x + 0.5 * (p.I3bar * spin ** 2 - p.Mgh) * y + 0.5 * a1 * x ** 2 + 0.5 * a2 * y ** 2
    psi = np.sum(cm ** 2 / (2.0 * eps * J))
    return float(kinetic + p.Mgh * gamma[2] + casimir + psi)


# ---------------------------------------------------------------------------- ODE right-hand side
def rhs(t: float, x: np.ndarray, u: np.ndarray | Callable[[float, np.ndarray], np.ndarray], p: Params) -> np.ndarray:
    """dx/dt of the full state ``x`` (11,) ordered as :data:`STATE_NAMES`, for ``solve_ivp``:
    ``solve_ivp(rhs, span, x0, args=(u, params))``.

    ``u``: rotor torques (2,), N·m, or a callable ``u(t, x)``. The quaternion follows
    q̇ = ½ q ⊗ (0, Ω) (Ω in the body frame); Γ is read off q, so |Γ| = 1 exactly.
    """
    torque = np.asarray(u(t, x) if callable(u) else u, dtype=np.float64)
    q, omega, rotor_rates = x[QUAT], x[OMEGA], x[ROTOR_RATE]
    gamma = gamma_from_quaternion(q)
    omega_dot, rotor_acc = accelerations(p, omega, gamma, rotor_rates, torque)
    q_dot = 0.5 * quaternion_multiply(q, np.array([0.0, *omega]))
    return np.concatenate([q_dot, omega_dot, rotor_rates, rotor_acc])


def reduced_rhs(t: float, z: np.ndarray, u: np.ndarray | Callable[[float, np.ndarray], np.ndarray],
                p: Params) -> np.ndarray:
    """dz/dt of the reduced state z = [Ω (3), Γ (3), θ̇ (2)] (rad/s, 1, rad/s), eqs. 12–14
    with Γ̇ = Γ × Ω integrated directly (so |Γ| is a conserved quantity, not a constraint)."""
    torque = np.asarray(u(t, z) if callable(u) else u, dtype=np.float64)
    omega, gamma, rotor_rates = z[0:3], z[3:6], z[6:8]
    omega_dot, rotor_acc = accelerations(p, omega, gamma, rotor_rates, torque)
    return np.concatenate([omega_dot, gamma_rate(gamma, omega), rotor_acc])


__all__ = [
    "Task", "observation_layout",
    "Params", "BodyInertia", "body_inertias", "STATE_NAMES", "CHI",
    "quaternion_to_matrix", "gamma_from_quaternion", "tilt_quaternion", "quaternion_multiply", "tilt_angle",
    "angular_momentum", "momentum_rate", "accelerations", "gamma_rate",
    "vertical_momentum", "equilibrium_spin", "energy", "controlled_momenta", "shaped_energy",
    "rhs", "reduced_rhs",
]
