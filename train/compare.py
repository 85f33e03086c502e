"""The README's comparison: every env's reference controller against its shipped agents.

    python train/compare.py --episodes 10 --readme

For each registered env with at least one shipped agent (``uact_gym.agents.available()``), runs the
analytic controller and each agent on the same seeds and reports: success rate, the env's
first task metric, mean peak effort (as a fraction of the action bound), success under
two robustness conditions apart (every physical parameter ×U(0.9, 1.1) per episode,
unknown to the policy; Gaussian action noise of 5 % of the bound), µs per action and the
agent's training cost. Writes ``docs/comparison.md`` and ``docs/comparison.png``; with
``--readme`` also replaces the table between the comparison markers in ``README.md``.

Every (env, policy, condition) is planned as episode units and run in one go through
``uact_gym.execution`` (``--workers``, default all cores; ``--backend ray`` and
``--address`` for Ray), so the rows are bit-identical for every backend and worker count
(except the wall-clock µs per action). The conditions are data (rl-zoo3 ``env_wrapper``
specs), so a unit runs on any worker. When a unit fails, each failure is one line on
stderr, the other rows are printed but no file is written (a partial table never
replaces the full one), and the exit status is 1.

    python train/compare.py --episodes 10 --workers 2
    python train/compare.py --episodes 10 --backend ray --address auto

The benchmark leaderboard (``--scorecards DIR``): instead of running anything, reads every
``scorecard.json`` under DIR (written by ``uact-eval ENV --benchmark``; per env the newest
full-protocol one) and writes ``docs/benchmark/leaderboard.md`` with each env's figure
copied next to it as ``docs/benchmark/<env>.png``; with ``--readme`` the table also
replaces the one between the leaderboard markers in ``README.md``
(``uact_gym.benchmark.leaderboard``; the protocol: docs/benchmark.md).

    python train/compare.py --scorecards runs/eval --readme
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import uact_gym
from uact_gym import agents
from uact_gym.agents import files
from uact_gym.agents.files import replace_between
from uact_gym.evaluation.summary import episode_row
from uact_gym.execution import BACKENDS, plan_episode_units, run_episode_unit, run_units

ROOT = Path(__file__).resolve().parents[1]
PARAM_SPREAD = (0.9, 1.1)
ACTION_NOISE = 0.05
MARKERS = ("<!-- comparison:start -->", "<!-- comparison:end -->")
LEADERBOARD_MARKERS = ("<!-- leaderboard:start -->", "<!-- leaderboard:end -->")


def randomized_params(env: gym.Env) -> dict:
    """Model mismatch: every positive physical parameter that admits ±10 % on its own (not,
    e.g., a ratio already at its bound, nor one that defines the spaces) ×U(0.9, 1.1) per
    episode, unknown to the policy. Returns the wrapper spec for ``env``."""
    nominal = env.unwrapped.nominal_params
    fixed = set(getattr(env.unwrapped, "fixed_params", tuple)())  # they define the spaces: not per episode
    names = [n for n in nominal.field_names() if isinstance(getattr(nominal, n), float) and getattr(nominal, n) > 0
             and n not in fixed and _admits(nominal, n)]
    return {"uact_gym.wrappers.RandomizeParams": {"multipliers": {n: PARAM_SPREAD for n in names}}}


def noisy_actions(env: gym.Env) -> dict:
    """Actuator noise: Gaussian, 5 % of the bound, on every action. Returns the wrapper spec."""
    return {"uact_gym.wrappers.ActionNoise": {"std": ACTION_NOISE}}


#: the robustness conditions of the table: column title -> (env -> wrapper spec, data that
#: ``uact_gym.execution.build_wrapper`` turns into the wrapper in the worker)
CONDITIONS = {"success, params ±10 %": randomized_params, "success, action noise 5 %": noisy_actions}


def _admits(nominal, name: str) -> bool:
    try:
        for factor in PARAM_SPREAD:
            nominal.replace(**{name: getattr(nominal, name) * factor})
    except ValueError:
        return False
    return True


def plan(env_policies: dict[str, list[str]], seeds: list[int], workers: int | None) -> list:
    """The episode units of every (env, policy): nominal (``tag`` ``(env, policy, None)``),
    then each condition (``tag`` ``(env, policy, title)``), on the same seeds."""
    units = []
    for env_id, names in env_policies.items():
        probe = gym.make(env_id)
        specs = {None: None, **{title: condition(probe) for title, condition in CONDITIONS.items()}}
        probe.close()
        for name in names:
            for title, spec in specs.items():
                units += plan_episode_units(env_id, [name], seeds, workers=workers, wrapper=spec,
                                            tag=(env_id, name, title))
    return units


def summarize(env_id: str, nominal: list, robust: dict[str, list]) -> dict[str, float]:
    """One table row from the nominal episodes and each condition's (same seeds)."""
    base = gym.make(env_id).unwrapped
    metric, how = next(iter(base.metric_reductions.items()))
    how = how if isinstance(how, str) else how[0]
    rows = [episode_row(e, base.metric_reductions) for e in nominal]
    bound = base.action_space.high.astype(np.float64)
    return {
        "success": float(np.mean([e.success for e in nominal])),
        "metric_name": f"{metric} ({how})",
        "metric": float(np.nanmean([r[f"{metric} ({how})"] for r in rows])),
        "effort": float(np.mean([np.max(e.peak_effort / bound) for e in nominal])),
        "robust": {title: float(np.mean([e.success for e in eps])) for title, eps in robust.items()},
        "return": float(np.mean([e.episode_return for e in nominal])),
        "us_per_action": float(1e6 * np.mean([e.seconds_per_action for e in nominal])),
    }


