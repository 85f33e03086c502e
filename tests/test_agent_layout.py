"""A shipped agent's ``meta.json`` records the observation layout it was trained on, and
loading it on an env whose layout differs is refused, naming the change (a changed
layout is a new env version); older records without a layout load unchecked."""

import json
import shutil

import gymnasium as gym
import pytest

import uact_gym  # noqa: F401
from uact_gym import agents
from uact_gym.agents import zoo
from uact_gym.evaluation.policies import load_policy

pytest.importorskip("stable_baselines3")
TOP = "UAct/HeavyTop-v0"


def _layout_of(env_id, env_kwargs=None):
    env = gym.make(env_id, **(env_kwargs or {}))
    return zoo.env_layout(env)


def _copied_zoo(tmp_path, monkeypatch, edit):
    """The shipped HeavyTop agent in a zoo of its own (made the shipped one), its
    ``meta.json`` changed by ``edit(record)``."""
    source = zoo.agent_dir(TOP, "ppo")
    target = zoo.agent_dir(TOP, "ppo", tmp_path)
    shutil.copytree(source, target)
    record = json.loads((target / "meta.json").read_text())
    edit(record)
    (target / "meta.json").write_text(json.dumps(record))
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path)
    return target


@pytest.mark.parametrize("folder", zoo.shipped_folders(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_recorded_layout_is_its_training_envs_and_every_declared_layout_is_recorded(folder):
    record = json.loads((folder / "meta.json").read_text())
    layout = _layout_of(record["env_id"], record.get("env_kwargs"))
    if layout is None:  # a system not yet declaring its layout
        assert "observation_layout" not in record
        return
    assert record.get("observation_layout") == layout.as_dict(), (
        f"{folder}/meta.json does not record its env's observation layout: run `python -m uact_gym.agents --layouts`")


def test_the_shipped_heavy_top_agent_loads_on_its_layout():
    assert "observation_layout" in agents.meta(TOP, "ppo")
    env = gym.make(TOP)
    policy = agents.load(TOP, "ppo", env)
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(policy.predict(obs, deterministic=True)[0])
    load_policy("ppo", env)  # uact-eval's path


def _renamed_block(record):
    blocks = record["observation_layout"]["blocks"]
    blocks[1]["name"] = "up"
    blocks[2]["unit"] = "rpm"


@pytest.mark.parametrize("loader", ["agents.load", "load_policy"])
def test_a_changed_layout_is_refused_naming_the_differences(tmp_path, monkeypatch, loader):
    _copied_zoo(tmp_path, monkeypatch, _renamed_block)
    env = gym.make(TOP)
    with pytest.raises(ValueError) as raised:
        agents.load(TOP, "ppo", env) if loader == "agents.load" else load_policy("ppo", env)
    message = str(raised.value)
    assert "['omega', 'up', 'rotor_rates'] -> ['omega', 'gamma', 'rotor_rates']" in message
    assert "rotor_rates.unit: 'rpm' -> 'rad/s'" in message
    assert "new env version" in message


def test_changed_bounds_are_a_changed_layout(tmp_path, monkeypatch):
    def widen(record):
        record["observation_layout"]["blocks"][1]["low"] = [-2.0, -2.0, -2.0]

    _copied_zoo(tmp_path, monkeypatch, widen)
    with pytest.raises(ValueError, match=r"gamma\.low: \(-2\.0, -2\.0, -2\.0\) -> \(-1\.0, -1\.0, -1\.0\)"):
        agents.load(TOP, "ppo")


def test_an_older_record_without_a_layout_loads_unchecked_and_the_command_fills_it_in(tmp_path, monkeypatch):
    folder = _copied_zoo(tmp_path, monkeypatch, lambda record: record.pop("observation_layout", None))
    env = gym.make(TOP)
    agents.load(TOP, "ppo", env)
    assert zoo.record_layouts(tmp_path) == [folder / "meta.json"]
    assert json.loads((folder / "meta.json").read_text())["observation_layout"] == zoo.env_layout(env).as_dict()
    assert zoo.record_layouts(tmp_path) == []  # already recorded: nothing rewritten
    agents.load(TOP, "ppo", env)
