"""MuJoCo's 2kπ robot against ``uact_gym.models.two_k_pi``: kinematics, the pendulum as a
point pendulum of length l_H under the arm's motion (accelerations at random states and a
rollout with S prescribed), conservation of energy with the arm's weight balanced, and
the 66 ms speed loop of the velocity servos."""

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uact_gym.envs.two_k_pi import ROD_AXIAL_INERTIA, TwoKPiEnv
from uact_gym.models import two_k_pi as model

ARM, PEND = [0, 1, 2], [3, 4]


def random_state(env, rng):
    state = env.start_state()
    state[:3] += rng.uniform(-0.3, 0.3, 3)
    state[3] = rng.uniform(-math.pi, math.pi)
    state[4] = rng.uniform(-1.2, 1.2)
    state[5:] = rng.normal(size=5) * np.array([1.0, 1.0, 1.0, 4.0, 4.0])
    return state


def site_motion(env, name):
    """(position, velocity, acceleration − g) of a site, world frame (MuJoCo's cacc
    carries the −g offset of its world body)."""
    m, d = env.model, env.data
    sid = m.site(name).id
    vel, acc = np.zeros(6), np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel, 0)
    mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, acc, 0)
    return d.site(name).xpos.copy(), vel[3:].copy(), acc[3:].copy()


def pendulum_accelerations(env, qdd_arm):
    """MuJoCo's Cardan accelerations when the arm joints accelerate at ``qdd_arm``:
    M_pp q̈_p = qfrc_passive_p − qfrc_bias_p − M_pa q̈_a (no actuator acts on the pendulum)."""
    m, d = env.model, env.data
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    rhs = d.qfrc_passive[PEND] - d.qfrc_bias[PEND] - full[np.ix_(PEND, ARM)] @ qdd_arm
    return np.linalg.solve(full[np.ix_(PEND, PEND)], rhs), full


@pytest.fixture(scope="module")
def torque_env():
    env = TwoKPiEnv(actuation="torque", control_period=0.001)
    env.reset(seed=0)
    return env


def test_mujoco_kinematics_match_the_model(torque_env):
    env, p = torque_env, torque_env.params
    rng = np.random.default_rng(0)
    for _ in range(10):
        state = random_state(env, rng)
        env.set_state(state)
        S, V_S, _ = site_motion(env, "S")
        tip, V_tip, _ = site_motion(env, "tip")
        u, u_dot = env.pendulum_direction(state)
        np.testing.assert_allclose(S, model.arm_forward(state[:3], p), atol=1e-14)
        np.testing.assert_allclose(V_S, model.arm_jacobian(state[:3], p) @ state[5:8], atol=1e-13)
        np.testing.assert_allclose((tip - S) / p.rod_length, u, atol=1e-14)
        np.testing.assert_allclose((V_tip - V_S) / p.rod_length, u_dot, atol=1e-13)
        np.testing.assert_allclose(env.data.site("H").xpos, S + p.l_H * u, atol=1e-14)


def test_mujoco_pendulum_is_the_point_pendulum_of_length_l_H(torque_env):
    """At random states and random arm accelerations, MuJoCo's rod + tip mass on the Cardan
    joint has the ü of the point pendulum of length l_H driven by S's acceleration."""
    env, p = torque_env, torque_env.params
    m, d = env.model, env.data
    I_S = p.I_C + p.pendulum_mass * p.l_C**2
    # the only modelled difference is the rod's axial inertia (MuJoCo needs it > 0): a
    # relative perturbation ROD_AXIAL_INERTIA/I_S ≈ 1e-7 of accelerations of order 10–100
    tolerance = 100.0 * ROD_AXIAL_INERTIA / I_S * 100.0
    rng = np.random.default_rng(1)
    for _ in range(20):
        state = random_state(env, rng)
        env.set_state(state)
        qdd_arm = rng.normal(size=3) * 5.0
        qdd_pend, _ = pendulum_accelerations(env, qdd_arm)
        d.qacc[:] = np.concatenate([qdd_arm, qdd_pend])
        mujoco.mj_rnePostConstraint(m, d)
        _, _, acc_S = site_motion(env, "S")
        _, _, acc_tip = site_motion(env, "tip")
        u, u_dot = env.pendulum_direction(state)
        a_S = model.arm_jacobian(state[:3], p) @ qdd_arm + model.arm_jacobian_dot_qdot(state[:3], state[5:8], p)
        np.testing.assert_allclose(acc_S + model.gravity_vector(p), a_S, atol=1e-12)
        u_ddot_mujoco = (acc_tip - acc_S) / p.rod_length
        np.testing.assert_allclose(u_ddot_mujoco, model.point_pendulum_acceleration(u, u_dot, a_S, p.l_H, p.g),
                                   atol=tolerance)


