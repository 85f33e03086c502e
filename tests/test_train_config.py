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


@pytest.mark.parametrize("algo", ["tqc", "crossq"])
def test_sb3_contrib_algorithms_train_checkpoint_and_resume(tmp_path, algo):
    """A tiny TQC/CrossQ run from the real v1 entry (smaller buffer, early learning start)."""
    import json

    import yaml

    env_id = "UAct/Diver-v1"
    entry = {**trainer.load_hyperparams(env_id, algo), "buffer_size": 2000, "learning_starts": 150}
    entry["policy_kwargs"] = "dict(net_arch=[32, 32])"
    hyperparams = tmp_path / f"{algo}.yml"
    hyperparams.write_text(yaml.safe_dump({env_id: entry}))
    out = tmp_path / "run"
    common = ["--env", env_id, "--algo", algo, "--hyperparams", str(hyperparams), "--out", str(out),
              "--eval-freq", "150", "--checkpoint-freq", "150", "--eval-episodes", "1", "--no-progress"]
    first = trainer.train(trainer.parse_args(common + ["--timesteps", "300"]))
    assert first["timesteps"] == 300 and (out / "checkpoints" / "model_300_steps.zip").exists()
    assert (out / "checkpoints" / "model_replay_buffer_300_steps.pkl").exists()
    second = trainer.train(trainer.parse_args(common + ["--timesteps", "450", "--resume"]))
    assert second["resumed_from"] == 300 and second["timesteps"] == 450
    assert json.loads((out / "meta.json").read_text())["algo"] == algo
    assert [row[0] for row in json.loads((out / "eval" / "clock.json").read_text())] == [150, 300, 450]


def test_a_v1_id_without_its_own_entry_trains_from_its_systems_entry():
    assert trainer.load_hyperparams("UAct/HeavyTop-v1", "ppo") == trainer.load_hyperparams("UAct/HeavyTop-v0", "ppo")
    assert trainer.load_hyperparams("UAct/2kPi-v1", "tqc")["gamma"] == 0.997  # its own entry
    with pytest.raises(KeyError, match="no entry"):
        trainer.load_hyperparams("UAct/Nothing-v1", "ppo")


def test_imitation_alone_trains_no_rl_steps_and_records_its_rounds(tmp_path):
    meta = trainer.train(trainer.parse_args([
        "--env", "UAct/Unicycle-v1", "--algo", "td3", "--guide", "dagger", "--timesteps", "0", "--out", str(tmp_path),
        "--eval-episodes", "1", "--no-progress", "--env-kwarg", "episode_time=1.0",
        "--guide-kwarg", "demos=1", "--guide-kwarg", "rounds=1", "--guide-kwarg", "episodes_per_round=1",
        "--guide-kwarg", "gradient_steps=200"]))
    assert meta["timesteps"] == 0 and meta["guide"] == "dagger"
    rounds = meta["guide_record"]["rounds"]
    assert [r["beta"] for r in rounds] == [1.0, 0.5] and rounds[1]["samples"] > rounds[0]["samples"]
    assert len(meta["score"]["per_seed_success"]) == 1


def test_campaign_plans_one_run_per_guide_with_its_folder_and_arguments(tmp_path):
    import campaign

    args = campaign.parse_args(["--name", "g", "--envs", "UAct/CartPendulumSync-v1", "--algos", "td3",
                                "--guides", "none", "dagger", "--seeds", "0", "1", "--root", str(tmp_path),
                                "--guide-kwarg", "rounds=3"])
    units = campaign.plan_grid(args)
    assert [Path(u.out).name for u in units] == ["td3_seed0", "td3_seed1", "td3_dagger_seed0", "td3_dagger_seed1"]
    guided = trainer.parse_args(list(units[2].argv))
    assert guided.guide == "dagger" and guided.guide_overrides == {"rounds": 3} and guided.seed == 0
    assert trainer.parse_args(list(units[0].argv)).guide is None


@pytest.mark.parametrize("path", sorted((ROOT / "train" / "hyperparams").glob("*/*.yml")), ids=lambda p: p.parent.name)
def test_every_named_entry_builds_its_agent_on_its_wrapped_env(path):
    """The entries beside the defaults (tuned, randomized, finetune, entropy_zero, ...) are
    read, wrapped and built as train.py builds a run: a broken entry (a key its algorithm
    does not take) fails here, not after a campaign started, and the model holds its values."""
    import yaml
    from stable_baselines3.common.env_util import make_vec_env

    from uact_gym.agents.sb3 import algorithm_class

    algo = path.stem
    for env_id in yaml.safe_load(path.read_text()):
        run, algo_kwargs = trainer.split_hyperparams(trainer.load_hyperparams(env_id, algo, path))
        wrap = trainer.wrapper_factory(run.get("env_wrapper"))
        env = make_vec_env(lambda: wrap(gym.make(env_id)), n_envs=1)
        algo_kwargs = trainer.with_action_noise(algo_kwargs, env.action_space.shape[0])
        model = algorithm_class(algo)(run.get("policy", "MlpPolicy"), env, device="cpu", **algo_kwargs)
        assert model.action_space.shape == gym.make(env_id).action_space.shape
        for key in ("gamma", "tau", "target_entropy", "batch_size", "n_steps"):  # the entry's values, held
            if key in algo_kwargs:
                assert getattr(model, key) == pytest.approx(algo_kwargs[key]), (env_id, key)
        env.close()


@pytest.mark.parametrize("parse", ["train", "campaign"])
@pytest.mark.parametrize("flag", ["--eval-freq", "--checkpoint-freq", "--eval-episodes"])
def test_a_schedule_below_one_is_refused_naming_the_flag(parse, flag, capsys):
    # SB3 takes max(freq, 1): an --eval-freq of 0 evaluated at every step instead of never
    import campaign

    argv = ["--env", "UAct/2kPi-v1"] if parse == "train" else ["--name", "x", "--envs", "UAct/2kPi-v1"]
    with pytest.raises(SystemExit):
        (trainer if parse == "train" else campaign).parse_args(argv + [flag, "0"])
    assert f"{flag} must be at least 1" in capsys.readouterr().err
