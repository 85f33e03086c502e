"""Train a Stable-Baselines3 agent on a uact_gym env.

    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0
    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0 --resume   # after an interruption
    python train/train.py --env UAct/Unicycle-v0 --algo sac --seed 0 --ship     # copy to train/agents/

Hyperparameters come from ``train/hyperparams/<algo>.yml`` in rl-zoo3's format (keyed by
env id: ``n_timesteps``, ``policy``, ``n_envs``, ``env_wrapper``, ``env_kwargs``,
``policy_kwargs`` as a string, ``lin_<x>`` schedules, the rest passed to the algorithm), so
``python -m rl_zoo3.train --gym-packages uact_gym --env <id> --algo <algo> -conf
train/hyperparams/<algo>.yml`` trains from the same file.

Writes to ``--out`` (default ``runs/train/<env>/<algo>_seed<seed>``): TensorBoard logs,
checkpoints (``checkpoints/``, with the replay buffer for off-policy algorithms, so
``--resume`` continues where it stopped), periodic evaluations on a separate env
(``eval/``, best model), the final ``model.zip`` and ``meta.json`` (command, seed, steps,
wall-clock, evaluation score). Actions are normalised to [-1, 1] for the agent by
Gymnasium's ``RescaleAction`` wrapper (the env keeps its physical units).
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import re
import shlex
import shutil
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

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
AGENTS_DIR = Path(__file__).resolve().parent / "agents"
#: keys of an rl-zoo3 entry that configure the run rather than the algorithm
RUN_KEYS = ("n_timesteps", "policy", "n_envs", "env_wrapper", "env_kwargs", "normalize")


def load_hyperparams(env_id: str, algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """The rl-zoo3-format entry for ``env_id`` in ``path`` (default ``hyperparams/<algo>.yml``)."""
    path = Path(path) if path else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    table = yaml.safe_load(path.read_text())
    if env_id not in table:
        raise KeyError(f"{path} has no entry for {env_id}; entries: {sorted(table)}")
    return dict(table[env_id])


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


def latest_checkpoint(folder: Path) -> tuple[Path, int] | None:
    found = [(p, int(m.group(1))) for p in folder.glob("model_*_steps.zip") if (m := re.search(r"_(\d+)_steps", p.name))]
    return max(found, key=lambda item: item[1]) if found else None


def train(args: argparse.Namespace) -> dict[str, Any]:
    import torch
    import stable_baselines3
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback

    torch.set_num_threads(args.threads)
    entry = load_hyperparams(args.env, args.algo, args.hyperparams)
    run, algo_kwargs = split_hyperparams(entry)
    env_kwargs = {**dict(run.get("env_kwargs") or {}), **args.env_kwargs}
    steps = int(args.timesteps or run["n_timesteps"])
    wrap = wrapper_factory(run.get("env_wrapper"))
    out = Path(args.out or Path("runs") / "train" / args.env.replace("/", "_") / f"{args.algo}_seed{args.seed}")
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    n_envs = int(run.get("n_envs", 1))
    env = make_vec(args.env, n_envs, args.seed, env_kwargs, wrap)
    eval_env = make_vec(args.env, 1, args.seed + 10_000, env_kwargs, wrap)
    Algo = getattr(stable_baselines3, args.algo.upper())
    off_policy = args.algo.lower() in ("sac", "td3", "ddpg")
    noise_type, noise_std = algo_kwargs.pop("noise_type", None), algo_kwargs.pop("noise_std", 0.1)
    if noise_type is not None:  # rl-zoo3's action-noise keys
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        n_act = env.action_space.shape[0]
        noise_cls = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type]
        algo_kwargs["action_noise"] = noise_cls(mean=np.zeros(n_act), sigma=noise_std * np.ones(n_act))

    resumed_from = None
    checkpoint = latest_checkpoint(out / "checkpoints") if args.resume else None
    if checkpoint is not None:
        path, done_steps = checkpoint
        model = Algo.load(path, env=env, device="cpu", tensorboard_log=str(out / "tb"))
        buffer = out / "checkpoints" / f"model_replay_buffer_{done_steps}_steps.pkl"
        if off_policy and buffer.exists():
            model.load_replay_buffer(buffer)
        resumed_from = done_steps
    else:
        model = Algo(run.get("policy", "MlpPolicy"), env, seed=args.seed, device="cpu", verbose=0,
                     tensorboard_log=str(out / "tb"), **algo_kwargs)
    callbacks = CallbackList([
        CheckpointCallback(save_freq=max(args.checkpoint_freq // n_envs, 1), save_path=str(out / "checkpoints"),
                           name_prefix="model", save_replay_buffer=off_policy),
        EvalCallback(eval_env, eval_freq=max(args.eval_freq // n_envs, 1), n_eval_episodes=args.eval_episodes,
                     best_model_save_path=str(out / "eval"), log_path=str(out / "eval"), deterministic=True, verbose=0),
    ])
    remaining = steps - (resumed_from or 0)
    tic = time.perf_counter()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=args.progress,
                    reset_num_timesteps=resumed_from is None, tb_log_name=args.algo)
    wall = time.perf_counter() - tic
    model.save(out / "model.zip")
    score = score_agent(out / "model.zip", args.env, env_kwargs, args.algo, seeds=range(args.seed + 20_000, args.seed + 20_000 + args.eval_episodes))
    command = "python " + " ".join(shlex.quote(a) for a in sys.argv)
    # a resumed run continues the earlier runs in this folder: their commands and time count
    earlier = json.loads((out / "meta.json").read_text()).get("sessions", []) if resumed_from and (out / "meta.json").exists() else []
    sessions = earlier + [{"command": command, "from_timesteps": resumed_from or 0,
                           "to_timesteps": int(model.num_timesteps), "wall_clock_s": round(wall, 1)}]
    meta = {
        "env_id": args.env, "algo": args.algo, "seed": args.seed, "timesteps": int(model.num_timesteps),
        "wall_clock_s": round(sum(x["wall_clock_s"] for x in sessions), 1), "resumed_from": resumed_from,
        "command": command, "sessions": sessions,
        "env_kwargs": env_kwargs, "hyperparams": entry, "threads": args.threads,
        "score": score,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "versions": {"python": platform.python_version(), "stable_baselines3": stable_baselines3.__version__,
                     "torch": torch.__version__, "uact_gym": uact_gym.__version__},
    }
    (out / "meta.json").write_text(json.dumps(meta, indent=1, default=str))
    if args.ship:
        ship(out, meta, args.ship_model)
    return meta


def ship(out: Path, meta: dict[str, Any], which: str = "best") -> Path:
    """Copy the run's agent and its record to ``train/agents/<env>/<algo>.{zip,json}``.

    ``which="best"``: the checkpoint the periodic evaluation (on its own env and seeds)
    rated highest, when there is one — the last weights of an RL run are not always its
    best; ``"final"``: the weights at the end. The record's score is that of the shipped
    file, on the fixed score seeds.
    """
    best = out / "eval" / "best_model.zip"
    source = best if which == "best" and best.exists() else out / "model.zip"
    meta = dict(meta, shipped=("best evaluation checkpoint" if source == best else "final weights"))
    meta["score"] = score_agent(source, meta["env_id"], meta["env_kwargs"], meta["algo"], meta["score"]["seeds"])
    target = AGENTS_DIR / meta["env_id"].replace("/", "_")
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy(source, target / f"{meta['algo']}.zip")
    (target / f"{meta['algo']}.json").write_text(json.dumps(meta, indent=1, default=str))
    return target / f"{meta['algo']}.zip"


def score_agent(path: Path, env_id: str, env_kwargs: dict, algo: str, seeds) -> dict[str, Any]:
    """Mean return and success rate of the saved agent on the given seeds, with the same
    recorder ``uact-eval`` uses, so the shipped claim can be re-checked exactly."""
    from uact_gym.evaluation.policies import load_sb3
    from uact_gym.evaluation.rollout import run_episode

    env = gym.make(env_id, **env_kwargs)
    agent = load_sb3(path, env, algo)
    episodes = [run_episode(env, agent, seed=seed) for seed in seeds]
    return {
        "seeds": list(seeds),
        "per_seed_return": [e.episode_return for e in episodes],
        "mean_return": float(np.mean([e.episode_return for e in episodes])),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "env_kwargs": env_kwargs,
    }


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--algo", default="sac", choices=["ppo", "sac", "td3", "a2c"])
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
    parser.add_argument("--ship", action="store_true", help=f"copy model and meta to {AGENTS_DIR}/<env>/")
    parser.add_argument("--ship-model", choices=["best", "final"], default="best",
                        help="ship the best periodic-evaluation checkpoint (default) or the final weights")
    args = parser.parse_args(argv)
    from uact_gym.evaluation.cli import parse_kwargs

    args.env_kwargs = parse_kwargs(args.env_kwargs)
    return args


if __name__ == "__main__":
    result = train(parse_args())
    print(json.dumps({k: result[k] for k in ("env_id", "algo", "timesteps", "wall_clock_s", "score")}))
