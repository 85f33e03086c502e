"""The README's examples do what the text around them says.

Every ```python block of README.md is run as written (a training run's step count and
rollout length are lowered) and must not raise; the blocks below in ``CLAIMS`` then have what the README
says about them checked — a new example with a claim gets an entry there. Every
``uact-eval`` command of the ```bash blocks runs with ``--episodes 1`` and without
``--video`` (the video is tested in ``test_cli.py``), in a scratch folder.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shlex
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.evaluation.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
TRAINING_STEPS = 128  # one short PPO rollout and update: the example's 300k steps are a training run


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README.read_text(), flags=re.S | re.M)


def _run_python(code: str, folder: Path, monkeypatch) -> tuple[dict, str]:
    monkeypatch.chdir(folder)
    code = re.sub(r"total_timesteps=[\d_]+", f"total_timesteps={TRAINING_STEPS}", code)
    code = code.replace('PPO("MlpPolicy", env,', f'PPO("MlpPolicy", env, n_steps={TRAINING_STEPS}, batch_size=64,')
    namespace: dict = {"__name__": "__readme__"}
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(code, str(README), "exec"), namespace)
    return namespace, printed.getvalue()


def _check_using_an_environment(ns: dict, printed: str, folder: Path) -> None:
    """"prints 20.0 True {...}: after 20 s the rider is upright and the wheel at rest,
    within the success band, although the controller does not know the friction"."""
    info = ns["info"]
    assert printed.startswith("20.0 True {'lean': ")
    assert info["time"] == 20.0 and info["is_success"] and not ns["terminated"]
    assert abs(info["metrics"]["lean"]) < 0.05 and abs(info["metrics"]["speed_error"]) < 0.2
    assert ns["env"].unwrapped.controller_knows_friction is False


def _check_stock_sb3_training(ns: dict, printed: str, folder: Path) -> None:
    """"the agent acts in [-1, 1] and the env keeps its physical units inside; check_env no
    longer recommends a normalized action space; SB3's initial actions are under 1 % of the
    bare env's bound; uact-eval runs the zip"."""
    from stable_baselines3 import PPO

    env = ns["env"]
    np.testing.assert_array_equal(ns["model"].action_space.low, [-1.0])
    np.testing.assert_array_equal(ns["model"].action_space.high, [1.0])
    assert env.unwrapped.action_space.high[0] == 150.0
    import warnings

    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert not [w for w in caught if "normalized Box action space" in str(w.message)]
    assert (folder / "ppo_unicycle.zip").is_file()
    bare = gym.make("UAct/Unicycle-v0")
    fresh = PPO("MlpPolicy", bare, seed=0)
    obs, _ = bare.reset(seed=0)
    actions = np.array([fresh.predict(obs, deterministic=False)[0] for _ in range(500)])
    assert np.mean(np.abs(actions)) < 0.01 * 150.0
    assert main(["UAct/Unicycle-v0", "--policy", "ppo_unicycle.zip", "--episodes", "1", "--no-plots",
                 "--out", str(folder / "eval")]) == 0


def _check_shipped_agent_loader(ns: dict, printed: str, folder: Path) -> None:
    """"agents.available() lists the shipped agents; the loaded policy acts in the env's
    physical units" (the agent was trained in [-1, 1]: its torque must reach beyond 1 N·m
    somewhere on an episode's observations to be in physical units)."""
    assert "'UAct/Unicycle-v0': [" in printed
    policy, env = ns["policy"], ns["env"]
    obs, _ = env.reset(seed=0)
    peak = 0.0
    for _ in range(300):
        action, _ = policy.predict(obs, deterministic=True)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        peak = max(peak, float(np.max(np.abs(action))))
        obs, *_ = env.step(action)
    assert peak > 1.0


#: a snippet that identifies a README block -> the check of what the README says about it
CLAIMS = {
    'gym.make("UAct/Unicycle-v1", scenario=2': _check_using_an_environment,
    "RescaleAction(gym.make(": _check_stock_sb3_training,
    "agents.load(": _check_shipped_agent_loader,
}
PYTHON_BLOCKS = _blocks("python")


def test_the_claims_point_at_existing_blocks():
    for key in CLAIMS:
        assert sum(key in block for block in PYTHON_BLOCKS) == 1, f"no single README block contains {key!r}"


@pytest.mark.parametrize("code", PYTHON_BLOCKS, ids=[f"python{i}" for i in range(len(PYTHON_BLOCKS))])
def test_python_example(code, tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    ns, printed = _run_python(code, tmp_path, monkeypatch)
    for key, check in CLAIMS.items():
        if key in code:
            check(ns, printed, tmp_path)


def _eval_commands() -> list[list[str]]:
    commands = []
    for block in _blocks("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                words = shlex.split(part, comments=True)
                if words and Path(words[0]).name == "uact-eval":
                    commands.append(words[1:])
    return commands


def _cheap(argv: list[str]) -> list[str]:
    out, skip = [], False
    for word in argv:
        if skip:
            skip = False
            continue
        if word == "--episodes":
            skip = True
            continue
        if word != "--video":
            out.append(word)
    if "--benchmark" in out:  # the protocol's fixed levels: each axis's nominal and last (a check, not a score)
        out += ["--levels", "reduced"]
    return out + ["--episodes", "1"]


EVAL_COMMANDS = _eval_commands()


def test_the_readme_has_uact_eval_examples():
    assert len(EVAL_COMMANDS) >= 4


@pytest.mark.parametrize("argv", EVAL_COMMANDS, ids=[" ".join(a) for a in EVAL_COMMANDS])
def test_uact_eval_example(argv, tmp_path, monkeypatch):
    if any(word in ("ppo", "sac") for word in argv):
        pytest.importorskip("stable_baselines3")
    monkeypatch.chdir(tmp_path)
    assert main(_cheap(argv)) == 0
    if "--benchmark" in argv:  # "writes scorecard.json, scorecard.md and a figure"
        out = tmp_path / argv[argv.index("--out") + 1]
        assert all((out / name).is_file() for name in ("scorecard.json", "scorecard.md", "scorecard.png"))
        return
    latest = tmp_path / "runs" / "eval" / argv[0].replace("/", "_") / "latest"
    summary = json.loads((latest / "summary.json").read_text())  # "a folder of its own, latest points to it"
    for name in ("episodes.csv", "episodes.json", "summary.json"):
        assert (latest / name).is_file()
    for spec in summary["sweeps"]:  # "a CSV and a plot" per sweep
        stem = "sweep_" + spec.split("=")[0].replace(":", "_")
        assert (latest / f"{stem}.csv").is_file() and (latest / f"{stem}.png").is_file()
    if argv[0] == "UAct/2kPi-v1":  # the quick start: the flagship's figures, and a swing-up that succeeds
        for name in ("timeseries.png", "paths.png", "tilt_and_distance.png"):
            assert (latest / name).is_file()
        assert summary["results"]["analytic"]["success"]["mean"] == 1.0
