"""Honest aggregation of trained agents' scores (Agarwal et al. 2021, ``rliable``): the
interquartile mean (IQM) over runs with a 95 % stratified-bootstrap confidence interval,
and learning curves (steps and wall-clock) per env and method.

    python train/aggregate.py runs/campaign/grid1 --plot docs/learning_curves   # table + figures
    python train/aggregate.py runs/campaign/guided runs/campaign/jsrl --markdown docs/learned.md --readme

A run's score is its mean over its evaluation episodes (a success rate for 0/1 successes);
the IQM is taken over runs (training seeds) and, with several envs, over runs × envs, the
bootstrap resampling runs within each env (stratified). Per-episode values are never pooled
as if they were runs: episodes of one seed are not independent trainings.

``--markdown FILE`` writes the table of every (env, method): its training seeds, what each
run cost (environment steps and, for imitation, teacher-labelled samples; CPU hours per
run from its ``meta.json``, every resumed session included; the machine) and the success
IQM with its interval; ``--readme`` puts the same table between README.md's
``<!-- learned:start -->`` and ``<!-- learned:end -->`` markers.
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from uact_gym.agents import files, zoo
from uact_gym.benchmark import leaderboard

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS_DIR = ROOT / "train" / "hyperparams"
README_MARKERS = ("<!-- learned:start -->", "<!-- learned:end -->")
CURVE_METRICS = ("return", "success", "length")


def run_scores(scores: np.ndarray) -> np.ndarray:
    """(seeds, episodes) or (seeds, episodes, envs) → per-run scores (seeds, envs)."""
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim == 2:
        scores = scores[:, :, None]
    if scores.ndim != 3 or scores.shape[0] < 1 or scores.shape[1] < 1:
        raise ValueError(f"scores must be (seeds, episodes) or (seeds, episodes, envs), got shape {scores.shape}")
    if not np.all(np.isfinite(scores)):
        raise ValueError("scores must be finite")
    return scores.mean(axis=1)


def iqm_ci(scores: Mapping[str, np.ndarray], reps: int = 20_000, confidence: float = 0.95,
           seed: int = 0) -> dict[str, dict[str, float]]:
    """Per method: ``{"iqm", "low", "high", "runs"}`` from its scores (seeds × episodes [× envs]).

    The IQM (rliable's ``aggregate_iqm``: the mean of the middle 50 % of the runs' scores,
    scipy's ``trim_mean(…, 0.25)``) with rliable's stratified percentile bootstrap interval
    over runs (``reps`` resamples, ``confidence`` coverage, reproducible by ``seed``).
    """
    from rliable import library as rly
    from rliable import metrics

    if not scores:
        raise ValueError("no methods to aggregate")
    runs = {name: run_scores(value) for name, value in scores.items()}
    with warnings.catch_warnings():  # rliable passes arch a RandomState, which arch calls deprecated
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        result, saved = {}, np.random.get_state()
        try:
            for name, values in runs.items():  # each method from the same seed: its interval does not depend on the others
                # rliable 1.2 draws its resampled indices from NumPy's global generator, not random_state
                np.random.seed(seed)
                point, interval = rly.get_interval_estimates(
                    {name: values}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps,
                    confidence_interval_size=confidence, random_state=np.random.RandomState(seed))
                result[name] = {"iqm": float(point[name][0]), "low": float(interval[name][0, 0]),
                                "high": float(interval[name][1, 0]), "runs": int(values.shape[0])}
        finally:
            np.random.set_state(saved)
    return result


def curve(folder: Path, metric: str = "return") -> dict[str, np.ndarray] | None:
    """A run folder's learning curve: ``steps``, ``wall_s`` and ``score`` — the periodic
    evaluations' mean return (``metric="return"``), success rate (``"success"``; comparable
    across rewards) or episode length in steps (``"length"``: a terminated episode is shorter),
    or for an imitation run its rounds: samples, CPU seconds so far and the visited episodes'
    success; ``None`` if it has none."""
    if metric not in CURVE_METRICS:
        raise ValueError(f"metric must be one of {', '.join(CURVE_METRICS)}, not {metric!r}")
    clock = folder / "eval" / "clock.json"
    evaluations = folder / "eval" / "evaluations.npz"
    if evaluations.exists():
        with np.load(evaluations) as data:
            steps = data["timesteps"]
            if metric == "success" and "successes" in data:
                score, label = data["successes"].mean(axis=1), "success rate (learner alone)"
            elif metric == "length":
                score, label = data["ep_lengths"].mean(axis=1), "episode length, steps"
            else:
                score, label = data["results"].mean(axis=1), "mean return"
        wall = np.full(len(steps), np.nan)
        if clock.exists():
            record = dict((int(k), v) for k, v in json.loads(clock.read_text()))
            wall = np.array([record.get(int(s), np.nan) for s in steps])
        return {"steps": steps, "wall_s": wall, "score": score, "label": label}
    imitation = folder / "imitation" / "imitation.json"
    if imitation.exists():
        rounds = json.loads(imitation.read_text())["rounds"]
        return {"steps": np.array([r["samples"] for r in rounds]), "wall_s": np.cumsum([r["cpu_s"] for r in rounds]),
                "score": np.array([r["visited_success"] for r in rounds]), "label": "success of the round's episodes (β-mixed)"}
    return None


def plot_curves(runs: Mapping[str, list[Path]], path: Path, title: str, metric: str = "return") -> Path:
    """One figure (steps | wall-clock) of every method's runs (thin) and their mean (thick)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    label = "score"
    for i, (method, folders) in enumerate(sorted(runs.items())):
        color = f"C{i}"
        for folder in folders:
            found = curve(folder, metric)
            if found is None:
                continue
            label = found["label"]
            axes[0].plot(found["steps"], found["score"], color=color, alpha=0.6, lw=1,
                         label=method if folder == folders[0] else None)
            axes[1].plot(found["wall_s"], found["score"], color=color, alpha=0.6, lw=1)
    axes[0].set_xlabel("environment steps (imitation: samples)")
    axes[1].set_xlabel("seconds (imitation: CPU seconds)")
    for ax in axes:
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def collect(*roots: Path) -> dict[str, dict[str, list[Path]]]:
    """Run folders under the ``roots`` (each with a ``meta.json``), pooled, as env → method → folders.

    The method is ``<algo>`` or ``<algo>+<guide>``, qualified in parentheses by whatever makes
    its runs a different experiment, so they are never pooled with the others:
    ``round selected`` (an imitation run that kept its best round on validation episodes),
    ``bc_weight=α`` (RL fine-tuning pulled toward the teacher),
    the run's env kwargs (``reward=v0``), the named hyperparameter entry it trained with
    (:func:`entry_name`: ``tuned``, ``randomized``, ...), and, only where runs that agree on
    all that had different step budgets, the budget (``2M steps``).
    """
    runs: list[tuple[str, str, list[str], int, Path]] = []
    for meta_path in [path for root in roots for path in sorted(Path(root).rglob("meta.json"))]:
        meta = json.loads(meta_path.read_text())
        if "score" not in meta:
            continue
        qualifiers = []
        if "selection" in (meta.get("guide_record") or {}):
            qualifiers.append("round selected")
        if (meta.get("guide_kwargs") or {}).get("bc_weight"):  # fine-tuning pulled toward the teacher (TD3+BC's alpha)
            qualifiers.append(f"bc_weight={meta['guide_kwargs']['bc_weight']:g}")
        qualifiers += [f"{k}={v}" for k, v in sorted((meta.get("env_kwargs") or {}).items())]
        entry = entry_name(meta)
        if entry is not None:
            qualifiers.append(entry)
        runs.append((meta["env_id"], zoo.method_name(meta), qualifiers, int(meta.get("timesteps") or 0), meta_path.parent))
    budgets: dict[tuple[str, str], set[str]] = {}
    for env_id, method, qualifiers, steps, _ in runs:
        budgets.setdefault((env_id, _label(method, qualifiers)), set()).add(budget_text(steps))
    table: dict[str, dict[str, list[Path]]] = {}
    for env_id, method, qualifiers, steps, folder in runs:
        if len(budgets[(env_id, _label(method, qualifiers))]) > 1:
            qualifiers = [*qualifiers, f"{budget_text(steps)} steps"]
        table.setdefault(env_id, {}).setdefault(_label(method, qualifiers), []).append(folder)
    return table


