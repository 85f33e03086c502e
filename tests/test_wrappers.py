"""Each wrapper does what its docstring says."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.wrappers import (ActionDelay, ActionNoise, ActuatorGain, Encoder, ObservationNoise, RandomizeParams,
                               RandomPushes, ResidualControl, TeacherAction)


class EchoEnv(gym.Env):
    """Observation = the action last applied (bounds ±2): shows exactly what reached the env."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
    action_space = gym.spaces.Box(-2.0, 2.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action):
        return np.asarray(action, np.float32), 0.0, False, False, {}


def test_randomize_params_draws_within_ranges_and_repeats_with_seed():
    env = RandomizeParams(gym.make("UAct/Unicycle-v0"), {"M": (0.8, 1.2), "r": (0.5, 2.0)})
    nominal = env.unwrapped.nominal_params
    drawn = []
    for seed in range(5):
        env.reset(seed=seed)
        p = env.unwrapped.params
        assert 0.8 * nominal.M <= p.M <= 1.2 * nominal.M and 0.5 * nominal.r <= p.r <= 2.0 * nominal.r
        drawn.append(p.M)
    assert len(set(drawn)) == 5
    env.reset(seed=2)
    assert env.unwrapped.params.M == drawn[2]


def test_randomize_params_rejects_unknown_names():
    with pytest.raises(ValueError, match="mass"):
        RandomizeParams(gym.make("UAct/Unicycle-v0"), {"mass": (0.9, 1.1)})


def test_observation_noise_has_the_requested_spread():
    env = ObservationNoise(EchoEnv(), std=[0.1, 0.5])
    env.reset(seed=0)
    samples = np.array([env.step(np.ones(2))[0] for _ in range(4000)])
    np.testing.assert_allclose(samples.mean(axis=0), 1.0, atol=0.03)
    np.testing.assert_allclose(samples.std(axis=0), [0.1, 0.5], rtol=0.05)


def test_action_noise_is_relative_to_the_bound():
    env = ActionNoise(EchoEnv(), std=0.05)
    env.reset(seed=0)
    applied = np.array([env.step(np.zeros(2))[0] for _ in range(4000)])
    np.testing.assert_allclose(applied.std(axis=0), 0.05 * 2.0, rtol=0.05)


def test_action_delay_applies_actions_late():
    env = ActionDelay(EchoEnv(), steps=3)
    env.reset(seed=0)
    seen = [env.step(np.full(2, k, np.float32))[0][0] for k in range(1, 8)]
    assert seen == [0, 0, 0, 1, 2, 3, 4]


def test_impulse_changes_momentum_by_its_size():
    """pymunk: a 10 N·s push on the unicycle's body changes the system's linear momentum
    by about 10 N·s (the ground contact takes nothing horizontally within one 1 ms step)."""
    env = gym.make("UAct/Unicycle-v0").unwrapped
    env.reset(seed=0, options={"state": np.zeros(4)})
    p0 = env.body.mass * env.body.velocity.x + env.wheel.mass * env.wheel.velocity.x
    env.apply_impulse(np.array([10.0, 0.0]))
    p1 = env.body.mass * env.body.velocity.x + env.wheel.mass * env.wheel.velocity.x
    assert p1 - p0 == pytest.approx(10.0, rel=1e-9)


def test_random_pushes_happen_at_the_requested_rate_and_disturb_the_state():
    env = RandomPushes(gym.make("UAct/Unicycle-v0", episode_time=20.0), magnitude=20.0, rate=2.0)
    controller = baselines.make(env)
    obs, _ = env.reset(seed=0)
    pushes, lean_rates = 0, []
    for _ in range(1000):
        obs, _, terminated, _, info = env.step(controller.predict(obs)[0])
        pushes += info["push"] is not None
        lean_rates.append(abs(obs[1]))
        assert not terminated
    assert 10 <= pushes <= 30  # Poisson mean 20 over 10 s
    assert max(lean_rates) > 0.05  # the pushes were felt


def test_residual_control_with_zero_residual_is_the_reference_controller():
    plain = gym.make("UAct/Unicycle-v0", scenario=1)
    residual = ResidualControl(gym.make("UAct/Unicycle-v0", scenario=1), scale=0.2)
    controller = baselines.make(plain)
    obs_a, _ = plain.reset(seed=0)
    obs_b, _ = residual.reset(seed=0)
    for _ in range(200):
        obs_a, *_ = plain.step(controller.predict(obs_a)[0])
        obs_b, _, _, _, info = residual.step(np.zeros(1))
    np.testing.assert_array_equal(obs_a, obs_b)
    assert residual.action_space.high[0] == pytest.approx(0.2 * plain.action_space.high[0])


