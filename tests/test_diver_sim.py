"""pymunk's diver (UAct/Diver-v0) against the model: accelerations, open-loop rollouts,
angular momentum about the centre of mass, and the ballistic centre of mass."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uact_gym.envs.diver import DiverEnv
from uact_gym.models import diver as model

#: unequal links so that the scene's construction (anchors, moments) is really tested
UNEQUAL = dict(L1=0.85, L2=0.55, L3=0.7, m1=28.0, m2=33.0, m3=9.0)
#: a folded, spinning, translating start
START = np.array([0.2, -0.1, 0.3, 0.4, -0.6, 0.5, 5.0, 2.5, 1.0, -2.0])


def sinusoidal_torques(t):
    """Open-loop joint torques that fold and unfold the body hard (N·m)."""
    return np.array([120.0 * np.sin(7.0 * t), -90.0 * np.sin(5.0 * t + 1.0)])


#: stiffness (N·m/rad) and damping (N·m·s/rad) of a joint servo independent of the
#: reference controller, used to drive the shape through a bounded, brisk manoeuvre
SERVO_GAINS = (400.0, 40.0)


def servo_torques(t, state):
    """Joint torques (N·m) that drive φ toward (1.5 sin 5t, −1.2 sin 4t) rad."""
    target = np.array([1.5 * np.sin(5.0 * t), -1.2 * np.sin(4.0 * t)])
    stiffness, damping = SERVO_GAINS
    return -stiffness * (state[3:5] - target) - damping * state[8:10]


def fly(env, state, torques, steps):
    """Run ``steps`` control periods under ``torques(t, state)``; return states, H, CM, separation."""
    env.reset(seed=0, options={"state": state})
    states, momenta, centres, separations = [env.get_state()], [env.system_angular_momentum()], [env.system_centre_of_mass()[0]], [0.0]
    for k in range(steps):
        env.step(torques(k * env.control_period, states[-1]))
        states.append(env.get_state())
        momenta.append(env.system_angular_momentum())
        centres.append(env.system_centre_of_mass()[0])
        separations.append(env.joint_separation())
    return np.array(states), np.array(momenta), np.array(centres), np.array(separations)


def test_pymunk_accelerations_match_model_at_random_states():
    """One tiny pymunk step from an exact state: Δv/dt is the model's q̈ up to O(dt)."""
    dt = 1e-6  # measured error 3e-6 relative, falling linearly with dt (1e-4 gives 3e-4)
    rng = np.random.default_rng(0)
    for _ in range(8):
        env = DiverEnv(**UNEQUAL)
        q = rng.uniform([-1, -1, -np.pi, -2.5, -2.5], [1, 1, np.pi, 2.5, 2.5])
        qd = rng.uniform(-4, 4, size=5)
        tau = rng.uniform(-200, 200, size=2)
        env.reset(seed=0, options={"state": np.concatenate([q, qd])})
        for joint in env._joints:
            joint.error_bias = 1.0  # no position correction: measure the dynamics alone
        env._apply_forces(env._hold(tau))
        env.space.step(dt)
        measured = (env.get_state()[5:] - qd) / dt
        expected = model.accelerations(q, qd, tau, env.params)
        np.testing.assert_allclose(measured, expected, atol=1e-4 * np.abs(expected).max())


@pytest.fixture(scope="module")
def open_loop_runs():
    runs = {}
    for substeps in (10, 20):
        env = DiverEnv(substeps=substeps, **UNEQUAL)
        runs[substeps] = (env, fly(env, START, lambda t, x: sinusoidal_torques(t), steps=50))
    return runs


