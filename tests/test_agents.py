"""Shipped agents outside this project's scripts: any SB3/sb3-contrib zip is recognized,
the public loader acts in physical units, the model card's plain-SB3 lines and rl-zoo3's
``enjoy`` run them with the right wrapper, and the files ship inside the wheel."""

import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import RescaleAction

import uact_gym  # noqa: F401
from uact_gym import agents
from uact_gym.agents import sb3, zoo
from uact_gym.evaluation.policies import PolicyLoadError, load_policy
from uact_gym.evaluation.rollout import run_episode

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[1]
SHIPPED = zoo.shipped_folders()
IDS = [f"{p.parent.name}/{p.name}" for p in SHIPPED]
ENV_ID = "UAct/Unicycle-v0"


def _save_fresh(algo: str, folder: Path) -> Path:
    """A just-constructed (untrained) model of ``algo`` on the rescaled unicycle, saved."""
    cls = sb3.algorithm_class(algo)
    env = RescaleAction(gym.make(ENV_ID), -1.0, 1.0)
    kwargs = {"buffer_size": 100} if algo in ("SAC", "TD3", "DDPG", "TQC", "CrossQ") else {}
    model = cls("MlpLstmPolicy" if algo == "RecurrentPPO" else "MlpPolicy", env, device="cpu", **kwargs)
    path = folder / f"{algo.lower()}_model.zip"
    model.save(path)
    return path


@pytest.mark.parametrize("algo", list(sb3.ALGORITHMS))
def test_every_algorithm_is_read_from_its_zip_and_loads_for_the_plain_env(algo, tmp_path):
    path = _save_fresh(algo, tmp_path)
    assert sb3.algo_from_zip(path) == algo
    env = gym.make(ENV_ID)
    policy = load_policy(str(path), env)  # what `uact-eval --policy path.zip` does
    assert isinstance(policy, agents.RescaledAgent) and type(policy.model).__name__ == algo
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs, deterministic=True)
    assert env.action_space.contains(action)


def test_a_custom_policy_class_is_told_by_its_base_class(tmp_path):
    from stable_baselines3 import A2C
    from stable_baselines3.common.policies import ActorCriticPolicy

    # a user's subclass lives in another module: the saved __module__ names no algorithm
    Custom = type("CustomPolicy", (ActorCriticPolicy,), {"__module__": "my_project.policies"})
    model = A2C(Custom, RescaleAction(gym.make(ENV_ID), -1.0, 1.0), device="cpu")
    model.save(tmp_path / "custom.zip")
    assert sb3.read_data(tmp_path / "custom.zip")["policy_class"]["__module__"] == "my_project.policies"
    assert sb3.algo_from_zip(tmp_path / "custom.zip") == "A2C"


def test_a_file_that_is_not_a_model_is_refused_clearly(tmp_path):
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    with pytest.raises(PolicyLoadError, match="not a Stable-Baselines3 model file"):
        load_policy(str(tmp_path / "junk.zip"), gym.make(ENV_ID))


def test_public_loader_succeeds_on_the_plain_env_where_the_card_says():
    meta = agents.meta(ENV_ID, "ppo")
    assert meta["score"]["success_rate"] == 1.0 and "10/10" in agents.card(ENV_ID, "ppo")
    env = gym.make(ENV_ID)  # plain: physical units
    policy = agents.load(ENV_ID, "ppo")
    seeds = meta["score"]["seeds"][:5]
    episodes = [run_episode(env, policy, seed=s) for s in seeds]
    assert all(e.success for e in episodes)
    np.testing.assert_allclose([e.episode_return for e in episodes], meta["score"]["per_seed_return"][:5], rtol=1e-6)


def test_available_lists_every_shipped_agent_and_find_names_them():
    shipped = agents.available()
    assert shipped[ENV_ID] == ["ppo"] and shipped["UAct/2kPi-v0"] == ["ppo", "sac"]
    on_disk = {json.loads(m.read_text())["env_id"] for m in agents.ZOO_DIR.glob("*/*_1/meta.json")}
    assert set(shipped) == on_disk and set(uact_gym.ENV_IDS) <= on_disk  # every v0 id has an agent
    assert {"UAct/CartPendulumSync-v1", "UAct/SphericalPendulum-v1"} <= on_disk  # the imitated (DAgger) -v1 agents
    with pytest.raises(PolicyLoadError, match="shipped for it: ppo"):
        agents.path(ENV_ID, "td3")


