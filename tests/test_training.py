"""Training entry point: a short run, a checkpoint, a resume, an evaluation; rl-zoo3 reads
our hyperparameter files; every shipped agent still reaches the score its file claims;
shipping never silently replaces a better agent; checkpoints are written atomically and
``--resume`` skips a truncated one."""

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import train as trainer  # noqa: E402

import uact_gym  # noqa: E402
from uact_gym.agents import zoo  # noqa: E402
from uact_gym.evaluation.policies import load_sb3  # noqa: E402
from uact_gym.evaluation.rollout import run_episode  # noqa: E402

SHIPPED = [folder / "meta.json" for folder in zoo.shipped_folders()]
#: a tiny PPO run: 2048 steps (4 envs), evaluations and checkpoints every 1024 steps
TINY = ["--env", "UAct/Unicycle-v0", "--algo", "ppo", "--seed", "0", "--eval-episodes", "1", "--no-progress",
        "--env-kwarg", "episode_time=2.0", "--checkpoint-freq", "1024"]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """(out folder, meta) of one tiny run, shared by the shipping tests (copy before changing it)."""
    out = tmp_path_factory.mktemp("tiny") / "run"
    meta = trainer.train(trainer.parse_args(TINY + ["--out", str(out), "--timesteps", "2048", "--eval-freq", "1024"]))
    return out, meta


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
    # a run already past the budget asked for is not touched (its newest checkpoint is not its final weights)
    final = (tmp_path / "model.zip").read_bytes()
    (tmp_path / "checkpoints" / "model_4096_steps.zip").unlink()
    assert trainer.train(trainer.parse_args(common + ["--timesteps", "3072", "--resume"])) == meta
    assert (tmp_path / "model.zip").read_bytes() == final and json.loads((tmp_path / "meta.json").read_text()) == meta


def test_a_killed_session_still_counts_when_the_run_resumes(tmp_path):
    """A session killed before its end leaves ``session.json`` (written with the checkpoints);
    the resumed run's meta.json counts it between the first and the last session."""
    common = ["--env", "UAct/Unicycle-v0", "--algo", "ppo", "--seed", "0", "--out", str(tmp_path),
              "--eval-freq", "1024", "--checkpoint-freq", "1024", "--eval-episodes", "1", "--no-progress",
              "--env-kwarg", "episode_time=2.0"]
    first = trainer.train(trainer.parse_args(common + ["--timesteps", "2048"]))
    assert not (tmp_path / "session.json").exists()  # a normal end folds it into meta.json
    killed = {"command": "python train.py (killed)", "from_timesteps": 2048, "to_timesteps": 3072,
              "wall_clock_s": 100.0, "cpu_s": 90.0}
    (tmp_path / "session.json").write_text(json.dumps(killed))
    second = trainer.train(trainer.parse_args(common + ["--timesteps", "4096", "--resume"]))
    assert [x["to_timesteps"] for x in second["sessions"]] == [2048, 3072, 4096]
    assert second["sessions"][1]["interrupted"] is True
    assert second["cpu_s"] == pytest.approx(first["cpu_s"] + 90.0 + second["sessions"][2]["cpu_s"], abs=0.11)
    assert not (tmp_path / "session.json").exists()


def test_ship_copies_the_best_checkpoint_with_its_own_score(tmp_path, tiny_run, capsys):
    out, meta = tiny_run
    shipped = trainer.ship(out, meta, "best", agents_dir=tmp_path / "agents")
    assert shipped == zoo.model_path("UAct/Unicycle-v0", "ppo", tmp_path / "agents")
    record = json.loads((shipped.parent / "meta.json").read_text())
    assert record["shipped"] == "best evaluation checkpoint"
    assert record["shipped_step"] in (1024, 2048)
    # the observation trained on, from the env (loading compares it with the env's)
    assert record["observation_layout"] == zoo.training_layout({"env_id": "UAct/Unicycle-v0", "env_kwargs": {"episode_time": 2.0}})
    assert [b["name"] for b in record["observation_layout"]["blocks"]][0] == "lean"
    assert f"shipped the best evaluation checkpoint (step {record['shipped_step']:,} of 2,048" in capsys.readouterr().out
    assert shipped.read_bytes() == (out / "eval" / "best_model.zip").read_bytes()
    card = (shipped.parent / "README.md").read_text()  # --ship writes the model card and rl-zoo3 files
    assert f"saved at step {record['shipped_step']:,}" in card and "RescaleAction" in card
    assert (shipped.parent / "UAct-Unicycle-v0" / "config.yml").is_file()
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


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "tqc", "crossq"])
def test_a_later_version_without_its_own_entry_trains_from_the_newest_earlier_one(algo):
    # 2kPi-v2 changes only the episode end: v1's entry (gamma for the swing-up's horizon), not v0's
    v1 = trainer.load_hyperparams("UAct/2kPi-v1", algo)
    assert trainer.load_hyperparams("UAct/2kPi-v2", algo) == v1
    assert v1["gamma"] != trainer.load_hyperparams("UAct/2kPi-v0", algo)["gamma"]


