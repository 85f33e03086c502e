"""Train a grid of agents (envs × algorithms × seeds) in parallel, or search hyperparameters.

    python train/campaign.py --name grid1 --envs UAct/HeavyTop-v0 UAct/Unicycle-v0 --algos ppo sac --seeds 0 1 2
    python train/campaign.py --name grid1 ... --resume            # after an interruption: continue every run
    python train/campaign.py --name grid1 ... --backend ray --address auto      # the same grid on a Ray cluster
    python train/campaign.py --name tune1 --envs UAct/HeavyTop-v0 --algos ppo --optimize --trials 40
    python train/campaign.py --name guided1 --envs UAct/CartPendulumSync-v1 --algos td3 --guides dagger jsrl --seeds 0 1 2

``--guides`` trains each (env, algorithm, seed) once per guide (``none`` is plain RL; the
others are ``train.py --guide``: ``jsrl``, ``bc``, ``dagger``, ``residual``), in folders
``<algo>_<guide>_seed<k>``; ``--guide-kwarg`` is passed to every guided run.

Every run is one unit of ``uact_gym.execution.run_units`` (local processes by default,
``--workers`` of them, or Ray tasks), trained by ``train.py``'s own ``train()`` with one
torch thread, in its own folder ``<root>/<name>/<env>/<algo>_seed<k>`` (TensorBoard logs,
checkpoints, evaluations, ``model.zip``, ``meta.json``). ``--resume`` passes ``--resume`` to
every run, so each continues from its newest checkpoint; runs that already reached their
step budget are not touched. A run that fails is reported with its env, algorithm and
seed; the other runs go on. The end prints a table (steps, wall-clock, score on the fixed
score seeds) and writes it to ``<root>/<name>/summary.json``.

``--optimize`` searches hyperparameters with **Optuna** instead of training a grid: one
study per (env, algorithm), sampled with rl-zoo3's search spaces
(``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER``) over the entry of ``--hyperparams-dir``
and scored by the trained agent's mean return on the score seeds. The entry the search
starts from is trained once at the same budget beside the trials, so the record says
whether the search beat it; the better of the two per (env, algorithm) is written to
``<root>/<name>/hyperparams/<algo>.yml`` (train its seeds with ``--hyperparams-dir`` that
folder) and the search itself (trials, budget per trial, search space, scores) to
``<root>/<name>/tuning.json``. Trials are asked for in
batches of ``--workers``, each batch trained as parallel units (Optuna's ask-and-tell
interface), and told back. Why Optuna rather than Ray Tune: it is rl-zoo3's tool, so the
search spaces and the YAML entries it produces are the ones this project already trains
from; it is a light dependency that runs the same locally (no Ray needed) and scales out
through a shared storage (the study lives in ``--storage``, SQLite by default, any RDB
URL for several machines), which also makes ``--resume`` of a search free (completed
trials are kept; trials an interruption left running are marked failed and re-sampled);
and its trials are ordinary units of this project's execution layer, so the Ray backend
still distributes them. Ray Tune would add its own scheduler, trial folders and
checkpoint format beside train.py's.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import Any

TRAIN_DIR = Path(__file__).resolve().parent
if str(TRAIN_DIR) not in sys.path:
    sys.path.insert(0, str(TRAIN_DIR))

import train as trainer  # noqa: E402  (train/train.py)

from uact_gym.execution import run_units  # noqa: E402


@dataclasses.dataclass(frozen=True)
class TrainUnit:
    """One training run: ``train.py``'s command line for it, as data.

    Attributes:
        env_id, algo, seed: what the run trains.
        out: its folder.
        argv: the arguments ``train.parse_args`` gets.
        target_steps: its step budget.
        trial: the Optuna trial number (``None`` in a grid).
        train_dir: where ``train.py`` is on the machine that planned the run.
    """

    env_id: str
    algo: str
    seed: int
    out: str
    argv: tuple[str, ...]
    target_steps: int
    trial: int | None = None
    train_dir: str = str(TRAIN_DIR)
    guide: str | None = None

    def describe(self) -> str:
        trial = f", trial {self.trial}" if self.trial is not None else ""
        guide = f", guide {self.guide}" if self.guide else ""
        return f"env {self.env_id}, algo {self.algo}{guide}, seed {self.seed}{trial}, out {self.out}"


def run_train_unit(unit: TrainUnit) -> dict[str, Any]:
    """Train one run with ``train.train`` (in a worker process); returns its summary row."""
    import torch

    torch.set_num_threads(1)
    if unit.train_dir not in sys.path:
        sys.path.insert(0, unit.train_dir)
    import train as worker_trainer

    meta = worker_trainer.train(worker_trainer.parse_args(list(unit.argv)))
    return _row(unit, meta, "resumed" if meta.get("resumed_from") else "trained")


def _row(unit: TrainUnit, meta: dict[str, Any], status: str) -> dict[str, Any]:
    score = meta.get("score", {})
    return {"env_id": unit.env_id, "algo": unit.algo, "guide": unit.guide, "seed": unit.seed, "trial": unit.trial,
            "status": status, "cpu_s": meta.get("cpu_s"),
            "worker_pid": os.getpid() if status in ("trained", "resumed") else None,
            "timesteps": meta.get("timesteps"), "resumed_from": meta.get("resumed_from"),
            "wall_clock_s": meta.get("wall_clock_s"), "mean_return": score.get("mean_return"),
            "success_rate": score.get("success_rate"), "out": unit.out}


def _hyperparams_path(args, algo: str) -> Path:
    path = Path(args.hyperparams_dir) / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(f"no hyperparameter file {path} for {algo}")
    return path


def _train_argv(args, env_id: str, algo: str, seed: int, out: Path, hyperparams: Path,
               guide: str | None = None) -> tuple[str, ...]:
    argv = ["--guide", guide] if guide else []
    for pair in (getattr(args, "guide_kwarg", None) or []) if guide else []:
        argv += ["--guide-kwarg", pair]
    argv += ["--env", env_id, "--algo", algo, "--seed", str(seed), "--out", str(out), "--hyperparams", str(hyperparams),
            "--eval-freq", str(args.eval_freq), "--eval-episodes", str(args.eval_episodes),
            "--checkpoint-freq", str(args.checkpoint_freq), "--threads", "1", "--no-progress"]
    if args.timesteps is not None:
        argv += ["--timesteps", str(args.timesteps)]
    if args.resume:
        argv.append("--resume")
    for pair in args.env_kwarg:
        argv += ["--env-kwarg", pair]
    return tuple(argv)


def _budget(args, env_id: str, algo: str, hyperparams: Path) -> int:
    entry = trainer.load_hyperparams(env_id, algo, hyperparams)
    return int(args.timesteps or entry["n_timesteps"])


def plan_grid(args) -> list[TrainUnit]:
    """Every (env, algo, seed) run of the campaign, in that order."""
    units = []
    for env_id in args.envs:
        for algo in args.algos:
            hyperparams = _hyperparams_path(args, algo)
            budget = _budget(args, env_id, algo, hyperparams)
            for guide in [None if g == "none" else g for g in getattr(args, "guides", None) or ["none"]]:
                for seed in args.seeds:
                    name = f"{algo}_{guide}_seed{seed}" if guide else f"{algo}_seed{seed}"
                    out = _campaign_dir(args) / env_id.replace("/", "_") / name
                    units.append(TrainUnit(env_id, algo, seed, str(out),
                                           _train_argv(args, env_id, algo, seed, out, hyperparams, guide), budget,
                                           guide=guide))
    return units


def _campaign_dir(args) -> Path:
    return Path(args.root) / args.name


def _execute(args, units: list[TrainUnit], label: str) -> tuple[list[dict], list[str]]:
    """Run the units not yet finished; rows for all of them (plan order) and failure lines."""
    rows: list[dict | None] = [None] * len(units)
    todo = []
    for i, unit in enumerate(units):
        meta = trainer.finished_run(Path(unit.out), unit.target_steps) if args.resume else None
        if meta is not None:
            rows[i] = _row(unit, meta, "complete")
        else:
            todo.append(i)
    report = run_units([units[i] for i in todo], run_train_unit, backend=args.backend, workers=args.workers,
                       address=args.address, progress=args.progress, label=label, ray_init=_ray_init(args))
    failures = []
    for i, result in zip(todo, report.results):
        rows[i] = result
    for failure in report.failures:
        unit = units[todo[failure.index]]
        rows[todo[failure.index]] = {**_row(unit, {}, "failed"), "error": failure.error}
        failures.append(f"{unit.describe()}: {failure.error}")
    return rows, failures


def _ray_init(args) -> dict[str, Any]:
    """Ray workers import this folder's ``train.py``; put it on their path."""
    if args.backend != "ray":
        return {}
    path = os.pathsep.join(p for p in (str(TRAIN_DIR), os.environ.get("PYTHONPATH", "")) if p)
    return {"runtime_env": {"env_vars": {"PYTHONPATH": path}}}


