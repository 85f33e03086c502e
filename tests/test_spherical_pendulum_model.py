"""``models.spherical_pendulum`` against an independent sympy derivation of the Lagrangian
from the bob position (not from the printed L of docs/reference/spherical_pendulum.md), and energy conservation."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from uact_gym.models import spherical_pendulum as spm


@pytest.fixture(scope="module")
def symbolic():
    """M(q), h(q, q̇) from T − V with the bob at (x₁ + l s₁c₂, x₂ + l s₂, l c₁c₂) and an
    optional spherical bob inertia I_b (rotational energy ½ I_b |ω|², ω of R_y(ε₁)R_x(−ε₂))."""
    t = sp.symbols("t")
    M, m, l, g, Ib = sp.symbols("M m l g I_b", positive=True)
    q = [sp.Function(n)(t) for n in ("x1", "x2", "e1", "e2")]
    x1, x2, e1, e2 = q
    bob = sp.Matrix([x1 + l * sp.sin(e1) * sp.cos(e2), x2 + l * sp.sin(e2), l * sp.cos(e1) * sp.cos(e2)])
    v = bob.diff(t)

    def rot_y(a):
        return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])

    def rot_x(a):
        return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])

    R = rot_y(e1) * rot_x(-e2)
    assert sp.simplify(R * sp.Matrix([0, 0, 1]) * l - (bob - sp.Matrix([x1, x2, 0]))) == sp.zeros(3, 1)
    omega_hat = sp.simplify(R.diff(t) * R.T)  # spatial angular velocity, skew matrix
    omega = sp.Matrix([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
    T = (sp.Rational(1, 2) * M * (x1.diff(t) ** 2 + x2.diff(t) ** 2) + sp.Rational(1, 2) * m * (v.T * v)[0]
         + sp.Rational(1, 2) * Ib * (omega.T * omega)[0])
    L = T - m * g * bob[2]
    eqs = [sp.diff(L.diff(c.diff(t)), t) - L.diff(c) for c in q]
    acc = [c.diff(t, 2) for c in q]
    mass = sp.Matrix([[sp.expand(e).coeff(a) for a in acc] for e in eqs])
    bias = sp.Matrix([sp.expand(e).subs({a: 0 for a in acc}) for e in eqs])
    Q, QD = sp.symbols("q0:4"), sp.symbols("qd0:4")
    subs_d = {c.diff(t): s for c, s in zip(q, QD)}
    subs_q = {c: s for c, s in zip(q, Q)}
    mass, bias = mass.subs(subs_d).subs(subs_q), bias.subs(subs_d).subs(subs_q)
    args = (M, m, l, g, Ib, *Q, *QD)
    return sp.lambdify(args, mass), sp.lambdify(args, bias)


@pytest.mark.parametrize("params,bob_inertia", [(spm.Params(), 0.0), (spm.Params(M=2.0, m=0.3, l=1.4, g=9.7), 0.002)])
def test_mass_matrix_and_bias_match_sympy_lagrangian(symbolic, params, bob_inertia):
    """M and h to 1e-12 at random states, including the spherical-bob inertia option."""
    mass_fn, bias_fn = symbolic
    system = spm.SphericalPendulumOnPuck(params, bob_inertia=bob_inertia)
    rng = np.random.default_rng(1)
    for _ in range(6):
        q, qd = rng.uniform(-1.2, 1.2, 4), rng.uniform(-2, 2, 4)
        args = (params.M, params.m, params.l, params.g, bob_inertia, *q, *qd)
        np.testing.assert_allclose(system.mass_matrix(q), np.array(mass_fn(*args), float), atol=1e-12)
        np.testing.assert_allclose(system.bias(q, qd), np.array(bias_fn(*args), float).ravel(), atol=1e-12)


def test_unforced_motion_conserves_energy():
    """u = 0: energy constant to 1e-9 over 3 s of a swing that leaves the plane."""
    system = spm.SphericalPendulumOnPuck(spm.Params(M=1.5))
    s0 = np.array([0.0, 0.1, 0.4, -0.3, 0.2, -0.1, 0.5, 0.8])
    sol = solve_ivp(system.rhs, (0, 3), s0, args=(np.zeros(2),), rtol=1e-11, atol=1e-12, dense_output=True)
    energies = [system.energy(sol.sol(t)) for t in np.linspace(0, 3, 31)]
    assert np.ptp(energies) < 1e-9 * max(1.0, abs(energies[0]))