def test_open_loop_rollout_matches_solve_ivp_and_converges_first_order(open_loop_runs):
    env = open_loop_runs[10][0]
    period = env.control_period
    # the action is held over each control period (zero-order hold), as in the env
    held = lambda t, x: sinusoidal_torques(np.floor(t / period + 1e-9) * period)  # noqa: E731
    times = np.arange(51) * period
    sol = solve_ivp(model.rhs(env.params, held), (0, times[-1]), START, t_eval=times, rtol=1e-10, atol=1e-10,
                    max_step=period / 4)
    errors = {n: np.abs(run[1][0] - sol.y.T).max(axis=0) for n, run in open_loop_runs.items()}
    # pymunk's semi-implicit Euler is first order in its 1 ms step: after 0.5 s of hard
    # folding (light arms, 120 N·m) the measured errors are 0.6 mm, 3.4 mm (z: g t dt/2),
    # 20-42 mrad in the angles and 0.1-0.22 rad/s in the rates; the bounds are 1.5x those
    assert np.all(errors[10][:5] < [1e-3, 5e-3, 0.03, 0.045, 0.065]), errors[10]
    assert np.all(errors[10][5:] < [0.01, 0.02, 0.15, 0.21, 0.33]), errors[10]
    # ... and every error shrinks when the step is halved (a model error would not):
    # measured ratios 2.0 for positions, ~3 for rates
    assert np.all(errors[20] < 0.6 * errors[10]), errors[10] / errors[20]


@pytest.mark.parametrize("driven", [False, True], ids=["passive", "driven"])
def test_pymunk_conserves_angular_momentum_about_centre_of_mass(driven):
    env = DiverEnv(**UNEQUAL)
    torques = servo_torques if driven else (lambda t, x: np.zeros(2))
    _, momenta, _, separations = fly(env, START, torques, steps=150)
    # measured relative drift 1e-7 passive and 3e-6 driven (second order in the step: 7e-7
    # at 0.5 ms), the pivots staying within 8 µm under full position correction
    # (JOINT_ERROR_BIAS = 0); Chipmunk's default soft correction gives 0.7 % (reference run)
    tolerance = 2e-5
    assert np.abs(momenta - momenta[0]).max() < tolerance * abs(momenta[0])
    assert separations.max() < 5e-5  # m


def test_pymunk_centre_of_mass_is_ballistic_while_driven():
    env = DiverEnv(**UNEQUAL)
    states, _, centres, _ = fly(env, START, servo_torques, steps=150)
    p = env.params
    rc0 = model.centre_of_mass(START[:5], p)
    vc0 = model.centre_of_mass_velocity(START[:5], START[5:], p)
    t = np.arange(len(centres))[:, None] * env.control_period
    ballistic = rc0 + vc0 * t + 0.5 * np.array([0.0, -p.g]) * t**2
    # Chipmunk moves each body with the velocity of the previous step, so the positions run
    # g t dt/2 above the exact parabola (7 mm at 1.5 s, dt = 1 ms); the joint impulses are
    # internal and cannot move the centre of mass (1 µm allows for round-off only)
    dt = env.physics_dt
    np.testing.assert_allclose(centres[:, 0], ballistic[:, 0], atol=1e-6)
    np.testing.assert_allclose(centres[:, 1], ballistic[:, 1] + 0.5 * p.g * t[:, 0] * dt, atol=1e-6)


def test_links_do_not_collide_with_each_other():
    """Folded past the touch angle, the feet pass through the hands undisturbed."""
    env = DiverEnv()
    env.reset(seed=0, options={"state": np.array([0, 0, 0, 2.3, 2.3, 0, 0, 0, 0, 0])})
    states, momenta, _, _ = fly(env, np.array([0, 0, 0, 2.3, 2.3, 0, 0, 0, 0, 0]), lambda t, x: np.zeros(2), steps=20)
    # at rest in free fall nothing may start to move: a contact would push the links apart
    assert np.abs(states[:, [2, 3, 4, 7, 8, 9]] - states[0, [2, 3, 4, 7, 8, 9]]).max() < 1e-9


def test_joint_torques_act_on_their_own_joint_angle():
    """τ₁ > 0 from rest opens φ₁ (and not φ₃ first), the sign convention of the action."""
    env = DiverEnv()
    env.reset(seed=0, options={"state": np.zeros(10)})
    env.step(np.array([50.0, 0.0]))
    state = env.get_state()
    assert state[8] > 0.0
    expected = model.accelerations(np.zeros(5), np.zeros(5), np.array([50.0, 0.0]), env.params)
    assert np.sign(state[9]) == np.sign(expected[4])
