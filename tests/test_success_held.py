"""The ``-v1`` ids' success (``success="held"``): the task's tolerance held without a break
for the last ``success_window`` seconds.

For every id with a later version: its spaces are those of ``-v0``; along episodes of the
reference controller and of zero actions, ``info["metrics"]["held_time"]`` grows by one
control period per step while the tolerance holds and restarts at 0 when it starts
holding again, and ``is_success`` is "held now and for at least the window" — with the
tolerance recomputed here from ``info`` by each system's documented formula (``TOLERANCE``
below), not read from the env. The reference controller succeeds on the nominal task;
doing nothing does not. ``-v0`` is untouched: no ``held_time`` metric.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym
from uact_gym import baselines, systems


def heavy_top(env, info):
    return info["metrics"]["tilt"] < env.task.success_tilt


def unicycle(env, info):
    # v1: |θ| < 0.1 rad and |φ̇ − φ̇_d| < 0.75 rad/s + 10 % of |φ̇_d|
    lean, speed_error = info["metrics"]["lean"], info["metrics"]["speed_error"]
    command = info["state"][3] - speed_error
    return abs(lean) < 0.1 and abs(speed_error) < 0.75 + 0.1 * abs(command)


class OrbitSwing:
    """The orbital envs' v1 tolerance, replayed from the episode's infos in order (a new
    episode at time 0): every swing angle's last amplitude (half its last maximum minus its
    last minimum) and last period (between its last two maxima, or minima) within the
    task's relative ``success_amplitude`` and ``success_period``, its last turn at most
    0.75 periods old, and the shape error below the task's tolerance. A turn is the extreme
    sample since the previous turn, counted once the angle is back from it by a quarter of
    the amplitude; the first one after the start is not counted."""

    def __init__(self, angles, shape_error, shape_field):
        self.angles, self.shape_error, self.shape_field = angles, shape_error, shape_field

    def __call__(self, env, info):
        task, t, state = env.task, info["time"], info["state"]
        theta = self.angles(state)
        if t == 0.0:
            self.since = [[(t, a)] for a in theta]  # samples since the last turn (or the start)
            self.seeking = [0] * len(theta)  # +1 a maximum, -1 a minimum, 0 either (before the first turn)
            self.turns = [{1: [], -1: []} for _ in theta]
        back = task.amplitude / 4
        on_task = self.shape_error(state) < getattr(task, self.shape_field)
        for i, a in enumerate(theta):
            if t > 0.0:
                self.since[i].append((t, a))
            values = [v for _, v in self.since[i]]
            top, bottom = max(values), min(values)
            kind = self.seeking[i]
            if kind == 0 and (top - a >= back or a - bottom >= back):
                self.seeking[i] = -1 if top - a >= back else 1
                self.since[i] = [(t, a)]
            elif kind == 1 and top - a >= back or kind == -1 and a - bottom >= back:
                extreme = top if kind == 1 else bottom
                self.turns[i][kind].append(self.since[i][values.index(extreme)])
                self.seeking[i] = -kind
                self.since[i] = [(t, a)]
            maxima, minima = self.turns[i][1], self.turns[i][-1]
            if not (maxima and minima) or max(len(maxima), len(minima)) < 2:
                on_task = False
                continue
            newer = maxima if maxima[-1][0] > minima[-1][0] else minima  # turns alternate: it has two
            period = newer[-1][0] - newer[-2][0]
            amplitude = 0.5 * (maxima[-1][1] - minima[-1][1])
            on_task = (on_task and t - newer[-1][0] <= 0.75 * task.period
                       and abs(amplitude - task.amplitude) <= task.success_amplitude * task.amplitude
                       and abs(period - task.period) <= task.success_period * task.period)
        return on_task


def _cart_angles(state):
    n = len(state) // 4
    return list(state[n : 2 * n])


def two_k_pi(env, info):
    # v1 (the registered swingup): the pendulum within 0.05 rad of upright and |S − O| < 0.05 m
    return info["metrics"]["tilt"] < 0.05 and info["metrics"]["s_distance"] < 0.05


def diver(env, info):
    # v1, profile: both |φᵢ − A sin²(π t/t_f)| < 0.15 rad (held from take-off to entry);
    # entry: at t_f, |θ − θ_entry| < 3° and both |φᵢ| < 0.15 rad
    task, t, state = env.task, info["time"], info["state"]
    if task.name == "profile":
        target = [a * math.sin(math.pi * t / task.t_f) ** 2 for a in task.profile_amplitude]
        return all(abs(phi - d) < 0.15 for phi, d in zip(state[3:5], target))
    at_entry = t >= task.t_f - 1e-9
    return at_entry and abs(state[2] - task.entry_angle) < math.radians(3.0) and all(abs(phi) < 0.15 for phi in state[3:5])


def double_pendulum(env, info):
    # v1: both |θᵢ − θ_d,i| < 0.25 rad, θ_d = 0 (stabilize) or A sin(Ω t + ψ) (track)
    task, t = env.task, info["time"]
    target = [a * math.sin(task.frequency * t + p) for a, p in zip(task.amplitude, task.phase)] if task.name == "track" else [0.0, 0.0]
    return all(abs(angle - d) < 0.25 for angle, d in zip(info["state"][:2], target))


#: id -> the tolerance at one step, from info (each system's documented v1 criterion)
TOLERANCE = {
    "UAct/Diver-v1": diver,
    "UAct/DoublePendulum-v1": double_pendulum,
    "UAct/2kPi-v1": two_k_pi,
    "UAct/2kPi-v2": two_k_pi,  # v1's success; v2 changes the episode end only
    "UAct/CartPendulumSync-v1": OrbitSwing(_cart_angles, lambda s: max(_cart_angles(s)) - min(_cart_angles(s)), "success_sync"),
    "UAct/SphericalPendulum-v1": OrbitSwing(lambda s: [s[2]], lambda s: abs(s[3]), "success_out_of_plane"),
    "UAct/Unicycle-v1": unicycle,
    "UAct/HeavyTop-v1": heavy_top,
}

LATER = [env_id for s in systems.SYSTEMS for env_id, _, _ in s.registered()[1:]]


def test_every_later_version_has_its_tolerance_written_here():
    assert set(LATER) == set(TOLERANCE)
    assert set(uact_gym.LATEST_ENV_IDS) <= set(uact_gym.ALL_ENV_IDS)


def run(env_id, policy, seed):
    env = gym.make(env_id)
    controller = baselines.make(env) if policy == "reference" else None
    obs, info = env.reset(seed=seed)
    infos = [info]
    done = False
    while not done:
        action = controller.predict(obs, episode_start=len(infos) == 1)[0] if controller else np.zeros(env.action_space.shape)
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        done = terminated or truncated
    return env.unwrapped, infos


@pytest.mark.parametrize("env_id", LATER)
def test_spaces_are_those_of_the_first_version(env_id):
    first = gym.make(systems.get(env_id).env_id)
    later = gym.make(env_id)
    assert later.observation_space == first.observation_space and later.action_space == first.action_space
    assert later.unwrapped.observation_layout == first.unwrapped.observation_layout
    _, info = first.reset(seed=0)
    assert "held_time" not in info["metrics"]


@pytest.mark.parametrize("policy", ["reference", "zero"])
@pytest.mark.parametrize("env_id", LATER)
def test_success_is_the_tolerance_held_for_the_window(env_id, policy):
    env, infos = run(env_id, policy, seed=1)
    dt, window = env.control_period, env._success_window
    held_before = False
    for k, info in enumerate(infos):
        held = bool(TOLERANCE[env_id](env, info)) and "failure" not in info
        expected_time = (infos[k - 1]["metrics"]["held_time"] + dt) if held and held_before and k > 0 else 0.0
        assert math.isclose(info["metrics"]["held_time"], expected_time, abs_tol=1e-9), (k, info["metrics"])
        assert info["is_success"] == (held and info["metrics"]["held_time"] >= window - 1e-9), k
        held_before = held


@pytest.mark.parametrize("env_id", LATER)
def test_the_reference_controller_succeeds_and_doing_nothing_does_not(env_id):
    successes = [run(env_id, "reference", seed)[1][-1]["is_success"] for seed in range(3)]
    assert all(successes), successes
    assert not run(env_id, "zero", seed=0)[1][-1]["is_success"]
