"""The shipped agents' folder, laid out as rl-zoo3 expects, and their model cards.

One agent per (algorithm, env id), in ``uact_gym/agents/zoo/`` (package data)::

    <algo>/<Env>_1/<Env>.zip           the SB3 model (acts in [-1, 1], see config.yml)
    <algo>/<Env>_1/<Env>/config.yml    rl-zoo3 hyperparameters, with the env_wrapper it needs
    <algo>/<Env>_1/<Env>/args.yml      rl-zoo3 run arguments (env_kwargs)
    <algo>/<Env>_1/meta.json           the training record written by train/train.py (with the
                                       observation layout trained on: ``observation_layout``)
    <algo>/<Env>_1/README.md           the model card, generated from meta.json

``<Env>`` is the env id with ``/`` replaced by ``-`` (rl-zoo3's ``EnvironmentName``), so

    python -m rl_zoo3.enjoy --algo ppo --env UAct/Unicycle-v0 --gym-packages uact_gym -f <zoo folder>

runs a shipped agent with its wrappers. ``python -m uact_gym.agents`` regenerates the
cards and rl-zoo3 files from the ``meta.json`` files (``--spaces`` also re-records the
current envs' spaces in the zips, weights untouched; ``--layouts`` records each training
env's observation layout in its ``meta.json``).

``meta.json``'s ``observation_layout`` is the ``ObservationLayout.as_dict()`` of the env the
agent was trained on (absent for an env that declares no layout, and in older records).
Loading an agent (:func:`check_layout`) compares it with the env's layout: a changed
layout is a changed observation, which per Gymnasium's rule is a new env version, so the
agent is refused rather than fed vectors it was not trained on.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from uact_gym.agents import files
from uact_gym.agents.sb3 import ALGORITHMS, PolicyLoadError

#: the folder of shipped agents (``-f`` for rl-zoo3)
ZOO_DIR = Path(__file__).resolve().parent / "zoo"


def env_name(env_id: str) -> str:
    """rl-zoo3's file name of an env id: ``UAct/Unicycle-v0`` -> ``UAct-Unicycle-v0``."""
    return env_id.replace("/", "-")


def agent_dir(env_id: str, algo: str, zoo: str | Path | None = None) -> Path:
    """The folder of the (env id, algorithm) agent in ``zoo`` (default: the shipped one)."""
    return Path(zoo or ZOO_DIR) / algo.lower() / f"{env_name(env_id)}_1"


def model_path(env_id: str, algo: str, zoo: str | Path | None = None) -> Path:
    """The SB3 zip of the agent (may not exist; see :func:`available`)."""
    return agent_dir(env_id, algo, zoo) / f"{env_name(env_id)}.zip"


def available(zoo: str | Path | None = None) -> dict[str, list[str]]:
    """Shipped agents: env id -> sorted algorithm names (lower case), for every registered
    id of the system table (``uact_gym.systems.all_ids()``, every version) that has a zip
    and its ``meta.json`` in ``zoo``. An agent is listed under the id it was trained on
    only; a later version served by an earlier one's agent (:func:`trained_on`) is not."""
    from uact_gym import systems

    found: dict[str, list[str]] = {}
    for env_id in sorted(systems.all_ids()):
        algos = [a.lower() for a in ALGORITHMS
                 if model_path(env_id, a, zoo).is_file() and (agent_dir(env_id, a, zoo) / "meta.json").is_file()]
        if algos:
            found[env_id] = sorted(algos)
    return found


def trained_on(env_id: str, algo: str = "ppo", zoo: str | Path | None = None) -> str:
    """The id whose shipped ``algo`` agent serves ``env_id``: ``env_id`` itself when one
    was trained on it, else the newest earlier version of the same system that has one
    (a system's versions share their spaces; the loaders still check the observation
    layout the agent was trained on). ``env_id`` when none has one."""
    from uact_gym import systems

    try:
        versions = [v for v, _, _ in systems.get(env_id).registered()]
    except ValueError:
        return env_id
    if model_path(env_id, algo, zoo).is_file() or env_id not in versions:
        return env_id
    for earlier in reversed(versions[:versions.index(env_id)]):
        if model_path(earlier, algo, zoo).is_file():
            return earlier
    return env_id


