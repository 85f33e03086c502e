"""Figures of ``UAct/Diver-v0`` episodes: the joint angles against the task's target, and a
strip of body snapshots (the manoeuvre at a glance).

Everything drawn is rebuilt from the episode's record: the states by name, the profile and
the entry angle from its ``Task`` (``episode.task_settings``), the body from its ``Params``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402
from uact_gym.models import diver as model  # noqa: E402

_JOINTS = (("phi1", "hip φ₁", "tab:blue"), ("phi3", "shoulder φ₃", "tab:green"))
_LINK_COLOURS = ("#285aaa", "#c85028", "#3c9650")
#: number of bodies in the snapshot strip
SNAPSHOTS = 9
#: smallest error drawn on the log axis, rad
_ERROR_FLOOR = 1e-6


def profile(episode: Episode) -> np.ndarray:
    """The shape profile φ_d(t) of the episode's task, ``(T+1, 2)`` rad (hip, shoulder)."""
    task = episode.task_settings(model.Task)
    return np.array([task.reference(t)[0] for t in episode.times])


def joint_angles(episode: Episode) -> plt.Figure:
    """φ₁, φ₃ against the episode's target, the error from it, and the body's rotation.

    Task ``"profile"``: the target is the shape profile φ_d(t). Task ``"entry"``: a straight
    body (φ = 0) at the entry with θ(t_f) = ``entry_angle`` (the profile drawn as a hint)."""
    t = episode.times
    task = episode.task_settings(model.Task)
    entry = task.name == "entry"
    reference = profile(episode)
    target = np.zeros_like(reference) if entry else reference
    fig, (ax_phi, ax_err, ax_rot) = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True,
                                                 gridspec_kw={"height_ratios": [2, 1, 1]})
    phi = np.column_stack([episode.state(name) for name, _, _ in _JOINTS])
    for column, (name, label, colour) in enumerate(_JOINTS):
        ax_phi.plot(t, phi[:, column], color=colour, lw=1.6, label=label)
        ax_phi.plot(t, reference[:, column], color=colour, lw=1.0, ls=":" if entry else "--",
                    label=f"{label} profile (hint)" if entry else f"{label} reference")
        ax_err.semilogy(t, np.maximum(np.abs(phi[:, column] - target[:, column]), _ERROR_FLOOR), color=colour,
                        lw=1.2, label=label)
    ax_phi.axhline(model.TOUCH_ANGLE, color="0.5", lw=0.8, ls=":")
    ax_phi.text(t[0], model.TOUCH_ANGLE, " 2π/3 (feet touch hands for equal links)", va="bottom", fontsize=7,
                color="0.4")
    ax_phi.set_ylabel("joint angle [rad]")
    ax_phi.legend(fontsize=7, loc="upper right", ncol=2)
    ax_err.set_ylabel("|φ| (straight at entry) [rad]" if entry else "|φ − φ_d| [rad]")
    theta = episode.state("theta")
    ax_rot.plot(t, (theta - theta[0]) / (2 * np.pi), color="k", lw=1.4)
    ax_rot.set_ylabel("rotation [rev]")
    ax_rot.set_xlabel("time since take-off [s]")
    final = theta[-1] - theta[0]
    ax_rot.text(t[-1], final / (2 * np.pi), f"{final:.3f} rad ", ha="right", va="bottom", fontsize=8)
    peak = episode.peak_effort.max() if len(episode.actions) else 0.0
    if entry:
        entry_angle = task.entry_angle
        ax_rot.axhline((entry_angle - theta[0]) / (2 * np.pi), color="tab:red", lw=0.9, ls="--",
                       label=f"entry angle θ_entry = {entry_angle:.3f} rad")
        ax_rot.legend(fontsize=7, loc="upper left")
        summary = (f"θ(t_f) − θ_entry = {theta[-1] - entry_angle:+.3f} rad, "
                   f"final max |φ| = {np.max(np.abs(phi[-1])):.2e} rad")
    else:
        summary = f"max |φ − φ_d| = {np.max(np.abs(phi - reference)):.2e} rad"
    for ax in (ax_phi, ax_err, ax_rot):
        ax.grid(alpha=0.3)
    fig.suptitle(f"{episode.env_id} ({'entry' if entry else 'profile'} task) — {episode.policy_name}, seed "
                 f"{episode.seed}: {summary}, peak torque {peak:.0f} N·m", fontsize=9)
    fig.tight_layout()
    return fig


def snapshots(episode: Episode) -> plt.Figure:
    """The body at evenly spaced times, drawn about its centre of mass, left to right."""
    p = episode.model_params(model.Params)
    span = float(p.lengths.sum())
    indices = np.unique(np.linspace(0, len(episode.times) - 1, SNAPSHOTS).round().astype(int))
    fig, ax = plt.subplots(figsize=(1.3 * len(indices) + 0.6, 2.6))
    coordinates = np.column_stack([episode.state(name) for name in model.STATE_NAMES[:model.N_Q]])  # q = (y₂, z₂, θ, φ₁, φ₃)
    for slot, index in enumerate(indices):
        q = coordinates[index]
        shift = np.array([slot * 0.75 * span, 0.0]) - model.centre_of_mass(q, p)
        ends = model.joint_positions(q, p)
        chain = [ends["feet"], ends["hip"], ends["shoulder"], ends["hands"]]
        for link, colour in enumerate(_LINK_COLOURS):
            a, b = chain[link] + shift, chain[link + 1] + shift
            ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=4, solid_capstyle="round")
        ax.plot(*(ends["hands"] + shift), "o", color=_LINK_COLOURS[2], ms=3)
        ax.plot(slot * 0.75 * span, 0.0, "k+", ms=5)  # the centre of mass
        ax.text(slot * 0.75 * span, -0.62 * span, f"{episode.times[index]:.2f} s", ha="center", fontsize=7)
    ax.set_aspect("equal")
    ax.set_ylim(-0.7 * span, 0.6 * span)
    ax.set_axis_off()
    rotation = episode.state("theta")[-1] - episode.state("theta")[0]
    ax.set_title(f"{episode.env_id} — {episode.policy_name}: legs (blue), trunk (red), arms (green); "
                 f"total rotation {rotation:.2f} rad", fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["joint_angles", "profile", "snapshots"]