def _label(method: str, qualifiers: list[str]) -> str:
    return method + (f" ({', '.join(qualifiers)})" if qualifiers else "")


def budget_text(steps: int) -> str:
    """A run's step budget to two significant figures in millions (``501,760`` → ``0.5M``)."""
    return f"{steps / 1e6:.2g}M"


def entry_name(meta: Mapping[str, Any]) -> str | None:
    """Which hyperparameter entry a run trained with: ``None`` for the default one
    (``train/hyperparams/<algo>.yml``, or a record without its entry), the folder name of
    ``train/hyperparams/<folder>/<algo>.yml`` whose entry it is (``tuned``, ``randomized``,
    ``finetune``), else ``own entry``. The budget (``n_timesteps``) is not compared: a
    run's own is in its record."""
    used = meta.get("hyperparams")
    if used is None:
        return None
    env_id, algo = meta["env_id"], meta["algo"]
    candidates = [(None, HYPERPARAMS_DIR / f"{algo}.yml")] + [
        (folder.name, folder / f"{algo}.yml") for folder in sorted(HYPERPARAMS_DIR.iterdir()) if folder.is_dir()]
    for name, path in candidates:
        if path.is_file() and _without_budget(_entry(path, env_id, algo)) == _without_budget(used):
            return name
    return "own entry"


