"""What trained policies do, in one of the env's own metrics: per run folder, the final
model acting alone (deterministic; a residual run's on top of its controller, as it was
trained and scored) on a few seeded episodes of the env it was trained on (nominal: without
a training wrapper such as a parameter randomization),
and per episode the mean, the minimum and the fraction of steps below a threshold of
``info["metrics"][metric]``, with the episode's length and how it ended (the failure that
terminated it, ``success``, or ``time``: the horizon reached without success).

    python train/behaviour.py runs/campaign/reward_v0/UAct_2kPi-v1/ppo_seed* --metric tilt --below 1.5708
    python train/behaviour.py RUN... --metric tilt --below 1.5708 --curve docs/learning_curves/x.png  # every checkpoint

This is the comparable measure when two runs were trained on different rewards (their
returns are not): e.g. 2kπ's ``tilt`` (rad from upright; π hanging) says how high each
learner brought the pendulum, whatever reward it was paid. On the orbit envs each episode
also reports the swing measured from its turning points at the episode's end
(``measured_swing()``: amplitude and period per pendulum), which is what the held success
tests, where the ``amplitude`` metric reads the reduced orbit through (θ, θ̇).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

def episode_stats(values: np.ndarray, below: float) -> dict[str, float]:
    """Mean, minimum and fraction of steps below ``below`` of one episode's metric values."""
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"expected a non-empty 1-D series of metric values, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("the metric has non-finite values")
    return {"mean": float(values.mean()), "min": float(values.min()), "fraction_below": float(np.mean(values < below)),
            "steps": int(values.size)}


def run_behaviour(folder: Path, metric: str, below: float, seeds: list[int], model: Path | None = None) -> dict[str, Any]:
    """The final model of the run in ``folder`` (or the checkpoint ``model``) on ``seeds``:
    per-episode :func:`episode_stats`."""
    import gymnasium as gym

    import uact_gym  # noqa: F401  (registers the ids)
    from uact_gym.evaluation.policies import load_agent, residual_record_kwargs
    from uact_gym.evaluation.rollout import run_episode

    meta = json.loads((folder / "meta.json").read_text())
    env = gym.make(meta["env_id"], **(meta.get("env_kwargs") or {}))
    # a residual acts only on top of its controller (a checkpoint has no meta.json beside it)
    agent = load_agent(model or folder / "model.zip", env, meta["algo"], residual=residual_record_kwargs(meta))
    base = env.unwrapped  # the orbit envs under held success (the -v1 ids) measure their swing
    swing = base.measured_swing if hasattr(base, "measured_swing") and base.task.success == "held" else None
    episodes = []
    for seed in seeds:
        episode = run_episode(env, agent, seed=seed)
        if metric not in episode.metrics:
            raise ValueError(f"{meta['env_id']} has no metric {metric!r}; it has {', '.join(episode.metrics)}")
        episodes.append(episode_stats(episode.metrics[metric][1:], below))  # the steps', not the reset's
        episodes[-1]["ended"] = episode.failure or ("success" if episode.success else "time")
        if swing is not None:  # the swing as measured from its turning points, at the episode's end
            episodes[-1]["measured_swing"] = swing()
    env.close()
    return {"run": str(folder), "env_id": meta["env_id"], "env_kwargs": meta.get("env_kwargs") or {},
            "algo": meta["algo"], "seed": meta["seed"], "timesteps": meta["timesteps"], "episodes": episodes}


