"""What leaves an env is always well-formed (issue 9, items 7, 9, 10, 11): no non-finite
observation or reward, a reset that raises changes nothing, every step's ``info`` has the
same keys, malformed actions are refused."""

import copy
import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym

ENV_IDS = sorted(uact_gym.ENV_IDS)
#: keys of every step's info (and reset's); ``failure`` is added on a failing step only
INFO_KEYS = {"state", "time", "reward_terms", "metrics", "is_success"}


def outputs(env, actions):
    out = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tobytes(), reward, terminated, truncated, info["state"].tobytes()))
    return out


def started(env_id, steps=37, seed=3):
    """An unwrapped env ``steps`` random steps into an episode, and 20 more random actions."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(0.2 * rng.uniform(low, high))
        assert not (terminated or truncated)
    return env, [0.2 * rng.uniform(low, high) for _ in range(20)]


def a_float_param(env):
    return next(f for f in env.params_cls.field_names() if isinstance(getattr(env.params, f), float)
                and getattr(env.params, f) > 0)


# ------------------------------------------------------------------ item 7: non-finite outputs
def test_float32_overflow_of_the_observation_ends_the_episode():
    """The issue's example: the float64 state is finite, its float32 observation is not."""
    env = gym.make("UAct/Unicycle-v0", m=1e-6, I_m=1e-9, max_torque=1e6)
    obs0, _ = env.reset(seed=0)
    with pytest.warns(RuntimeWarning, match="overflow"):
        obs, reward, terminated, truncated, info = env.step(np.array([1e6]))
    assert terminated and info["failure"] == "non-finite observation"
    assert np.abs(env.unwrapped.get_state()).max() > 3.5e38  # finite, but not in float32
    _, reset_info = env.reset(seed=0)
    np.testing.assert_array_equal(info["state"], reset_info["state"])  # the last representable state
    assert info["metrics"] == reset_info["metrics"]
    assert np.isfinite(obs).all() and math.isfinite(reward)
    np.testing.assert_array_equal(obs, obs0)  # the last finite observation, a new array
    assert obs is not obs0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_start_state_with_non_finite_observation_is_rejected(env_id):
    env, actions = started(env_id)
    reference = copy.deepcopy(env)
    with pytest.raises(ValueError, match="non-finite observation"):
        with np.errstate(over="ignore", invalid="ignore"):
            env.reset(options={"state": np.full(len(env.state_names), 1e300)})
    assert outputs(env, actions) == outputs(reference, actions)


