"""Per-episode and per-policy summaries of recorded episodes (for tables, CSV and JSON)."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from uact_gym.evaluation.rollout import Episode

def _final(x: np.ndarray) -> float:
    finite = x[np.isfinite(x)]
    return float(finite[-1]) if len(finite) else float("nan")


_REDUCERS = {
    "final": _final,
    "max": np.nanmax,
    "min": np.nanmin,
    "mean": np.nanmean,
    "final_abs": lambda x: abs(_final(x)),
    "max_abs": lambda x: np.nanmax(np.abs(x)),
    "mean_abs": lambda x: np.nanmean(np.abs(x)),
}


def episode_row(episode: Episode, metric_reductions: Mapping[str, str | tuple[str, ...]]) -> dict[str, float | int | str | bool]:
    """One flat record of an episode: return, success, task metrics, peak effort, timing.

    ``metric_reductions`` maps a metric to one reduction or a tuple of them (see ``_REDUCERS``).
    """
    row: dict[str, float | int | str | bool] = {
        "policy": episode.policy_name,
        "seed": episode.seed,
        "return": episode.episode_return,
        "success": episode.success,
        "steps": len(episode.rewards),
        "duration_s": float(episode.times[-1]),
        "failure": episode.failure or "",
    }
    for name, reductions in metric_reductions.items():
        for how in (reductions,) if isinstance(reductions, str) else reductions:
            if how not in _REDUCERS:
                raise ValueError(f"unknown metric reduction {how!r} for {name!r}; use one of {sorted(_REDUCERS)}")
            series = episode.metrics.get(name)
            value = _REDUCERS[how](series) if series is not None and len(series) else float("nan")
            row[f"{name} ({how})"] = float(value)
    for name, peak in zip(episode.action_names, episode.peak_effort):
        row[f"peak |{name}|"] = float(peak)
    row["us_per_action"] = 1e6 * episode.seconds_per_action
    return row


def episode_record(episode: Episode) -> dict[str, object]:
    """What produced the episode, JSON-ready (:meth:`Episode.record`): ``env_id``,
    ``env_kwargs`` (as given to ``gymnasium.make``), ``params`` (the episode's physical
    parameters), ``task`` (its task settings) and ``layout`` (its observation layout)."""
    return episode.record()


def aggregate(rows: list[dict]) -> dict[str, tuple[float, float]]:
    """Mean and standard deviation of every numeric column (success as a rate)."""
    summary: dict[str, tuple[float, float]] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        if key in ("seed",) or isinstance(values[0], str):
            continue
        array = np.asarray(values, dtype=np.float64)
        summary[key] = (float(np.nanmean(array)), float(np.nanstd(array)))
    return summary


def representative(episodes: list[Episode]) -> Episode:
    """The episode with the median return (ties: the first)."""
    returns = np.array([e.episode_return for e in episodes])
    return episodes[int(np.argsort(returns)[len(returns) // 2])]
