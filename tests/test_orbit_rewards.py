"""The orbit tasks' shaped rewards (``"approach"``, ``"swing"``, ``"swing_approach"``,
``"upright_swing"``, ``"upright_measured"``): a signal from the start on (approach), nothing
for a pendulum at rest (swing, swing_approach) or only the uprightness term (upright_*),
never below 0, and the reference controller's orbit earns nearly the most per step under
each; the measured gate opens for the requested swing only."""

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the envs)
from uact_gym.evaluation.policies import load_policy

ORBIT_IDS = ("UAct/CartPendulumSync-v1", "UAct/SphericalPendulum-v1")
REWARDS = {"approach": {"approach", "orbit", "force"}, "swing": {"swing", "orbit", "force"},
           "swing_approach": {"approach", "orbit", "force"}, "upright_swing": {"upright", "swing", "force"},
           "upright_measured": {"upright", "swing", "force"}}


def _episode(env, policy, seed):
    """(rewards, reward terms per step, the last info) of one episode."""
    obs, info = env.reset(seed=seed)
    if policy is not None and hasattr(policy, "reset"):
        policy.reset()
    rewards, terms, done = [], [], False
    while not done:
        action = policy.predict(obs)[0] if policy is not None else env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        terms.append(info["reward_terms"])
        done = terminated or truncated
    return np.array(rewards), terms, info


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_start_spread_gets_a_signal_the_default_orbit_term_does_not_give(env_id):
    approach, default = gym.make(env_id, reward="approach").unwrapped, gym.make(env_id).unwrapped
    zero = np.zeros(approach.action_space.shape, np.float32)
    default_orbit, approach_terms = [], []
    for seed in range(40):
        _, info = approach.reset(seed=seed)
        default.reset(seed=seed)
        approach_terms.append(approach._reward(info["state"], zero)[1]["approach"])
        default_orbit.append(default._reward(info["state"], zero)[1]["orbit"])
    # most starts lie where the default's orbit term is nil (the transverse distance ≈ 1 there)
    assert np.mean(np.array(default_orbit) < 1e-3) > 0.5
    assert min(approach_terms) > 0.03  # 0.3 e^(-d): d < 2.3 over the start spread


@pytest.mark.parametrize("reward", REWARDS)
@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_every_reward_lies_in_0_1_and_is_its_terms_sum_so_ending_early_never_pays(env_id, reward):
    env = gym.make(env_id, reward=reward)
    env.action_space.seed(3)
    for seed in range(3):  # random bang-bang-ish forces: the pendulums fall within a second
        rewards, terms, info = _episode(env, None, seed)
        assert info.get("failure") == "pendulum fell"
        assert np.all(rewards >= 0.0) and np.all(rewards <= 1.0)
        for value, step_terms in zip(rewards, terms):
            assert set(step_terms) == REWARDS[reward]
            assert step_terms["force"] <= 0.0
            assert value == pytest.approx(sum(step_terms.values()), abs=1e-12)


@pytest.mark.parametrize("reward", REWARDS)
@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_reference_controller_earns_nearly_the_most_once_on_the_orbit(env_id, reward):
    env = gym.make(env_id, reward=reward)
    rewards, _, info = _episode(env, load_policy("analytic", env), seed=0)
    assert info["is_success"] and len(rewards) == env.unwrapped.max_episode_steps
    last_period = env.unwrapped.steps_for(env.unwrapped.task.period)
    assert rewards[-last_period:].mean() > 0.9  # the most any step can earn is 1
    # and far from it at the start: the reward ranks the approach (upright_swing pays its
    # uprightness term, ≈ 0.3, at any upright state)
    assert rewards[:10].mean() < (0.45 if reward.startswith("upright") else 0.15)


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_holding_the_pendulum_upright_and_still_earns_nearly_nothing_only_under_swing(env_id):
    """The upright equilibrium at rest, with every cart or the puck at the origin: in the
    transverse metric it lies (2π A / T)² from the orbit (the reduced dynamics' invariant
    I ≈ ω²(a² − A²) at a = 0), so the distance-based rewards pay it most of a step's worth;
    the swing gate, whose error is 1 at rest, pays e^(−1/0.2) of it."""
    probe = gym.make(env_id).unwrapped
    probe.reset(seed=0)
    rest = np.zeros(len(probe.state_names))
    task = probe.task
    assert probe.orbit.orbit_distance(rest) == pytest.approx((2 * np.pi * task.amplitude / task.period) ** 2, rel=0.01)
    zero = np.zeros(probe.action_space.shape, np.float32)
    earned = {}
    for reward in ("upright_orbit", *REWARDS):
        env = gym.make(env_id, reward=reward).unwrapped
        env.reset(seed=0)
        earned[reward] = env._reward(rest, zero)[0]
    assert earned["upright_orbit"] > 0.6 and earned["approach"] > 0.6
    distance = probe.orbit.orbit_distance(rest)
    assert earned["swing"] == pytest.approx(np.exp(-1 / 0.2) * (0.3 + 0.7 * np.exp(-distance / 0.1)), rel=1e-9)
    assert earned["swing"] < 0.01
    gate = np.exp(-1 / 0.2)  # swing_approach: the approach reward's worth of rest, gated
    assert earned["swing_approach"] == pytest.approx(gate * earned["approach"], rel=1e-9)
    # upright_swing: staying up pays its 0.3 (as the default's upright term), the swing term
    # almost nothing: the hover earns less than a third of what the orbit does
    assert 0.3 < earned["upright_swing"] < 0.31
    assert 0.3 < earned["upright_measured"] < 0.31  # no swing measured: its error is 1


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_under_swing_approach_a_swing_far_from_the_orbit_shape_earns_less(env_id):
    """The requested swing with the carts (the puck) moved 1.5 m off the constraint: the
    gate is the same (the swing angles and rates are), so ``"swing"`` pays it as much as at
    the orbit's shape bar its narrow orbit term, while ``"swing_approach"``'s broad term
    takes e^(−Δd/approach_scale) off it."""
    probe = gym.make(env_id).unwrapped
    probe.reset(seed=0)
    on_orbit = probe.orbit.state(0.0)
    shifted = on_orbit.copy()
    shifted[0] += 1.5  # the first cart's (the puck's x₁) position, m: not the swing angle
    zero = np.zeros(probe.action_space.shape, np.float32)
    paid = {}
    for reward in ("swing", "swing_approach"):
        env = gym.make(env_id, reward=reward).unwrapped
        env.reset(seed=0)
        paid[reward] = (env._reward(on_orbit, zero)[1], env._reward(shifted, zero)[1])
    swing_on, swing_off = paid["swing"]
    assert swing_off["swing"] == pytest.approx(swing_on["swing"], rel=1e-9) and swing_on["swing"] > 0.29
    approach_on, approach_off = paid["swing_approach"]
    assert approach_on["approach"] > 0.29
    assert approach_off["approach"] < 0.3 * approach_on["approach"]  # d ≥ 1.5 there: e^(−1.5) ≈ 0.22