def find(env_id: str, algo: str = "ppo", zoo: str | Path | None = None) -> Path:
    """The zip of the shipped agent for ``env_id`` (or, see :func:`trained_on`, for an
    earlier version of its system); :class:`PolicyLoadError` naming the shipped ones if none."""
    path = model_path(trained_on(env_id, algo, zoo), algo, zoo)
    if not path.is_file():
        shipped = available(zoo).get(env_id, [])
        raise PolicyLoadError(
            f"no shipped {algo} agent for {env_id} (looked for {path}); "
            + (f"shipped for it: {', '.join(shipped)}" if shipped else "none is shipped for this env")
        )
    return path


def meta(env_id: str, algo: str = "ppo", zoo: str | Path | None = None) -> dict[str, Any]:
    """The training record of the shipped agent (see ``train/train.py``)."""
    return json.loads((find(env_id, algo, zoo).parent / "meta.json").read_text())


def method_name(record: dict[str, Any]) -> str:
    """How a training record (``train.py``'s ``meta.json``) names its method: ``<algo>`` for
    plain RL, ``<algo>+<guide>`` for ``train.py --guide``."""
    algo, guide = str(record["algo"]).lower(), record.get("guide")
    return f"{algo}+{guide}" if guide else algo


def method(env_id: str, algo: str, zoo: str | Path | None = None) -> str:
    """How the shipped ``algo`` agent for ``env_id`` was trained (:func:`method_name`)."""
    return method_name({**meta(env_id, algo, zoo), "algo": algo})


def env_layout(env: Any) -> Any:
    """The ``ObservationLayout`` of ``env`` (wrapped or not); ``None`` for an env that
    declares none (a system without a ``Task``)."""
    base = env.unwrapped
    return base.observation_layout if getattr(base, "task_cls", None) is not None else None


def training_layout(record: dict[str, Any]) -> dict[str, Any] | None:
    """The ``as_dict()`` of the observation layout of the env a training ``record`` names
    (``gym.make(env_id, **env_kwargs)``, now), ``None`` if that env declares none."""
    import gymnasium as gym

    import uact_gym  # noqa: F401  (registers the ids)

    env = gym.make(record["env_id"], **(record.get("env_kwargs") or {}))
    try:
        layout = env_layout(env)
        return None if layout is None else layout.as_dict()
    finally:
        env.close()


def check_layout(record: dict[str, Any], env: Any) -> None:
    """Refuse (:class:`PolicyLoadError`, a ``ValueError``) an agent whose training
    ``record`` has an ``observation_layout`` other than ``env``'s, naming the differences.
    A record without one (older agents) or an env without a layout is not checked."""
    recorded = record.get("observation_layout")
    layout = env_layout(env)
    if recorded is None or layout is None:
        return
    from uact_gym.models.interface import ObservationLayout

    differences = layout.differences(ObservationLayout.from_dict(recorded))
    if differences:
        raise PolicyLoadError(
            f"the {record.get('algo', '?')} agent for {record.get('env_id', '?')} was trained on another observation "
            f"layout than this env's (trained -> now): {'; '.join(differences)}. A changed observation layout is a new "
            "env version (Gymnasium's rule: bump the id's -vN), and the agent must be retrained for it")


def record_layouts(zoo: str | Path | None = None) -> list[Path]:
    """Write each shipped agent's training-env layout (:func:`training_layout`) into its
    ``meta.json`` where the env declares one; returns the files that changed."""
    changed = []
    for folder in shipped_folders(zoo):
        path = folder / "meta.json"
        record = json.loads(path.read_text())
        layout = training_layout(record)
        if layout is not None and record.get("observation_layout") != layout:
            files.write_json(path, {**record, "observation_layout": layout})
            changed.append(path)
    return changed


def card(env_id: str, algo: str = "ppo", zoo: str | Path | None = None) -> str:
    """The shipped agent's model card (markdown)."""
    return (find(env_id, algo, zoo).parent / "README.md").read_text()


# ---- writing the folder -------------------------------------------------------------


def rl_zoo_config(record: dict[str, Any]) -> dict[str, Any]:
    """rl-zoo3's ``config.yml`` for a training record: its hyperparameters and env kwargs."""
    return {**record["hyperparams"], "env_kwargs": dict(record.get("env_kwargs") or {})}


def rl_zoo_args(record: dict[str, Any]) -> dict[str, Any]:
    """rl-zoo3's ``args.yml`` (the keys ``rl_zoo3.enjoy`` reads, and where the run came from)."""
    return {"algo": record["algo"].lower(), "env": record["env_id"], "seed": record["seed"],
            "n_timesteps": record["timesteps"], "env_kwargs": dict(record.get("env_kwargs") or {})}