def _prescribed_S(t):
    """S(t) − O: three incommensurate sinusoids (a few cm, ≈ 2 m/s² each), and derivatives."""
    amp = np.array([0.05, 0.04, 0.03])
    w = 2 * np.pi * np.array([0.8, 1.1, 1.3])
    return amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)


def test_mujoco_pendulum_follows_the_point_pendulum_under_a_prescribed_S_motion(torque_env):
    """Computed torques (from MuJoCo's own mass matrix) make the arm follow S(t); the
    pendulum's direction then follows solve_ivp of the point pendulum driven by S̈(t)."""
    env, p = torque_env, torque_env.params
    m, d = env.model, env.data
    duration, kp, kd = 2.0, 400.0, 40.0
    S0, V0, _ = _prescribed_S(0.0)
    q0 = model.arm_inverse_position(S0, p)
    qd0 = model.arm_inverse_velocity(q0, V0, p)
    alpha0, beta0 = 0.4, 0.3
    state = np.concatenate([q0, [alpha0, beta0], qd0, [0.0, 0.0]])
    env.set_state(state)
    u0, ud0 = env.pendulum_direction(state)
    times, us = [0.0], [u0]
    steps = int(round(duration / env.timestep))
    for k in range(steps):
        t = k * env.timestep
        S, V, A = _prescribed_S(t)
        q, qd = d.qpos[ARM].copy(), d.qvel[ARM].copy()
        q_ref = model.arm_inverse_position(S, p)
        qd_ref = model.arm_inverse_velocity(q_ref, V, p)
        qdd_ref = model.arm_inverse_velocity(q_ref, A - model.arm_jacobian_dot_qdot(q_ref, qd_ref, p), p)
        qdd = qdd_ref + kp * (q_ref - q) + kd * (qd_ref - qd)
        mujoco.mj_forward(m, d)
        qdd_pend, full = pendulum_accelerations(env, qdd)
        acc = np.concatenate([qdd, qdd_pend])
        d.ctrl[:] = (full @ acc + d.qfrc_bias - d.qfrc_passive)[ARM]
        mujoco.mj_step(m, d)
        times.append((k + 1) * env.timestep)
        us.append(env.pendulum_direction(env.get_state())[0])
    us = np.array(us)
    sol = solve_ivp(model.point_pendulum_rhs(lambda t: _prescribed_S(t)[2], p.l_H, p.g), (0.0, duration),
                    np.concatenate([u0, ud0]), t_eval=times, rtol=1e-10, atol=1e-12, method="DOP853")
    # the arm's tracking error (torques held over each 1 ms RK4 step, PD-corrected) is
    # ~1e-5 m; the pendulum, excited by ≈ 2 m/s², then agrees to ≈ 3e-4 in direction (measured)
    error = np.abs(us - sol.y[:3].T).max()
    swing = np.abs(us - u0).max()
    assert swing > 0.3          # the motion really swings the pendulum
    assert error < 1e-3


def test_energy_is_conserved_with_zero_torques_and_the_arm_weight_balanced(torque_env):
    """Torque actuation at zero torque: no damping, the arm's weight balanced by gravcomp,
    so ½ q̇ᵀMq̇ + m g z_C is constant (RK4, 1 ms: measured drift ≈ 1e-12 relative over 1 s)."""
    env, p = torque_env, torque_env.params
    m, d = env.model, env.data

    def energy():
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        z_C = d.xipos[m.body("pendulum").id][2]
        return 0.5 * d.qvel @ full @ d.qvel + p.pendulum_mass * p.g * z_C

    state = env.start_state(tilt_in_plane=1.0, tilt_out_of_plane=0.5)
    state[5:] = [0.2, -0.1, 0.15, 2.0, -1.5]
    env.reset(options={"state": state})
    e0 = energy()
    scale = abs(e0) + p.pendulum_mass * p.g * p.rod_length
    for _ in range(250):
        env.step(np.zeros(3))
        mujoco.mj_forward(m, d)
    assert abs(energy() - e0) < 1e-9 * scale


