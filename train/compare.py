"""The README's comparison: every env's reference controller against its shipped agents.

    python train/compare.py --episodes 10 --readme

For each registered env with at least one shipped agent (``uact_gym.agents.available()``), runs the
analytic controller and each agent on the same seeds and reports: success rate, the env's
first task metric, mean peak effort (as a fraction of the action bound), success under
two robustness conditions apart (every physical parameter ×U(0.9, 1.1) per episode,
unknown to the policy; Gaussian action noise of 5 % of the bound), µs per action and the
agent's training cost. Writes ``docs/comparison.md`` and ``docs/comparison.png``; with
``--readme`` also replaces the table between the comparison markers in ``README.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import uact_gym
from uact_gym import agents
from uact_gym.agents import files
from uact_gym.evaluation.policies import load_policy
from uact_gym.evaluation.rollout import run_episode
from uact_gym.evaluation.summary import episode_row
from uact_gym.wrappers import ActionNoise, RandomizeParams

ROOT = Path(__file__).resolve().parents[1]
PARAM_SPREAD = (0.9, 1.1)
ACTION_NOISE = 0.05
MARKERS = ("<!-- comparison:start -->", "<!-- comparison:end -->")


def randomized_params(env: gym.Env) -> gym.Env:
    """Model mismatch: every positive physical parameter that admits ±10 % on its own (not,
    e.g., a ratio already at its bound, nor one that defines the spaces) ×U(0.9, 1.1) per
    episode, unknown to the policy."""
    nominal = env.unwrapped.nominal_params
    fixed = set(getattr(env.unwrapped, "fixed_params", tuple)())  # they define the spaces: not per episode
    names = [n for n in nominal.field_names() if isinstance(getattr(nominal, n), float) and getattr(nominal, n) > 0
             and n not in fixed and _admits(nominal, n)]
    return RandomizeParams(env, {n: PARAM_SPREAD for n in names})


def noisy_actions(env: gym.Env) -> gym.Env:
    """Actuator noise: Gaussian, 5 % of the bound, on every action."""
    return ActionNoise(env, std=ACTION_NOISE)


#: the robustness conditions of the table: column title -> env wrapper
CONDITIONS = {"success, params ±10 %": randomized_params, "success, action noise 5 %": noisy_actions}


def _admits(nominal, name: str) -> bool:
    try:
        for factor in PARAM_SPREAD:
            nominal.replace(**{name: getattr(nominal, name) * factor})
    except ValueError:
        return False
    return True


def measure(env_id: str, policy_name: str, seeds: list[int]) -> dict[str, float]:
    env = gym.make(env_id)
    policy = load_policy(policy_name, env)
    base = env.unwrapped
    metric, how = next(iter(base.metric_reductions.items()))
    how = how if isinstance(how, str) else how[0]
    nominal = [run_episode(env, policy, seed=s, env_id=env_id) for s in seeds]
    rows = [episode_row(e, base.metric_reductions) for e in nominal]
    robust = {}
    for title, wrap in CONDITIONS.items():
        shaken = wrap(gym.make(env_id))
        robust[title] = float(np.mean([run_episode(shaken, policy, seed=s, env_id=env_id).success for s in seeds]))
    bound = base.action_space.high.astype(np.float64)
    return {
        "success": float(np.mean([e.success for e in nominal])),
        "metric_name": f"{metric} ({how})",
        "metric": float(np.nanmean([r[f"{metric} ({how})"] for r in rows])),
        "effort": float(np.mean([np.max(e.peak_effort / bound) for e in nominal])),
        "robust": robust,
        "return": float(np.mean([e.episode_return for e in nominal])),
        "us_per_action": float(1e6 * np.mean([e.seconds_per_action for e in nominal])),
    }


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
    args = parser.parse_args(argv)
    seeds = list(range(args.seed, args.seed + args.episodes))
    lines = [
        "| env | policy | success | task metric | peak effort / bound | " + " | ".join(CONDITIONS) + " | µs / action | training |",
        "|---|---|---|---|---|" + "---|" * len(CONDITIONS) + "---|---|",
    ]
    results = {}
    shipped = agents.available()
    for env_id in sorted(args.env or uact_gym.ENV_IDS):
        algos = shipped.get(env_id, [])
        if not algos:
            continue
        for name in ["analytic"] + algos:
            r = measure(env_id, name, seeds)
            results[(env_id, name)] = r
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
    main()
