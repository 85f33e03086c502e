"""UAct/DoublePendulum-v0: the model against sympy, pymunk against the model, and the
lecture's computed torque (vertical stabilization, out-of-phase sinusoid tracking)."""

import gymnasium as gym
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.baselines.computed_torque import DoublePendulumController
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


# ---------------------------------------------------------------------- task and controller without an env
def test_the_former_task_name_is_the_current_task():
    with pytest.warns(DeprecationWarning, match="'stabilize'"):
        task = model.Task(name="stabilise")
    assert task == model.Task() and task.name == "stabilize"
    env = DoublePendulumEnv()
    with pytest.warns(DeprecationWarning):
        env.reset(seed=0, options={"task": "stabilise"})
    assert env.task.name == "stabilize"
    with pytest.raises(ValueError, match=r"\['task'\] change the observation space.*task='track'"):
        env.reset(seed=0, options={"task": "track"})  # the reference's bounds
    with pytest.raises(ValueError, match="parameter 'task' must be one of"):
        model.Task(name="stabilse")


def test_reference_is_the_tasks_for_env_and_controller():
    """Zero for the upright; for tracking, θ_d = A sin(Ω t + ψ), observed by the env."""
    task = model.Task(name="track", amplitude=(0.4, 0.3), frequency=2.0, phase=(0.2, 1.1))
    theta_d, theta_d_dot, theta_d_ddot = task.reference(0.7)
    np.testing.assert_allclose(theta_d, [0.4 * np.sin(1.6), 0.3 * np.sin(2.5)], rtol=1e-15)
    np.testing.assert_allclose(theta_d_ddot, -4.0 * theta_d, rtol=1e-15)
    assert all(np.all(r == 0.0) for r in model.Task().reference(0.7))
    env = DoublePendulumEnv(**{k: v for k, v in task.as_dict().items() if k != "name"}, task="track")
    env.reset(seed=0)
    for _ in range(70):
        obs, *_ = env.step(np.zeros(2))
    layout = env.observation_layout
    np.testing.assert_allclose(obs[layout.slice("reference_angles")], theta_d, rtol=1e-6)
    np.testing.assert_allclose(obs[layout.slice("reference_rates")], theta_d_dot, rtol=1e-6)


def test_controller_built_without_an_env_feeds_forward_the_reference_acceleration():
    """On the reference (zero error), computed torque is the feedforward τ = M θ̈_d + h: the
    model's accelerations under it are θ̈_d (built from Params, Task, ControlSpec)."""
    from uact_gym.baselines.computed_torque import make_double_pendulum_controller
    from uact_gym.models.interface import ControlSpec

    p, task = UNEQUAL, model.Task(name="track")
    layout = model.observation_layout(task)
    controller = make_double_pendulum_controller(p, task, ControlSpec(layout, -np.full(2, 150.0), np.full(2, 150.0), 0.01))
    t = 0.37
    theta_d, theta_d_dot, theta_d_ddot = task.reference(t)
    obs = np.zeros(layout.size)
    obs[layout.index("time")] = t
    obs[layout.slice("angles")], obs[layout.slice("rates")] = theta_d, theta_d_dot
    tau = controller.act(obs)
    np.testing.assert_allclose(model.accelerations(theta_d, theta_d_dot, tau, p), theta_d_ddot, atol=1e-9)


def test_controller_reads_the_observation_by_block_name():
    """A layout with the blocks in reverse order and the observation permuted to match:
    the same torques."""
    from uact_gym.baselines.computed_torque import DoublePendulumController
    from uact_gym.models.interface import ObservationLayout

    task = model.Task(name="track")
    layout = model.observation_layout(task)
    permuted = ObservationLayout(tuple(reversed(layout.blocks)))
    rng = np.random.default_rng(5)
    for _ in range(3):
        obs = rng.uniform(-0.5, 0.5, layout.size)
        obs[layout.index("time")] = rng.uniform(0.0, 2.0)
        swapped = np.concatenate([obs[layout.slice(name)] for name in permuted.names])
        action = DoublePendulumController(UNEQUAL, task).act(obs)
        np.testing.assert_array_equal(DoublePendulumController(UNEQUAL, task, layout=permuted).act(swapped), action)


def test_observation_space_is_the_layouts():
    """``stabilize``: the reference entries are constant zeros, so left unbounded; ``track``:
    bounded by |A| and |A Ω|; the clock from 0."""
    track = DoublePendulumEnv(task="track", amplitude=(0.4, -0.3), frequency=2.0)
    low, high = track.observation_space.low, track.observation_space.high
    np.testing.assert_array_equal(high[5:9], np.float32([0.4, 0.3, 0.8, 0.6]))
    np.testing.assert_array_equal(low[5:9], -high[5:9])
    assert low[0] == 0.0 and np.isinf(high[0])
    stabilize = DoublePendulumEnv().observation_space
    assert np.all(np.isinf(stabilize.low[5:9])) and np.all(np.isinf(stabilize.high[5:9]))


# ---------------------------------------------------------------------- v1: success held
def held_episode(env, controller, seed):
    """``(final info, largest angle error over the last 1 s)`` of ``controller`` on ``env``."""
    obs, info = env.reset(seed=seed)
    errors, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(controller.predict(obs, episode_start=not errors)[0])
        errors.append((info["time"], info["metrics"]["tracking_error"]))
        done = terminated or truncated
    end = info["time"]
    return info, max(e for t, e in errors if t >= end - 1.0 - 1e-9)


@pytest.mark.parametrize("task", ["stabilize", "track"])
def test_v1_counts_the_pendulum_kept_on_task_under_action_noise_where_v0_does_not(task):
    # 5 % action noise shakes the elbow by a few tenths of a radian: v0's 0.01 rad at the last
    # step fails the reference on every one of these seeds, v1's 0.25 rad held for 1 s never
    from uact_gym.wrappers import ActionNoise

    for version in (0, 1):
        env = ActionNoise(gym.make(f"UAct/DoublePendulum-v{version}", task=task), 0.05)
        controller = baselines.make(env)
        for seed in range(3):
            info, worst = held_episode(env, controller, seed)
            assert "failure" not in info and 0.01 < worst < 0.25, (version, seed, worst)
            assert info["is_success"] == (version == 1), (version, seed)
            if version == 1:
                assert info["metrics"]["held_time"] >= 1.0


def test_v1_track_is_not_won_by_balancing_alone():
    # the stabilizer keeps the pendulum up but leaves the sinusoids' full amplitude (0.5 rad)
    env = gym.make("UAct/DoublePendulum-v1", task="track")
    base = env.unwrapped
    balancer = DoublePendulumController(
        base.params, model.Task(name="stabilize"), layout=base.observation_layout)
    info, worst = held_episode(env, balancer, seed=0)
    assert "failure" not in info and worst > 0.4
    assert not info["is_success"] and info["metrics"]["held_time"] < 1.0


def test_v1_tolerance_is_a_checked_task_setting():
    assert model.Task().success_error == 0.01  # v0's: both errors below 0.01 rad at the step
    assert gym.make("UAct/DoublePendulum-v1").unwrapped.task.success_error == 0.25
    for bad in (0.0, -0.1, 2.0):  # not in (0, fall_angle]
        with pytest.raises(ValueError, match="success_error"):
            model.Task(success_error=bad)