def _entry(path: Path, env_id: str, algo: str) -> dict[str, Any] | None:
    import train as trainer  # train/train.py: the same lookup (a later version falls back to its system's entry)

    try:
        return trainer.load_hyperparams(env_id, algo, path)
    except KeyError:
        return None


def _without_budget(entry: Mapping[str, Any] | None) -> dict[str, Any] | None:
    return None if entry is None else {k: v for k, v in entry.items() if k != "n_timesteps"}


def successes(folders: list[Path]) -> np.ndarray:
    """(runs, episodes) of 0/1 success on the score seeds, from each run's ``meta.json``
    (a record older than ``per_seed_success`` gives its success count, in seed order unknown:
    only the run's mean is used)."""
    rows = []
    for folder in folders:
        score = json.loads((folder / "meta.json").read_text())["score"]
        if "per_seed_success" in score:
            rows.append(score["per_seed_success"])
        else:
            n = len(score["seeds"])
            hits = int(round(score["success_rate"] * n))
            rows.append([True] * hits + [False] * (n - hits))
    if len({len(r) for r in rows}) != 1:
        raise ValueError(f"runs were scored on different numbers of episodes: {[len(r) for r in rows]}")
    return np.array(rows, dtype=np.float64)


def cost(folders: list[Path]) -> dict[str, Any]:
    """What the runs cost, from their ``meta.json``: ``steps`` (env steps of RL, per run),
    ``samples`` (teacher-labelled samples of an imitation pass, per run, else ``None``),
    ``cpu_h`` (CPU hours per run), ``seeds`` and ``machines``."""
    steps, samples, cpu_h, seeds, machines = [], [], [], [], set()
    for folder in folders:
        meta = json.loads((folder / "meta.json").read_text())
        steps.append(int(meta.get("timesteps") or 0))
        rounds = (meta.get("guide_record") or {}).get("rounds")
        samples.append(int(rounds[-1]["samples"]) if rounds else None)
        cpu_h.append(float(meta.get("cpu_s") or np.nan) / 3600.0)
        seeds.append(int(meta["seed"]))
        machines.add(str(meta.get("machine", "?")))
    return {"steps": steps, "samples": samples, "cpu_h": cpu_h, "seeds": sorted(seeds), "machines": sorted(machines)}


def _span(values: list[float], fmt: str) -> str:
    """``a`` when all runs agree (to the format), else ``a–b``."""
    low, high = fmt.format(min(values)), fmt.format(max(values))
    return low if low == high else f"{low}–{high}"


def markdown(report: Mapping[str, Mapping[str, dict[str, Any]]],
             costs: Mapping[str, Mapping[str, dict[str, Any]]], episodes: Mapping[str, Mapping[str, int]]) -> str:
    """The table of every (env, method): seeds, cost per run, success IQM [95 % CI]."""
    machines = sorted({m for env in costs.values() for c in env.values() for m in c["machines"]})
    lines = ["| env | method | seeds | env steps per run | teacher-labelled samples per run | CPU h per run "
             "| success IQM [95 % CI] | episodes per seed |", "|---|---|---|---|---|---|---|---|"]
    for env_id in report:
        for method, row in report[env_id].items():
            c = costs[env_id][method]
            samples = [s for s in c["samples"] if s is not None]
            lines.append(
                f"| `{env_id}` | {method} | {', '.join(map(str, c['seeds']))} | {_span(c['steps'], '{:,}')} "
                f"| {_span(samples, '{:,}') if samples else '—'} | {_span(c['cpu_h'], '{:.2f}')} "
                f"| {row['iqm']:.2f} [{row['low']:.2f}, {row['high']:.2f}] | {episodes[env_id][method]} |")
    lines.append("")
    lines.append(f"Success of the policy acting alone on each run's held-out score seeds; IQM over the runs (training "
                 f"seeds) with rliable's 95 % stratified-bootstrap interval. CPU hours: each run's process CPU time, one "
                 f"torch thread, every resumed session included; machine: {', '.join(machines)}.")
    return "\n".join(lines) + "\n"


