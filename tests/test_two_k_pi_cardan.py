"""The pendulum's Cardan joint at gimbal lock (β = ±π/2) and the opt-in failure at its range.

At β = ±π/2 the rod lies along the α hinge's axis, so the inertia about that axis is the rod's
own axial inertia alone: the simulation's mass matrix is near-singular there, which learners
reached on 2kPi-v1 (docs/learning.md, "What the critics diverge on")."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import uact_gym  # noqa: F401
from uact_gym import baselines
from uact_gym.models import two_k_pi as model

RANGE_80 = math.radians(80.0)


def _inertia_about_alpha(env, beta: float) -> float:
    """MuJoCo's mass-matrix entry of the α hinge (kg·m²) with the arm at its start, at rest."""
    base = env.unwrapped
    state = base.get_state().copy()
    state[4], state[5:] = beta, 0.0
    base.set_state(state)
    M = np.zeros((base.model.nv, base.model.nv))
    mujoco.mj_fullM(base.model, base.data, M)
    return M[3, 3]


@pytest.mark.parametrize("degrees", [0.0, 30.0, 60.0, 80.0, 89.0, 90.0])
def test_the_inertia_about_the_alpha_axis_is_the_rigid_body_formula_and_vanishes_at_lock(degrees):
    # a body with inertia J_t (transverse, about S: I_C + m l_C²) and J_a (axial) turned by β
    # about the β axis has J_t cos²β + J_a sin²β about the α axis, perpendicular to it
    env = gym.make("UAct/2kPi-v1")
    env.reset(seed=0)
    p = env.unwrapped.params
    beta = math.radians(degrees)
    transverse = p.I_C + p.pendulum_mass * p.l_C ** 2
    expected = transverse * math.cos(beta) ** 2 + model.ROD_AXIAL_INERTIA * math.sin(beta) ** 2
    assert _inertia_about_alpha(env, beta) == pytest.approx(expected, rel=1e-6, abs=1e-15)
    if degrees == 90.0:  # gimbal lock: seven orders of magnitude below the upright value
        assert _inertia_about_alpha(env, beta) < 1e-7 * transverse


def _start_beyond(env, beta: float, beta_rate: float):
    env.reset(seed=0)
    base = env.unwrapped
    state = base.get_state().copy()
    state[4], state[9] = beta, beta_rate
    base.set_state(state)


def test_the_cardan_range_ends_the_episode_before_the_joint_reaches_its_lock():
    env = gym.make("UAct/2kPi-v1", cardan_range=RANGE_80)
    _start_beyond(env, math.radians(79.0), 10.0)  # 1° short of the range, 10 rad/s toward it
    obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    assert terminated and info["failure"] == "pendulum joint at its range"
    assert abs(info["state"][4]) >= RANGE_80
    assert np.all(np.abs(obs[3:6]) < 50.0)  # an ordinary state, not a blown-up one


def test_without_a_range_the_same_step_goes_on():
    env = gym.make("UAct/2kPi-v1")
    _start_beyond(env, math.radians(79.0), 10.0)
    _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert not terminated and "failure" not in info and abs(info["state"][4]) >= RANGE_80


def _reference_episode(env_id):
    env = gym.make(env_id)
    controller = baselines.make(env)
    obs, info = env.reset(seed=0)
    total, largest = 0.0, 0.0
    for _ in range(2000):
        action, _ = controller.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        largest = max(largest, abs(info["state"][4]))
        if terminated or truncated:
            break
    return env, total, largest, truncated, info


def test_v2_registers_the_range_and_the_reference_swing_up_never_comes_near_it():
    env, total, largest, truncated, info = _reference_episode("UAct/2kPi-v2")
    assert env.unwrapped.task.cardan_range == pytest.approx(RANGE_80)
    assert truncated and "failure" not in info and info["is_success"]
    assert largest < math.radians(5.0)  # measured: 0.53° on this seed
    _, total_v1, _, _, _ = _reference_episode("UAct/2kPi-v1")
    assert total == total_v1  # the same episode: v2 differs from v1 only where |β| reaches 80°


def test_v2_ends_where_v1_goes_on():
    env = gym.make("UAct/2kPi-v2")
    _start_beyond(env, math.radians(79.0), 10.0)
    _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert terminated and info["failure"] == "pendulum joint at its range"
