"""Figures of ``UAct/CartPendulumSync-v0`` and ``UAct/SphericalPendulum-v0`` episodes.

* cart-pendulums: the angles θ_i against time with the target amplitude (the paper's
  slide-29 figure), and the orbit distance and synchronization error on a log scale;
* spherical pendulum: ε₁ and ε₂ against time with the target amplitude, and the orbit
  distance and out-of-plane angle on a log scale.

Everything drawn is rebuilt from the episode's record: the angles are the observation's
blocks by name through ``episode.layout``, the target amplitude is the episode's ``Task``'s.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402
from uact_gym.models import cart_pendulum, spherical_pendulum  # noqa: E402

#: smallest value drawn on the log axes
_LOG_FLOOR = 1e-9


def _amplitude_guides(ax, amplitude: float) -> None:
    """±``amplitude`` (the task's target, rad) as dotted lines."""
    for sign in (1, -1):
        ax.axhline(sign * amplitude, color="0.5", lw=0.8, ls=":")


def _log_panel(ax, episode: Episode, names: tuple[str, ...], labels: tuple[str, ...]) -> None:
    for name, label in zip(names, labels):
        if name in episode.metrics:
            ax.semilogy(episode.times, np.maximum(np.abs(episode.metrics[name]), _LOG_FLOOR), lw=1.3, label=label)
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")


def _title(episode: Episode, extra: str) -> str:
    peak = episode.peak_effort.max() if len(episode.actions) else 0.0
    ending = f", {episode.failure}" if episode.failure else ""
    return f"{episode.env_id} — {episode.policy_name}, seed {episode.seed}\n{extra}, peak |u| {peak:.2f} N{ending}"


def cart_angles(episode: Episode) -> plt.Figure:
    """θ_i(t) of every pendulum (slide 29 of the paper) with the task's ±amplitude, over the
    orbit distance and the synchronization error max|θ_i − θ_j| on a log scale."""
    angles = episode.observed("theta")
    fig, (ax_angles, ax_log) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    for i, column in enumerate(angles.T, start=1):
        ax_angles.plot(episode.times, column, lw=1.2, label=f"θ{i}(t)")
    _amplitude_guides(ax_angles, episode.task_settings(cart_pendulum.Task).amplitude)
    ax_angles.set_ylabel("angle from upright [rad]")
    ax_angles.legend(fontsize=8, loc="upper right", ncol=min(angles.shape[1], 5))
    ax_angles.grid(alpha=0.3)
    _log_panel(ax_log, episode, ("orbit_distance", "sync_error"), ("orbit distance ‖x⊥‖", "sync error max|θi − θj| [rad]"))
    metrics = episode.metrics
    extra = (f"final orbit distance {metrics['orbit_distance'][-1]:.1e}, sync error {metrics['sync_error'][-1]:.1e} rad, "
             f"amplitude {metrics['amplitude'][-1]:.3f} rad") if "orbit_distance" in metrics else "no metrics"
    fig.suptitle(_title(episode, extra), fontsize=9)
    fig.tight_layout()
    return fig


def spherical_angles(episode: Episode) -> plt.Figure:
    """ε₁(t) (swing) and ε₂(t) (out of plane) with the task's ±amplitude, over the orbit
    distance and |ε₂| on a log scale."""
    swing, out_of_plane = episode.observed("angles").T
    fig, (ax_angles, ax_log) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    ax_angles.plot(episode.times, swing, lw=1.3, label="ε₁ (swing)")
    ax_angles.plot(episode.times, out_of_plane, lw=1.3, label="ε₂ (out of plane)")
    _amplitude_guides(ax_angles, episode.task_settings(spherical_pendulum.Task).amplitude)
    ax_angles.set_ylabel("angle [rad]")
    ax_angles.legend(fontsize=8, loc="upper right")
    ax_angles.grid(alpha=0.3)
    _log_panel(ax_log, episode, ("orbit_distance", "out_of_plane"), ("orbit distance ‖x⊥‖", "|ε₂| [rad]"))
    metrics = episode.metrics
    extra = (f"final orbit distance {metrics['orbit_distance'][-1]:.1e}, |ε₂| {metrics['out_of_plane'][-1]:.1e} rad, "
             f"amplitude {metrics['amplitude'][-1]:.3f} rad") if "orbit_distance" in metrics else "no metrics"
    fig.suptitle(_title(episode, extra), fontsize=9)
    fig.tight_layout()
    return fig


__all__ = ["cart_angles", "spherical_angles"]
