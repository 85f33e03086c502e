"""API conventions every registered env must follow (docs/design.md, "Conventions every env follows")."""

import pickle
import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import uact_gym
from uact_gym import baselines

ENV_IDS = sorted(uact_gym.ENV_IDS)


def rollout(env, seed, steps=30):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return trace


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env_passes(env_id):
    env = gym.make(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env_passes(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(gym.make(env_id).unwrapped, warn=False)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_import_free_make_form(env_id):
    env = gym.make(f"uact_gym:{env_id}")
    assert env.unwrapped.spec.id == env_id


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_gives_identical_rollout(env_id):
    a, b = rollout(gym.make(env_id), seed=7), rollout(gym.make(env_id), seed=7)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_different_seeds_give_different_starts(env_id):
    env = gym.make(env_id)
    starts = [env.reset(seed=s)[1]["state"] for s in range(3)]
    if np.allclose(starts[0], starts[1]) and np.allclose(starts[1], starts[2]):
        pytest.skip(f"{env_id} starts deterministically by design")
    assert not np.array_equal(starts[0], starts[1])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_pickles_and_the_copy_reproduces_rollouts(env_id):
    env = gym.make(env_id, max_episode_steps=50)
    twin = pickle.loads(pickle.dumps(env))
    for x, y in zip(rollout(env, seed=3), rollout(twin, seed=3)):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_vec_runs(env_id):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2,) + envs.single_observation_space.shape
    obs, *_ = envs.step(envs.action_space.sample())
    assert np.all(np.isfinite(obs))
    envs.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_actions_raise_value_error(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    for bad in (np.full(n, np.nan), np.full(n, np.inf), np.zeros(n + 1), "left"):
        with pytest.raises(ValueError):
            env.step(bad)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_bound_actions_are_clipped(env_id):
    env_a, env_b = gym.make(env_id).unwrapped, gym.make(env_id).unwrapped
    env_a.reset(seed=1)
    env_b.reset(seed=1)
    high = env_a.action_space.high.astype(np.float64)
    out_a = env_a.step(10.0 * high)
    out_b = env_b.step(high)
    np.testing.assert_array_equal(out_a[0], out_b[0])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_physical_parameter_raises_naming_it(env_id):
    """Every float parameter, NaN as kwarg or reset option: the message names it as a whole
    word (``\\b``), so a one-letter name is not "found" inside another word such as "got"."""
    env = gym.make(env_id).unwrapped
    names = [f for f in env.params_cls.field_names() if isinstance(getattr(env.params, f), float)]
    assert names
    for name in names:
        whole_word = rf"(?<![\w.]){re.escape(name)}(?![\w.])"
        with pytest.raises(ValueError, match=whole_word):
            gym.make(env_id, **{name: float("nan")})
        with pytest.raises(ValueError, match=whole_word):
            env.reset(options={"params": {name: float("nan")}})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_unknown_kwarg_is_rejected(env_id):
    with pytest.raises(TypeError, match="not_a_parameter"):
        gym.make(env_id, not_a_parameter=1.0)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_params_apply_for_one_episode(env_id):
    env = gym.make(env_id).unwrapped
    name = next(f for f in env.params_cls.field_names() if isinstance(getattr(env.params, f), float) and getattr(env.params, f) > 0)
    nominal = getattr(env.params, name)
    env.reset(seed=0, options={"params": {name: 1.1 * nominal}})
    assert getattr(env.params, name) == pytest.approx(1.1 * nominal)
    env.reset(seed=0)
    assert getattr(env.params, name) == nominal


def test_per_state_results_follow_the_state_values_and_the_params():
    """``envs.base.per_state`` reuses a result for the same state array, unchanged, and the
    same params only: a copy, a state changed in place or new params recompute it."""
    from uact_gym.envs.base import per_state

    class Probe:
        params = object()
        calls = 0

        @per_state
        def total(self, state):
            self.calls += 1
            return float(state.sum())

    probe, state = Probe(), np.array([1.0, 2.0])
    assert probe.total(state) == 3.0 and probe.total(state) == 3.0 and probe.calls == 1
    assert probe.total(state.copy()) == 3.0 and probe.calls == 2
    state = np.array([1.0, 2.0])
    probe.total(state)
    state[0] = 5.0
    assert probe.total(state) == 7.0 and probe.calls == 4
    probe.params = object()
    assert probe.total(state) == 7.0 and probe.calls == 5


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observations_are_float32_and_info_carries_state(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32
    assert info["state"].dtype == np.float64
    assert info["state"].shape == (len(env.unwrapped.state_names),)
    obs, reward, _, _, info = env.step(env.action_space.sample())
    assert np.isfinite(reward)
    assert sum(info["reward_terms"].values()) == pytest.approx(reward)
    assert set(env.unwrapped.metric_reductions) <= set(info["metrics"])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_divergence_terminates_with_failure_and_finite_observation(env_id):
    """Forcing a non-finite simulator state must end the episode cleanly."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    state = env.get_state().copy()
    state[:] = np.nan
    try:
        env.set_state(state)
    except Exception:
        pytest.skip("simulator refuses non-finite states outright")
    obs, reward, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert terminated and "failure" in info
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_headless_render_gives_nonblank_frame_of_requested_size(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0  # not a blank image
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reference_controller_follows_sb3_predict_signature(env_id):
    env = gym.make(env_id)
    controller = baselines.make(env)
    obs, _ = env.reset(seed=0)
    action, state = controller.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
    assert action.shape == env.action_space.shape and state is None
    batch, _ = controller.predict(np.stack([obs, obs]))
    assert batch.shape == (2,) + env.action_space.shape
    with pytest.raises(ValueError):
        controller.predict(np.full_like(obs, np.nan))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_physical_parameter_is_a_make_kwarg(env_id):
    nominal = gym.make(env_id).unwrapped.nominal_params
    for name in nominal.field_names():
        value = getattr(nominal, name)
        env = gym.make(env_id, **{name: value}).unwrapped
        assert getattr(env.params, name) == value


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_class_docstring_has_gymnasium_sections(env_id):
    doc = type(gym.make(env_id).unwrapped).__doc__
    for section in ("Description", "Action Space", "Observation Space", "Rewards", "Starting State",
                    "Episode End", "Arguments", "Version History"):
        assert f"## {section}" in doc, section


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_fps_matches_control_period(env_id):
    env = gym.make(env_id).unwrapped
    assert env.metadata["render_fps"] == round(1.0 / env.control_period)
