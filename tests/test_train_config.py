"""``train/train.py`` reads rl-zoo3 hyperparameter entries as rl-zoo3 does: run settings
apart from algorithm kwargs, ``lin_<x>`` as a schedule falling linearly from x to 0 over
training (SB3 calls it with the progress remaining, 1 → 0), ``policy_kwargs`` strings
evaluated, ``env_wrapper`` entries applied with their kwargs."""

import sys
from pathlib import Path

import gymnasium as gym
import pytest
import torch.nn as nn

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import train as trainer  # noqa: E402

import uact_gym  # noqa: E402,F401
from uact_gym.wrappers import ActionDelay, ObservationNoise  # noqa: E402


def test_run_settings_and_algorithm_kwargs_are_split():
    entry = {"n_timesteps": 1e5, "policy": "MlpPolicy", "n_envs": 4, "env_kwargs": {"scenario": 1},
             "batch_size": 64, "gamma": 0.98, "train_freq": [1, "episode"],
             "policy_kwargs": "dict(net_arch=[32, 32], activation_fn=nn.Tanh)"}
    run, algo = trainer.split_hyperparams(entry)
    assert run == {"n_timesteps": 1e5, "policy": "MlpPolicy", "n_envs": 4, "env_kwargs": {"scenario": 1}}
    assert set(algo) == {"batch_size", "gamma", "train_freq", "policy_kwargs"}
    assert algo["train_freq"] == (1, "episode")
    assert algo["policy_kwargs"] == {"net_arch": [32, 32], "activation_fn": nn.Tanh}


@pytest.mark.parametrize("key", ["learning_rate", "clip_range"])
def test_linear_schedules_fall_from_their_value_to_zero(key):
    _, algo = trainer.split_hyperparams({key: "lin_3e-4"})
    schedule = algo[key]
    assert schedule(1.0) == pytest.approx(3e-4, rel=1e-12)   # start of training
    assert schedule(0.25) == pytest.approx(7.5e-5, rel=1e-12)
    assert schedule(0.0) == 0.0                               # end of training


def test_a_constant_rate_stays_a_number():
    _, algo = trainer.split_hyperparams({"learning_rate": 3e-4, "clip_range": 0.2})
    assert algo == {"learning_rate": 3e-4, "clip_range": 0.2}


def test_normalize_is_refused_with_a_clear_message():
    with pytest.raises(ValueError, match="normalize"):
        trainer.split_hyperparams({"normalize": True})


def test_env_wrappers_are_applied_in_order_with_their_kwargs():
    wrap = trainer.wrapper_factory([{"uact_gym.wrappers.ActionDelay": {"steps": 3}},
                                    {"uact_gym.wrappers.ObservationNoise": {"std": 0.25}}])
    env = wrap(gym.make("UAct/Unicycle-v0"))
    assert isinstance(env, ObservationNoise) and env.std.tolist() == [0.25] * 4
    assert isinstance(env.env, ActionDelay) and env.env.delay == 3
    assert trainer.wrapper_factory(None)(env) is env
