"""``uact-eval``: run policies on a uact_gym env and report what they achieve.

    uact-eval UAct/Unicycle-v0 --episodes 20 --seed 0
    uact-eval UAct/Unicycle-v0 --env-kwarg scenario=3 --env-kwarg episode_time=30 --video
    uact-eval UAct/Unicycle-v0 --policy analytic --policy ppo --sweep param:M=0.8,1,1.2
    uact-eval UAct/Unicycle-v0 --episodes 100 --workers 2 --backend ray --address auto
    uact-eval UAct/Unicycle-v0 --benchmark --policy analytic --policy ppo --workers 2

``--benchmark`` runs the benchmark protocol instead (every robustness axis at its fixed
levels; ``--levels reduced`` for a quick check) and writes ``scorecard.json``,
``scorecard.md`` and ``scorecard.png`` with ``summary.json`` (``uact_gym.benchmark.command``;
the protocol: docs/benchmark.md).

A policy is ``analytic`` (the env's published controller), the algorithm of an agent
shipped for the env (``ppo``, ``sac``, ...: see ``uact_gym.agents``) or a path to an SB3
``.zip``. Episode i of every policy uses seed SEED + i, so policies meet the same starts.

Prints a table (return, success, the env's task metrics, peak effort, time per action)
and one per sweep. Each run writes to a folder of its own: by default
``runs/eval/<env>/<UTC date_time>/``, with ``runs/eval/<env>/latest`` pointing to the
newest; or ``--out DIR``, which must be new or empty (``--overwrite`` replaces an earlier
uact-eval run there, and only its files). It holds ``episodes.csv`` and
``episodes.json`` (one row per episode; the JSON rows also say what produced the episode:
``env_id``, ``env_kwargs``, ``params``, ``task`` and the observation ``layout``),
``summary.json`` (what was run — env kwargs, policies, seeds, sweeps, package version, git
commit, backend and workers — the results and any failed units),
``timeseries.png`` of a representative episode (median return), the env's own figures,
``sweep_<axis>.csv`` and ``.png`` per sweep, and with ``--video`` an MP4 (GIF without
ffmpeg) of that episode.

Every episode of every policy and sweep value is planned as units of work (batches of
consecutive seeds) and run in one go through ``uact_gym.execution``: on ``--workers``
local processes (default: all cores; ``--workers 1`` runs them in this process), or as
Ray tasks (``--backend ray``, optionally ``--address auto|ray://HOST:PORT|HOST:PORT``, else
``RAY_ADDRESS``, else a local Ray), with a progress bar over units on stderr. The seeds
are part of the plan, so the results are bit-identical on every backend and worker count
(only the measured µs per action differs).

Exit status: 0; 2 for a bad argument (one line on stderr, nothing written), an
unreachable Ray address included; 1 when some units failed: each failure is one line on
stderr (env, policy, seeds, sweep value, error), the other units' results are printed and
written, and ``summary.json`` lists the failures (a sweep cell with a failed unit gets no
row); 130 on Ctrl-C (workers stopped, nothing written).
"""

from __future__ import annotations

import argparse
import ast
import csv
import dataclasses
import datetime
import difflib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Sequence

import gymnasium as gym

import uact_gym
from uact_gym.evaluation import figures, plots
from uact_gym.evaluation.policies import PolicyLoadError, load_policy, training_record
from uact_gym.evaluation.rollout import Episode, run_episode
from uact_gym.evaluation.summary import aggregate, episode_record, episode_row, representative
from uact_gym.evaluation.sweep import Sweep, parse_sweep
from uact_gym.execution import (BACKENDS, AddressError, EpisodeUnit, RunReport, default_workers, plan_episode_units,
                                resolve_address, run_episode_unit, run_units)

#: default output root; a run writes to ``DEFAULT_ROOT/<env>/<UTC date_time>/``
DEFAULT_ROOT = Path("runs") / "eval"
#: env kwargs the command sets itself
RESERVED_KWARGS = {"render_mode": "--video renders the representative episode"}
#: what an earlier run may have written (its files, when its summary.json does not list them)
_OUTPUT_PATTERNS = ("episodes.csv", "episodes.json", "summary.json", "*.png", "episode_*.mp4", "episode_*.gif",
                    "sweep_*.csv", "scorecard.json", "scorecard.md")