def test_residual_is_added_to_the_reference_action():
    env = ResidualControl(gym.make("UAct/Unicycle-v0", scenario=1), scale=0.2)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([5.0]))
    assert info["residual_action"][0] == 5.0 and info["reference_action"].shape == (1,)


def test_teacher_action_is_what_the_controller_would_do():
    env = TeacherAction(gym.make("UAct/Unicycle-v0", scenario=1))
    twin = baselines.make(env)
    obs, info = env.reset(seed=0)
    for _ in range(50):
        expected, _ = twin.predict(obs)
        np.testing.assert_array_equal(info["teacher_action"], expected)
        obs, _, _, _, info = env.step(expected)


def test_randomize_params_redraws_combinations_the_model_rejects():
    """HeavyTop requires λᵢ > Jᵢ: with overlapping ranges some draws are invalid and must be
    redrawn, never passed to the env."""
    env = RandomizeParams(gym.make("UAct/HeavyTop-v0"), {"lambda1": (0.05, 1.0), "J1": (1.0, 10.0)})
    for seed in range(10):
        env.reset(seed=seed)
        p = env.unwrapped.params
        assert p.lambda1 > p.J1


# ------------------------------------------------ actions are checked on entry (issue 9, item 19)
def _unicycle_at_rest():
    return gym.make("UAct/Unicycle-v0")


def _applied_torque_step(wrapped, action):
    """Step ``wrapped`` and the plain env from the same start; True where the plain env
    with the bound torque ends in the same observation (so the bound was applied)."""
    plain = _unicycle_at_rest()
    wrapped.reset(seed=0)
    plain.reset(seed=0)
    obs, *_ = wrapped.step(action)
    bound = plain.action_space.high
    return np.array_equal(obs, plain.step(bound)[0])


@pytest.mark.parametrize("huge", [1e39, 1e300, np.float32(3e38)])
def test_action_noise_clips_a_finite_out_of_bound_action_like_the_env(huge):
    # std 0: nothing but the bound reaches the env (before: float32 overflow to inf, ValueError)
    assert _applied_torque_step(ActionNoise(_unicycle_at_rest(), std=0.0), np.array([huge]))


@pytest.mark.parametrize("huge", [1e39, 1e300])
def test_action_delay_clips_a_finite_out_of_bound_action_like_the_env(huge):
    assert _applied_torque_step(ActionDelay(_unicycle_at_rest(), steps=0), np.array([huge]))


@pytest.mark.parametrize("wrap", [lambda e: ActionDelay(e, steps=2), lambda e: ActionNoise(e, std=0.05),
                                  lambda e: RandomPushes(e, magnitude=20.0, rate=1e6)])
@pytest.mark.parametrize("bad, words", [(np.array([np.nan]), "finite"), (np.array([np.inf]), "finite"),
                                        (np.zeros(3), "shape"), ("abc", "action")])
def test_bad_action_is_refused_on_entry_and_changes_nothing(wrap, bad, words):
    env = wrap(_unicycle_at_rest())
    env.reset(seed=0)
    state, velocity = env.unwrapped.get_state(), tuple(env.unwrapped.body.velocity)
    with pytest.raises(ValueError, match=words):
        env.step(bad)
    np.testing.assert_array_equal(env.unwrapped.get_state(), state)  # no step
    assert tuple(env.unwrapped.body.velocity) == velocity  # and no push
    for _ in range(3):  # the queue holds no bad action: valid steps go on
        env.step(np.zeros(1))


def test_action_delay_refuses_nan_at_once_not_two_steps_later():
    env = ActionDelay(_unicycle_at_rest(), steps=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan]))


def test_residual_control_checks_the_residual():
    env = ResidualControl(_unicycle_at_rest(), scale=0.2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan]))
    _, _, _, _, info = env.step(np.array([1e300]))
    assert info["residual_action"][0] == pytest.approx(env.action_space.high[0])


