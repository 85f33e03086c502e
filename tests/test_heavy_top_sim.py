"""MuJoCo's heavy top (uact_gym.envs.heavy_top) against the model's equations and the
conservation laws, and the env's task conventions."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.envs.heavy_top import HeavyTopEnv
from uact_gym.models import heavy_top as model

#: physical parameters away from the symmetric defaults, rotors off the centre of mass,
#: so that every aggregate and every term of the equations is exercised
ASYMMETRIC = dict(lambda1=0.021, lambda2=0.019, I3bar=0.011, J1=0.0021, J2=0.0018, rotor_mass=0.12,
                  rotor_height=0.07, rotor_transverse_ratio=0.6)


def _random_state(rng):
    q = rng.normal(size=4)
    return np.concatenate([q / np.linalg.norm(q), rng.normal(size=3) * 3.0, rng.uniform(-3, 3, 2),
                           rng.normal(size=2) * 20.0])


def _split(state):
    return state[model.OMEGA], model.gamma_from_quaternion(state[model.QUAT]), state[model.ROTOR_RATE]


@pytest.fixture()
def env():
    e = HeavyTopEnv(**ASYMMETRIC)
    e.reset(seed=0)
    return e


def test_mujoco_mass_matrix_holds_the_aggregate_inertias(env):
    p = env.params
    rng = np.random.default_rng(0)
    env.set_state(_random_state(rng))
    dense = np.zeros((env.model.nv, env.model.nv))
    mujoco.mj_fullM(env.model, env.data, dense)
    # dofs: ball (Ω₁, Ω₂, Ω₃), rotor 1, rotor 2 — the mass matrix of the reduced Lagrangian (eq. 10)
    expected = np.zeros((5, 5))
    expected[:3, :3] = np.diag([p.lambda1, p.lambda2, p.I3bar])
    expected[0, 3] = expected[3, 0] = expected[3, 3] = p.J1
    expected[1, 4] = expected[4, 1] = expected[4, 4] = p.J2
    np.testing.assert_allclose(dense, expected, rtol=1e-12, atol=1e-15)
    top = env.model.body("top").id
    assert env.model.body_subtreemass[top] == pytest.approx(p.M, rel=1e-14)
    # centre of mass at h along body axis 3, wherever the top points
    com_body = env.data.xmat[top].reshape(3, 3).T @ env.data.subtree_com[top]
    np.testing.assert_allclose(com_body, [0.0, 0.0, p.h], atol=1e-15)


def test_mujoco_accelerations_match_the_euler_poincare_equations(env):
    rng = np.random.default_rng(1)
    for _ in range(20):
        state = _random_state(rng)
        u = rng.uniform(-1.0, 1.0, 2)
        env.set_state(state)
        env.data.ctrl[:] = u
        mujoco.mj_forward(env.model, env.data)
        omega_dot, rotor_acc = model.accelerations(env.params, *_split(state), u)
        expected = np.concatenate([omega_dot, rotor_acc])
        # both are exact in double precision (measured ≈ 1e-15 relative): 1e-11 leaves room
        # for the 5×5 factorization, while any physics difference would be O(1)
        np.testing.assert_allclose(env.data.qacc, expected, rtol=0, atol=1e-11 * np.abs(expected).max())


def test_mujoco_energy_and_vertical_momentum_are_the_models(env):
    model_ = env.model
    model_.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    rng = np.random.default_rng(2)
    top = model_.body("top").id
    for _ in range(10):
        state = _random_state(rng)
        env.set_state(state)
        mujoco.mj_subtreeVel(model_, env.data)
        d = env.data
        # MuJoCo's angular momentum about the subtree centre, moved to the pivot
        H = d.subtree_angmom[top] + env.params.M * np.cross(d.subtree_com[top], d.subtree_linvel[top])
        assert model.vertical_momentum(env.params, *_split(state)) == pytest.approx(H[2], rel=1e-12, abs=1e-14)
        assert model.energy(env.params, *_split(state)) == pytest.approx(float(np.sum(d.energy)), rel=1e-12)


def test_open_loop_rollout_matches_solve_ivp(env):
    """0.5 s under piecewise-constant torques from a tilted spinning start with spinning rotors."""
    rng = np.random.default_rng(3)
    x = env.start_state(0.15, 0.4, 3.0)
    x[model.ROTOR_RATE] = (5.0, -3.0)
    env.set_state(x)
    for u in rng.uniform(-0.3, 0.3, (50, 2)):
        sol = solve_ivp(model.rhs, (0.0, env.control_period), x, args=(u, env.params), method="DOP853",
                        rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        env.step(u)
        # RK4 at 1 ms: local error ~ (Ω dt)⁵ ≈ 1e-13 per step, measured ≈ 1e-9 over 0.5 s on
        # rotor rates of ~10 rad/s; 1e-7 leaves margin and is still far below any model error
        np.testing.assert_allclose(env.get_state(), x, rtol=0, atol=1e-7)
    assert np.abs(x[model.OMEGA][:2]).max() > 0.1  # the torques did move the top


def test_uncontrolled_mujoco_conserves_vertical_momentum_casimir_and_energy(env):
    """3 s free motion: the top falls over and swings (tilt > 2 rad), rotors spinning."""
    x = env.start_state(0.15, 0.4, 3.0)
    x[model.ROTOR_RATE] = (5.0, -3.0)
    obs, info = env.reset(options={"state": x})
    top = env.model.body("top").id
    piG, energy, gamma_norm, tilts = [], [], [], []
    for _ in range(int(3.0 / env.control_period)):
        obs, *_ = env.step(np.zeros(2))
        state = env.get_state()
        piG.append(model.vertical_momentum(env.params, *_split(state)))
        energy.append(model.energy(env.params, *_split(state)))
        # Γ read from MuJoCo's own body orientation, not through the model's quaternion formula
        gamma_mj = env.data.xmat[top].reshape(3, 3)[2]
        gamma_norm.append(np.linalg.norm(gamma_mj))
        np.testing.assert_allclose(obs[3:6], gamma_mj, atol=1e-6)  # float32 observation
        tilts.append(model.tilt_angle(gamma_mj))
    assert max(tilts) > 2.0
    # RK4 at 1 ms: measured drifts ≈ 1e-9 (Π·Γ, relative) and ≈ 2e-10 (energy, relative)
    assert np.ptp(piG) < 1e-8 * abs(piG[0])
    assert np.abs(np.array(gamma_norm) - 1.0).max() < 1e-12
    assert np.ptp(energy) < 1e-8 * abs(energy[0])


def test_upright_without_control_falls_and_terminates():
    env = HeavyTopEnv(tilt_range=(0.05, 0.05), spin_fraction=0.0)
    env.reset(seed=0)
    for _ in range(500):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        if terminated:
            break
    assert terminated and info["failure"] == "fell"
    assert info["metrics"]["tilt"] > env.fall_angle


def test_rotor_overspeed_terminates():
    env = HeavyTopEnv()
    env.reset(seed=0)
    for _ in range(100):
        _, _, terminated, _, info = env.step(env.action_space.high)
        if terminated:
            break
    assert terminated and info["failure"] == "rotor overspeed"
    assert info["metrics"]["rotor_speed"] > env.max_rotor_speed


def test_start_states_lie_in_the_documented_ranges():
    env = HeavyTopEnv(tilt_range=(0.1, 0.2), spin_fraction=0.4)
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        assert 0.1 <= info["metrics"]["tilt"] <= 0.2
        assert 0.0 <= obs[2] <= 0.4 * env.params.critical_spin + 1e-6
        assert np.all(obs[6:8] == 0.0) and np.all(obs[0:2] == 0.0)


def test_gymnasium_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make("UAct/HeavyTop-v0").unwrapped, skip_render_check=True)


def test_headless_render_gives_nonblank_frame_of_requested_size():
    env = gym.make("UAct/HeavyTop-v0", render_mode="rgb_array", render_size=(200, 150))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 200, 3) and frame.dtype == np.uint8
    # the top fills the centre of the frame: it differs from the frame's border
    centre = frame[50:100, 75:125].astype(float)
    assert frame.std() > 5.0 and np.abs(centre.mean(axis=(0, 1)) - frame[:10].mean(axis=(0, 1))).max() > 10.0
    env.close()
