"""The unicycle model against an independent Lagrangian derivation (sympy)."""

import numpy as np
import pytest
import sympy as sp

from uact_gym.models import unicycle as model


@pytest.fixture(scope="module")
def lagrangian_accelerations():
    """θ̈, φ̈ from Lagrange's equations of the wheel + body, derived from positions (not from
    the kinetic energy in docs/reference/unicycle.md), with friction entering as generalized forces."""
    t = sp.symbols("t")
    M, m, r, l, I_M, I_m, g, T, D_th, D_ph = sp.symbols("M m r l I_M I_m g T D_th D_ph")
    th, ph = sp.Function("theta")(t), sp.Function("phi")(t)
    x_wheel = r * ph  # rolling without slip
    body = sp.Matrix([x_wheel + l * sp.sin(th), r + l * sp.cos(th)])
    wheel = sp.Matrix([x_wheel, r])
    v_body, v_wheel = body.diff(t), wheel.diff(t)
    kinetic = (M * v_body.dot(v_body) + m * v_wheel.dot(v_wheel) + I_M * th.diff(t) ** 2 + I_m * ph.diff(t) ** 2) / 2
    potential = M * g * body[1] + m * g * wheel[1]
    L = kinetic - potential
    # generalized forces: motor torque +T on θ, −T on φ; frictions subtracted
    Q = {th: T - D_th, ph: -T - D_ph}
    eqs = [sp.diff(L.diff(q.diff(t)), t) - L.diff(q) - Q[q] for q in (th, ph)]
    a_th, a_ph = sp.symbols("a_th a_ph")
    w_th, w_ph = sp.symbols("w_th w_ph")
    q_th, q_ph = sp.symbols("q_th q_ph")
    subs = {th.diff(t, 2): a_th, ph.diff(t, 2): a_ph}
    eqs = [e.subs(subs).subs({th.diff(t): w_th, ph.diff(t): w_ph}).subs({th: q_th, ph: q_ph}) for e in eqs]
    solution = sp.solve(eqs, [a_th, a_ph], dict=True)[0]
    args = (q_th, w_th, w_ph, T, D_th, D_ph, M, m, r, l, I_M, I_m, g)
    return sp.lambdify(args, [solution[a_th], solution[a_ph]], "numpy")


@pytest.mark.parametrize("bearing_reaction", [False, True])
def test_model_accelerations_match_lagrangian_derivation(lagrangian_accelerations, bearing_reaction):
    rng = np.random.default_rng(1)
    p = model.Params(bearing_reaction=bearing_reaction)
    for _ in range(50):
        state = np.array([rng.uniform(-1, 1), rng.uniform(-5, 5), rng.uniform(-2, 2), rng.uniform(-8, 8)])
        torque = rng.uniform(-150, 150)
        d_th, d_ph = model.friction_torques(p, state[2], state[3])
        expected = lagrangian_accelerations(state[0], state[2], state[3], torque, d_th, d_ph, p.M, p.m, p.r, p.l, p.I_M, p.I_m, p.g)
        np.testing.assert_allclose(model.accelerations(p, state, torque), expected, rtol=1e-10, atol=1e-10)


def power_of_flow(p, state, torque=0.0, h=1e-6):
    """dE/dt along the model's flow (central difference of ``model.energy``), W."""
    flow = model.rhs(0.0, state, p, torque)
    return (model.energy(p, state + h * flow) - model.energy(p, state - h * flow)) / (2 * h)


def test_bearing_reaction_is_internal():
    """With the reaction modelled, bearing friction is internal to the body/wheel pair: the
    power it takes from the system is its torque times the *relative* rate, μ_θw² + c_θ w sgn w
    with w = θ̇ − φ̇ (never negative), whatever the absolute rates. Without the reaction (the
    slides' model) it acts against θ̇ alone and can feed energy in when θ̇ and w differ in sign."""
    p = model.Params(bearing_reaction=True, mu_theta=1.7, c_theta=2.3, mu_phi=0.0, c_phi=0.0)
    rng = np.random.default_rng(4)
    for _ in range(20):
        state = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-6, 6)])
        w = state[2] - state[3]
        dissipated = p.mu_theta * w * w + p.c_theta * abs(w) * np.tanh(abs(w) / model.COULOMB_SMOOTHING)
        assert power_of_flow(p, state) == pytest.approx(-dissipated, rel=1e-6, abs=1e-8)
    slides = p.replace(bearing_reaction=False)
    opposed = np.array([0.1, 0.0, -0.4, -1.3])  # θ̇ < 0 < w
    assert power_of_flow(slides, opposed) > 0.1


def test_steady_lean_balances_friction_in_equations_of_motion():
    """At the friction-balance lean, rolling at constant speed with θ̇ = 0 needs no
    acceleration under the torque that (2) requires: a true equilibrium of (1)-(2)."""
    p = model.Params()
    speed = 5.0
    lean = model.steady_lean(p, speed)
    d_theta, d_phi = model.friction_torques(p, 0.0, speed)
    torque = -d_phi  # (2) with φ̈ = θ̈ = θ̇ = 0
    acc = model.accelerations(p, np.array([lean, 0.0, 0.0, speed]), torque)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)


def test_invalid_params_raise_naming_the_parameter():
    with pytest.raises(ValueError, match="'M'"):
        model.Params(M=-1.0)
    with pytest.raises(ValueError, match="'r'"):
        model.Params(r=float("nan"))
    with pytest.raises(ValueError, match="unknown parameter"):
        model.Params().replace(mass=3.0)