def test_the_entropy_zero_sac_entries_do_not_charge_for_staying_alive():
    """The file's reason to exist (its header): an entropy target of at least 0 nats, so
    SAC's entropy bonus is not a per-step cost that makes ending the episode optimal (that
    SAC builds with it and holds it: test_train_config's named-entry test)."""
    path = ROOT / "train" / "hyperparams" / "entropy_zero" / "sac.yml"
    for env_id in ("UAct/2kPi-v1", "UAct/CartPendulumSync-v1", "UAct/SphericalPendulum-v1"):
        entry = trainer.load_hyperparams(env_id, "sac", path)
        assert entry.get("target_entropy", -1.0) >= 0.0 and entry["ent_coef"] == "auto", env_id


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


def test_ship_records_the_methods_other_seeds_and_the_card_shows_them(tmp_path, tiny_run):
    out, meta = tiny_run
    campaign = tmp_path / "campaign"
    mine = campaign / "ppo_seed0"
    shutil.copytree(out, mine)
    for name, changes in (("ppo_seed1", {"seed": 1}), ("ppo_seed2", {"seed": 2, "env_kwargs": {"episode_time": 3.0}}),
                          ("sac_seed0", {"algo": "sac"})):
        (campaign / name).mkdir()
        score = dict(meta["score"], success_rate=0.5, mean_return=-1.0)
        (campaign / name / "meta.json").write_text(json.dumps({**meta, **changes, "score": score}))
    shipped = trainer.ship(mine, meta, "best", agents_dir=tmp_path / "agents")
    record = json.loads((shipped.parent / "meta.json").read_text())
    # only seed 1 is the same method on the same env: seed 2 had other env kwargs, sac_seed0 another algorithm
    assert [r["seed"] for r in record["sibling_runs"]] == [1] and record["sibling_runs"][0]["success_rate"] == 0.5
    n = len(meta["score"]["seeds"])
    assert f"seed 1: success {round(0.5 * n)}/{n}, mean return -1.0" in (shipped.parent / "README.md").read_text()



@pytest.mark.parametrize("meta_path", SHIPPED, ids=[p.parent.parent.name + "/" + p.parent.name for p in SHIPPED])
def test_shipped_agent_reaches_its_claimed_score(meta_path):
    import gymnasium as gym

    meta = json.loads(meta_path.read_text())
    env = gym.make(meta["env_id"], **meta["score"]["env_kwargs"])
    agent = load_sb3(zoo.model_path(meta["env_id"], meta["algo"]), env, meta["algo"])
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


def test_ship_refuses_to_replace_a_shipped_agent_that_scores_better(tmp_path, tiny_run, capsys):
    """The incident: a 300k-step agent replaced by a 2k-step one without a word."""
    out, meta = tiny_run
    agents = tmp_path / "agents"
    real = zoo.agent_dir("UAct/Unicycle-v0", "ppo")
    shutil.copytree(real, zoo.agent_dir("UAct/Unicycle-v0", "ppo", agents))
    target = zoo.model_path("UAct/Unicycle-v0", "ppo", agents)
    before = target.read_bytes()
    with pytest.raises(trainer.ShipError, match="scores better.*--force"):
        trainer.ship(out, meta, "best", agents_dir=agents)
    assert target.read_bytes() == before
    assert json.loads((target.parent / "meta.json").read_text())["timesteps"] > 100_000
    trainer.ship(out, meta, "best", agents_dir=agents, force=True)
    assert target.read_bytes() == (out / "eval" / "best_model.zip").read_bytes()
    assert "--force: replacing a shipped agent that scores better" in capsys.readouterr().out


