"""The system table (``uact_gym.systems``) is the only registry: every row resolves, every
former registry derives from it, and no other module keeps its own list of env ids."""

import ast
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import uact_gym
from uact_gym import agents, baselines, systems
from uact_gym.agents import zoo
from uact_gym.envs.base import UActEnv
from uact_gym.envs.unicycle import UnicycleEnv
from uact_gym.evaluation.figures import figures_for

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = sorted((ROOT / "train" / "hyperparams").glob("*.yml"))
ROWS = {row.env_id: row for row in systems.SYSTEMS}
ID_PATTERN = re.compile(r"UAct/[A-Za-z0-9_]+-v\d+")


def test_the_table_has_one_row_per_id_and_env_class():
    assert len(ROWS) == len(systems.SYSTEMS) == len({row.env for row in systems.SYSTEMS}) >= 7
    assert systems.ids() == [row.env_id for row in systems.SYSTEMS]
    assert set(uact_gym.ENV_IDS) == set(uact_gym.MAX_EPISODE_STEPS) == set(baselines.available()) == set(ROWS)


@pytest.mark.parametrize("env_id", sorted(ROWS))
def test_every_row_resolves(env_id):
    row = ROWS[env_id]
    env_class = row.env_class()
    assert issubclass(env_class, UActEnv) and f"{env_class.__module__}:{env_class.__qualname__}" == row.env
    assert callable(row.controller_factory())
    spec = gym.spec(env_id)
    assert spec.entry_point == row.env and spec.max_episode_steps == row.max_episode_steps
    assert row.description
    names = [figure.name for figure in row.figures]
    assert len(names) == len(set(names))
    for figure in row.figures:
        assert callable(systems.resolve(figure.function))


@pytest.mark.parametrize("env_id", sorted(ROWS))
def test_former_registries_are_views_of_the_table(env_id, monkeypatch):
    row = ROWS[env_id]
    assert uact_gym.ENV_IDS[env_id] == row.env and uact_gym.MAX_EPISODE_STEPS[env_id] == row.max_episode_steps
    assert [(name, fn.__name__, many) for name, fn, many in figures_for(env_id)] == [
        (f.name, f.function.split(":")[1], f.many) for f in row.figures]
    module, name = row.controller.split(":")
    factory, calls = row.controller_factory(), []

    def recording_factory(*args, **overrides):
        calls.append(args)
        return factory(*args, **overrides)

    monkeypatch.setattr(importlib.import_module(module), name, recording_factory)
    env = gym.make(env_id)
    try:
        baselines.make(env)
    finally:
        env.close()
    # make called the row's factory once, with the env's (params, task, spec) (or, for a
    # system still without a Task, with the bare env)
    base = env.unwrapped
    assert len(calls) == 1
    if base.task_cls is None:
        assert type(calls[0][0]) is row.env_class()
    else:
        params, task, spec = calls[0]
        assert params == base.params and task == base.task
        assert spec.layout == base.observation_layout and spec.control_period == base.control_period
    assert set(uact_gym.ENV_IDS) == set(ROWS) and set(baselines.available()) == set(ROWS)


def test_max_episode_steps_is_the_envs_default_truncation():
    for row in systems.SYSTEMS:
        env = row.env_class()()
        try:
            assert env.max_episode_steps == row.max_episode_steps, row.env_id
        finally:
            env.close()


def test_unknown_id_is_refused_by_name():
    with pytest.raises(ValueError, match="UAct/Nope-v0.*known"):
        systems.get("UAct/Nope-v0")
    assert figures_for("UAct/Nope-v0") == []
    with pytest.raises(ValueError, match="module:attribute"):
        systems.resolve("uact_gym.envs.unicycle.UnicycleEnv")