def tuning_markdown(folder: Path) -> str:
    """The searches of a ``campaign.py --optimize`` folder (its ``tuning.json``) as one
    markdown table per (env, algo): the default entry and every trial, with the mean return
    that scored it, its success on the score seeds, the sampled settings and its CPU time."""
    record = json.loads((Path(folder) / "tuning.json").read_text())
    out = []
    for study, search in record.items():
        env_id, algo = study.rsplit(":", 1)
        runs = Path(folder) / env_id.replace("/", "_")
        out += [f"**{env_id}, {algo}**: {len(search['trials'])} trials of {search['budget_per_trial']:,} steps, "
                f"scored by the {search['score']}; winner: {search['winner']}.", "",
                "| trial | mean return | success | sampled settings | CPU s |", "|---|---|---|---|---|"]
        rows = [("default", search["default_return"], runs / f"{algo}_default", {})]
        rows += [(str(t["number"]), t["value"], runs / f"{algo}_trial{t['number']}", t["params"]) for t in search["trials"]]
        for name, value, run, params in rows:
            meta_path = run / "meta.json"
            meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
            success = meta.get("score", {}).get("success_rate")
            settings = ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items())
            out.append(f"| {name} | {'failed' if value is None else f'{value:.1f}'} "
                       f"| {'—' if success is None else f'{success:.0%}'} | {settings or 'the entry as it is'} "
                       f"| {meta.get('cpu_s', '—')} |")
        out.append("")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("roots", nargs="*", help="campaign or train folders (their runs are pooled per env and method)")
    parser.add_argument("--tuning", default=None, metavar="FOLDER",
                        help="print the searches of a campaign.py --optimize folder as markdown tables, then stop")
    parser.add_argument("--plot", default=None, help="folder for one learning-curve figure per env")
    parser.add_argument("--reps", type=int, default=20_000)
    parser.add_argument("--curve", choices=CURVE_METRICS, default="return",
                        help="what the learning curves plot: the evaluations' mean return, success rate or episode length")
    parser.add_argument("--markdown", default=None, metavar="FILE", help="write the table of methods, costs and IQMs")
    parser.add_argument("--readme", action="store_true", help="also put that table into README.md")
    args = parser.parse_args(argv)
    if args.tuning:
        print(tuning_markdown(Path(args.tuning)))
        return 0
    if not args.roots:
        parser.error("give the campaign or train folders to aggregate (or --tuning FOLDER)")
    found = collect(*map(Path, args.roots))
    report: dict[str, Any] = {}
    costs: dict[str, dict[str, Any]] = {}
    episodes: dict[str, dict[str, int]] = {}
    for env_id, methods in sorted(found.items(), key=lambda item: leaderboard.env_order(item[0])):
        scored = {m: successes(f) for m, f in methods.items()}
        report[env_id] = iqm_ci(scored, reps=args.reps)
        costs[env_id] = {m: cost(f) for m, f in methods.items()}
        episodes[env_id] = {m: int(v.shape[1]) for m, v in scored.items()}
        for method, row in report[env_id].items():
            print(f"{env_id}  {method:16s} success IQM {row['iqm']:.2f} [{row['low']:.2f}, {row['high']:.2f}] "
                  f"over {row['runs']} runs")
        if args.plot:
            plot_curves(methods, Path(args.plot) / f"{env_id.replace('/', '_')}.png", env_id, args.curve)
    print(json.dumps(report, indent=1))
    if args.markdown or args.readme:
        table = markdown(report, costs, episodes)
        if args.markdown:
            command = "python train/aggregate.py " + " ".join(args.roots) + " --markdown " + args.markdown
            files.write_text(args.markdown, f"# Learned baselines over training seeds\n\nGenerated by `{command}` from "
                                            f"the runs' `meta.json`; the methods and their settings: "
                                            f"[learning.md](learning.md).\n\n" + table)
        if args.readme:
            readme = ROOT / "README.md"
            files.write_text(readme, files.replace_between(readme.read_text(), README_MARKERS, table, "README.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
