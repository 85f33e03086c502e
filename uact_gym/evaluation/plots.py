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


def comparison(episodes: Sequence[Episode], max_states: int = 6) -> plt.Figure:
    """The same start under several policies: each state component and the action, overlaid."""
    first = episodes[0]
    names = list(first.state_names[:max_states])
    rows = len(names) + len(first.action_names)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 1.5 * rows + 0.8), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for episode in episodes:
        for ax, name in zip(axes, names):
            ax.plot(episode.times, episode.state(name), lw=1.2, label=episode.policy_name)
            ax.set_ylabel(name, fontsize=8)
        for j, name in enumerate(episode.action_names):
            ax = axes[len(names) + j]
            ax.step(episode.times[1 : 1 + len(episode.actions)], episode.actions[:, j], where="pre", lw=1.0)
            ax.set_ylabel(name, fontsize=8)
    axes[0].legend(fontsize=8, loc="upper right")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{first.env_id}: policies from the same start (seed {first.seed})", fontsize=10)
    fig.tight_layout()
    return fig


def sweep(label: str, values: Sequence[float], results: dict[str, dict[str, Sequence[float]]]) -> plt.Figure:
    """Success rate and each summarized metric against the perturbation size, per policy.

    ``results[policy][quantity]`` is one value per entry of ``values``."""
    quantities = list(next(iter(results.values())))
    fig, axes = plt.subplots(1, len(quantities), figsize=(4 * len(quantities), 3.2), squeeze=False)
    for ax, quantity in zip(axes[0], quantities):
        for policy, table in results.items():
            ax.plot(values, table[quantity], "o-", label=policy)
        ax.set_xlabel(label)
        ax.set_title(quantity, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig
