"""The 2kπ model (``uact_gym.models.two_k_pi``) against independent derivations: the rod's
oscillation centre, the point-pendulum equation (sympy Lagrangian), the paper's s_c and T
(sympy root of the symbolic derivative), the smoothness of u^r through t_c, the arm's
kinematics (finite differences) and the Cardan map."""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from uact_gym.models import two_k_pi as model

P = model.Params()


@pytest.fixture(scope="module")
def reference():
    return model.SwingUpReference(P)


@pytest.fixture(scope="module")
def symbolic_path():
    """θ(s) of degree 9 solved from its 10 boundary conditions (not the module's
    closed form), and the paper's s_c, T from a sympy root of d²/ds² cos θ."""
    s = sp.symbols("s")
    c = sp.symbols("c0:10")
    theta = sum(ci * s**i for i, ci in enumerate(c))
    conditions = [theta.subs(s, 0) + sp.pi / 2, theta.subs(s, 1) - sp.pi / 2]
    for k in range(1, 5):
        conditions += [sp.diff(theta, s, k).subs(s, 0), sp.diff(theta, s, k).subs(s, 1)]
    theta = theta.subs(sp.solve(conditions, c))
    d2x = sp.diff(sp.cos(theta), s, 2)
    s_c = float(sp.nsolve(d2x, s, 0.63, prec=30))
    T = math.sqrt(-(P.l_H / P.g) * float(sp.diff(sp.sin(theta), s, 2).subs(s, s_c)))
    return s, theta, s_c, T


def test_spec_rod_has_its_oscillation_centre_at_0_35_m():
    # l_H = ∫ l² dm / ∫ l dm about S, by quadrature over the uniform rod plus the tip mass
    L, lam = P.rod_length, P.rod_mass / P.rod_length
    second = quad(lambda l: lam * l**2, 0, L)[0] + P.tip_mass * L**2
    first = quad(lambda l: lam * l, 0, L)[0] + P.tip_mass * L
    assert model.oscillation_centre(P) == pytest.approx(second / first, rel=1e-12)
    assert P.l_H == pytest.approx(0.350, abs=5e-4)


def test_point_pendulum_equation_matches_a_sympy_lagrangian():
    """Point mass at distance l from a pivot S(t) with prescribed acceleration, in the
    angles (a, b): u = (sin a cos b, sin b, −cos a cos b); Euler–Lagrange equations."""
    t, l, g = sp.symbols("t l g", positive=True)
    a, b = sp.Function("a")(t), sp.Function("b")(t)
    Sx, Sy, Sz = (sp.Function(n)(t) for n in ("Sx", "Sy", "Sz"))
    u = sp.Matrix([sp.sin(a) * sp.cos(b), sp.sin(b), -sp.cos(a) * sp.cos(b)])
    X = sp.Matrix([Sx, Sy, Sz]) + l * u
    V = X.diff(t)
    lagrangian = (V.dot(V)) / 2 - g * X[2]
    eqs = [sp.diff(lagrangian.diff(q.diff(t)), t) - lagrangian.diff(q) for q in (a, b)]
    acc = sp.solve(eqs, [a.diff(t, 2), b.diff(t, 2)])
    u_dd = u.diff(t, 2).subs(acc)
    symbols = sp.symbols("a b ad bd ax ay az")
    replace = {a.diff(t): symbols[2], b.diff(t): symbols[3], Sx.diff(t, 2): symbols[4], Sy.diff(t, 2): symbols[5],
               Sz.diff(t, 2): symbols[6]}
    u_dd = u_dd.subs(replace).subs({a: symbols[0], b: symbols[1]})
    u_d = u.diff(t).subs(replace).subs({a: symbols[0], b: symbols[1]})
    u_s = u.subs({a: symbols[0], b: symbols[1]})
    f = sp.lambdify([*symbols, l, g], [u_s, u_d, u_dd])
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(size=7) * np.array([1.0, 0.5, 3.0, 3.0, 10.0, 10.0, 10.0])
        u_v, ud_v, udd_v = (np.array(v, dtype=float).ravel() for v in f(*x, P.l_H, P.g))
        mine = model.point_pendulum_acceleration(u_v, ud_v, x[4:7], P.l_H, P.g)
        np.testing.assert_allclose(mine, udd_v, rtol=1e-10, atol=1e-10)


def test_degree_nine_theta_is_the_unique_polynomial_of_the_boundary_conditions(symbolic_path):
    s, theta, _, _ = symbolic_path
    mine = model.swing_polynomial()
    xs = np.linspace(0, 1, 11)
    np.testing.assert_allclose(mine(xs), [float(theta.subs(s, x)) for x in xs], atol=1e-12)
    assert mine.degree() == 9
    np.testing.assert_allclose(mine(1 - xs), -mine(xs), atol=1e-12)  # θ(1 − s) = −θ(s): symmetric about ½


def test_reference_reproduces_paper_crossing_and_duration(reference, symbolic_path):
    _, _, s_c, T = symbolic_path
    assert reference.s_c == pytest.approx(s_c, rel=1e-12)
    assert reference.T == pytest.approx(T, rel=1e-12)
    # the paper's printed values (three digits): s_c ≈ 0.630, T ≈ 1.238 s
    assert round(reference.s_c, 3) == 0.630
    assert round(reference.T, 3) == 1.238


def test_reference_direction_is_smooth_through_the_singularity(reference, symbolic_path):
    s, theta, s_c, T = symbolic_path
    t_c = reference.t_c
    # the limit direction of the paper: u_c ∝ (f_x⁽³⁾(s_c), f_z⁽³⁾(s_c))
    fx3 = float(sp.diff(sp.cos(theta), s, 3).subs(s, s_c))
    fz3 = float(sp.diff(sp.sin(theta), s, 3).subs(s, s_c))
    u_c = np.array([fx3, 0.0, fz3]) / math.hypot(fx3, fz3)
    at = reference.evaluate(np.array([t_c]))
    np.testing.assert_allclose(at.u[0], u_c, atol=1e-10)
    # u^r, u̇^r, ü^r continuous across t_c: one-sided values 1 µs apart differ by O(1e-6)
    h = 1e-6
    pair = reference.evaluate(np.array([t_c - h, t_c + h]))
    for name, scale in (("u", 1.0), ("u_dot", 10.0), ("u_ddot", 100.0)):
        jump = np.abs(getattr(pair, name)[1] - getattr(pair, name)[0]).max()
        assert jump < 1e-4 * scale, name
    # away from t_c: u^r = sign(t − t_c)(V̇_H − g)/|V̇_H − g| from sympy's exact derivatives
    for t in (0.3 * T, t_c - 0.01, t_c + 0.01, 0.9 * T):
        d2 = np.array([float(sp.diff(sp.cos(theta), s, 2).subs(s, t / T)), float(sp.diff(sp.sin(theta), s, 2).subs(s, t / T))])
        f = P.l_H * d2 / T**2 + np.array([0.0, P.g])
        expected = np.sign(t - t_c) * f / np.linalg.norm(f)
        got = reference.evaluate(np.array([t])).u[0]
        np.testing.assert_allclose(got[[0, 2]], expected, atol=1e-9)


def test_reference_derivatives_match_finite_differences(reference):
    # central differences with h = 1e-5 s: truncation h²|x⁽⁴⁾|/6 ≲ 1e-6 for these signals
    t = np.linspace(0.01, reference.T - 0.01, 57)
    h = 1e-5
    plus, minus, mid = reference.evaluate(t + h), reference.evaluate(t - h), reference.evaluate(t)
    for x, dx in (("H", "V_H"), ("V_H", "A_H"), ("u", "u_dot"), ("u_dot", "u_ddot"), ("S", "V_S"), ("V_S", "A_S")):
        fd = (getattr(plus, x) - getattr(minus, x)) / (2 * h)
        np.testing.assert_allclose(fd, getattr(mid, dx), atol=1e-4 * (1 + np.abs(getattr(mid, dx)).max()), err_msg=dx)


def test_time_scaling_is_the_signed_arc_length_of_V_P(reference):
    t = np.linspace(-0.2, reference.T + 0.2, 801)
    ref = reference.evaluate(t)
    f = ref.A_H - model.gravity_vector(P)                       # V̇_P = V̇_H − g
    np.testing.assert_allclose(f, ref.s_dot[:, None] * ref.u, atol=1e-9)   # V̇_P = ṡ_r u^r
    assert np.all(ref.s_dot[t < reference.t_c - 1e-3] < 0) and np.all(ref.s_dot[t > reference.t_c + 1e-3] > 0)
    np.testing.assert_allclose(ref.s_dot[[0, -1]], [-P.g, P.g])        # |ṡ_r| = g at rest


def test_flatness_map_recovers_direction_and_pivot_from_the_centre(reference):
    t = np.linspace(0.0, reference.T, 201)
    t = t[np.abs(t - reference.t_c) > 1e-3]
    ref = reference.evaluate(t)
    w_sign = -np.sign(ref.s_dot)[:, None]                        # −l_H w = ṡ_r on the reference
    np.testing.assert_allclose(model.direction_from_centre(ref.A_H, P.g, w_sign), ref.u, atol=1e-12)
    np.testing.assert_allclose(model.point_from_centre(ref.H, ref.u, P.l_H), ref.S, atol=1e-15)