def _policy_kwargs_text(policy_kwargs: dict[str, Any]) -> str:
    """A sampled ``policy_kwargs`` dict in rl-zoo3's string form (``nn.Tanh`` for classes)."""

    def text(value):
        if isinstance(value, type):
            return f"nn.{value.__name__}"
        if isinstance(value, dict):
            return "dict(" + ", ".join(f"{k}={text(v)}" for k, v in value.items()) + ")"
        if isinstance(value, list):
            return "[" + ", ".join(text(v) for v in value) + "]"
        return repr(value)

    return text(policy_kwargs)


def sampled_entry(trial, algo: str, base: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """``base`` (an rl-zoo3 entry) with rl-zoo3's sampled hyperparameters for ``trial``."""
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    sampled = HYPERPARAMS_SAMPLER[algo](trial, n_actions, int(base.get("n_envs", 1)), {"using_her_replay_buffer": False})
    if "action_noise" in sampled:  # an object; train.py takes rl-zoo3's noise keys instead
        del sampled["action_noise"]
        sampled["noise_type"], sampled["noise_std"] = trial.params["noise_type"], trial.params["noise_std"]
    if "policy_kwargs" in sampled:
        sampled["policy_kwargs"] = _policy_kwargs_text(sampled["policy_kwargs"])
    return {**base, **sampled}


def optimize(args) -> tuple[list[dict], list[str]]:
    """One Optuna study per (env, algo), ``args.trials`` trials each, batches of ``workers``.

    The entry the search starts from (the ``--hyperparams-dir`` one) is trained once at the
    same budget beside the trials (folder ``<algo>_default``, its mean return kept in the
    study's user attribute ``default_return``), so the search says whether it beat it. The
    winner per (env, algo), sampled or default, is written to ``<folder>/hyperparams/<algo>.yml``
    (train it with ``--hyperparams-dir <folder>/hyperparams``) and the search's record (trials,
    budget per trial, search space, both returns) to ``<folder>/tuning.json``.
    """
    import gymnasium as gym
    import optuna

    from uact_gym.execution import default_workers

    folder = _campaign_dir(args)
    folder.mkdir(parents=True, exist_ok=True)
    storage = args.storage or f"sqlite:///{(folder / 'optuna.db').resolve()}"
    batch = args.workers or default_workers()
    rows, failures = [], []
    for env_id in args.envs:
        n_actions = gym.make(env_id).action_space.shape[0]
        for algo in args.algos:
            hyperparams = _hyperparams_path(args, algo)
            base = trainer.load_hyperparams(env_id, algo, hyperparams)
            budget = _budget(args, env_id, algo, hyperparams)
            study = optuna.create_study(study_name=f"{env_id}:{algo}", storage=storage, direction="maximize",
                                        load_if_exists=True)
            # seeded by the trials so far: a resumed study's sampler must not redraw the points it began with
            study.sampler = optuna.samplers.TPESampler(seed=args.seeds[0] + len(study.trials))
            for stale in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
                study.tell(stale.number, state=optuna.trial.TrialState.FAIL)  # left running by an interruption
            done = lambda: len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,  # noqa: E731
                                                                         optuna.trial.TrialState.FAIL)))
            env_folder = folder / env_id.replace("/", "_")
            default_pending = "default_return" not in study.user_attrs
            while done() < args.trials or default_pending:
                trials, units = [], []
                if default_pending:
                    units.append(_search_unit(args, env_id, algo, env_folder / f"{algo}_default", base, budget, None))
                    trials.append(None)
                for _ in range(min(batch - len(units), args.trials - done())):
                    trial = study.ask()
                    units.append(_search_unit(args, env_id, algo, env_folder / f"{algo}_trial{trial.number}",
                                              sampled_entry(trial, algo, base, n_actions), budget, trial.number))
                    trials.append(trial)
                report = run_units(units, run_train_unit, backend=args.backend, workers=args.workers, address=args.address,
                                   progress=args.progress, label=f"{env_id} {algo} trials", ray_init=_ray_init(args))
                failed = {f.index: f for f in report.failures}
                for index, (trial, unit, result) in enumerate(zip(trials, units, report.results)):
                    value = None if index in failed or result is None else result["mean_return"]
                    if trial is None:  # the default entry: kept if it trained, re-run next call if not
                        if value is not None:
                            study.set_user_attr("default_return", value)
                        default_pending = False
                    elif value is not None:
                        study.tell(trial, value)
                    else:
                        study.tell(trial, state=optuna.trial.TrialState.FAIL)
                    if index in failed:
                        rows.append({**_row(unit, {}, "failed"), "error": failed[index].error})
                        failures.append(f"{unit.describe()}: {failed[index].error}")
                    elif result is not None:
                        rows.append(result)
            _record_search(folder, env_id, algo, study, base, budget, env_folder)
    return rows, failures