def measure_all(env_policies: dict[str, list[str]], seeds: list[int], workers: int | None = None,
                backend: str = "loky", address: str | None = None, progress: bool = True):
    """``({(env, policy): row}, failures)``: every row whose units all ran, and the
    ``UnitFailure`` s; one ``run_units`` call for the whole table."""
    units = plan(env_policies, seeds, workers)
    report = run_units(units, run_episode_unit, backend=backend, workers=workers, address=address,
                       progress=progress, label="comparison: units")
    cells: dict[tuple, list] = {}
    for unit, result in zip(units, report.results):
        cells.setdefault(unit.tag, []).append(result)
    failed = {unit.tag[:2] for unit, result in zip(units, report.results) if result is None}
    results = {}
    for env_id, names in env_policies.items():
        for name in names:
            if (env_id, name) in failed:
                continue
            eps = {title: [e for batch in cells[(env_id, name, title)] for e in batch] for title in [None, *CONDITIONS]}
            results[(env_id, name)] = summarize(env_id, eps.pop(None), eps)
    return results, report.failures


def training_cost(env_id: str, algo: str) -> str:
    meta = agents.meta(env_id, algo)
    return f"{meta['timesteps'] / 1e3:.0f} k steps, {meta['wall_clock_s'] / 60:.0f} min"


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1000, help="first seed (unseen in training and in the agents' scores)")
    parser.add_argument("--readme", action="store_true", help="rewrite the table in README.md")
    parser.add_argument("--env", action="append", default=None, help="only these env ids (repeatable)")
    parser.add_argument("--out", default=str(ROOT / "docs"), help="folder for comparison.md and comparison.png")
    parser.add_argument("--workers", type=int, default=None,
                        help="local processes (default: the cores; 1: this process), or Ray's cap on tasks in flight")
    parser.add_argument("--backend", choices=BACKENDS, default=None,
                        help="loky (default), serial or ray (the default when --address is given)")
    parser.add_argument("--address", default=None,
                        help="Ray address: auto, ray://HOST:PORT or HOST:PORT (default: RAY_ADDRESS, else a local Ray)")
    parser.add_argument("--scorecards", default=None, metavar="DIR",
                        help="build the benchmark leaderboard from the scorecards under DIR (runs nothing); "
                             "with --readme also into README.md")
    args = parser.parse_args(argv)
    if args.scorecards is not None:
        return leaderboard_main(parser, args)
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")
    backend = args.backend or ("ray" if args.address is not None else "loky")
    if args.address is not None and backend != "ray":
        parser.error(f"--address {args.address} is a Ray address; it needs --backend ray")
    seeds = list(range(args.seed, args.seed + args.episodes))
    lines = [
        "| env | policy | success | task metric | peak effort / bound | " + " | ".join(CONDITIONS) + " | µs / action | training |",
        "|---|---|---|---|---|" + "---|" * len(CONDITIONS) + "---|---|",
    ]
    shipped = agents.available()
    env_policies = {env_id: ["analytic"] + shipped[env_id] for env_id in sorted(args.env or uact_gym.ENV_IDS)
                    if shipped.get(env_id)}
    try:
        results, failures = measure_all(env_policies, seeds, args.workers, backend, args.address)
    except ValueError as error:  # AddressError, no Ray: nothing ran
        parser.exit(2, f"{parser.prog}: {' '.join(str(error).split())}\n")
    for failure in failures:
        print(f"{parser.prog}: {failure.unit.describe()}: {' '.join(failure.error.split())}", file=sys.stderr)
    for (env_id, name), r in results.items():
        cost = "—" if name == "analytic" else training_cost(env_id, name)
        lines.append(
            f"| `{env_id}` | {name} | {100 * r['success']:.0f} % | {r['metric_name']} = {r['metric']:.3g} | "
            f"{r['effort']:.2f} | " + " | ".join(f"{100 * r['robust'][c]:.0f} %" for c in CONDITIONS)
            + f" | {r['us_per_action']:.0f} | {cost} |"
        )
    table = "\n".join(lines)
    note = (f"\n\n{args.episodes} episodes per row on seeds {seeds[0]}–{seeds[-1]} (unseen in training). Success is "
            "each env's own criterion at the episode's last step (see its docstring). Robustness: every "
            f"physical parameter ×U{PARAM_SPREAD} per episode, unknown to the policy; or Gaussian action noise of "
            f"{ACTION_NOISE:.0%} of the bound. Produced by `python train/compare.py --readme`.\n")
    if failures:
        print(table + note)
        parser.exit(1, f"{parser.prog}: {len(failures)} units failed (above); wrote nothing\n")
    docs = Path(args.out)
    docs.mkdir(parents=True, exist_ok=True)
    files.write_text(docs / "comparison.md", table + note)
    plot(results, docs / "comparison.png")
    if args.readme:
        readme = (ROOT / "README.md").read_text()
        start, end = readme.index(MARKERS[0]) + len(MARKERS[0]), readme.index(MARKERS[1])
        files.write_text(ROOT / "README.md", readme[:start] + "\n" + table + note + readme[end:])
    print(table + note)
    return table