def test_ship_best_without_any_evaluation_refuses_and_final_ships_the_last_weights(tmp_path):
    out, agents = tmp_path / "run", tmp_path / "agents"
    args = TINY + ["--out", str(out), "--timesteps", "2048", "--eval-freq", "100000", "--ship", "--agents-dir", str(agents)]
    with pytest.raises(trainer.ShipError, match="no periodic evaluation ran.*--ship-model final"):
        trainer.train(trainer.parse_args(args))
    assert not (out / "eval" / "best_model.zip").exists() and not agents.exists()
    meta = json.loads((out / "meta.json").read_text())  # the run itself is kept
    shipped = trainer.ship(out, meta, "final", agents_dir=agents)
    record = json.loads((shipped.parent / "meta.json").read_text())
    assert record["shipped"] == "final weights" and record["shipped_step"] == meta["timesteps"] == 2048
    assert shipped.read_bytes() == (out / "model.zip").read_bytes()


def test_a_fresh_run_refuses_a_folder_that_holds_one(tmp_path):
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "model_1024_steps.zip").write_bytes(b"an earlier run")
    with pytest.raises(FileExistsError, match="--resume"):
        trainer.train(trainer.parse_args(TINY + ["--out", str(tmp_path), "--timesteps", "1024"]))


def test_resume_skips_a_truncated_checkpoint_and_keeps_the_evaluation_record(tmp_path, tiny_run):
    out = tmp_path / "run"
    shutil.copytree(tiny_run[0], out)
    newest = out / "checkpoints" / "model_2048_steps.zip"
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 2])  # killed mid-write by a plain save
    with pytest.warns(UserWarning, match="model_2048_steps.zip does not load"):
        meta = trainer.train(trainer.parse_args(TINY + ["--out", str(out), "--timesteps", "3072", "--eval-freq", "1024",
                                                        "--resume"]))
    assert meta["resumed_from"] == 1024 and meta["timesteps"] == 3072
    with np.load(out / "eval" / "evaluations.npz") as record:  # the first session's evaluation at 1024 is kept
        assert list(record["timesteps"]) == [1024, 2048, 3072]


class Killed(Exception):
    pass


def test_checkpoints_are_written_atomically(tmp_path, monkeypatch):
    """A save killed halfway leaves no checkpoint file behind (SB3's own callback would
    leave a truncated model_2048_steps.zip that --resume then picks first)."""
    from stable_baselines3 import PPO

    real_save = PPO.save

    def dying_save(self, path, *args, **kwargs):
        if self.num_timesteps >= 2048:
            half = b"PK\x03\x04 half a zip"
            path.write(half) if hasattr(path, "write") else Path(path).with_suffix(".zip").write_bytes(half)
            raise Killed
        return real_save(self, path, *args, **kwargs)

    monkeypatch.setattr(PPO, "save", dying_save)
    with pytest.raises(Killed):
        trainer.train(trainer.parse_args(TINY + ["--out", str(tmp_path), "--timesteps", "2048", "--eval-freq", "100000"]))
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["model_1024_steps.zip"]
    monkeypatch.setattr(PPO, "save", real_save)
    assert PPO.load(tmp_path / "checkpoints" / "model_1024_steps.zip").num_timesteps == 1024


def test_an_atomic_write_that_fails_keeps_the_old_file(tmp_path):
    from uact_gym.agents import files

    path = files.write_json(tmp_path / "meta.json", {"steps": 1})

    def fail(f):
        f.write(b'{"steps": ')
        raise Killed

    with pytest.raises(Killed):
        files.write_atomically(path, fail)
    assert json.loads(path.read_text()) == {"steps": 1} and [p.name for p in tmp_path.iterdir()] == ["meta.json"]


def test_resume_accepts_a_checkpoint_whose_observation_bounds_differ(tmp_path, tiny_run):
    """An env whose observation bounds changed (not its shapes) still resumes its checkpoints."""
    import gymnasium as gym
    from uact_gym.agents.sb3 import recorded_spaces, rewrite_recorded_spaces

    out = tmp_path / "run"
    shutil.copytree(tiny_run[0], out)
    newest = out / "checkpoints" / "model_2048_steps.zip"
    observation_space, action_space = recorded_spaces(newest)
    rewrite_recorded_spaces(newest, gym.spaces.Box(-7.0, 7.0, observation_space.shape, np.float32), action_space)
    meta = trainer.train(trainer.parse_args(TINY + ["--out", str(out), "--timesteps", "4096", "--eval-freq", "1024",
                                                    "--resume"]))
    assert meta["resumed_from"] == 2048
