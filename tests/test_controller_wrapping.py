"""Reference controllers on wrapped envs (issue 9, item 17) and across episodes (item 18)."""

import copy

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import ClipAction, FlattenObservation, NormalizeObservation, RescaleAction, TransformAction

import uact_gym
from uact_gym import baselines
from uact_gym.evaluation.rollout import run_episode
from uact_gym.wrappers import ActionNoise, ObservationNoise, ResidualControl

UNIT = (np.float32(-1.0), np.float32(1.0))


# ------------------------------------------------------------------ item 17: wrappers
@pytest.mark.parametrize("env_id", ["UAct/Unicycle-v0", "UAct/DoublePendulum-v0"])
def test_controller_on_a_rescaled_env_gets_the_plain_envs_return(env_id):
    plain = gym.make(env_id, episode_time=3.0)
    expected = run_episode(plain, baselines.make(plain), seed=0)
    wrapped = RescaleAction(gym.make(env_id, episode_time=3.0), *UNIT)
    got = run_episode(wrapped, baselines.make(wrapped), seed=0)
    assert got.success == expected.success
    assert got.episode_return == pytest.approx(expected.episode_return, rel=1e-5)
    # and it acts in the wrapper's units: [-1, 1], at the same fraction of the bound
    assert np.all(np.abs(got.actions) <= 1.0)
    np.testing.assert_allclose(got.actions[:20], expected.actions[:20] / plain.action_space.high, atol=1e-5)


def test_without_mapping_the_rescaled_unicycle_does_worse():
    """What the fix prevents: physical-unit actions fed to [-1, 1] are clipped to ±1 N·m."""
    wrapped = RescaleAction(gym.make("UAct/Unicycle-v0"), *UNIT)
    naive = run_episode(wrapped, baselines.make(gym.make("UAct/Unicycle-v0")), seed=0)
    mapped = run_episode(wrapped, baselines.make(wrapped), seed=0)
    assert mapped.episode_return > naive.episode_return + 100


def test_nested_rescales_clip_and_plant_wrappers_are_seen_through():
    plain = gym.make("UAct/Unicycle-v0", episode_time=2.0)
    expected = run_episode(plain, baselines.make(plain), seed=3).episode_return
    env = ClipAction(RescaleAction(RescaleAction(FlattenObservation(gym.make("UAct/Unicycle-v0", episode_time=2.0)),
                                                 np.float32(-3.0), np.float32(5.0)), *UNIT))
    assert run_episode(env, baselines.make(env), seed=3).episode_return == pytest.approx(expected, rel=1e-5)
    # perturbations are the plant: the controller acts in the space they expose (unchanged)
    noisy = ObservationNoise(ActionNoise(gym.make("UAct/Unicycle-v0"), std=0.01), std=0.001)
    assert baselines.make(noisy).action_transforms == ()


@pytest.mark.parametrize("wrap, words", [
    (lambda env: NormalizeObservation(env), "NormalizeObservation"),
    (lambda env: TransformAction(env, lambda a: 2 * a, env.action_space), "TransformAction"),
    (lambda env: ResidualControl(env, scale=0.2), "ResidualControl"),
])
def test_wrappers_the_controller_cannot_see_through_are_refused(wrap, words):
    env = wrap(gym.make("UAct/Unicycle-v0"))
    with pytest.raises(ValueError, match=words):
        baselines.make(env)


# ------------------------------------------------------------------ item 18: episodes
STATEFUL = [
    ("UAct/Unicycle-v0", {}),                       # adaptive sliding-mode gains k_v, k_c
    ("UAct/2kPi-v0", {}),                           # dynamic feedback ξ, ζ
    ("UAct/CartPendulumSync-v0", {}),               # hold compensation's previous action
    ("UAct/SphericalPendulum-v0", {}),              # the same
    ("UAct/Diver-v0", {"task": "entry"}),           # the fold planned at the first step
]


def _actions(env, controller, seed, steps, first_flag=True):
    obs, _ = env.reset(seed=seed)
    out = []
    for k in range(steps):
        action, _ = controller.predict(obs, episode_start=np.array([first_flag and k == 0]))
        out.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return np.array(out)


@pytest.mark.parametrize("env_id, kwargs", STATEFUL, ids=[i for i, _ in STATEFUL])
def test_episode_start_gives_a_fresh_controller(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    used = baselines.make(env)
    _actions(env, used, seed=0, steps=150)          # episode 1 builds up internal state
    second = _actions(env, used, seed=1, steps=150)  # no reset(): only episode_start
    fresh = _actions(env, baselines.make(env), seed=1, steps=150)
    np.testing.assert_array_equal(second, fresh)
    # and without the flag the state does carry over (the test can tell)
    carried = baselines.make(env)
    _actions(env, carried, seed=0, steps=150)
    assert not np.array_equal(_actions(env, carried, seed=1, steps=150, first_flag=False), fresh)


def _same_state(a, b):
    assert vars(a).keys() == vars(b).keys()
    for key, value in vars(a).items():
        if key == "_copies":
            continue
        other = vars(b)[key]
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(value, other, err_msg=key)
        elif isinstance(value, (int, float, bool, type(None))):
            assert value == other, key


@pytest.mark.parametrize("env_id", sorted(uact_gym.ENV_IDS))
def test_reset_restores_every_internal_state(env_id):
    """After some steps, ``reset()`` leaves every plain attribute as a fresh controller has it."""
    kwargs = {"task": "entry"} if env_id == "UAct/Diver-v0" else {}
    env = gym.make(env_id, **kwargs)
    controller = baselines.make(env)
    fresh = copy.deepcopy(controller)
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(controller.predict(obs)[0])
    controller.reset()
    _same_state(controller, fresh)


def test_batched_rows_restart_independently_and_reset_covers_the_copies():
    envs = [gym.make("UAct/Unicycle-v0") for _ in range(2)]
    controller = baselines.make(envs[0])
    obs = np.stack([env.reset(seed=s)[0] for env, s in zip(envs, (0, 1))])
    starts = np.array([True, True])
    for _ in range(50):
        actions, _ = controller.predict(obs, episode_start=starts)
        obs = np.stack([env.step(a)[0] for env, a in zip(envs, actions)])
        starts = np.array([False, False])
    # row 0 restarts, row 1 goes on: row 0 acts like a fresh controller, row 1 does not
    obs[0] = envs[0].reset(seed=5)[0]
    actions, _ = controller.predict(obs, episode_start=np.array([True, False]))
    assert actions.shape == (2, 1) and actions.dtype == np.float32
    np.testing.assert_array_equal(actions[0], baselines.make(envs[0]).predict(obs[0])[0])
    assert not np.array_equal(actions[1], baselines.make(envs[0]).predict(obs[1])[0])
    controller.reset()  # resets the per-row copies too
    actions, _ = controller.predict(obs)
    np.testing.assert_array_equal(actions[1], baselines.make(envs[0]).predict(obs[1])[0])


@pytest.mark.parametrize("flags", [np.array([True, False]), np.zeros((1, 1)), "yes", np.array([np.nan])])
def test_malformed_episode_start_is_refused(flags):
    env = gym.make("UAct/Unicycle-v0")
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="episode_start"):
        baselines.make(env).predict(obs, episode_start=flags)
