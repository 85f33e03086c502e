"""The diver model (uact_gym.models.diver) against an independent sympy Lagrangian and the
lecture's equal-link mass matrix, and its conservation laws."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from uact_gym.models import diver as model

#: unequal links and masses, so that no term can hide behind a symmetry
UNEQUAL = model.Params(L1=0.85, L2=0.55, L3=0.7, m1=28.0, m2=33.0, m3=9.0, g=9.81)
#: float64 round-off on O(10²) entries: anything above this is a wrong term, not noise
ROUNDOFF = 1e-9


@pytest.fixture(scope="module")
def sympy_lagrangian():
    """M(q) and h(q, q̇) derived from T − V by sympy, from the coordinates' definitions.

    Independent of the model's code: positions are built by walking the chain from the
    feet, and the equations come from Lagrange's d/dt ∂L/∂q̇ − ∂L/∂q = Q.
    """
    y, z, th, p1, p3 = q = sp.symbols("y z theta phi1 phi3")
    qd = sp.symbols("yd zd thd p1d p3d")
    L1, L2, L3, m1, m2, m3, g = sp.symbols("L1 L2 L3 m1 m2 m3 g", positive=True)
    th1, th3 = th - p1, th + p3  # φ₁ = θ − θ₁, φ₃ = θ₃ − θ
    e = lambda a: sp.Matrix([-sp.sin(a), sp.cos(a)])  # noqa: E731  (CCW from the upward vertical)
    r2 = sp.Matrix([y, z])
    feet = r2 - L2 / 2 * e(th) - L1 * e(th1)
    r1 = feet + L1 / 2 * e(th1)
    r3 = feet + L1 * e(th1) + L2 * e(th) + L3 / 2 * e(th3)
    links = [(m1, L1, r1, th1), (m2, L2, r2, th), (m3, L3, r3, th3)]

    def dt(expr):  # total time derivative along q̇
        return sum((sp.diff(expr, a) * b for a, b in zip(q, qd)), sp.S.Zero * expr)

    T = sum(m * (dt(r).T * dt(r))[0] / 2 + (m * L**2 / 12) * dt(a) ** 2 / 2 for m, L, r, a in links)
    V = sum(m * g * r[1] for m, _, r, _ in links)
    M = sp.hessian(T, qd)
    # h = d/dt(∂T/∂q̇) − M q̈ − ∂T/∂q + ∂V/∂q (the q̈-free part of Lagrange's equations)
    dT = sp.Matrix([sp.diff(T, v) for v in qd])
    h = sp.Matrix([dt(dT[k]) - sp.diff(T, q[k]) + sp.diff(V, q[k]) for k in range(5)])
    args = (q, qd, (L1, L2, L3, m1, m2, m3, g))
    return sp.lambdify(args, M, "numpy"), sp.lambdify(args, h, "numpy")


def random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform([-2, -2, -np.pi, -2.5, -2.5], [2, 2, np.pi, 2.5, 2.5])
        qd = rng.uniform(-5, 5, size=5)
        yield q, qd


def sym_args(p):
    return (p.L1, p.L2, p.L3, p.m1, p.m2, p.m3, p.g)


def test_mass_matrix_matches_sympy_lagrangian_for_unequal_links(sympy_lagrangian):
    M_sym, _ = sympy_lagrangian
    for q, qd in random_states(10):
        np.testing.assert_allclose(model.mass_matrix(q, UNEQUAL), np.array(M_sym(q, qd, sym_args(UNEQUAL)), float), atol=ROUNDOFF)


def test_bias_matches_sympy_lagrangian_for_unequal_links(sympy_lagrangian):
    _, h_sym = sympy_lagrangian
    for q, qd in random_states(10, seed=1):
        expected = np.array(h_sym(q, qd, sym_args(UNEQUAL)), float).ravel()
        np.testing.assert_allclose(model.bias(q, qd, UNEQUAL), expected, atol=ROUNDOFF)


def jacobian_sum_dynamics(q, qd, p):
    """Test oracle: ``M = Σᵢ mᵢ JᵢᵀJᵢ + Iᵢ jᵢᵀjᵢ`` and ``h = Σᵢ mᵢ Jᵢᵀ (J̇ᵢq̇ + g ẑ)`` summed
    numerically over the links, with ``Jᵢ`` and ``J̇ᵢq̇`` by central finite differences of
    ``link_centres`` (independent of the closed form and of its algebra; the sympy
    Lagrangian above is the other, exact oracle)."""
    step = 1e-6
    J = np.stack([(model.link_centres(q + step * e, p) - model.link_centres(q - step * e, p)) / (2 * step)
                  for e in np.eye(5)], axis=-1)  # (3, 2, 5)
    # J̇ᵢq̇ = d²rᵢ/ds² along the path q + s q̇
    s = 1e-4
    Jdot_qd = (model.link_centres(q + s * qd, p) - 2 * model.link_centres(q, p) + model.link_centres(q - s * qd, p)) / s**2
    A = model.ANGLE_JACOBIAN
    M = np.einsum("i,iak,ial->kl", p.masses, J, J) + A.T @ (p.inertias[:, None] * A)
    h = np.einsum("i,iak,ia->k", p.masses, J, Jdot_qd + [0.0, p.g])
    return M, h


def momentum_sum(q, qd, p):
    """Test oracle: ``H = Σᵢ mᵢ (rᵢ − r_c) × (ṙᵢ − ṙ_c) + Iᵢ θ̇ᵢ`` over the links."""
    r = model.link_centres(q, p)
    v, omega = model.link_velocities(q, qd, p)
    d, dv = r - p.masses @ r / p.total_mass, v - p.masses @ v / p.total_mass
    return float(np.sum(p.masses * (d[:, 0] * dv[:, 1] - d[:, 1] * dv[:, 0])) + p.inertias @ omega)


def test_closed_form_dynamics_equals_the_jacobian_sums():
    """``ClosedFormDynamics`` (the one implementation of M and h) gives the M and h of the
    link sums at random states, for equal and unequal links (to finite-difference accuracy)."""
    for p in (model.Params(), UNEQUAL):
        closed = model.ClosedFormDynamics(p)
        for q, qd in random_states(20, seed=6):
            M, h = jacobian_sum_dynamics(q, qd, p)
            M_closed, h_closed = closed.mass_matrix_and_bias(q, qd)
            # finite differences: |ΔM| ~ 1e-8, |Δh| ~ 3e-5 on |h| ~ 10³; a wrong term is ≥ 1
            np.testing.assert_allclose(M_closed, M, rtol=0, atol=1e-6)
            np.testing.assert_allclose(h_closed, h, rtol=0, atol=1e-3)
            assert np.array_equal(model.mass_matrix_and_bias(q, qd, p)[0], M_closed)


def test_closed_form_momentum_gap_and_body_torques_equal_their_definitions():
    """The env's per-step closed forms — angular momentum about the centre of mass, the
    feet–hands gap in floats and the body torques in floats — agree with their definitions
    at random states, equal and unequal links (the link sum of momenta; |hands − feet| of
    ``joint_positions``, the same operations, so exactly)."""
    rng = np.random.default_rng(7)
    for p in (model.Params(), UNEQUAL):
        closed = model.ClosedFormDynamics(p)
        for q, qd in random_states(20, seed=8):
            assert closed.angular_momentum(q, qd) == pytest.approx(momentum_sum(q, qd, p), rel=0, abs=ROUNDOFF)
            ends = model.joint_positions(q, p)
            assert model.feet_hands_gap(q.tolist(), p.lengths.tolist()) == np.linalg.norm(ends["hands"] - ends["feet"])
            assert model.feet_hands_gap(q, p.lengths) == model.feet_hands_gap(q.tolist(), p.lengths.tolist())
        tau = rng.uniform(-300, 300, size=2)
        assert model.body_torque_values(*tau.tolist()) == tuple(model.body_torques(tau).tolist())


def test_equal_link_rotational_mass_matrix_is_the_lectures():
    p = model.Params()
    mL2 = p.m1 * p.L1**2
    for phi1, phi3 in np.random.default_rng(2).uniform(-np.pi, np.pi, size=(10, 2)):
        c1, c3, c13 = np.cos(phi1), np.cos(phi3), np.cos(phi1 + phi3)
        spec = mL2 / 12 * np.array([
            [13 + 6 * c1 + 6 * c3 + 2 * c13, -(3 + 3 * c1 + c13), 3 + 3 * c3 + c13],
            [-(3 + 3 * c1 + c13), 3, -c13],
            [3 + 3 * c3 + c13, -c13, 3],
        ])
        np.testing.assert_allclose(model.rotational_mass_matrix(phi1, phi3, p), spec, atol=ROUNDOFF)


def test_fold_at_touch_angle_quarters_inertia_and_closes_the_triangle():
    p = model.Params()
    mL2 = p.m1 * p.L1**2
    straight = model.rotational_mass_matrix(0.0, 0.0, p)[0, 0]
    folded = model.rotational_mass_matrix(model.TOUCH_ANGLE, model.TOUCH_ANGLE, p)[0, 0]
    assert straight == pytest.approx(9 * mL2 / 4, rel=1e-12)  # one rod of length 3L
    assert folded == pytest.approx(mL2 / 2, rel=1e-12)  # equilateral triangle of side L
    assert straight / folded == pytest.approx(4.5, rel=1e-12)  # the spin-rate gain of the fold
    q = np.array([0.3, -0.2, 1.1, model.TOUCH_ANGLE, model.TOUCH_ANGLE])
    assert model.feet_hands_gap(q, p.lengths) < ROUNDOFF


def test_gravity_enters_as_a_uniform_fall_of_every_link():
    """G = M (0, g, 0, 0, 0): why gravity drops out of the shape dynamics in free flight."""
    no_gravity = UNEQUAL.replace(g=0.0)
    for q, qd in random_states(5, seed=3):
        G = model.bias(q, qd, UNEQUAL) - model.bias(q, qd, no_gravity)
        np.testing.assert_allclose(G, model.mass_matrix(q, UNEQUAL) @ [0, UNEQUAL.g, 0, 0, 0], atol=ROUNDOFF)


def test_angular_momentum_is_first_row_of_rotational_mass_matrix():
    """H from the link momenta equals the centre-of-mass-frame row (θ̇, φ̇₁, φ̇₃) · M₀, and
    does not depend on the translation velocity."""
    for q, qd in random_states(5, seed=4):
        row = model.rotational_mass_matrix(q[3], q[4], UNEQUAL)[0]
        assert model.angular_momentum(q, qd, UNEQUAL) == pytest.approx(row @ qd[2:], rel=1e-12)


def test_joint_torques_do_the_same_virtual_work_as_body_torques():
    rng = np.random.default_rng(5)
    tau = rng.normal(size=2)
    dq = rng.normal(size=5)
    dtheta_links = model.ANGLE_JACOBIAN @ dq
    assert model.body_torques(tau) @ dtheta_links == pytest.approx(model.generalized_force(tau) @ dq, rel=1e-12)


@pytest.fixture(scope="module")
def driven_flight():
    """The model integrated for 1 s under internal torques that fold the body (tight
    tolerances: the checks below are conservation laws of the exact flow)."""
    p = UNEQUAL
    q0 = np.array([0.0, 0.0, 0.2, 0.1, -0.3])
    qd0 = np.array([1.0, 5.0, 3.0, 0.0, 0.0])
    torque = lambda t, x: [60.0 * np.sin(4.0 * t), -40.0 * np.cos(3.0 * t)]  # noqa: E731
    sol = solve_ivp(model.rhs(p, torque), (0.0, 1.0), np.concatenate([q0, qd0]), rtol=1e-11, atol=1e-11,
                    dense_output=True)
    return p, sol


def test_model_conserves_angular_momentum_about_centre_of_mass_under_joint_torques(driven_flight):
    p, sol = driven_flight
    H = [model.angular_momentum(x[:5], x[5:], p) for x in sol.sol(np.linspace(0, 1, 21)).T]
    # rtol 1e-11 on the integration: anything above 1e-8 relative is a modelling error
    np.testing.assert_allclose(H, H[0], rtol=1e-8)


def test_model_centre_of_mass_is_ballistic(driven_flight):
    p, sol = driven_flight
    x0 = sol.y[:, 0]
    rc0, vc0 = model.centre_of_mass(x0[:5], p), model.centre_of_mass_velocity(x0[:5], x0[5:], p)
    for t in np.linspace(0, 1, 11):
        x = sol.sol(t)
        expected = rc0 + vc0 * t + 0.5 * np.array([0.0, -p.g]) * t**2
        np.testing.assert_allclose(model.centre_of_mass(x[:5], p), expected, atol=1e-8)


def test_profile_rates_are_derivatives_of_the_profile():
    t_f, A = 1.5, np.array([2.0, -1.0])
    step = 1e-6
    for t in (0.1, 0.5, 0.75, 1.3):
        (lo, _, _), (hi, _, _) = model.sine_squared_profile(t - step, t_f, A), model.sine_squared_profile(t + step, t_f, A)
        phi, phi_dot, phi_ddot = model.sine_squared_profile(t, t_f, A)
        (_, lo_dot, _), (_, hi_dot, _) = model.sine_squared_profile(t - step, t_f, A), model.sine_squared_profile(t + step, t_f, A)
        # central differences: error O(step²) ~ 1e-12 times the profile's scale, plus round-off
        np.testing.assert_allclose((hi - lo) / (2 * step), phi_dot, atol=1e-6)
        np.testing.assert_allclose((hi_dot - lo_dot) / (2 * step), phi_ddot, atol=1e-5)
    assert np.allclose(model.sine_squared_profile(0.75, t_f, A)[0], A)  # peak at t_f/2
    assert np.allclose(model.sine_squared_profile(t_f, t_f, A)[0], 0.0)  # straight at entry


def test_two_rad_per_s_take_off_turns_about_one_revolution_under_the_lecture_profile():
    p = model.Params()
    H = model.rotational_mass_matrix(0.0, 0.0, p)[0, 0] * 2.0  # straight, Ω₀ = 2 rad/s
    rotation = model.rotation_under_profile(H, 1.5, [model.TOUCH_ANGLE] * 2, p)
    straight = model.rotation_under_profile(H, 1.5, [0.0, 0.0], p)
    assert straight == pytest.approx(3.0, rel=1e-9)  # no fold: Ω₀ t_f
    # "about one revolution" (docs/reference/diver.md): within 2 % of 2π
    assert rotation / (2 * np.pi) == pytest.approx(1.0, abs=0.02)