def _card_code(folder: Path) -> str:
    return re.search(r"```python\n(.*?)```", (folder / "README.md").read_text(), re.S).group(1)


def test_the_cards_plain_sb3_lines_run_the_agent_successfully():
    """The card's snippet, as a user would copy it (no uact_gym helpers), from the agent's folder."""
    folder = agents.path(ENV_ID, "ppo").parent
    result = subprocess.run([sys.executable, "-c", _card_code(folder)], cwd=folder, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().endswith("success: True")


@pytest.mark.parametrize("folder", SHIPPED, ids=IDS)
def test_cards_and_rl_zoo_files_match_the_training_records(folder):
    """Generated from meta.json (python -m uact_gym.agents), not hand-edited, and current."""
    import yaml

    record = json.loads((folder / "meta.json").read_text())
    name = zoo.env_name(record["env_id"])
    assert (folder / f"{name}.zip").is_file()
    assert (folder / "README.md").read_text() == zoo.model_card(record, zoo.checkpoint_step(folder / f"{name}.zip"))
    config = yaml.safe_load((folder / name / "config.yml").read_text())
    assert config["env_wrapper"] == record["hyperparams"]["env_wrapper"]
    assert yaml.safe_load((folder / name / "args.yml").read_text())["env_kwargs"] == record["env_kwargs"]
    assert record["score"]["seeds"] and f"mean return {record['score']['mean_return']:.1f}" in (folder / "README.md").read_text()


@pytest.mark.parametrize("folder", SHIPPED, ids=IDS)
def test_recorded_spaces_are_the_current_envs(folder):
    """Catches drift after an env's space bounds change: run ``python -m uact_gym.agents --spaces``."""
    record = json.loads((folder / "meta.json").read_text())
    observation_space, action_space = sb3.recorded_spaces(folder / f"{zoo.env_name(record['env_id'])}.zip")
    env = zoo.make_training_env(record)
    assert observation_space == env.observation_space
    assert action_space == env.action_space


def test_rewriting_recorded_spaces_keeps_the_weights_and_the_actions(tmp_path):
    source = agents.path(ENV_ID, "ppo")
    path = tmp_path / source.name
    path.write_bytes(source.read_bytes())
    env = gym.make(ENV_ID)
    wider = gym.spaces.Box(-1e3, 1e3, env.observation_space.shape, np.float32)
    assert sb3.rewrite_recorded_spaces(path, wider, gym.spaces.Box(-1.0, 1.0, env.action_space.shape, np.float32))
    assert sb3.recorded_spaces(path)[0] == wider
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(path) as new:
        assert old.namelist() == new.namelist()
        assert all(old.read(n) == new.read(n) for n in old.namelist() if n != "data")
    obs, _ = env.reset(seed=3)
    np.testing.assert_array_equal(sb3.load_sb3(path, env).predict(obs)[0], sb3.load_sb3(source, env).predict(obs)[0])
    with pytest.raises(PolicyLoadError, match="keep the shapes"):
        sb3.rewrite_recorded_spaces(path, gym.spaces.Box(-1, 1, (2,), np.float32), env.action_space)


def test_load_sb3_accepts_observation_bounds_that_differ_only_in_bounds():
    env = gym.make(ENV_ID)
    shape = env.observation_space.shape
    bounded = gym.wrappers.TransformObservation(env, lambda o: o, gym.spaces.Box(-1e4, 1e4, shape, np.float32))
    agent = sb3.load_sb3(agents.path(ENV_ID, "ppo"), bounded)
    assert agent.model.observation_space == bounded.observation_space
    from stable_baselines3.common.utils import check_for_correct_spaces

    # what SB3's load(path, env=...) and set_env check, bounds included
    check_for_correct_spaces(RescaleAction(bounded, -1.0, 1.0), agent.model.observation_space, agent.model.action_space)


def test_rl_zoo3_enjoy_runs_a_shipped_agent_with_its_wrapper():
    pytest.importorskip("rl_zoo3")
    pytest.importorskip("requests")  # rl_zoo3.enjoy imports it (the dev extra installs it)
    result = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", ENV_ID, "--gym-packages", "uact_gym",
         "-f", str(zoo.ZOO_DIR), "--no-render", "-n", "1000", "--num-threads", "1", "--device", "cpu"],
        capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Success rate: 100.00%" in result.stdout
    mean = float(re.search(r"Mean reward: ([-0-9.]+)", result.stdout).group(1))
    # without RescaleAction the unicycle falls within ~80 steps (return ~50)
    assert mean > 0.95 * min(agents.meta(ENV_ID, "ppo")["score"]["per_seed_return"])


