"""A copy of an env (``copy.deepcopy`` or a pickle round trip), taken mid-episode, continues
that episode bit-identically: simulator state with the engine's internal memory (pymunk's
warm-started constraint impulses and contacts, MuJoCo's whole ``MjData``), time, step count,
per-episode params, task state and random generator (issue 9, item 6)."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import uact_gym
from uact_gym import baselines

ENV_IDS = sorted(uact_gym.ENV_IDS)
COPIES = {"deepcopy": copy.deepcopy, "pickle": lambda env: pickle.loads(pickle.dumps(env))}


def run(env, actions):
    """Every output of ``env.step`` for each action, as comparable values."""
    out = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tobytes(), np.float64(reward).tobytes(), terminated, truncated, info["state"].tobytes(),
                    sorted(info), info["reward_terms"], info["metrics"], info["is_success"], info.get("failure")))
    return out


def mid_episode(env_id, steps=37, wrapped=False, **kwargs):
    """An env after ``steps`` steps of its reference controller (and that controller)."""
    env = gym.make(env_id, **kwargs)
    controller = baselines.make(env)
    obs, _ = env.reset(seed=11)
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(controller.predict(obs)[0])
        assert not (terminated or truncated)
    return (env if wrapped else env.unwrapped), controller, obs


def next_actions(env, controller, obs, n=50):
    """The controller's next ``n`` actions, planned on a throwaway copy (so both runs
    step the same actions whatever the copy under test does)."""
    probe, controller, actions = copy.deepcopy(env), copy.deepcopy(controller), []
    rng = np.random.default_rng(0)
    for _ in range(n):
        action = controller.predict(obs)[0] + 0.05 * rng.standard_normal(env.action_space.shape) * env.action_space.high
        actions.append(np.clip(action, env.action_space.low, env.action_space.high))
        obs, _, terminated, truncated, _ = probe.step(actions[-1])
        if terminated or truncated:
            break
    return actions


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("wrapped", [False, True], ids=["unwrapped", "make"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_copy_mid_episode_continues_bit_identically(env_id, wrapped, how):
    env, controller, obs = mid_episode(env_id, wrapped=wrapped)
    actions = next_actions(env, controller, obs)
    assert len(actions) == 50
    twin = COPIES[how](env)
    assert twin.unwrapped is not env.unwrapped
    assert twin.unwrapped.time == env.unwrapped.time and twin.unwrapped.time > 0
    np.testing.assert_array_equal(twin.unwrapped.get_state(), env.unwrapped.get_state())
    copied = run(twin, actions)
    assert copied == run(env, actions)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_stepping_a_copy_leaves_the_original_alone(env_id):
    env, controller, obs = mid_episode(env_id)
    actions = next_actions(env, controller, obs, n=20)
    reference = copy.deepcopy(env)
    twin = copy.deepcopy(env)
    run(twin, actions[::-1])
    twin.reset(seed=5, options={"params": {}})
    assert run(env, actions) == run(reference, actions)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_copy_keeps_the_random_generator(env_id):
    """The next reset without a seed (and its random start) is the same for a copy."""
    env, _, _ = mid_episode(env_id, steps=3)
    twin = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(twin.reset()[1]["state"], env.reset()[1]["state"])


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_copy_before_any_reset_is_a_fresh_env(env_id, how):
    env = gym.make(env_id)
    twin = COPIES[how](env)
    zeros = [np.zeros(env.action_space.shape)] * 10
    fresh = gym.make(env_id)
    twin.reset(seed=4)
    fresh.reset(seed=4)
    assert run(twin, zeros) == run(fresh, zeros)


def test_copy_keeps_per_episode_params_and_task_options():
    """2kPi: a push scheduled at reset and per-episode params survive the copy (the old
    EzPickle copy restarted from t = 0 with the nominal params and no push)."""
    env = gym.make("UAct/2kPi-v0").unwrapped
    push = {"time": 0.2, "force": (0.0, 1.0, 0.0), "duration": 0.02}
    env.reset(seed=2, options={"params": {"tip_mass": 1.05 * env.params.tip_mass}, "push": push})
    zeros = [np.zeros(3)] * 40
    run(env, zeros)
    twin = copy.deepcopy(env)
    assert twin.params == env.params != env.nominal_params
    assert run(twin, zeros + zeros) == run(env, zeros + zeros)  # through the push at 0.2 s


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_copy_after_pushes_and_set_state_continues_bit_identically(env_id):
    """pymunk copies replay what was done to the scene: mid-episode ``set_state`` and
    ``apply_impulse`` (where the env has it) included."""
    env, controller, obs = mid_episode(env_id, steps=10)
    push = env.push_body is not None
    dim = env.wrench_shape[0]
    if push:
        env.apply_impulse(0.1 * np.eye(dim)[0])
    run(env, [controller.predict(obs)[0]] * 5)
    env.set_state(env.get_state() * 0.999)
    if push:
        env.apply_impulse(0.1 * np.eye(dim)[1])
    actions = [controller.predict(obs)[0]] * 30
    twin = pickle.loads(pickle.dumps(env))
    assert run(twin, actions) == run(env, actions)


def test_pymunk_copy_reproduces_the_constraint_warm_start():
    """Setting the copy's generalized state alone (what pymunk's own Space copy amounts to:
    it drops Chipmunk's accumulated joint impulses) does not continue the episode
    bit-identically; the copy does."""
    env, controller, obs = mid_episode("UAct/DoublePendulum-v0")
    actions = next_actions(env, controller, obs, n=20)
    cold = gym.make("UAct/DoublePendulum-v0").unwrapped
    cold.reset(seed=11)
    cold.set_state(env.get_state())
    cold.time, cold._steps = env.time, env._steps
    twin = copy.deepcopy(env)
    expected = run(env, actions)
    assert run(twin, actions) == expected
    assert run(cold, actions) != expected


def test_copy_warns_when_the_bodies_were_changed_behind_its_back():
    env, _, _ = mid_episode("UAct/Unicycle-v0", steps=5)
    env.wheel.angular_velocity += 0.5
    with pytest.warns(RuntimeWarning, match="differs from the original"):
        twin = copy.deepcopy(env)
    np.testing.assert_array_equal(twin.get_state(), env.get_state())


@pytest.mark.parametrize("env_id", ["UAct/Unicycle-v0", "UAct/HeavyTop-v0"])
def test_copy_leaves_the_renderer_behind(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_size=(64, 48)).unwrapped
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    frame = env.render()
    twin = pickle.loads(pickle.dumps(env))
    assert all(twin.__dict__.get(name) is None for name in type(env)._transient_attributes)
    np.testing.assert_array_equal(twin.render(), frame)
    env.close()
    twin.close()


@pytest.mark.parametrize("env_id", ["UAct/Unicycle-v0", "UAct/HeavyTop-v0"])
def test_copy_of_a_perturbed_stack_continues_bit_identically(env_id):
    """The project's wrappers keep their state in plain attributes (delay queue, noise and
    push generators, drawn params), so a copy of the whole stack continues too."""
    from uact_gym.wrappers import ActionDelay, ActionNoise, RandomizeParams, RandomPushes

    env = gym.make(env_id)
    name = next(f for f in env.unwrapped.params_cls.field_names() if isinstance(getattr(env.unwrapped.params, f), float))
    env = RandomPushes(ActionNoise(ActionDelay(RandomizeParams(env, {name: (0.95, 1.05)}), 3), 0.01), 0.05, rate=10.0)
    env.reset(seed=8)
    rng = np.random.default_rng(8)
    actions = [0.2 * rng.uniform(env.action_space.low, env.action_space.high) for _ in range(60)]
    run(env, actions[:25])
    twins = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    expected = run(env, actions[25:])
    for twin in twins:
        assert run(twin, actions[25:]) == expected


def test_a_pickle_of_an_earlier_version_still_loads_as_a_fresh_env():
    """Earlier versions pickled an env as its constructor call (EzPickle's state)."""
    from gymnasium.utils import EzPickle

    env = gym.make("UAct/Unicycle-v0", M=90.0).unwrapped
    old_state = EzPickle.__getstate__(env)
    twin = type(env).__new__(type(env))
    twin.__setstate__(old_state)
    assert twin.nominal_params.M == 90.0 and twin.space is None
    zeros = [np.zeros(1)] * 5
    env.reset(seed=1)
    twin.reset(seed=1)
    assert run(twin, zeros) == run(env, zeros)