def _search_unit(args, env_id: str, algo: str, out: Path, entry: dict[str, Any], budget: int,
                 trial: int | None) -> TrainUnit:
    """A fresh run of ``entry`` in ``out`` (its ``hyperparams.yml`` written there)."""
    import yaml

    out.mkdir(parents=True, exist_ok=True)
    entry_path = out / "hyperparams.yml"
    entry_path.write_text(yaml.safe_dump({env_id: entry}))
    argv = _train_argv(argparse.Namespace(**{**vars(args), "resume": False}), env_id, algo, args.seeds[0], out,
                       entry_path)
    return TrainUnit(env_id, algo, args.seeds[0], str(out), argv, budget, trial)


def _record_search(folder: Path, env_id: str, algo: str, study, base: dict[str, Any], budget: int,
                   env_folder: Path) -> None:
    """Write the winner's entry into ``<folder>/hyperparams/<algo>.yml`` and the search into ``tuning.json``."""
    import optuna
    import yaml

    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    default_return = study.user_attrs.get("default_return")
    best = max(complete, key=lambda t: t.value) if complete else None
    if best is None and default_return is None:
        return
    sampled_wins = best is not None and (default_return is None or best.value > default_return)
    if sampled_wins:
        entry = yaml.safe_load((env_folder / f"{algo}_trial{best.number}" / "hyperparams.yml").read_text())[env_id]
    else:
        entry = base
    entries_path = folder / "hyperparams" / f"{algo}.yml"
    entries_path.parent.mkdir(exist_ok=True)
    entries = yaml.safe_load(entries_path.read_text()) if entries_path.exists() else {}
    entries_path.write_text(yaml.safe_dump({**(entries or {}), env_id: entry}))

    record_path = folder / "tuning.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {}
    record[f"{env_id}:{algo}"] = {
        "budget_per_trial": budget, "score": "mean return on the score seeds", "sampler": "TPE, rl-zoo3 search space",
        "trials": [{"number": t.number, "state": t.state.name, "value": t.value, "params": t.params}
                   for t in study.trials],
        "search_space": {name: repr(dist) for name, dist in (best.distributions if best else {}).items()},
        "default_return": default_return, "best_trial": best.number if best else None,
        "best_return": best.value if best else None, "winner": f"trial {best.number}" if sampled_wins else "default",
    }
    record_path.write_text(json.dumps(record, indent=1))
    won = f"trial {best.number} ({best.value:.4g})" if sampled_wins else f"the default entry ({default_return:.4g})"
    print(f"{env_id} {algo}: {len(complete)} trials at {budget} steps, default entry {default_return}, "
          f"best: {won}; entry in {entries_path}")


