"""train/campaign.py: a grid of tiny runs in parallel, one of them resumed by a second call."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import campaign  # noqa: E402

ENV = "UAct/HeavyTop-v0"
TINY_PPO = {ENV: {"n_timesteps": 256, "policy": "MlpPolicy", "n_envs": 1, "n_steps": 64, "batch_size": 32,
                  "n_epochs": 1, "policy_kwargs": "dict(net_arch=[16])",
                  "env_wrapper": [{"gymnasium.wrappers.RescaleAction": {"min_action": -1.0, "max_action": 1.0}}]}}


def _argv(tmp_path: Path, *extra: str) -> list[str]:
    hyper = tmp_path / "hyper"
    hyper.mkdir(exist_ok=True)
    (hyper / "ppo.yml").write_text(yaml.safe_dump(TINY_PPO))
    return ["--name", "tiny", "--envs", ENV, "--algos", "ppo", "--root", str(tmp_path / "runs"),
            "--hyperparams-dir", str(hyper), "--checkpoint-freq", "128", "--eval-freq", "1000000",
            "--eval-episodes", "1", "--env-kwarg", "episode_time=0.5", "--workers", "2", "--no-progress", *extra]


def _meta(tmp_path: Path, seed: int) -> dict:
    return json.loads((tmp_path / "runs" / "tiny" / "UAct_HeavyTop-v0" / f"ppo_seed{seed}" / "meta.json").read_text())


def test_campaign_trains_in_parallel_then_resumes_one_run(tmp_path, capsys):
    assert campaign.main(_argv(tmp_path, "--seeds", "0", "1", "--timesteps", "256")) == 0
    rows = json.loads((tmp_path / "runs" / "tiny" / "summary.json").read_text())
    assert [(r["seed"], r["status"], r["timesteps"]) for r in rows] == [(0, "trained", 256), (1, "trained", 256)]
    pids = {r["worker_pid"] for r in rows}
    assert len(pids) == 2 and os.getpid() not in pids  # two worker processes, not this one
    folder = tmp_path / "runs" / "tiny" / "UAct_HeavyTop-v0" / "ppo_seed0"
    assert (folder / "checkpoints" / "model_256_steps.zip").exists() and (folder / "model.zip").exists()
    assert "campaign tiny: 2 runs" in capsys.readouterr().out

    # the second call continues seed 0 from its 256-step checkpoint instead of starting again
    assert campaign.main(_argv(tmp_path, "--seeds", "0", "1", "--timesteps", "384", "--resume")) == 0
    resumed = _meta(tmp_path, 0)
    assert resumed["resumed_from"] == 256 and resumed["timesteps"] == 384
    assert [(s["from_timesteps"], s["to_timesteps"]) for s in resumed["sessions"]] == [(0, 256), (256, 384)]
    rows = json.loads((tmp_path / "runs" / "tiny" / "summary.json").read_text())
    assert [r["status"] for r in rows] == ["resumed", "resumed"]

    # a run at its budget is left alone by a further --resume
    assert campaign.main(_argv(tmp_path, "--seeds", "0", "--timesteps", "384", "--resume")) == 0
    assert _meta(tmp_path, 0)["sessions"] == resumed["sessions"]
    assert json.loads((tmp_path / "runs" / "tiny" / "summary.json").read_text())[0]["status"] == "complete"


def test_a_failing_run_is_reported_and_the_others_kept(tmp_path, capsys):
    # seed 1's folder already holds a run, so train.py refuses a fresh start there
    taken = tmp_path / "runs" / "tiny" / "UAct_HeavyTop-v0" / "ppo_seed1"
    taken.mkdir(parents=True)
    (taken / "model.zip").write_bytes(b"an earlier run")
    assert campaign.main(_argv(tmp_path, "--seeds", "0", "1", "--timesteps", "128")) == 1
    err = capsys.readouterr().err
    assert f"env {ENV}, algo ppo, seed 1" in err and "FileExistsError" in err
    rows = json.loads((tmp_path / "runs" / "tiny" / "summary.json").read_text())
    assert [(r["seed"], r["status"]) for r in rows] == [(0, "trained"), (1, "failed")]


def test_a_search_trains_the_default_entry_beside_its_trials_and_keeps_the_better(tmp_path, capsys):
    argv = _argv(tmp_path, "--optimize", "--timesteps", "128")
    assert campaign.main([*argv, "--trials", "1"]) == 0
    folder = tmp_path / "runs" / "tiny"
    record = json.loads((folder / "tuning.json").read_text())[f"{ENV}:ppo"]
    assert [t["number"] for t in record["trials"]] == [0] and record["budget_per_trial"] == 128
    default_meta = json.loads((folder / "UAct_HeavyTop-v0" / "ppo_default" / "meta.json").read_text())
    trial_meta = json.loads((folder / "UAct_HeavyTop-v0" / "ppo_trial0" / "meta.json").read_text())
    # the same budget (PPO stops at the first whole rollout past it: n_steps x n_envs differ by trial)
    assert default_meta["timesteps"] >= 128 and trial_meta["timesteps"] >= 128
    assert record["default_return"] == default_meta["score"]["mean_return"]
    assert record["best_return"] == trial_meta["score"]["mean_return"]
    assert "learning_rate" in record["search_space"]
    winner_is_trial = trial_meta["score"]["mean_return"] > default_meta["score"]["mean_return"]
    assert record["winner"] == ("trial 0" if winner_is_trial else "default")
    kept = yaml.safe_load((folder / "hyperparams" / "ppo.yml").read_text())[ENV]
    expected = "ppo_trial0" if winner_is_trial else "ppo_default"
    assert kept == yaml.safe_load((folder / "UAct_HeavyTop-v0" / expected / "hyperparams.yml").read_text())[ENV]

    # a second call with more trials continues the study; the default entry is not trained again
    assert campaign.main([*argv, "--trials", "2"]) == 0
    record = json.loads((folder / "tuning.json").read_text())[f"{ENV}:ppo"]
    assert [t["number"] for t in record["trials"]] == [0, 1]
    assert record["trials"][1]["params"] != record["trials"][0]["params"]  # a resumed study samples new points
    assert json.loads((folder / "UAct_HeavyTop-v0" / "ppo_default" / "meta.json").read_text()) == default_meta
    assert "2 trials at 128 steps" in capsys.readouterr().out

    import aggregate  # the search's table for the docs: the default entry and both trials, their returns

    table = aggregate.tuning_markdown(folder)
    assert f"| default | {default_meta['score']['mean_return']:.1f} |" in table
    assert f"| 0 | {trial_meta['score']['mean_return']:.1f} |" in table and "\n| 1 | " in table
