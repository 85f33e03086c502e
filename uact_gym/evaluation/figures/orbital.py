"""Figures of ``UAct/CartPendulumSync-v0`` and ``UAct/SphericalPendulum-v0`` episodes.

* cart-pendulums: the angles θ_i against time with the target amplitude (the paper's
  slide-29 figure), and the orbit distance and synchronization error on a log scale;
* spherical pendulum: ε₁ and ε₂ against time with the target amplitude, and the orbit
  distance and out-of-plane angle on a log scale.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402

#: smallest value drawn on the log axes
_LOG_FLOOR = 1e-9


def _final_amplitude(episode: Episode) -> float | None:
    """Final value of the ``amplitude`` metric (amplitude of the reduced-dynamics orbit
    through the final state; it equals the target amplitude on the target orbit), drawn as
    ±guide lines."""
    amplitude = episode.metrics.get("amplitude")
    if amplitude is None or not len(amplitude):
        return None
    return float(amplitude[-1])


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
    """θ_i(t) of every pendulum (slide 29 of the paper) over the orbit distance and the
    synchronization error max|θ_i − θ_j| on a log scale."""
    names = [n for n in episode.state_names if n.startswith("theta_") and not n.startswith("theta_dot")]
    fig, (ax_angles, ax_log) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    for name in names:
        ax_angles.plot(episode.times, episode.state(name), lw=1.2, label=f"θ{name.split('_')[1]}(t)")
    target = _final_amplitude(episode)
    if target is not None:
        for sign in (1, -1):
            ax_angles.axhline(sign * target, color="0.5", lw=0.8, ls=":")
    ax_angles.set_ylabel("angle from upright [rad]")
    ax_angles.legend(fontsize=8, loc="upper right", ncol=min(len(names), 5))
    ax_angles.grid(alpha=0.3)
    _log_panel(ax_log, episode, ("orbit_distance", "sync_error"), ("orbit distance ‖x⊥‖", "sync error max|θi − θj| [rad]"))
    metrics = episode.metrics
    extra = (f"final orbit distance {metrics['orbit_distance'][-1]:.1e}, sync error {metrics['sync_error'][-1]:.1e} rad, "
             f"amplitude {metrics['amplitude'][-1]:.3f} rad") if "orbit_distance" in metrics else "no metrics"
    fig.suptitle(_title(episode, extra), fontsize=9)
    fig.tight_layout()
    return fig


def spherical_angles(episode: Episode) -> plt.Figure:
    """ε₁(t) (swing) and ε₂(t) (out of plane) over the orbit distance and |ε₂| on a log scale."""
    fig, (ax_angles, ax_log) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    ax_angles.plot(episode.times, episode.state("eps1"), lw=1.3, label="ε₁ (swing)")
    ax_angles.plot(episode.times, episode.state("eps2"), lw=1.3, label="ε₂ (out of plane)")
    target = _final_amplitude(episode)
    if target is not None:
        for sign in (1, -1):
            ax_angles.axhline(sign * target, color="0.5", lw=0.8, ls=":")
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