@pytest.mark.parametrize("reward", REWARDS)
def test_an_effort_weight_that_could_make_the_reward_negative_is_refused(reward):
    with pytest.raises(ValueError, match="force_cost"):
        gym.make("UAct/CartPendulumSync-v1", reward=reward, force_cost=1.5)
    gym.make("UAct/CartPendulumSync-v1", force_cost=1.5)  # the default reward subtracts it: allowed


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_measured_swing_of_the_controller_is_the_requested_one_and_a_fall_measures_none(env_id):
    """``measured_swing()`` (the held success's turning-point meter): on the controller's
    orbit every pendulum's amplitude and period lie within the task's success tolerances of
    the requested ones; a pendulum that falls within a second makes no full cycle, so no
    period is measured."""
    env = gym.make(env_id)
    _episode(env, load_policy("analytic", env), seed=0)
    task, swing = env.unwrapped.task, env.unwrapped.measured_swing()
    for amplitude, period in zip(swing["amplitude"], swing["period"]):
        assert abs(amplitude - task.amplitude) < task.success_amplitude * task.amplitude
        assert abs(period - task.period) < task.success_period * task.period
    env.action_space.seed(3)
    _, _, info = _episode(env, None, seed=1)
    assert info.get("failure") == "pendulum fell"
    assert set(env.unwrapped.measured_swing()["period"]) == {None}
    with pytest.raises(ValueError, match="success=\"held\""):
        gym.make(env_id.replace("-v1", "-v0")).unwrapped.measured_swing()


def _fed_meter_error(env_id, amplitude, period, seconds):
    """``_measured_swing_error`` of an env whose meter was fed θᵢ(t) = amplitude · sin(2πt/period)
    (rad, every swing angle alike) at the control period for ``seconds``, then that many
    seconds of rest at θ = 0 when ``seconds`` is a pair ``(swinging, resting)``."""
    env = gym.make(env_id, reward="upright_measured").unwrapped
    env.reset(seed=0)
    swinging, resting = seconds if isinstance(seconds, tuple) else (seconds, 0.0)
    count = len(env.measured_swing()["amplitude"])
    dt = env.control_period
    steps = env.steps_for(swinging)
    for k in range(1, steps + env.steps_for(resting) + 1):
        env.time = k * dt
        angle = amplitude * np.sin(2 * np.pi * env.time / period) if k <= steps else 0.0
        env._swings.update(env.time, [angle] * count)
    return env._measured_swing_error()


@pytest.mark.parametrize("env_id", ORBIT_IDS)
def test_the_measured_gate_opens_for_the_requested_swing_only(env_id):
    """The gate of ``"upright_measured"`` reads the turning points: the requested sinusoid
    (0.2 rad at 5 s) reads an error of the sampling's order; the gate-gaming motion measured
    under ``"upright_swing"`` (0.1 rad at 1.6 s, which the reduced-orbit gate read as ≈ 0.15
    rad) reads its true errors, (0.5 + 0.68)/2; the requested swing stopped for a period
    reads 1, as rest does."""
    task = gym.make(env_id).unwrapped.task
    assert (task.amplitude, task.period) == (0.2, 5.0)
    assert _fed_meter_error(env_id, 0.2, 5.0, 12.0) < 0.01  # 10 ms samples: peaks within 0.02 %, turns within 10 ms
    assert _fed_meter_error(env_id, 0.1, 1.6, 12.0) == pytest.approx(0.5 * (0.5 + 3.4 / 5.0), abs=0.01)
    assert _fed_meter_error(env_id, 0.2, 5.0, (12.0, 5.0)) == 1.0


def test_the_measured_gate_needs_the_held_success():
    with pytest.raises(ValueError, match="upright_measured.*success='held'"):
        gym.make("UAct/CartPendulumSync-v0", reward="upright_measured")
