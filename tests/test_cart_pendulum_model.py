"""``models.cart_pendulum`` against an independent sympy derivation of the Lagrangian, and
the physics the equations must keep (energy without force, independence of the systems)."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from uact_gym.models import cart_pendulum as cp


@pytest.fixture(scope="module")
def symbolic_single():
    """M(q), h(q, q̇) of one cart-pendulum from L = T − V with the bob at (x + l sin θ, l cos θ)."""
    t = sp.symbols("t")
    M, m, l, g = sp.symbols("M m l g", positive=True)
    x, th = sp.Function("x")(t), sp.Function("th")(t)
    bob = sp.Matrix([x + l * sp.sin(th), l * sp.cos(th)])
    v = bob.diff(t)
    L = sp.Rational(1, 2) * M * x.diff(t) ** 2 + sp.Rational(1, 2) * m * (v.T * v)[0] - m * g * bob[1]
    q = [x, th]
    eqs = [sp.diff(L.diff(c.diff(t)), t) - L.diff(c) for c in q]
    acc = [c.diff(t, 2) for c in q]
    mass = sp.Matrix([[sp.expand(e).coeff(a) for a in acc] for e in eqs])
    bias = sp.Matrix([sp.expand(e).subs({a: 0 for a in acc}) for e in eqs])
    X, TH, XD, THD = sp.symbols("X TH XD THD")
    subs = {x.diff(t): XD, th.diff(t): THD}
    mass = mass.subs(subs).subs({x: X, th: TH})
    bias = bias.subs(subs).subs({x: X, th: TH})
    args = (M, m, l, g, X, TH, XD, THD)
    return sp.lambdify(args, mass), sp.lambdify(args, bias)


@pytest.mark.parametrize("params", [cp.Params(), cp.Params(M=2.5, m=0.4, l=0.7, g=9.0)])
def test_mass_matrix_and_bias_match_sympy_lagrangian(symbolic_single, params):
    """Every 2×2 block (x_i, θ_i) of the N-array's M and h equals the sympy result to
    1e-12, and there is no coupling between systems (M and h are block diagonal)."""
    mass_fn, bias_fn = symbolic_single
    n = 3
    system = cp.CartPendulums(params, n)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, 2 * n), rng.uniform(-2, 2, 2 * n)
        M, h = system.mass_matrix(q), system.bias(q, qd)
        block = np.zeros_like(M)
        for i in range(n):
            idx = [i, n + i]
            args = (params.M, params.m, params.l, params.g, q[i], q[n + i], qd[i], qd[n + i])
            np.testing.assert_allclose(M[np.ix_(idx, idx)], np.array(mass_fn(*args), float), atol=1e-12)
            np.testing.assert_allclose(h[idx], np.array(bias_fn(*args), float).ravel(), atol=1e-12)
            block[np.ix_(idx, idx)] = 1.0
        assert np.all(M[block == 0] == 0)


def test_unforced_motion_conserves_energy():
    """u = 0: total energy constant to 1e-9 over 3 s of large swings (solve_ivp at rtol 1e-11)."""
    system = cp.CartPendulums(cp.Params(M=1.3, m=0.8, l=0.9), 2)
    s0 = np.array([0.1, -0.2, 0.5, -1.0, 0.3, 0.0, -0.4, 1.5])
    sol = solve_ivp(system.rhs, (0, 3), s0, args=(np.zeros(2),), rtol=1e-11, atol=1e-12, dense_output=True)
    energies = [system.energy(sol.sol(t)) for t in np.linspace(0, 3, 31)]
    assert np.ptp(energies) < 1e-9 * max(1.0, abs(energies[0]))


def test_force_on_one_cart_moves_only_its_own_system():
    """The systems share nothing: forcing cart 2 leaves systems 1 and 3 exactly at rest."""
    system = cp.CartPendulums(cp.Params(), 3)
    qdd = system.accelerations(np.zeros(6), np.zeros(6), np.array([0.0, 2.0, 0.0]))
    assert np.all(qdd[[0, 2, 3, 5]] == 0) and abs(qdd[1]) > 0 and abs(qdd[4]) > 0
