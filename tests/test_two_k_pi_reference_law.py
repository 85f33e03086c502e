"""The 2kπ controller's constants are the paper's, and the paper's reference is a fixed
point of the law (Lenoir, Martin, Rouchon, CDC 1998, §4–6; the 2kπ spec, ``docs/reference/two_k_pi.md``).

* Constants: s_c = 0.630, T = 1.238 s (printed, three digits); τ₁, τ₂, τ₃ = 150, 225, 675 ms
  at hover, i.e. 1.4715, 2.2073, 6.6218 in the time scale s_r (|ṡ_r| = g); the 66 ms speed
  loop; the robot's 4 ms measurement period as the default control period.
* Fixed point: on the exact reference state at t_k (S = S^r, V_S = V_S^r, u = u^r,
  u̇ = u̇^r, ζ = 1, ξ = V_H^r·u^r) every feedback term vanishes, so without feed-forward the
  speed set-point is the arm's own joint rate J⁻¹V_S^r: equal within 1e-12 (measured ≤ 7e-15). A controller reading
  its reference one step early or late sees the state of t_k against the reference of
  t_k±1 and fails this by orders of magnitude (checked below).
* Gains at hover, derived from the law (6)–(7) with u^r = k, ṡ_r = g, ζ = 1, ξ = 0: a
  horizontal velocity error δ of S gives V = δ (1 + l_H/(g τ₁τ₂)); a position error δ of S
  gives V = δ l_H/(g τ₁τ₂τ₃); an error δ of ζ decays at ζ̇ = −(1/τ₁ + 1/τ₂) δ.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.models import two_k_pi as model

TAU = (0.150, 0.225, 0.675)  # s, paper §6 (real time, at hover)
G = 9.81


def controller_for(task="swingup", **options):
    env = gym.make("UAct/2kPi-v0", task=task).unwrapped
    return env, baselines.make(env, feedforward=False, load_feedforward=False, **options)


def observation(params, t, S, V_S, u, u_dot):
    """The env's observation layout (float64: the law at machine precision)."""
    q = model.arm_inverse_position(S, params)
    q_dot = model.arm_inverse_velocity(q, V_S, params)
    return np.concatenate([q, q_dot, u, u_dot, [t]]), q, q_dot


def reference_at(env, k):
    ref = env.schedule.evaluate(np.array([k * env.control_period]))
    return {name: getattr(ref, name)[0] for name in ref._fields}


def set_point_on_reference(env, controller, k, state_step=None):
    """The set-point for the reference state of step ``state_step`` (default k) shown at
    time t_k, and that state's joint rate."""
    r = reference_at(env, k if state_step is None else state_step)
    obs, _, q_dot = observation(env.params, k * env.control_period, r["S"], r["V_S"], r["u"], r["u_dot"])
    controller.zeta, controller.xi = 1.0, float(r["V_H"] @ r["u"])
    return controller.act(obs), q_dot


def test_swing_timing_and_time_constants_are_the_papers():
    env, controller = controller_for()
    swing = env.schedule.swing
    assert round(swing.s_c, 3) == 0.630 and round(swing.T, 3) == 1.238
    assert swing.t_c == pytest.approx(swing.s_c * swing.T, rel=1e-15)
    assert env.params.l_H == pytest.approx(0.35, abs=5e-4)
    np.testing.assert_allclose(controller.tau_s, [1.4715, 2.2073, 6.6218], atol=5e-5)
    np.testing.assert_allclose(controller.tau_s, np.array(TAU) * G, rtol=1e-12)
    assert controller.eps == 0.066 == env.params.speed_loop_time
    assert env.control_period == 0.004 and controller.dt == env.control_period


@pytest.mark.parametrize("task", ["swingup", "cycle", "stabilize"])
def test_reference_is_a_fixed_point_of_the_law(task):
    env, controller = controller_for(task)
    steps = int(env.episode_time / env.control_period)
    checked = 0
    for k in range(0, steps, 7):
        set_point, q_dot = set_point_on_reference(env, controller, k)
        np.testing.assert_allclose(set_point, q_dot, rtol=0, atol=1e-12, err_msg=f"t = {k * env.control_period:.3f} s")
        checked += 1
        # ζ̇ = u·Ξṡ_r = u^r·u̇^r = 0 on the reference: ζ stays 1
        assert abs(controller.zeta - 1.0) < 1e-12
    assert checked > 100


def test_reference_at_the_current_step_not_a_neighbouring_one():
    """The fixed point only holds at the right step: the same reference state shown one step
    early or late gives a correction of at least 1e-4 rad/s during the swing (≈1e8 times
    the fixed point's residual), so a shifted table read cannot pass the test above."""
    env, controller = controller_for()
    for k in (50, 150, 250):
        for shift in (-1, 1):
            set_point, q_dot = set_point_on_reference(env, controller, k, state_step=k + shift)
            assert np.max(np.abs(set_point - q_dot)) > 1e-4


@pytest.mark.parametrize("actuation", ["velocity", "torque"])
def test_torque_actuation_outputs_zero_on_the_reference(actuation):
    env = gym.make("UAct/2kPi-v0", actuation=actuation).unwrapped
    controller = baselines.make(env, feedforward=False, load_feedforward=False)
    for k in (0, 100, 195, 300):
        set_point, q_dot = set_point_on_reference(env, controller, k)
        expected = np.zeros(3) if actuation == "torque" else q_dot
        np.testing.assert_allclose(set_point, expected, atol=1e-10)


def hover_response(controller, env, dS=np.zeros(3), dV=np.zeros(3), d_zeta=0.0):
    """(V the law commands, ζ̇) at the upright hover, S^r = O, with the given errors."""
    p = env.params
    obs, q, _ = observation(p, 0.5, dS, dV, np.array([0.0, 0.0, 1.0]), np.zeros(3))
    controller.zeta, controller.xi = 1.0 + d_zeta, 0.0
    set_point = controller.act(obs)
    return model.arm_jacobian(q, p) @ set_point, (controller.zeta - 1.0 - d_zeta) / controller.dt


def test_hover_feedback_gains_are_the_papers_time_constants():
    env, controller = controller_for("stabilize")
    l_H = env.params.l_H
    t1, t2, t3 = TAU
    delta = 1e-4
    for axis in (0, 1):
        e = np.eye(3)[axis]
        V, _ = hover_response(controller, env, dV=delta * e)
        np.testing.assert_allclose(V, delta * (1 + l_H / (G * t1 * t2)) * e, rtol=1e-9, atol=1e-14)
        V, _ = hover_response(controller, env, dS=delta * e)
        np.testing.assert_allclose(V, delta * l_H / (G * t1 * t2 * t3) * e, rtol=1e-9, atol=1e-14)
    V, zeta_rate = hover_response(controller, env, d_zeta=delta)
    np.testing.assert_allclose(V, 0.0, atol=1e-14)
    assert zeta_rate == pytest.approx(-(1 / t1 + 1 / t2) * delta, rel=1e-9)