def test_reference_starts_and_ends_at_rest_with_S_at_O_inside_the_arm_reach(reference):
    ref = reference.evaluate(np.array([0.0, reference.T]))
    for name in ("S", "V_S", "A_S", "V_H", "A_H", "u_dot"):
        np.testing.assert_allclose(getattr(ref, name), 0.0, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(ref.u, [[0, 0, -1], [0, 0, 1]], atol=1e-12)
    path = reference.evaluate(np.linspace(0, reference.T, 2001)).S
    reach = np.linalg.norm(path - model.shoulder_position(P), axis=1)
    assert 0.15 < reach.min() < 0.17 and 0.52 < reach.max() < 0.54   # docs/reference/two_k_pi.md: 0.16–0.53 m


def test_schedule_fall_is_the_time_reverse_of_the_rise():
    sched = model.ReferenceSchedule.for_task(P, "cycle", hold_time=1.0)
    T = sched.swing.T
    tau = np.linspace(0.0, T, 37)
    rise, fall = sched.evaluate(tau), sched.evaluate(T + 1.0 + (T - tau))
    for name, parity in (("H", 1), ("V_H", -1), ("A_H", 1), ("u", 1), ("u_dot", -1), ("S", 1), ("s_dot", 1)):
        np.testing.assert_allclose(getattr(fall, name), parity * getattr(rise, name), atol=1e-12, err_msg=name)


@pytest.mark.parametrize("task", ["swingup", "stabilize", "cycle"])
def test_reference_on_the_control_grid_is_its_evaluation_at_those_times(task):
    """``ReferenceSchedule.on_grid`` (the table the env and the controller look up) holds
    exactly what ``evaluate`` gives at t = k dt, one instant at a time, and cannot be
    written to by a user of the table."""
    schedule = model.ReferenceSchedule.for_task(P, task, 1.0)
    dt, n = 0.004, 1200
    grid = schedule.on_grid(dt, n)
    assert schedule.on_grid(dt, n) is grid
    for k in range(0, n, 37):
        point = schedule.evaluate(np.array([k * dt]))
        for name in model.ReferencePoint._fields:
            assert np.array_equal(getattr(grid, name)[k], getattr(point, name)[0]), (name, k)
    with pytest.raises(ValueError):
        grid.H[0, 0] = 1.0


@pytest.mark.parametrize("seed", range(3))
def test_arm_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    q = P.nominal_arm_angles + rng.uniform(-0.5, 0.5, 3)
    qd = rng.normal(size=3)
    h = 1e-6
    J = model.arm_jacobian(q, P)
    fd = np.column_stack([(model.arm_forward(q + h * e, P) - model.arm_forward(q - h * e, P)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(J, fd, atol=1e-8)
    Jdot = (model.arm_jacobian(q + h * qd, P) - model.arm_jacobian(q - h * qd, P)) / (2 * h)
    np.testing.assert_allclose(model.arm_jacobian_dot_qdot(q, qd, P), Jdot @ qd, atol=1e-7)
    V = rng.normal(size=3)
    np.testing.assert_allclose(J @ model.arm_inverse_velocity(q, V, P), V, atol=1e-12)
    S, V_S, J2, Jdqd = model.arm_kinematics(q, qd, P)
    np.testing.assert_allclose(S, model.arm_forward(q, P), atol=1e-15)
    np.testing.assert_allclose(V_S, J @ qd, atol=1e-14)
    np.testing.assert_allclose(J2, J, atol=1e-15)
    np.testing.assert_allclose(Jdqd, Jdot @ qd, atol=1e-7)


def test_arm_inverse_position_is_elbow_up_and_inverts_forward():
    rng = np.random.default_rng(3)
    for S in rng.uniform(-0.2, 0.2, (10, 3)):
        q = model.arm_inverse_position(S, P)
        assert q[2] < 0
        np.testing.assert_allclose(model.arm_forward(q, P), S, atol=1e-14)
    np.testing.assert_allclose(model.arm_forward(P.nominal_arm_angles, P), 0.0, atol=1e-15)


def test_cardan_map_round_trips_and_its_rate_matches_finite_differences():
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(10):
        q = P.nominal_arm_angles + rng.uniform(-0.4, 0.4, 3)
        alpha, beta = rng.uniform(-3, 3), rng.uniform(-1.2, 1.2)
        u = model.cardan_direction(q, alpha, beta, P)
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
        a2, b2 = model.cardan_angles(q, u, P)
        np.testing.assert_allclose(model.cardan_direction(q, a2, b2, P), u, atol=1e-14)
        qd, ad, bd = rng.normal(size=3), rng.normal(), rng.normal()
        _, ud = model.cardan_direction_rate(q, qd, alpha, beta, ad, bd, P)
        fd = (model.cardan_direction(q + h * qd, alpha + h * ad, beta + h * bd, P)
              - model.cardan_direction(q - h * qd, alpha - h * ad, beta - h * bd, P)) / (2 * h)
        np.testing.assert_allclose(ud, fd, atol=1e-8)
    # at the nominal pose the zero angles hang, α = π stands upright
    q0 = P.nominal_arm_angles
    np.testing.assert_allclose(model.cardan_direction(q0, 0.0, 0.0, P), [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(model.cardan_direction(q0, math.pi, 0.0, P), [0, 0, 1], atol=1e-15)