def checkpoint_curve(folder: Path, metric: str, below: float, seeds: list[int]) -> dict[str, Any]:
    """The run's every checkpoint (``checkpoints/model_<step>_steps.zip``) and its final model
    on ``seeds``: ``steps`` and the mean ``fraction_below`` over the episodes at each."""
    from uact_gym.agents import zoo

    models = sorted(((zoo.checkpoint_step(p), p) for p in (folder / "checkpoints").glob("model_*_steps.zip")))
    meta = json.loads((folder / "meta.json").read_text())
    models.append((int(meta["timesteps"]), folder / "model.zip"))
    points = [(step, np.mean([e["fraction_below"] for e in run_behaviour(folder, metric, below, seeds, path)["episodes"]]))
              for step, path in dict(models).items()]
    kwargs = sorted((meta.get("env_kwargs") or {}).items())
    label = meta["algo"] + (" (" + ", ".join(f"{k}={v}" for k, v in kwargs) + ")" if kwargs else " (the env's defaults)")
    return {"label": label, "steps": [p[0] for p in points], "fraction_below": [float(p[1]) for p in points]}


def plot_curves(curves: list[dict[str, Any]], path: Path, title: str, ylabel: str) -> Path:
    """Each run's curve (thin), coloured by its label (method and env kwargs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {label: f"C{i}" for i, label in enumerate(dict.fromkeys(c["label"] for c in curves))}
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    seen = set()
    for c in curves:
        ax.plot(c["steps"], c["fraction_below"], color=colors[c["label"]], lw=1.2, alpha=0.8,
                label=None if c["label"] in seen else c["label"])
        seen.add(c["label"])
    ax.set_xlabel("environment steps")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _floats(values: list[float | None], digits: int) -> str:
    """``[0.031, -, 0.093]``: rounded, ``-`` where not measured."""
    return "[" + ", ".join("-" if v is None else f"{v:.{digits}f}" for v in values) + "]"


def _endings(episodes: list[dict[str, Any]]) -> str:
    """How the episodes ended, counted: ``"time 3, joint limit elbow 2"`` (a failure's name,
    ``success`` or ``time``: the horizon without success)."""
    return ", ".join(f"{name} {n}" for name, n in Counter(e["ended"] for e in episodes).items())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders (with meta.json and model.zip)")
    parser.add_argument("--metric", required=True, help="a key of the env's info['metrics']")
    parser.add_argument("--below", type=float, required=True, help="threshold for the fraction of steps below it")
    parser.add_argument("--seeds", type=int, nargs="+", default=[30000, 30001, 30002, 30003, 30004])
    parser.add_argument("--json", default=None, help="also write the results here")
    parser.add_argument("--curve", default=None, metavar="PNG",
                        help="evaluate every checkpoint of each run and plot the fraction of steps below the threshold")
    args = parser.parse_args(argv)
    if args.curve:
        curves = [checkpoint_curve(Path(r), args.metric, args.below, args.seeds) for r in args.runs]
        env_id = json.loads((Path(args.runs[0]) / "meta.json").read_text())["env_id"]
        plot_curves(curves, Path(args.curve), f"{env_id}: each run's checkpoints on seeds {args.seeds}",
                    f"fraction of steps with {args.metric} < {args.below:g}")
        for c in curves:
            print(c["label"], " ".join(f"{s}:{f:.2f}" for s, f in zip(c["steps"], c["fraction_below"])))
        if args.json:
            from uact_gym.agents import files

            files.write_json(args.json, curves)
        return 0
    results = [run_behaviour(Path(r), args.metric, args.below, args.seeds) for r in args.runs]
    for r in results:
        eps = r["episodes"]
        print(f"{r['run']}: {args.metric} mean {np.mean([e['mean'] for e in eps]):.3f}, min "
              f"{min(e['min'] for e in eps):.3f}, below {args.below:g}: {100 * np.mean([e['fraction_below'] for e in eps]):.0f} % "
              f"of steps, episode length {np.mean([e['steps'] for e in eps]):.0f} (over {len(eps)} episodes); "
              f"ended: {_endings(eps)}")
        for seed, e in zip(args.seeds, eps):
            if "measured_swing" in e:
                print(f"  seed {seed}: measured swing amplitude {_floats(e['measured_swing']['amplitude'], 3)} rad, "
                      f"period {_floats(e['measured_swing']['period'], 2)} s")
    if args.json:
        from uact_gym.agents import files

        files.write_json(args.json, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