def leaderboard_main(parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """``--scorecards DIR``: the leaderboard (``leaderboard.md``, in ``--out``'s benchmark folder) and README.md."""
    from uact_gym.benchmark import leaderboard

    folder = Path(args.out) / "benchmark"
    try:
        chosen, notes = leaderboard.collect(Path(args.scorecards), folder)
        table = leaderboard.table(chosen)
        readme = None
        if args.readme:
            readme = replace_between((ROOT / "README.md").read_text(), LEADERBOARD_MARKERS,
                                     leaderboard.table(chosen, "docs/benchmark/"), "README.md")
    except ValueError as error:
        parser.exit(2, f"{parser.prog}: {' '.join(str(error).split())}\n")
    for note in notes:
        print(f"{parser.prog}: {note}", file=sys.stderr)
    files.write_text(folder / "leaderboard.md", "# Benchmark leaderboard\n\n" + table)
    if readme is not None:
        files.write_text(ROOT / "README.md", readme)
    print(table)
    return table


def _success(result: dict | None, key: str) -> float:
    """Success rate ``key`` ("success" or a robustness condition) of one row; NaN if absent."""
    if result is None:
        return float("nan")
    return result["success"] if key == "success" else result["robust"][key]


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({env for env, _ in results})
    policies = sorted({name for _, name in results}, key=lambda n: (n != "analytic", n))
    keys = [("success", "success (nominal)")] + [(c, c) for c in CONDITIONS]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.5 * len(keys), 3.5))
    width = 0.8 / len(policies)
    for k, name in enumerate(policies):
        x = np.arange(len(envs)) + k * width
        for ax, (key, _) in zip(axes, keys):
            values = [_success(results.get((e, name)), key) for e in envs]
            ax.bar(x, values, width, label=name)
    for ax, (_, title) in zip(axes, keys):
        ax.set_xticks(np.arange(len(envs)) + 0.4 - width / 2, [e.split("/")[1] for e in envs], rotation=20, fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_title(title)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:  # the execution layer has stopped the workers by now
        print("compare.py: interrupted", file=sys.stderr)
        sys.exit(130)
