"""The unicycle's ``Task``: the slides' scenarios as derived properties, the speed schedule's
validation and command, the observation bounds it implies, and per-episode task options."""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.models import unicycle as model


def test_a_scenario_sets_the_command_and_the_controller_model_without_changing_the_fields():
    task = model.Task(scenario=3, wheel_speed_command=1.5)
    assert task.wheel_speed_command == 1.5  # the field keeps what was given
    assert task.commanded_speed(0.0) == 5.0 and not task.controller_knows_friction and task.paper_start
    rl = task.replace(scenario=None)  # what it says: the RL task with the fields as given
    assert rl.commanded_speed(0.0) == 1.5 and rl.controller_knows_friction and not rl.paper_start
    assert model.Task(scenario=1).controller_knows_friction
    assert not model.Task(scenario=2).controller_knows_friction
    assert model.Task(scenario=2).commanded_speed(3.0) == 0.0


def test_schedule_is_stored_as_floats_and_switches_at_its_times():
    task = model.Task(wheel_speed_command=-1, speed_schedule=[[1, 2], (2.5, -3.0)])
    assert task.speed_schedule == ((1.0, 2.0), (2.5, -3.0))
    assert all(type(v) is float for entry in task.speed_schedule for v in entry)
    assert task == model.Task(wheel_speed_command=-1.0, speed_schedule=((1.0, 2.0), (2.5, -3.0)))
    times = [0.0, 0.999, 1.0, 2.0, 2.5, 10.0]
    assert [task.commanded_speed(t) for t in times] == [-1.0, -1.0, 2.0, 2.0, -3.0, -3.0]
    # a scenario's command comes first, the schedule still replaces it
    assert [model.Task(scenario=3, speed_schedule=[(1.0, 0.0)]).commanded_speed(t) for t in (0.5, 1.5)] == [5.0, 0.0]


@pytest.mark.parametrize("schedule, message", [
    (5, r"'speed_schedule' must be a sequence of \(time, speed\) pairs"),
    ("ab", r"'speed_schedule' must be a sequence of \(time, speed\) pairs"),
    ({1.0: 2.0}, r"'speed_schedule' must be a sequence of \(time, speed\) pairs"),
    ([1.0, 2.0], r"'speed_schedule' must be a sequence of 2 real numbers"),
    ([(1.0, "2")], r"'speed_schedule' must be a real number"),
    ([(0.0, math.nan)], r"'speed_schedule' must be finite"),
    ([(-1.0, 1.0)], r"'speed_schedule' = -1 is outside its allowed range \[0, inf\)"),
    ([(2.0, 1.0), (1.0, 0.0)], r"speed_schedule times must be increasing, got \[2.0, 1.0\]"),
])
def test_bad_schedules_raise_naming_the_setting(schedule, message):
    with pytest.raises(ValueError, match=message):
        model.Task(speed_schedule=schedule)
    with pytest.raises(ValueError, match=message):  # replace checks too
        model.Task().replace(speed_schedule=schedule)


@pytest.mark.parametrize("kwargs, name", [
    (dict(scenario=4), "scenario"), (dict(scenario=True), "scenario"), (dict(scenario=1.0), "scenario"),
    (dict(initial_lean=0.5), "initial_lean"),  # initial_lean must lie below fall_angle
    (dict(fall_angle=0.1), "initial_lean"), (dict(fall_angle=1.6), "fall_angle"), (dict(max_torque=0.0), "max_torque"),
])
def test_bad_settings_raise_naming_the_setting(kwargs, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        model.Task(**kwargs)


@pytest.mark.parametrize("kwargs, bounds", [
    (dict(), (0.0, 0.0)),
    (dict(scenario=3), (5.0, 5.0)),
    (dict(scenario=3, wheel_speed_command=-7.0, speed_schedule=[(1.0, 2.0)]), (2.0, 5.0)),
    (dict(wheel_speed_command=1.0, speed_schedule=[(1.0, 3.0), (2.0, -1.0)]), (-1.0, 3.0)),
])
def test_the_command_block_is_bounded_by_the_commands(kwargs, bounds):
    layout = model.observation_layout(model.Task(**kwargs))
    assert layout.names == ("lean", "lean_rate", "wheel_speed", "speed_command")
    low, high = layout.bounds()
    assert (low[layout.index("speed_command")], high[layout.index("speed_command")]) == bounds
    assert np.all(np.isinf(low[:3])) and np.all(np.isinf(high[:3]))
    space = gym.make("UAct/Unicycle-v0", **kwargs).observation_space
    if bounds[0] < bounds[1]:
        assert (space.low[3], space.high[3]) == bounds
    else:  # a constant entry is left unbounded (Gymnasium's checker warns on equal bounds)
        assert (space.low[3], space.high[3]) == (-np.inf, np.inf)


def test_a_reset_task_option_changes_the_scenario_for_one_episode():
    env = gym.make("UAct/Unicycle-v0").unwrapped
    _, info = env.reset(seed=0, options={"task": {"scenario": 2}})
    np.testing.assert_array_equal(info["state"], [math.radians(10.0), 0.0, 0.0, 0.0])  # the slides' start
    assert env.task.scenario == 2 and env.scenario == 2 and not env.controller_knows_friction
    _, info = env.reset(seed=0)
    assert env.task == model.Task() and env.controller_knows_friction
    assert info["state"][0] != math.radians(10.0)
    with pytest.raises(ValueError, match=r"\['scenario'\] change the observation space"):
        env.reset(options={"task": {"scenario": 3}})  # φ̇_d = 5 leaves the space's bounds
    with pytest.raises(ValueError, match="speed_schedule"):
        env.reset(options={"task": {"speed_schedule": [(1.0, 2.0)]}})
