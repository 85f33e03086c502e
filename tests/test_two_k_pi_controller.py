"""The paper's two-level tracking controller in ``UAct/2kPi-v0`` (spec ``docs/reference/two_k_pi.md``):
it swings the pendulum up from the lower equilibrium through the free-fall singularity and
holds the upright with S back at O — from rest, with a few degrees of initial tilt in and
out of the swing plane, with sensing at the robot's 4 ms period (the env's default
control period), through its own speed loop under torque actuation, and against a push.
Also: the two printed readings the spec corrects make it fail, and the reference
feed-forward is needed. Tolerances are ≈ 3–4× the measured values (in comments)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.evaluation.rollout import run_episode

#: the robot's measurement period, s (paper §6); the env's default control period
ROBOT_SENSING_PERIOD = 0.004


def run(task="swingup", tilt_deg=(0.0, 0.0), push=None, controller_options=None, **env_kwargs):
    """One closed-loop episode; returns time, tilt from upright, |S − O|, |H − H^r|, max
    joint speed (arrays), the failure (or None) and the env."""
    env = gym.make("UAct/2kPi-v0", task=task, **env_kwargs).unwrapped
    controller = baselines.make(env, **(controller_options or {}))
    options = {"state": env.start_state(math.radians(tilt_deg[0]), math.radians(tilt_deg[1]), upright=task == "stabilize")}
    if push is not None:
        options["push"] = push
    episode = run_episode(env, controller, seed=0, reset_options=options)
    m = episode.metrics
    return {"t": episode.times, "tilt": m["tilt"], "s": m["s_distance"], "centre": m["centre_error"],
            "speed": m["joint_speed"], "failure": episode.failure, "env": env}


@pytest.fixture(scope="module")
def swingup():
    return run(control_period=ROBOT_SENSING_PERIOD)


def assert_swings_up_and_holds(result, peak_hold_tilt_deg=2.0):
    env = result["env"]
    T = env.schedule.swing.T
    t, tilt, s = result["t"], result["tilt"], result["s"]
    assert result["failure"] is None
    assert t[-1] >= env.episode_time - 1e-9                         # ran to the end
    assert tilt[0] > math.radians(170)                                # started hanging
    hold = t >= T
    assert np.degrees(tilt[hold].max()) < peak_hold_tilt_deg         # measured 0.45–0.8°
    assert np.degrees(tilt[-1]) < 0.05                               # measured ≤ 0.002°
    assert s[t >= T + 1.75].max() < 0.01                             # measured ≤ 3.1 mm
    assert s[-1] < 0.003                                             # measured ≤ 1 mm
    assert result["centre"].max() < 0.12                             # |H − H^r|, measured 3.3–4.5 cm
    assert result["speed"].max() < env.params.max_joint_speed        # measured ≈ 5 rad/s


def test_swingup_from_rest_crosses_the_singularity_and_holds_the_upright(swingup):
    assert_swings_up_and_holds(swingup)
    # the swing passes through the horizontal near t_c (the free-fall crossing)
    env = swingup["env"]
    near_tc = np.abs(swingup["t"] - env.schedule.swing.t_c) < 0.05
    assert np.all(np.abs(np.degrees(swingup["tilt"][near_tc]) - 90) < 45)


@pytest.mark.parametrize("tilt_deg", [(3.0, 0.0), (-3.0, 0.0), (0.0, 3.0), (3.0, -3.0)],
                         ids=["in_plane", "in_plane_back", "out_of_plane", "both"])
def test_swingup_with_initial_tilt_in_and_out_of_plane(tilt_deg):
    assert_swings_up_and_holds(run(tilt_deg=tilt_deg, control_period=ROBOT_SENSING_PERIOD))


def test_swingup_under_torque_actuation_through_the_controllers_own_speed_loop():
    assert_swings_up_and_holds(run(actuation="torque", control_period=ROBOT_SENSING_PERIOD))


def test_stabilize_recovers_from_a_push_on_the_pendulum():
    # 0.6 N·(1, 1, 0) for 20 ms at the centre of mass: an impulse of 0.017 N·s
    result = run(task="stabilize", push={"time": 0.5, "force": (0.6, 0.6, 0.0), "duration": 0.02})
    t, tilt, s = result["t"], result["tilt"], result["s"]
    assert result["failure"] is None
    assert np.degrees(tilt[t < 0.5].max()) < 0.1          # held before the push
    assert np.degrees(tilt.max()) > 2.0                   # the push tilts it (measured 3.5°)
    assert s.max() < 0.15                                 # S moves to catch it (measured 6.7 cm)
    assert np.degrees(tilt[-1]) < 0.1 and s[-1] < 0.005   # and it comes back (measured 0.005°, 0.05 mm)


def test_cycle_rises_holds_and_falls_back_to_hanging():
    result = run(task="cycle", control_period=ROBOT_SENSING_PERIOD)
    env = result["env"]
    t, tilt, s = result["t"], result["tilt"], result["s"]
    start, end = env.hold_window
    assert result["failure"] is None
    assert np.degrees(tilt[(t >= start) & (t < end)].max()) < 2.0     # held upright (measured 0.54°)
    assert np.degrees(tilt[-1]) > 178.0 and s[-1] < 0.01              # hanging again, S at O (measured 179.98°, 0.8 mm)


def test_printed_position_sign_of_eq7_drives_the_hold_away():
    result = run(task="stabilize", push={"time": 0.5, "force": (0.6, 0.6, 0.0), "duration": 0.02},
                 controller_options={"printed_position_sign": True})
    assert result["failure"] is not None        # measured: elbow limit at 2.7 s
    assert result["s"].max() > 0.2


def test_printed_lambda1_term_fails_the_swingup():
    result = run(controller_options={"printed_lambda1": True})
    assert result["failure"] is not None        # measured: leaves the workspace at 0.32 s
    assert result["t"][-1] < result["env"].schedule.swing.T


def test_without_the_reference_feedforward_the_tracking_error_reaches_the_papers_size():
    # the paper: without the feed-forward the errors reach ~16 cm; here 14.5 cm before the
    # elbow hits its limit, against 3.8 cm with it
    result = run(controller_options={"feedforward": False})
    assert result["centre"].max() > 0.10


def test_swingup_also_works_at_the_robots_12_ms_manipulator_control_period():
    # the paper's manipulator control period (§6); measured: peak hold tilt 0.89°, |H − H^r| 6.1 cm
    assert_swings_up_and_holds(run(control_period=0.012))


# ---------------------------------------------------------------------- built without an env
def _spec(task, period=ROBOT_SENSING_PERIOD, layout=None):
    from uact_gym.models import two_k_pi as model
    from uact_gym.models.interface import ControlSpec

    p = model.Params()
    bound = np.full(3, p.max_joint_speed if task.actuation == "velocity" else p.max_joint_torque)
    return ControlSpec(layout or model.observation_layout(task), -bound, bound, period)


@pytest.mark.parametrize("task_kwargs", [{}, {"name": "stabilize"}, {"name": "cycle", "hold_time": 0.5},
                                         {"actuation": "torque"}], ids=["swingup", "stabilize", "cycle", "torque"])
def test_controller_from_params_task_and_spec_acts_as_the_env_made_one(task_kwargs):
    """The factory needs no env: from (Params, Task, ControlSpec) it gives the actions of
    ``baselines.make(env)`` along that env's own closed-loop episode (observations from the
    simulator, bit for bit)."""
    from uact_gym.baselines.flatness_tracking import make_two_k_pi_controller
    from uact_gym.models import two_k_pi as model

    task = model.Task(**task_kwargs)
    alone = make_two_k_pi_controller(model.Params(), task, _spec(task))
    kwargs = {("task" if k == "name" else k): v for k, v in task_kwargs.items()}
    env = gym.make("UAct/2kPi-v0", control_period=ROBOT_SENSING_PERIOD, **kwargs).unwrapped
    made = baselines.make(env)
    obs, _ = env.reset(seed=3)
    alone.reset()
    made.reset()
    for _ in range(300):
        action = made.act(obs)
        np.testing.assert_array_equal(alone.act(obs), action)
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)


def test_controller_reads_the_observation_by_block_name():
    """A layout with the blocks in another order: the controller finds each block by its
    name (the same actions on the correspondingly reordered observations)."""
    from uact_gym.baselines.flatness_tracking import make_two_k_pi_controller
    from uact_gym.models import two_k_pi as model
    from uact_gym.models.interface import ObservationLayout

    task = model.Task()
    default = model.observation_layout(task)
    shuffled = ObservationLayout(tuple(reversed(default.blocks)))
    order = np.concatenate([np.arange(default.size)[default.slice(b.name)] for b in shuffled])
    plain = make_two_k_pi_controller(model.Params(), task, _spec(task))
    reordered = make_two_k_pi_controller(model.Params(), task, _spec(task, layout=shuffled))
    env = gym.make("UAct/2kPi-v0", control_period=ROBOT_SENSING_PERIOD).unwrapped
    obs, _ = env.reset(seed=1)
    for _ in range(100):
        action = plain.act(obs)
        np.testing.assert_array_equal(reordered.act(obs[order]), action)
        obs = env.step(action)[0]


def test_torque_controller_closes_the_speed_loop_with_the_params_gains():
    """Under torque actuation the factory's controller outputs τ = K(θ̇ˢᵖ − θ̇), θ̇ˢᵖ the
    set-point the velocity-actuated controller outputs and K the servos' gains of its own
    Params (a robot with heavier drives: larger gains)."""
    from uact_gym.baselines.flatness_tracking import make_two_k_pi_controller
    from uact_gym.models import two_k_pi as model

    heavy = model.Params(drive_inertia=1.0)
    gains = model.speed_loop_gains(heavy)
    assert np.all(gains > model.speed_loop_gains(model.Params()) * 1.5)
    velocity, torque = model.Task(), model.Task(actuation="torque")
    set_points = make_two_k_pi_controller(heavy, velocity, _spec(velocity))
    torques = make_two_k_pi_controller(heavy, torque, _spec(torque))
    np.testing.assert_array_equal(torques.gains, gains)
    obs, _ = gym.make("UAct/2kPi-v0", actuation="torque", drive_inertia=1.0).unwrapped.reset(seed=0)
    rates = model.observation_layout(torque).slice("joint_rates")
    obs = obs.copy()
    obs[rates] += np.float32(0.5)  # the joints moving: a set-point error
    tau = torques.act(obs)
    assert np.abs(tau).min() > 0.1
    np.testing.assert_allclose(tau, gains * (set_points.act(obs) - obs[rates].astype(np.float64)), rtol=1e-12)