@pytest.mark.parametrize("make", [
    lambda: ActionDelay(_unicycle_at_rest(), steps=float("inf")),
    lambda: ActionDelay(_unicycle_at_rest(), steps=float("nan")),
    lambda: ActionDelay(_unicycle_at_rest(), steps=True),
    lambda: ActionDelay(_unicycle_at_rest(), steps="2"),
    lambda: ActionNoise(gym.wrappers.ClipAction(_unicycle_at_rest()), std=0.1),  # infinite bounds
    lambda: ActionNoise(_unicycle_at_rest(), std="x"),
    lambda: ObservationNoise(_unicycle_at_rest(), std=1e39),  # inf once float32
    lambda: ResidualControl(_unicycle_at_rest(), scale=float("inf")),
    lambda: RandomizeParams(_unicycle_at_rest(), {"bearing_reaction": (0.9, 1.1)}),  # a true/false setting
    lambda: RandomizeParams(_unicycle_at_rest(), {"M": (0.9, float("inf"))}),
    lambda: RandomizeParams(_unicycle_at_rest(), {"M": ("a", 2)}),
    lambda: RandomizeParams(_unicycle_at_rest(), {"M": 1.1}),
])
def test_bad_wrapper_arguments_are_a_clear_value_error(make):
    with pytest.raises(ValueError):
        make()


def test_action_delay_works_before_the_first_reset_and_keeps_long_delays_cheap():
    env = ActionDelay(EchoEnv(), steps=2)
    assert [env.step(np.full(2, k, np.float32))[0][0] for k in (1, 2, 3)] == [0, 0, 1]
    long = ActionDelay(EchoEnv(), steps=10**12)  # zeros are counted, not stored
    long.reset(seed=0)
    assert long.step(np.ones(2))[0][0] == 0


def test_actuator_gain_scales_the_applied_action_exactly():
    env = ActuatorGain(EchoEnv(), factor=0.5)
    env.reset(seed=0)
    command = np.array([1.5, -0.25], np.float32)
    obs, _, _, _, info = env.step(command)
    np.testing.assert_array_equal(obs, 0.5 * command)
    np.testing.assert_array_equal(info["applied_action"], 0.5 * command.astype(np.float64))


def test_actuator_gain_above_one_is_clipped_where_the_env_clips():
    """On a uact_gym env the stronger actuator saturates at the bound, as the env would."""
    plain, strong = _unicycle_at_rest(), ActuatorGain(_unicycle_at_rest(), factor=1.5)
    bound = plain.action_space.high
    plain.reset(seed=0)
    strong.reset(seed=0)
    _, _, _, _, info = strong.step(0.9 * bound)
    np.testing.assert_array_equal(info["applied_action"], bound)
    half = ActuatorGain(_unicycle_at_rest(), factor=0.5)
    half.reset(seed=0)
    plain_obs = plain.step(0.3 * bound)[0]
    np.testing.assert_array_equal(half.step(0.6 * bound)[0], plain_obs)  # 0.5 × 0.6 = 0.3 of the bound


def test_encoder_reports_multiples_of_its_resolution_and_the_difference_quotient_as_rate():
    resolution = 0.000628
    plain = gym.make("UAct/Unicycle-v0")
    env = Encoder(gym.make("UAct/Unicycle-v0"), resolution=resolution, blocks={"lean": "lean_rate"})
    layout = plain.unwrapped.observation_layout
    lean, rate = layout.index("lean"), layout.index("lean_rate")
    others = [layout.index("wheel_speed"), layout.index("speed_command")]
    period = plain.unwrapped.control_period
    true_obs, _ = plain.reset(seed=3)
    obs, _ = env.reset(seed=3)
    previous = obs[lean]
    controller = baselines.make(plain)
    for _ in range(50):
        action = controller.predict(true_obs)[0]
        true_obs = plain.step(action)[0]
        obs = env.step(action)[0]
        counts = obs[lean] / resolution
        assert abs(counts - round(counts)) < 1e-3  # a whole number of counts (float32)
        assert abs(obs[lean] - true_obs[lean]) <= resolution / 2 + 1e-7
        assert obs[rate] == pytest.approx((float(obs[lean]) - float(previous)) / period, abs=1e-3)
        np.testing.assert_array_equal(obs[others], true_obs[others])  # the other blocks are untouched
        previous = obs[lean]


