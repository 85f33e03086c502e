"""The heavy-top model (uact_gym.models.heavy_top) against an independent derivation.

The independent derivation is classical: Lagrange's equations in yaw-pitch-roll angles of
the top and the two rotor angles, for the three rigid bodies that ``body_inertias``
builds (each body's own kinetic energy, rotors turning with their own rotation matrices),
derived with sympy. It shares no formula with the model's Euler–Poincaré form, so their
agreement checks the equations, the Π·Γ and Γ conventions and the exactness of the
aggregates (λᵢ, Ī₃, Jᵢ, Mgh) of the bodies at once.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from uact_gym.models import heavy_top as model

# random states are drawn with these spreads (rad/s; rotor rates up to the ≈ 25 rad/s the
# controller reaches)
_OMEGA_SPREAD, _ROTOR_RATE_SPREAD, _TORQUE_SPREAD = 4.0, 25.0, 1.0


def _rot(axis, angle):
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == 0:
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _vee(skew):
    return sp.Matrix([skew[2, 1], skew[0, 2], skew[1, 0]])


@pytest.fixture(scope="module")
def lagrange():
    """Lagrange's equations of the three bodies in (ψ, ϑ, φ, α₁, α₂), lambdified."""
    p = model.Params(lambda1=0.021, lambda2=0.019, I3bar=0.011, J1=0.0021, J2=0.0018, rotor_mass=0.12,
                     rotor_height=0.07, rotor_transverse_ratio=0.6)  # asymmetric, rotors off the centre of mass
    q = sp.Matrix(sp.symbols("psi vartheta phi alpha1 alpha2"))
    qd = sp.Matrix(sp.symbols("psi_d vartheta_d phi_d alpha1_d alpha2_d"))
    u = sp.Matrix(sp.symbols("u1 u2"))
    R = _rot(2, q[0]) * _rot(1, q[1]) * _rot(0, q[2])  # body -> world
    R_dot = sum((R.diff(q[k]) * qd[k] for k in range(3)), sp.zeros(3, 3))
    omega = _vee(R.T * R_dot)  # body-frame angular velocity of the top
    bodies = model.body_inertias(p)
    kinetic, potential = 0, 0
    for name, rotor_axis in (("top", None), ("rotor1", 0), ("rotor2", 1)):
        b = bodies[name]
        r = sp.Matrix([float(x) for x in b.pos])
        inertia = sp.diag(*[float(x) for x in b.inertia])
        if rotor_axis is None:
            w_body = omega
        else:
            # the rotor's own frame turns by α about body axis i: its angular velocity in it
            spin = sp.zeros(3, 1)
            spin[rotor_axis] = qd[3 + rotor_axis]
            w_body = _rot(rotor_axis, q[3 + rotor_axis]).T * (omega + spin)
        v = omega.cross(r)  # centre-of-mass velocity (body frame) about the fixed pivot
        kinetic += sp.Rational(1, 2) * (w_body.T * inertia * w_body)[0] + sp.Rational(1, 2) * float(b.mass) * v.dot(v)
        potential += float(b.mass) * p.g * (R * r)[2]
    L = kinetic - potential
    momenta = sp.Matrix([L.diff(v) for v in qd])
    mass = momenta.jacobian(qd)
    bias = momenta.jacobian(q) * qd - sp.Matrix([L.diff(c) for c in q])
    forces = sp.Matrix([0, 0, 0, u[0], u[1]])
    E = omega.jacobian(qd)  # Ω = E(q) q̇
    omega_dot_bias = omega.jacobian(q) * qd  # Ω̇ = E q̈ + (∂Ω/∂q) q̇
    gamma = R.T * sp.Matrix([0, 0, 1])
    args = (list(q), list(qd), list(u))
    f = sp.lambdify(args, [mass, forces - bias, E, omega_dot_bias, omega, gamma], "numpy", cse=True)
    return p, f


