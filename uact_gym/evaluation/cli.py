"""``uact-eval``: run policies on a uact_gym env and report what they achieve.

    uact-eval UAct/Unicycle-v0 --episodes 20 --seed 0
    uact-eval UAct/Unicycle-v0 --env-kwarg scenario=3 --env-kwarg episode_time=30 --video

Prints a table (return, success, the env's task metrics, peak effort, time per action),
and writes to ``--out`` (default ``runs/eval/<env>``): ``episodes.csv`` and
``episodes.json`` (one row per episode), ``summary.json``, ``timeseries.png`` of a
representative episode (median return), the env's own figures, and with ``--video`` an
MP4 (GIF if no ffmpeg) of that episode.
"""

from __future__ import annotations

import argparse
import ast
import csv
import json
import sys
from pathlib import Path
from typing import Any, Sequence

import gymnasium as gym

import uact_gym
from uact_gym.evaluation import figures, plots
from uact_gym.evaluation.policies import PolicyLoadError, load_policy
from uact_gym.evaluation.rollout import Episode, run_episode
from uact_gym.evaluation.summary import aggregate, episode_row, representative
from uact_gym.evaluation.sweep import parse_sweep


def parse_kwargs(pairs: Sequence[str]) -> dict[str, Any]:
    """``["scenario=3", "name=swingup"]`` -> ``{"scenario": 3, "name": "swingup"}``."""
    out: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise ValueError(f"expected KEY=VALUE, got {pair!r}")
        key, text = pair.split("=", 1)
        try:
            out[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            out[key] = text
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uact-eval", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("env_id", help=f"one of {sorted(uact_gym.ENV_IDS)}")
    parser.add_argument("--policy", action="append", default=None,
                        help="'analytic' (default) or a path to an SB3 .zip; repeat to compare several")
    parser.add_argument("--algo", default=None, help="SB3 algorithm of a .zip policy (default: read from the file)")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0, help="episode i uses seed SEED + i (paired across policies)")
    parser.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE", help="gymnasium.make kwarg")
    parser.add_argument("--out", default=None, help="output folder (default runs/eval/<env>)")
    parser.add_argument("--video", action="store_true", help="save a video of the representative episode")
    parser.add_argument("--sweep", action="append", default=[], metavar="SPEC",
                        help="robustness sweep, e.g. param:M=0.8,1,1.2 | obs_noise=0,0.01 | act_noise=0,0.05 | "
                             "delay=0,1,2 | push=0,10,20 (repeatable)")
    parser.add_argument("--no-plots", action="store_true")
    return parser


def evaluate(env_id: str, policy_name: str, episodes: int, seed: int, env_kwargs: dict, algo: str | None = None,
             progress=None, wrapper=None, reset_options: dict | None = None) -> list[Episode]:
    """Run ``episodes`` episodes of ``policy_name`` on ``env_id`` with seeds seed, seed+1, ...

    ``wrapper`` (env -> env) adds a perturbation; ``reset_options`` (e.g. other physical
    parameters) apply to every episode. The policy is built on the nominal env first, so a
    reference controller keeps its nominal model under a parameter change.
    """
    env = gym.make(env_id, **env_kwargs)
    policy = load_policy(policy_name, env, algo=algo)
    if wrapper is not None:
        env = wrapper(env)
    label = policy_label(policy_name)
    recorded = []
    for i in range(episodes):
        recorded.append(run_episode(env, policy, seed=seed + i, policy_name=label, env_id=env_id,
                                    reset_options=reset_options))
        if progress is not None:
            progress()
    env.close()
    return recorded


def policy_label(policy_name: str) -> str:
    return policy_name if "/" not in policy_name and not policy_name.endswith(".zip") else Path(policy_name).stem