def test_velocity_servos_give_the_66_ms_speed_loop():
    """Step of the set-point on each joint from rest: the change in that joint's rate
    (minus the run without the step, so the pendulum's steady load cancels) reaches
    1 − e⁻¹ of its final value after ≈ speed_loop_time. ±10 %: the coupling to the other
    joints and the swinging pendulum shift it slightly."""
    step = 0.3
    for joint in range(3):
        rates = []
        for amplitude in (0.0, step):
            env = TwoKPiEnv(control_period=0.001, initial_tilt=0.0)
            env.reset(seed=0)
            action = np.zeros(3)
            action[joint] = amplitude
            rates.append([env.step(action)[4]["state"][5 + joint] for _ in range(300)])
        response = np.array(rates[1]) - np.array(rates[0])
        t = 0.001 * np.arange(1, 301)
        t63 = t[np.argmax(response >= (1 - math.exp(-1)) * response[-1])]
        assert response[-1] == pytest.approx(step, rel=0.05)
        assert t63 == pytest.approx(env.params.speed_loop_time, rel=0.10)


def test_non_finite_state_terminates_instead_of_resetting():
    env = TwoKPiEnv()
    env.reset(seed=0)
    env.set_state(np.full(10, np.nan))
    _, _, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["failure"] == "non-finite simulator state"


def _mujoco_speed_loop_gains(env):
    """K from MuJoCo's own mass matrix: its diagonal at the nominal pose with the pendulum
    hanging (armature included), over ``speed_loop_time``."""
    m = env.model
    d = mujoco.MjData(m)
    d.qpos[env._qpos] = np.concatenate([env.params.nominal_arm_angles, [0.0, 0.0]])
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return np.diag(full)[env._qvel[:3]] / env.params.speed_loop_time


def test_speed_loop_gains_of_the_params_are_mujocos_mass_matrix_diagonal():
    """``models.two_k_pi.speed_loop_gains(params)`` (the closed form the servos and the
    controller use) against MuJoCo's mj_fullM: equal to the last bit with the default Params
    (under either actuation), and within a few units in the last place for random robots
    (measured: ≤ 14 ulp over 300 random Params)."""
    for actuation in ("velocity", "torque"):
        env = TwoKPiEnv(actuation=actuation)
        env.reset(seed=0)
        np.testing.assert_array_equal(model.speed_loop_gains(env.params), _mujoco_speed_loop_gains(env))
        np.testing.assert_array_equal(env.speed_loop_gains, model.speed_loop_gains(env.params))
    rng = np.random.default_rng(0)
    for _ in range(20):
        L2, L3 = rng.uniform(0.2, 0.5, 2)
        params = dict(upper_arm_length=L2, forearm_length=L3, shoulder_offset=rng.uniform(abs(L2 - L3) + 0.02, L2 + L3 - 0.02),
                      rod_length=rng.uniform(0.2, 0.8), rod_mass=rng.uniform(0.01, 0.3), tip_mass=rng.uniform(0.0, 0.3),
                      base_mass=rng.uniform(0.5, 5.0), base_radius=rng.uniform(0.02, 0.1),
                      upper_arm_mass=rng.uniform(0.1, 2.0), forearm_mass=rng.uniform(0.1, 2.0),
                      drive_inertia=rng.uniform(0.0, 1.0), speed_loop_time=rng.uniform(0.01, 0.2))
        env = TwoKPiEnv(**params)
        env.reset(seed=0)
        np.testing.assert_allclose(model.speed_loop_gains(env.params), _mujoco_speed_loop_gains(env), rtol=1e-14, atol=0)
    # with no drive inertia the arm's own inertias are all there is: still MuJoCo's
    env = TwoKPiEnv(drive_inertia=0.0)
    env.reset(seed=0)
    np.testing.assert_allclose(model.speed_loop_gains(env.params), _mujoco_speed_loop_gains(env), rtol=1e-14, atol=0)


def test_the_servo_gains_exist_before_any_simulator_is_built():
    env = TwoKPiEnv(speed_loop_time=0.1)
    assert env.model is None  # the constructor builds no simulator
    np.testing.assert_array_equal(env.speed_loop_gains, model.speed_loop_gains(model.Params(speed_loop_time=0.1)))
    env.reset(seed=0, options={"params": {"speed_loop_time": 0.05}})  # per episode: the episode's gains
    np.testing.assert_array_equal(env.speed_loop_gains, model.speed_loop_gains(model.Params(speed_loop_time=0.05)))
    np.testing.assert_array_equal(env.model.actuator_gainprm[:3, 0], env.speed_loop_gains)
