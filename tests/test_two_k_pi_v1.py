"""``UAct/2kPi-v1``: the upright-gated reward and the held success of the three tasks.

The reward is recomputed here from the observation (u's vertical component) and from
``-v0``'s terms of the same episode; the returns' order is that of the task (the
reference controller above hanging still and above leaving the workspace), while ``-v0``
pays hanging still 0.38 per step. The cycle's success needs the upright hold as well as
the rest hanging at its end."""

import math

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import baselines
from uact_gym.baselines.flatness_tracking import make_two_k_pi_controller
from uact_gym.models import two_k_pi as model


def _episode(env_id, policy, seed=0, **kwargs):
    """Rewards, reward terms, observations and the last info of one episode of ``policy``
    (``"reference"``, ``"zero"``, ``"leave"`` — the base turning at 6 rad/s, S leaves the
    workspace sideways —, ``"random"`` or a controller)."""
    env = gym.make(env_id, **kwargs)
    controller = baselines.make(env) if policy == "reference" else policy if not isinstance(policy, str) else None
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rewards, terms, observations, done = [], [], [obs], False
    while not done:
        if controller is not None:
            action = controller.predict(obs, episode_start=len(rewards) == 0)[0]
        elif policy == "zero":
            action = np.zeros(3)
        elif policy == "leave":
            action = np.array([6.0, 0.0, 0.0])
        else:
            action = rng.uniform(env.action_space.low, env.action_space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        terms.append(info["reward_terms"])
        observations.append(obs)
        done = terminated or truncated
    return np.array(rewards), terms, observations, info


def test_the_v1_reward_is_the_v0_terms_gated_by_the_uprightness_factor():
    rewards, terms, observations, _ = _episode("UAct/2kPi-v1", "random", seed=3)
    _, terms_v0, observations_v0, _ = _episode("UAct/2kPi-v0", "random", seed=3)
    assert len(terms) == len(terms_v0) > 50
    for reward, t, t0, obs, obs0 in zip(rewards, terms, terms_v0, observations[1:], observations_v0[1:]):
        np.testing.assert_array_equal(obs, obs0)  # the reward changes no dynamics
        f = (1.0 + float(obs[8])) / 2.0  # uprightness from the observed u_z (float32)
        assert math.isclose(t["upright"], 0.6 * f, abs_tol=1e-6)
        assert t["upright"] == t0["upright"]
        assert math.isclose(t["position"], t0["position"] * t["upright"] / 0.6, rel_tol=1e-12, abs_tol=1e-15)
        assert math.isclose(t["effort"], t0["effort"] * t["upright"] / 0.6, rel_tol=1e-12, abs_tol=1e-15)
        assert 0.0 <= reward <= 1.0 and math.isclose(reward, sum(t.values()), rel_tol=1e-12)


def test_under_the_v1_reward_the_task_beats_hanging_and_leaving_and_v0_paid_hanging():
    ret = {p: _episode("UAct/2kPi-v1", p)[0].sum() for p in ("reference", "zero", "leave")}
    ret_v0 = {p: _episode("UAct/2kPi-v0", p)[0].sum() for p in ("zero",)}
    steps = 1000
    assert ret["zero"] < 0.001 * steps                       # hanging still earns nothing
    assert ret["leave"] < 0.01 * steps                       # and so does leaving early
    assert ret["reference"] > 0.75 * steps                   # the swing-up and hold ≈ 1 per step upright
    assert ret_v0["zero"] > 0.35 * steps                     # v0: hanging earned 0.38 per step


@pytest.mark.parametrize("task", ["stabilize", "cycle"])
def test_the_reference_controller_succeeds_on_every_task_and_doing_nothing_does_not(task):
    _, _, _, info = _episode("UAct/2kPi-v1", "reference", task=task)
    window = model.CYCLE_REST_WINDOW if task == "cycle" else 1.0
    assert info["is_success"] and info["metrics"]["held_time"] >= window
    _, _, _, info = _episode("UAct/2kPi-v1", "zero", task=task)
    assert not info["is_success"]
    if task == "cycle":  # it hangs at O at the end, which alone is not the cycle
        assert info["metrics"]["held_time"] == 0.0 and abs(math.pi - info["metrics"]["tilt"]) < 0.05


def test_a_cycle_that_drops_the_pendulum_before_the_hold_ends_fails_though_it_ends_hanging_at_o():
    env = gym.make("UAct/2kPi-v1", task="cycle")
    base = env.unwrapped
    # the reference of a cycle with a 1 s hold: it falls 1 s early and rests hanging from 3.5 s
    early = make_two_k_pi_controller(base.params, model.Task(name="cycle", hold_time=1.0), baselines.control_spec(base))
    _, _, _, info = _episode("UAct/2kPi-v1", early, task="cycle")
    assert "failure" not in info
    assert info["metrics"]["tilt"] > math.pi - 0.05 and info["metrics"]["s_distance"] < 0.05  # on target at the end
    assert not info["is_success"] and info["metrics"]["held_time"] == 0.0
    _, _, _, info_v0 = _episode("UAct/2kPi-v0", early, task="cycle")
    assert info_v0["is_success"]  # v0's last-step criterion cannot tell


def test_the_cycle_held_success_needs_an_upright_hold():
    with pytest.raises(ValueError, match="hold_time"):
        gym.make("UAct/2kPi-v1", task="cycle", hold_time=0.0)
    with pytest.raises(ValueError, match="reward"):
        gym.make("UAct/2kPi-v0", reward="gated")
