"""Figures of ``UAct/HeavyTop-v0`` episodes: the tilt on a log scale with Γ, Ω and the
rotors against time, and the tilt of many episodes together.

Everything drawn is rebuilt from the episode's record: the observation's blocks by name
through ``episode.layout``, the success threshold and torque bound from its ``Task``, the
equilibrium spin Ω₃ᵉ from its ``Params``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402
from uact_gym.models import heavy_top as model  # noqa: E402

#: smallest tilt drawn on the log axis, rad
_TILT_FLOOR = 1e-13
_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _tilt(episode: Episode) -> np.ndarray:
    if "tilt" in episode.metrics:
        return episode.metrics["tilt"]
    return np.array([model.tilt_angle(g) for g in episode.observed("gamma")])


def equilibrium_spin(episode: Episode) -> np.ndarray:
    """Ω₃ᵉ = Π·Γ/Ī₃ (rad/s, ``(T+1,)``) of each recorded observation, with the episode's
    ``Params``."""
    params = episode.model_params(model.Params)
    return np.array([model.equilibrium_spin(params, w, g, r) for w, g, r in
                     zip(episode.observed("omega"), episode.observed("gamma"), episode.observed("rotor_rates"))])


def tilt_and_gamma(episode: Episode) -> plt.Figure:
    """Tilt (log), Γ components, Ω with the equilibrium spin Ω₃ᵉ, rotor rates and torques
    (the dotted lines: the success tilt and the torque bound ±``max_torque``)."""
    t = episode.times
    task = episode.task_settings(model.Task)
    omega, gamma, rotor_rates = (episode.observed(name) for name in ("omega", "gamma", "rotor_rates"))
    fig, (ax_tilt, ax_gamma, ax_omega, ax_rotor) = plt.subplots(
        4, 1, figsize=(8, 9), sharex=True, gridspec_kw={"height_ratios": [1.4, 1, 1, 1]})
    tilt = _tilt(episode)
    ax_tilt.semilogy(t, np.maximum(tilt, _TILT_FLOOR), color="k", lw=1.5)
    ax_tilt.axhline(task.success_tilt, color="0.5", lw=0.8, ls=":", label="success tilt")
    ax_tilt.set_ylabel("tilt [rad]")
    for k in range(3):
        ax_gamma.plot(t, gamma[:, k], color=_COLOURS[k], lw=1.3, label=f"Γ{k + 1}")
    ax_gamma.set_ylabel("Γ (up, body frame)")
    ax_gamma.legend(fontsize=7, loc="right")
    for k in range(3):
        ax_omega.plot(t, omega[:, k], color=_COLOURS[k], lw=1.3, label=f"Ω{k + 1}")
    ax_omega.plot(t, equilibrium_spin(episode), color=_COLOURS[2], lw=0.9, ls="--", label="Ω₃ᵉ = Π·Γ/Ī₃")
    ax_omega.set_ylabel("Ω [rad/s]")
    ax_omega.legend(fontsize=7, loc="right")
    for k in range(2):
        ax_rotor.plot(t, rotor_rates[:, k], color=_COLOURS[k], lw=1.3, label=f"θ̇{k + 1}")
    ax_rotor.set_ylabel("rotor rate [rad/s]")
    ax_rotor.set_xlabel("time [s]")
    ax_torque = ax_rotor.twinx()
    if len(episode.actions):
        for k in range(2):
            ax_torque.step(t[1:len(episode.actions) + 1], episode.actions[:, k], where="pre", color=_COLOURS[k],
                           lw=0.8, ls="--", label=f"u{k + 1}")
    for bound in (-task.max_torque, task.max_torque):
        ax_torque.axhline(bound, color="0.5", lw=0.8, ls=":", label="±max_torque")
    ax_torque.set_ylabel("torque [N·m] (dashed)")
    ax_rotor.legend(fontsize=7, loc="right")
    for ax in (ax_tilt, ax_gamma, ax_omega, ax_rotor):
        ax.grid(alpha=0.3)
    peak = episode.peak_effort.max() if len(episode.actions) else 0.0
    rotor_peak = np.abs(rotor_rates).max()
    ending = f", {episode.failure}" if episode.failure else ""
    fig.suptitle(f"{episode.env_id} — {episode.policy_name}, seed {episode.seed}\nfinal tilt {tilt[-1]:.1e} rad, "
                 f"peak |u| {peak:.2f} N·m, peak rotor rate {rotor_peak:.1f} rad/s{ending}", fontsize=9)
    fig.tight_layout()
    return fig


def tilt_many(episodes: list[Episode]) -> plt.Figure:
    """Tilt against time (log scale) of every episode, coloured by its initial spin."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    spins = np.array([e.observed("omega")[0, 2] for e in episodes]) if episodes else np.zeros(0)
    top = max(float(spins.max()) if len(spins) else 0.0, 1e-9)
    cmap = plt.get_cmap("viridis")
    for episode, spin in zip(episodes, spins):
        ax.semilogy(episode.times, np.maximum(_tilt(episode), _TILT_FLOOR), color=cmap(spin / top), lw=1.0,
                    alpha=0.8, ls="--" if episode.failure else "-")
    for success_tilt in sorted({e.task_settings(model.Task).success_tilt for e in episodes}):
        ax.axhline(success_tilt, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tilt [rad]")
    ax.grid(alpha=0.3)
    mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, top))
    fig.colorbar(mappable, ax=ax, label="initial spin Ω₃ [rad/s]")
    env_id, name = (episodes[0].env_id, episodes[0].policy_name) if episodes else ("", "")
    fig.suptitle(f"{env_id} — {name}: {len(episodes)} episodes (dashed: failed)", fontsize=9)
    fig.tight_layout()
    return fig