class UsageError(ValueError):
    """A command line that cannot run; the message is the one line the user sees."""


@dataclasses.dataclass
class RunConfig:
    """A checked command line: everything one evaluation run needs."""

    env_id: str
    env_kwargs: dict[str, Any]
    policies: list[str]
    labels: list[str]
    algo: str | None
    episodes: int
    seed: int
    sweeps: list[tuple[str, Sweep]]  # (as written, parsed)
    out: str | None
    overwrite: bool
    video: bool
    plots: bool
    argv: list[str]
    backend: str = "loky"
    workers: int | None = 1  # processes (loky) or tasks in flight (Ray; None: no cap)
    address: str | None = None  # Ray only, as given (None: RAY_ADDRESS or a local Ray)
    benchmark: bool = False  # run the benchmark protocol (uact_gym.benchmark) instead
    level_set: str = "full"  # the benchmark's levels: "full" or "reduced"

    @property
    def seeds(self) -> list[int]:
        return list(range(self.seed, self.seed + self.episodes))


# ------------------------------------------------------------------ command line
class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line (argparse's default adds the usage), status 2
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """The description as written, and each option's default where it has one."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or action.default == []:
            return action.help
        return super()._get_help_string(action)


def _count(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="uact-eval", description=__doc__, formatter_class=_HelpFormatter)
    parser.add_argument("env_id", help=f"one of {sorted(uact_gym.ALL_ENV_IDS)}")
    parser.add_argument("--policy", action="append", default=None, metavar="POLICY",
                        help="'analytic' (the default), a shipped agent's algorithm ('ppo', 'sac', ...) "
                             "or a path to an SB3 .zip; repeat to compare several on the same seeds")
    parser.add_argument("--algo", default=None,
                        help="SB3 algorithm of a .zip policy (default: read from the file)")
    parser.add_argument("--episodes", type=_count(1), default=None,
                        help="episodes per policy (and per sweep value; with --benchmark per level, default the "
                             "system's benchmark spec) (default: 10)")
    parser.add_argument("--seed", type=_count(0), default=0, help="episode i uses seed SEED + i (paired across policies)")
    parser.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE",
                        help="gymnasium.make kwarg (VALUE read as a Python literal, else a string); repeatable")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output folder, new or empty (default: a new runs/eval/<env>/<UTC date_time>/)")
    parser.add_argument("--overwrite", action="store_true",
                        help="let --out replace an earlier uact-eval run in DIR (its files only)")
    parser.add_argument("--video", action="store_true", help="save a video of the representative episode")
    parser.add_argument("--sweep", action="append", default=[], metavar="SPEC",
                        help="robustness sweep, e.g. param:M=0.8,1,1.2 | obs_noise=0,0.01 | act_noise=0,0.05 | "
                             "delay=0,1,2 | push=0,10,20 (repeatable; see uact_gym.evaluation.sweep)")
    parser.add_argument("--no-plots", action="store_true", help="write no figures")
    parser.add_argument("--benchmark", action="store_true",
                        help="run the benchmark protocol (every robustness axis at its fixed levels) and write "
                             "scorecard.json, scorecard.md and scorecard.png (see docs/benchmark.md)")
    parser.add_argument("--levels", choices=("full", "reduced"), default="full",
                        help="--benchmark levels: full (the protocol) or reduced (each axis's nominal and last "
                             "level: a quick check, not a score)")
    parser.add_argument("--workers", type=_count(1), default=None, metavar="N",
                        help=f"local processes (default: the usable cores, {default_workers()} here; 1: in this "
                             "process); with --backend ray, the most Ray tasks in flight (default: no cap)")
    parser.add_argument("--backend", choices=BACKENDS, default=None,
                        help="loky: local processes (the default); serial: this process; ray: Ray tasks "
                             "(the default when --address is given)")
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="Ray cluster: auto (a running one), ray://HOST:PORT (Ray Client) or HOST:PORT "
                             "(default: RAY_ADDRESS, else a Ray on this machine, else a new local one)")
    return parser


def parse_kwargs(pairs: Sequence[str]) -> dict[str, Any]:
    """``["scenario=3", "name=swingup"]`` -> ``{"scenario": 3, "name": "swingup"}``.

    A value is read as a Python literal, else kept as a string; an empty or repeated key
    is a ``ValueError``."""
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE, got {pair!r}")
        if key in out:
            raise ValueError(f"{key!r} is given twice")
        try:
            out[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            out[key] = text
    return out


def parse_args(argv: Sequence[str] | None = None) -> RunConfig:
    """The command line, checked against the env (``UsageError`` says what is wrong).

    Builds the env once with its kwargs, checks each sweep on it and loads each policy,
    so a run that starts does not fail on its arguments half-way."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.env_id not in gym.registry:
        close = difflib.get_close_matches(args.env_id, list(uact_gym.ALL_ENV_IDS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise UsageError(f"unknown env id {args.env_id!r}{hint}; known: {sorted(uact_gym.ALL_ENV_IDS)}")
    try:
        env_kwargs = parse_kwargs(args.env_kwarg)
    except ValueError as error:
        raise UsageError(f"--env-kwarg: {error}") from None
    for key, why in RESERVED_KWARGS.items():
        if key in env_kwargs:
            raise UsageError(f"--env-kwarg {key} is set by uact-eval itself ({why})")
    probe = _make_env(args.env_id, env_kwargs)
    sweeps: list[tuple[str, Sweep]] = []
    for spec in args.sweep:
        try:
            axis = parse_sweep(spec)
            axis.check(probe)
        except ValueError as error:
            raise UsageError(f"--sweep {spec}: {error}") from None
        if any(axis.key == other.key for _, other in sweeps):
            raise UsageError(f"--sweep {axis.key} is given twice; put all its values in one sweep")
        sweeps.append((spec, axis))
    policies = args.policy or ["analytic"]
    if any(not name.strip() for name in policies):
        raise UsageError("--policy needs a name: 'analytic', a shipped agent's algorithm or a path to an SB3 .zip")
    if args.algo is not None and not any(name.endswith(".zip") or Path(name).is_file() for name in policies):
        raise UsageError("--algo names the algorithm of a .zip policy, and no --policy is a .zip file")
    if args.out is not None and not args.out.strip():
        raise UsageError("--out needs a folder name")
    for name in policies:
        try:
            load_policy(name, probe, algo=args.algo)
        except (PolicyLoadError, ValueError, TypeError) as error:
            raise UsageError(f"--policy {name}: {error}") from None
    episodes = args.episodes
    if args.benchmark:
        episodes = _check_benchmark(args, env_kwargs)
    elif args.levels != "full":
        raise UsageError("--levels chooses the levels of --benchmark")
    probe.close()
    backend, workers = _check_backend(args.backend, args.workers, args.address)
    return RunConfig(env_id=args.env_id, env_kwargs=env_kwargs, policies=policies, labels=unique_labels(policies),
                     algo=args.algo, episodes=episodes or 10, seed=args.seed, sweeps=sweeps, out=args.out,
                     overwrite=args.overwrite, video=args.video, plots=not args.no_plots, argv=argv,
                     backend=backend, workers=workers, address=args.address, benchmark=args.benchmark,
                     level_set=args.levels)


def _check_benchmark(args: argparse.Namespace, env_kwargs: dict[str, Any]) -> int:
    """The episodes per level of a ``--benchmark`` run (``--episodes`` or the spec's);
    ``UsageError`` for what the benchmark does not take or an env without a spec."""
    from uact_gym.benchmark.protocol import probe

    if args.sweep:
        raise UsageError("--benchmark runs its own axes; it takes no --sweep")
    if args.video:
        raise UsageError("--benchmark records no video; run without --benchmark for one")
    try:
        spec = probe(args.env_id, env_kwargs)[0]
    except ValueError as error:
        raise UsageError(f"--benchmark: {_one_line(error)}") from None
    return args.episodes or spec.episodes


def _check_backend(backend: str | None, workers: int | None, address: str | None) -> tuple[str, int | None]:
    """``(backend, workers)`` as run: ``--address`` implies Ray; local backends default to
    all cores, Ray to no cap. A Ray that is missing, or an address that is malformed or
    where nothing listens, is a ``UsageError``."""
    backend = backend or ("ray" if address is not None else "loky")
    if address is not None and backend != "ray":
        raise UsageError(f"--address {address} is a Ray address; it needs --backend ray")
    if backend != "ray":
        return backend, workers or default_workers()
    try:
        import ray  # noqa: F401
    except ImportError:
        raise UsageError("--backend ray needs Ray: pip install 'uact_gym[ray]'") from None
    try:
        resolve_address(address)
    except AddressError as error:
        raise UsageError(_one_line(error)) from None
    return backend, workers


def _make_env(env_id: str, env_kwargs: dict[str, Any]) -> gym.Env:
    from uact_gym.envs.base import UActEnv

    try:
        env = gym.make(env_id, **env_kwargs)
    except (ValueError, TypeError, gym.error.Error) as error:
        raise UsageError(f"{env_id}: {_one_line(error)}") from None
    if not isinstance(env.unwrapped, UActEnv):
        env.close()
        raise UsageError(f"{env_id} is not a uact_gym env; known: {sorted(uact_gym.ALL_ENV_IDS)}")
    return env


def policy_label(policy_name: str) -> str:
    """A policy's name in tables and files: ``analytic``, ``ppo``, a zip's file stem, or for
    the agent of a training run (``meta.json`` beside it) the run's folder name
    (``ppo_residual_seed0``, not ``model``)."""
    if "/" not in policy_name and not policy_name.endswith(".zip"):
        return policy_name
    path = Path(policy_name)
    return path.parent.name if training_record(path) is not None else path.stem


def unique_labels(policies: Sequence[str]) -> list[str]:
    """:func:`policy_label` of each, a repeated one numbered by position (``analytic#2``)."""
    labels: list[str] = []
    for i, name in enumerate(policies):
        label = policy_label(name)
        labels.append(f"{label}#{i + 1}" if label in labels else label)
    return labels


# ------------------------------------------------------------------ evaluation
def evaluate(env_id: str, policy_name: str, episodes: int, seed: int, env_kwargs: dict, algo: str | None = None,
             progress: Callable[[], None] | None = None, wrapper: Callable[[gym.Env], gym.Env] | None = None,
             reset_options: dict | None = None, label: str | None = None) -> list[Episode]:
    """Run ``episodes`` episodes of ``policy_name`` on ``env_id`` with seeds seed, seed+1, ...

    ``wrapper`` (env -> env) adds a perturbation; ``reset_options`` (e.g. other physical
    parameters) apply to every episode. The policy is built on the nominal env first, so a
    reference controller keeps its nominal model under a parameter change. ``progress`` is
    called after each episode; ``label`` names the policy in the episodes (default
    :func:`policy_label`).

    The in-process reference of the command: its units (``run_episode_unit``) give the
    same episodes on every backend, bit for bit, except the wall-clock ``seconds_per_action``.
    """
    env = gym.make(env_id, **env_kwargs)
    try:
        policy = load_policy(policy_name, env, algo=algo)
        if wrapper is not None:
            env = wrapper(env)
        label = label or policy_label(policy_name)
        recorded = []
        for i in range(episodes):
            recorded.append(run_episode(env, policy, seed=seed + i, policy_name=label, env_id=env_id,
                                        reset_options=reset_options))
            if progress is not None:
                progress()
    finally:
        env.close()
    return recorded


def plan_units(config: RunConfig) -> list[EpisodeUnit]:
    """Every unit of the run: the policies on their seeds (``tag`` ``None``), then each
    sweep value's (``tag`` ``(spec, index of the value)``), all with the same seeds. Each (policy,
    value) cell is split across the workers (``plan_episode_units``: ≤ 25 episodes a
    unit): finer units balance the workers better than a policy loaded once per cell."""
    common = dict(workers=config.workers, env_kwargs=config.env_kwargs, algo=config.algo, labels=config.labels)
    units = plan_episode_units(config.env_id, config.policies, config.seeds, **common)
    for spec, axis in config.sweeps:
        for index, value in enumerate(axis.values):
            units += plan_episode_units(config.env_id, config.policies, config.seeds, sweep=(axis, value),
                                        tag=(spec, index), **common)
    return units


def run_plan(config: RunConfig, units: Sequence[EpisodeUnit], progress: bool | Callable[[int, int], None] = True
             ) -> RunReport:
    """``units`` on the configured backend, in one pool (or one Ray session)."""
    where = "this process" if config.workers == 1 and config.backend != "ray" else (
        f"{config.backend}, " + (f"{config.workers} workers" if config.workers else "all CPUs"))
    return run_units(units, run_episode_unit, backend=config.backend, workers=config.workers, address=config.address,
                     progress=progress, label=f"{config.env_id}: units ({where})")


def _sweep_row(axis: Sweep, value: float, label: str, episodes: list[Episode], reductions) -> dict[str, Any]:
    summary = aggregate([episode_row(e, reductions) for e in episodes])
    return {"sweep": axis.key, "value": value, "policy": label, **{k: m for k, (m, _) in summary.items()}}


def collect(config: RunConfig, units: Sequence[EpisodeUnit], report: RunReport
            ) -> tuple[dict[str, list[Episode]], dict[str, list[dict[str, Any]]]]:
    """``(label -> episodes, sweep spec -> rows)`` from a run of :func:`plan_units`.

    A failed unit's episodes are missing from its policy's list, and a sweep cell (value,
    policy) with a failed unit gets no row rather than a mean over fewer seeds."""
    reductions = gym.make(config.env_id, **config.env_kwargs).unwrapped.metric_reductions
    cells: dict[tuple[Any, str], list[Episode]] = {}
    broken: set[tuple[Any, str]] = set()
    for unit, result in zip(units, report.results):
        cell = (unit.tag, unit.label)
        cells.setdefault(cell, [])
        if result is None:
            broken.add(cell)
        else:
            cells[cell] += result
    results = {label: cells.get((None, label), []) for label in config.labels}
    sweep_rows = {spec: [_sweep_row(axis, value, label, cells[(spec, i), label], reductions)
                         for i, value in enumerate(axis.values) for label in config.labels
                         if ((spec, i), label) not in broken]
                  for spec, axis in config.sweeps}
    return results, sweep_rows


def run_sweep(env_id: str, axis: Sweep, policies: Sequence[str], episodes: int, seed: int, env_kwargs: dict,
              algo: str | None = None, labels: Sequence[str] | None = None,
              progress: bool | Callable[[int, int], None] = False, workers: int | None = 1,
              backend: str = "loky", address: str | None = None) -> list[dict[str, Any]]:
    """One row per (value, policy): the mean of every summary column over the episodes,
    with the same seeds at every value; the perturbation is applied exactly as written
    (``param:NAME``: that field times the value, through ``reset`` options).

    Runs through :func:`run_units` (``workers``, ``backend``, ``address``; ``progress``
    as there: ``progress(done, total)`` over units); a failed unit raises ``UnitsFailed``."""
    config = RunConfig(env_id, dict(env_kwargs), list(policies),
                       list(labels) if labels is not None else unique_labels(policies), algo, episodes, seed,
                       [(axis.key, axis)], None, False, False, False, [], backend, workers, address)
    units = [unit for unit in plan_units(config) if unit.tag is not None]
    report = run_plan(config, units, progress).raise_for_failures()
    return collect(config, units, report)[1][axis.key]


def sweep_curves(rows: list[dict[str, Any]]) -> dict[str, dict[str, list[float]]]:
    """policy -> {success, the first two task metrics} -> one value per sweep value."""
    curves: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        keys = ["success"] + [k for k in row if "(" in k][:2]
        curve = curves.setdefault(row["policy"], {})
        for key in keys:
            curve.setdefault(key, []).append(row[key])
    return curves


# ------------------------------------------------------------------ output folder
def prepare_output(out: str | None, env_id: str, overwrite: bool = False) -> Path:
    """The run's folder, created and writable (``UsageError`` if it cannot be).

    ``out=None``: a new ``DEFAULT_ROOT/<env>/<UTC date_time>[_n]/``. Else ``out`` itself,
    which must be new or empty, or, with ``overwrite``, hold an earlier uact-eval run,
    whose files are removed (nothing else is)."""
    if out is None:
        root = DEFAULT_ROOT / env_id.replace("/", "_")
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d_%H-%M-%S")
        try:
            root.mkdir(parents=True, exist_ok=True)
            for n in range(1, 1000):
                folder = root / (stamp if n == 1 else f"{stamp}_{n}")
                try:
                    folder.mkdir()
                    break
                except FileExistsError:
                    continue
        except OSError as error:
            raise UsageError(f"cannot create an output folder in {root}: {error.strerror or error}") from None
        _check_writable(folder)
        return folder
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    if folder.is_dir() and any(folder.iterdir()):
        if not overwrite:
            raise UsageError(f"--out {out} is not empty; choose a new folder, or pass --overwrite to replace "
                             f"the earlier uact-eval run there")
        _remove_earlier_run(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UsageError(f"cannot create --out {out}: {error.strerror or error}") from None
    _check_writable(folder)
    return folder


def _check_writable(folder: Path) -> None:
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise UsageError(f"cannot write to {folder}: {error.strerror or error}") from None


def _remove_earlier_run(folder: Path) -> None:
    summary = folder / "summary.json"
    if not summary.is_file():
        raise UsageError(f"--out {folder} is not empty and holds no uact-eval run (no summary.json); "
                         f"--overwrite replaces only an earlier uact-eval run")
    try:
        listed = json.loads(summary.read_text()).get("files")
    except (OSError, ValueError, AttributeError):
        listed = None
    if isinstance(listed, list):
        paths = [folder / Path(str(name)).name for name in listed]
    else:
        paths = [p for pattern in _OUTPUT_PATTERNS for p in folder.glob(pattern)]
    try:
        for path in {*paths, summary}:
            if path.is_file():
                path.unlink()
    except OSError as error:
        raise UsageError(f"cannot replace the earlier run in {folder}: {error.strerror or error}") from None


def _point_latest(folder: Path) -> None:
    """``<env folder>/latest`` -> the newest run (a symlink; ``latest.txt`` where links fail)."""
    link = folder.parent / "latest"
    try:
        temporary = folder.parent / f".latest-{os.getpid()}"
        if temporary.is_symlink():
            temporary.unlink()
        temporary.symlink_to(folder.name, target_is_directory=True)
        os.replace(temporary, link)
    except OSError:
        (folder.parent / "latest.txt").write_text(folder.name + "\n")


# ------------------------------------------------------------------ provenance and files
def git_commit(path: Path | None = None) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout holding ``path`` (default: this package);
    ``(None, None)`` outside a checkout or without git."""
    where = Path(path or Path(uact_gym.__file__).resolve().parent)
    try:
        commit = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10)
        if commit.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(where), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit.stdout.strip() or None, (bool(status.stdout.strip()) if status.returncode == 0 else None)


def describe_policy(name: str, label: str, env: gym.Env, algo: str | None = None) -> dict[str, Any]:
    """What a policy argument resolved to: label, argument, kind, SB3 algorithm, file
    (read from the zip, without loading the model)."""
    if name == "analytic":
        return {"label": label, "name": name, "kind": "analytic", "algo": None, "path": None,
                "controller": getattr(env.unwrapped, "reference_controller", None)}
    from uact_gym.agents import ALGORITHMS, algo_from_zip
    from uact_gym.evaluation.policies import shipped_agent_path

    shorthand = {a.lower(): a for a in ALGORITHMS}.get(name.lower())
    path = shipped_agent_path(env.spec.id, name) if shorthand else Path(name)
    return {"label": label, "name": name, "kind": "sb3", "algo": shorthand or algo or algo_from_zip(path),
            "path": str(path.resolve())}


def run_record(config: RunConfig) -> dict[str, Any]:
    """The configuration part of ``summary.json`` (``workers``: processes, or Ray's cap on
    tasks in flight, ``None`` for none; ``address``: the Ray address as given)."""
    env = gym.make(config.env_id, **config.env_kwargs)
    try:
        described = [describe_policy(n, l, env, config.algo) for n, l in zip(config.policies, config.labels)]
    finally:
        env.close()
    commit, dirty = git_commit()
    return {
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "policies": described,
        "episodes": config.episodes,
        "seed": config.seed,
        "seeds": config.seeds,
        "sweeps": [spec for spec, _ in config.sweeps],
        "backend": config.backend,
        "workers": config.workers,
        "address": config.address if config.backend == "ray" else None,
        "uact_gym_version": uact_gym.__version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "command": ["uact-eval", *config.argv],
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    """``rows`` with a header line; an empty file when there are none (every unit failed)."""
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else [])
        writer.writeheader()
        writer.writerows(rows)
    return path


def write_results(config: RunConfig, out: Path, results: dict[str, list[Episode]],
                  sweep_rows: dict[str, list[dict[str, Any]]], failures: Sequence[Any] = ()) -> list[Path]:
    """Every file of the run (see the module docstring); returns their paths.

    ``failures``: the run's ``UnitFailure`` s, listed in ``summary.json``; a policy with no
    episodes left has no summary, a sweep with a missing cell no plot."""
    reductions = gym.make(config.env_id, **config.env_kwargs).unwrapped.metric_reductions
    rows = [episode_row(e, reductions) for eps in results.values() for e in eps]
    summaries = {label: aggregate([episode_row(e, reductions) for e in eps]) for label, eps in results.items() if eps}
    written = [_write_csv(out / "episodes.csv", rows)]
    records = [episode_record(e) for eps in results.values() for e in eps]  # what produced each episode
    (out / "episodes.json").write_text(json.dumps([{**row, **record} for row, record in zip(rows, records)], indent=1))
    written.append(out / "episodes.json")
    for spec, axis in config.sweeps:
        written.append(_write_csv(out / f"{axis.stem}.csv", sweep_rows[spec]))
        if config.plots and len(sweep_rows[spec]) == len(axis.values) * len(config.labels):
            plots.save(plots.sweep(axis.label, axis.values, sweep_curves(sweep_rows[spec])), out / f"{axis.stem}.png")
            written.append(out / f"{axis.stem}.png")
    written += write_figures(config, out, results)
    written.append(out / "summary.json")
    summary = {**run_record(config),
               "results": {label: {k: {"mean": m, "std": s} for k, (m, s) in summ.items()}
                           for label, summ in summaries.items()},
               "failures": [{"env_id": f.unit.env_id, "policy": f.unit.label, "seeds": list(f.unit.seeds),
                             "sweep": f.unit.tag[0] if f.unit.tag else None,
                             "value": f.unit.sweep[1] if f.unit.sweep else None, "error": f.error} for f in failures],
               "files": [p.name for p in written]}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    return written


def write_figures(config: RunConfig, out: Path, results: dict[str, list[Episode]]) -> list[Path]:
    """Comparison, time-series and the env's own figures (unless ``--no-plots``), videos."""
    written: list[Path] = []
    base = gym.make(config.env_id, **config.env_kwargs).unwrapped
    names = dict(zip(config.labels, config.policies))
    results = {label: eps for label, eps in results.items() if eps}  # a policy whose units all failed: none
    if config.plots and len(results) > 1:
        plots.save(plots.comparison([eps[0] for eps in results.values()]), out / "comparison.png")
        written.append(out / "comparison.png")
    for label, eps in results.items():
        name = names[label]
        chosen = representative(eps)
        suffix = "" if len(config.labels) == 1 else f"_{label}"
        if config.plots:
            path = out / f"timeseries{suffix}.png"
            plots.save(plots.time_series(chosen, base.log_scale_metrics), path)
            written.append(path)
            for fig_name, fn, many in figures.figures_for(config.env_id):
                path = out / f"{fig_name}{suffix}.png"
                plots.save(fn(eps) if many else fn(chosen), path)
                written.append(path)
        if config.video:
            written.append(record_video(config.env_id, config.env_kwargs, name, config.algo, chosen.seed,
                                        out / f"episode_{label}"))
    base.close()
    return written


def record_video(env_id: str, env_kwargs: dict, policy_name: str, algo: str | None, seed: int, path: Path) -> Path:
    """Re-run one episode with rendering and write it as MP4 (or GIF without ffmpeg)."""
    import imageio.v2 as imageio

    env = gym.make(env_id, render_mode="rgb_array", **env_kwargs)
    policy = load_policy(policy_name, env, algo=algo)
    fps = env.metadata.get("render_fps", 30)
    every = max(1, int(round(fps / 30)))
    episode = run_episode(env, policy, seed=seed, env_id=env_id, render=True, render_every=every)
    env.close()
    rate = max(1, int(round(fps / every)))
    try:
        imageio.mimsave(path.with_suffix(".mp4"), episode.frames, fps=rate, macro_block_size=1)
        return path.with_suffix(".mp4")
    except Exception:  # no ffmpeg backend: fall back to GIF
        imageio.mimsave(path.with_suffix(".gif"), episode.frames, duration=1.0 / rate)
        return path.with_suffix(".gif")


# ------------------------------------------------------------------ terminal
def _cell(key: str, mean: float, std: float | None = None) -> str:
    if key == "success":
        return f"{100 * mean:.0f} %"
    return f"{mean:.4g}" if std is None else f"{mean:.4g} ± {std:.2g}"


def print_table(env_id: str, summaries: dict[str, dict[str, tuple[float, float]]], episodes: int) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(f"{env_id}: {episodes} episodes per policy (mean ± std)"))
    table.add_column("quantity", no_wrap=True)
    for name in summaries:
        table.add_column(escape(name), justify="right")
    keys = list(next(iter(summaries.values())))
    for key in keys:
        cells = [_cell(key, *summary.get(key, (float("nan"), float("nan")))) for summary in summaries.values()]
        table.add_row(escape(key.replace("us_per_action", "µs per action")), *cells)
    Console().print(table)


def print_sweep_table(axis: Sweep, rows: list[dict[str, Any]], episodes: int) -> None:
    """value × policy: success, return and the first two task metrics (means)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    keys = ["success", "return"] + [k for k in rows[0] if "(" in k][:2]
    table = Table(title=escape(f"sweep {axis.key}: {axis.label}, {episodes} episodes per cell (means)"))
    table.add_column("value", justify="right")
    table.add_column("policy")
    for key in keys:
        table.add_column(key, justify="right")
    for row in rows:
        table.add_row(f"{row['value']:g}", escape(row["policy"]), *(_cell(k, row[k]) for k in keys))
    Console().print(table)


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def _remove_if_empty(folder: Path | None) -> None:
    if folder is not None and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status (see the module docstring)."""
    created: list[Path] = []
    try:
        return _main(argv, created.append)
    except KeyboardInterrupt:  # the execution layer has stopped the workers by now
        print("uact-eval: interrupted", file=sys.stderr)
        return 130
    finally:
        for folder in created:  # a run that wrote nothing leaves no folder behind
            _remove_if_empty(folder)


def _main(argv: Sequence[str] | None, created: Callable[[Path], None]) -> int:
    try:
        config = parse_args(argv)
        out = prepare_output(config.out, config.env_id, config.overwrite)
    except UsageError as error:
        print(f"uact-eval: {_one_line(error)}", file=sys.stderr)
        return 2
    created(out)
    if config.benchmark:
        from uact_gym.benchmark import command

        return command.run(config, out)
    units = plan_units(config)
    try:
        report = run_plan(config, units)
    except ValueError as error:  # AddressError (Ray could not be reached) included: nothing ran
        print(f"uact-eval: {_one_line(error)}", file=sys.stderr)
        return 2
    for failure in report.failures:
        print(f"uact-eval: {_failure_line(failure)}", file=sys.stderr)
    results, sweep_rows = collect(config, units, report)
    reductions = gym.make(config.env_id, **config.env_kwargs).unwrapped.metric_reductions
    summaries = {label: aggregate([episode_row(e, reductions) for e in eps]) for label, eps in results.items() if eps}
    if summaries:
        print_table(config.env_id, summaries, config.episodes)
    for spec, axis in config.sweeps:
        if sweep_rows[spec]:
            print_sweep_table(axis, sweep_rows[spec], config.episodes)
    written = write_results(config, out, results, sweep_rows, report.failures)
    if config.out is None:
        _point_latest(out)
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    if report.failures:
        print(f"uact-eval: {len(report.failures)} of {len(units)} units failed (above); the other results are "
              f"in {out}", file=sys.stderr)
        return 1
    return 0


def _failure_line(failure: Any) -> str:
    """``env ..., policy ..., seeds ..., sweep ...: Error: message`` on one line."""
    return f"{failure.unit.describe()}: {' '.join(failure.error.split())}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
