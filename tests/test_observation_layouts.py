"""Every env's observation, in every task variant, is the layout its docstring's
"Observation Space" table states: each entry is computed here from ``info["state"]``,
``info["time"]`` and the task's documented arguments (formulas written out from the
docstrings, the 2kπ pendulum direction from MuJoCo's own site positions and velocities),
never by calling the env's ``_observation``. Non-default, component-wise different task
arguments make a swapped or misplaced entry show. Checked at reset and over 12 steps of
small random actions."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)

STEPS = 12


def unicycle_command(env, t):
    """φ̇_d: ``wheel_speed_command`` (or the scenario's), replaced from each schedule time on."""
    command = {1: 0.0, 2: 0.0, 3: 5.0}.get(env.scenario, env.wheel_speed_command)
    for start, speed in env.speed_schedule or ():
        if t >= start - 1e-12:
            command = speed
    return command


def unicycle(env, state, t):
    theta, _, theta_dot, phi_dot = state
    return [theta, theta_dot, phi_dot, unicycle_command(env, t)]


def double_pendulum(env, state, t):
    if env.task.name == "stabilize":
        ref, ref_dot = [0.0, 0.0], [0.0, 0.0]
    else:  # θ_d = A sin(Ω t + ψ)
        A, w, psi = np.array(env.amplitude), env.frequency, np.array(env.phase)
        ref, ref_dot = A * np.sin(w * t + psi), A * w * np.cos(w * t + psi)
    return [t, *state, *ref, *ref_dot]


def diver(env, state, t):
    A, t_f = np.array(env.profile_amplitude), env.t_f
    ref = A * np.sin(math.pi * t / t_f) ** 2                               # φ_d = A sin²(π t / t_f)
    ref_dot = A * (math.pi / t_f) * np.sin(2 * math.pi * t / t_f)           # its derivative
    obs = [t, state[2], state[3], state[4], state[7], state[8], state[9], *ref, *ref_dot]
    return obs + [env.entry_angle] if env.task.name == "entry" else obs


def whole_state(env, state, t):
    return list(state)


def heavy_top(env, state, t):
    w, x, y, z = state[0:4]  # body -> world; Γ = Rᵀ k is the third row of R
    gamma = [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]
    return [*state[4:7], *gamma, *state[9:11]]


def two_k_pi(env, state, t):
    """u and u̇ from MuJoCo's sites S (the Cardan centre) and H (on the rod, l_H from S),
    with the simulator's forward kinematics at the state."""
    m = env.model
    d = mujoco.MjData(m)
    d.qpos[:] = env.data.qpos
    d.qvel[:] = env.data.qvel
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(state, np.concatenate([d.qpos[env._qpos], d.qvel[env._qvel]]), rtol=0, atol=0)
    S, H = d.site("S").xpos, d.site("H").xpos
    u = (H - S) / np.linalg.norm(H - S)
    velocity = {}
    for name in ("S", "H"):
        out = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, d.site(name).id, out, 0)
        velocity[name] = out[3:]
    u_dot = (velocity["H"] - velocity["S"]) / np.linalg.norm(H - S)
    return [*state[0:3], *state[5:8], *u, *u_dot, t]


CASES = [
    ("UAct/Unicycle-v0", {}, unicycle),
    ("UAct/Unicycle-v0", {"wheel_speed_command": 2.5}, unicycle),
    ("UAct/Unicycle-v0", {"speed_schedule": [(0.0, 1.0), (0.05, -2.0)]}, unicycle),
    ("UAct/Unicycle-v0", {"scenario": 1}, unicycle),
    ("UAct/Unicycle-v0", {"scenario": 2}, unicycle),
    ("UAct/Unicycle-v0", {"scenario": 3}, unicycle),
    ("UAct/DoublePendulum-v0", {}, double_pendulum),
    ("UAct/DoublePendulum-v0", {"task": "track"}, double_pendulum),
    ("UAct/DoublePendulum-v0", {"task": "track", "amplitude": (0.4, 0.3), "frequency": 2.0, "phase": (0.2, 1.1)},
     double_pendulum),
    ("UAct/Diver-v0", {}, diver),
    ("UAct/Diver-v0", {"profile_amplitude": (1.9, 1.6), "t_f": 1.2}, diver),
    ("UAct/Diver-v0", {"task": "entry", "entry_angle": 2.5, "profile_amplitude": (1.9, 1.6)}, diver),
    ("UAct/CartPendulumSync-v0", {}, whole_state),
    ("UAct/CartPendulumSync-v0", {"n_carts": 2}, whole_state),
    ("UAct/CartPendulumSync-v0", {"n_carts": 5}, whole_state),
    ("UAct/SphericalPendulum-v0", {}, whole_state),
    ("UAct/HeavyTop-v0", {}, heavy_top),
    ("UAct/2kPi-v0", {}, two_k_pi),
    ("UAct/2kPi-v0", {"task": "stabilize"}, two_k_pi),
    ("UAct/2kPi-v0", {"task": "cycle"}, two_k_pi),
    ("UAct/2kPi-v0", {"actuation": "torque", "initial_tilt": 0.3}, two_k_pi),
]


def test_every_env_and_task_is_covered():
    assert {case[0] for case in CASES} == set(uact_gym.ENV_IDS)
    tasks = {(env_id, kwargs.get("task")) for env_id, kwargs, _ in CASES}
    for env_id, module_tasks in [("UAct/DoublePendulum-v0", ("stabilize", "track")), ("UAct/Diver-v0", ("profile", "entry")),
                                 ("UAct/2kPi-v0", ("swingup", "stabilize", "cycle"))]:
        task = gym.make(env_id).unwrapped.task
        default = getattr(task, "name", task)  # a migrated system's Task names its variant
        assert {t or default for e, t in tasks if e == env_id} == set(module_tasks)
    scenarios = {kwargs.get("scenario") for env_id, kwargs, _ in CASES if env_id == "UAct/Unicycle-v0"}
    assert scenarios == {None, 1, 2, 3}


@pytest.mark.parametrize("env_id, kwargs, expected", CASES,
                         ids=[f"{e.split('/')[1]}-{'-'.join(f'{k}={v}' for k, v in kw.items()) or 'default'}"
                              for e, kw, _ in CASES])
def test_observation_is_the_documented_layout_of_the_state(env_id, kwargs, expected):
    env = gym.make(env_id, **kwargs).unwrapped
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=4)
    for step in range(STEPS + 1):
        want = np.array(expected(env, info["state"], info["time"]), dtype=np.float64)
        assert obs.shape == want.shape == env.observation_space.shape
        np.testing.assert_allclose(obs, want.astype(np.float32), rtol=2e-6, atol=2e-6, err_msg=f"step {step}")
        if step == STEPS:
            break
        action = 0.1 * env.action_space.high * rng.uniform(-1.0, 1.0, size=env.action_space.shape)
        obs, _, terminated, truncated, info = env.step(action.astype(np.float32))
        assert not terminated and "state" in info