@pytest.mark.parametrize("make, words", [
    (lambda: Encoder(EchoEnv(), 0.001, {"lean": None}), "layout"),
    (lambda: Encoder(_unicycle_at_rest(), 0.001, {"tilt": None}), "tilt"),
    (lambda: Encoder(_unicycle_at_rest(), 0.001, {"lean_rate": None}), "rad"),
    (lambda: Encoder(_unicycle_at_rest(), 0.001, {"lean": "wheel_speed_x"}), "wheel_speed_x"),
    (lambda: Encoder(_unicycle_at_rest(), -0.001, {"lean": None}), "resolution"),
    (lambda: Encoder(_unicycle_at_rest(), 0.001, {}), "angle block"),
    (lambda: ActuatorGain(_unicycle_at_rest(), factor=float("nan")), "factor"),
    (lambda: ActuatorGain(_unicycle_at_rest(), factor=-1.0), "factor"),
])
def test_encoder_and_actuator_refuse_bad_arguments_by_name(make, words):
    with pytest.raises(ValueError, match=words):
        make()


def _residual_run(tmp_path, scale: float, guide: str = "residual"):
    """An untrained residual PPO agent saved as a training run leaves it (model.zip + meta.json)."""
    import json

    from stable_baselines3 import PPO

    residual_env = gym.wrappers.RescaleAction(ResidualControl(gym.make("UAct/Unicycle-v1"), scale=scale), -1.0, 1.0)
    model = PPO("MlpPolicy", residual_env, seed=0, policy_kwargs={"net_arch": [8], "log_std_init": 0.0})
    run = tmp_path / "ppo_residual_seed0"
    run.mkdir()
    model.save(run / "model.zip")
    (run / "meta.json").write_text(json.dumps({"algo": "ppo", "guide": guide, "guide_kwargs": {"scale": scale}}))
    return run / "model.zip"


def test_a_residual_run_loads_as_one_policy_acting_as_residual_control_does(tmp_path):
    from uact_gym.evaluation.policies import load_policy, load_sb3
    from uact_gym.evaluation.rollout import run_episode
    from uact_gym.wrappers import ResidualPolicy

    path = _residual_run(tmp_path, scale=0.3)
    env = gym.make("UAct/Unicycle-v1")
    policy = load_policy(str(path), env)
    assert isinstance(policy, ResidualPolicy)
    np.testing.assert_allclose(policy.high, 0.3 * env.action_space.high, rtol=1e-6)
    episode = run_episode(env, policy, seed=4)

    # the same agent inside ResidualControl, stepped by hand: the same states and applied actions
    wrapped = ResidualControl(gym.make("UAct/Unicycle-v1"), scale=0.3)
    agent = load_sb3(path, wrapped)
    obs, _ = wrapped.reset(seed=4)
    applied = []
    for _ in range(len(episode.actions)):
        obs, _, terminated, truncated, info = wrapped.step(agent.predict(obs, deterministic=True)[0])
        applied.append(info["reference_action"] + info["residual_action"])
        if terminated or truncated:
            break
    np.testing.assert_array_equal(np.asarray(applied, dtype=np.float32), episode.actions)
    np.testing.assert_array_equal(obs, episode.observations[-1])
    assert np.abs(episode.actions).max() > 0  # the untrained agent's residuals are not all zero

    # tables and the leaderboard name it by its run, not by its file
    from uact_gym.benchmark.scorecard import policy_method
    from uact_gym.evaluation.cli import policy_label

    assert policy_label(str(path)) == "ppo_residual_seed0" and policy_label("/some/where/agent.zip") == "agent"
    assert policy_method("UAct/Unicycle-v1", str(path)) == "ppo+residual"


def test_a_run_with_another_guide_loads_as_a_plain_agent_and_a_broken_record_is_named(tmp_path):
    from uact_gym.evaluation.policies import PolicyLoadError, load_policy
    from uact_gym.wrappers import ResidualPolicy

    env = gym.make("UAct/Unicycle-v1")
    other = tmp_path / "other"
    other.mkdir()
    plain = load_policy(str(_residual_run(other, 0.3, guide="dagger")), env)
    assert not isinstance(plain, ResidualPolicy)
    np.testing.assert_allclose(plain.high, env.action_space.high)  # it acts alone, over the whole bound
    broken = _residual_run(tmp_path, 0.3)
    (broken.parent / "meta.json").write_text("{not json")
    with pytest.raises(PolicyLoadError, match="meta.json"):
        load_policy(str(broken), env)