def test_the_wheel_contains_every_shipped_agent_file(tmp_path):
    pytest.importorskip("setuptools")
    import shutil

    source = tmp_path / "src"  # a copy: building writes build/ and egg-info beside the sources
    shutil.copytree(ROOT / "uact_gym", source / "uact_gym", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                             "-w", str(tmp_path / "dist"), str(source)], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("uact_gym-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {p.relative_to(ROOT).as_posix() for p in zoo.ZOO_DIR.rglob("*") if p.is_file()}
    assert len(expected) >= 5 * len(SHIPPED)
    assert expected <= names, sorted(expected - names)


def test_an_agent_trained_on_a_later_version_is_found_under_its_id_only():
    """The td3 agent trained (DAgger) on CartPendulumSync-v1 serves -v1; -v0 has no td3 agent
    (a later version's agent never serves an earlier one, whose success differs)."""
    v1, v0 = "UAct/CartPendulumSync-v1", "UAct/CartPendulumSync-v0"
    assert "td3" in agents.available()[v1] and "td3" not in agents.available()[v0]
    assert zoo.trained_on(v1, "td3") == v1 and zoo.trained_on(v1, "ppo") == v1  # ppo: trained on v1 too
    assert zoo.find(v1, "ppo") != zoo.find(v0, "ppo")  # each version its own ppo
    assert zoo.meta(v1, "td3")["env_id"] == v1 and zoo.meta(v1, "td3")["guide"] == "dagger"
    assert zoo.trained_on(v0, "td3") == v0
    with pytest.raises(PolicyLoadError, match="no shipped td3 agent for UAct/CartPendulumSync-v0"):
        zoo.find(v0, "td3")
    from uact_gym import systems

    row = systems.get(v1)
    assert "td3" in row.shipped_agents(v1) and "td3" not in row.shipped_agents()
    policy = agents.load(v1, "td3")
    episode = run_episode(gym.make(v1), policy, seed=zoo.meta(v1, "td3")["score"]["seeds"][0])
    assert episode.success


def test_a_later_version_is_served_by_the_agent_trained_on_an_earlier_one():
    """A -v1 id changes success, not the spaces: the -v0 agent serves it (layout checked),
    and acts in it exactly as in -v0 on the same observation."""
    from uact_gym.agents import zoo

    assert zoo.trained_on("UAct/HeavyTop-v1", "ppo") == "UAct/HeavyTop-v0"
    assert zoo.find("UAct/HeavyTop-v1", "ppo") == zoo.find("UAct/HeavyTop-v0", "ppo")
    later, first = agents.load("UAct/HeavyTop-v1", "ppo"), agents.load("UAct/HeavyTop-v0", "ppo")
    obs, _ = gym.make("UAct/HeavyTop-v1").reset(seed=3)
    np.testing.assert_array_equal(later.predict(obs, deterministic=True)[0], first.predict(obs, deterministic=True)[0])
    assert zoo.trained_on("UAct/HeavyTop-v1", "sac") == "UAct/HeavyTop-v1"  # none shipped: the id itself
    with pytest.raises(ValueError, match="no shipped sac agent"):
        zoo.find("UAct/HeavyTop-v1", "sac")