def test_euler_poincare_equations_match_lagrange_equations_of_the_three_bodies(lagrange):
    p, f = lagrange
    rng = np.random.default_rng(1)
    for _ in range(10):
        angles = np.concatenate([rng.uniform(-np.pi, np.pi, 1), rng.uniform(-1.2, 1.2, 1),
                                 rng.uniform(-np.pi, np.pi, 3)])
        rates = np.concatenate([rng.normal(size=3) * _OMEGA_SPREAD / 2, rng.normal(size=2) * _ROTOR_RATE_SPREAD])
        u = rng.uniform(-_TORQUE_SPREAD, _TORQUE_SPREAD, 2)
        mass, rhs, E, omega_bias, omega, gamma = (np.asarray(a, dtype=float) for a in f(angles, rates, u))
        qdd = np.linalg.solve(mass, rhs.ravel())
        omega_dot_lagrange = E @ qdd + omega_bias.ravel()
        omega_dot, rotor_acc = model.accelerations(p, omega.ravel(), gamma.ravel(), rates[3:], u)
        # both are exact expressions in double precision: agreement to round-off of the
        # 5×5 solve (condition number ~1e3) is the check
        np.testing.assert_allclose(omega_dot, omega_dot_lagrange, rtol=1e-9, atol=1e-9 * np.abs(omega_dot).max())
        np.testing.assert_allclose(rotor_acc, qdd[3:], rtol=1e-9, atol=1e-9 * np.abs(rotor_acc).max())


def _world_angular_momentum(p, q, omega, rotor_angles, rotor_rates):
    """Σ over the bodies of (R_b I_b ω_b + m r × v) about the pivot, world frame — computed
    body by body, without the model's Π."""
    R = model.quaternion_to_matrix(q)
    total = np.zeros(3)
    for name, axis in (("top", None), ("rotor1", 0), ("rotor2", 1)):
        b = model.body_inertias(p)[name]
        w = np.array(omega, dtype=float)
        R_b = np.eye(3)
        if axis is not None:
            w[axis] += rotor_rates[axis]
            c, s = np.cos(rotor_angles[axis]), np.sin(rotor_angles[axis])
            R_b = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) if axis == 0 else np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        inertia_top_frame = R_b @ np.diag(b.inertia) @ R_b.T
        own = inertia_top_frame @ w
        orbital = b.mass * np.cross(b.pos, np.cross(omega, b.pos))
        total += R @ (own + orbital)
    return total


def test_vertical_momentum_is_the_upward_component_of_the_angular_momentum_about_the_pivot():
    p = model.Params()
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        omega, angles, rates = rng.normal(size=3) * _OMEGA_SPREAD, rng.uniform(-3, 3, 2), rng.normal(size=2) * _ROTOR_RATE_SPREAD
        H = _world_angular_momentum(p, q, omega, angles, rates)
        gamma = model.gamma_from_quaternion(q)
        # world z is up, so the vertical momentum is H_z (not −H_z): this fixes the sign of Π·Γ
        assert model.vertical_momentum(p, omega, gamma, rates) == pytest.approx(H[2], rel=1e-12, abs=1e-15)
        # and Π is that momentum in the body frame
        np.testing.assert_allclose(model.angular_momentum(p, omega, rates),
                                   model.quaternion_to_matrix(q).T @ H, rtol=1e-12, atol=1e-15)


def test_gamma_is_the_upward_vertical_seen_from_the_body():
    # tilting by α about world x makes body axis 3 point to (0, −sin α, cos α) in the world,
    # so the world's up seen from the body is (0, sin α, cos α)
    alpha = 0.3
    gamma = model.gamma_from_quaternion(model.tilt_quaternion(alpha, 0.0))
    np.testing.assert_allclose(gamma, [0.0, np.sin(alpha), np.cos(alpha)], atol=1e-15)
    assert model.tilt_angle(gamma) == pytest.approx(alpha, rel=1e-14)


@pytest.fixture(scope="module")
def free_orbit():
    """The uncontrolled reduced equations over 3 s from a tilted, spinning start with spinning rotors."""
    p = model.Params()
    gamma0 = model.gamma_from_quaternion(model.tilt_quaternion(0.4, 1.0))
    z0 = np.concatenate([[0.5, -0.3, 4.0], gamma0, [8.0, -5.0]])
    sol = solve_ivp(model.reduced_rhs, (0.0, 3.0), z0, args=(np.zeros(2), p), method="DOP853",
                    rtol=1e-12, atol=1e-12, dense_output=False, t_eval=np.linspace(0.0, 3.0, 301))
    return p, sol.y.T