@pytest.mark.parametrize("what", ["observation", "reward"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_non_finite_observation_or_reward_never_leaves_the_env(env_id, what, monkeypatch):
    env, actions = started(env_id, steps=5)
    last, _, _, _, last_info = env.step(actions[0])
    if what == "observation":
        real = env._observation
        monkeypatch.setattr(env, "_observation", lambda state: np.full_like(real(state), np.inf))
    else:
        real = env._reward
        monkeypatch.setattr(env, "_reward", lambda state, action: (math.nan, dict(real(state, action)[1], bad=math.nan)))
    obs, reward, terminated, truncated, info = env.step(actions[1])
    assert terminated and not truncated and info["failure"] == f"non-finite {what}"
    np.testing.assert_array_equal(obs, last)
    assert reward == 0.0 and info["is_success"] is False
    assert set(info) == INFO_KEYS | {"failure"}
    assert all(v == 0.0 for v in info["reward_terms"].values())
    np.testing.assert_array_equal(info["state"], last_info["state"])
    assert info["metrics"] == last_info["metrics"]


# ------------------------------------------------------------------ item 10: info keys
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_info_has_the_same_keys_even_after_a_non_finite_state(env_id, monkeypatch):
    env = gym.make(env_id).unwrapped
    _, reset_info = env.reset(seed=0)
    obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert set(reset_info) == set(info) == INFO_KEYS
    assert set(reset_info["reward_terms"]) == set(info["reward_terms"])
    assert all(v == 0.0 for v in reset_info["reward_terms"].values())
    assert set(reset_info["metrics"]) == set(info["metrics"])
    real = env.get_state
    monkeypatch.setattr(env, "get_state", lambda: np.full_like(real(), np.nan))
    bad_obs, reward, terminated, _, bad = env.step(np.zeros(env.action_space.shape))
    assert terminated and bad["failure"] == "non-finite simulator state"
    assert set(bad) == INFO_KEYS | {"failure"}
    assert set(bad["reward_terms"]) == set(info["reward_terms"]) and not any(bad["reward_terms"].values())
    np.testing.assert_array_equal(bad["state"], info["state"])  # the last finite state ...
    assert bad["metrics"] == info["metrics"]  # ... and its metrics
    np.testing.assert_array_equal(bad_obs, obs)
    assert reward == 0.0 and bad["is_success"] is False


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_terms_keep_their_keys_over_an_episode(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=1)
    env.action_space.seed(1)
    keys = set(info["reward_terms"])
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert set(info["reward_terms"]) == keys
        # importing rl_zoo3 (other tests do) replaces Gymnasium's TimeLimit process-wide by one
        # that adds "TimeLimit.truncated" on the last step: a wrapper's key, not the env's
        assert set(info) - {"failure", "TimeLimit.truncated"} == INFO_KEYS


# ------------------------------------------------------------------ item 9: atomic reset
def bad_resets(env):
    n = len(env.state_names)
    name = a_float_param(env)
    yield "bad params value", {"params": {name: float("nan")}}
    yield "unknown param", {"params": {"not_a_field": 1.0}}
    yield "params not a mapping", {"params": 3.0}
    yield "bad state shape", {"state": np.zeros(n + 1)}
    yield "non-finite state", {"state": np.full(n, np.nan)}
    yield "text state", {"state": ["a"] * n}
    yield "unknown option", {"not_an_option": 1}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_reset_that_raises_changes_nothing(env_id):
    env, actions = started(env_id)
    reference = copy.deepcopy(env)
    before = (env.params, env.time, env._steps, env.np_random.bit_generator.state, env.get_state().tobytes())
    for label, options in bad_resets(env):
        with pytest.raises((ValueError, TypeError)):
            env.reset(seed=99, options=options)
        after = (env.params, env.time, env._steps, env.np_random.bit_generator.state, env.get_state().tobytes())
        assert after == before, label
    assert outputs(env, actions) == outputs(reference, actions)


@pytest.mark.parametrize("rebuild", [False, True], ids=["same-params", "new-params"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_reset_failing_after_the_simulator_changed_is_rolled_back(env_id, rebuild, monkeypatch):
    """Past validation: the scene rebuilt for new params (or reset in place, MuJoCo's
    ``mj_resetData``), the start state drawn, then a hook raises."""
    env, actions = started(env_id)
    reference = copy.deepcopy(env)
    name = a_float_param(env)
    options = {"params": {name: 1.01 * getattr(env.params, name)}} if rebuild else {}

    def broken(options):
        raise RuntimeError("task hook failed")

    monkeypatch.setattr(env, "_on_reset", broken)
    with pytest.raises(RuntimeError, match="task hook failed"):
        env.reset(options=options)
    monkeypatch.undo()
    assert env.params == reference.params
    assert env.np_random.bit_generator.state == reference.np_random.bit_generator.state
    assert outputs(env, actions) == outputs(reference, actions)


def test_two_k_pi_bad_push_changes_nothing():
    env, actions = started("UAct/2kPi-v0")
    reference = copy.deepcopy(env)
    with pytest.raises(ValueError, match="push"):
        env.reset(options={"params": {"tip_mass": 0.9 * env.params.tip_mass}, "push": {"force": (1.0, 2.0)}})
    assert env.params == reference.params
    assert outputs(env, actions) == outputs(reference, actions)


# ------------------------------------------------------------------ item 11: action checks
def malformed_actions(n):
    yield "text", "left"
    yield "text of a number", "0.5" if n == 1 else ["0.5"] * n
    yield "complex", np.zeros(n, dtype=complex)
    yield "bool", np.zeros(n, dtype=bool)
    yield "object", np.array([0.0] * (n - 1) + [None], dtype=object)
    yield "row", np.zeros((1, n))
    yield "column", np.zeros((n, 1))
    yield "scalar", 0.0
    yield "0-d", np.array(0.0)
    yield "None", None
    yield "ragged", [[0.0], [0.0, 1.0]]
    yield "too long", np.zeros(n + 1)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_malformed_actions_raise_a_value_error_naming_the_expected_shape(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    reference = copy.deepcopy(env)
    for label, action in malformed_actions(n):
        with pytest.raises(ValueError, match=rf"shape \({n},\).*float or int dtype"):
            env.step(action)
        assert env.time == 0.0, label
    np.testing.assert_array_equal(env.get_state(), reference.get_state())


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_well_formed_actions_of_any_real_type_give_the_same_step(env_id):
    """float64, float32, int arrays, lists and tuples of n numbers: the same clipped float64
    action (what the simulator and the reward see)."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    high = env.action_space.high
    values = np.round(np.linspace(-0.7, 0.9, n) * high)  # whole numbers, exact in every dtype
    forms = [values, values.astype(np.float32), values.astype(np.int64), values.astype(np.int32),
             values.tolist(), tuple(values.tolist())]
    results = []
    for action in forms:
        clipped = env._check_action(action)
        assert clipped.dtype == np.float64 and clipped.shape == (n,)
        results.append(clipped)
        twin = copy.deepcopy(env)
        results.append(np.concatenate([twin.step(action)[0], twin.get_state()]))
    for a, b in zip(results[0::2], results[2::2]):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(results[1::2], results[3::2]):
        np.testing.assert_array_equal(a, b)
    caller = values * 100.0
    clipped = env._check_action(caller)
    assert clipped is not caller and np.all(np.abs(clipped) <= high) and np.all(caller == values * 100.0)


def test_all_finite_is_exact_for_float32_and_float64():
    from uact_gym.envs.base import all_finite

    big = np.finfo(np.float32).max
    assert all_finite(np.full(1000, big, dtype=np.float32)) and all_finite(np.full(3, -big, dtype=np.float32))
    for bad in (np.inf, -np.inf, np.nan):
        for dtype in (np.float32, np.float64):
            array = np.zeros(13, dtype=dtype)
            array[7] = bad
            assert not all_finite(array)
    assert not all_finite(np.array([np.inf, -np.inf], dtype=np.float32))  # inf - inf is nan, not 0
    assert all_finite(np.array([1e308, 1e308]))  # float64: checked entry by entry, no overflowing sum


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_huge_finite_actions_are_clipped_not_refused(env_id):
    """1e308 in every entry overflows a sum of the entries: still finite, so clipped."""
    env_a, env_b = gym.make(env_id).unwrapped, gym.make(env_id).unwrapped
    env_a.reset(seed=1)
    env_b.reset(seed=1)
    n = env_a.action_space.shape[0]
    np.testing.assert_array_equal(env_a.step(np.full(n, 1e308))[0], env_b.step(env_b.action_space.high)[0])



# ------------------------------------------------------------------ set_state: the same checks
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_set_state_refuses_malformed_states_and_changes_nothing(env_id):
    """A short state was taken (HeavyTop), a long one too (CartPendulumSync,
    DoublePendulum), complex and text ones everywhere, some half-written."""
    env, actions = started(env_id, steps=5)
    reference = copy.deepcopy(env)
    n = len(env.state_names)
    for bad in (np.zeros(n - 1), np.zeros(n + 1), np.zeros((1, n)), np.zeros(n, dtype=complex), ["1"] * n,
                np.zeros(n, dtype=bool), "abc", None):
        with pytest.raises(ValueError, match=rf"state must be {n} real numbers"):
            env.set_state(bad)
    assert outputs(env, actions) == outputs(reference, actions)