def test_baselines_make_finds_a_subclass_through_its_base_row_and_refuses_an_env_outside_the_table():
    class HeavierUnicycle(UnicycleEnv):
        pass

    assert systems.for_env_class(HeavierUnicycle) is ROWS["UAct/Unicycle-v0"]
    env = HeavierUnicycle(M=90.0)
    controller = baselines.make(env)
    assert type(controller).__name__ == type(baselines.make(UnicycleEnv())).__name__

    class NotASystem(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (1,))
        action_space = gym.spaces.Box(-1, 1, (1,))

    with pytest.raises(ValueError, match="system table"):
        baselines.make(NotASystem())


@pytest.mark.parametrize("path", HYPERPARAMS, ids=[p.stem for p in HYPERPARAMS])
def test_every_id_has_hyperparameters_for_each_shipped_algorithm_or_a_documented_absence(path):
    entries = yaml.safe_load(path.read_text())
    algo = path.stem
    for row in systems.SYSTEMS:
        absent = dict(row.no_hyperparams)
        if algo in absent:
            assert absent[algo].strip(), f"{row.env_id}: the absence of {algo} hyperparameters must say why"
            assert row.hyperparams_key not in entries, f"{row.env_id} has {algo} hyperparameters it calls absent"
        else:
            assert isinstance(entries.get(row.hyperparams_key), dict), f"{path.name} lacks {row.env_id}"
    version_ids = {version_id for row in systems.SYSTEMS for version_id, _, _ in row.registered()}
    assert set(entries) <= version_ids, "hyperparameters of an id outside the table"  # a later version may have its own


def test_shipped_agents_are_found_through_the_table_and_none_is_left_out():
    on_disk = {(p.parent.parent.name, p.parent.name) for p in zoo.ZOO_DIR.glob("*/*_1/meta.json")}
    found, by_id = set(), {}
    for row in systems.SYSTEMS:
        for version_id, _, _ in row.registered():  # every version may have agents trained on it
            for algo in row.shipped_agents(version_id):
                path = agents.path(version_id, algo)
                assert path.is_file() and path.is_relative_to(Path(uact_gym.__file__).parent)  # package data
                assert json.loads((path.parent / "meta.json").read_text())["env_id"] == version_id
                found.add((algo, path.parent.name))
            if row.shipped_agents(version_id):
                by_id[version_id] = row.shipped_agents(version_id)
    assert found == on_disk and found  # every shipped folder belongs to a row's version
    assert agents.available() == by_id
    assert set(by_id) - set(systems.ids()), "an agent trained on a later version (-v1) is listed"
    assert systems.get("UAct/Unicycle-v0").shipped_agents() == systems.get("UAct/Unicycle-v0").shipped_agents(
        "UAct/Unicycle-v0")  # the row's own id by default
    with pytest.raises(ValueError, match="not a version of UAct/Unicycle-v0"):
        systems.get("UAct/Unicycle-v0").shipped_agents("UAct/Diver-v0")


def _id_literals(path: Path) -> list[tuple[int, str]]:
    """String constants in ``path`` that are exactly an env id (docstring examples, which
    hold an id inside a longer text, do not count)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    return [(node.lineno, node.value) for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and ID_PATTERN.fullmatch(node.value)]


def test_no_module_but_the_table_spells_an_env_id():
    sources = [p for p in sorted((ROOT / "uact_gym").rglob("*.py")) + sorted((ROOT / "train").rglob("*.py"))
               if p != ROOT / "uact_gym" / "systems.py"]
    found = {str(p.relative_to(ROOT)): hits for p in sources if (hits := _id_literals(p))}
    assert not found, f"env ids spelled outside uact_gym/systems.py: {found}"
    assert len(_id_literals(ROOT / "uact_gym" / "systems.py")) == len(systems.SYSTEMS)


def test_importing_the_table_imports_no_env_controller_engine_or_plotting():
    heavy = ("uact_gym.envs", "uact_gym.baselines", "uact_gym.evaluation", "uact_gym.agents", "mujoco", "pymunk",
             "matplotlib", "stable_baselines3", "torch")
    code = ("import sys, uact_gym.systems as s; s.SYSTEMS[0].env; "
            f"print([m for m in {heavy!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
