"""UAct/DoublePendulum-v0: the model against sympy, pymunk against the model, and the
lecture's computed torque (vertical stabilization, out-of-phase sinusoid tracking)."""

import gymnasium as gym
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.envs.double_pendulum import DoublePendulumEnv
from uact_gym.evaluation.rollout import run_episode
from uact_gym.models import double_pendulum as model

UNEQUAL = model.Params(l1=1.3, l2=0.7, m1=2.0, m2=0.6, g=9.81)
ROUNDOFF = 1e-10


@pytest.fixture(scope="module")
def sympy_equations():
    """M and h from T − V by sympy (positions built from the base up)."""
    t1, t2 = q = sp.symbols("t1 t2")
    qd = sp.symbols("w1 w2")
    l1, l2, m1, m2, g = sp.symbols("l1 l2 m1 m2 g", positive=True)
    e = lambda a: sp.Matrix([-sp.sin(a), sp.cos(a)])  # noqa: E731
    r1, r2 = l1 / 2 * e(t1), l1 * e(t1) + l2 / 2 * e(t1 + t2)

    def dt(expr):
        return sum((sp.diff(expr, a) * b for a, b in zip(q, qd)), sp.S.Zero * expr)

    w = [qd[0], qd[0] + qd[1]]
    T = sum(m * (dt(r).T * dt(r))[0] / 2 + m * L**2 / 24 * wi**2 for m, L, r, wi in [(m1, l1, r1, w[0]), (m2, l2, r2, w[1])])
    V = g * (m1 * r1[1] + m2 * r2[1])
    M = sp.hessian(T, qd)
    dT = [sp.diff(T, v) for v in qd]
    h = sp.Matrix([dt(dT[k]) - sp.diff(T, q[k]) + sp.diff(V, q[k]) for k in range(2)])
    args = (q, qd, (l1, l2, m1, m2, g))
    return sp.lambdify(args, M, "numpy"), sp.lambdify(args, h, "numpy")


def test_model_matches_sympy_lagrangian(sympy_equations):
    M_sym, h_sym = sympy_equations
    p = UNEQUAL
    rng = np.random.default_rng(0)
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2)
        M, h = model.mass_matrix_and_bias(q, qd, p)
        args = (p.l1, p.l2, p.m1, p.m2, p.g)
        np.testing.assert_allclose(M, np.array(M_sym(q, qd, args), float), atol=ROUNDOFF)
        np.testing.assert_allclose(h, np.array(h_sym(q, qd, args), float).ravel(), atol=ROUNDOFF)


def test_upright_is_an_equilibrium_and_gravity_topples_it():
    M, h = model.mass_matrix_and_bias(np.zeros(2), np.zeros(2), UNEQUAL)
    assert np.all(h == 0.0)
    # tilted toward +θ₁ (to −y), gravity accelerates the fall further
    assert model.accelerations(np.array([0.05, 0.0]), np.zeros(2), np.zeros(2), UNEQUAL)[0] > 0.0


def test_pymunk_accelerations_match_model_at_random_states():
    dt = 1e-6  # one step: Δv/dt is q̈ up to O(dt) (measured 2e-6 relative)
    rng = np.random.default_rng(1)
    for _ in range(8):
        env = DoublePendulumEnv(**UNEQUAL.as_dict())
        state = np.concatenate([rng.uniform(-1.2, 1.2, 2), rng.uniform(-4, 4, 2)])
        tau = rng.uniform(-30, 30, 2)
        env.reset(seed=0, options={"state": state})
        for joint in env._joints:
            joint.error_bias = 1.0  # no position correction: the dynamics alone
        env._apply_forces(env._hold(tau))
        env.space.step(dt)
        measured = (env.get_state()[2:] - state[2:]) / dt
        expected = model.accelerations(state[:2], state[2:], tau, env.params)
        np.testing.assert_allclose(measured, expected, atol=1e-4 * np.abs(expected).max())


def test_open_loop_rollout_matches_solve_ivp():
    env = DoublePendulumEnv(fall_angle=np.pi, **UNEQUAL.as_dict())
    start = np.array([0.3, -0.4, 0.5, -1.0])
    tau = np.array([3.0, -1.0])
    env.reset(seed=0, options={"state": start})
    states = [env.get_state()]
    for _ in range(50):
        env.step(tau)
        states.append(env.get_state())
    times = np.arange(51) * env.control_period
    sol = solve_ivp(model.rhs(env.params, lambda t, x: tau), (0, times[-1]), start, t_eval=times, rtol=1e-10, atol=1e-10)
    # first-order semi-implicit Euler at 1 ms over a 0.5 s fall (measured 1.6 and 6.9 mrad,
    # 1.3 and 1.9 mrad/s); bounds about 1.5x that
    error = np.abs(np.array(states) - sol.y.T).max(axis=0)
    assert np.all(error < [3e-3, 1e-2, 3e-3, 3e-3]), error


def passive_energies(substeps):
    env = DoublePendulumEnv(fall_angle=np.pi, episode_time=3.0, substeps=substeps)
    env.reset(seed=0, options={"state": np.array([0.5, -0.5, 0.0, 0.0])})
    energies = [env.system_energy()]
    for _ in range(300):  # 3 s of a chaotic fall and swing (link 2 whirls through 26 rad)
        env.step(np.zeros(2))
        energies.append(env.system_energy())
    return np.array(energies)


def test_pymunk_conserves_energy_when_passive():
    coarse, fine = passive_energies(10), passive_energies(20)
    # symplectic Euler: a bounded energy error of O(dt), no drift; measured peak-to-peak
    # 0.43 % of the 17.8 J at 1 ms and half that at 0.5 ms (a missing or extra torque
    # would change the energy by joules and not shrink with the step)
    assert np.ptp(coarse) < 0.01 * abs(coarse[0])
    assert np.ptp(fine) < 0.6 * np.ptp(coarse)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reference_stabilizes_the_upright(seed):
    env = gym.make("UAct/DoublePendulum-v0", episode_time=1.0)
    episode = run_episode(env, baselines.make(env), seed=seed)
    errors = episode.metrics["tracking_error"]
    assert episode.failure is None
    # critically damped at ω = 20 rad/s: after 0.5 s the error is e⁻¹⁰·11 ≈ 5e-4 of the start
    assert errors[episode.times >= 0.5].max() < 1e-3 * max(errors[0], 1e-3)
    assert episode.peak_effort.max() < env.unwrapped.max_torque


def test_reference_tracks_out_of_phase_sinusoids():
    env = gym.make("UAct/DoublePendulum-v0", task="track", episode_time=3.0)
    episode = run_episode(env, baselines.make(env), seed=0)
    errors = episode.metrics["tracking_error"]
    assert episode.failure is None
    # steady error: the 10 ms zero-order hold on a reference accelerating at A Ω² ≈ 5 rad/s²
    # (measured 1.3 mrad)
    assert errors[episode.times >= 0.5].max() < 5e-3
    theta1, theta2 = episode.state("theta1"), episode.state("theta2")
    late = episode.times >= 0.5
    assert np.corrcoef(theta1[late], theta2[late])[0, 1] < -0.99  # out of phase
