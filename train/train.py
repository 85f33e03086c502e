"""Train a Stable-Baselines3 agent on a uact_gym env.

    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0
    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0 --resume   # after an interruption
    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0 --ship     # ship in uact_gym/agents/zoo/
    python train/train.py --env UAct/CartPendulumSync-v1 --algo td3 --guide dagger --timesteps 0   # DAgger alone

Algorithms: SB3's PPO, A2C, SAC, TD3 and sb3-contrib's TQC and CrossQ. ``--guide`` brings in
the reference controller (``train/guided/``, settings in ``train/guided/settings.yml``,
``--guide-kwarg KEY=VALUE`` to override; ``docs/learning.md``): ``jsrl`` (the controller
drives the first part of each training episode, the hand-over moving back as the learner
succeeds; evaluation and score with the learner alone), ``bc``/``dagger`` (a supervised pass
on the policy's actor before RL; ``--timesteps 0`` for imitation alone), ``residual``
(``ResidualControl``: the agent learns a correction to the controller, in training, evaluation
and score). A v1 id without its own entry trains from its system's entry (the v0 id's).

Hyperparameters come from ``train/hyperparams/<algo>.yml`` in rl-zoo3's format (keyed by
env id: ``n_timesteps``, ``policy``, ``n_envs``, ``env_wrapper``, ``env_kwargs``,
``policy_kwargs`` as a string, ``lin_<x>`` schedules, the rest passed to the algorithm), so
``python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo <algo> -conf
train/hyperparams/<algo>.yml`` trains from the same file.

Writes to ``--out`` (default ``runs/train/<env>/<algo>_seed<seed>``): TensorBoard logs,
checkpoints (``checkpoints/``, with the replay buffer for off-policy algorithms, so
``--resume`` continues where it stopped), periodic evaluations on a separate env
(``eval/``, best model), the final ``model.zip`` and ``meta.json`` (command, seed, steps,
wall-clock, evaluation score, the observation layout trained on). Actions are normalized
to [-1, 1] for the agent by Gymnasium's ``RescaleAction`` wrapper (the env keeps its
physical units).

Every file is written atomically (temporary file, then rename), so an interrupted run
leaves no truncated checkpoint; ``--resume`` continues from the newest checkpoint that
loads (warning about any it skips) and keeps the earlier evaluations' record and best model.
A fresh run refuses a folder that already holds one.

``--ship`` puts the agent, its record, rl-zoo3 files and model card into the shipped agents'
folder (``uact_gym/agents/zoo/``, see ``uact_gym.agents.zoo``). ``--ship-model best`` (the
default) ships the checkpoint the periodic evaluation rated highest and refuses when no
evaluation ran (then pass ``--ship-model final``); it never replaces a shipped agent that
scores better on the same seeds (success rate, then mean return) unless ``--force``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import re
import shlex
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import yaml

# RescaleAction(-1.0, 1.0) builds float64 bounds that gymnasium casts to float32, noisily
warnings.filterwarnings("ignore", message=".*precision lowered by casting to float32.*")

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.agents import files, zoo

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: where ``--ship`` puts agents by default (package data of uact_gym)
AGENTS_DIR = zoo.ZOO_DIR
#: keys of an rl-zoo3 entry that configure the run rather than the algorithm
RUN_KEYS = ("n_timesteps", "policy", "n_envs", "env_wrapper", "env_kwargs", "normalize")
ALGOS = ("ppo", "a2c", "sac", "td3", "tqc", "crossq")
OFF_POLICY = ("sac", "td3", "ddpg", "tqc", "crossq")


def load_hyperparams(env_id: str, algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """The rl-zoo3-format entry for ``env_id`` in ``path`` (default ``hyperparams/<algo>.yml``);
    a later version of a system without its own entry gets the newest earlier version's that
    has one (``2kPi-v2`` the ``-v1`` entry, whose γ matches its horizon; at the latest the
    system's ``-v0`` entry, its ``hyperparams_key``)."""
    path = Path(path) if path else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    table = yaml.safe_load(path.read_text())
    key = next((k for k in _fallback_keys(env_id) if k in table), None)
    if key is None:
        raise KeyError(f"{path} has no entry for {env_id}; entries: {sorted(table)}")
    return dict(table[key])


def _fallback_keys(env_id: str) -> list[str]:
    """``env_id``, then its system's earlier version ids, newest first, down to the ``-v0``
    id (the system's ``hyperparams_key``); ``[env_id]`` alone off the table."""
    from uact_gym import systems

    for row in systems.SYSTEMS:
        versions = [version_id for version_id, _, _ in row.registered()]  # oldest (hyperparams_key) first
        if env_id in versions:
            return versions[:versions.index(env_id) + 1][::-1]
    return [env_id]


def _linear_schedule(initial: float) -> Callable[[float], float]:
    return lambda progress_remaining: progress_remaining * initial


def wrapper_factory(spec: Any) -> Callable[[gym.Env], gym.Env]:
    """rl-zoo3's ``env_wrapper`` value (a name, a {name: kwargs} dict, or a list of them)
    as one function wrapping an env."""
    specs = [] if spec is None else (spec if isinstance(spec, list) else [spec])
    wrappers = []
    for item in specs:
        name, kwargs = (item, {}) if isinstance(item, str) else next(iter(item.items()))
        module, _, cls = name.rpartition(".")
        wrappers.append((getattr(importlib.import_module(module), cls), kwargs or {}))

    def wrap(env: gym.Env) -> gym.Env:
        for cls, kwargs in wrappers:
            env = cls(env, **kwargs)
        return env

    return wrap


def split_hyperparams(entry: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(run settings, algorithm kwargs) from an rl-zoo3 entry."""
    run = {k: entry[k] for k in RUN_KEYS if k in entry}
    if run.get("normalize"):
        raise ValueError("VecNormalize ('normalize') is not supported by train.py; the shipped agents use none")
    algo_kwargs = {k: v for k, v in entry.items() if k not in RUN_KEYS}
    if isinstance(algo_kwargs.get("policy_kwargs"), str):
        import torch.nn as nn

        algo_kwargs["policy_kwargs"] = eval(algo_kwargs["policy_kwargs"], {"dict": dict, "nn": nn})  # rl-zoo3 format
    for key in ("learning_rate", "clip_range"):
        value = algo_kwargs.get(key)
        if isinstance(value, str) and (match := re.fullmatch(r"lin_([0-9.eE+-]+)", value)):
            algo_kwargs[key] = _linear_schedule(float(match.group(1)))
    if isinstance(algo_kwargs.get("train_freq"), list):
        algo_kwargs["train_freq"] = tuple(algo_kwargs["train_freq"])
    return run, algo_kwargs


def make_vec(env_id: str, n_envs: int, seed: int, env_kwargs: dict, wrap: Callable):
    from stable_baselines3.common.env_util import make_vec_env

    return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, wrapper_class=wrap)


class ShipError(RuntimeError):
    """``--ship`` refused (the message says why and what to pass instead)."""


class CheckpointMismatch(ValueError):
    """A checkpoint whose spaces' shapes are not the env's: it belongs to another run."""


def checkpoints(folder: Path) -> list[tuple[Path, int]]:
    """The model checkpoints in ``folder`` as (path, steps), newest first."""
    found = [(p, int(m.group(1))) for p in folder.glob("model_*_steps.zip") if (m := re.fullmatch(r"model_(\d+)_steps\.zip", p.name))]
    return sorted(found, key=lambda item: item[1], reverse=True)


def latest_checkpoint(folder: Path) -> tuple[Path, int] | None:
    found = checkpoints(folder)
    return found[0] if found else None


def load_newest_intact(Algo: type, folder: Path, off_policy: bool, env: Any, **load_kwargs) -> tuple[Any, int] | None:
    """The newest checkpoint in ``folder`` that loads (with its replay buffer, for an
    off-policy algorithm) for ``env``, as (model, steps); warns about each one it has to
    skip. Observation bounds may differ from the env's (they are taken from the env), shapes
    may not (:class:`CheckpointMismatch`: the checkpoint belongs to another run)."""
    from uact_gym.agents.sb3 import recorded_spaces

    for path, steps in checkpoints(folder):
        try:
            observation_space, action_space = recorded_spaces(path)
            if (observation_space.shape, action_space.shape) != (env.observation_space.shape, env.action_space.shape):
                raise CheckpointMismatch(
                    f"checkpoint {path} has observations {observation_space.shape} and actions {action_space.shape}, "
                    f"the env {env.observation_space.shape} and {env.action_space.shape}: it belongs to another run")
            model = Algo.load(path, env=env, device="cpu", custom_objects={"observation_space": env.observation_space},
                              **load_kwargs)
        except CheckpointMismatch:
            raise
        except Exception as error:  # noqa: BLE001 - a truncated zip fails in many ways
            warnings.warn(f"checkpoint {path} does not load ({type(error).__name__}: {error}); trying the previous one",
                          stacklevel=2)
            continue
        buffer = folder / f"model_replay_buffer_{steps}_steps.pkl"
        if off_policy and buffer.exists():
            try:
                model.load_replay_buffer(buffer)
            except Exception as error:  # noqa: BLE001
                warnings.warn(f"replay buffer {buffer} does not load ({type(error).__name__}: {error}); "
                              "trying the previous checkpoint", stacklevel=2)
                continue
        elif off_policy:
            warnings.warn(f"no replay buffer beside {path}; resuming with an empty one", stacklevel=2)
        return model, steps
    return None


def _callbacks():
    """The checkpoint and evaluation callbacks, written atomically (built lazily: SB3 is optional)."""
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

    class AtomicCheckpointCallback(CheckpointCallback):
        """SB3's ``CheckpointCallback`` writing each file atomically, the replay buffer
        before the model, so a model checkpoint that exists is whole and has its buffer."""

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                if self.save_replay_buffer and getattr(self.model, "replay_buffer", None) is not None:
                    files.write_atomically(self._checkpoint_path("replay_buffer_", extension="pkl"),
                                           self.model.save_replay_buffer)
                files.write_atomically(self._checkpoint_path(extension="zip"), self.model.save)
            return True

    class SaveBest(BaseCallback):
        """Called by ``EvalCallback`` on a new best: saves the model atomically."""

        def __init__(self, path: Path):
            super().__init__()
            self.path = path

        def _on_step(self) -> bool:
            files.write_atomically(self.path, self.model.save)
            return True

    class ResumableEvalCallback(EvalCallback):
        """SB3's ``EvalCallback`` that, on a resumed run, keeps the earlier evaluations in
        ``evaluations.npz`` (up to the resume step) and their best as the bar to beat, so
        ``best_model.zip`` is replaced only by a better model."""

        def __init__(self, eval_env, folder: Path, resumed_from: int | None, **kwargs):
            super().__init__(eval_env, callback_on_new_best=SaveBest(folder / "best_model.zip"),
                             log_path=str(folder), best_model_save_path=None, **kwargs)
            if resumed_from is not None:
                self._restore(folder, resumed_from)

        def _restore(self, folder: Path, resumed_from: int) -> None:
            path = folder / "evaluations.npz"
            if not path.exists():
                return
            try:
                with np.load(path) as old:
                    timesteps, results, lengths = old["timesteps"], old["results"], old["ep_lengths"]
                    successes = old["successes"] if "successes" in old else None
            except Exception as error:  # noqa: BLE001
                warnings.warn(f"{path} does not load ({error}); the evaluation record starts afresh", stacklevel=2)
                return
            keep = timesteps <= resumed_from
            self.evaluations_timesteps = [int(t) for t in timesteps[keep]]
            self.evaluations_results = [list(r) for r in results[keep]]
            self.evaluations_length = [list(n) for n in lengths[keep]]
            if successes is not None and len(successes) == len(timesteps):
                self.evaluations_successes = [list(x) for x in successes[keep]]
            if (folder / "best_model.zip").exists() and len(results):
                self.best_mean_reward = float(np.max(np.mean(results, axis=1)))

    class Clock(BaseCallback):
        """Writes ``[[timesteps, seconds], ...]`` to ``path`` every ``every`` calls (the
        learning curves' wall-clock axis; a resumed run adds its seconds to the last record)."""

        def __init__(self, path: Path, every: int):
            super().__init__()
            self.path, self.every = path, every
            self.record = json.loads(path.read_text()) if path.exists() else []
            self.offset = self.record[-1][1] if self.record else 0.0

        def _on_training_start(self) -> None:
            self.record = [r for r in self.record if r[0] <= self.num_timesteps]
            self.tic = time.perf_counter()

        def _on_step(self) -> bool:
            if self.n_calls % self.every == 0:
                self.record.append([int(self.num_timesteps), round(self.offset + time.perf_counter() - self.tic, 2)])
                files.write_json(self.path, self.record)
            return True

    class SessionRecord(BaseCallback):
        """Writes this session's record so far (``_session_row``) to ``path`` every ``every``
        calls, with the checkpoints: a session killed before its end still counts in the
        run's ``meta.json`` when the run is resumed (``_interrupted_session``)."""

        def __init__(self, path: Path, every: int, row: Callable[[int], dict[str, Any]]):
            super().__init__()
            self.path, self.every, self.row = path, every, row

        def _on_step(self) -> bool:
            if self.n_calls % self.every == 0:
                files.write_json(self.path, self.row(int(self.num_timesteps)))
            return True

    return AtomicCheckpointCallback, ResumableEvalCallback, Clock, SessionRecord


def _interrupted_session(path: Path) -> list[dict[str, Any]]:
    """The record a killed session left in ``session.json`` (its progress at its last
    checkpoint), as a list of zero or one sessions; a normal end removes the file."""
    if not path.exists():
        return []
    try:
        return [dict(json.loads(path.read_text()), interrupted=True)]
    except (json.JSONDecodeError, UnicodeDecodeError, TypeError, ValueError) as error:
        warnings.warn(f"{path} does not read ({error}); that session's record is lost", stacklevel=2)
        return []


def _earlier_sessions(path: Path) -> list[dict[str, Any]]:
    """The sessions recorded in an interrupted run's ``meta.json`` (none, with a warning, if it
    does not read)."""
    if not path.exists():
        return []
    try:
        return list(json.loads(path.read_text()).get("sessions", []))
    except (json.JSONDecodeError, UnicodeDecodeError, AttributeError) as error:
        warnings.warn(f"{path} does not read ({error}); the earlier sessions' record is lost", stacklevel=2)
        return []


def train(args: argparse.Namespace) -> dict[str, Any]:
    import torch
    import stable_baselines3
    from stable_baselines3.common.callbacks import CallbackList

    AtomicCheckpointCallback, ResumableEvalCallback, Clock, SessionRecord = _callbacks()

    torch.set_num_threads(args.threads)
    entry = load_hyperparams(args.env, args.algo, args.hyperparams)
    run, algo_kwargs = split_hyperparams(entry)
    env_kwargs = {**dict(run.get("env_kwargs") or {}), **args.env_kwargs}
    steps = int(args.timesteps if args.timesteps is not None else run["n_timesteps"])
    guide = guided_setup(args)
    wrap = wrapper_factory(run.get("env_wrapper"))
    train_wrap, eval_wrap = guide.train_wrap(wrap), guide.eval_wrap(wrap)
    name = f"{args.algo}_{args.guide}_seed{args.seed}" if args.guide else f"{args.algo}_seed{args.seed}"
    out = Path(args.out or Path("runs") / "train" / args.env.replace("/", "_") / name)
    # a run already at its budget is not resumed: its newest checkpoint may predate its final weights
    finished = finished_run(out, steps) if args.resume and steps > 0 and (out / "model.zip").is_file() else None
    if finished is not None:  # nothing to train: its record and final weights stay as they are
        if args.ship:
            _check_shippable(args)
            ship(out, finished, args.ship_model, agents_dir=args.agents_dir, force=args.force)
        return finished
    if not args.resume and (checkpoints(out / "checkpoints") or (out / "model.zip").exists()):
        raise FileExistsError(f"{out} already holds a training run; continue it with --resume or choose another --out")
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    n_envs = int(run.get("n_envs", 1))
    env = make_vec(args.env, n_envs, args.seed, env_kwargs, train_wrap)
    eval_env = make_vec(args.env, 1, args.seed + 10_000, env_kwargs, eval_wrap)
    from uact_gym.agents.sb3 import algorithm_class

    Algo = algorithm_class(args.algo)
    off_policy = args.algo.lower() in OFF_POLICY
    algo_kwargs = with_action_noise(algo_kwargs, env.action_space.shape[0])

    resumed_from = None
    loaded = load_newest_intact(Algo, out / "checkpoints", off_policy, env, tensorboard_log=str(out / "tb")) \
        if args.resume else None
    if args.resume and loaded is None:
        warnings.warn(f"--resume: no checkpoint in {out / 'checkpoints'} loads; training from scratch", stacklevel=2)
    if loaded is not None:
        model, resumed_from = loaded
    else:
        model = Algo(run.get("policy", "MlpPolicy"), env, seed=args.seed, device="cpu", verbose=0,
                     tensorboard_log=str(out / "tb"), **algo_kwargs)
    interrupted = _interrupted_session(out / "session.json") if args.resume else []
    command = "python " + " ".join(shlex.quote(a) for a in sys.argv)
    tic_cpu, tic_wall = time.process_time(), time.perf_counter()
    guide_record = guide.before_rl(model, out, resumed=resumed_from is not None,
                                   make_env=lambda: gym.make(args.env, **env_kwargs))
    pre_cpu, pre_wall = time.process_time() - tic_cpu, time.perf_counter() - tic_wall
    callbacks = CallbackList(guide.callbacks(env, out) + [
        AtomicCheckpointCallback(save_freq=max(args.checkpoint_freq // n_envs, 1), save_path=str(out / "checkpoints"),
                                 name_prefix="model", save_replay_buffer=off_policy),
        ResumableEvalCallback(eval_env, out / "eval", resumed_from, eval_freq=max(args.eval_freq // n_envs, 1),
                              n_eval_episodes=args.eval_episodes, deterministic=True, verbose=0),
        Clock(out / "eval" / "clock.json", max(args.eval_freq // n_envs, 1)),
        SessionRecord(out / "session.json", max(args.checkpoint_freq // n_envs, 1),
                      lambda at: {"command": command, "from_timesteps": resumed_from or 0, "to_timesteps": at,
                                  "wall_clock_s": round(time.perf_counter() - tic_wall, 1),
                                  "cpu_s": round(time.process_time() - tic_cpu, 1)}),
    ])
    remaining = steps - (resumed_from or 0)
    tic, tic_cpu = time.perf_counter(), time.process_time()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=args.progress,
                    reset_num_timesteps=resumed_from is None, tb_log_name=args.algo)
    wall = time.perf_counter() - tic + pre_wall
    cpu = time.process_time() - tic_cpu + pre_cpu
    files.write_atomically(out / "model.zip", model.save)
    score = score_agent(out / "model.zip", args.env, env_kwargs, args.algo,
                        seeds=range(args.seed + 20_000, args.seed + 20_000 + args.eval_episodes), guide=args.guide,
                        guide_kwargs=guide.kwargs)
    # a resumed run continues the earlier runs in this folder: their commands and time count
    # (an imitation pass resumed from its record also continues them)
    continued = resumed_from is not None or (args.resume and args.guide in ("bc", "dagger"))
    earlier = (_earlier_sessions(out / "meta.json") if continued else []) + interrupted
    sessions = earlier + [{"command": command, "from_timesteps": resumed_from or 0,
                           "to_timesteps": int(model.num_timesteps), "wall_clock_s": round(wall, 1),
                           "cpu_s": round(cpu, 1)}]
    meta = {
        "env_id": args.env, "algo": args.algo, "seed": args.seed, "timesteps": int(model.num_timesteps),
        "wall_clock_s": round(sum(x["wall_clock_s"] for x in sessions), 1),
        "cpu_s": round(sum(x.get("cpu_s", 0.0) for x in sessions), 1), "resumed_from": resumed_from,
        "guide": args.guide, "guide_kwargs": guide.kwargs, "guide_record": guide_record or guide.record(out),
        "command": command, "sessions": sessions, "eval_freq": args.eval_freq, "eval_episodes": args.eval_episodes,
        "env_kwargs": env_kwargs, "hyperparams": entry, "threads": args.threads,
        "score": score,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "versions": {"python": platform.python_version(), "stable_baselines3": stable_baselines3.__version__,
                     "torch": torch.__version__, "uact_gym": uact_gym.__version__},
    }
    layout = zoo.training_layout(meta)  # the observation trained on; loading checks it (None: none declared)
    if layout is not None:
        meta["observation_layout"] = layout
    files.write_json(out / "meta.json", meta)
    (out / "session.json").unlink(missing_ok=True)  # this session is in meta.json now
    if args.ship:
        _check_shippable(args)
        ship(out, meta, args.ship_model, agents_dir=args.agents_dir, force=args.force)
    return meta


def with_action_noise(algo_kwargs: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """``algo_kwargs`` with rl-zoo3's action-noise keys (``noise_type``, ``noise_std``)
    turned into SB3's ``action_noise`` object for an action of ``n_actions`` components."""
    algo_kwargs = dict(algo_kwargs)
    noise_type, noise_std = algo_kwargs.pop("noise_type", None), algo_kwargs.pop("noise_std", 0.1)
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        noise_cls = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type]
        algo_kwargs["action_noise"] = noise_cls(mean=np.zeros(n_actions), sigma=noise_std * np.ones(n_actions))
    return algo_kwargs


def finished_run(out: Path, steps: int) -> dict[str, Any] | None:
    """The record (``meta.json``) of the run in ``out`` if it already trained ``steps``
    steps, else ``None`` (no record, an unreadable one, or fewer steps)."""
    try:
        meta = json.loads((Path(out) / "meta.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return meta if int(meta.get("timesteps") or 0) >= steps else None


def _check_shippable(args: argparse.Namespace) -> None:
    if args.guide == "residual":
        raise ShipError("--ship: a residual agent acts only inside ResidualControl, which the shipped agents' "
                        "loader does not rebuild; keep it in its run folder")


def _rank(score: dict[str, Any]) -> tuple[float, float]:
    """What "scores better" means when shipping: success rate first, then mean return."""
    return score["success_rate"], score["mean_return"]


def _describe(score: dict[str, Any]) -> str:
    seeds = score["seeds"]
    return (f"success {score['success_rate']:.0%}, mean return {score['mean_return']:.1f} "
            f"on seeds {seeds[0]}–{seeds[-1]}")


def ship(out: Path, meta: dict[str, Any], which: str = "best", agents_dir: str | Path | None = None,
         force: bool = False) -> Path:
    """Put the run's agent into the shipped agents' folder (``uact_gym.agents.zoo``):
    model, training record, rl-zoo3 files and model card. Returns the shipped zip.

    ``which="best"``: the checkpoint the periodic evaluation (on its own env and seeds)
    rated highest — the last weights of an RL run are not always its best; refuses with
    :class:`ShipError` when no evaluation ran. ``"final"``: the weights at the end. The
    record's score is that of the shipped file on the fixed score seeds; a shipped agent
    that scores better there (success rate, then mean return) is kept unless ``force``.
    """
    if which not in ("best", "final"):
        raise ValueError(f"which must be 'best' or 'final', not {which!r}")
    best = out / "eval" / "best_model.zip"
    if which == "best":
        if not best.exists():
            raise ShipError(
                f"--ship-model best: no periodic evaluation ran in {out} (every {meta.get('eval_freq', '?')} steps, "
                f"{meta['timesteps']} trained), so there is no best checkpoint. Ship the final weights with "
                "--ship-model final (add --resume to reuse this run without training), or train with a smaller --eval-freq"
            )
        source, how = best, "best evaluation checkpoint"
        why = "the periodic evaluation rated it highest"
    else:
        source, how, why = out / "model.zip", "final weights", "--ship-model final"
    step = zoo.checkpoint_step(source)
    env_id, algo, env_kwargs = meta["env_id"], meta["algo"], meta["env_kwargs"]
    score = meta["score"] if which == "final" else score_agent(source, env_id, env_kwargs, algo, meta["score"]["seeds"],
                                                               guide=meta.get("guide"), guide_kwargs=meta.get("guide_kwargs"))
    target = zoo.model_path(env_id, algo, agents_dir)
    if target.exists():
        old_path = target.parent / "meta.json"
        old = json.loads(old_path.read_text()) if old_path.exists() else {}
        old_score = old.get("score") or {}
        if old_score.get("seeds") != score["seeds"] or old_score.get("env_kwargs", {}) != env_kwargs:
            old_score = score_agent(target, env_id, env_kwargs, algo, score["seeds"])  # same seeds, same env
        if _rank(old_score) > _rank(score) and not force:
            raise ShipError(
                f"not replacing the shipped agent {target} ({old.get('timesteps', '?')} steps; {_describe(old_score)}) "
                f"with this run's {how} ({_describe(score)}): the shipped one scores better. Pass --force to replace it."
            )
        if _rank(old_score) > _rank(score):
            print(f"--force: replacing a shipped agent that scores better ({_describe(old_score)})")
    record = dict(meta, shipped=how, shipped_step=step, score=score, sibling_runs=sibling_runs(out, meta))
    shipped = zoo.write_agent(source, record, agents_dir)
    print(f"shipped the {how} (step {step:,} of {meta['timesteps']:,}; {why}) to {shipped}: {_describe(score)}")
    return shipped


def sibling_runs(out: Path, meta: dict[str, Any]) -> list[dict[str, Any]]:
    """The other training seeds of the same method beside ``out`` (its folder's siblings
    whose ``meta.json`` has the same env, env kwargs, algorithm and guide), each with its own
    score: a shipped agent's card says how the method fared over seeds, not only its best."""
    keys = ("env_id", "env_kwargs", "algo", "guide")
    found = []
    for path in sorted(out.parent.glob("*/meta.json")):
        if path.parent.resolve() == out.resolve():
            continue
        other = json.loads(path.read_text())
        if "score" in other and all(other.get(k) == meta.get(k) for k in keys):
            found.append({"seed": other["seed"], "timesteps": other["timesteps"],
                          "success_rate": other["score"]["success_rate"], "episodes": len(other["score"]["seeds"]),
                          "mean_return": other["score"]["mean_return"]})
    return sorted(found, key=lambda r: r["seed"])


def score_agent(path: Path, env_id: str, env_kwargs: dict, algo: str, seeds, guide: str | None = None,
                guide_kwargs: dict | None = None) -> dict[str, Any]:
    """Mean return and success rate of the saved agent on the given seeds, with the same
    recorder ``uact-eval`` uses, so the shipped claim can be re-checked exactly. The agent acts
    alone, except a residual one (``guide="residual"``), which acts inside ``ResidualControl``."""
    from uact_gym.evaluation.policies import load_sb3, residual_control_kwargs
    from uact_gym.evaluation.rollout import run_episode

    env = gym.make(env_id, **env_kwargs)
    if guide == "residual":
        from uact_gym.wrappers.analytic import ResidualControl

        env = ResidualControl(env, **residual_control_kwargs(guide_kwargs))
    agent = load_sb3(path, env, algo)
    episodes = [run_episode(env, agent, seed=seed) for seed in seeds]
    return {
        "seeds": list(seeds),
        "per_seed_return": [e.episode_return for e in episodes],
        "per_seed_success": [bool(e.success) for e in episodes],
        "mean_return": float(np.mean([e.episode_return for e in episodes])),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "env_kwargs": env_kwargs,
    }


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--algo", default="sac", choices=list(ALGOS))
    parser.add_argument("--guide", default=None, choices=["jsrl", "bc", "dagger", "residual"],
                        help="learn with the reference controller (train/guided/, docs/learning.md)")
    parser.add_argument("--guide-kwarg", dest="guide_overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a setting of train/guided/settings.yml for --guide")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=None, help="override n_timesteps")
    parser.add_argument("--hyperparams", default=None, help="rl-zoo3 YAML (default train/hyperparams/<algo>.yml)")
    parser.add_argument("--env-kwarg", dest="env_kwargs", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--out", default=None)
    parser.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --out")
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--checkpoint-freq", type=int, default=20_000)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1 suits a 2-core machine)")
    parser.add_argument("--no-progress", dest="progress", action="store_false")
    parser.add_argument("--ship", action="store_true", help="put the agent, its record and model card into --agents-dir")
    parser.add_argument("--ship-model", choices=["best", "final"], default="best",
                        help="ship the best periodic-evaluation checkpoint (default; refused if no evaluation ran) "
                             "or the final weights")
    parser.add_argument("--force", action="store_true", help="--ship even over a shipped agent that scores better")
    parser.add_argument("--agents-dir", default=str(AGENTS_DIR), help="shipped agents' folder (default: %(default)s)")
    args = parser.parse_args(argv)
    from uact_gym.evaluation.cli import parse_kwargs

    args.env_kwargs = parse_kwargs(args.env_kwargs)
    args.guide_overrides = parse_kwargs(args.guide_overrides)
    if args.guide_overrides and not args.guide:
        parser.error("--guide-kwarg needs --guide")
    if args.timesteps is not None and args.timesteps < 0:
        parser.error("--timesteps must be >= 0")
    check_schedule(parser, args)
    return args


def check_schedule(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse (``parser.error``) an evaluation or checkpoint schedule below one: SB3 would
    evaluate or checkpoint at every step."""
    for flag, value, what in (("--eval-freq", args.eval_freq, "steps between evaluations; more steps than the run "
                                                                "has for none"),
                              ("--checkpoint-freq", args.checkpoint_freq, "steps between checkpoints"),
                              ("--eval-episodes", args.eval_episodes, "episodes per evaluation")):
        if value < 1:
            parser.error(f"{flag} must be at least 1 ({what}), got {value}")


def guided_setup(args: argparse.Namespace):
    """The ``--guide`` method's wrappers, callbacks and supervised pass (``guided.plan``)."""
    if str(Path(__file__).resolve().parent) not in sys.path:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
    from guided.plan import plan

    return plan(args.guide, args.env, args.guide_overrides, seed=args.seed)


if __name__ == "__main__":
    try:
        result = train(parse_args())
    except (ShipError, FileExistsError, CheckpointMismatch) as error:
        sys.exit(f"train.py: {error}")
    print(json.dumps({k: result[k] for k in ("env_id", "algo", "timesteps", "wall_clock_s", "score")}))