def test_uncontrolled_reduced_equations_conserve_casimirs_and_energy(free_orbit):
    p, zs = free_orbit
    assert np.ptp([model.tilt_angle(z[3:6]) for z in zs]) > 0.5  # the orbit really moves
    piG = [model.vertical_momentum(p, z[0:3], z[3:6], z[6:8]) for z in zs]
    gamma_norm = np.linalg.norm(zs[:, 3:6], axis=1)
    energy = [model.energy(p, z[0:3], z[3:6], z[6:8]) for z in zs]
    # DOP853 at rtol 1e-12 over 3 s: drifts ~1e-11; a wrong sign or factor in eqs. 12–14
    # breaks these by O(1)
    assert np.ptp(piG) < 1e-9 * max(abs(piG[0]), 1e-3)
    assert np.abs(gamma_norm - 1.0).max() < 1e-9
    assert np.ptp(energy) < 1e-9 * abs(energy[0])


def test_energy_rate_is_rotor_power():
    p = model.Params()
    rng = np.random.default_rng(3)
    for _ in range(5):
        z = np.concatenate([rng.normal(size=3), model.gamma_from_quaternion(rng.normal(size=4)), rng.normal(size=2) * 10])
        u = rng.uniform(-1, 1, 2)
        zdot = model.reduced_rhs(0.0, z, u, p)
        step = 1e-6
        rate = (model.energy(p, *np.split(z + step * zdot, [3, 6])) - model.energy(p, *np.split(z - step * zdot, [3, 6]))) / (2 * step)
        # central difference of a polynomial: error ~ step² × third derivative, ≪ 1e-6
        assert rate == pytest.approx(float(u @ z[6:8]), rel=1e-6, abs=1e-9)


def test_body_inertias_reproduce_the_aggregates():
    p = model.Params(rotor_height=0.06, rotor_mass=0.15)
    bodies = model.body_inertias(p).values()
    assert sum(b.mass for b in bodies) == pytest.approx(p.M, rel=1e-15)
    com = sum(b.mass * b.pos for b in bodies) / p.M
    np.testing.assert_allclose(com, [0.0, 0.0, p.h], rtol=1e-14, atol=1e-17)
    locked = sum(np.diag(b.inertia) + b.mass * (b.pos @ b.pos * np.eye(3) - np.outer(b.pos, b.pos)) for b in bodies)
    np.testing.assert_allclose(locked, np.diag([p.lambda1, p.lambda2, p.I3bar]), rtol=1e-13, atol=1e-18)
    rotors = model.body_inertias(p)
    assert rotors["rotor1"].inertia[0] == p.J1 and rotors["rotor2"].inertia[1] == p.J2


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"M": -1.0}, "M"),
        ({"h": 0.0}, "h"),
        ({"g": float("nan")}, "g"),
        ({"lambda1": 0.0015}, "lambda1"),  # below J1
        ({"lambda2": 0.002}, "lambda2"),  # equal to J2
        ({"J1": -0.001}, "J1"),
        ({"I3bar": 0.0015}, "I3bar"),  # the top body's axial inertia would be negative
        ({"I3bar": 0.05}, "I3bar"),  # the top body would violate the triangle inequality
        ({"rotor_mass": 0.5}, "rotor_mass"),  # leaves no mass for the top
        ({"rotor_transverse_ratio": 0.4}, "rotor_transverse_ratio"),  # no rigid rotor has it
    ],
)
def test_bad_params_raise_value_error_naming_the_parameter(changes, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        model.Params(**changes)


def test_default_params_are_the_spec_values():
    p = model.Params()
    assert (p.M, p.h, p.lambda1, p.lambda2, p.I3bar, p.J1, p.J2) == (1.0, 0.1, 0.02, 0.02, 0.01, 0.002, 0.002)
    assert p.Mgh == pytest.approx(0.981)
