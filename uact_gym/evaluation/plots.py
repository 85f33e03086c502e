"""Generic figures of recorded episodes: the time series every env gets."""

from __future__ import annotations

from typing import Sequence

import matplotlib

matplotlib.use("Agg")  # noqa: E402  (files only; no display needed)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402


def time_series(episode: Episode, log_scale_metrics: Sequence[str] = (), max_metrics: int = 4) -> plt.Figure:
    """States, actions and the task metrics of one episode against time."""
    metric_names = [n for n in episode.metrics if np.any(np.isfinite(episode.metrics[n]))][:max_metrics]
    rows = 2 + len(metric_names)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 1.9 * rows + 0.6), sharex=True, squeeze=False)
    axes = axes[:, 0]
    t = episode.times
    for i, name in enumerate(episode.state_names):
        axes[0].plot(t, episode.states[:, i], label=name, lw=1.2)
    axes[0].set_ylabel("state")
    axes[0].legend(loc="upper right", fontsize=7, ncol=min(4, len(episode.state_names)))
    t_act = t[1 : 1 + len(episode.actions)]
    for i, name in enumerate(episode.action_names):
        axes[1].step(t_act, episode.actions[:, i], where="pre", label=name, lw=1.0)
    axes[1].set_ylabel("action")
    axes[1].legend(loc="upper right", fontsize=7, ncol=min(4, len(episode.action_names)))
    for ax, name in zip(axes[2:], metric_names):
        series = episode.metrics[name]
        if name in log_scale_metrics:
            ax.semilogy(t, np.maximum(np.abs(series), 1e-12), lw=1.2)
            ax.set_ylabel(f"|{name}|")
        else:
            ax.plot(t, series, lw=1.2)
            ax.set_ylabel(name)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    outcome = "success" if episode.success else (f"failure: {episode.failure}" if episode.failure else "no success")
    fig.suptitle(f"{episode.env_id} — {episode.policy_name}, seed {episode.seed} ({outcome})", fontsize=10)
    fig.tight_layout()
    return fig


def save(fig: plt.Figure, path) -> None:
    fig.savefig(path, dpi=110)
    plt.close(fig)