def print_summary(name: str, rows: list[dict]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"campaign {name}: {len(rows)} runs")
    for column in ("env", "algo", "seed/trial", "status", "steps", "wall s", "CPU s", "mean return", "success"):
        table.add_column(column, justify="left" if column in ("env", "algo", "status") else "right", overflow="fold")
    for row in rows:
        who = f"trial {row['trial']}" if row.get("trial") is not None else str(row["seed"])
        number = lambda v, fmt: "–" if v is None else format(v, fmt)  # noqa: E731
        algo = row["algo"] + (f"+{row['guide']}" if row.get("guide") else "")
        table.add_row(row["env_id"], algo, who, row["status"], number(row["timesteps"], "d"),
                      number(row["wall_clock_s"], ".1f"), number(row.get("cpu_s"), ".1f"), number(row["mean_return"], ".4g"),
                      "–" if row["success_rate"] is None else f"{100 * row['success_rate']:.0f} %")
    Console().print(table)


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--name", required=True, help="campaign name: its folder is <root>/<name>")
    parser.add_argument("--envs", nargs="+", required=True)
    parser.add_argument("--algos", nargs="+", default=["ppo"], choices=list(trainer.ALGOS))
    parser.add_argument("--guides", nargs="+", default=["none"], choices=["none", "jsrl", "bc", "dagger", "residual"],
                        help="train each run once per guide (none: plain RL; see train.py --guide)")
    parser.add_argument("--guide-kwarg", action="append", default=[], metavar="KEY=VALUE",
                        help="a setting of train/guided/settings.yml for every guided run")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="training seeds (--optimize: the first)")
    parser.add_argument("--timesteps", type=int, default=None, help="steps per run (default: each entry's n_timesteps)")
    parser.add_argument("--hyperparams-dir", default=str(trainer.HYPERPARAMS_DIR), help="folder of <algo>.yml files")
    parser.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--checkpoint-freq", type=int, default=20_000)
    parser.add_argument("--resume", action="store_true", help="continue every run from its newest checkpoint")
    parser.add_argument("--root", default=str(Path("runs") / "campaign"))
    parser.add_argument("--workers", type=int, default=None, help="parallel runs (default: the cores)")
    parser.add_argument("--backend", default="loky", choices=["loky", "serial", "ray"])
    parser.add_argument("--address", default=None, help="Ray address: auto, ray://HOST:PORT (default: RAY_ADDRESS)")
    parser.add_argument("--optimize", action="store_true", help="search hyperparameters with Optuna")
    parser.add_argument("--trials", type=int, default=20, help="--optimize: trials per (env, algo)")
    parser.add_argument("--storage", default=None, help="--optimize: Optuna storage URL (default sqlite in the folder)")
    parser.add_argument("--no-progress", dest="progress", action="store_false")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error("--workers must be at least 1")
    if args.trials < 1:
        parser.error("--trials must be at least 1")
    trainer.check_schedule(parser, args)
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        rows, failures = optimize(args) if args.optimize else _execute(args, plan_grid(args), f"campaign {args.name}")
    except (ValueError, KeyError, FileNotFoundError) as error:  # bad grid, bad address, missing entry
        print(f"campaign: {error}", file=sys.stderr)
        return 2
    print_summary(args.name, rows)
    folder = _campaign_dir(args)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(rows, indent=1, default=str))
    for line in failures:
        print(f"campaign: failed: {line}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
