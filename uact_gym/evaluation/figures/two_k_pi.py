"""Figures of ``UAct/2kPi-v0`` episodes: the pendulum's angle from upright with |S − O| and
|H − H^r| against time, and the paths of H and S in the vertical plane of the swing with the
paper's reference (its figure 2). :func:`reference_paths` draws that figure from the
reference alone (``python -m uact_gym.evaluation.figures.two_k_pi out.png``).

An episode's figures use its own ``Params`` (the arm's geometry, l_H, g) and ``Task``
(``name``, ``hold_time``: the reference schedule), rebuilt from the episode's record, and
read its observations by block name through the layout it records.
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uact_gym.evaluation.rollout import Episode  # noqa: E402
from uact_gym.models import two_k_pi as model  # noqa: E402

#: instants (fractions of T) at which figure 2 draws the pendulum
_SNAPSHOTS = np.linspace(0.0, 1.0, 13)


def _task(episode: Episode) -> model.Task:
    """The episode's ``Task``: as recorded, or (an episode recorded before tasks were) from
    its settings."""
    if episode.task:
        return episode.task_settings(model.Task)
    return model.Task(name=episode.setting("task"), hold_time=float(episode.setting("hold_time")))


def _model(episode: Episode) -> tuple[model.Params, model.ReferenceSchedule]:
    """The episode's ``Params`` and its task's reference schedule."""
    params = episode.model_params(model.Params)
    return params, _task(episode).schedule(params)


def _observed(episode: Episode, name: str) -> np.ndarray:
    """Block ``name`` of the episode's observations, ``(T+1, size)``: through the layout the
    episode records (or, recorded before layouts were, its task's)."""
    layout = episode.layout if episode.layout_data is not None else model.observation_layout(_task(episode))
    return layout.get(episode.observations, name)


def _paths(episode: Episode, params: model.Params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S, H and the tip (T+1, 3) of a recorded episode, m."""
    q, u = _observed(episode, "joint_angles"), _observed(episode, "pendulum_direction")
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    S = np.array([model.arm_forward(qi, params) for qi in q])
    return S, S + params.l_H * u, S + params.rod_length * u


def _draw_reference(ax, params: model.Params, with_pendulum: bool = True) -> model.SwingUpReference:
    ref = model.SwingUpReference(params)
    path = ref.evaluate(np.linspace(0.0, ref.T, 600))
    ax.plot(path.H[:, 0], path.H[:, 2], color="tab:blue", lw=1.2, ls="--", label="H^r (reference)")
    ax.plot(path.S[:, 0], path.S[:, 2], color="tab:red", lw=1.2, ls="--", label="S^r (reference)")
    if with_pendulum:
        snap = ref.evaluate(_SNAPSHOTS * ref.T)
        tip = snap.S + params.rod_length * snap.u
        for s, h, e in zip(snap.S, snap.H, tip):
            ax.plot([s[0], e[0]], [s[2], e[2]], color="0.55", lw=0.8)
            ax.plot(h[0], h[2], "o", color="tab:blue", ms=2.5)
            ax.plot(s[0], s[2], "o", color="tab:red", ms=2.5)
        crossing = ref.evaluate(np.array([ref.t_c]))
        ax.plot(crossing.H[0, 0], crossing.H[0, 2], "x", color="k", ms=7, label=f"free fall, t_c = {ref.t_c:.3f} s")
    ax.plot(0.0, 0.0, "+", color="tab:green", ms=10, mew=2, label="O")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.grid(alpha=0.3)
    return ref


def reference_paths(params: model.Params | None = None) -> plt.Figure:
    """The paper's figure 2: paths of H and S in the vertical plane, pendulum drawn at
    equally spaced instants of the swing-up (degree-9 θ, s_c and T computed from l_H, g)."""
    params = params or model.Params()
    fig, ax = plt.subplots(figsize=(6, 6))
    ref = _draw_reference(ax, params)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"2kπ reference swing-up: r = l_H = {params.l_H:.3f} m, g = {params.g:g} m/s²\n"
                 f"s_c = {ref.s_c:.4f}, T = {ref.T:.4f} s", fontsize=9)
    fig.tight_layout()
    return fig


def paths(episode: Episode) -> plt.Figure:
    """Paths of H and S (x, z) of the episode over its task's reference."""
    params, schedule = _model(episode)
    fig, ax = plt.subplots(figsize=(6.5, 6))
    reference = schedule.evaluate(np.linspace(0.0, episode.times[-1], 600))
    ax.plot(reference.H[:, 0], reference.H[:, 2], color="tab:blue", lw=1.2, ls="--", label="H^r (reference)")
    ax.plot(reference.S[:, 0], reference.S[:, 2], color="tab:red", lw=1.2, ls="--", label="S^r (reference)")
    ax.plot(0.0, 0.0, "+", color="tab:green", ms=10, mew=2, label="O")
    S, H, tip = _paths(episode, params)
    ax.plot(H[:, 0], H[:, 2], color="tab:blue", lw=1.6, label="H")
    ax.plot(S[:, 0], S[:, 2], color="tab:red", lw=1.6, label="S")
    for t in _SNAPSHOTS * episode.times[-1]:
        i = int(np.argmin(np.abs(episode.times - t)))
        ax.plot([S[i, 0], tip[i, 0]], [S[i, 2], tip[i, 2]], color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"{episode.env_id} ({episode.setting('task')}) — {episode.policy_name}, seed {episode.seed}: "
                 f"paths in the swing plane (|y| ≤ {np.abs(H[:, 1]).max() * 100:.1f} cm)", fontsize=9)
    fig.tight_layout()
    return fig


def tilt_and_distance(episode: Episode) -> plt.Figure:
    """Angle from upright (deg, log scale below), |S − O| and |H − H^r| (cm) against time,
    with the starts of the task's reference segments (and the swing-up's free fall t_c)."""
    t = episode.times
    params, schedule = _model(episode)
    if "tilt" in episode.metrics:
        tilt = episode.metrics["tilt"]
    else:
        u = _observed(episode, "pendulum_direction")
        tilt = np.arccos(np.clip(u[:, 2] / np.linalg.norm(u, axis=1), -1.0, 1.0))
    S, H, _ = _paths(episode, params)
    s_dist = episode.metrics.get("s_distance", np.linalg.norm(S, axis=1))
    fig, (ax_tilt, ax_log, ax_pos) = plt.subplots(3, 1, figsize=(8, 8), sharex=True,
                                                  gridspec_kw={"height_ratios": [1.2, 1, 1]})
    deg = np.degrees(tilt)
    ax_tilt.plot(t, deg, color="k", lw=1.5)
    ax_tilt.set_ylabel("angle from upright [deg]")
    ax_tilt.set_ylim(-5, 185)
    ax_log.semilogy(t, np.maximum(deg, 1e-4), color="k", lw=1.2)
    ax_log.set_ylabel("angle from upright [deg]")
    ax_pos.plot(t, 100 * s_dist, color="tab:red", lw=1.5, label="|S − O|")
    if "centre_error" in episode.metrics:
        ax_pos.plot(t, 100 * episode.metrics["centre_error"], color="tab:blue", lw=1.2, label="|H − H^r|")
    ax_pos.set_ylabel("distance [cm]")
    ax_pos.set_xlabel("time [s]")
    ax_pos.legend(fontsize=8)
    marks = [(start, kind) for start, kind in schedule.segments if start > 0.0]
    marks += [(start + schedule.swing.t_c, "t_c") for start, kind in schedule.segments if kind == "rise"]
    for ax in (ax_tilt, ax_log, ax_pos):
        for start, kind in marks:
            ax.axvline(start, color="0.5", lw=0.8, ls=":" if kind == "t_c" else "--")
        ax.grid(alpha=0.3)
    for start, kind in marks:
        ax_tilt.text(start, 175, f" {kind}", fontsize=8, color="0.4", va="top")
    starts = np.array([start for start, _ in schedule.segments])
    kinds = [kind for _, kind in schedule.segments]
    upright = np.array([kinds[max(int(np.searchsorted(starts, ti, side="right")) - 1, 0)] == "up" for ti in t])
    peak = deg[upright].max() if np.any(upright) else float("nan")
    ending = f", {episode.failure}" if episode.failure else ""
    fig.suptitle(f"{episode.env_id} ({episode.setting('task')}) — {episode.policy_name}, seed {episode.seed}: "
                 f"peak angle while held upright {peak:.2f}°, final |S − O| {100 * s_dist[-1]:.2f} cm{ending}",
                 fontsize=9)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    """Save :func:`reference_paths` to the file named on the command line."""
    argv = sys.argv[1:] if argv is None else argv
    target = argv[0] if argv else "two_k_pi_reference.png"
    reference_paths().savefig(target, dpi=150)
    print(target)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
