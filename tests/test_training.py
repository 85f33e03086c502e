"""Training entry point: a short run, a checkpoint, a resume, an evaluation; rl-zoo3 reads
our hyperparameter files; every shipped agent still reaches the score its file claims."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import train as trainer  # noqa: E402

import uact_gym  # noqa: E402
from uact_gym.evaluation.policies import load_sb3  # noqa: E402
from uact_gym.evaluation.rollout import run_episode  # noqa: E402

SHIPPED = sorted((ROOT / "train" / "agents").glob("*/*.json"))


def test_short_training_checkpoints_resumes_and_scores(tmp_path):
    common = ["--env", "UAct/Unicycle-v0", "--algo", "ppo", "--seed", "0", "--out", str(tmp_path),
              "--eval-freq", "1024", "--checkpoint-freq", "1024", "--eval-episodes", "1", "--no-progress",
              "--env-kwarg", "episode_time=2.0"]
    first = trainer.train(trainer.parse_args(common + ["--timesteps", "2048"]))
    assert first["timesteps"] == 2048 and first["resumed_from"] is None
    assert (tmp_path / "checkpoints" / "model_2048_steps.zip").exists()
    assert (tmp_path / "eval" / "evaluations.npz").exists()
    assert list((tmp_path / "tb").iterdir())  # TensorBoard logs
    second = trainer.train(trainer.parse_args(common + ["--timesteps", "4096", "--resume"]))
    assert second["resumed_from"] == 2048 and second["timesteps"] == 4096
    assert [x["to_timesteps"] for x in second["sessions"]] == [2048, 4096]  # both runs are accounted for
    assert second["wall_clock_s"] == pytest.approx(sum(x["wall_clock_s"] for x in second["sessions"]))
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert np.isfinite(meta["score"]["mean_return"]) and meta["command"].startswith("python")


def test_ship_copies_the_best_checkpoint_with_its_own_score(tmp_path, monkeypatch):
    out = tmp_path / "run"
    common = ["--env", "UAct/Unicycle-v0", "--algo", "ppo", "--seed", "0", "--out", str(out), "--timesteps", "2048",
              "--eval-freq", "1024", "--checkpoint-freq", "1024", "--eval-episodes", "1", "--no-progress",
              "--env-kwarg", "episode_time=2.0"]
    meta = trainer.train(trainer.parse_args(common))
    monkeypatch.setattr(trainer, "AGENTS_DIR", tmp_path / "agents")
    shipped = trainer.ship(out, meta, "best")
    record = json.loads(shipped.with_suffix(".json").read_text())
    assert record["shipped"] == "best evaluation checkpoint"
    assert shipped.read_bytes() == (out / "eval" / "best_model.zip").read_bytes()
    env = __import__("gymnasium").make("UAct/Unicycle-v0", episode_time=2.0)
    agent = load_sb3(shipped, env, "ppo")
    again = [run_episode(env, agent, seed=s).episode_return for s in record["score"]["seeds"]]
    np.testing.assert_allclose(again, record["score"]["per_seed_return"], rtol=1e-6)


def test_off_policy_resume_restores_replay_buffer(tmp_path):
    common = ["--env", "UAct/Unicycle-v0", "--algo", "sac", "--seed", "0", "--out", str(tmp_path),
              "--eval-freq", "400", "--checkpoint-freq", "400", "--eval-episodes", "1", "--no-progress",
              "--env-kwarg", "episode_time=1.0"]
    trainer.train(trainer.parse_args(common + ["--timesteps", "400"]))
    assert (tmp_path / "checkpoints" / "model_replay_buffer_400_steps.pkl").exists()
    resumed = trainer.train(trainer.parse_args(common + ["--timesteps", "800", "--resume"]))
    assert resumed["resumed_from"] == 400 and resumed["timesteps"] == 800


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_every_registered_env_has_hyperparameters(algo):
    table = yaml.safe_load((ROOT / "train" / "hyperparams" / f"{algo}.yml").read_text())
    for env_id in uact_gym.ENV_IDS:
        run, algo_kwargs = trainer.split_hyperparams(dict(table[env_id]))
        assert run["n_timesteps"] > 0 and "policy" in run


def test_rl_zoo3_reads_our_hyperparameter_files(tmp_path):
    pytest.importorskip("rl_zoo3")
    from rl_zoo3.exp_manager import ExperimentManager
    import argparse

    manager = ExperimentManager(argparse.Namespace(), "ppo", "UAct/Unicycle-v0", str(tmp_path),
                                config=str(ROOT / "train" / "hyperparams" / "ppo.yml"))
    hyperparams, _ = manager.read_hyperparameters()
    assert hyperparams["policy"] == "MlpPolicy"
    _, env_wrapper, _, _ = manager._preprocess_hyperparams(hyperparams)
    assert env_wrapper is not None  # the RescaleAction wrapper was understood
    import gymnasium as gym

    wrapped = env_wrapper(gym.make("UAct/Unicycle-v0"))
    np.testing.assert_array_equal(wrapped.action_space.high, [1.0])


@pytest.mark.parametrize("meta_path", SHIPPED, ids=[p.parent.name + "/" + p.stem for p in SHIPPED])
def test_shipped_agent_reaches_its_claimed_score(meta_path):
    import gymnasium as gym

    meta = json.loads(meta_path.read_text())
    env = gym.make(meta["env_id"], **meta["score"]["env_kwargs"])
    agent = load_sb3(meta_path.with_suffix(".zip"), env, meta["algo"])
    seeds = meta["score"]["seeds"][:3]
    returns = [run_episode(env, agent, seed=s).episode_return for s in seeds]
    claimed = meta["score"].get("per_seed_return")
    if claimed:
        np.testing.assert_allclose(returns, claimed[:3], rtol=1e-3)
    else:
        assert np.mean(returns) >= meta["score"]["mean_return"] - 0.05 * abs(meta["score"]["mean_return"])


def test_comparison_table_has_a_row_per_policy(tmp_path):
    import compare

    # two envs with different agents: the plot must cope with missing (env, algo) pairs
    table = compare.main(["--env", "UAct/Unicycle-v0", "--env", "UAct/2kPi-v0", "--episodes", "1", "--out", str(tmp_path)])
    rows = [line for line in table.splitlines() if line.startswith("| `UAct/Unicycle-v0`")]
    assert [r.split("|")[2].strip() for r in rows] == ["analytic", "ppo"]
    assert (tmp_path / "comparison.md").exists() and (tmp_path / "comparison.png").exists()