def run_sweeps(args, env_kwargs: dict, policies: list[str], metric_reductions, out: Path, progress) -> list[Path]:
    """Evaluate every policy at every value of every ``--sweep``; write CSV and plots."""
    nominal = gym.make(args.env_id, **env_kwargs).unwrapped.nominal_params
    written = []
    for spec in args.sweep:
        axis = parse_sweep(spec)
        if axis.kind == "param" and axis.name not in nominal.field_names():
            raise ValueError(f"unknown parameter {axis.name!r} in sweep {spec!r}; known: {list(nominal.field_names())}")
        rows, curves = [], {}
        task = progress.add_task(f"sweep {spec}", total=len(axis.values) * len(policies))
        for value in axis.values:
            for name in policies:
                eps = evaluate(args.env_id, name, args.episodes, args.seed, env_kwargs, args.algo,
                               wrapper=axis.wrapper(value), reset_options=axis.reset_options(value, nominal))
                summary = aggregate([episode_row(e, metric_reductions) for e in eps])
                rows.append({"sweep": spec.split("=")[0], "value": value, "policy": policy_label(name),
                             **{k: m for k, (m, _) in summary.items()}})
                curve = curves.setdefault(policy_label(name), {})
                for key in ["success"] + [k for k in summary if "(" in k][:2]:
                    curve.setdefault(key, []).append(summary[key][0])
                progress.advance(task)
        stem = "sweep_" + spec.split("=")[0].replace(":", "_")
        with open(out / f"{stem}.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        written.append(out / f"{stem}.csv")
        if not args.no_plots:
            plots.save(plots.sweep(axis.label, axis.values, curves), out / f"{stem}.png")
            written.append(out / f"{stem}.png")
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


def print_table(env_id: str, summaries: dict[str, dict[str, tuple[float, float]]], episodes: int) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{env_id}: {episodes} episodes per policy (mean ± std)")
    table.add_column("quantity", no_wrap=True)
    for name in summaries:
        table.add_column(name, justify="right")
    keys = list(next(iter(summaries.values())))
    for key in keys:
        cells = []
        for summary in summaries.values():
            mean, std = summary.get(key, (float("nan"), float("nan")))
            cells.append(f"{100 * mean:.0f} %" if key == "success" else f"{mean:.4g} ± {std:.2g}")
        table.add_row(key.replace("us_per_action", "µs per action"), *cells)
    Console().print(table)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.env_id not in uact_gym.ENV_IDS and args.env_id not in gym.registry:
        print(f"uact-eval: unknown env id {args.env_id!r}; known: {sorted(uact_gym.ENV_IDS)}", file=sys.stderr)
        return 2
    if args.episodes < 1:
        print("uact-eval: --episodes must be at least 1", file=sys.stderr)
        return 2
    try:
        env_kwargs = parse_kwargs(args.env_kwarg)
        for spec in args.sweep:
            parse_sweep(spec)
    except ValueError as error:
        print(f"uact-eval: {error}", file=sys.stderr)
        return 2
    policies = args.policy or ["analytic"]
    out = Path(args.out or Path("runs") / "eval" / args.env_id.replace("/", "_"))
    out.mkdir(parents=True, exist_ok=True)
    from rich.progress import Progress

    all_episodes: dict[str, list[Episode]] = {}
    sweep_files: list[Path] = []
    try:
        base = gym.make(args.env_id, **env_kwargs).unwrapped
        with Progress(transient=True) as progress:
            for name in policies:
                task = progress.add_task(f"{name} on {args.env_id}", total=args.episodes)
                eps = evaluate(args.env_id, name, args.episodes, args.seed, env_kwargs, args.algo,
                               progress=lambda: progress.advance(task))
                label = eps[0].policy_name
                if label in all_episodes:  # the same policy twice: keep both runs apart
                    label = f"{label}#{len(all_episodes) + 1}"
                    for episode in eps:
                        episode.policy_name = label
                all_episodes[label] = eps
            if args.sweep:
                sweep_files = run_sweeps(args, env_kwargs, policies, base.metric_reductions, out, progress)
    except (PolicyLoadError, ValueError, TypeError) as error:
        print(f"uact-eval: {error}", file=sys.stderr)
        return 2
    rows = [episode_row(e, base.metric_reductions) for eps in all_episodes.values() for e in eps]
    summaries = {name: aggregate([episode_row(e, base.metric_reductions) for e in eps]) for name, eps in all_episodes.items()}
    print_table(args.env_id, summaries, args.episodes)

    with open(out / "episodes.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "episodes.json").write_text(json.dumps(rows, indent=1))
    (out / "summary.json").write_text(json.dumps(
        {"env_id": args.env_id, "env_kwargs": env_kwargs, "episodes": args.episodes, "seed": args.seed,
         "policies": {name: {k: {"mean": m, "std": s} for k, (m, s) in summ.items()} for name, summ in summaries.items()}},
        indent=1, default=str))
    written = [out / "episodes.csv", out / "episodes.json", out / "summary.json"] + sweep_files
    if not args.no_plots and len(all_episodes) > 1:
        same_start = [eps[0] for eps in all_episodes.values()]
        plots.save(plots.comparison(same_start), out / "comparison.png")
        written.append(out / "comparison.png")
    if not args.no_plots:
        for name, eps in all_episodes.items():
            chosen = representative(eps)
            suffix = "" if len(all_episodes) == 1 else f"_{name}"
            path = out / f"timeseries{suffix}.png"
            plots.save(plots.time_series(chosen, base.log_scale_metrics), path)
            written.append(path)
            for fig_name, fn, many in figures.figures_for(args.env_id):
                path = out / f"{fig_name}{suffix}.png"
                plots.save(fn(eps) if many else fn(chosen), path)
                written.append(path)
    if args.video:
        for name, eps in all_episodes.items():
            chosen = representative(eps)
            policy_arg = policies[list(all_episodes).index(name)]
            written.append(record_video(args.env_id, env_kwargs, policy_arg, args.algo, chosen.seed, out / f"episode_{name}"))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