def wrapper_specs(record: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The record's rl-zoo3 ``env_wrapper`` as a list of (dotted class name, kwargs)."""
    spec = record["hyperparams"].get("env_wrapper")
    items = [] if spec is None else (spec if isinstance(spec, list) else [spec])
    return [(item, {}) if isinstance(item, str) else next(iter(item.items())) for item in items]


def checkpoint_step(path: str | Path) -> int:
    """The training step at which an SB3 zip was saved (its recorded ``num_timesteps``)."""
    with zipfile.ZipFile(path) as archive:
        return int(json.loads(archive.read("data"))["num_timesteps"])


def _loading_snippet(record: dict[str, Any], zip_name: str, seed: int) -> str:
    algo = {a.lower(): a for a in ALGORITHMS}[record["algo"].lower()]
    package = ALGORITHMS[algo]
    imports = ["import gymnasium as gym", "import uact_gym  # registers the UAct/ ids"]
    env = f"gym.make({record['env_id']!r}" + "".join(f", {k}={v!r}" for k, v in (record.get("env_kwargs") or {}).items()) + ")"
    for name, kwargs in wrapper_specs(record):
        module, _, cls = name.rpartition(".")
        imports.append(f"from {module} import {cls}")
        env = f"{cls}({env}" + "".join(f", {k}={v!r}" for k, v in kwargs.items()) + ")"
    imports.append(f"from {package} import {algo}")
    return "\n".join(imports + [
        "",
        f"env = {env}",
        f"model = {algo}.load({zip_name!r})  # beside this card; uact_gym.agents.path() gives the full path",
        f"obs, info = env.reset(seed={seed})",
        "done = False",
        "while not done:",
        "    obs, reward, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])",
        "    done = terminated or truncated",
        'print("success:", info["is_success"])',
    ])


def _guide_row(record: dict[str, Any]) -> str:
    """The card's row for an agent trained with the reference controller (``train.py --guide``)."""
    guide = record.get("guide")
    if not guide:
        return ""
    text = f"`--guide {guide}` with {record.get('guide_kwargs') or {}}"
    rounds = (record.get("guide_record") or {}).get("rounds")
    if rounds:
        text += (f"; {len(rounds)} imitation rounds, {rounds[-1]['samples']:,} teacher-labelled samples, "
                 f"{sum(r['cpu_s'] for r in rounds) / 60:.1f} CPU min")
    selection = (record.get("guide_record") or {}).get("selection")
    if selection:
        text += (f"; kept round {selection['round']}, the most successful alone on {len(selection['seeds'])} "
                 f"validation episodes ({100 * selection['success'][selection['round']]:.0f} %)")
    return f"\n| guided by | {text} (docs/learning.md) |"


def _siblings_row(record: dict[str, Any]) -> str:
    """The card's row of the method's other training seeds (``train.py --ship``'s ``sibling_runs``)."""
    runs = record.get("sibling_runs")
    if not runs:
        return ""
    text = "; ".join(f"seed {r['seed']}: success {round(r['success_rate'] * r['episodes'])}/{r['episodes']}, "
                     f"mean return {r['mean_return']:.1f}" for r in runs)
    return f"\n| other training seeds of this method | {text}, each on its own held-out seeds (docs/learned.md) |"


def model_card(record: dict[str, Any], shipped_step: int | None = None) -> str:
    """The model card (markdown) of an agent from its training record."""
    env_id, algo = record["env_id"], record["algo"].lower()
    score = record["score"]
    seeds = score["seeds"]
    zip_name = f"{env_name(env_id)}.zip"
    wrappers = wrapper_specs(record)
    wrapper_text = ", then ".join(
        f"`{name}({', '.join(f'{k}={v!r}' for k, v in kwargs.items())})`" for name, kwargs in wrappers) or "none"
    successes = round(score["success_rate"] * len(seeds))
    weights = record.get("shipped", "final weights")
    if shipped_step is not None:
        weights += f", saved at step {shipped_step:,}"
    sessions = record.get("sessions") or [{"command": record["command"]}]
    commands = "\n".join(s["command"] for s in sessions)
    per_seed = ", ".join(f"{s}: {r:.1f}" for s, r in zip(seeds, score["per_seed_return"]))
    import yaml  # only needed to write cards (pyyaml comes with the train extra)

    hyper = yaml.safe_dump(record["hyperparams"], sort_keys=False).rstrip()
    versions = ", ".join(f"{k} {v}" for k, v in record.get("versions", {}).items())
    cpu_text = f", {record['cpu_s'] / 60:.1f} CPU min" if record.get("cpu_s") is not None else ""
    steps_text = f"{record['timesteps']:,} trained"
    if record["timesteps"] == 0 and record.get("guide") in ("bc", "dagger"):
        steps_text = "no RL steps (the weights are the imitation's fit, see below)"
    return f"""# {algo.upper()} agent for `{env_id}`

Generated from `meta.json` by `python -m uact_gym.agents`; do not edit by hand.

| | |
|---|---|
| env | `{env_id}`, env kwargs `{record.get('env_kwargs') or {}}` |
| wrappers it needs | {wrapper_text} — the agent acts in [-1, 1]; on the plain env those numbers would be read as physical units |
| algorithm | {algo.upper()} (`{record['hyperparams'].get('policy', 'MlpPolicy')}`), training seed {record['seed']} |
| steps | {steps_text}; shipped: {weights} |{_guide_row(record)}
| training time | {record['wall_clock_s'] / 60:.1f} min wall-clock{cpu_text}, {record.get('threads', 1)} torch thread(s), {record.get('machine', '?')} |
| score | success {successes}/{len(seeds)}, mean return {score['mean_return']:.1f} on seeds {seeds[0]}–{seeds[-1]} |{_siblings_row(record)}
| versions | {versions} |

## Load it with plain Gymnasium and SB3

```python
{_loading_snippet(record, zip_name, seeds[0])}
```

`uact_gym.agents.load({env_id!r}, {algo!r})` gives the same agent acting in the env's
physical units on the plain env; `uact-eval {env_id} --policy {algo}` evaluates it; with
rl-zoo3: `python -m rl_zoo3.enjoy --algo {algo} --env {env_id} --gym-packages uact_gym -f <this zoo folder>`.

## Score

Deterministic actions, one episode per seed, returns per seed: {per_seed}.
Success is the env's own criterion (`info["is_success"]`) at the episode's last step.

## Training

```bash
{commands}
```

Hyperparameters (rl-zoo3 format, also in `{env_name(env_id)}/config.yml`):

```yaml
{hyper}
```
"""


def write_sidecars(folder: Path) -> list[Path]:
    """(Re)write ``config.yml``, ``args.yml`` and the card of the agent in ``folder`` from its
    ``meta.json``; returns the files that changed."""
    import yaml

    record = json.loads((folder / "meta.json").read_text())
    name = env_name(record["env_id"])
    contents = {
        folder / name / "config.yml": yaml.safe_dump(rl_zoo_config(record), sort_keys=True),
        folder / name / "args.yml": yaml.safe_dump(rl_zoo_args(record), sort_keys=True),
        folder / "README.md": model_card(record, checkpoint_step(folder / f"{name}.zip")),
    }
    changed = []
    for path, text in contents.items():
        if not path.is_file() or path.read_text() != text:
            files.write_text(path, text)
            changed.append(path)
    return changed


def write_agent(source_zip: str | Path, record: dict[str, Any], zoo: str | Path | None = None) -> Path:
    """Put the model ``source_zip`` and its training ``record`` into the zoo (every file
    atomically), with its rl-zoo3 files and model card; returns the zip's new path."""
    target = model_path(record["env_id"], record["algo"], zoo)
    files.copy_file(source_zip, target)
    files.write_json(target.parent / "meta.json", record)
    write_sidecars(target.parent)
    return target


def shipped_folders(zoo: str | Path | None = None) -> list[Path]:
    return sorted(p.parent for p in Path(zoo or ZOO_DIR).glob("*/*_1/meta.json"))


def make_training_env(record: dict[str, Any]):
    """The env an agent was trained on: ``gym.make`` with its kwargs, then its wrappers."""
    import importlib

    import gymnasium as gym

    import uact_gym  # noqa: F401  (registers the ids)

    env = gym.make(record["env_id"], **(record.get("env_kwargs") or {}))
    for name, kwargs in wrapper_specs(record):
        module, _, cls = name.rpartition(".")
        env = getattr(importlib.import_module(module), cls)(env, **(kwargs or {}))
    return env


def refresh_spaces(zoo: str | Path | None = None) -> list[Path]:
    """Re-record every shipped zip's spaces as its training env's current ones (bounds may
    change, shapes may not; weights untouched). Returns the zips that changed."""
    from uact_gym.agents.sb3 import rewrite_recorded_spaces

    changed = []
    for folder in shipped_folders(zoo):
        record = json.loads((folder / "meta.json").read_text())
        env = make_training_env(record)
        path = folder / f"{env_name(record['env_id'])}.zip"
        if rewrite_recorded_spaces(path, env.observation_space, env.action_space):
            changed.append(path)
    return changed
